"""Brushed DC motor with inductance neglected (Rayman, Jawad & Vejdani, eqs. 5–7).

Mechanical: ``J_m θ̈_m + B_m θ̇_m = τ_m − τ_ext``; electrical:
``v − R_m i = k_m θ̇_m``; torque ``τ_m = k_m i``. With a gear ratio
``θ_m = N_g θ`` the motor contributes ``½ N_g² J_m θ̇²`` of kinetic energy and
the generalised force ``N_g (k_m i − B_m N_g θ̇)`` on the output coordinate θ.
"""

from __future__ import annotations

import math

import equinox as eqx

from wingbeat.errors import ParameterError


class DCMotor(eqx.Module):
    """Permanent-magnet brushed DC motor.

    Parameters
    ----------
    torque_constant : float
        k_m [N m/A] (equal to the back-EMF constant in V s/rad).
    resistance : float
        Terminal resistance R_m [Ω].
    rotor_inertia : float
        J_m [kg m²], including anything rigidly on the motor shaft (pinion).
    viscous_friction : float
        B_m [N m s/rad], ≥ 0.
    """

    torque_constant: float
    resistance: float
    rotor_inertia: float
    viscous_friction: float = 0.0

    def __check_init__(self):
        checks = {
            "torque_constant": (self.torque_constant, False),
            "resistance": (self.resistance, False),
            "rotor_inertia": (self.rotor_inertia, True),
            "viscous_friction": (self.viscous_friction, True),
        }
        for name, (value, allow_zero) in checks.items():
            try:
                v = float(value)
            except TypeError:  # traced: validated at the boundary
                return
            bad = not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero)
            if bad:
                allowed = "a finite value ≥ 0" if allow_zero else "a finite value > 0"
                raise ParameterError(f"{name}", value, "invalid motor constant", allowed)

    def current(self, voltage, speed):
        """Armature current i = (v − k_m ω_m)/R_m [A] at ``voltage`` [V], shaft ``speed`` [rad/s]."""
        return (voltage - self.torque_constant * speed) / self.resistance

    def electromagnetic_torque(self, voltage, speed):
        """τ_m = k_m i [N m]."""
        return self.torque_constant * self.current(voltage, speed)

    def shaft_torque(self, voltage, speed):
        """Torque delivered past viscous friction, k_m i − B_m ω_m [N m] (before rotor inertia)."""
        return self.electromagnetic_torque(voltage, speed) - self.viscous_friction * speed

    def no_load_speed(self, voltage):
        """Steady speed with no external load, k_m v / (k_m² + B_m R_m) [rad/s]."""
        k = self.torque_constant
        return k * voltage / (k**2 + self.viscous_friction * self.resistance)

    def stall_torque(self, voltage):
        """Torque at zero speed, k_m v / R_m [N m]."""
        return self.torque_constant * voltage / self.resistance

    def effective_damping(self):
        """Electrical plus viscous damping B_m + k_m²/R_m [N m s/rad], the bracket of eq. (7)."""
        return self.viscous_friction + self.torque_constant**2 / self.resistance


class GearedMotor(eqx.Module):
    """A :class:`DCMotor` behind a gear train of ratio ``N_g`` (motor speed / output speed).

    The actuator protocol on the output coordinate θ [rad]: kinetic energy
    ``½ N_g² J_m θ̇²``, no potential, generalised force ``N_g (k_m i − B_m N_g θ̇)``
    with ``i = (v − k_m N_g θ̇)/R_m`` at supply voltage ``v`` [V].

    Parameters
    ----------
    motor : DCMotor
    gear_ratio : float
        N_g [-], > 0.
    """

    motor: DCMotor
    gear_ratio: float
    has_inertia = True

    def kinetic_energy(self, x, x_dot):
        """Rotor kinetic energy reflected to the output shaft [J]."""
        return 0.5 * self.gear_ratio**2 * self.motor.rotor_inertia * x_dot**2

    def potential(self, x):
        """No stored energy [J]."""
        return 0.0 * x

    def generalized_force(self, u, x, x_dot):
        """Torque on the output shaft past friction [N m] at supply voltage ``u`` [V]."""
        return self.gear_ratio * self.motor.shaft_torque(u, self.gear_ratio * x_dot)

    def outputs(self, u, x, x_dot):
        """Named quantities for reports: current [A], electromagnetic motor torque [N m],
        motor speed [rad/s], electrical power in [W]."""
        speed = self.gear_ratio * x_dot
        i = self.motor.current(u, speed)
        return {
            "current": i,
            "motor_torque": self.motor.electromagnetic_torque(u, speed),
            "motor_speed": speed,
            "electrical_power": u * i,
        }

    def speed_guess(self, u):
        """Output speed with no load [rad/s] at supply voltage ``u`` (a start for solvers)."""
        return self.motor.no_load_speed(u) / self.gear_ratio
