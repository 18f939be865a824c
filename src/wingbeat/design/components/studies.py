"""``[studies.*]`` tables: the trade studies a design asks for, each run only if present.

The crank-drive studies of Rayman, Jawad & Vejdani (gear ratio × voltage, phase
portraits, aerodynamic torque over a cycle, wing strength, start-up transient), the
differential-lock comparison of Sreetharan & Wood and the control sweep, four-bar
kinematics and passive-rotation comparison of Finio et al. A study
table is one field of :class:`Studies` (the registry of study tables) and one runner in
:mod:`wingbeat.studies`; :func:`wingbeat.design.vehicle.resolve` checks that the design
can run it (e.g. a gear study needs a geared motor on a constant supply).
"""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import AfterValidator, Field, model_validator

from wingbeat.design.components import AERODYNAMICS, one_of
from wingbeat.design.components.wings import Rotation, WingTwistTable
from wingbeat.design.fields import FiniteFloat, InflowStates, PositiveFloat, Quantity, Strict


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


class DifferentialLockStudy(Strict):
    """``[studies.differential_lock]``: each variant of the design (``[variants.*]``, or the
    design itself if it has none) solved twice, with the balance-bar differential free
    ("parity", Sreetharan & Wood's Drag PARITy) and locked ("baseline", φ_L = φ_R: a
    conventional transmission); the report compares airframe torques of the two. No keys."""


class ControlSweepStudy(Strict):
    """``[studies.control_sweep]``: periodic steady states over drive frequency
    (``frequency_points`` from ``frequency_min`` to ``frequency_max``) × the hybrid
    four-bar's control position δ2 (each of ``delta2``), in one batched solve, plus each
    δ2 at the design's drive frequency (Finio et al. Figs. 7–10)."""

    frequency_min: Quantity("frequency", gt=0)
    frequency_max: Quantity("frequency", gt=0)
    frequency_points: int = Field(default=21, ge=2, le=401)
    delta2: list[Quantity("length")] = Field(min_length=1)

    @model_validator(mode="after")
    def _ordered(self):
        if not self.frequency_max > self.frequency_min:
            raise ValueError("frequency_max must be greater than frequency_min")
        return self


class FourBarKinematicsStudy(Strict):
    """``[studies.four_bar_kinematics]``: the hybrid four-bar as a pure linkage (δ1 a
    displacement source of amplitude ``delta1_amplitude``): each wing's total stroke over
    δ2 from ``delta2_min`` to ``delta2_max`` (``points``, plus the control sweep's δ2),
    from Finio et al.'s eq. (1) and from the loop-closure solver (Fig. 5). Runs with
    ``[studies.control_sweep]``."""

    delta1_amplitude: Quantity("length", gt=0)
    delta2_min: Quantity("length")
    delta2_max: Quantity("length")
    points: int = Field(default=31, ge=2, le=2001)

    @model_validator(mode="after")
    def _ordered(self):
        if not self.delta2_max > self.delta2_min:
            raise ValueError("delta2_max must be greater than delta2_min")
        return self


class PassiveComparisonStudy(Strict):
    """``[studies.passive_comparison]``: the control sweep's design-frequency cycles again
    with the wings' ``rotation`` and the ``aerodynamics`` replaced by these tables (e.g.
    passively rotating wings on a compliant hinge with the passive-rotation model), to
    compare with the design's own models. Runs with ``[studies.control_sweep]``."""

    rotation: Rotation
    aerodynamics: one_of(AERODYNAMICS)


class TECLinkageStudy(Strict):
    """``[studies.tec_linkage]``: the TEC linkage optimisation of Choi's thesis (Fig. 2.8,
    Table 2.1): minimise the mean arm length (r1 + r2)/2 over the arm angles θ1, θ2 ≤ the
    servo's ``angle_range`` with |r1 − r2| < ``max_length_difference``, for the design's
    ``shaft_length`` and ``design_twist``; SLSQP on JAX gradients, checked on a
    ``grid_points`` × ``grid_points`` grid from ``theta_min``; the servo's free play
    amplified by the arm at the optimum, over the grid, and in the thesis's initial design
    (the servo on the main shaft, so the arm is ``shaft_length``)."""

    max_length_difference: Quantity("length", gt=0) = "0.1 mm"
    theta_min: Quantity("angle", gt=0) = "5 deg"
    grid_points: int = Field(default=221, ge=11, le=2001)


