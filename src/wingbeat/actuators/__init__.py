"""Actuators: brushed DC motor and piezoelectric bending actuators."""

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
from wingbeat.actuators.dc_motor import DCMotor
from wingbeat.actuators.piezo import (
    BendingActuator,
    Layer,
    LinearPiezoActuator,
    sinusoidal_voltage,
)

__all__ = [
    "BendingActuator",
    "DCMotor",
    "Layer",
    "LinearPiezoActuator",
    "sinusoidal_voltage",
]
