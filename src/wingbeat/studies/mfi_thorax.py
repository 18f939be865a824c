"""The studies of the MFI thorax (Yan, Wood, Avadhanula, Sitti & Fearing 2001), run from
a design with an ``mfi-thorax`` transmission and its ``[studies.*]`` tables.

Each study takes its table (SI, validated) and the library objects of the design's
system — the two-stage transmissions and the wing differential — and returns a frozen
result of numpy arrays; :func:`run_mfi_thorax` runs every study the design asks for and
returns an :class:`MFIThoraxRun`, which :mod:`wingbeat.reports.mfi_thorax` turns into
files. Nothing here reads the paper's values (they live in :mod:`wingbeat.cases`).

| table | what | library |
|---|---|---|
| ``two_stage`` | Fig. 3(b) curve, ratio, singular positions; prototype ratio; cable variant | :mod:`wingbeat.mechanisms.two_stage` |
| ``flexures`` | ρ_Y, l_min (eqs. 1–3), κ = EI/l (Fig. 8b), fatigue | :mod:`wingbeat.structures.flexure`, :mod:`~wingbeat.structures.fatigue` |
| ``thorax_modes`` | eqs. (4)–(7): modes and frequency responses (Figs. 10–11) | :mod:`wingbeat.dynamics.thorax_linear`, :mod:`wingbeat.analysis.modal` |
| ``wing_differential`` | β(α2 − α1), exact and linear | :mod:`wingbeat.mechanisms.wing_differential` |
| ``trajectory`` | split-cycle trajectory and its inverse kinematics (Fig. 15b) | :mod:`wingbeat.control.wing_trajectory` |
| ``force_sensing`` | strain-gauge force resolution (eqs. 8–10) | :mod:`wingbeat.sensing` |
| ``force_control`` | PD force tracking on eq. (11) (Fig. 16) | :mod:`wingbeat.control`, :mod:`wingbeat.analysis.force_tracking` |
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wingbeat.errors import AssemblyError, DesignError, ParameterError

__all__ = [
    "DifferentialResult",
    "FlexureResult",
    "ForceSensingResult",
    "MFIThoraxRun",
    "ThoraxModes",
    "TwoStageResult",
    "flexure_study",
    "force_control_study",
    "force_control_loop",
    "force_sensing_study",
    "is_mfi_thorax",
    "run_mfi_thorax",
    "StrokeControl",
    "UnimorphResult",
    "unimorph_result",
    "ThoraxSteadyState",
    "linear_response",
    "linear_stroke_gain",
    "stroke_control_study",
    "thorax_mode_study",
    "thorax_steady_state",
    "trajectory_study",
    "two_stage_study",
    "wing_differential_study",
]


def is_mfi_thorax(resolved) -> bool:
    """The design asks for an MFI study (any of ``Studies.MFI``)."""
    st = resolved.design.studies
    return any(getattr(st, name) is not None for name in st.MFI)


# ----------------------------------------------------------------------------------------
# two-stage amplification (Fig. 3b, Fig. 2a)
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TwoStageResult:
    """The two-stage transmission's input–output curve between its singular positions.

    Attributes (SI)
    ---------------
    deflection : (n,) actuator deflection δ [m], strictly between the singular positions.
    spar_angle, ratio, margin : (n,) spar angle [rad], dθ/dδ [rad/m], four-bar assembly
        margin [-] (1 far from a singular position, 0 at one).
    toggle_deflections, spar_range : (2,) δ [m] and spar angle [rad] at the two singular
        positions.
    ratio_at_rest, min_ratio, min_ratio_deflection : [rad/m], [rad/m], [m].
    prototype_ratio : ratio at rest of the same four-bar with the prototype's crank [rad/m].
    prototype_swing_deflection : δ between that transmission's singular positions [m].
    cable_radius : the cable variant's lever arm for the table's stroke → amplitude [m].
    cable_deflection, cable_spar_angle, cable_margin : (n,) the cable variant's curve over
        ±cable_stroke [m], [rad], [-].
    cable_stroke, cable_spar_amplitude : the table's values [m], [rad].
    """

    deflection: np.ndarray
    spar_angle: np.ndarray
    ratio: np.ndarray
    margin: np.ndarray
    toggle_deflections: np.ndarray
    spar_range: np.ndarray
    ratio_at_rest: float
    min_ratio: float
    min_ratio_deflection: float
    prototype_ratio: float
    prototype_swing_deflection: float
    cable_radius: float
    cable_deflection: np.ndarray
    cable_spar_angle: np.ndarray
    cable_margin: np.ndarray
    cable_stroke: float
    cable_spar_amplitude: float

    @property
    def swing(self) -> float:
        """Spar motion between the singular positions [rad]."""
        return float(self.spar_range[1] - self.spar_range[0])

    @property
    def swing_deflection(self) -> float:
        """Input between the singular positions [m]."""
        return float(self.toggle_deflections[1] - self.toggle_deflections[0])


def two_stage_study(table, transmission) -> TwoStageResult:
    """The ``[studies.two_stage]`` table on ``transmission`` (a
    :class:`~wingbeat.mechanisms.two_stage.TwoStageTransmission`)."""
    import jax
    import jax.numpy as jnp

    from wingbeat.mechanisms.two_stage import (
        SliderCrank,
        TwoStageTransmission,
        cable_radius_for,
        yan2001_cable,
    )

    lo, hi = transmission.toggle_deflections()
    span = hi - lo
    # the curve stops just inside the singular positions (the ratio is infinite there)
    x = np.linspace(lo + 1e-4 * span, hi - 1e-4 * span, table.points)
    xs = jnp.asarray(x)
    spar = np.asarray(jax.vmap(transmission.spar_angle)(xs))
    ratio = np.asarray(jax.vmap(transmission.transmission_ratio)(xs))
    margin = np.asarray(transmission.assembly_margin(xs))
    inner = np.abs(x - 0.5 * (lo + hi)) < 0.25 * span  # the minimum lies near rest
    i_min = np.flatnonzero(inner)[np.argmin(ratio[inner])]
    proto = TwoStageTransmission(
        SliderCrank(table.prototype_crank_radius, transmission.slider_crank.coupler_length),
        transmission.four_bar,
        transmission.nominal_input_angle,
    )
    p_lo, p_hi = proto.toggle_deflections()
    try:
        r_c = cable_radius_for(yan2001_cable(transmission), table.cable_stroke,
                               table.cable_spar_amplitude)  # fmt: skip
    except AssemblyError as err:
        raise DesignError("studies.two_stage.cable_spar_amplitude",
                          f"{np.degrees(table.cable_spar_amplitude):g} deg", str(err),
                          "an amplitude the inverted chain can reach") from None  # fmt: skip
    cable = yan2001_cable(transmission, r_c)
    xc = np.linspace(-table.cable_stroke, table.cable_stroke, table.points)
    return TwoStageResult(
        deflection=x, spar_angle=spar, ratio=ratio, margin=margin,
        toggle_deflections=np.array([lo, hi]),
        spar_range=np.array(transmission.spar_range()),
        ratio_at_rest=float(transmission.transmission_ratio(0.0)),
        min_ratio=float(ratio[i_min]), min_ratio_deflection=float(x[i_min]),
        prototype_ratio=float(proto.transmission_ratio(0.0)),
        prototype_swing_deflection=float(p_hi - p_lo),
        cable_radius=float(r_c), cable_deflection=xc,
        cable_spar_angle=np.asarray(cable.spar_angle(jnp.asarray(xc))),
        cable_margin=np.asarray(cable.assembly_margin(jnp.asarray(xc))),
        cable_stroke=float(table.cable_stroke),
        cable_spar_amplitude=float(table.cable_spar_amplitude),
    )  # fmt: skip


# ----------------------------------------------------------------------------------------
# flexures (eqs. 1-3, Fig. 8b, fatigue)
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FlexureMinimum:
    """l_min of one material (SI): ``yield_radius`` ρ_Y and ``minimum_length`` at the
    table's ν; ``floor_length`` and ``floor_poissons_ratio``, the shortest l_min over every
    ν in [0, 0.5); ``reference_poissons_ratios``, every ν giving ``reference_length``
    exactly (empty if none can, or no reference was given)."""

    material: str
    yield_strain: float
    poissons_ratio: float
    yield_radius: float
    minimum_length: float
    floor_length: float
    floor_poissons_ratio: float
    reference_length: float | None
    reference_poissons_ratios: tuple[float, ...]


@dataclass(frozen=True)
class FlexureResult:
    """The ``[studies.flexures]`` results (SI): ``minima`` (name -> FlexureMinimum) at
    ``thickness`` and ``joint_angle``; ``stiffness`` (k, m) [N m/rad] of a ``width`` flexure
    of ``stiffness_material`` over ``lengths`` (m,) for each of ``thicknesses`` (k,);
    ``fatigue``: a :class:`~wingbeat.structures.fatigue.FatigueCheck` or None."""

    joint_angle: float
    thickness: float
    minima: dict
    stiffness_material: str
    width: float
    lengths: np.ndarray
    thicknesses: np.ndarray
    stiffness: np.ndarray
    fatigue: object | None


def flexure_study(table) -> FlexureResult:
    """The ``[studies.flexures]`` table (DesignError naming the key for an unknown
    material)."""
    from wingbeat.structures import material as get_material
    from wingbeat.structures.fatigue import SNCurve, flexure_fatigue_check
    from wingbeat.structures.flexure import (
        Flexure,
        flexure_stiffness,
        flexure_yield_radius,
        minimum_flexure_length,
        poissons_ratios_for_minimum_length,
        smallest_minimum_length,
    )

    def mat(key, name):
        try:
            return get_material(name)
        except (KeyError, ValueError) as err:
            raise DesignError(key, name, "not in the materials table", str(err)) from None

    minima = {}
    for name, entry in table.materials.items():
        mat(f"studies.flexures.materials.{name}.material", entry.material)
        t, th, ey, nu = table.thickness, table.joint_angle, entry.yield_strain, entry.poissons_ratio
        floor, floor_nu = smallest_minimum_length(t, th, ey)
        ref = entry.reference_length
        minima[name] = FlexureMinimum(
            material=entry.material, yield_strain=ey, poissons_ratio=nu,
            yield_radius=flexure_yield_radius(t, nu, ey),
            minimum_length=minimum_flexure_length(t, th, nu, ey),
            floor_length=floor, floor_poissons_ratio=floor_nu, reference_length=ref,
            reference_poissons_ratios=(() if ref is None else
                                       poissons_ratios_for_minimum_length(ref, t, th, ey)),
        )  # fmt: skip
    m = mat("studies.flexures.stiffness_material", table.stiffness_material)
    lengths = np.linspace(*table.stiffness_lengths, table.stiffness_points)
    thick = np.asarray(table.stiffness_thicknesses, dtype=float)
    kappa = np.asarray(flexure_stiffness(m.youngs_modulus, table.stiffness_width,
                                         thick[:, None], lengths[None, :]))  # fmt: skip
    fatigue = None
    f = table.fatigue
    if f is not None:
        fm = mat("studies.flexures.fatigue.material", f.material)
        key = "studies.flexures.fatigue"
        try:
            flex = Flexure(f.length, f.width, table.thickness, fm.youngs_modulus, f.poissons_ratio)
            curve = SNCurve(tuple(f.sn_stress), tuple(f.sn_cycles), f.endurance_limit)
        except ParameterError as err:
            raise DesignError(f"{key}.{err.key}", err.value, err.problem, err.allowed) from None
        fatigue = flexure_fatigue_check(flex, np.pi - table.joint_angle, curve, f.required_cycles)
    return FlexureResult(table.joint_angle, table.thickness, minima, table.stiffness_material,
                         table.stiffness_width, lengths, thick, kappa, fatigue)  # fmt: skip


# ----------------------------------------------------------------------------------------
# the linear 2-DOF thorax (eqs. 4-7, Figs. 10-11)
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ThoraxModes:
    """Modes and frequency responses of a linear thorax (SI): ``thorax`` (the
    :class:`~wingbeat.dynamics.thorax_linear.LinearThorax`), ``natural_frequencies``
    (f1 flapping, f2 rotation) [Hz] by eq. (7), ``modes`` (the
    :class:`~wingbeat.analysis.modal.ModalAnalysis` of J, B, K), ``response`` (the
    :class:`~wingbeat.analysis.modal.ThoraxFrequencyResponse` over ``frequencies`` [Hz])."""

    thorax: object
    natural_frequencies: np.ndarray
    modes: object
    frequencies: np.ndarray
    response: object


def thorax_mode_study(table) -> ThoraxModes:
    """The ``[studies.thorax_modes]`` table: the linear thorax with its parameters."""
    from wingbeat.analysis.modal import modal_analysis, thorax_frequency_response
    from wingbeat.dynamics.thorax_linear import LinearThorax

    names = ("transmission_ratio", "rotation_ratio", "spar_stiffness", "differential_stiffness",
             "flap_damping", "rotation_damping", "flap_inertia", "rotation_inertia")  # fmt: skip
    try:
        thorax = LinearThorax(**{n: getattr(table, n) for n in names})
    except ParameterError as err:
        raise DesignError(f"studies.thorax_modes.{err.key}", err.value, err.problem,
                          err.allowed) from None  # fmt: skip
    freqs = np.linspace(table.frequency_min, table.frequency_max, table.points)
    modes = modal_analysis(np.asarray(thorax.mass_matrix()), np.asarray(thorax.damping_matrix()),
                           np.asarray(thorax.stiffness_matrix()))  # fmt: skip
    return ThoraxModes(thorax, np.asarray(thorax.natural_frequencies()), modes, freqs,
                       thorax_frequency_response(thorax, freqs))  # fmt: skip


# ----------------------------------------------------------------------------------------
# wing differential
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DifferentialResult:
    """β from the spar phase Δ = α2 − α1 (SI): at the table's ``spar_phase`` exactly
    (``rotation``), by the small-angle map λΔ (``rotation_linear``) and by the tangent
    reading ``atan(λ sin Δ)`` (a chord free to stretch; ``rotation_tangent``); over the
    phase range the wing assembles in (``phases``, ``rotations``, ``rotations_linear``);
    ``ratio`` λ = L/h [-], ``max_phase`` [rad]; ``spar_length``, ``spar_separation`` [m]."""

    spar_phase: float
    rotation: float
    rotation_linear: float
    rotation_tangent: float
    phases: np.ndarray
    rotations: np.ndarray
    rotations_linear: np.ndarray
    ratio: float
    max_phase: float
    spar_length: float
    spar_separation: float


def wing_differential_study(table, differential) -> DifferentialResult:
    """The ``[studies.wing_differential]`` table on ``differential`` (a
    :class:`~wingbeat.mechanisms.wing_differential.WingDifferential`); DesignError at
    ``studies.wing_differential.spar_phase`` if the wing cannot assemble there."""
    import jax.numpy as jnp

    table.check(differential)
    lim = differential.max_phase
    lam = float(differential.ratio)
    d = table.spar_phase
    phases = np.linspace(-lim, lim, table.points) * (1 - 1e-9)
    return DifferentialResult(
        spar_phase=d, rotation=float(differential.rotation_of_phase(d)), rotation_linear=lam * d,
        rotation_tangent=float(np.arctan(lam * np.sin(d))), phases=phases,
        rotations=np.asarray(differential.rotation_of_phase(jnp.asarray(phases))),
        rotations_linear=lam * phases, ratio=lam, max_phase=lim,
        spar_length=float(differential.spar_length),
        spar_separation=float(differential.spar_separation),
    )  # fmt: skip


# ----------------------------------------------------------------------------------------
# trajectory and inverse kinematics (Fig. 15b)
# ----------------------------------------------------------------------------------------
def trajectory_study(table, differential, leading, lagging, max_deflection=None):
    """The ``[studies.trajectory]`` table: ``(trajectory, actuator trajectory)`` — the
    :class:`~wingbeat.control.wing_trajectory.SplitCycleTrajectory` and its
    :class:`~wingbeat.control.wing_trajectory.ActuatorTrajectory` through the design's
    transmissions (AssemblyError / DesignError at ``studies.trajectory`` if a spar or
    actuator cannot reach it; ``max_deflection`` [m] bounds the actuators)."""
    return table.trajectory(), table.actuators(differential, leading, lagging, max_deflection)


# ----------------------------------------------------------------------------------------
# force sensing (eqs. 8-10)
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ForceSensingResult:
    """Resolution of the strain-gauge spar (SI): ``moment_resolution`` [N m] for the
    smallest readable strain; ``force_resolution`` [N] of the inboard gauge for a load at
    ``load_position``; ``two_gauge_resolution`` [N] of the F_eq reconstruction (worst
    case, both gauges off by one step); the spar's ``second_moment`` [m⁴] and
    ``gauge_offset`` z [m]."""

    strain_resolution: float
    second_moment: float
    gauge_offset: float
    gauge_positions: np.ndarray
    load_position: float
    moment_resolution: float
    force_resolution: float
    two_gauge_resolution: float


def force_sensing_study(table) -> ForceSensingResult:
    """The ``[studies.force_sensing]`` table."""
    import jax.numpy as jnp

    from wingbeat.sensing.strain_gauge import StrainGaugeSpar, square_section

    inertia, z = square_section(table.side)
    x = np.asarray(table.gauge_positions, dtype=float)
    spar = StrainGaugeSpar(table.youngs_modulus, inertia, z, jnp.asarray(x))
    eps = table.strain_resolution
    lever = table.load_position - float(np.min(x))
    return ForceSensingResult(
        strain_resolution=eps, second_moment=float(inertia), gauge_offset=float(z),
        gauge_positions=x, load_position=table.load_position,
        moment_resolution=float(spar.moment_resolution(eps)),
        force_resolution=float(spar.force_resolution(eps, lever)),
        two_gauge_resolution=float(spar.two_gauge_force_resolution(eps)),
    )  # fmt: skip


# ----------------------------------------------------------------------------------------
# PD force control (eq. 11, Fig. 16)
# ----------------------------------------------------------------------------------------
def force_control_loop(table):
    """The :class:`~wingbeat.control.force_loop.ForceTrackingLoop` of the
    ``[studies.force_control]`` table (its :meth:`loop`: DesignError at the table's gain
    key if the closed loop would be unstable)."""
    return table.loop()


def force_control_study(table):
    """The ``[studies.force_control]`` table: ``(loop, tracking)`` — the loop and its
    :class:`~wingbeat.analysis.force_tracking.ForceTracking` over ``duration``."""
    from wingbeat.analysis.force_tracking import simulate_force_tracking

    loop = force_control_loop(table)
    return loop, simulate_force_tracking(loop, table.duration, n_samples=table.points)


# ----------------------------------------------------------------------------------------
# the nonlinear thorax at its drive, beside its linearisation
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ThoraxSteadyState:
    """The design's periodic steady state beside its linearisation about rest (SI).

    Attributes
    ----------
    run : VehicleRun
        The steady state of the nonlinear thorax (solution, cycle, outputs, power).
    linear : LinearThorax or None
        The 2-DOF model of eqs. (4)–(7) built from the same components, in actuator tip
        deflections (:func:`wingbeat.dynamics.mfi_thorax.linear_thorax`; undamped).
    natural_frequencies : (2,) [Hz]
        The linear model's flapping and rotation frequencies (NaN without it).
    linear_deflection : (2,) complex [m]
        The linear model's forced response of the leading and lagging actuator at the drive
        frequency, ``(K − ω² M)⁻¹ F`` (NaN without it; undamped, so it grows without bound
        near a natural frequency).
    linear_stroke_amplitude, linear_rotation_amplitude : [rad]
        Its ± stroke ``T |x1 + x2| / 2`` and rotation ``λ T |x2 − x1|``.
    mapped_stroke, mapped_rotation : (n,) [rad]
        The linear maps ``T (x1 + x2)/2``, ``λ T (x2 − x1)`` applied to the nonlinear
        orbit's deflections (wing 0), beside its exact angles in ``run.cycle``.
    deflection : (n, 4) [m]
        The orbit's actuator deflections.
    spar_phase : (n,) [rad]
        α2 − α1 of wing 0 on the orbit (its limit: ``max_phase``).
    max_phase : [rad]
    """

    run: object
    linear: object | None
    natural_frequencies: np.ndarray
    linear_deflection: np.ndarray
    linear_stroke_amplitude: float
    linear_rotation_amplitude: float
    mapped_stroke: np.ndarray
    mapped_rotation: np.ndarray
    deflection: np.ndarray
    spar_phase: np.ndarray
    max_phase: float

    @property
    def success(self) -> bool:
        """The steady state converged."""
        return bool(self.run.success)


def thorax_steady_state(table, resolved, progress=None) -> ThoraxSteadyState:
    """The ``[studies.thorax_steady_state]`` table: the design's steady state by
    `wingbeat.studies.steady.solve` (and its cycle, outputs and power balance), and
    the linear model from the same components at the same drive. A solve that fails is
    returned with its message (a transient that takes the spars past the differential's
    phase limit ends in non-finite wing angles, and so fails)."""
    import jax.numpy as jnp

    from wingbeat.analysis.periodic import arrays_as_leaves
    from wingbeat.dynamics.mfi_thorax import linear_thorax
    from wingbeat.studies.flapping_cycle import flapping_cycle
    from wingbeat.studies.steady import solve
    from wingbeat.studies.vehicle_run import VehicleRun, cycle_outputs

    say = progress or (lambda _msg: None)
    system = arrays_as_leaves(resolved.system)
    kin = system.kinematics
    nan2 = np.full(2, np.nan)
    lin, freqs, xl, a_lin, r_lin = None, nan2, nan2 + 0j, np.nan, np.nan
    t0 = float(kin.leading.transmission_ratio(0.0))
    lam = float(kin.differential.ratio)
    if table.linear:
        lin = linear_thorax(system)
        freqs = np.asarray(lin.natural_frequencies())
        xl = linear_response(system, lin)
        a_lin = t0 * abs(xl[0] + xl[1]) / 2
        r_lin = lam * t0 * abs(xl[1] - xl[0])
    say("thorax steady state (nonlinear)")
    sol = solve(system, resolved.design.solver)
    if not sol.success:
        run = VehicleRun(resolved, sol, None, {}, {})
        empty = np.zeros(0)
        return ThoraxSteadyState(run, lin, freqs, xl, a_lin, r_lin, empty, empty,
                                 np.zeros((0, 4)), empty, kin.differential.max_phase)  # fmt: skip
    say("thorax cycle metrics")
    cycle = flapping_cycle(system, sol)
    outputs, power = cycle_outputs(system, sol)
    q = np.asarray(sol.state)[:, :4]
    a1, a2 = kin.spar_angles(jnp.asarray(q.T))
    phase = np.asarray(a2[0] - a1[0])
    return ThoraxSteadyState(
        run=VehicleRun(resolved, sol, cycle, outputs, power), linear=lin,
        natural_frequencies=freqs, linear_deflection=xl, linear_stroke_amplitude=float(a_lin),
        linear_rotation_amplitude=float(r_lin), mapped_stroke=t0 * (q[:, 0] + q[:, 1]) / 2,
        mapped_rotation=lam * t0 * (q[:, 1] - q[:, 0]), deflection=q, spar_phase=phase,
        max_phase=kin.differential.max_phase,
    )  # fmt: skip


# ----------------------------------------------------------------------------------------
# stroke-by-stroke amplitude control on the nonlinear thorax
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StrokeControl:
    """The ``[studies.stroke_control]`` result (SI): ``loop`` (the
    :class:`~wingbeat.control.stroke_loop.StrokeAmplitudeLoop`), ``run`` (its
    :class:`~wingbeat.control.stroke_loop.StrokeLoopRun`) and ``gain`` G, the linearised
    thorax's half stroke per volt at the drive frequency [rad/V] that set K_p."""

    loop: object
    run: object
    gain: float

    @property
    def success(self) -> bool:
        """The loop's integration completed."""
        return bool(self.run.success)


