"""``[drive]`` tables: the signal that drives the actuator.

A constant signal (``dc-supply``) makes the vehicle autonomous (its period is solved
for); a periodic one (``sinusoid``) makes it forced (the period is the drive's).
"""

from __future__ import annotations

from typing import Literal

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