class FreePlayStudy(Strict):
    """``[studies.free_play]``: the steady cycle of the design with the servo's free play
    and without it (backlash 0), at each mirror-symmetric twist command of ``twists``:
    root twist histories, root moments and the airframe force spectrum up to
    ``harmonics``, with its half-wave asymmetry."""

    twists: list[Quantity("angle")] = Field(default_factory=lambda: [0.0], min_length=1)
    harmonics: int = Field(default=10, ge=1, le=100)


class UnsteadyInflowStudy(Strict):
    """``[studies.unsteady_inflow]``: the steady cycle of the design and of each
    ``[variants.*]`` again with Peters' finite-state inflow on the strips of its
    passive-rotation blade element (``aerodynamics.inflow = "peters"`` with ``strips``
    strips and ``inflow_states`` states each; docs/models.md section 38) — the same wing,
    root stiffness and twist — so the thrust of both models is reported side by side."""

    strips: int = Field(default=8, ge=2, le=256)
    inflow_states: InflowStates = None


class FlexibleWingStudy(WingTwistTable):
    """``[studies.flexible_wing]``: the steady cycle of the design and of each
    ``[variants.*]`` again with the wing twisting along its span (``[wings.twist]`` with
    ``elements`` and ``torsional_rigidity``, :mod:`wingbeat.dynamics.twisting_wing`), once
    with the quasi-steady blade element and once with Peters' inflow (the strips and states
    of ``[studies.unsteady_inflow]`` if present, else its defaults) — the same root spring
    and stroke — so the thrust of all four model combinations is reported. Its keys are
    ``[wings.twist]``'s."""


def _twist_pair(pair: list[float]) -> list[float]:
    if len(pair) != 2 or not all(-1.0 <= v <= 1.0 for v in pair):
        raise ValueError("must be [left, right]: two multipliers of twist, each in [-1, 1]")
    return pair


class ControlMomentStudy(Strict):
    """``[studies.control_moments]``: cycle-mean moments about the centre of mass for each
    control input of ``inputs`` (name -> the multipliers of ``twist`` for the left and
    right wing's twist command), minus those at zero twist, on the trial ``trial`` (the
    design, or one of its ``[variants.*]``). The wing roots sit ``shoulder_height`` above
    the centre of mass and ``shoulder_spacing`` apart (default: the transmission's
    ``shaft_spacing``). Roll is about x_B, pitch about y_B, yaw about z_B (the upright
    hovering body's axes)."""

    twist: Quantity("angle") = "9 deg"
    trial: str = "design"
    shoulder_height: Quantity("length")
    shoulder_spacing: Quantity("length", gt=0) | None = None
    inputs: dict[str, Annotated[list[FiniteFloat], AfterValidator(_twist_pair)]] = Field(
        default_factory=lambda: {"roll": [1.0, 0.0], "pitch": [1.0, 1.0], "yaw": [1.0, -1.0]},
        min_length=1,
    )


# -- the MFI thorax (Yan, Wood, Avadhanula, Sitti & Fearing 2001) --------------------------
class TwoStageStudy(Strict):
    """``[studies.two_stage]``: the transmission's input–output curve between its singular
    positions (Fig. 3b) with its ratio and assembly margin; the same four-bar with the
    published prototype's ``prototype_crank_radius`` (its ratio, against the published
    ≈ 0.007 rad/µm); and the earlier cable-driven variant (CD fixed, Fig. 2a): the cable
    lever arm for which ±``cable_stroke`` gives ±``cable_spar_amplitude``."""

    points: int = Field(default=401, ge=21, le=20001)
    prototype_crank_radius: Quantity("length", gt=0) = "1.5 mm"
    cable_stroke: Quantity("length", gt=0) = "0.25 mm"
    cable_spar_amplitude: Quantity("angle", gt=0) = "70 deg"


