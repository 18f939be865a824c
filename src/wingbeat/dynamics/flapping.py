"""Lagrangian dynamics of rigid wings on a compliant transmission, with passive rotation.

A :class:`FlappingSystem` has generalised coordinates ``q`` (shape (n,)) and a
:class:`Kinematics` object that maps them to

- each wing's stroke and rotation angles ``(φ_i, ψ_i)`` (:meth:`Kinematics.wing_angles`),
- the actuator deflections ``x_k`` (:meth:`Kinematics.actuator_deflections`),
- the transmission flexure deflections ``θ_j`` (:meth:`Kinematics.flexure_deflections`).

From these, with nothing expanded by hand:

- ``T(q, q̇) = Σ_i ½ ω_iᵀ I_i ω_i`` (ω_i = wing angular velocity in wing axes,
  I_i the inertia tensor about the wing-frame origin, constant in W),
- ``V(q) = ½ Σ_j κ_j θ_j² + ½ Σ_i κ_h,i (ψ_i − ψ_0,i)² + Σ_k ½ k_a,k x_k²``,
- generalised forces ``Q = Σ_k F_k(t) ∂x_k/∂q + Σ_i (∂ω_i/∂q̇)ᵀ M_aero,i``
  (virtual work of actuator forces and of the aerodynamic moments about the
  wing-frame origins),

and the equations of motion ``M(q) q̈ = Q − bias(q, q̇)`` come from
:mod:`wingbeat.dynamics.lagrange` (autodiff Hessians), taken through the wing angles
(:func:`~wingbeat.dynamics.lagrange.mapped_terms`: the second derivatives are those of
the wings' kinetic energy in their own angles, chained through the linkage's
``∂(φ, ψ)/∂q`` — exact, and the same equations as differentiating ``T(q, q̇)``
directly, which the tests check). Holonomic constraints
``g(q) = 0`` are imposed with Lagrange multipliers (``L = T − V + λᵀ g``): the
multipliers are solved together with q̈ from the index-1 system
``[M −Gᵀ; G 0][q̈; λ] = [Q − bias; −Ġ q̇ − 2β ġ − β² g]`` (Baumgarte-stabilised
with rate β; exact for consistent initial conditions) and are reported as the
constraint loads [N m for angle constraints].

Wing i's origin is fixed in the airframe (shoulder offset neglected, as in the
Drag PARITy model), so no translational kinetic energy appears.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import xp
from wingbeat.aero.added_mass import added_mass_of
from wingbeat.aero.motion import WingMotion
from wingbeat.aero.motion import n_states as aero_states
from wingbeat.dynamics import lagrange
from wingbeat.dynamics.wing_kinematics import (
    MIRROR_Y,
    R_BS_RIGHT,
    angular_velocity_jacobian,
    angular_velocity_W,
    stroke_rotation,
)
from wingbeat.errors import ParameterError
from wingbeat.mechanisms.crank_slider import CrankSlider
from wingbeat.mechanisms.differential import BalanceBarDifferential

__all__ = [
    "ConstantVoltage",
    "CrankSliderKinematics",
    "DragParityKinematics",
    "FlappingSystem",
    "Kinematics",
    "SinusoidalVoltage",
    "StrokeLock",
    "Wing",
]


# ----------------------------------------------------------------------------------------
# building blocks
# ----------------------------------------------------------------------------------------
class ConstantVoltage(eqx.Module):
    """Drive signal ``V(t) = voltage`` [V] (a DC supply). A system driven only by constant
    signals is autonomous: it has no forcing period (``period`` is None).

    Parameters
    ----------
    voltage : [V].
    """

    voltage: float

    def __call__(self, t):
        """Voltage [V] at time ``t`` [s]."""
        return self.voltage + 0.0 * t

    @property
    def period(self):
        """None: a constant signal has no period."""
        return None


class SinusoidalVoltage(eqx.Module):
    """Drive signal ``V(t) = offset + amplitude · sin(2π f t + phase)`` [V].

    Parameters
    ----------
    amplitude : [V]; frequency : [Hz], > 0; offset : [V]; phase : [rad].
    """

    amplitude: float
    frequency: float
    offset: float = 0.0
    phase: float = 0.0

    def __call__(self, t):
        """Voltage [V] at time ``t`` [s]."""
        return self.offset + self.amplitude * xp.sin(2 * xp.pi * self.frequency * t + self.phase)

    @property
    def period(self):
        """Drive period [s]."""
        return 1.0 / self.frequency


class Wing(eqx.Module):
    """One rigid wing on a compliant hinge.

    Parameters
    ----------
    inertia_W : array (3, 3)
        Inertia tensor about the wing-frame origin, wing axes [kg m²] (``I_xy = −∫xy dm``).
    mass : float
        Wing mass [kg] (for the inertial force on the airframe only).
    center_W : array (3,)
        Centre of mass in wing axes [m].
    hinge_stiffness : float
        Torsional stiffness of the wing hinge [N m/rad], ≥ 0.
    aero : object with ``loads(motion) -> (force_W, moment_W)`` or None
        Aerodynamic model (the interface of :mod:`wingbeat.aero.motion`, e.g.
        :class:`~wingbeat.aero.passive.LumpedPassiveAero`); None turns aerodynamics off.
        A model with ``n_states > 0`` has internal states appended to the system state.
    hinge_rest_angle : float
        Rotation angle at which the hinge is unloaded [rad].
    """

    inertia_W: jax.Array
    mass: float
    center_W: jax.Array
    hinge_stiffness: float
    aero: eqx.Module | None = None
    hinge_rest_angle: float = 0.0

    def __check_init__(self):
        if isinstance(self.inertia_W, jax.core.Tracer):
            return  # traced (a transform): checked where the design was validated
        i = np.asarray(self.inertia_W)
        if i.shape == (3, 3):
            scale = float(np.abs(i).max()) if np.all(np.isfinite(i)) else 1.0
            if not np.all(np.isfinite(i)) or not np.allclose(i, i.T, rtol=0, atol=1e-10 * scale):
                raise ParameterError("inertia_W", i.tolist(), "must be a finite symmetric 3x3")
            if np.linalg.eigvalsh(i).min() < -1e-6 * np.abs(i).max():
                raise ParameterError(
                    "inertia_W", i.tolist(), "must be positive semi-definite (a real body)"
                )


class Kinematics(eqx.Module):
    """Interface: coordinates → wing angles, actuator and flexure deflections."""

    def wing_angles(self, q):  # pragma: no cover - interface
        """``(n_wings, 2)`` array of ``(φ_i, ψ_i)`` [rad]."""
        raise NotImplementedError

    def actuator_deflections(self, q):  # pragma: no cover - interface
        """``(n_actuators,)`` actuator deflections [m]."""
        raise NotImplementedError

    def flexure_deflections(self, q):  # pragma: no cover - interface
        """``(n_flexures,)`` transmission flexure deflections [rad]."""
        raise NotImplementedError

    def input_inertia(self):
        """Inertia of the transmission itself on each actuator coordinate [kg m² or kg],
        shape (n_actuators,), or None (massless links, the default)."""
        return None

    @property
    def advancing(self):
        """``(coordinate index, shift per cycle)`` of a coordinate that advances by a whole
        turn each cycle (a crank angle: ``(0, 2π)``), or None. An autonomous system's
        periodic orbit satisfies ``q_i(T) = q_i(0) + shift``."""
        return None


class DragParityKinematics(Kinematics):
    """Coordinates of the Drag PARITy system on a :class:`BalanceBarDifferential`.

    ``reduced=False``: ``q = (x, q2, ψ_L, ψ_R)`` (PARITy, four DOF).
    ``reduced=True``: ``q = (x, ψ_L, ψ_R)`` with the bar frozen at q2 = 0 (the
    conventional transmission written in reduced coordinates, three DOF).
    Wing order is (left, right).
    """

    transmission: BalanceBarDifferential
    reduced: bool = eqx.field(static=True, default=False)

    def _inputs(self, q):
        if self.reduced:
            return q[0], xp.zeros_like(q[0]), q[1], q[2]
        return q[0], q[1], q[2], q[3]

    def wing_angles(self, q):
        x, q2, psi_l, psi_r = self._inputs(q)
        phi = self.transmission.stroke_angles(x, q2)
        return xp.stack([xp.stack([phi[0], psi_l]), xp.stack([phi[1], psi_r])])

    def actuator_deflections(self, q):
        return q[:1]

    def flexure_deflections(self, q):
        x, q2, _, _ = self._inputs(q)
        return self.transmission.flexure_deflections(x, q2)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Names of the coordinates, in order."""
        if self.reduced:
            return ("x", "psi_L", "psi_R")
        return ("x", "q2", "psi_L", "psi_R")


