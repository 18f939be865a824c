"""Design-file schema of a hybrid power-control flapper (``kind = "hybrid-actuator"``).

One power bimorph (δ1, a force source in parallel with a spring) drives two wings
through the hybrid four-bar transmission
(:class:`~wingbeat.mechanisms.hybrid_transmission.HybridTransmission`); a control
bimorph sets δ2 quasi-statically. Two wing models are built from the same tables:
the paper's correlated-rotation model (:class:`~wingbeat.dynamics.hybrid.CorrelatedFlappingSystem`)
and the passive-rotation comparison (:class:`~wingbeat.dynamics.flapping.FlappingSystem`
on :class:`~wingbeat.dynamics.hybrid.HybridKinematics`).

Every table forbids unknown keys; physical values are strings with units. See
``docs/design-files.md`` and ``wingbeat/cases/hybrid_actuator.toml``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

import jax.numpy as jnp
import numpy as np
from pydantic import BeforeValidator, Field, model_validator

from wingbeat.actuators.piezo import LinearPiezoActuator
from wingbeat.aero.coefficients import COEFFICIENT_MODELS
from wingbeat.aero.correlated import RotationCorrelation, StrokePlaneAero
from wingbeat.aero.passive import LinearCenterOfPressure, LumpedPassiveAero, PassiveAeroIntegrals
from wingbeat.design.components.wings import check_angles_of_attack, kinematic_or_angle
from wingbeat.design.fields import PositiveFloat, Quantity, Strict
from wingbeat.dynamics.flapping import FlappingSystem, SinusoidalVoltage, Wing
from wingbeat.dynamics.hybrid import CorrelatedFlappingSystem, HybridKinematics
from wingbeat.errors import DesignError
from wingbeat.geometry import Rectangular
from wingbeat.mechanisms.hybrid_transmission import HybridTransmission

__all__ = [
    "HybridActuatorDesign",
    "ResolvedHybridActuator",
    "build_correlated_system",
    "build_passive_system",
    "resolve",
]


class Meta(Strict):
    """``[meta]``: what the design is."""

    kind: Literal["hybrid-actuator"]
    name: str = "design"
    description: str = ""


class TransmissionTable(Strict):
    """``[transmission]``: link lengths of the hybrid four-bar (the paper's Fig. 2c)."""

    L1: Quantity("length", gt=0)
    L2: Quantity("length", gt=0)
    L3: Quantity("length", gt=0)
    L4: Quantity("length", gt=0)


class KinematicsTable(Strict):
    """``[kinematics]``: the kinematic study (δ1 a displacement source, Fig. 5)."""

    delta1_amplitude: Quantity("length", gt=0)
    delta2_min: Quantity("length")
    delta2_max: Quantity("length")
    points: int = Field(default=31, ge=2, le=2001)

    @model_validator(mode="after")
    def _ordered(self):
        if not self.delta2_max > self.delta2_min:
            raise ValueError("delta2_max must be greater than delta2_min")
        return self


class ActuatorTable(Strict):
    """``[actuator]``: the power bimorph, a spring in parallel with a sinusoidal force.

    The drive is ``F(t) = force_amplitude · sin(2π f t)``; the voltage only labels it.
    """

    stiffness: Quantity("stiffness", gt=0)
    force_amplitude: Quantity("force", gt=0)
    at_voltage_amplitude: Quantity("voltage", gt=0) = "100 V"


class DriveTable(Strict):
    """``[drive]``: the frequency × control-position study."""

    frequency: Quantity("frequency", gt=0)
    frequency_min: Quantity("frequency", gt=0)
    frequency_max: Quantity("frequency", gt=0)
    frequency_points: int = Field(default=21, ge=2, le=401)
    delta2: list[Quantity("length")] = Field(min_length=1)

    @model_validator(mode="after")
    def _ordered(self):
        if not self.frequency_max > self.frequency_min:
            raise ValueError("frequency_max must be greater than frequency_min")
        return self


class WingTable(Strict):
    """``[wing]``: a flat rectangular wing, root on the stroke axis, plus tracking markers.

    Markers are point masses on the leading edge (the hinge line) at ``marker_radii``.
    """

    span: Quantity("length", gt=0)
    chord: Quantity("length", gt=0)
    mass: Quantity("mass", gt=0)
    marker_mass: Quantity("mass", ge=0) = "0 kg"
    marker_radii: list[Quantity("length", gt=0)] = Field(default_factory=list)

    @model_validator(mode="after")
    def _markers_on_wing(self):
        for r in self.marker_radii:
            if r > self.span:
                raise ValueError(f"marker radius {r * 1e3:g} mm lies beyond the span")
        return self


_KinematicOrAngle = Annotated[float | None, BeforeValidator(kinematic_or_angle)]


class RotationTable(Strict):
    """``[rotation]``: the correlation α(φ) and the passive-hinge comparison."""

    mid_stroke_angle_of_attack: Quantity("angle", gt=0) = "45 deg"
    end_stroke_angle_of_attack: Quantity("angle", gt=0) = "90 deg"
    reference_amplitude: _KinematicOrAngle = "kinematic"
    passive_hinge_stiffness: Quantity("rotational_stiffness", gt=0)
    passive: bool = True

    @model_validator(mode="after")
    def _range(self):
        check_angles_of_attack(self)
        return self


class AeroTable(Strict):
    """``[aero]``: quasi-steady coefficients and air density."""

    coefficients: Literal["dickinson1999", "wang2004", "whitney-wood2010"] = "whitney-wood2010"
    air_density: Quantity("density", gt=0) = "1.225 kg/m**3"
    rotational_damping: float = Field(default=5.0, ge=0)


class BodyTable(Strict):
    """``[body]``: airframe inertia about the yaw axis (x_B)."""

    yaw_inertia: Quantity("moment_of_inertia", gt=0)


class SolverTable(Strict):
    """``[solver]``: periodic steady-state settings."""

    transient_periods: int = Field(default=10, ge=0, le=2000)
    samples_per_period: int = Field(default=201, ge=21, le=5001)
    rtol: PositiveFloat = 1e-8


class HybridActuatorDesign(Strict):
    """A complete hybrid-actuator design, units resolved to SI."""

    meta: Meta
    transmission: TransmissionTable
    kinematics: KinematicsTable
    actuator: ActuatorTable
    drive: DriveTable
    wing: WingTable
    rotation: RotationTable
    aero: AeroTable = AeroTable()
    body: BodyTable
    solver: SolverTable = SolverTable()
    notes: dict[str, str] = Field(default_factory=dict)


@dataclass(frozen=True)
class ResolvedHybridActuator:
    """A validated hybrid-actuator design with derived objects (SI).

    Attributes
    ----------
    design : HybridActuatorDesign
    transmission : HybridTransmission
    reference_amplitude : float
        Φ_ref of the rotation correlation [rad] (resolved from "kinematic").
    source : str
    """

    kind: ClassVar[str] = "hybrid-actuator"
    design: HybridActuatorDesign
    transmission: HybridTransmission
    reference_amplitude: float
    source: str

    def describe(self) -> str:
        """One-line description for ``wingbeat check``."""
        d = self.design
        ratio = float(self.transmission.transmission_ratios(0.0, 0.0)[0])
        return (
            f"transmission ratio {ratio:.0f} rad/m at neutral, "
            f"{d.drive.frequency_min:g}-{d.drive.frequency_max:g} Hz x "
            f"{len(d.drive.delta2)} control positions"
        )

    @property
    def frequencies(self) -> np.ndarray:
        """Drive frequencies of the sweep [Hz]."""
        d = self.design.drive
        return np.linspace(d.frequency_min, d.frequency_max, d.frequency_points)

    @property
    def delta2_values(self) -> np.ndarray:
        """Control positions of the sweep [m], sorted."""
        return np.array(sorted(self.design.drive.delta2))


def resolve(design: HybridActuatorDesign, source: str) -> ResolvedHybridActuator:
    """Build the transmission and check it assembles over the studied inputs."""
    t = design.transmission
    tr = HybridTransmission(t.L1, t.L2, t.L3, t.L4)
    k = design.kinematics
    d2 = [k.delta2_min, k.delta2_max, *design.drive.delta2]
    tr.check_assembly(
        (-k.delta1_amplitude, k.delta1_amplitude), (min(d2), max(d2)), key="transmission"
    )
    ref = design.rotation.reference_amplitude
    if ref is None:  # "kinematic": half the neutral kinematic stroke at δ1 = ±A
        ref = 0.5 * float(tr.stroke_totals(k.delta1_amplitude, 0.0)[0])
    if design.wing.marker_mass > 0 and not design.wing.marker_radii:
        raise DesignError(
            "wing.marker_radii", [], "marker_mass is set but no marker positions are given",
            'a list of radii, e.g. ["7 mm", "13 mm"]',
        )  # fmt: skip
    return ResolvedHybridActuator(design, tr, float(ref), source)


def _planform(d: HybridActuatorDesign) -> Rectangular:
    return Rectangular(span=d.wing.span, chord=d.wing.chord)


def marker_inertia(d: HybridActuatorDesign, marker_mass: float | None = None) -> float:
    """Markers' moment of inertia about the stroke axis ``m Σ r_k²`` [kg m²]."""
    m = d.wing.marker_mass if marker_mass is None else marker_mass
    return float(m * sum(r**2 for r in d.wing.marker_radii))


def stroke_inertia(d: HybridActuatorDesign, marker_mass: float | None = None) -> float:
    """Wing + markers moment of inertia about the stroke axis [kg m²]."""
    bare = _planform(d).mass_properties(mass=d.wing.mass).inertia_W[1, 1]
    return float(bare) + marker_inertia(d, marker_mass)


def _actuator(d: HybridActuatorDesign, force_amplitude: float | None):
    a = d.actuator
    f = a.force_amplitude if force_amplitude is None else force_amplitude
    return LinearPiezoActuator.from_force_amplitude(a.stiffness, f, a.at_voltage_amplitude)


def build_correlated_system(
    resolved: ResolvedHybridActuator,
    frequency: float,
    delta2: float,
    force_amplitude: float | None = None,
    marker_mass: float | None = None,
    aero: bool = True,
) -> CorrelatedFlappingSystem:
    """The paper's 1-DOF model at drive ``frequency`` [Hz] and control position ``delta2`` [m].

    ``force_amplitude`` [N] and ``marker_mass`` [kg] override the design (calibration);
    ``aero=False`` turns aerodynamics off (verification).
    """
    d = resolved.design
    coeffs = COEFFICIENT_MODELS[d.aero.coefficients]()
    wing_aero = StrokePlaneAero.from_planform(_planform(d), coeffs, d.aero.air_density)
    corr = RotationCorrelation(
        resolved.reference_amplitude,
        d.rotation.mid_stroke_angle_of_attack,
        d.rotation.end_stroke_angle_of_attack,
    )
    inertia = stroke_inertia(d, marker_mass)
    return CorrelatedFlappingSystem(
        kinematics=HybridKinematics(resolved.transmission, delta2),
        stroke_inertia=jnp.full(2, inertia),
        aero=(wing_aero, wing_aero) if aero else None,
        correlations=(corr, corr),
        actuator=_actuator(d, force_amplitude),
        drive=SinusoidalVoltage(d.actuator.at_voltage_amplitude, frequency),
    )


def build_passive_system(
    resolved: ResolvedHybridActuator,
    frequency: float,
    delta2: float,
    force_amplitude: float | None = None,
    marker_mass: float | None = None,
    aero: bool = True,
) -> FlappingSystem:
    """Passive-rotation comparison: ``q = (δ1, ψ_L, ψ_R)``, Whitney–Wood passive aero.

    The wing rotates about its leading edge on a hinge of ``rotation.passive_hinge_stiffness``;
    the markers sit on the hinge line (no rotational inertia).
    """
    d = resolved.design
    plan = _planform(d)
    props = plan.mass_properties(mass=d.wing.mass)
    m = d.wing.marker_mass if marker_mass is None else marker_mass
    extra = marker_inertia(d, m)
    inertia = np.asarray(props.inertia_W, dtype=float) + np.diag([0.0, extra, extra])
    total = d.wing.mass + m * len(d.wing.marker_radii)
    center = (
        d.wing.mass * np.asarray(props.center_W)
        + m * np.array([sum(d.wing.marker_radii), 0.0, 0.0])
    ) / total
    coeffs = COEFFICIENT_MODELS[d.aero.coefficients]()
    wing_aero = LumpedPassiveAero(
        PassiveAeroIntegrals.from_planform(plan),
        coeffs,
        LinearCenterOfPressure(),
        d.aero.rotational_damping,
        d.aero.air_density,
    )
    wing = Wing(
        inertia_W=jnp.asarray(inertia),
        mass=float(total),
        center_W=jnp.asarray(center),
        hinge_stiffness=d.rotation.passive_hinge_stiffness,
        aero=wing_aero if aero else None,
    )
    return FlappingSystem(
        kinematics=HybridKinematics(resolved.transmission, delta2, passive_rotation=True),
        wings=(wing, wing),
        flexure_stiffness=jnp.zeros(0),
        actuators=(_actuator(d, force_amplitude),),
        drives=(SinusoidalVoltage(d.actuator.at_voltage_amplitude, frequency),),
    )