class FlexureMaterial(Strict):
    """One entry of ``[studies.flexures.materials.NAME]``: a material of the table
    (:mod:`wingbeat.structures.materials`), its uniaxial yield strain ε_Y and the
    Poisson's ratio ν wingbeat's l_min is computed at; ``reference_length`` (optional, e.g.
    a published l_min): the study finds every ν that gives it."""

    material: str
    yield_strain: PositiveFloat = Field(lt=1)
    poissons_ratio: float = Field(ge=0, lt=0.5)
    reference_length: Quantity("length", gt=0) | None = None


class FlexureFatigue(Strict):
    """``[studies.flexures.fatigue]``: a flexure of ``material`` (``length`` × ``width`` ×
    the study's ``thickness``) flexed to the joint's flexure angle π − θ every cycle,
    checked against the user's S–N table (``sn_stress`` falling as ``sn_cycles`` rise;
    ``endurance_limit`` if the last point is one) for ``required_cycles``."""

    material: str
    poissons_ratio: float = Field(ge=0, lt=0.5)
    length: Quantity("length", gt=0)
    width: Quantity("length", gt=0) = "1 mm"
    sn_stress: list[Quantity("pressure", gt=0)] = Field(min_length=2)
    sn_cycles: list[PositiveFloat] = Field(min_length=2)
    endurance_limit: bool = False
    required_cycles: PositiveFloat = 1e5
    source: str = ""

    @model_validator(mode="after")
    def _same_length(self):
        if len(self.sn_stress) != len(self.sn_cycles):
            raise ValueError("sn_stress and sn_cycles must have one entry per S–N point")
        return self


class FlexureStudy(Strict):
    """``[studies.flexures]``: eqs. (1)–(3) and Fig. 8(b). For each of ``materials``, the
    yield radius ρ_Y and the shortest flexure l_min that closes a joint to
    ``joint_angle`` θ (the angle between the links) at ``thickness``, with the floor over
    every ν and the ν that give the paper's value; the rotational stiffness κ = EI/l of a
    ``stiffness_width`` flexure of ``stiffness_material`` over ``stiffness_lengths``
    (``[min, max]``, ``stiffness_points`` of them) for each of ``stiffness_thicknesses``;
    and the fatigue check of ``[studies.flexures.fatigue]`` if given."""

    joint_angle: Quantity("angle", gt=0) = "40 deg"
    thickness: Quantity("length", gt=0) = "12.5 um"
    materials: dict[str, FlexureMaterial] = Field(min_length=1)
    stiffness_material: str = "pet_mylar"
    stiffness_width: Quantity("length", gt=0) = "1 mm"
    stiffness_thicknesses: list[Quantity("length", gt=0)] = Field(
        default_factory=lambda: ["6.25 um", "12.5 um"], min_length=1
    )
    stiffness_lengths: list[Quantity("length", gt=0)] = Field(
        default_factory=lambda: ["0.0625 mm", "0.25 mm"], min_length=2, max_length=2
    )
    stiffness_points: int = Field(default=101, ge=2, le=10001)
    fatigue: FlexureFatigue | None = None

    @model_validator(mode="after")
    def _angle_and_range(self):
        if not self.joint_angle < 3.141592653589793:
            raise ValueError("joint_angle is the angle between the links: less than 180 deg")
        lo, hi = self.stiffness_lengths
        if not lo < hi:
            raise ValueError("stiffness_lengths must be [min, max] with min < max")
        return self


