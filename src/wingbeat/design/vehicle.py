"""Composable vehicle designs: component tables → one :class:`~wingbeat.dynamics.flapping.FlappingSystem`.

A vehicle design file has no ``meta.kind``; it is a set of component tables, each with
a ``type`` (registries in :mod:`wingbeat.design.components`)::

    [meta]          name, description
    [actuator]      type = "dc-motor" | "linear-piezo"
    [drive]         type = "dc-supply" | "sinusoid"
    [transmission]  type = "crank-slider" | "balance-bar-differential" | "hybrid-four-bar"
    [wings]         type = "rectangular-plate" | "inertia-table", with [wings.rotation]
                    type = "passive" | "fixed" | "correlated"
    [aerodynamics]  type = "stroke-torque" | "passive-rotation" | "stroke-plane"
    [solver]        transient_periods, samples_per_period, rtol
    [notes]         free text

:func:`resolve` validates the combination (the actuator's output must match the
transmission's input, the aerodynamics must suit the wings' rotation, the linkage must
assemble) and builds the system; every problem names its key. Whether the vehicle is
forced or autonomous follows from the drive. ``docs/examples/`` has two such designs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from pydantic import Field

from wingbeat.design.components import ACTUATORS, AERODYNAMICS, DRIVES, TRANSMISSIONS, WINGS, one_of
from wingbeat.design.fields import PositiveFloat, Strict
from wingbeat.design.kind import is_vehicle
from wingbeat.dynamics.flapping import FlappingSystem
from wingbeat.errors import AssemblyError, DesignError, WingbeatError

__all__ = ["ResolvedVehicle", "VehicleDesign", "build_system", "is_vehicle", "resolve"]


class Meta(Strict):
    """``[meta]``: what the design is."""

    name: str = "design"
    description: str = ""


class SolverTable(Strict):
    """``[solver]``: periodic steady-state settings.

    ``transient_periods`` whole periods (of the drive, or of the first period estimate
    for an autonomous vehicle) are integrated before shooting; ``samples_per_period``
    samples of the steady cycle are kept; ``rtol`` is the integrator's relative tolerance.
    """

    transient_periods: int = Field(default=20, ge=1, le=2000)
    samples_per_period: int = Field(default=201, ge=21, le=5001)
    rtol: PositiveFloat = 1e-9


class VehicleDesign(Strict):
    """A complete composable design, units resolved to SI."""

    meta: Meta = Meta()
    actuator: one_of(ACTUATORS)
    drive: one_of(DRIVES)
    transmission: one_of(TRANSMISSIONS)
    wings: one_of(WINGS)
    aerodynamics: one_of(AERODYNAMICS)
    solver: SolverTable = SolverTable()
    notes: dict[str, str] = Field(default_factory=dict)


@dataclass(frozen=True)
class ResolvedVehicle:
    """A validated composable design and the system built from it.

    Attributes
    ----------
    design : VehicleDesign
    system : FlappingSystem
    source : str
    """

    design: VehicleDesign
    system: FlappingSystem
    source: str
    kind: ClassVar[str] = "vehicle"

    def describe(self) -> str:
        """One-line description for ``wingbeat check``."""
        d = self.design
        how = "autonomous" if self.system.autonomous else f"forced at {d.drive.frequency:g} Hz"
        return (
            f"{d.actuator.type} → {d.transmission.type} → {d.wings.type} "
            f"({d.wings.rotation.type} rotation, {d.aerodynamics.type}); {how}; "
            f"{len(self.system.coordinate_names)} coordinates"
        )


def build_system(design: VehicleDesign) -> FlappingSystem:
    """The numerical system of a validated design (DesignError / AssemblyError naming the key).

    The actuator drives the transmission's input; the transmission carries two mirrored
    wings (left, right); each wing gets the aerodynamic model; the drive feeds the actuator.
    """
    act_t, tr_t, wings_t, aero_t = (
        design.actuator,
        design.transmission,
        design.wings,
        design.aerodynamics,
    )
    if act_t.output != tr_t.input:
        raise DesignError(
            "actuator.type", act_t.type,
            f"has a {act_t.output} output; a {tr_t.type} transmission needs a {tr_t.input} input",
            "a rotary actuator (dc-motor) for a crank-slider, a linear one (linear-piezo) for "
            "the differential and four-bar linkages",
        )  # fmt: skip
    passive = wings_t.rotation.coordinates
    if not passive and not tr_t.rotation_coordinates_optional:
        raise DesignError(
            "wings.rotation.type", wings_t.rotation.type,
            f"the {tr_t.type} model carries passively rotating wings", '"passive"',
        )  # fmt: skip
    aero = aero_t.build(wings_t, key="aerodynamics")
    if wings_t.type == "inertia-table":
        wing = wings_t.build(aero, aero_t.air_density, key="wings")
    else:
        wing = wings_t.build(aero, key="wings")
    kin = tr_t.kinematics(passive, key="transmission")
    try:
        actuator = act_t.build()
    except WingbeatError as err:  # a gear train's own message carries its key path
        raise DesignError("actuator", None, str(err)) from None
    return FlappingSystem(
        kinematics=kin,
        wings=(wing, wing),
        flexure_stiffness=tr_t.flexure_stiffness(key="transmission"),
        actuators=(actuator,),
        drives=(design.drive.build(),),
        constraint=tr_t.constraint(kin),
    )


def resolve(design: VehicleDesign, source: str) -> ResolvedVehicle:
    """Check the combination and build the system (raises DesignError / AssemblyError)."""
    try:
        system = build_system(design)
    except AssemblyError:
        raise
    return ResolvedVehicle(design, system, source)
