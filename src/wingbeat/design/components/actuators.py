"""``[actuator]`` tables. Each builds an actuator of the force-law + path protocol
(``generalized_force``, ``potential``, ``kinetic_energy``, ``outputs``) and says whether
its output is ``rotary`` (a shaft angle) or ``linear`` (a tip displacement), which a
transmission's input must match."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from wingbeat.actuators.dc_motor import DCMotor, GearedMotor
from wingbeat.actuators.piezo import BendingActuator, LinearPiezoActuator
from wingbeat.actuators.servo import BacklashServo
from wingbeat.design.fields import NonNegativeFloat, PositiveFloat, Quantity, Strict
from wingbeat.errors import under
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


class UnimorphTable(Strict):
    """``type = "unimorph"``: a piezo plate (e.g. PZN-PT) bonded on a passive substrate
    (e.g. steel), lumped to its first bending mode at the tip — the tip stiffness and the
    blocked force per volt of :meth:`~wingbeat.actuators.piezo.BendingActuator.unimorph`
    (Euler-Bernoulli laminate; ``extension_length`` is a rigid extension beyond the active
    length). The drive voltage is across the piezo; ``d31`` [m/V] is negative for a field
    along the poling. The densities (optional) give the bender's mass for the record; the
    lumped model neglects the actuator's inertia, as ``linear-piezo`` does."""

    type: Literal["unimorph"]
    piezo_thickness: Quantity("length", gt=0)
    piezo_modulus: Quantity("pressure", gt=0)
    d31: Quantity("piezoelectric_coefficient")
    substrate_thickness: Quantity("length", gt=0)
    substrate_modulus: Quantity("pressure", gt=0)
    length: Quantity("length", gt=0)
    width: Quantity("length", gt=0)
    extension_length: Quantity("length", ge=0) = "0 m"
    piezo_density: Quantity("density", gt=0) | None = None
    substrate_density: Quantity("density", gt=0) | None = None
    bias_force: Quantity("force") = "0 N"
    rationale: str = ""

    output: ClassVar[str] = "linear"

    @field_validator("d31")
    @classmethod
    def _nonzero(cls, value):
        if value == 0:
            raise ValueError("must be non-zero (a piezo that does not strain cannot drive)")
        return value

    def bender(self) -> BendingActuator:
        """The laminated bender (errors at ``actuator.<key>``)."""
        with under("actuator"):
            return BendingActuator.unimorph(
                self.piezo_thickness, self.piezo_modulus, self.d31, self.substrate_thickness,
                self.substrate_modulus, self.length, self.width, self.extension_length,
                piezo_density=self.piezo_density, substrate_density=self.substrate_density,
            )  # fmt: skip

    def build(self) -> LinearPiezoActuator:
        """The numerical actuator on its tip displacement."""
        with under("actuator"):
            return LinearPiezoActuator.from_bending_actuator(self.bender(), self.bias_force)


class ServoTable(Strict):
    """``type = "servo"``: a position-controlled servo with gearbox free play at its output
    (:class:`~wingbeat.actuators.servo.BacklashServo`). Its output is a commanded shaft
    angle (``rotary-position``): it holds a linkage where the drive's command puts it
    rather than pushing a coordinate with a force, so it drives position-input
    transmissions (``tec-linkage``).

    ``bandwidth`` and ``damping_ratio`` set the position loop on ``output_inertia``;
    ``torque_limit`` saturates it (smoothly); ``angle_range`` is the half travel (±);
    ``backlash`` the half-width of the gearbox free play (0 for none) — it must be
    narrower than the range; ``contact_stiffness`` and ``contact_damping`` the gear
    contact outside the free play; ``smoothing`` the regularisation width of the dead zone
    (default: 2 % of the backlash, or 1e-4 rad without backlash, where the law is linear).
    """

    type: Literal["servo"]
    model: str = ""
    output_inertia: Quantity("moment_of_inertia", gt=0)
    bandwidth: Quantity("frequency", gt=0)
    damping_ratio: NonNegativeFloat = 0.7
    torque_limit: Quantity("torque", gt=0)
    angle_range: Quantity("angle", gt=0) = "60 deg"
    backlash: Quantity("angle", ge=0) = "0 deg"
    contact_stiffness: Quantity("rotational_stiffness", gt=0) = "1 N*m/rad"
    contact_damping: Quantity("rotational_damping", ge=0) = "0 N*m*s/rad"
    smoothing: Quantity("angle", gt=0) | None = None
    rationale: str = ""

    output: ClassVar[str] = "rotary-position"

    @field_validator("angle_range")
    @classmethod
    def _half_travel(cls, value):
        if value > np.pi:
            raise ValueError("angle_range is the half travel (±): at most 180 deg")
        return value

    @field_validator("backlash")
    @classmethod
    def _band_inside_range(cls, value, info):
        rng = info.data.get("angle_range")
        if rng is not None and value >= rng:
            raise ValueError(
                f"is free play wider than the servo range ±{np.degrees(rng):g} deg; it must "
                "be narrower"
            )
        return value

    @field_validator("smoothing")
    @classmethod
    def _narrower_than_the_band(cls, value, info):
        band = info.data.get("backlash")
        if value is not None and band is not None and band > 0 and value > band / 2:
            raise ValueError(
                f"would round the ±{np.degrees(band):g} deg free play away; it must be at most "
                "half the backlash (default 2 % of it)"
            )
        return value

    def build(self) -> BacklashServo:
        """The numerical servo."""
        eps = self.smoothing
        if eps is None:  # 2 % of the band; a tiny width without free play (law linear then)
            eps = 0.02 * self.backlash if self.backlash > 0 else 1e-4
        return BacklashServo(
            output_inertia=self.output_inertia, bandwidth=self.bandwidth,
            damping_ratio=self.damping_ratio, torque_limit=self.torque_limit,
            angle_range=self.angle_range, backlash=self.backlash,
            contact_stiffness=self.contact_stiffness, contact_damping=self.contact_damping,
            smoothing=eps,
        )  # fmt: skip