class ThoraxModeStudy(Strict):
    """``[studies.thorax_modes]``: the linear 2-DOF thorax of eqs. (4)–(7) with the
    paper's printed parameters (in its actuator input angles): natural frequencies, modes
    and damping, and the frequency response of the flapping (in-phase) and rotation
    (out-of-phase) modes from ``frequency_min`` to ``frequency_max`` (Figs. 10–11)."""

    transmission_ratio: PositiveFloat
    rotation_ratio: PositiveFloat
    spar_stiffness: Quantity("rotational_stiffness", gt=0)
    differential_stiffness: Quantity("rotational_stiffness", ge=0)
    flap_damping: Quantity("rotational_damping", ge=0)
    rotation_damping: Quantity("rotational_damping", ge=0)
    flap_inertia: Quantity("moment_of_inertia", gt=0)
    rotation_inertia: Quantity("moment_of_inertia", gt=0)
    frequency_min: Quantity("frequency", gt=0) = "10 Hz"
    frequency_max: Quantity("frequency", gt=0) = "200 Hz"
    points: int = Field(default=381, ge=11, le=20001)

    @model_validator(mode="after")
    def _range(self):
        if not self.frequency_min < self.frequency_max:
            raise ValueError("frequency_min must be below frequency_max")
        return self


class WingDifferentialStudy(Strict):
    """``[studies.wing_differential]``: the wing rotation β at ``spar_phase`` (α2 − α1)
    from the transmission's exact differential, beside its small-angle (linear) value,
    and β over the whole phase range the wing assembles in."""

    spar_phase: Quantity("angle") = "12 deg"
    points: int = Field(default=201, ge=11, le=20001)

    def check(self, differential, key: str = "studies.wing_differential") -> None:
        """DesignError at ``key.spar_phase`` if the wing cannot assemble at the phase."""
        import numpy as np

        from wingbeat.errors import DesignError

        lim = differential.max_phase
        if not abs(self.spar_phase) < lim:
            raise DesignError(f"{key}.spar_phase", f"{np.degrees(self.spar_phase):g} deg",
                              "the wing cannot assemble at this spar phase",
                              f"|α2 − α1| < {np.degrees(lim):.4g} deg (asin(h/L))")  # fmt: skip


class TrajectoryStudy(Strict):
    """``[studies.trajectory]``: a split-cycle wing trajectory (Fig. 15b) — stroke and
    rotation amplitudes, angle of attack, ``downstroke_fraction`` of the period, flips
    from ``flip_start`` for ``flip_duration`` (fractions of the period, about each
    reversal) — and the two actuator deflections that make it through the design's
    transmissions (inverse kinematics, checked by the forward map)."""

    frequency: Quantity("frequency", gt=0) = "150 Hz"
    stroke_amplitude: Quantity("angle", gt=0) = "70 deg"
    rotation_amplitude: Quantity("angle", gt=0) = "45 deg"
    angle_of_attack: Quantity("angle", gt=0) = "30 deg"
    downstroke_fraction: float = Field(default=0.7, gt=0, lt=1)
    flip_start: float = Field(default=-0.1, gt=-0.5, le=0)
    flip_duration: float = Field(default=0.2, gt=0, lt=0.5)
    points: int = Field(default=401, ge=21, le=20001)

    _NAMES: ClassVar[tuple[str, ...]] = (
        "frequency", "stroke_amplitude", "rotation_amplitude", "angle_of_attack",
        "downstroke_fraction", "flip_start", "flip_duration",
    )  # fmt: skip

    def trajectory(self, key: str = "studies.trajectory"):
        """The :class:`~wingbeat.control.wing_trajectory.SplitCycleTrajectory` (DesignError
        at ``key.<field>`` if the flips do not fit the half-strokes)."""
        from wingbeat.control.wing_trajectory import SplitCycleTrajectory
        from wingbeat.errors import under

        with under(key):
            return SplitCycleTrajectory(**{n: getattr(self, n) for n in self._NAMES})

    def actuators(self, differential, leading, lagging, max_deflection=None,
                  key: str = "studies.trajectory"):  # fmt: skip
        """The :class:`~wingbeat.control.wing_trajectory.ActuatorTrajectory` through the
        transmissions (AssemblyError / DesignError at ``key`` if a spar or an actuator
        cannot reach it; ``max_deflection`` [m] bounds the actuators)."""
        from wingbeat.control.wing_trajectory import inverse_kinematics

        return inverse_kinematics(self.trajectory(key), differential, leading, lagging,
                                  n=self.points, max_deflection=max_deflection, key=key)  # fmt: skip


