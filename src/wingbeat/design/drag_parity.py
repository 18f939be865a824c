"""Design-file schema of a piezo-driven differential flapper (``kind = "drag-parity"``).

One linear piezo actuator drives a balance-bar differential
(:class:`~wingbeat.mechanisms.differential.BalanceBarDifferential`) whose two outputs
are the stroke angles of two rigid wings on compliant hinges. ``[trials]`` pairs a
left and a right wing from ``[wings]`` (e.g. an uncut left wing with a cut right
wing); every trial is run with the differential free (PARITy) and locked
(``φ_L = φ_R`` by a Lagrange multiplier, the conventional baseline).

Every table forbids unknown keys; physical values are strings with units. See
``docs/design-files.md`` and ``wingbeat/cases/drag_parity.toml``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import jax.numpy as jnp
import numpy as np
from pydantic import Field

from wingbeat.actuators.piezo import LinearPiezoActuator
from wingbeat.aero.coefficients import COEFFICIENT_MODELS
from wingbeat.aero.passive import (
    LinearCenterOfPressure,
    LumpedPassiveAero,
    PassiveAeroIntegrals,
    equivalent_rectangle,
)
from wingbeat.design.components.transmissions import FlexureTable
from wingbeat.design.components.wings import inertia_tensor
from wingbeat.design.fields import PositiveFloat, Quantity, Strict
from wingbeat.dynamics.flapping import (
    DragParityKinematics,
    FlappingSystem,
    SinusoidalVoltage,
    StrokeLock,
    Wing,
)
from wingbeat.errors import DesignError
from wingbeat.mechanisms.differential import FLEXURE_NAMES, BalanceBarDifferential

__all__ = ["DragParityDesign", "ResolvedDragParity", "build_flapping_system", "resolve"]


class Meta(Strict):
    """``[meta]``: what the design is."""

    kind: Literal["drag-parity"]
    name: str = "design"
    description: str = ""


class DriveTable(Strict):
    """``[drive]``: sinusoidal actuator voltage ``offset + amplitude sin(2π f t)``."""

    voltage_amplitude: Quantity("voltage", gt=0)
    voltage_offset: Quantity("voltage") = "0 V"
    frequency: Quantity("frequency", gt=0)


class ActuatorTable(Strict):
    """``[actuator]``: lumped piezo bender (spring + voltage-proportional force)."""

    stiffness: Quantity("stiffness", gt=0)
    force_amplitude: Quantity("force", gt=0)
    at_voltage_amplitude: Quantity("voltage", gt=0)


class TransmissionTable(Strict):
    """``[transmission]``: balance-bar differential dimensions and flexures."""

    type: Literal["balance-bar-differential"] = "balance-bar-differential"
    crank_length: Quantity("length", gt=0)
    coupler_length: Quantity("length", gt=0)
    bar_half_length: Quantity("length", gt=0)
    flexure: FlexureTable


class HingeTable(Strict):
    """``[hinge]``: wing-hinge torsional stiffness (both wings)."""

    stiffness: Quantity("rotational_stiffness", gt=0)
    rest_angle: Quantity("angle") = "0 deg"


class AeroTable(Strict):
    """``[aero]``: passive-rotation quasi-steady model (Whitney & Wood family)."""

    coefficients: Literal["dickinson1999", "wang2004", "whitney-wood2010"] = "whitney-wood2010"
    rotational_damping: float = Field(default=5.0, ge=0)
    cop_slope: float = 0.82 / np.pi
    cop_offset: float = 0.05
    air_density: Quantity("density", gt=0) = "1.225 kg/m**3"
    enabled: bool = True


class WingTable(Strict):
    """``[wings.NAME]``: one wing's inertia (about the W origin) and aerodynamic moment coefficients.

    ``inertia_yy`` defaults to ``inertia_zz − inertia_xx`` (a flat plate).
    ``q_span`` = ½ρ∫c r³ dr, ``q_hinge`` = ½ρ∫c² r² dr, ``q_rotation`` = ½ρ∫∫y²|y| dy dr.
    ``mass`` and ``center`` default to those of the equivalent rectangle (see
    :func:`wingbeat.aero.passive.equivalent_rectangle`).
    """

    label: str = ""
    inertia_xx: Quantity("moment_of_inertia", gt=0)
    inertia_yy: Quantity("moment_of_inertia", gt=0) | None = None
    inertia_zz: Quantity("moment_of_inertia", gt=0)
    inertia_xy: Quantity("moment_of_inertia") = "0 kg*m**2"
    q_span: Quantity("moment_of_inertia", gt=0)
    q_hinge: Quantity("moment_of_inertia", gt=0)
    q_rotation: Quantity("moment_of_inertia", gt=0)
    mass: Quantity("mass", gt=0) | None = None


class TrialTable(Strict):
    """``[trials.NAME]``: which wings are on the left and the right."""

    label: str = ""
    left: str
    right: str


class SolverTable(Strict):
    """``[solver]``: periodic steady-state settings."""

    transient_periods: int = Field(default=40, ge=0, le=2000)
    samples_per_period: int = Field(default=201, ge=21, le=5001)
    rtol: PositiveFloat = 1e-9


class DragParityDesign(Strict):
    """A complete drag-parity design, units resolved to SI."""

    meta: Meta
    drive: DriveTable
    actuator: ActuatorTable
    transmission: TransmissionTable
    hinge: HingeTable
    aero: AeroTable = AeroTable()
    wings: dict[str, WingTable] = Field(min_length=1)
    trials: dict[str, TrialTable] = Field(min_length=1)
    solver: SolverTable = SolverTable()
    notes: dict[str, str] = Field(default_factory=dict)


@dataclass(frozen=True)
class ResolvedDragParity:
    """A validated drag-parity design with derived objects (SI).

    Attributes
    ----------
    design : DragParityDesign
    transmission : BalanceBarDifferential
    flexure_stiffness : float [N m/rad] (each of the seven transmission flexures)
    actuator : LinearPiezoActuator
    source : str
    """

    kind: ClassVar[str] = "drag-parity"
    design: DragParityDesign
    transmission: BalanceBarDifferential
    flexure_stiffness: float
    actuator: LinearPiezoActuator
    source: str

    def describe(self) -> str:
        """One-line description for ``wingbeat check``."""
        d = self.design
        return (
            f"transmission ratio {self.transmission.transmission_ratio:.0f} rad/m, "
            f"{len(d.trials)} trials, {d.drive.frequency:g} Hz"
        )


def resolve(design: DragParityDesign, source: str) -> ResolvedDragParity:
    """Build derived objects and check the linkage assembles over the expected stroke."""
    t = design.transmission
    tr = BalanceBarDifferential(t.crank_length, t.coupler_length, t.bar_half_length)
    kf = t.flexure.resolve("transmission.flexure")
    a = design.actuator
    act = LinearPiezoActuator.from_force_amplitude(
        a.stiffness, a.force_amplitude, a.at_voltage_amplitude
    )
    # the linkage must assemble over strokes up to ±0.75 ℓ of actuator deflection
    # (about ±50° of stroke) with a small bar rotation
    reach = 0.75 * t.crank_length
    tr.check_assembly((-reach, reach), (-0.05, 0.05), key="transmission.crank_length")
    for tname, trial in design.trials.items():
        for side in ("left", "right"):
            w = getattr(trial, side)
            if w not in design.wings:
                raise DesignError(
                    f"trials.{tname}.{side}", w, "unknown wing", f"one of {sorted(design.wings)}"
                )
    for wname, w in design.wings.items():  # inertia and aero checks, before anything runs
        _wing(w, design, design.hinge.stiffness, f"wings.{wname}")
    return ResolvedDragParity(design, tr, float(kf), act, source)


def _wing(w: WingTable, design: DragParityDesign, hinge_stiffness: float, key: str) -> Wing:
    a = design.aero
    inertia = inertia_tensor(w, key)
    rect = equivalent_rectangle(w.q_span, w.q_hinge, a.air_density)
    integrals = PassiveAeroIntegrals.from_moment_coefficients(
        w.q_span, w.q_hinge, w.q_rotation, a.air_density
    )
    coeffs = COEFFICIENT_MODELS[a.coefficients]()
    aero = LumpedPassiveAero(
        integrals,
        coeffs,
        LinearCenterOfPressure(a.cop_slope, a.cop_offset),
        a.rotational_damping,
        a.air_density,
    )
    chord = rect.chord_length
    mass = w.mass if w.mass is not None else 3.0 * w.inertia_xx / chord**2
    center = jnp.array([rect.span / 2, chord / 2, 0.0])
    return Wing(
        inertia_W=jnp.asarray(inertia),
        mass=mass,
        center_W=center,
        hinge_stiffness=hinge_stiffness,
        aero=aero if a.enabled else None,
        hinge_rest_angle=design.hinge.rest_angle,
    )


def build_flapping_system(
    resolved: ResolvedDragParity,
    trial: str,
    mode: Literal["parity", "baseline", "reduced"] = "parity",
    hinge_stiffness: float | None = None,
    flexure_stiffness: float | None = None,
    crank_length: float | None = None,
) -> FlappingSystem:
    """Numerical model of one trial.

    Parameters
    ----------
    resolved : ResolvedDragParity
    trial : str
        Key of ``[trials]``.
    mode : "parity" | "baseline" | "reduced"
        ``parity``: differential free (q = x, q2, ψ_L, ψ_R); ``baseline``: same
        coordinates with ``φ_L = φ_R`` imposed by a Lagrange multiplier;
        ``reduced``: the baseline in reduced coordinates (q = x, ψ_L, ψ_R).
    hinge_stiffness, flexure_stiffness : float, optional
        Overrides [N m/rad] (used by calibration and sweeps).
    crank_length : float, optional
        Override of the output crank length [m].
    """
    d = resolved.design
    if trial not in d.trials:
        raise DesignError("trial", trial, "unknown trial", f"one of {sorted(d.trials)}")
    kh = d.hinge.stiffness if hinge_stiffness is None else hinge_stiffness
    kf = resolved.flexure_stiffness if flexure_stiffness is None else flexure_stiffness
    tr = resolved.transmission
    if crank_length is not None:
        tr = BalanceBarDifferential(crank_length, tr.coupler_length, tr.bar_half_length)
    t = d.trials[trial]
    wings = tuple(_wing(d.wings[name], d, kh, f"wings.{name}") for name in (t.left, t.right))
    kin = DragParityKinematics(tr, reduced=(mode == "reduced"))
    drive = SinusoidalVoltage(d.drive.voltage_amplitude, d.drive.frequency, d.drive.voltage_offset)
    return FlappingSystem(
        kinematics=kin,
        wings=wings,
        flexure_stiffness=jnp.full(len(FLEXURE_NAMES), 1.0) * kf,
        actuators=(resolved.actuator,),
        drives=(drive,),
        constraint=StrokeLock(kin) if mode == "baseline" else None,
    )