def linear_stroke_gain(system) -> float:
    """G = dA/du [rad/V]: the half stroke amplitude per volt of drive amplitude of the
    linearised thorax (:func:`wingbeat.dynamics.mfi_thorax.linear_thorax`, undamped) at
    the drive frequency, through the linear map T (x1 + x2)/2."""
    from wingbeat.dynamics.mfi_thorax import linear_thorax

    x = linear_response(system, linear_thorax(system))
    t0 = float(system.kinematics.leading.transmission_ratio(0.0))
    return float(t0 * abs(x[0] + x[1]) / 2 / float(system.drives[0].amplitude))


def linear_response(system, linear) -> np.ndarray:
    """The forced response ``(K − ω² M)⁻¹ F`` of the ``linear`` thorax (a
    :class:`~wingbeat.dynamics.thorax_linear.LinearThorax` in actuator tip deflections)
    to the left wing's two drives of ``system`` at their frequency: the complex
    deflection amplitudes of the leading and lagging actuators [m] (undamped: unbounded
    at a natural frequency)."""
    drives = system.drives[:2]
    w = 2 * np.pi * float(drives[0].frequency)
    force = np.array([float(system.actuators[k].force_per_volt) * float(d.amplitude)
                      * np.exp(1j * float(d.phase)) for k, d in enumerate(drives)])  # fmt: skip
    dyn = np.asarray(linear.stiffness_matrix()) - w**2 * np.asarray(linear.mass_matrix())
    return np.linalg.solve(dyn.astype(complex), force)


