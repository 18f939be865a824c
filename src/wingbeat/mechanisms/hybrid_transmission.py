"""The hybrid power-control transmission of Finio, Eum, Oland & Wood: two four-bars on
one central link that the power actuator moves up and down (δ1) and the control
actuator moves sideways (δ2).

Geometry, per wing, in the plane of the transmission (the paper's Fig. 2c; lengths
[m]). The wing's ground pivot O is the origin. The coupler's joint P on the central
link sits at

``P = (L_x, L_y − δ1)``, ``L_x = L3 + δ2`` (left wing) or ``L3 − δ2`` (right wing),
``L_y = L1 + L2 − L4``.

The coupler (length L1) joins P to the joint Q of the wing's L-shaped output link,
whose arms L3 and L2 − L4 put Q at distance ``a = √(L3² + (L2 − L4)²)`` from O, at the
fixed angle ``atan((L2 − L4)/L3)`` from the wing. The stroke angle φ is the output
link's angle, zero at δ1 = δ2 = 0 (the neutral position), positive with the wing's
stroke direction (each wing in its own mirrored frame, so equal φ on both sides is a
mirror-symmetric motion).

Two independent formulations:

- :meth:`HybridTransmission.stroke_angle` — the general loop closure: Q is the
  intersection of the circle of radius a about O with the circle of radius L1 about
  P (:func:`dyad_joint`, the RRR dyad of any planar four-bar); φ follows from Q.
- :func:`finio_eq1` — the paper's closed form, eq. (1), with the second term made
  quadrant-correct (``atan2``; as printed, ``atan(L_x/(L_y − δ1))`` jumps by 180° where
  ``L_y − δ1`` changes sign, inside δ1 = ±300 µm).

The tests show the two agree to 1e-12 rad over the paper's whole δ1 × δ2 range.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import xp
from wingbeat.concrete import concrete
from wingbeat.errors import AssemblyError, ParameterError

__all__ = ["HybridTransmission", "dyad_joint", "finio_eq1"]

SIDES = ("left", "right")


def dyad_joint(p_a, p_b, len_a, len_b, branch=1):
    """Joint of an RRR dyad: the point at ``len_a`` from ``p_a`` and ``len_b`` from ``p_b``.

    Parameters
    ----------
    p_a, p_b : array (..., 2)
        The dyad's base joints [m].
    len_a, len_b : float
        Link lengths [m].
    branch : +1 or −1
        Which of the two intersections: +1 lies to the left of the line ``p_a → p_b``.

    Returns
    -------
    joint : array (..., 2) [m] (NaN where the circles do not meet)
    margin : array (...) [-]
        ``1 − |cos γ|`` with γ the angle at ``p_a``: > 0 assembles, 0 at toggle
        (links collinear), < 0 cannot assemble.
    """
    p_a, p_b = xp.asarray(p_a), xp.asarray(p_b)
    u = p_b - p_a
    d = xp.asarray(xp.sqrt(xp.sum(u * u, axis=-1)))  # |u| (jnp.linalg.norm's own sum)
    cos_g = xp.asarray((len_a**2 + d**2 - len_b**2) / (2 * len_a * d))
    ok = xp.asarray(xp.less_equal(xp.abs(cos_g), 1.0))
    cg = xp.asarray(xp.clip(cos_g, -1.0, 1.0))
    sg = xp.asarray(xp.sqrt(xp.where(ok, 1.0 - cg**2, 1.0)) * branch)
    e = u / d[..., None]
    n = xp.stack([-e[..., 1], e[..., 0]], axis=-1)
    joint = p_a + len_a * (cg[..., None] * e + sg[..., None] * n)
    # NaN where the circles do not meet, as a factor (1 or NaN): CasADi folds a product
    # with a where() branch into the branch, which would drop the NaN from the equations
    return joint * xp.asarray(xp.where(ok, 1.0, math.nan))[..., None], 1.0 - xp.abs(cos_g)


def finio_eq1(delta1, delta2, side, L1, L2, L3, L4):
    """Stroke angle φ [rad] from the paper's eq. (1), quadrant-correct.

    Parameters
    ----------
    delta1, delta2 : float or array
        Power and control actuator displacements [m].
    side : "left" or "right"
        ``L_x = L3 + δ2`` for the left wing, ``L3 − δ2`` for the right.
    L1, L2, L3, L4 : float
        Link lengths [m].
    """
    lx = L3 + delta2 if side == "left" else L3 - delta2
    ly = L1 + L2 - L4
    c1 = L3**2 + (L2 - L4) ** 2 - L1**2 + lx**2
    c2 = 2 * jnp.sqrt(L3**2 + (L2 - L4) ** 2)
    h = ly - delta1
    return (
        jnp.arccos((h**2 + c1) / (c2 * jnp.sqrt(lx**2 + h**2)))
        + jnp.arctan2(lx, h)
        + jnp.arctan((L2 - L4) / L3)
        - jnp.pi / 2
    )


class HybridTransmission(eqx.Module):
    """The two-wing hybrid power-control transmission (see module docstring).

    Parameters
    ----------
    L1, L2, L3, L4 : float
        Link lengths [m], each > 0 with ``L2 ≠ L4`` allowed either way (the paper:
        400, 300, 300, 450 µm).
    """

    L1: float
    L2: float
    L3: float
    L4: float

    def __check_init__(self):
        for key in ("L1", "L2", "L3", "L4"):
            v = getattr(self, key)
            if isinstance(v, (int, float, np.floating)) and not (np.isfinite(v) and v > 0):
                raise ParameterError(f"{key}", v, "must be a finite length > 0")

    @property
    def output_arm(self):
        """Distance a from the wing pivot O to the output joint Q [m]."""
        return xp.sqrt(self.L3**2 + (self.L2 - self.L4) ** 2)

    def _points(self, delta1, delta2, side):
        lx = self.L3 + delta2 if side == "left" else self.L3 - delta2
        ly = self.L1 + self.L2 - self.L4
        h = ly - delta1
        shape = np.broadcast_shapes(np.shape(lx), np.shape(h))
        p = xp.stack([xp.broadcast_to(lx, shape), xp.broadcast_to(h, shape)], axis=-1)
        return xp.zeros_like(p), p

    def joints(self, delta1, delta2, side):
        """``(O, P, Q)`` joint positions [m], each (..., 2), for one side."""
        o, p = self._points(delta1, delta2, side)
        # Q lies clockwise of O→P (to the right of the line), the assembled branch of Fig. 2c
        q, _ = dyad_joint(o, p, self.output_arm, self.L1, branch=-1)
        return o, p, q

    def stroke_angle(self, delta1, delta2, side):
        """Stroke angle φ [rad] of one wing by loop closure.

        ``side`` is "left" or "right". NaN where the linkage cannot assemble.
        """
        _, _, q = self.joints(delta1, delta2, side)
        # At the neutral position Q = (L3, L2 − L4), straight below P (vertical
        # coupler); the output link turns clockwise (in this plane) as φ grows.
        ref = xp.arctan2(self.L2 - self.L4, self.L3)
        return ref - xp.arctan2(q[..., 1], q[..., 0])

    def stroke_angles(self, delta1, delta2):
        """``(φ_L, φ_R)`` [rad], stacked on the last axis."""
        return xp.stack([self.stroke_angle(delta1, delta2, s) for s in SIDES], axis=-1)

    def assembly_margin(self, delta1, delta2):
        """Smallest dyad margin of the two sides [-]: > 0 assembles, ≤ 0 toggle or worse."""
        ms = []
        for s in SIDES:
            o, p = self._points(delta1, delta2, s)
            ms.append(dyad_joint(o, p, self.output_arm, self.L1, branch=-1)[1])
        return xp.minimum(*ms)

    def transmission_ratios(self, delta1, delta2):
        """``(∂φ_L/∂δ1, ∂φ_R/∂δ1)`` [rad/m] by autodiff."""
        return jax.jacfwd(self.stroke_angles, argnums=0)(jnp.asarray(delta1, dtype=float), delta2)

    def stroke_totals(self, delta1_amplitude, delta2):
        """Peak-to-peak stroke ``φ(+A) − φ(−A)`` of (left, right) [rad] for δ1 = ±A [m].

        This is the paper's "stroke amplitude" φ_tot of the kinematic model (Fig. 5);
        φ is monotonic in δ1 over the assembled range, so the extremes are the ends.
        """
        a = xp.asarray(delta1_amplitude, dtype=float)
        return self.stroke_angles(a, delta2) - self.stroke_angles(-a, delta2)

    def check_assembly(
        self, delta1_range, delta2_range, n: int = 121, margin=0.0, key="transmission"
    ):
        """Raise :class:`AssemblyError` unless both sides assemble over the input box.

        Parameters
        ----------
        delta1_range, delta2_range : (float, float)
            Actuator displacement ranges [m].
        n : int
            Check points per axis.
        margin : float
            Required :meth:`assembly_margin` [-].
        """
        d1 = np.linspace(*concrete(delta1_range), n)
        d2 = np.linspace(*concrete(delta2_range), max(n // 4, 2))
        g1, g2 = np.meshgrid(d1, d2, indexing="ij")
        m = np.asarray(concrete(self.assembly_margin(g1, g2)), dtype=float)  # numpy: no JAX
        m = np.where(np.isfinite(m), m, -1.0)
        if (m < margin).any():
            i, j = np.unravel_index(np.argmin(m), m.shape)
            what = "cannot assemble" if m[i, j] < 0 else "is at or near toggle"
            raise AssemblyError(
                f"{key}: the hybrid four-bar (L1..L4 = {float(self.L1) * 1e6:.4g}, "
                f"{float(self.L2) * 1e6:.4g}, {float(self.L3) * 1e6:.4g}, "
                f"{float(self.L4) * 1e6:.4g} um) {what} at delta1 = {g1[i, j] * 1e6:.4g} um, "
                f"delta2 = {g2[i, j] * 1e6:.4g} um; reduce the actuator ranges or change "
                "the link lengths"
            )
