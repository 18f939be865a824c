"""``[drive]`` tables: the signal that drives the actuator.

A constant signal (``dc-supply``) makes the vehicle autonomous (its period is solved
for); a periodic one (``sinusoid``, ``spar-sinusoids``) makes it forced (the period is the
drive's). A transmission with several actuator inputs (``mfi-thorax``: four) gets one
signal per input: ``build_inputs(inputs)`` where a drive has it (``spar-sinusoids``),
else the one signal of ``build()`` on every input. A
``prescribed-stroke`` drive is kinematic: the flapping mechanism imposes the stroke, and
the actuator (a servo) only holds the wings' pitch where the drive's twist commands put it.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import field_validator

from wingbeat.design.fields import Quantity, Strict
from wingbeat.dynamics.flapping import ConstantVoltage, SinusoidalVoltage
from wingbeat.errors import DesignError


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


class SparSinusoidsTable(Strict):
    """``type = "spar-sinusoids"``: one sinusoid per spar actuator of a thorax with leading
    and lagging spars (``mfi-thorax``), ``offset + amplitude sin(2π f t ∓ spar_phase/2)``
    [V]: the lagging spar's voltage leads the leading spar's by ``spar_phase`` (the same on
    both wings). In phase (0 deg) the spars flap the wing without rotating it; the wing's
    rotation comes from their phase difference."""

    type: Literal["spar-sinusoids"]
    amplitude: Quantity("voltage", gt=0)
    frequency: Quantity("frequency", gt=0)
    offset: Quantity("voltage") = "0 V"
    spar_phase: Quantity("angle") = "0 deg"

    def build_inputs(self, inputs: tuple[str, ...]) -> tuple[SinusoidalVoltage, ...]:
        """One signal per transmission input (names ``leading_*`` / ``lagging_*``;
        DesignError at ``drive.type`` for a transmission without such spars)."""
        half = 0.5 * self.spar_phase
        out = []
        for name in inputs:
            sign = {"leading": -1.0, "lagging": 1.0}.get(name.split("_")[0])
            if sign is None:
                raise DesignError("drive.type", self.type,
                                  "drives leading and lagging spars; this transmission has "
                                  f"none (its input: {name})",
                                  'a thorax with spars ("mfi-thorax"), or a "sinusoid" drive')  # fmt: skip
            out.append(SinusoidalVoltage(self.amplitude, self.frequency, self.offset, sign * half))
        return tuple(out)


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
