"""General planar four-bar linkage: loop closure on both assembly branches.

Ground pivots O2 = (0, 0) and O4 = (d, 0). The input link (length a) turns about O2 at
angle θ; the output link (length c) turns about O4 at angle β; the coupler (length b)
joins A = a (cos θ, sin θ) to B = O4 + c (cos β, sin β). Angles are measured counter-
clockwise from the ground line O2→O4 [rad].

Loop closure ``|B − A| = b`` with ``P = O4 − A`` reads
``P_x cos β + P_y sin β = K``, ``K = (b² − c² − |P|²)/(2c)``, so
``β = atan2(P_y, P_x) + σ acos(K/|P|)`` with the branch σ = ±1 (the two ways the
linkage can be put together for the same input angle). The linkage assembles where
``|K| ≤ |P|``; at ``|K| = |P|`` coupler and output are collinear (toggle: the two
branches meet and the output cannot be driven through). Derivatives (transmission ratio
``dβ/dθ`` and its rate) come from autodiff.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import xp
from wingbeat.errors import AssemblyError, ParameterError

__all__ = ["FourBar"]


class FourBar(eqx.Module):
    """Planar four-bar linkage (see module docstring).

    Parameters
    ----------
    ground, input, coupler, output : float
        Link lengths d, a, b, c [m], each > 0.
    branch : int
        +1 or −1: which assembly of the loop (the sign σ above).
    """

    ground: float
    input: float
    coupler: float
    output: float
    branch: int = eqx.field(static=True, default=1)

    def __check_init__(self):
        for key in ("ground", "input", "coupler", "output"):
            v = getattr(self, key)
            if isinstance(v, (int, float, np.floating)) and not (np.isfinite(v) and v > 0):
                raise ParameterError(f"{key}", v, "must be a finite length > 0")
        if self.branch not in (1, -1):
            raise ParameterError("branch", self.branch, "invalid branch", "+1 or -1")

    # -- loop closure ------------------------------------------------------------------
    def _closure(self, theta):
        a, b, c, d = self.input, self.coupler, self.output, self.ground
        px, py = d - a * xp.cos(theta), -a * xp.sin(theta)
        rho = xp.sqrt(px**2 + py**2)
        k = (b**2 - c**2 - rho**2) / (2 * c)
        return px, py, rho, k / rho

    def assembly_margin(self, theta):
        """``1 − |K/|P||`` [-]: > 0 assembles, 0 at toggle, < 0 cannot assemble."""
        return 1.0 - xp.abs(self._closure(theta)[3])

    def output_angle(self, theta):
        """Output angle β [rad] for input angle θ [rad] (NaN where it cannot assemble)."""
        px, py, _, ratio = self._closure(theta)
        ok = xp.less_equal(xp.abs(ratio), 1.0)
        beta = xp.arctan2(py, px) + self.branch * xp.arccos(xp.clip(ratio, -1.0, 1.0))
        return xp.where(ok, beta, math.nan)

    def coupler_angle(self, theta):
        """Coupler angle (direction A→B) [rad]."""
        beta = self.output_angle(theta)
        ax, ay = self.input * jnp.cos(theta), self.input * jnp.sin(theta)
        bx = self.ground + self.output * jnp.cos(beta)
        by = self.output * jnp.sin(beta)
        return jnp.arctan2(by - ay, bx - ax)

    def transmission_ratio(self, theta):
        """``dβ/dθ`` [-] by autodiff."""
        return jax.grad(lambda t: self.output_angle(t))(jnp.asarray(theta, dtype=float))

    def transmission_ratio_rate(self, theta):
        """``d²β/dθ²`` [1/rad] by autodiff."""
        return jax.grad(self.transmission_ratio)(jnp.asarray(theta, dtype=float))

    def transmission_angle(self, theta):
        """Angle between coupler and output link [rad], in [0, π]; 0 or π at toggle."""
        beta = self.output_angle(theta)
        gamma = self.coupler_angle(theta)
        return jnp.abs(jnp.angle(jnp.exp(1j * (beta - gamma))))

    # -- classification and checks -----------------------------------------------------
    @property
    def grashof(self) -> bool:
        """True if s + l ≤ p + q (some link can turn fully relative to the others)."""
        lengths = sorted(float(v) for v in (self.ground, self.input, self.coupler, self.output))
        return lengths[0] + lengths[3] <= lengths[1] + lengths[2]

    def check_assembly(self, theta_range, n: int = 721, margin: float = 0.0, key="fourbar"):
        """Raise :class:`AssemblyError` if the linkage fails to assemble over an input range.

        Parameters
        ----------
        theta_range : (float, float)
            Input angle range [rad].
        n : int
            Check points.
        margin : float
            Required :meth:`assembly_margin` [-] (distance from toggle).
        """
        ts = np.linspace(*theta_range, n)
        m = np.asarray(jax.vmap(self.assembly_margin)(jnp.asarray(ts)))
        bad = np.flatnonzero(m < margin)
        if bad.size:
            t = ts[bad[0]]
            what = "cannot assemble" if m[bad[0]] < 0 else "is within the toggle margin"
            raise AssemblyError(
                f"{key}: the four-bar (d, a, b, c = {float(self.ground) * 1e3:.4g}, "
                f"{float(self.input) * 1e3:.4g}, {float(self.coupler) * 1e3:.4g}, "
                f"{float(self.output) * 1e3:.4g} mm) {what} at input angle "
                f"{np.degrees(t):.4g} deg; limit the input range or change the link lengths"
            )
