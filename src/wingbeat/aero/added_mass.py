"""Added mass of a flat wing as the kinetic energy of the air it carries (docs/models.md, section 36).

A thin flat plate moving in air at rest sets the air moving with it. In potential flow,
per unit span of a strip of semichord b, the air's kinetic energy is

```
T′ = ½ ρπ b² w_m² + ½ (ρπ b⁴ / 8) Ω²           [J/m]
```

with ``w_m`` the plate-normal velocity at mid-chord and ``Ω`` the pitching rate — the
non-circulatory terms of Theodorsen's theory. Lagrange's equations with ``T′`` give
exactly Theodorsen's non-circulatory lift ``πρb²(ḧ − baα̈)`` and moment
``πρb²(baḧ − b²(⅛ + a²)α̈)`` at U = 0 (tests/unit/test_added_mass.py).

On a rigid wing turning about the fixed W origin with ``ω_W`` (x_W along the hinge,
y_W chordwise toward the trailing edge, z_W normal; ``docs/conventions.md``) a chord
point (r, y) moves normal to the plate at ``ω_x y − ω_y r``, so the strip's mid-chord
``y_m = le + c/2`` has ``w_m = ω_x y_m − ω_y r`` and ``Ω = ω_x``. Summed over strips,

```
T_a = ½ ω_Wᵀ I_a ω_W,    I_a,xx = ρπ ∫ (b² y_m² + b⁴/8) dr,
                         I_a,xy = −ρπ ∫ b² y_m r dr,    I_a,yy = ρπ ∫ b² r² dr
```

(``b = c/2``; the z row and column are zero: turning in its own plane moves no air). The
air's linear impulse is ``P_W = L_a ω_W`` with ``L_a,zx = ρπ∫b² y_m dr``,
``L_a,zy = −ρπ∫b² r dr``, and its angular impulse about the W origin ``H_W = I_a ω_W``.
A system adds ``T_a`` to the wing's kinetic energy (so the air's inertia enters the mass
matrix, as it must: the load depends on the acceleration) and reports the air's load on
the wing, ``−d/dt(R_SW P_W)`` and ``−d/dt(R_SW H_W)`` in the stroke frame, with the
aerodynamic loads. Strip theory: the spanwise flow and the tip are left out, as in the
quasi-steady models it joins (Sane & Dickinson 2002's translational added-mass term
``ρπc²/4 ∫ r φ̈ sin α dr`` is the special case ψ̇ = 0, checked in the tests).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat.concrete import real_scalar
from wingbeat.errors import ParameterError
from wingbeat.geometry.planform import Planform

__all__ = ["AddedMass", "added_mass_of"]


class AddedMass(eqx.Module):
    """The air a rigid flat wing carries, as impulses linear in ``ω_W``.

    Attributes
    ----------
    inertia_W : (3, 3) [kg m²]
        Added inertia about the W origin: angular impulse ``H_W = inertia_W ω_W``, kinetic
        energy ``½ ω_Wᵀ inertia_W ω_W``.
    impulse_W : (3, 3) [kg m]
        Linear impulse ``P_W = impulse_W ω_W`` (only its z row is non-zero).
    """

    inertia_W: jax.Array
    impulse_W: jax.Array

    @classmethod
    def from_strips(cls, r, c, le, w, rho) -> AddedMass:
        """From span strips: radii ``r`` [m], chords ``c`` [m], leading edges ``le`` [m]
        (y_W of the leading edge, ≤ 0 when the hinge is behind it), quadrature weights ``w``
        [m] and air density ``rho`` [kg/m³] (> 0)."""
        value = real_scalar(rho)
        if value is None or not (np.isfinite(value) and value > 0):
            raise ParameterError("air_density", rho, "must be a finite density > 0 [kg/m³]")
        # jax.numpy throughout, so the build can be differentiated (sensitivities to ρ and
        # the strips)
        r, c, le, w = (jnp.asarray(v, dtype=float) for v in (r, c, le, w))
        b2 = (c / 2) ** 2
        ym = le + c / 2
        k = jnp.pi * rho
        ixx = k * jnp.sum(w * (b2 * ym**2 + b2**2 / 8))
        ixy = -k * jnp.sum(w * b2 * ym * r)
        iyy = k * jnp.sum(w * b2 * r**2)
        zero = 0.0 * ixx
        inertia = jnp.stack([jnp.stack([ixx, ixy, zero]), jnp.stack([ixy, iyy, zero]),
                             jnp.stack([zero, zero, zero])])  # fmt: skip
        impulse = jnp.zeros((3, 3))
        impulse = impulse.at[2, 0].set(k * jnp.sum(w * b2 * ym))
        impulse = impulse.at[2, 1].set(-k * jnp.sum(w * b2 * r))
        return cls(inertia, impulse)

    @classmethod
    def from_planform(cls, planform: Planform, rho, n: int = 64) -> AddedMass:
        """From a :class:`~wingbeat.geometry.planform.Planform` (radius from the stroke
        axis, hinge on y_W = 0) by Gauss quadrature on ``n`` nodes per smooth piece."""
        r, c, w = planform.span_nodes(n)
        return cls.from_strips(r, c, planform.leading_edge(r), w, rho)

    def scaled(self, factor) -> AddedMass:
        """The same air with both impulses times ``factor`` [-]."""
        return AddedMass(factor * self.inertia_W, factor * self.impulse_W)

    def kinetic_energy(self, omega_W):
        """``½ ω_Wᵀ I_a ω_W`` [J] at ``omega_W`` [rad/s]."""
        return 0.5 * omega_W @ self.inertia_W @ omega_W


def added_mass_of(model, phi, psi) -> AddedMass | None:
    """The :class:`AddedMass` an aerodynamic model carries for a wing at stroke ``phi`` and
    rotation ``psi`` [rad], or None if it has none (or is None): its ``added_mass_at(phi,
    psi)`` where the air depends on the wing's angles, else its constant ``added_mass``."""
    if model is None:
        return None
    at = getattr(model, "added_mass_at", None)
    return at(phi, psi) if at is not None else getattr(model, "added_mass", None)