class ForceSensingStudy(Strict):
    """``[studies.force_sensing]``: a square spar of ``side`` and ``youngs_modulus`` with
    strain gauges at ``gauge_positions`` from its root (eq. 8–10): the force resolution
    of one gauge for a load at ``load_position`` and of the two-gauge reconstruction,
    from the smallest readable strain ``strain_resolution``."""

    youngs_modulus: Quantity("pressure", gt=0) = "3 GPa"
    side: Quantity("length", gt=0) = "0.5 mm"
    spar_length: Quantity("length", gt=0) = "10 mm"
    gauge_positions: list[Quantity("length", ge=0)] = Field(min_length=2, max_length=2)
    load_position: Quantity("length", gt=0) = "10 mm"
    strain_resolution: PositiveFloat = 1e-7

    @model_validator(mode="after")
    def _on_the_spar(self):
        x1, x2 = self.gauge_positions
        if x1 == x2:
            raise ValueError("the two gauges must be at different positions")
        if max(x1, x2) >= self.load_position or self.load_position > self.spar_length:
            raise ValueError("the load must be outboard of both gauges and on the spar")
        return self


class ForceControlStudy(Strict):
    """``[studies.force_control]``: a PD loop on the plant of eq. (11)
    (``plant_mass``, ``plant_stiffness``, ``plant_damping_ratio``) tracking a sawtooth
    force of ±``reference_amplitude`` and ``reference_period`` (rising over
    ``rise_fraction`` of it) for ``duration`` (Fig. 16). Gains by pole placement at
    ``bandwidth`` with ``damping_ratio``, or given as ``proportional_gain`` and
    ``derivative_gain`` (one way or the other; an unstable pair is refused)."""

    plant_mass: Quantity("mass", gt=0)
    plant_stiffness: Quantity("stiffness", gt=0)
    plant_damping_ratio: float = Field(ge=0)
    reference_amplitude: Quantity("force", gt=0) = "0.2 N"
    reference_period: Quantity("time", gt=0) = "0.05 s"
    rise_fraction: float = Field(default=0.9, gt=0, le=1)
    duration: Quantity("time", gt=0) = "0.2 s"
    bandwidth: Quantity("frequency", gt=0) | None = None
    damping_ratio: PositiveFloat = 0.7
    proportional_gain: FiniteFloat | None = None
    derivative_gain: Quantity("time") | None = None
    points: int = Field(default=4001, ge=101, le=200001)

    def loop(self, key: str = "studies.force_control"):
        """The :class:`~wingbeat.control.force_loop.ForceTrackingLoop`: plant damping
        ``b_w = 2 ζ √(k_s m_s)``; gains by pole placement at ``bandwidth`` or as given.
        DesignError at the table's gain key if the closed loop would be unstable."""
        import math

        from wingbeat.control.force_loop import ForceTrackingLoop, SparForcePlant
        from wingbeat.control.pd import PDController
        from wingbeat.control.reference import Sawtooth
        from wingbeat.errors import DesignError, ParameterError

        m, k = self.plant_mass, self.plant_stiffness
        plant = SparForcePlant(m, 2.0 * self.plant_damping_ratio * math.sqrt(k * m), k)
        if self.bandwidth is not None:
            ctrl = plant.pole_placement_gains(self.bandwidth, self.damping_ratio)
            where = f"{key}.bandwidth"
        else:
            ctrl = PDController(self.proportional_gain, self.derivative_gain)
            where = f"{key}.proportional_gain"
        ref = Sawtooth(self.reference_amplitude, self.reference_period, self.rise_fraction)
        try:
            return ForceTrackingLoop(plant, ctrl, ref)
        except ParameterError as err:
            raise DesignError(where, err.value, err.problem, err.allowed) from None

    @model_validator(mode="after")
    def _one_rule(self):
        given = (self.proportional_gain is not None, self.derivative_gain is not None)
        if not ((self.bandwidth is not None and not any(given))
                or (self.bandwidth is None and all(given))):  # fmt: skip
            raise ValueError("give bandwidth (pole placement) or both proportional_gain and "
                             "derivative_gain")  # fmt: skip
        return self


