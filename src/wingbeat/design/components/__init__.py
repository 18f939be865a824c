"""Component tables of a composable design file, one module per family.

A vehicle design (``docs/design-files.md``, *Composable designs*) is a set of component
tables, each with a ``type`` that selects its schema:

- ``[actuator]`` — :data:`ACTUATORS` (:mod:`.actuators`)
- ``[drive]`` — :data:`DRIVES` (:mod:`.drives`)
- ``[transmission]`` — :data:`TRANSMISSIONS` (:mod:`.transmissions`)
- ``[wings]`` — :data:`WINGS` (:mod:`.wings`), with ``[wings.rotation]`` —
  :data:`ROTATIONS` (and, for a ``left-right`` pair, ``[wings.left]`` / ``[wings.right]``)
- ``[aerodynamics]`` — :data:`AERODYNAMICS` (:mod:`.aerodynamics`)

Each registry below is the one place a type is added: write its table class (a
pydantic model with ``type: Literal["name"]`` and a ``build`` method returning the
numerical component) in the family's module and add one line here. Each table is
validated on its own (units resolved to SI, unknown keys are errors); compatibility
between components (a linear actuator on a rotary transmission, an aerodynamic model
that needs a rotation the wings do not have) is checked by
:func:`wingbeat.design.vehicle.resolve`, which names the key.
"""

from __future__ import annotations

from typing import Annotated, Union

from pydantic import Field

from wingbeat.design.components import actuators, aerodynamics, drives, transmissions, wings

ACTUATORS = {
    "dc-motor": actuators.DCMotorTable,
    "linear-piezo": actuators.LinearPiezoTable,
    "servo": actuators.ServoTable,
    "unimorph": actuators.UnimorphTable,
}
DRIVES = {
    "dc-supply": drives.DCSupplyTable,
    "sinusoid": drives.SinusoidTable,
    "prescribed-stroke": drives.PrescribedStrokeTable,
    "spar-sinusoids": drives.SparSinusoidsTable,
}
TRANSMISSIONS = {
    "crank-slider": transmissions.CrankSliderTable,
    "balance-bar-differential": transmissions.BalanceBarTable,
    "hybrid-four-bar": transmissions.HybridFourBarTable,
    "tec-linkage": transmissions.TECLinkageTable,
    "mfi-thorax": transmissions.MFIThoraxTable,
}
WINGS = {
    "rectangular-plate": wings.RectangularPlateTable,
    "inertia-table": wings.InertiaTableWing,
    "left-right": wings.WingPairTable,
}
ROTATIONS = wings.ROTATIONS  # registered next to the wing tables, which embed them
AERODYNAMICS = {
    "stroke-torque": aerodynamics.StrokeTorqueTable,
    "passive-rotation": aerodynamics.PassiveRotationTable,
    "stroke-plane": aerodynamics.StrokePlaneTable,
}

FAMILIES = {
    "actuator": ACTUATORS,
    "drive": DRIVES,
    "transmission": TRANSMISSIONS,
    "wings": WINGS,
    "wings.rotation": ROTATIONS,
    "wings.left": wings.GEOMETRIES,
    "wings.right": wings.GEOMETRIES,
    "aerodynamics": AERODYNAMICS,
}
"""Table key -> registry, for error messages and documentation."""


def one_of(registry: dict):
    """The pydantic type of a family's table: the registered tables, chosen by ``type``."""
    return Annotated[Union[tuple(registry.values())], Field(discriminator="type")]  # noqa: UP007
