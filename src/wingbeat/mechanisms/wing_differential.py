"""Wing differential of the Berkeley MFI thorax: two spars turn a rigid wing in flap and
rotation.

Yan, Wood, Avadhanula, Sitti & Fearing, "Towards flapping wing control for a
micromechanical flying insect" (2001), Sec. 2.2, Fig. 5. Two spars of length L turn
about the same vertical axis E3, each driven by its own transmission: the leading spar
BC at azimuth α1 in the horizontal plane ``z = h`` (it "is restricted to move parallel to
the E1E2 plane"), the lagging spar OA at azimuth α2 from O, ``h`` below B, with a passive
out-of-plane (elevation) angle θ. The wing is the plane OAC; the chord AC has length h
at rest (the spars one above the other) and is held at h ("the lagging spar moves up
through an angle θ so that the distance AC is maintained constant"). Frame: O at the
origin, z along E3 (up), azimuths from E1.

    O = 0,  A = L (cos θ cos α2, cos θ sin α2, sin θ)
    B = (0, 0, h),  C = B + L (cos α1, sin α1, 0)

**Exact geometry.** With Δ = α2 − α1, ``|AC|² = h²`` reads
``L (1 − cos θ cos Δ) = h sin θ``, so

    θ(Δ) = atan2(h, L cos Δ) − acos(L / √(L² cos² Δ + h²))       (the root with θ(0) = 0)

and the same equation says ``(C − A) · OA = 0``: the chord stays perpendicular to the
lagging spar. The rotation β is the wing's turn about OA, the dihedral angle between the
plane (OA, E3) and the wing plane OAC, positive when the leading spar's tip C trails A
in azimuth (α2 > α1). Because AC ⟂ OA and ``|AC| = h``, the component of AC normal to
the plane (OA, E3), ``L sin Δ``, is ``h sin β`` exactly:

    sin β = (L/h) sin Δ,       β(Δ) = asin((L/h) sin Δ)

The wing assembles for ``|sin Δ| ≤ h/L`` (β = ±90° at the limit: 14.48° for L/h = 4).
The flapping angle is the paper's definition ``α = (α1 + α2)/2``.

**Small-angle limit.** ``β ≈ (L/h) Δ``: the paper's linear map
``[α, β]ᵀ = [[½, ½], [−λ, λ]] [α1, α2]ᵀ`` (its eq. (4) with ``λ = L/h``, the spar phase
→ rotation ratio) is the Jacobian of the exact map at rest (:meth:`WingDifferential.
linear_map`).

**Inverse** (:meth:`WingDifferential.spar_angles`): ``Δ = asin((h/L) sin β)``,
``α1 = α − Δ/2``, ``α2 = α + Δ/2`` — closed form, every |β| < 90° is reachable.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import (
    _jaxconfig,  # noqa: F401  (64-bit JAX before any array is made)
    xp,
)
from wingbeat.errors import ParameterError

__all__ = ["WingDifferential"]


class WingDifferential(eqx.Module):
    """Two spars of length ``spar_length`` a ``spar_separation`` apart (module docstring).

    Parameters
    ----------
    spar_length : float
        L, the length of each spar [m], > 0 (the paper: 4 mm).
    spar_separation : float
        h, the spars' separation along E3 and the chord |AC| [m], 0 < h ≤ L (the paper:
        1 mm).
    """

    spar_length: float
    spar_separation: float

    def __check_init__(self):
        vals = {}
        for key in ("spar_length", "spar_separation"):
            v = getattr(self, key)
            if isinstance(v, jax.core.Tracer):
                return
            f = float(v) if not isinstance(v, bool) else math.nan
            if not (math.isfinite(f) and f > 0):
                raise ParameterError(key, v, "must be a finite length > 0", "a length > 0 [m]")
            vals[key] = f
        if vals["spar_separation"] > vals["spar_length"]:
            raise ParameterError(
                "spar_separation", self.spar_separation, "must not exceed spar_length", "0 < h <= L"
            )

    @property
    def ratio(self):
        """λ = L/h [-]: the small-angle rotation per unit spar phase."""
        return self.spar_length / self.spar_separation

    @property
    def max_phase(self) -> float:
        """The largest |α2 − α1| [rad] at which the wing assembles, ``asin(h/L)``."""
        return float(np.arcsin(float(self.spar_separation) / float(self.spar_length)))

    # -- forward ---------------------------------------------------------------------
    def lagging_elevation(self, phase):
        """The lagging spar's passive out-of-plane angle θ [rad] at phase Δ = α2 − α1
        [rad] (NaN where the wing cannot assemble)."""
        big_l, h = self.spar_length, self.spar_separation
        c = big_l * jnp.cos(phase)
        rho = jnp.sqrt(c * c + h * h)
        ratio = big_l / rho
        return jnp.where(
            ratio <= 1.0, jnp.arctan2(h, c) - jnp.arccos(jnp.minimum(ratio, 1.0)), jnp.nan
        )

    def rotation_of_phase(self, phase):
        """Wing rotation β [rad] at phase Δ = α2 − α1 [rad]: ``asin((L/h) sin Δ)`` (NaN
        where the wing cannot assemble)."""
        s = self.ratio * xp.sin(phase)
        ok = xp.less_equal(xp.abs(s), 1.0)
        return xp.where(ok, xp.arcsin(xp.clip(s, -1.0, 1.0)), math.nan)

    def wing_angles(self, alpha1, alpha2):
        """``(α, β)`` [rad]: flapping (α1 + α2)/2 and rotation β(α2 − α1), from the leading
        and lagging spar azimuths α1, α2 [rad]."""
        return 0.5 * (alpha1 + alpha2), self.rotation_of_phase(alpha2 - alpha1)

    def points(self, alpha1, alpha2):
        """Spar tips A (lagging) and C (leading) [m], each shape (..., 3), at α1, α2 [rad]
        (for checks and drawings: ``|AC|`` = h on the exact geometry)."""
        big_l, h = self.spar_length, self.spar_separation
        th = self.lagging_elevation(alpha2 - alpha1)
        a = big_l * jnp.stack(
            [jnp.cos(th) * jnp.cos(alpha2), jnp.cos(th) * jnp.sin(alpha2), jnp.sin(th)], axis=-1
        )
        c = jnp.stack(
            [
                big_l * jnp.cos(alpha1),
                big_l * jnp.sin(alpha1),
                jnp.full_like(jnp.asarray(alpha1, dtype=float), h),
            ],
            axis=-1,
        )
        return a, c

    def linear_map(self):
        """The paper's linear map (eq. (4) form) ``∂(α, β)/∂(α1, α2)`` at rest [-],
        ``[[½, ½], [−λ, λ]]`` with λ = L/h."""
        lam = self.ratio
        return jnp.array([[0.5, 0.5], [-lam, lam]])

    # -- inverse ---------------------------------------------------------------------
    def phase_of_rotation(self, rotation):
        """Inverse of :meth:`rotation_of_phase`: Δ = asin((h/L) sin β) [rad] for
        β [rad] in (−π/2, π/2)."""
        return jnp.arcsin(jnp.sin(rotation) / self.ratio)

    def spar_angles(self, flap, rotation):
        """``(α1, α2)`` [rad], the leading and lagging spar azimuths that give flapping
        ``flap`` [rad] and rotation ``rotation`` [rad] (|β| < π/2)."""
        half = 0.5 * self.phase_of_rotation(rotation)
        return flap - half, flap + half