def stroke_control_study(table, resolved, progress=None) -> StrokeControl:
    """The ``[studies.stroke_control]`` table on the design's nonlinear thorax."""
    from wingbeat.analysis.periodic import arrays_as_leaves
    from wingbeat.control.stroke_loop import (
        StrokeAmplitudeLoop,
        simulate_stroke_loop,
        stroke_loop_gains,
    )

    (progress or (lambda _m: None))("stroke-by-stroke amplitude control")
    system = arrays_as_leaves(resolved.system)
    gain = linear_stroke_gain(system)
    ctrl = stroke_loop_gains(gain, fraction=table.fraction)
    loop = StrokeAmplitudeLoop(system, ctrl, table.target_stroke_amplitude,
                               float(system.drives[0].amplitude), table.voltage_min,
                               table.voltage_max)  # fmt: skip
    run = simulate_stroke_loop(loop, table.strokes, settle_tolerance=table.settle_tolerance)
    return StrokeControl(loop, run, gain)


# ----------------------------------------------------------------------------------------
# the actuators
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class UnimorphResult:
    """A unimorph actuator of the design at its drive amplitude (SI): tip ``stiffness``
    [N/m], ``free_deflection`` [m] and ``blocked_force`` [N] (laminate calculator,
    :meth:`~wingbeat.actuators.piezo.BendingActuator.unimorph`) at ``voltage`` [V]."""

    voltage: float
    stiffness: float
    free_deflection: float
    blocked_force: float


