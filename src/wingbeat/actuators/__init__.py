"""Actuators: brushed DC motor, piezoelectric bending actuators, servo with backlash."""

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
from wingbeat.actuators.dc_motor import DCMotor
from wingbeat.actuators.piezo import (
    BendingActuator,
    Layer,
    LinearPiezoActuator,
    sinusoidal_voltage,
)
from wingbeat.actuators.servo import (
    BacklashServo,
    ServoInertia,
    backlash_torque,
    dead_zone,
    dead_zone_energy,
)

__all__ = [
    "BacklashServo",
    "BendingActuator",
    "DCMotor",
    "Layer",
    "LinearPiezoActuator",
    "ServoInertia",
    "backlash_torque",
    "dead_zone",
    "dead_zone_energy",
    "sinusoidal_voltage",
]
