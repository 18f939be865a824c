"""``[actuator]`` tables. Each builds an actuator of the force-law + path protocol
(``generalized_force``, ``potential``, ``kinetic_energy``, ``outputs``) and says whether
its output is ``rotary`` (a shaft angle) or ``linear`` (a tip displacement), which a
transmission's input must match."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field, model_validator

from wingbeat.actuators.dc_motor import DCMotor, GearedMotor
from wingbeat.actuators.piezo import LinearPiezoActuator
from wingbeat.design.fields import PositiveFloat, Quantity, Strict
from wingbeat.mechanisms.gears import GearTrain


class DCMotorTable(Strict):
    """``type = "dc-motor"``: a brushed DC motor (inductance neglected) behind a gear train.

    Give the gear train as ``[actuator.gear_train]`` (tooth counts and topology, see
    :class:`~wingbeat.mechanisms.gears.GearTrain`) or a plain ``gear_ratio``.
    """

    type: Literal["dc-motor"]
    model: str = ""
    torque_constant: Quantity("torque_constant", gt=0)
    resistance: Quantity("resistance", gt=0)
    rotor_inertia: Quantity("moment_of_inertia", ge=0)
    viscous_friction: Quantity("rotational_damping", ge=0) = "0 N*m*s/rad"
    gear_ratio: PositiveFloat | None = None
    gear_train: dict[str, Any] | None = None
    rationale: str = ""

    output: ClassVar[str] = "rotary"

    @model_validator(mode="after")
    def _one_gearing(self):
        if (self.gear_ratio is None) == (self.gear_train is None):
            raise ValueError("give gear_ratio or a [actuator.gear_train] table (one of them)")
        return self

    def train(self) -> GearTrain | None:
        """The gear train of ``[actuator.gear_train]`` (None if a plain ``gear_ratio`` is given)."""
        if self.gear_train is None:
            return None
        return GearTrain.from_dict(self.gear_train, key="actuator.gear_train")

    def ratio(self) -> float:
        """Overall gear ratio N_g [-] (motor speed / output speed)."""
        return self.gear_ratio if self.gear_ratio is not None else self.train().ratio

    def build(self) -> GearedMotor:
        """The numerical actuator on the output shaft."""
        motor = DCMotor(self.torque_constant, self.resistance, self.rotor_inertia,
                        self.viscous_friction)  # fmt: skip
        return GearedMotor(motor, self.ratio())


class LinearPiezoTable(Strict):
    """``type = "linear-piezo"``: a piezo bender's first bending mode — a grounded spring in
    parallel with a voltage-proportional force (``force_amplitude`` at ``at_voltage_amplitude``)."""

    type: Literal["linear-piezo"]
    stiffness: Quantity("stiffness", gt=0)
    force_amplitude: Quantity("force", gt=0)
    at_voltage_amplitude: Quantity("voltage", gt=0) = "100 V"
    bias_force: Quantity("force") = "0 N"
    rationale: str = Field(default="")

    output: ClassVar[str] = "linear"

    def build(self) -> LinearPiezoActuator:
        """The numerical actuator on its tip displacement."""
        return LinearPiezoActuator.from_force_amplitude(
            self.stiffness, self.force_amplitude, self.at_voltage_amplitude, self.bias_force
        )
