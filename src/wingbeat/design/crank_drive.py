"""Design-file schema of a motor-driven crank-slider flapper (``kind = "crank-drive"``).

Every table forbids unknown keys; every physical value is a string with units
(``"1.75 cm"``) resolved to SI on validation. See ``docs/design-files.md`` for
the full key reference and ``wingbeat/cases/apparatus.toml`` for an example.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import jax.numpy as jnp
from pydantic import Field, model_validator

from wingbeat.actuators.dc_motor import DCMotor
from wingbeat.aero.coefficients import COEFFICIENT_MODELS
from wingbeat.aero.quasi_steady import RectangularWingAero, StripWingAero
from wingbeat.design.fields import PositiveFloat, Quantity, Strict
from wingbeat.dynamics.crank_drive import CrankDrive
from wingbeat.errors import AssemblyError, DesignError
from wingbeat.geometry import Rectangular
from wingbeat.mechanisms.crank_slider import CrankSlider
from wingbeat.mechanisms.gears import GearTrain
from wingbeat.structures import Material, material


class Meta(Strict):
    """``[meta]``: what the design is."""

    kind: Literal["crank-drive"]
    name: str = "design"
    description: str = ""


class CrankSliderTable(Strict):
    """``[mechanism]``: crank-slider dimensions (paper Fig. 5)."""

    type: Literal["crank-slider"] = "crank-slider"
    a: Quantity("length", gt=0)
    crank_radius: Quantity("length", gt=0)
    rod_length: Quantity("length", gt=0)
    h0: Quantity("length") | None = None


class MotorTable(Strict):
    """``[motor]``: brushed DC motor constants (inductance neglected)."""

    model: str = ""
    torque_constant: Quantity("torque_constant", gt=0)
    resistance: Quantity("resistance", gt=0)
    rotor_inertia: Quantity("moment_of_inertia", ge=0)
    viscous_friction: Quantity("rotational_damping", ge=0) = "0 N*m*s/rad"
    rationale: str = ""


class WingTable(Strict):
    """``[wing]``: one of the (identical) wings; a flat rectangular sheet from the stroke axis."""

    planform: Literal["rectangular"] = "rectangular"
    span: Quantity("length", gt=0)
    chord: Quantity("length", gt=0)
    thickness: Quantity("length", gt=0)
    material: str
    count: int = Field(default=2, ge=1, le=2)
    mass: Quantity("mass", gt=0) | None = None
    extra_inertia: Quantity("moment_of_inertia", ge=0) = "0 kg*m**2"


class AeroTable(Strict):
    """``[aero]``: quasi-steady aerodynamics of each wing."""

    method: Literal["closed-form", "strip"] = "closed-form"
    coefficients: Literal["normal-sine", "dickinson1999", "wang2004", "whitney-wood2010"] = (
        "normal-sine"
    )
    a_N: PositiveFloat = 3.4
    air_density: Quantity("density", gt=0) = "1.225 kg/m**3"
    free_stream: Quantity("velocity", ge=0) = "0 m/s"
    strips: int = Field(default=64, ge=4, le=4096)

    @model_validator(mode="after")
    def _closed_form_needs_normal_sine(self):
        if self.method == "closed-form" and self.coefficients != "normal-sine":
            raise ValueError(
                "the closed-form torque exists only for coefficients = 'normal-sine'; "
                "use method = 'strip' for other coefficient models"
            )
        return self


class OperatingTable(Strict):
    """``[operating]``: the operating point."""

    voltage: Quantity("voltage", gt=0)


class CrankTable(Strict):
    """``[crank]``: crank and gear inertia referred to the crank shaft."""

    inertia: Quantity("moment_of_inertia", ge=0) = "0 kg*m**2"


class GearStudy(Strict):
    """``[studies.gear_ratio]``: flapping frequency over gear ratio × voltage (paper Fig. 8)."""

    ratios: list[PositiveFloat] = Field(min_length=2)
    voltages: list[Quantity("voltage", gt=0)] = Field(min_length=1)
    target_frequency: Quantity("frequency", gt=0)
    target_voltage: Quantity("voltage", gt=0)


class PhasePortraitStudy(Strict):
    """``[studies.phase_portraits]``: kinematic phase portraits over l0/a × R/a (Fig. 6)."""

    rod_ratios: list[PositiveFloat] = Field(min_length=1)
    crank_ratios: list[PositiveFloat] = Field(min_length=1)
    smoothness_limit: PositiveFloat = 2.0


class AeroTorqueStudy(Strict):
    """``[studies.aero_torque]``: torque over one cycle at a fixed frequency (Fig. 11)."""

    flap_frequency: Quantity("frequency", gt=0)
    free_streams: list[Quantity("velocity", ge=0)] = Field(min_length=1)


class StrengthStudy(Strict):
    """``[studies.strength]``: wing-sheet root stress under the largest aerodynamic torque."""

    required_safety_factor: PositiveFloat = 1.0


class TransientStudy(Strict):
    """``[studies.transient]``: start-up from rest under constant voltage (Figs. 9, 17)."""

    duration: Quantity("time", gt=0)


class Studies(Strict):
    """``[studies]``: optional trade studies run with the design."""

    gear_ratio: GearStudy | None = None
    phase_portraits: PhasePortraitStudy | None = None
    aero_torque: AeroTorqueStudy | None = None
    strength: StrengthStudy | None = None
    transient: TransientStudy | None = None


class CrankDriveDesign(Strict):
    """A complete crank-drive design, units resolved to SI.

    ``gear_train`` is the raw table; :func:`wingbeat.design.load.load_design`
    turns it into a :class:`~wingbeat.mechanisms.gears.GearTrain`.
    """

    meta: Meta
    mechanism: CrankSliderTable
    gear_train: dict[str, Any]
    motor: MotorTable
    wing: WingTable
    aero: AeroTable = AeroTable()
    operating: OperatingTable
    crank: CrankTable = CrankTable()
    studies: Studies = Studies()
    notes: dict[str, str] = Field(default_factory=dict)


@dataclass(frozen=True)
class ResolvedCrankDrive:
    """A validated crank-drive design with its derived objects (all SI).

    Attributes
    ----------
    design : CrankDriveDesign
        The validated tables.
    gear_train : GearTrain
    material : Material
        Wing-sheet material.
    mechanism : CrankSlider
    source : str
        Where the design came from (path or case name).
    """

    kind: ClassVar[str] = "crank-drive"
    design: CrankDriveDesign
    gear_train: GearTrain
    material: Material
    mechanism: CrankSlider
    source: str

    @property
    def gear_ratio(self) -> float:
        """Overall gear ratio N_g [-] from the gear topology."""
        return self.gear_train.ratio

    def describe(self) -> str:
        """One-line description for ``wingbeat check``."""
        return f"gear ratio {self.gear_ratio:g}, {self.design.operating.voltage:g} V"


def resolve(design: CrankDriveDesign, source: str) -> ResolvedCrankDrive:
    """Build the gear train, material and crank-slider (AssemblyError if it cannot assemble)."""
    gear_train = GearTrain.from_dict(design.gear_train, key="gear_train")
    try:
        mat = material(design.wing.material)
    except DesignError as err:
        raise DesignError("wing.material", err.value, err.problem, err.allowed) from None
    try:
        mech = CrankSlider(
            a=design.mechanism.a,
            crank_radius=design.mechanism.crank_radius,
            rod_length=design.mechanism.rod_length,
            h0=design.mechanism.h0,
        )
    except AssemblyError as err:
        raise AssemblyError(f"mechanism.rod_length: {err}") from None
    return ResolvedCrankDrive(design, gear_train, mat, mech, source)


def wing_planform(resolved: ResolvedCrankDrive) -> Rectangular:
    """The wing planform of a crank-drive design (root on the stroke axis)."""
    w = resolved.design.wing
    return Rectangular(span=w.span, chord=w.chord)


def wing_inertia(resolved: ResolvedCrankDrive) -> float:
    """One wing's inertia about its stroke axis (y_W through the root) [kg m²].

    The sheet's own inertia (areal density = material density × thickness, or
    the given ``wing.mass`` spread uniformly) plus ``wing.extra_inertia``.
    """
    w = resolved.design.wing
    plan = wing_planform(resolved)
    if w.mass is not None:
        props = plan.mass_properties(mass=w.mass, thickness=w.thickness)
    else:
        props = plan.mass_properties(
            areal_density=resolved.material.density * w.thickness, thickness=w.thickness
        )
    return props.about_axis([0.0, 1.0, 0.0]) + w.extra_inertia


def build_crank_drive(
    resolved: ResolvedCrankDrive,
    gear_ratio: float | None = None,
    voltage: float | None = None,
    free_stream: float | None = None,
) -> CrankDrive:
    """Numerical model of a resolved design; optional overrides for trade studies.

    Parameters
    ----------
    resolved : ResolvedCrankDrive
    gear_ratio : float, optional
        N_g [-] instead of the gear train's.
    voltage : float, optional
        Motor voltage [V] instead of ``operating.voltage``.
    free_stream : float, optional
        In-plane free stream [m/s] instead of ``aero.free_stream``.
    """
    d = resolved.design
    v_inf = d.aero.free_stream if free_stream is None else free_stream
    if d.aero.method == "closed-form":
        aero = RectangularWingAero(
            span=d.wing.span,
            chord=d.wing.chord,
            a_N=d.aero.a_N,
            v_inf=v_inf,
            rho=d.aero.air_density,
        )
    else:
        r, c, w = wing_planform(resolved).span_nodes(d.aero.strips)
        coeffs = COEFFICIENT_MODELS[d.aero.coefficients]
        coeffs = coeffs(a_N=d.aero.a_N) if d.aero.coefficients == "normal-sine" else coeffs()
        aero = StripWingAero(
            r=jnp.asarray(r), c=jnp.asarray(c), w=jnp.asarray(w), coefficients=coeffs,
            v_inf=v_inf, rho=d.aero.air_density,
        )  # fmt: skip
    m = d.motor
    return CrankDrive(
        mechanism=resolved.mechanism,
        motor=DCMotor(m.torque_constant, m.resistance, m.rotor_inertia, m.viscous_friction),
        gear_ratio=resolved.gear_ratio if gear_ratio is None else gear_ratio,
        wing_inertia=wing_inertia(resolved),
        aero=aero,
        voltage=d.operating.voltage if voltage is None else voltage,
        crank_inertia=d.crank.inertia,
        n_wings=d.wing.count,
    )
