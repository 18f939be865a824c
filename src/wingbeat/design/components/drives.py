"""``[drive]`` tables: the signal that drives the actuator.

A constant signal (``dc-supply``) makes the vehicle autonomous (its period is solved
for); a periodic one (``sinusoid``) makes it forced (the period is the drive's). A
``prescribed-stroke`` drive is kinematic: the flapping mechanism imposes the stroke, and
the actuator (a servo) only holds the wings' pitch where the drive's twist commands put it.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import field_validator

from wingbeat.design.fields import Quantity, Strict
from wingbeat.dynamics.flapping import ConstantVoltage, SinusoidalVoltage


class DCSupplyTable(Strict):
    """``type = "dc-supply"``: a constant voltage [V]."""

    type: Literal["dc-supply"]
    voltage: Quantity("voltage")

    def build(self) -> ConstantVoltage:
        """The numerical drive."""
        return ConstantVoltage(self.voltage)


class SinusoidTable(Strict):
    """``type = "sinusoid"``: ``offset + amplitude sin(2π f t + phase)`` [V]."""

    type: Literal["sinusoid"]
    amplitude: Quantity("voltage", gt=0)
    frequency: Quantity("frequency", gt=0)
    offset: Quantity("voltage") = "0 V"
    phase: Quantity("angle") = "0 deg"

    def build(self) -> SinusoidalVoltage:
        """The numerical drive."""
        return SinusoidalVoltage(self.amplitude, self.frequency, self.offset, self.phase)


class PrescribedStrokeTable(Strict):
    """``type = "prescribed-stroke"``: the stroke ``φ(t) = amplitude · sin(2π f t)`` of
    both wings, imposed by the flapping mechanism (Choi's string drive), and the wing-root
    twist each servo is commanded to hold (``twist_left``, ``twist_right``: the main-shaft
    twist, mirror-symmetric when equal)."""

    type: Literal["prescribed-stroke"]
    amplitude: Quantity("angle", gt=0)
    frequency: Quantity("frequency", gt=0)
    twist_left: Quantity("angle") = "0 deg"
    twist_right: Quantity("angle") = "0 deg"

    prescribes_stroke: ClassVar[bool] = True

    @field_validator("amplitude")
    @classmethod
    def _at_most_a_quarter_turn(cls, value):
        if value > np.pi / 2 + 1e-12:
            raise ValueError("is the half stroke (±): at most 90 deg")
        return value

    def build(self):
        """The numerical stroke (:class:`~wingbeat.dynamics.prescribed_stroke.SinusoidalStroke`)."""
        from wingbeat.dynamics.prescribed_stroke import SinusoidalStroke

        return SinusoidalStroke(self.amplitude, self.frequency)