def unimorph_result(resolved) -> UnimorphResult | None:
    """The design's unimorph at its drive amplitude, or None for another actuator."""
    act = resolved.design.actuator
    if not hasattr(act, "bender"):
        return None
    bender = act.bender()
    v = float(getattr(resolved.design.drive, "amplitude", 1.0))
    return UnimorphResult(v, float(bender.stiffness), float(bender.free_deflection(v)),
                          float(bender.blocked_force(v)))  # fmt: skip


# ----------------------------------------------------------------------------------------
# the run
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MFIThoraxRun:
    """Every MFI study of a design (None where the design has no table).

    ``trajectory`` is ``(SplitCycleTrajectory, ActuatorTrajectory)``, ``force_control``
    ``(ForceTrackingLoop, ForceTracking)``. ``success`` is that of the force-tracking
    integration (the only iterative solve; True without one)."""

    resolved: object
    two_stage: TwoStageResult | None
    flexures: FlexureResult | None
    thorax_modes: ThoraxModes | None
    wing_differential: DifferentialResult | None
    trajectory: tuple | None
    force_sensing: ForceSensingResult | None
    force_control: tuple | None
    steady_state: ThoraxSteadyState | None = None
    stroke_control: StrokeControl | None = None
    actuator: UnimorphResult | None = None

    @property
    def success(self) -> bool:
        """Every solve converged (force tracking, steady state, stroke control)."""
        ok = self.force_control is None or bool(self.force_control[1].success)
        ok = ok and (self.steady_state is None or self.steady_state.success)
        return ok and (self.stroke_control is None or self.stroke_control.success)

    @property
    def message(self) -> str:
        """The solvers' messages ("no iterative solve" if there were none)."""
        parts = []
        if self.steady_state is not None:
            parts.append(f"steady state: {self.steady_state.run.message}")
        if self.force_control is not None:
            parts.append(f"force tracking: {self.force_control[1].message}")
        if self.stroke_control is not None:
            parts.append(f"stroke control: {self.stroke_control.run.message}")
        return "; ".join(parts) or "no iterative solve"


