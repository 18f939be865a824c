"""Strip-wise unsteady aerodynamics: Peters' finite-state inflow on every strip, for a wing
flapping in a free stream (:class:`PetersStripWingAero`, docs/models.md section 37) and for
a passively rotating wing in hover (:class:`PetersPassiveAero`, section 38).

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

:class:`PetersStripWingAero` is not for hover: at U = 0 the states freeze and λ₀ = w/2 at once (Theodorsen's k → ∞ limit),
which thin-airfoil theory does not describe for a plate at 90°; the design table refuses a
zero free stream.

:class:`PetersPassiveAero` is the blade element of :class:`~wingbeat.aero.passive.StripPassiveAero`
(Whitney & Wood's passive-rotation model) with the same states on each strip, so it works
in hover: the strip's stream is its own translation. At radius r the hinge line moves at
``(u_y, u_z) = (r ω_z, −r ω_y)`` in wing axes (chordwise, normal); the inflow is forced by
the normal velocity and convects at the strip's speed,

```
μ̇ = −(U/b) λ,   λ = A⁻¹(μ + c u_z),   U = √(u_y² + u_z²) = rΩ,
```

and the strip's loads are the quasi-steady ones at the effective normal velocity
``u_z,e = u_z − λ₀``: ``α_e = atan2(|u_z,e|, |u_y|)``, dynamic pressure ``½ρ(u_y² + u_z,e²)``,
centre of pressure at ``α_e``. The rotational damping (the plate's own pitching) is the
quasi-steady one and does not force the inflow. With ``μ = −c u_z`` (λ = 0, the steady
limit) the loads are exactly those of the quasi-steady model (tests/unit/test_unsteady_aero.py).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import (
    _jaxconfig,  # noqa: F401  (64-bit JAX before any array is made)
    xp,
)
from wingbeat.aero.added_mass import AddedMass
from wingbeat.aero.coefficients import CoefficientModel
from wingbeat.aero.passive import (
    LinearCenterOfPressure,
    _check_coefficients,
    chord_nodes,
    strip_loads,
)
from wingbeat.aero.peters import DEFAULT_INFLOW_STATES, check_inflow_states, peters_coefficients
from wingbeat.aero.quasi_steady import RHO_AIR, stroke_torque_loads
from wingbeat.errors import ParameterError

__all__ = ["PetersPassiveAero", "PetersStripWingAero"]


def _inflow_matrices(n_states: int):
    """Peters' ``b``, ``c`` (N,) and ``A⁻¹`` (N, N) as JAX arrays (dimensionless)."""
    co = peters_coefficients(n_states)
    return jnp.asarray(co.b), jnp.asarray(co.c), jnp.asarray(np.linalg.inv(co.A))


class _StripInflow(eqx.Module):
    """What both strip models with Peters states share (the fields ``r`` and
    ``inflow_states`` are the subclasses')."""

    @property
    def n_states(self) -> int:
        """Number of internal states: strips × inflow states per strip."""
        return int(self.r.shape[0]) * self.inflow_states


class PetersStripWingAero(_StripInflow):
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
        self.r, self.c, self.w = (jnp.asarray(v, dtype=float) for v in (r, c, w))
        self.coefficients = coefficients
        self.v_inf, self.rho = v_inf, rho
        self.b_vec, self.c_vec, self.A_inv = _inflow_matrices(N)
        self.inflow_states = N
        self.added_mass = added_mass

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


