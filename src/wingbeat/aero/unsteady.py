"""Strip-wise unsteady stroke-axis aerodynamics: Peters' finite-state inflow on every strip
of a wing flapping in a free stream (docs/models.md, section 37).

The wing is held at 90° (``rotation = fixed``) and flaps about its stroke axis in an
in-plane free stream ``V∞`` perpendicular to the span, as in Rayman, Jawad & Vejdani's
wind tunnel (the setting of :func:`~wingbeat.aero.quasi_steady.strip_loads`). Each strip at
radius r (semichord b = c/2) is a 2-D thin airfoil in Theodorsen's setting: a chordwise
stream ``U = V∞``, constant, and a plunge velocity ``w = r φ̇`` normal to the plate (no
pitch: the section does not turn). Peters' N inflow states per strip (section 33),

```
A λ̇ + (U/b) λ = c ẇ,          λ₀ = ½ bᵀ λ,
```

are carried as ``μ = A λ − c w`` [m/s], which needs no acceleration:
``μ̇ = −(U/b) λ`` with ``λ = A⁻¹(μ + c w)`` (exact for any w(t); μ = 0 at rest). The
strip's effective normal velocity is ``w_e = w − λ₀`` and its normal force the quasi-steady
one at the effective angle of attack,

```
α_e = atan2(w_e, U),     dN = ½ ρ C_N(α_e) (U² + w_e²) c dr,     τ = Σ r dN  (signed like φ̇)
```

so in steady flapping (λ = 0) it is exactly the quasi-steady strip model, and for small
motions with ``C_N = 2π sin α`` its circulatory force is Peters' ``2πρUb (w − λ₀)``, whose
harmonic response is C_N(k) ≈ Theodorsen's C(k) (tests/unit/test_unsteady_aero.py). Large
angles use the same coefficient set as the quasi-steady model (the thesis's "quasi-steady
coefficients with the Peters inflow correction"). The non-circulatory load is the added
mass of section 36 (``added_mass``).

Not for hover: at U = 0 the states freeze and λ₀ = w/2 at once (Theodorsen's k → ∞ limit),
which thin-airfoil theory does not describe for a plate at 90°; the design table refuses a
zero free stream.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
from wingbeat.aero.added_mass import AddedMass
from wingbeat.aero.coefficients import CoefficientModel
from wingbeat.aero.peters import DEFAULT_INFLOW_STATES, check_inflow_states, peters_coefficients
from wingbeat.aero.quasi_steady import RHO_AIR, stroke_torque_loads
from wingbeat.errors import ParameterError

__all__ = ["PetersStripWingAero"]


class PetersStripWingAero(eqx.Module):
    """Stroke-axis aerodynamics of a 90° wing in a free stream, Peters inflow on each strip.

    Internal state ``z`` (``n_states = n_strips × N``): the strips' ``μ`` [m/s], strip-major.

    Parameters
    ----------
    r, c, w : array_like, shape (n,)
        Strip radii from the stroke axis [m], chords [m] and quadrature weights [m].
    coefficients : CoefficientModel
        C_N(α) of the strips.
    v_inf : float
        In-plane free stream [m/s], > 0.
    rho : float
        Air density [kg/m³].
    inflow_states : int
        N per strip (1 … 15; default :data:`~wingbeat.aero.peters.DEFAULT_INFLOW_STATES`).
    added_mass : AddedMass or None
        The air the wing carries (section 36), or None.
    """

    r: jax.Array
    c: jax.Array
    w: jax.Array
    coefficients: CoefficientModel
    v_inf: float
    rho: float
    b_vec: jax.Array
    c_vec: jax.Array
    A_inv: jax.Array
    inflow_states: int = eqx.field(static=True)
    added_mass: AddedMass | None = None

    def __init__(self, r, c, w, coefficients, v_inf, rho=RHO_AIR,
                 inflow_states: int = DEFAULT_INFLOW_STATES, added_mass=None):  # fmt: skip
        N = check_inflow_states(inflow_states, key="inflow_states")
        if isinstance(v_inf, (int, float)) and not (np.isfinite(v_inf) and v_inf > 0):
            raise ParameterError("v_inf", v_inf, "Peters' inflow needs a chordwise stream",
                                 "a free stream > 0 m/s")  # fmt: skip
        co = peters_coefficients(N)
        self.r, self.c, self.w = (jnp.asarray(v, dtype=float) for v in (r, c, w))
        self.coefficients = coefficients
        self.v_inf, self.rho = v_inf, rho
        self.b_vec, self.c_vec = jnp.asarray(co.b), jnp.asarray(co.c)
        self.A_inv = jnp.asarray(np.linalg.inv(co.A))
        self.inflow_states = N
        self.added_mass = added_mass

    @property
    def n_states(self) -> int:
        """Number of internal states: strips × inflow states per strip."""
        return int(self.r.shape[0]) * self.inflow_states

    def added_mass_at(self, phi, psi):
        """The :class:`~wingbeat.aero.added_mass.AddedMass` of the wing, or None."""
        return self.added_mass

    def _inflow(self, phi_dot, z):
        """``(w, λ)``: strip normal velocities (n,) [m/s] and inflow states (n, N) [m/s]."""
        w = self.r * phi_dot
        mu = z.reshape(self.r.shape[0], self.inflow_states)
        lam = (mu + w[:, None] * self.c_vec) @ self.A_inv.T
        return w, lam

    def strip_normal_forces(self, phi_dot, z):
        """Each strip's normal force ``dN`` [N], signed like φ̇, at rate ``phi_dot`` [rad/s]
        and state ``z`` [m/s]."""
        w, lam = self._inflow(phi_dot, z)
        w_e = w - 0.5 * lam @ self.b_vec
        U = self.v_inf
        alpha = jnp.arctan2(w_e, U)
        return 0.5 * self.rho * self.coefficients.normal(alpha) * (U**2 + w_e**2) * self.c * self.w

    def resisting_torque(self, phi_dot, z):
        """Resisting torque about the stroke axis, signed like ``phi_dot`` [N m]."""
        return jnp.sum(self.r * self.strip_normal_forces(phi_dot, z))

    def state_derivative(self, phi_dot, z):
        """``μ̇ = −(U/b) λ`` [m/s²], flattened like ``z``."""
        _, lam = self._inflow(phi_dot, z)
        return (-(self.v_inf / (0.5 * self.c))[:, None] * lam).reshape(-1)

    # -- the interface of wingbeat.aero.motion for models with states --------------------
    def loads(self, motion, z):
        """``(force_W, moment_W)`` in wing axes: the moment of the resisting torque, no
        force (see :func:`~wingbeat.aero.quasi_steady.stroke_torque_loads`)."""
        return stroke_torque_loads(self.resisting_torque(motion.phi_dot, z), motion)

    def state_rate(self, motion, z):
        """``ż`` [m/s²] at the wing's motion and state."""
        return self.state_derivative(motion.phi_dot, z)