def thorax_parts(resolved):
    """``(leading, lagging, differential, stroke)``: the design's two-stage transmissions,
    its wing differential and the actuator stroke its transmission is checked over [m]
    (None if not given)."""
    kin = resolved.system.kinematics
    return kin.leading, kin.lagging, kin.differential, getattr(resolved.design.transmission,
                                                               "stroke", None)  # fmt: skip


def run_mfi_thorax(resolved, progress=None) -> MFIThoraxRun:
    """Run every ``[studies.*]`` MFI table of ``resolved`` (an ``mfi-thorax`` design).

    Parameters
    ----------
    resolved : ResolvedVehicle
    progress : callable(str) or None
        Called with a short status before each study.
    """
    say = progress or (lambda _msg: None)
    st = resolved.design.studies
    leading, lagging, differential, stroke = thorax_parts(resolved)
    out = dict.fromkeys(("two_stage", "flexures", "thorax_modes", "wing_differential",
                         "trajectory", "force_sensing", "force_control", "steady_state",
                         "stroke_control"))  # fmt: skip
    if st.two_stage is not None:
        say("two-stage transmission")
        out["two_stage"] = two_stage_study(st.two_stage, leading)
    if st.flexures is not None:
        say("flexures")
        out["flexures"] = flexure_study(st.flexures)
    if st.thorax_modes is not None:
        say("linear thorax modes")
        out["thorax_modes"] = thorax_mode_study(st.thorax_modes)
    if st.wing_differential is not None:
        say("wing differential")
        out["wing_differential"] = wing_differential_study(st.wing_differential, differential)
    if st.trajectory is not None:
        say("trajectory inverse kinematics")
        out["trajectory"] = trajectory_study(st.trajectory, differential, leading, lagging,
                                             stroke)  # fmt: skip
    if st.force_sensing is not None:
        out["force_sensing"] = force_sensing_study(st.force_sensing)
    if st.force_control is not None:
        say("force control")
        out["force_control"] = force_control_study(st.force_control)
    if st.thorax_steady_state is not None:
        out["steady_state"] = thorax_steady_state(st.thorax_steady_state, resolved, say)
    if st.stroke_control is not None:
        out["stroke_control"] = stroke_control_study(st.stroke_control, resolved, say)
    return MFIThoraxRun(resolved=resolved, actuator=unimorph_result(resolved), **out)
