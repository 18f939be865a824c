"""Crank-slider flapping mechanism (Rayman, Jawad & Vejdani, eqs. 1–4).

Geometry (mechanism plane M, see ``docs/conventions.md``): the wing pivot is
at the origin; the wing gripper is slotted at pin C, which slides on the line
x = ``a``, so ``tan φ = h/a`` with ``h`` the pin's height. The crank of radius
``R`` turns about O = (a, h0) on the same line; the connecting rod BC has
length ``l0``. The crank angle θ is measured so that the law of cosines in
triangle OBC reads ``l0² = (h0 − h)² + R² + 2R(h0 − h) cos θ`` (eq. 1). Solving
for the assembly with C below B gives

``h(θ) = h0 + R cos θ − √(l0² − R² sin² θ)``,

and equal up- and down-stroke amplitudes need ``h0 = l0`` (eq. 2). φ = 0 is
the wing horizontal; at θ = 0 the wing is at its upper extreme ``atan((h0 + R − l0)/a)``.

The kinematics are written with :mod:`wingbeat.xp`, so one source serves numbers
(numpy), CasADi symbols (the engine's equations) and JAX arrays, and broadcasts over θ.
The kinematic ratio is the exact derivative of φ(θ) written out
(:meth:`CrankSlider.dphi_dtheta`, valid for any ``h0``); the paper's eq. (4), for
``h0 = l0``, is provided separately (:meth:`CrankSlider.phi_dot_paper`) for checking.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp

from wingbeat import xp
from wingbeat.errors import AssemblyError, ParameterError


class CrankSlider(eqx.Module):
    """Crank-slider linkage driving a slotted wing gripper.

    Parameters
    ----------
    a : float
        Distance from the wing pivot to the slider line (pin C) [m].
    crank_radius : float
        Crank radius R [m].
    rod_length : float
        Connecting-rod length l0 [m]; must exceed ``crank_radius`` for the crank
        to turn fully.
    h0 : float or None
        Height of the crank centre above the wing pivot [m]; ``None`` gives the
        equal-amplitude choice ``h0 = l0``.

    Raises
    ------
    DesignError
        Non-positive or non-finite dimensions.
    AssemblyError
        ``rod_length <= crank_radius``: the rod cannot reach through a full crank
        turn (at θ = ±90° the loop does not close).
    """

    a: float
    crank_radius: float
    rod_length: float
    h0: float

    def __init__(self, a, crank_radius, rod_length, h0=None):
        self.a = a
        self.crank_radius = crank_radius
        self.rod_length = rod_length
        self.h0 = rod_length if h0 is None else h0

    def __check_init__(self):
        vals = {"a": self.a, "crank_radius": self.crank_radius, "rod_length": self.rod_length}
        concrete = {}
        for k, v in vals.items():
            try:
                concrete[k] = float(v)
            except TypeError:  # traced under vmap/jit: checked at the boundary
                return
        for k, v in concrete.items():
            if not math.isfinite(v) or v <= 0:
                raise ParameterError(k, v, "must be a positive finite length", "a length > 0 m")
        try:
            h0 = float(self.h0)
        except TypeError:
            return
        if not math.isfinite(h0):
            raise ParameterError("h0", h0, "must be finite", "a finite length")
        R, l0 = concrete["crank_radius"], concrete["rod_length"]
        if l0 <= R:
            raise AssemblyError(
                f"crank-slider cannot assemble: rod_length l0 = {l0 * 1e3:.4g} mm must exceed "
                f"crank_radius R = {R * 1e3:.4g} mm (l0/R = {l0 / R:.4g}); "
                "otherwise the rod cannot reach the slider line at crank angle 90°"
            )

    # -- kinematics ---------------------------------------------------------------------
    def pin_height(self, theta):
        """Pin height h(θ) [m] for crank angle ``theta`` [rad] (eq. 1 solved, C below B)."""
        R, l0 = self.crank_radius, self.rod_length
        return self.h0 + R * xp.cos(theta) - xp.sqrt(l0**2 - (R * xp.sin(theta)) ** 2)

    def phi(self, theta):
        """Flapping angle φ(θ) [rad] = atan(h/a)."""
        return xp.arctan2(self.pin_height(theta), self.a)

    def dphi_dtheta(self, theta):
        """Kinematic ratio ∂φ/∂θ [-] at crank angle ``theta`` [rad], broadcast over it.

        The derivative of :meth:`phi` written out (any ``h0``):
        ``∂φ/∂θ = a h′/(a² + h²)``, ``h′ = −R sin θ + R² sin θ cos θ / √(l0² − R² sin² θ)``.
        """
        R, l0 = self.crank_radius, self.rod_length
        s, c = xp.sin(theta), xp.cos(theta)
        h = self.pin_height(theta)
        dh = -R * s + R**2 * s * c / xp.sqrt(l0**2 - (R * s) ** 2)
        return self.a * dh / (self.a**2 + h**2)

    def d2phi_dtheta2(self, theta):
        """Second derivative ∂²φ/∂θ² [1/rad] by autodiff."""
        theta = jnp.asarray(theta, dtype=float)
        g = jax.grad(jax.grad(lambda t: self.phi(t)))
        return jnp.vectorize(g)(theta)

    def phi_dot_paper(self, theta, theta_dot):
        """The paper's closed form eq. (4) for φ̇ [rad/s] (valid for ``h0 = l0`` only)."""
        ra = self.crank_radius / self.a
        la = self.rod_length / self.a
        tan_phi = xp.tan(self.phi(theta))
        s, c = xp.sin(theta), xp.cos(theta)
        bracket = -ra * s + ra**2 * s * c / xp.sqrt(la**2 - ra**2 * s**2)
        return theta_dot / (1.0 + tan_phi**2) * bracket

    # -- summary quantities -------------------------------------------------------------
    @property
    def phi_max(self):
        """Upper stroke extreme φ at θ = 0 [rad]."""
        return xp.arctan2(self.h0 + self.crank_radius - self.rod_length, self.a)

    @property
    def phi_min(self):
        """Lower stroke extreme φ at θ = π [rad]."""
        return xp.arctan2(self.h0 - self.crank_radius - self.rod_length, self.a)

    @property
    def stroke_amplitude(self):
        """Half of the peak-to-peak flapping angle [rad]."""
        return 0.5 * (self.phi_max - self.phi_min)


def equal_amplitude_h0(rod_length):
    """Crank-centre height giving equal up/down amplitudes, ``h0 = l0`` [m] (paper, eq. 2)."""
    return rod_length


def crank_slider_from_ratios(a, rod_ratio, crank_ratio):
    """Build a :class:`CrankSlider` from the paper's non-dimensional ratios.

    Parameters
    ----------
    a : float
        Pivot-to-slider distance [m].
    rod_ratio : float
        l0/a [-].
    crank_ratio : float
        R/a [-].
    """
    return CrankSlider(a=a, crank_radius=crank_ratio * a, rod_length=rod_ratio * a)
