"""A planar balance-bar differential: one actuated input, one passive input, two wing outputs.

The Drag PARITy paper (Sreetharan & Wood 2010) does not publish its linkage, so
wingbeat constructs one with the same topology (one actuated input q1, one passive
input q2, two stroke outputs, seven flexure joints, invertible map):

::

       left crank  G_L ─── C_L                     C_R ─── G_R  right crank
                            │ coupler       coupler │
                           E_L ──────── A ──────── E_R
                               balance bar (pivot A on the actuator tip)

Transmission plane coordinates: X along the actuator stroke, Y lateral (right
positive). The actuator tip A = (x, 0) translates with the actuator deflection
``x = q1``. A rigid balance bar of half-length ``b`` pivots on A with rotation
``q2`` (the passive input): ``E_R = A + b (sin q2, cos q2)``, ``E_L = A − b (sin q2, cos q2)``.
A coupler of length ``d`` joins each bar end to the tip of an output crank of length
``ℓ`` pivoted on the ground at ``G_R = (d, b − ℓ)`` (mirrored for the left side),
whose angle is that wing's stroke angle: ``C_R = G_R + ℓ (sin φ_R, cos φ_R)``.
At rest (x = q2 = 0) the bar is lateral, couplers lie along X and cranks along Y,
so the transmission ratio there is ``∂φ/∂x = 1/ℓ`` for both wings.

Because the bar is massless and pivoted at its middle, its two ends carry equal
forces: the actuator force is shared between the wings by force rather than by
motion — the weaker (less damped) wing moves more. Freezing q2 = 0 recovers a
conventional single-output transmission (φ_L = φ_R).

Flexures (pseudo-rigid-body, zero angle at rest): bar pivot (q2), bar–coupler
and coupler–crank on each side, crank–ground on each side: seven in all.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import xp
from wingbeat.concrete import concrete
from wingbeat.errors import AssemblyError, ParameterError

__all__ = ["BalanceBarDifferential", "FLEXURE_NAMES"]

FLEXURE_NAMES = (
    "bar_pivot",
    "bar_coupler_right",
    "coupler_crank_right",
    "crank_ground_right",
    "bar_coupler_left",
    "coupler_crank_left",
    "crank_ground_left",
)


def _side(x, q2, b, d, ell):
    """Crank angle φ and coupler angle γ of the right side for inputs (x, q2)."""
    ex, ey = x + b * xp.sin(q2), b * xp.cos(q2)
    px, py = d - ex, (b - ell) - ey  # G − E
    rho = xp.sqrt(px**2 + py**2)
    k = (d**2 - ell**2 - rho**2) / (2 * ell)
    cosarg = k / rho
    phi = xp.arctan2(px, py) - xp.arccos(xp.clip(cosarg, -1.0, 1.0))
    cx, cy = d + ell * xp.sin(phi), (b - ell) + ell * xp.cos(phi)
    gamma = xp.arctan2(cy - ey, cx - ex)
    return phi, gamma, cosarg


class BalanceBarDifferential(eqx.Module):
    """Balance-bar differential (see module docstring).

    Parameters
    ----------
    crank_length : float
        Output crank length ℓ [m]; the transmission ratio at rest is 1/ℓ [rad/m].
    coupler_length : float
        Coupler length d [m], > 0.
    bar_half_length : float
        Balance-bar half-length b [m], > 0.

    Raises
    ------
    DesignError
        If a length is not positive and finite.
    """

    crank_length: float
    coupler_length: float
    bar_half_length: float

    def __check_init__(self):
        for key in ("crank_length", "coupler_length", "bar_half_length"):
            v = getattr(self, key)
            if isinstance(v, (int, float, np.floating)) and not (np.isfinite(v) and v > 0):
                raise ParameterError(f"{key}", v, "must be a finite length > 0")

    @property
    def transmission_ratio(self) -> float:
        """``∂φ/∂x`` at rest [rad/m]."""
        return 1.0 / self.crank_length

    def _geometry(self, x, q2):
        b, d, ell = self.bar_half_length, self.coupler_length, self.crank_length
        phi_r, gam_r, c_r = _side(x, q2, b, d, ell)
        phi_l, gam_l, c_l = _side(x, -q2, b, d, ell)  # the left side is the mirror image
        return phi_l, phi_r, gam_l, gam_r, c_l, c_r

    def stroke_angles(self, x, q2):
        """``(φ_L, φ_R)`` [rad] for actuator deflection ``x`` [m] and bar rotation ``q2`` [rad]."""
        phi_l, phi_r, *_ = self._geometry(x, q2)
        return xp.stack([phi_l, phi_r])

    def flexure_deflections(self, x, q2):
        """Deflections of the seven flexures [rad], ordered as :data:`FLEXURE_NAMES`."""
        phi_l, phi_r, gam_l, gam_r, _, _ = self._geometry(x, q2)
        return xp.stack([q2, gam_r + q2, -phi_r - gam_r, phi_r, gam_l - q2, -phi_l - gam_l, phi_l])

    def jacobian(self, x, q2):
        """``∂(φ_L, φ_R)/∂(x, q2)``, shape (2, 2) [rad/m, -]."""
        return jax.jacfwd(lambda u: self.stroke_angles(u[0], u[1]))(jnp.array([x, q2]))

    def check_assembly(
        self, x_range, q2_range, n: int = 41, margin: float = 0.02, key="transmission"
    ):
        """Check the linkage assembles and stays away from toggle over an input box.

        Parameters
        ----------
        x_range : (float, float)
            Actuator deflection range [m].
        q2_range : (float, float)
            Bar rotation range [rad].
        n : int
            Grid points per input.
        margin : float
            Required distance of the loop-closure cosine from ±1 [-] (toggle or no assembly).

        Raises
        ------
        AssemblyError
            Naming the first failing input pair and the reason.
        """
        xs = np.linspace(*concrete(x_range), n)
        qs = np.linspace(*concrete(q2_range), n)
        X, Q = np.meshgrid(xs, qs, indexing="ij")
        *_, c_l, c_r = self._geometry(X.ravel(), Q.ravel())  # numpy, elementwise
        worst = np.maximum(np.abs(concrete(c_l)), np.abs(concrete(c_r)))
        bad = np.flatnonzero(worst > 1.0 - margin)
        if bad.size:
            i = bad[0]
            what = "cannot assemble" if worst[i] > 1.0 else "is within the toggle margin"
            raise AssemblyError(
                f"{key}: the coupler-crank loop {what} at actuator deflection "
                f"{X.ravel()[i] * 1e3:.4g} mm, bar rotation {np.degrees(Q.ravel()[i]):.3g} deg "
                f"(|cos| = {worst[i]:.3f}, allowed < {1 - margin:g}); use a smaller stroke, "
                "a longer crank or a longer coupler"
            )

    def inputs(self, phi_l, phi_r, guess=None):
        """Inverse map: ``(x [m], q2 [rad])`` giving stroke angles ``(φ_L, φ_R)`` [rad].

        Solved by Newton's method (optimistix) from ``guess`` (default: the lever
        approximation x ≈ ℓ sin φ with the bar level); the map is invertible
        wherever :meth:`jacobian` is non-singular.

        Raises
        ------
        AssemblyError
            If no inputs reproduce the angles (Newton fails).
        """
        target = jnp.array([phi_l, phi_r])
        if guess is None:  # the lever approximation x ≈ ℓ sin φ, bar level
            guess = (0.5 * self.crank_length * (np.sin(phi_l) + np.sin(phi_r)), 0.0)
        x0 = jnp.array(guess, dtype=float)
        import optimistix as optx  # imported where used: `wingbeat check` loads this module

        sol = optx.root_find(
            lambda u, _: self.stroke_angles(u[0], u[1]) - target,
            optx.Newton(rtol=1e-12, atol=1e-14),
            x0,
            max_steps=64,
            throw=False,
        )
        ok = sol.result == optx.RESULTS.successful
        err = jnp.max(jnp.abs(self.stroke_angles(sol.value[0], sol.value[1]) - target))
        if not bool(ok) or not bool(err < 1e-9):
            raise AssemblyError(
                f"transmission: no actuator deflection and bar rotation give stroke angles "
                f"phi_L = {np.degrees(phi_l):.4g} deg, phi_R = {np.degrees(phi_r):.4g} deg; "
                "use stroke angles inside the linkage's range"
            )
        return float(sol.value[0]), float(sol.value[1])