class PetersPassiveAero(_StripInflow):
    """Passive-rotation blade element with Peters' inflow on every strip (module docstring).

    Internal state ``z`` (``n_states = n_strips × N``): the strips' ``μ`` [m/s], strip-major;
    ``z = 0`` is a wing at rest. Same loads interface as
    :class:`~wingbeat.aero.passive.StripPassiveAero` plus the states
    (:mod:`wingbeat.aero.motion`).

    Parameters
    ----------
    r, c, le, w : array_like, shape (n,)
        Strip radii [m], chords [m], leading-edge offsets from the hinge line (y_W of the
        leading edge, ≤ 0 ahead of it) [m] and span quadrature weights [m].
    coefficients : CoefficientModel
        C_N(α), C_T(α).
    center_of_pressure : LinearCenterOfPressure
        d̂_cp(α).
    rotational_damping : float
        C_rd [-] of the plate's pitching (quasi-steady).
    rho : float
        Air density [kg/m³].
    inflow_states : int
        N per strip (1 … 15; default :data:`~wingbeat.aero.peters.DEFAULT_INFLOW_STATES`).
    n_chord : int
        Gauss nodes per chordwise piece of the rotational damping (split at the hinge).
    added_mass : AddedMass or None
        The air the wing carries (section 36), or None.
    """

    r: jax.Array
    c: jax.Array
    le: jax.Array
    w: jax.Array
    y_nodes: jax.Array
    y_weights: jax.Array
    coefficients: CoefficientModel
    center_of_pressure: LinearCenterOfPressure
    rotational_damping: float
    rho: float
    b_vec: jax.Array
    c_vec: jax.Array
    A_inv: jax.Array
    inflow_states: int = eqx.field(static=True)
    added_mass: AddedMass | None = None

    def __init__(self, r, c, le, w, coefficients, center_of_pressure=None,
                 rotational_damping=5.0, rho=RHO_AIR,
                 inflow_states: int = DEFAULT_INFLOW_STATES, n_chord: int = 24,
                 added_mass=None):  # fmt: skip
        _check_coefficients(rotational_damping, rho)
        N = check_inflow_states(inflow_states, key="inflow_states")
        r, c, le, w = (np.asarray(v, dtype=float).reshape(-1) for v in (r, c, le, w))
        if not (r.shape == c.shape == le.shape == w.shape and r.size > 0):
            raise ParameterError("r, c, le, w", (r.shape, c.shape, le.shape, w.shape),
                                 "strip arrays of one length ≥ 1")  # fmt: skip
        if not (np.all(np.isfinite(c)) and np.all(c > 0)):
            raise ParameterError("c", c.tolist(), "chords must be finite and > 0 m")
        self.r, self.c, self.le, self.w = (jnp.asarray(v) for v in (r, c, le, w))
        self.y_nodes, self.y_weights = (jnp.asarray(v) for v in chord_nodes(le, c, n_chord))
        self.coefficients = coefficients
        self.center_of_pressure = center_of_pressure or LinearCenterOfPressure()
        self.rotational_damping, self.rho = rotational_damping, rho
        self.b_vec, self.c_vec, self.A_inv = _inflow_matrices(N)
        self.inflow_states = N
        self.added_mass = added_mass

    @classmethod
    def from_planform(cls, planform, strips: int = 8, **kwargs) -> PetersPassiveAero:
        """The model on ``strips`` Gauss strips per smooth span piece of ``planform``
        (:class:`~wingbeat.geometry.planform.Planform`); other arguments as the class."""
        r, c, w = planform.span_nodes(strips)
        le = np.asarray(planform.leading_edge(r), dtype=float)
        return cls(r, c, le, w, **kwargs)

    def _strips(self, omega_W, z):
        """Chordwise and normal hinge-line velocities ``u_y``, ``u_z`` (n,) [m/s] and the
        inflow states λ (n, N) [m/s]; ``omega_W`` (3,) for the wing, or (n, 3) one per strip."""
        omega_S = xp.broadcast_to(omega_W, (self.r.shape[0], 3))
        u_y, u_z = self.r * omega_S[:, 2], -self.r * omega_S[:, 1]
        mu = z.reshape(self.r.shape[0], self.inflow_states)
        lam = (mu + u_z[:, None] * self.c_vec) @ self.A_inv.T
        return u_y, u_z, lam

    def quasi_steady_state(self, omega_W):
        """The state ``μ = −c u_z`` at which λ = 0 (the steady limit) [m/s], flat."""
        u_z = -self.r * omega_W[1]
        return (-u_z[:, None] * self.c_vec).reshape(-1)

    def induced_velocity(self, omega_W, z):
        """Each strip's induced normal velocity ``λ₀ = ½ bᵀλ`` [m/s], (n,)."""
        _, _, lam = self._strips(omega_W, z)
        return 0.5 * lam @ self.b_vec

    def strip_loads(self, omega_S, z):
        """Each strip's ``(force, moment)`` [N], [N m], (n, 3) each, in its own wing axes
        about the W origin, strip k turning at ``omega_S[k]`` [rad/s] (or all at one
        ``(3,)`` ω), at state ``z`` [m/s]: the quasi-steady element
        (:func:`~wingbeat.aero.passive.strip_loads`) at the normal velocity ``u_z − λ₀``."""
        omega_S = xp.broadcast_to(omega_S, (self.r.shape[0], 3))
        return strip_loads(self, omega_S, self.induced_velocity(omega_S, z))

    def loads_from_omega(self, omega_W, z):
        """Aerodynamic ``(force_W [N], moment_W [N m])`` about the W origin, each (3,), at
        angular velocity ``omega_W`` [rad/s] and state ``z`` [m/s]."""
        f, m = self.strip_loads(omega_W, z)
        return xp.sum(f, axis=0), xp.sum(m, axis=0)

    def state_rate_from_omega(self, omega_W, z):
        """``μ̇ = −(U/b) λ`` [m/s²], flat like ``z``, with U = rΩ the strip's speed;
        ``omega_W`` (3,), or (n, 3) one per strip."""
        u_y, u_z, lam = self._strips(omega_W, z)
        u2 = u_y**2 + u_z**2
        safe = xp.greater(u2, 1e-60)  # at rest the states hold (a finite gradient there too)
        speed = xp.where(safe, xp.sqrt(xp.where(safe, u2, 1.0)), 0.0)
        return (-(speed / (0.5 * self.c))[:, None] * lam).reshape(-1)

    # -- the interface of wingbeat.aero.motion for models with states --------------------
    def loads(self, motion, z):
        """``(force_W, moment_W)`` in wing axes at the wing's motion and state."""
        return self.loads_from_omega(motion.omega_W, z)

    def state_rate(self, motion, z):
        """``ż`` [m/s²] at the wing's motion and state."""
        return self.state_rate_from_omega(motion.omega_W, z)