class StrokeLock(eqx.Module):
    """Holonomic constraint ``φ_L − φ_R = 0`` (a conventional, fully coupled transmission)."""

    kinematics: Kinematics

    def __call__(self, q):
        """Constraint value(s) [rad], shape (1,)."""
        a = self.kinematics.wing_angles(q)
        return a[0:1, 0] - a[1:2, 0]


class CrankSliderKinematics(Kinematics):
    """Coordinates of wings driven by a crank-slider (:class:`~wingbeat.mechanisms.crank_slider.CrankSlider`).

    The crank angle θ is the actuator coordinate (a geared motor turns it); every wing
    strokes with ``φ(θ)`` (mirror-symmetric). ``passive_rotation=False``: ``q = (θ,)``
    with ψ = 0 (wings held at 90° angle of attack); True: ``q = (θ, ψ_1, …, ψ_n)``.
    ``crank_inertia`` is the crank's and gears' inertia on the crank shaft [kg m²].
    """

    mechanism: CrankSlider
    crank_inertia: float = 0.0
    n_wings: int = eqx.field(static=True, default=2)
    passive_rotation: bool = eqx.field(static=True, default=False)

    def wing_angles(self, q):
        phi = jnp.full(self.n_wings, 1.0) * self.mechanism.phi(q[0])
        psi = q[1 : 1 + self.n_wings] if self.passive_rotation else jnp.zeros(self.n_wings)
        return jnp.stack([phi, psi], axis=-1)

    def actuator_deflections(self, q):
        return q[:1]

    def flexure_deflections(self, q):
        return jnp.zeros(0)

    def input_inertia(self):
        return jnp.atleast_1d(self.crank_inertia)

    @property
    def advancing(self):
        return (0, 2 * np.pi)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Names of the coordinates, in order."""
        psi = tuple(f"psi_{i}" for i in range(self.n_wings))
        if self.n_wings == 2:
            psi = ("psi_L", "psi_R")
        return ("theta", *psi) if self.passive_rotation else ("theta",)


# ----------------------------------------------------------------------------------------
# the system
# ----------------------------------------------------------------------------------------
class FlappingSystem(eqx.Module):
    """Wings + transmission + actuators; see the module docstring for the equations.

    The one system every vehicle design is built into (:mod:`wingbeat.design`), and the
    system protocol every solver takes: :meth:`vector_field`, :attr:`state_names`,
    :meth:`initial_state`, and either a forcing :attr:`period` or, when every drive is
    constant (:attr:`autonomous`), :meth:`period_guess` with :attr:`shift` (the advancing
    crank angle) for the autonomous shooting of :func:`~wingbeat.analysis.periodic.periodic_orbit`.

    State ``y = (q, q̇, z)``: coordinates, their rates and the aerodynamic models'
    internal states ``z`` (none for quasi-steady models).

    Parameters
    ----------
    kinematics : Kinematics
    wings : tuple of Wing
        In the order of ``kinematics.wing_angles`` rows. Wing i is mirrored into body
        axes if ``sides[i] == -1`` (a left wing).
    flexure_stiffness : array (n_flexures,)
        Torsional stiffness of each transmission flexure [N m/rad].
    actuators : tuple
        The actuator protocol (force law + path): ``generalized_force(u, x, ẋ)``,
        ``potential(x)``, ``kinetic_energy(x, ẋ)``, ``has_inertia``, ``outputs(u, x, ẋ)``
        on each actuator deflection ``x`` of the kinematics (e.g.
        :class:`~wingbeat.actuators.piezo.LinearPiezoActuator`,
        :class:`~wingbeat.actuators.dc_motor.GearedMotor`).
    drives : tuple
        One signal ``u(t)`` per actuator (e.g. :class:`SinusoidalVoltage`,
        :class:`ConstantVoltage`).
    sides : tuple of int
        +1 (right) or −1 (left) per wing.
    constraint : callable ``g(q) -> (m,)`` or None
        Holonomic constraints imposed by multipliers.
    baumgarte : float
        Constraint stabilisation rate β [1/s].
    """

    kinematics: Kinematics
    wings: tuple
    flexure_stiffness: jax.Array
    actuators: tuple
    drives: tuple
    sides: tuple = eqx.field(static=True, default=(-1, 1))
    constraint: eqx.Module | None = None
    baumgarte: float = 2000.0

    # -- sizes -------------------------------------------------------------------------
    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Names of the generalised coordinates q."""
        return tuple(self.kinematics.coordinate_names)

    @property
    def n_aero_states(self) -> int:
        """Number of internal aerodynamic states z (0 for quasi-steady models)."""
        return sum(aero_states(w.aero) for w in self.wings)

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components ``(q, q̇, z)``."""
        q = self.coordinate_names
        z = tuple(
            f"aero_{i}_{k}" for i, w in enumerate(self.wings) for k in range(aero_states(w.aero))
        )
        return q + tuple(f"{n}_dot" for n in q) + z

    # -- kinematics --------------------------------------------------------------------
    def wing_rates(self, q, qd):
        """Wing angles and rates: two ``(n_wings, 2)`` arrays [rad], [rad/s]."""
        return jax.jvp(self.kinematics.wing_angles, (q,), (qd,))

    def angular_velocities(self, q, qd):
        """Each wing's ``ω_W`` [rad/s], shape (n_wings, 3)."""
        a, ad = self.wing_rates(q, qd)
        return jax.vmap(angular_velocity_W)(a[:, 0], a[:, 1], ad[:, 0], ad[:, 1])

    def wing_motions(self, q, qd) -> list[WingMotion]:
        """Each wing's :class:`~wingbeat.aero.motion.WingMotion` (what its aerodynamics reads)."""
        a, ad = self.wing_rates(q, qd)
        w = jax.vmap(angular_velocity_W)(a[:, 0], a[:, 1], ad[:, 0], ad[:, 1])
        return [
            WingMotion(
                a[i, 0], a[i, 1], ad[i, 0], ad[i, 1], w[i], stroke_rotation(a[i, 0], a[i, 1])
            )
            for i in range(len(self.wings))
        ]

    # -- energies ------------------------------------------------------------------------
    def kinetic_energy(self, q, qd):
        """``T`` [J] (wings, actuators and transmission inertia, through the wing angles and
        actuator deflections: the same function the equations of motion differentiate;
        with added mass, also the air the wings carry)."""
        a, ad = jax.jvp(self._angles_flat, (q,), (qd,))
        return self._wing_kinetic(a, ad)

    def potential_energy(self, q):
        """``V`` [J] (flexures, wing hinges, actuator springs)."""
        theta = self.kinematics.flexure_deflections(q)
        v = 0.5 * jnp.sum(self.flexure_stiffness * theta**2)
        a = self.kinematics.wing_angles(q)
        for i, wing in enumerate(self.wings):
            v = v + 0.5 * wing.hinge_stiffness * (a[i, 1] - wing.hinge_rest_angle) ** 2
        x = self.kinematics.actuator_deflections(q)
        for k, act in enumerate(self.actuators):
            v = v + act.potential(x[k])
        return v

    def energy(self, y):
        """Mechanical energy ``T + V`` [J] of state ``y``."""
        q, qd = self._split(y)
        return self.kinetic_energy(q, qd) + self.potential_energy(q)

    # -- loads ---------------------------------------------------------------------------
    def actuator_forces(self, t, q, qd):
        """Generalised forces of the actuators on their deflections [N or N m], shape
        (n_actuators,), at time ``t`` [s] and state ``(q, q̇)`` (a motor's torque depends
        on its speed)."""
        x, xd = jax.jvp(self.kinematics.actuator_deflections, (q,), (qd,))
        return jnp.stack(
            [
                act.generalized_force(dr(t), x[k], xd[k])
                for k, (act, dr) in enumerate(zip(self.actuators, self.drives, strict=True))
            ]
        )

    def aero_loads(self, q, qd, z=None):
        """Per-wing aerodynamic ``(force_W, moment_W)`` [N], [N m], each (n_wings, 3)."""
        motions = self.wing_motions(q, qd)
        zs = self._aero_split(z)
        fs, ms = [], []
        for i, wing in enumerate(self.wings):
            if wing.aero is None:
                f, m = jnp.zeros(3), jnp.zeros(3)
            elif aero_states(wing.aero):
                f, m = wing.aero.loads(motions[i], zs[i])
            else:
                f, m = wing.aero.loads(motions[i])
            fs.append(f)
            ms.append(m)
        return jnp.stack(fs), jnp.stack(ms)

    def generalized_forces(self, t, q, qd, z=None):
        """``Q(t, q, q̇)`` [N m per rad, N per m], shape (n,)."""
        x_of_q = self.kinematics.actuator_deflections
        _, pull = jax.vjp(x_of_q, q)
        (Q,) = pull(self.actuator_forces(t, q, qd))
        _, moments = self.aero_loads(q, qd, z)
        _, pull_w = jax.vjp(lambda v: self.angular_velocities(q, v), qd)
        (Qa,) = pull_w(moments)
        return Q + Qa

    # -- equations of motion -------------------------------------------------------------
    def _split(self, y):
        if self.n_aero_states == 0:
            n = y.shape[-1] // 2
            return y[..., :n], y[..., n:]
        n = len(self.coordinate_names)
        return y[..., :n], y[..., n : 2 * n]

    def _states(self, y):
        """The internal aerodynamic states z of ``y`` (shape (n_aero_states,))."""
        return y[..., y.shape[-1] - self.n_aero_states :]

    def _aero_split(self, z):
        out, k = [], 0
        for w in self.wings:
            n = aero_states(w.aero)
            out.append(None if z is None or n == 0 else z[k : k + n])
            k += n
        return out

    @property
    def _has_actuator_inertia(self) -> bool:
        return (
            any(getattr(a, "has_inertia", False) for a in self.actuators)
            or self.kinematics.input_inertia() is not None
        )

    def _air(self, i, phi, psi):
        """Wing i's :class:`~wingbeat.aero.added_mass.AddedMass` at (φ, ψ) [rad], or None."""
        return added_mass_of(self.wings[i].aero, phi, psi)

    @property
    def has_added_mass(self) -> bool:
        """True if any wing's aerodynamics carries added mass (the air's kinetic energy is
        then part of :meth:`kinetic_energy` and of the mass matrix)."""
        return any(self._air(i, 0.0, 0.0) is not None for i in range(len(self.wings)))

    def _inertia_with_air(self, i, phi, psi):
        """Wing i's inertia tensor plus its added inertia, wing axes [kg m²]."""
        air = self._air(i, phi, psi)
        inertia = self.wings[i].inertia_W
        return inertia if air is None else inertia + air.inertia_W

    def added_mass_loads_S(self, q, qd, qdd):
        """The air's load on each wing, ``(force_S [N], moment_S [N m])`` each (n_wings, 3),
        in its stroke frame about the W origin: ``−d/dt(R_SW P_W)`` and ``−d/dt(R_SW H_W)``
        with the air's impulses of :mod:`wingbeat.aero.added_mass` (zeros without added
        mass), at ``(q, q̇, q̈)``; where the added inertia depends on the wing's angles, the
        moment also has Lagrange's ``∂T_a/∂(φ, ψ)`` (so its power is ``−dT_a/dt``)."""
        n = len(self.wings)

        def impulses(z, zd):
            a, ad = self.wing_rates(z, zd)
            out = []
            for i in range(n):
                air = self._air(i, a[i, 0], a[i, 1])
                if air is None:
                    out.append(jnp.zeros((2, 3)))
                    continue
                w = angular_velocity_W(a[i, 0], a[i, 1], ad[i, 0], ad[i, 1])
                R = stroke_rotation(a[i, 0], a[i, 1])
                out.append(jnp.stack([R @ (air.impulse_W @ w), R @ (air.inertia_W @ w)]))
            return jnp.stack(out)

        rates = jax.jvp(impulses, (q, qd), (qd, qdd))[1]
        # Lagrange's equations: an added inertia that depends on the wing's angles (the
        # correlated wings' sin²α(φ)) also loads the wing by ∂T_a/∂(φ, ψ) at fixed ω, a
        # moment about z_S (φ) and about the hinge R_SW x_W (ψ); zero for a constant I_a
        a, ad = self.wing_rates(q, qd)
        extra = []
        for i in range(n):
            if self._air(i, a[i, 0], a[i, 1]) is None:
                extra.append(jnp.zeros(3))
                continue
            w = angular_velocity_W(a[i, 0], a[i, 1], ad[i, 0], ad[i, 1])
            g = jax.grad(lambda b, i=i, w=w: 0.5 * w @ self._air(i, b[0], b[1]).inertia_W @ w)(a[i])
            hinge_S = stroke_rotation(a[i, 0], a[i, 1])[:, 0]
            extra.append(g[0] * jnp.array([0.0, 0.0, 1.0]) + g[1] * hinge_S)
        return -rates[:, 0], -rates[:, 1] + jnp.stack(extra)

    def _angles_flat(self, q):
        a = self.kinematics.wing_angles(q).reshape(-1)
        if self._has_actuator_inertia:
            a = jnp.concatenate([a, self.kinematics.actuator_deflections(q)])
        return a

    def _wing_kinetic(self, a, ad):
        """``T`` in the wing angles ``a = (φ_0, ψ_0, φ_1, ψ_1, …[, x_k…])`` and their rates [J]."""
        t = 0.0
        for i in range(len(self.wings)):
            w = angular_velocity_W(a[2 * i], a[2 * i + 1], ad[2 * i], ad[2 * i + 1])
            t = t + 0.5 * w @ self._inertia_with_air(i, a[2 * i], a[2 * i + 1]) @ w
        if self._has_actuator_inertia:
            n = 2 * len(self.wings)
            x, xd = a[n:], ad[n:]
            for k, act in enumerate(self.actuators):
                t = t + act.kinetic_energy(x[k], xd[k])
            J = self.kinematics.input_inertia()
            if J is not None:
                t = t + 0.5 * jnp.sum(J * xd**2)
        return t

    def _wing_mass(self, a, ad):
        """Mass matrix of :meth:`_wing_kinetic`: block i is ``Jᵢᵀ Iᵢ Jᵢ``, ``Jᵢ = ∂ωᵢ/∂ȧᵢ``
        (then the actuators' own inertia on their deflections)."""
        blocks = []
        for i in range(len(self.wings)):
            J = angular_velocity_jacobian(a[2 * i], a[2 * i + 1])
            blocks.append(J.T @ self._inertia_with_air(i, a[2 * i], a[2 * i + 1]) @ J)
        if self._has_actuator_inertia:
            n = 2 * len(self.wings)
            x, xd = a[n:], ad[n:]
            m = jnp.stack(
                [
                    jax.grad(jax.grad(lambda v, k=k, act=act: act.kinetic_energy(x[k], v)))(xd[k])
                    for k, act in enumerate(self.actuators)
                ]
            )
            J_in = self.kinematics.input_inertia()
            blocks.append(jnp.diag(m + (0.0 if J_in is None else J_in)))
        return jax.scipy.linalg.block_diag(*blocks)

    def _mass_and_bias(self, q, qd):
        # T(q, q̇) = T̃(a, ȧ) through the wing angles a = h(q): second derivatives of the
        # cheap T̃ instead of T (lagrange.mapped_terms; the same equations, ~5x faster)
        M, bias = lagrange.mapped_terms(
            self._angles_flat, self._wing_kinetic, q, qd, mass=self._wing_mass
        )
        return M, bias + jax.grad(self.potential_energy)(q)

    def mass_matrix(self, q):
        """``M(q)`` [kg m² / kg], shape (n, n)."""
        return self._mass_and_bias(q, jnp.zeros_like(q))[0]

    def solve_accelerations(self, t, q, qd, z=None):
        """``(q̈, λ)``: accelerations and constraint multipliers (λ empty if unconstrained)."""
        M, bias = self._mass_and_bias(q, qd)
        rhs = self.generalized_forces(t, q, qd, z) - bias
        if self.constraint is None:
            return jnp.linalg.solve(M, rhs), jnp.zeros(0)
        g = self.constraint(q)
        G = jax.jacfwd(self.constraint)(q)
        gd = G @ qd
        # Ġ q̇ = d/dq (G q̇) · q̇
        gdd_bias = jax.jvp(lambda z: jax.jacfwd(self.constraint)(z) @ qd, (q,), (qd,))[1]
        beta = self.baumgarte
        gamma = -gdd_bias - 2 * beta * gd - beta**2 * g
        m = g.shape[0]
        K = jnp.block([[M, -G.T], [G, jnp.zeros((m, m))]])
        sol = jnp.linalg.solve(K, jnp.concatenate([rhs, gamma]))
        return sol[: q.shape[0]], sol[q.shape[0] :]

    def vector_field(self, t, y, args=None):
        """``ẏ = (q̇, q̈, ż)`` for state ``y = (q, q̇, z)``; diffrax signature."""
        q, qd = self._split(y)
        if self.n_aero_states == 0:
            qdd, _ = self.solve_accelerations(t, q, qd)
            return jnp.concatenate([qd, qdd])
        z = self._states(y)
        qdd, _ = self.solve_accelerations(t, q, qd, z)
        motions = self.wing_motions(q, qd)
        zd = [
            w.aero.state_rate(motions[i], zi)
            for i, (w, zi) in enumerate(zip(self.wings, self._aero_split(z), strict=True))
            if zi is not None
        ]
        return jnp.concatenate([qd, qdd, *zd])

    # -- the system protocol -------------------------------------------------------------
    @property
    def autonomous(self) -> bool:
        """True if every drive is constant (no forcing period): the period is solved for."""
        return all(d.period is None for d in self.drives)

    @property
    def period(self):
        """Forcing period [s] (of the first periodic drive), or None if autonomous."""
        periods = [d.period for d in self.drives if d.period is not None]
        return periods[0] if periods else None

    @property
    def shift(self):
        """``y(T) − y(0)`` of a periodic orbit [SI], shape (m,): ``2π`` on an advancing crank
        angle, 0 elsewhere (zeros for a forced system)."""
        m = len(self.state_names)
        adv = self.kinematics.advancing
        out = np.zeros(m)
        if adv is not None and self.autonomous:
            out[adv[0]] = adv[1]
        return out

    def initial_state(self):
        """Where solvers start [SI]: at rest, except an advancing crank, which starts at its
        actuator's no-load speed (``speed_guess``) so the motor is not stalled."""
        n = len(self.coordinate_names)
        y = jnp.zeros(len(self.state_names))
        adv = self.kinematics.advancing
        if adv is not None and hasattr(self.actuators[0], "speed_guess"):
            y = y.at[n + adv[0]].set(self.actuators[0].speed_guess(self.drives[0](0.0)))
        return y

    def period_guess(self):
        """A first estimate of the period [s]: the forcing period, or one crank turn at the
        actuator's no-load speed for an autonomous system with an advancing angle."""
        if not self.autonomous:
            return self.period
        adv = self.kinematics.advancing
        if adv is None or not hasattr(self.actuators[0], "speed_guess"):
            raise ValueError("an autonomous system needs an advancing coordinate and a speed guess")
        return adv[1] / self.actuators[0].speed_guess(self.drives[0](0.0))

    def outputs(self, t, y):
        """Named quantities at state ``y`` for studies and reports (SI): ``phi``, ``psi``,
        ``phi_dot``, ``psi_dot`` (n_wings,), ``aero_moment_S`` (n_wings, 3) about the
        shoulder in stroke axes (with added mass, the air's inertial moment included),
        ``aero_stroke_torque`` (n_wings,) — the resisting torque
        about the stroke axis, signed like φ̇ — and each actuator's own outputs (prefixed
        ``actuator_k_`` when there are several)."""
        q, qd = self._split(y)
        z = self._states(y) if self.n_aero_states else None
        a, ad = self.wing_rates(q, qd)
        _, m_W = self.aero_loads(q, qd, z)
        R = jax.vmap(stroke_rotation)(a[:, 0], a[:, 1])
        m_S = jnp.einsum("wij,wj->wi", R, m_W)
        if self.has_added_mass:
            m_S = m_S + self.added_mass_loads_S(q, qd, self.solve_accelerations(t, q, qd, z)[0])[1]
        out = {"phi": a[:, 0], "psi": a[:, 1], "phi_dot": ad[:, 0], "psi_dot": ad[:, 1],
               "aero_moment_S": m_S, "aero_stroke_torque": -m_S[:, 2]}  # fmt: skip
        x, xd = jax.jvp(self.kinematics.actuator_deflections, (q,), (qd,))
        for k, (act, dr) in enumerate(zip(self.actuators, self.drives, strict=True)):
            prefix = f"actuator_{k}_" if len(self.actuators) > 1 else ""
            for key, v in act.outputs(dr(t), x[k], xd[k]).items():
                out[prefix + key] = v
        return out

    def power_balance(self, t, y):
        """Instantaneous powers [W] at state ``y``: ``actuator`` (work of the actuator forces,
        ``Σ F_k ẋ_k``), ``aero`` (work of the aerodynamic moments, ≤ 0 for a dissipative
        model; the added mass, conservative, is not in it) and ``stored`` (``dT/dt + dV/dt``,
        with the kinetic energy of the air the wings carry). On a solution of the equations of motion
        ``actuator + aero = stored`` holds exactly (the constraint forces do no work)."""
        q, qd = self._split(y)
        z = self._states(y) if self.n_aero_states else None
        qdd, _ = self.solve_accelerations(t, q, qd, z)
        x, xd = jax.jvp(self.kinematics.actuator_deflections, (q,), (qd,))
        p_act = jnp.sum(self.actuator_forces(t, q, qd) * xd)
        _, m_W = self.aero_loads(q, qd, z)
        p_aero = jnp.sum(m_W * self.angular_velocities(q, qd))
        e = lambda qq, vv: self.kinetic_energy(qq, vv) + self.potential_energy(qq)  # noqa: E731
        p_stored = jax.jvp(e, (q, qd), (qd, qdd))[1]
        return {"actuator": p_act, "aero": p_aero, "stored": p_stored}

    # -- loads on the airframe -----------------------------------------------------------
    def body_loads(self, t, y):
        """Loads of the wings on the airframe, body axes (x_B fore, y_B left, z_B up).

        Returns a dict of arrays: ``force_B`` and ``torque_B`` (n_wings, 3) — total
        (aerodynamic + inertial reaction) load of each wing on the airframe, torque
        about the shoulder (common origin; shoulder offset neglected) [N], [N m];
        ``aero_force_B``, ``aero_torque_B`` — the aerodynamic parts (with added mass,
        the air's inertial load included); ``multiplier``
        — constraint loads λ. Inertial reaction: ``−dH/dt`` and ``−m a_cm`` of each
        wing, with ``H = R I ω`` about the wing-frame origin.
        """
        q, qd = self._split(y)
        z = self._states(y) if self.n_aero_states else None
        qdd, lam = self.solve_accelerations(t, q, qd, z)
        f_W, m_W = self.aero_loads(q, qd, z)
        if self.has_added_mass:
            air_f, air_m = self.added_mass_loads_S(q, qd, qdd)
        out = {k: [] for k in ("force_B", "torque_B", "aero_force_B", "aero_torque_B")}
        for i, wing in enumerate(self.wings):

            def rot(z, i=i):
                a = self.kinematics.wing_angles(z)
                return stroke_rotation(a[i, 0], a[i, 1])

            def momentum(z, zd, i=i, wing=wing):
                R = rot(z)
                w = self.angular_velocities(z, zd)[i]
                return R @ (wing.inertia_W @ w)

            def com_velocity(z, zd, wing=wing):
                return jax.jvp(lambda u: rot(u) @ wing.center_W, (z,), (zd,))[1]

            R = rot(q)
            h_dot = jax.jvp(momentum, (q, qd), (qd, qdd))[1]
            a_cm = jax.jvp(com_velocity, (q, qd), (qd, qdd))[1]
            aero_f, aero_m = R @ f_W[i], R @ m_W[i]
            if self.has_added_mass:
                aero_f, aero_m = aero_f + air_f[i], aero_m + air_m[i]
            force_S = aero_f - wing.mass * a_cm
            torque_S = aero_m - h_dot
            right = jnp.asarray(R_BS_RIGHT)
            mirror = self.sides[i] < 0
            for key, v, pseudo in (
                ("force_B", force_S, False),
                ("torque_B", torque_S, True),
                ("aero_force_B", aero_f, False),
                ("aero_torque_B", aero_m, True),
            ):
                vb = right @ v
                if mirror:
                    vb = jnp.asarray(MIRROR_Y) @ vb * (-1.0 if pseudo else 1.0)
                out[key].append(vb)
        res = {k: jnp.stack(v) for k, v in out.items()}
        res["multiplier"] = lam
        return res
