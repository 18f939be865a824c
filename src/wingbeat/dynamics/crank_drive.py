"""One-degree-of-freedom motor → gear train → crank-slider → wings model.

The system of Rayman, Jawad & Vejdani (eqs. 8–10). Coordinate: crank angle θ
[rad]; state ``y = (θ, θ̇)``. Kinetic energy

``T(θ, θ̇) = ½ (N_g² J_m + J_c) θ̇² + n_w · ½ I_w (∂φ/∂θ · θ̇)²``

(motor rotor reflected through the gears, crank inertia, and ``n_w`` wings of
inertia ``I_w`` about the stroke axis). ``D(θ)`` and ``C(θ, θ̇)θ̇`` come from
:mod:`wingbeat.dynamics.lagrange` by autodiff of ``T``. Generalised forces:
the motor ``N_g (k_m i − B_m N_g θ̇)`` with ``i = (v − k_m N_g θ̇)/R_m``, and the
aerodynamics ``−n_w τ_aero(φ̇) ∂φ/∂θ``, where ``τ_aero`` is the resisting torque
(signed like φ̇; the paper writes ``+2 Q_aero`` with the aerodynamic moment).
Gravity is neglected, as in the paper.

Functions are pure; every method broadcasts over leading batch axes of the state
through ``jnp.vectorize``.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from wingbeat.actuators.dc_motor import DCMotor
from wingbeat.dynamics import lagrange
from wingbeat.mechanisms.crank_slider import CrankSlider
from wingbeat.programs import stored_jit


class CrankDrive(eqx.Module):
    """Motor-driven crank-slider flapper (a numerical model: arrays only, SI units).

    Parameters
    ----------
    mechanism : CrankSlider
        Linkage geometry.
    motor : DCMotor
        Motor constants.
    gear_ratio : float
        N_g = motor speed / crank speed [-].
    wing_inertia : float
        Inertia of one wing (with its gripper) about the stroke axis [kg m²].
    aero : module with ``resisting_torque(phi_dot)``
        Aerodynamic model of one wing (e.g. ``RectangularWingAero``).
    voltage : float
        Constant motor voltage [V].
    crank_inertia : float
        Inertia of the crank and gears, referred to the crank shaft [kg m²].
    n_wings : int
        Number of identical wings driven by the pin (2 for the apparatus).
    """

    mechanism: CrankSlider
    motor: DCMotor
    gear_ratio: float
    wing_inertia: float
    aero: eqx.Module
    voltage: float
    crank_inertia: float = 0.0
    n_wings: int = eqx.field(static=True, default=2)

    # -- energy ----------------------------------------------------------------------------
    def reflected_inertia(self):
        """Constant part of D: N_g² J_m + J_c [kg m²]."""
        return self.gear_ratio**2 * self.motor.rotor_inertia + self.crank_inertia

    def kinetic_energy(self, theta, theta_dot):
        """Kinetic energy T [J] at crank angle ``theta`` [rad] and rate ``theta_dot`` [rad/s]."""
        phi_dot = self.mechanism.dphi_dtheta(theta) * theta_dot
        return 0.5 * self.reflected_inertia() * theta_dot**2 + self.n_wings * 0.5 * (
            self.wing_inertia * phi_dot**2
        )

    def _T_vec(self, q, qd):
        return self.kinetic_energy(q[0], qd[0])

    def generalized_inertia(self, theta):
        """D(θ) = ∂²T/∂θ̇² [kg m²], by autodiff."""
        f = lambda t: lagrange.mass_matrix(self._T_vec, t[None], jnp.zeros(1))[0, 0]  # noqa: E731
        return jnp.vectorize(f)(jnp.asarray(theta, dtype=float))

    # -- loads -----------------------------------------------------------------------------
    def motor_speed(self, theta_dot):
        """Motor shaft speed N_g θ̇ [rad/s]."""
        return self.gear_ratio * theta_dot

    def current(self, theta_dot):
        """Motor current [A]."""
        return self.motor.current(self.voltage, self.motor_speed(theta_dot))

    def motor_torque(self, theta_dot):
        """Electromagnetic motor torque k_m i [N m]."""
        return self.motor.electromagnetic_torque(self.voltage, self.motor_speed(theta_dot))

    def wing_rate(self, theta, theta_dot):
        """Flapping rate φ̇ [rad/s]."""
        return self.mechanism.dphi_dtheta(theta) * theta_dot

    def aero_torque(self, theta, theta_dot):
        """Resisting aerodynamic torque of one wing about its stroke axis [N m]."""
        return self.aero.resisting_torque(self.wing_rate(theta, theta_dot))

    def generalized_force(self, theta, theta_dot):
        """Total generalised force on θ: motor through the gears minus the wings' drag [N m]."""
        motor = self.gear_ratio * self.motor.shaft_torque(self.voltage, self.motor_speed(theta_dot))
        aero = (
            -self.n_wings * self.aero_torque(theta, theta_dot) * self.mechanism.dphi_dtheta(theta)
        )
        return motor + aero

    # -- equations of motion ---------------------------------------------------------------
    def acceleration(self, theta, theta_dot):
        """Crank angular acceleration θ̈ [rad/s²] from the Euler–Lagrange equation."""
        return jnp.vectorize(lambda t, td: _acceleration(self, t, td))(
            jnp.asarray(theta, dtype=float), jnp.asarray(theta_dot, dtype=float)
        )

    def vector_field(self, t, y, args=None):
        """Time-domain right-hand side ``dy/dt`` for ``y = (θ, θ̇)`` (diffrax signature)."""
        return jnp.stack([y[1], self.acceleration(y[0], y[1])])

    def angle_field(self, theta, z, args=None):
        """Right-hand side in the crank angle: ``z = (t, θ̇)``, ``dz/dθ = (1/θ̇, θ̈/θ̇)``.

        Valid while the crank turns forward (θ̇ > 0); one crank turn is θ ∈ [θ0, θ0 + 2π].
        """
        omega = z[1]
        return jnp.stack([1.0 / omega, self.acceleration(theta, omega) / omega])

    # -- the system protocol (what solvers read) --------------------------------------------
    coordinate_names = ("theta",)
    state_names = ("theta", "theta_dot")
    autonomous = True
    period = None

    @property
    def shift(self):
        """``y(T) − y(0)`` of the periodic orbit: one crank turn."""
        return jnp.array([2 * jnp.pi, 0.0])

    def initial_state(self):
        """Crank at θ = 0 turning at the motor's no-load speed [rad, rad/s]."""
        return jnp.stack(
            [0.0 * self.voltage, self.motor.no_load_speed(self.voltage) / self.gear_ratio]
        )

    def period_guess(self):
        """One crank turn at no-load speed [s]."""
        return 2 * jnp.pi / self.initial_state()[1]

    def outputs(self, t, y):
        """Named quantities at state ``y`` (SI), keyed as :meth:`FlappingSystem.outputs`."""
        theta, rate = y[0], y[1]
        return {
            "phi": self.mechanism.phi(theta),
            "phi_dot": self.wing_rate(theta, rate),
            "aero_stroke_torque": self.aero_torque(theta, rate),
            "current": self.current(rate),
            "motor_torque": self.motor_torque(rate),
            "motor_speed": self.motor_speed(rate),
        }

    # -- power bookkeeping (for checks and reports) ----------------------------------------
    def power_terms(self, theta, theta_dot):
        """Instantaneous powers [W]: a dict-free tuple
        ``(electrical_in, joule_loss, friction_loss, aero_loss, stored_rate)``.

        ``electrical_in = joule_loss + friction_loss + aero_loss + stored_rate``
        holds exactly for solutions of the equations of motion, where
        ``stored_rate = dT/dt``.
        """
        i = self.current(theta_dot)
        wm = self.motor_speed(theta_dot)
        p_in = self.voltage * i
        p_joule = i**2 * self.motor.resistance
        p_fric = self.motor.viscous_friction * wm**2
        p_aero = (
            self.n_wings * self.aero_torque(theta, theta_dot) * self.wing_rate(theta, theta_dot)
        )
        theta_ddot = self.acceleration(theta, theta_dot)

        def energy_rate(t, td, tdd):
            gT = jax.grad(self.kinetic_energy, argnums=(0, 1))(t, td)
            return gT[0] * td + gT[1] * tdd

        p_stored = jnp.vectorize(energy_rate)(theta, theta_dot, theta_ddot)
        return p_in, p_joule, p_fric, p_aero, p_stored


@stored_jit
def _acceleration(drive: CrankDrive, theta, theta_dot):
    """θ̈ [rad/s²] at one scalar state: jitted, so that the nested autodiff of the
    Euler–Lagrange equation is traced once per model structure and reused by every
    integration, tangent pass and batch that calls it (issue 13)."""
    q, qd = theta[None], theta_dot[None]
    Q = drive.generalized_force(theta, theta_dot)[None]
    return lagrange.accelerations(drive._T_vec, None, q, qd, Q)[0]