class ThoraxSteadyStateStudy(Strict):
    """``[studies.thorax_steady_state]``: the design's own periodic steady state at its
    drive — the nonlinear thorax (exact two-stage transmissions and differential, the
    wings' quasi-steady aerodynamics) — beside what its linearisation about rest (the
    2-DOF model of eqs. 4–7 built from the same components, undamped) predicts at the same
    drive, and the linear maps' wing angles on the same orbit. ``linear`` can be turned
    off."""

    linear: bool = True


class StrokeControlStudy(Strict):
    """``[studies.stroke_control]``: the stroke-by-stroke amplitude loop
    (:mod:`wingbeat.control.stroke_loop`) on the design's nonlinear thorax, from rest at
    the drive's amplitude: each stroke the drive amplitude changes by a PD (velocity form)
    of the error between ``target_stroke_amplitude`` (±) and the measured half stroke of
    the left wing, within [``voltage_min``, ``voltage_max``], for ``strokes`` periods.
    Gain rule: K_p = ``fraction`` / G with G the linearised thorax's stroke amplitude per
    volt at the drive frequency; the stroke counts as settled once the error stays within
    ``settle_tolerance`` of the target."""

    target_stroke_amplitude: Quantity("angle", gt=0) = "25 deg"
    strokes: int = Field(default=60, ge=1, le=10000)
    fraction: float = Field(default=0.3, gt=0, lt=2)
    voltage_min: Quantity("voltage") = "0 V"
    voltage_max: Quantity("voltage", gt=0) = "150 V"
    settle_tolerance: PositiveFloat = 0.02

    @model_validator(mode="after")
    def _limits(self):
        if not self.voltage_min < self.voltage_max:
            raise ValueError("voltage_min must be below voltage_max")
        if not self.target_stroke_amplitude < 1.5707963267948966:
            raise ValueError("target_stroke_amplitude is the half stroke (±): below 90 deg")
        return self


class Studies(Strict):
    """``[studies]``: optional trade studies run with the design."""

    gear_ratio: GearStudy | None = None
    phase_portraits: PhasePortraitStudy | None = None
    aero_torque: AeroTorqueStudy | None = None
    strength: StrengthStudy | None = None
    transient: TransientStudy | None = None
    differential_lock: DifferentialLockStudy | None = None
    control_sweep: ControlSweepStudy | None = None
    four_bar_kinematics: FourBarKinematicsStudy | None = None
    passive_comparison: PassiveComparisonStudy | None = None
    tec_linkage: TECLinkageStudy | None = None
    free_play: FreePlayStudy | None = None
    control_moments: ControlMomentStudy | None = None
    unsteady_inflow: UnsteadyInflowStudy | None = None
    flexible_wing: FlexibleWingStudy | None = None
    two_stage: TwoStageStudy | None = None
    flexures: FlexureStudy | None = None
    thorax_modes: ThoraxModeStudy | None = None
    wing_differential: WingDifferentialStudy | None = None
    trajectory: TrajectoryStudy | None = None
    force_sensing: ForceSensingStudy | None = None
    force_control: ForceControlStudy | None = None
    thorax_steady_state: ThoraxSteadyStateStudy | None = None
    stroke_control: StrokeControlStudy | None = None

    TEC: ClassVar[tuple[str, ...]] = ("tec_linkage", "free_play", "control_moments",
                                      "unsteady_inflow", "flexible_wing")  # fmt: skip
    """The studies of a prescribed-stroke vehicle on a TEC linkage."""

    MFI: ClassVar[tuple[str, ...]] = (
        "two_stage", "flexures", "thorax_modes", "wing_differential", "trajectory",
        "force_sensing", "force_control", "thorax_steady_state", "stroke_control",
    )  # fmt: skip
    """The studies of the MFI thorax (an ``mfi-thorax`` transmission)."""

    CRANK: ClassVar[tuple[str, ...]] = (
        "gear_ratio", "phase_portraits", "aero_torque", "strength", "transient",
    )  # fmt: skip
    """The studies that run on a crank drive's crank-angle model."""
