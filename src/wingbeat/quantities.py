"""One registry of the quantities wingbeat reports: name, long label, SI unit and the one
display unit each is shown in — by the CLI summary (its JSON keys carry the display
unit), netCDF attributes (``units`` is SI, ``long_name`` the label), comparison tables
and every plot. So the same quantity reads in the same unit everywhere.

Amplitudes are named for what they are: ``_pp`` is peak to peak (max − min over a
cycle), ``_amp`` half of that (the ± amplitude).

A summary key is ``<name>_<unit slug>[_<qualifier>]`` (``stroke_pp_deg_left``,
``mean_roll_torque_mN_mm_uncut``); a dimensionless quantity has no slug
(``max_floquet_multiplier``). :func:`lookup` parses such a key back. Pure Python: importing
this module imports neither JAX nor numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["QUANTITIES", "Quantity", "annotate", "lookup", "quantity", "variable"]


@dataclass(frozen=True)
class Quantity:
    """A reported quantity. ``factor`` converts SI to the display unit
    (display = SI × factor); ``signed`` quantities take a diverging colour map."""

    name: str
    long_name: str
    si_unit: str
    unit: str
    factor: float = 1.0
    signed: bool = False

    @property
    def slug(self) -> str:
        """The display unit as it appears in a summary key ("mN·mm" -> "mN_mm")."""
        return _SLUGS[self.unit]

    @property
    def label(self) -> str:
        """Axis label: long name and display unit, e.g. ``"peak motor torque [mN·m]"``."""
        return f"{self.long_name} [{self.unit}]" if self.unit != "1" else self.long_name

    def key(self, qualifier: str = "") -> str:
        """The summary key of this quantity (``qualifier`` e.g. "left", "uncut")."""
        parts = (
            [self.name] + ([self.slug] if self.slug else []) + ([qualifier] if qualifier else [])
        )
        return "_".join(parts)

    def display(self, si):
        """An SI value (float or array) in the display unit."""
        return si * self.factor

    def attrs(self) -> dict:
        """netCDF attributes of a variable holding this quantity in SI."""
        return {"units": self.si_unit, "long_name": self.long_name}


#: display unit -> its form inside a summary key
_SLUGS = {
    "deg": "deg", "deg/s²": "deg_s2", "Hz": "hz", "mN": "mN", "gf": "gf", "mN·mm": "mN_mm",
    "mN·m": "mN_m", "mW": "mW", "A": "A", "V": "V", "rpm": "rpm", "µm": "um", "mm": "mm",
    "s": "s", "ms": "ms", "%": "pct", "mN/mm": "mN_per_mm", "mN·mm/rad": "mN_mm_per_rad",
    "rad/m": "rad_per_m", "deg/s": "deg_s", "g·mm²": "g_mm2", "MPa": "MPa", "m/s": "m_s", "1": "",
    "µN": "uN", "deg/V": "deg_per_V",
}  # fmt: skip

DEG = 180.0 / math.pi
RPM = 60.0 / (2.0 * math.pi)
GF = 1.0 / 9.80665e-3  # N -> gram-force


def _q(name, long_name, si, unit, factor=1.0, signed=False) -> Quantity:
    return Quantity(name, long_name, si, unit, factor, signed)


def _angles(*rows) -> list[Quantity]:
    return [_q(n, ln, "rad", "deg", DEG, signed) for n, ln, signed in rows]


_ALL: list[Quantity] = [
    # wing motion over a cycle
    *_angles(
        ("stroke", "stroke angle φ", True),
        ("rotation", "wing rotation ψ", True),
        ("pitch", "wing pitch θ", True),
        ("stroke_pp", "stroke amplitude, peak to peak", False),
        ("stroke_amp", "stroke amplitude, ±", False),
        ("kinematic_stroke_pp", "kinematic stroke amplitude, peak to peak", False),
        ("rotation_amp", "rotation amplitude, ±", False),
        ("pitch_amp", "pitch amplitude, ±", False),
        ("rotation_phase_lag", "rotation phase lag behind stroke", True),
        ("rotation_lag", "rotation phase lag behind stroke", True),
        ("amplitude_difference", "stroke amplitude difference right − left, peak to peak", True),
        ("amplitude_difference_experiment_min", "smallest measured amplitude difference", True),
        ("mid_stroke_angle_of_attack", "angle of attack at mid-stroke", False),
        ("tip_twist_amplitude", "wing tip twist relative to the root, ±", False),
        ("pitch_deviation_rms", "RMS pitch deviation from the no-free-play cycle", False),
        ("pitch_deviation_max", "largest pitch deviation from the no-free-play cycle", False),
        ("eq1_vs_loop_closure_max", "largest difference, eq. (1) vs loop closure", False),
        # linkages and servos
        ("theta1", "TEC design angle θ1", False),
        ("theta2", "TEC design angle θ2", False),
        ("theta4", "TEC pitching-yawing arm angle θ4", False),
        ("design_twist", "design trailing-edge twist", False),
        ("grid_theta1", "grid optimum θ1", False),
        ("grid_theta2", "grid optimum θ2", False),
        ("twist", "trailing-edge twist", True),
        ("twist_input", "trailing-edge twist input", True),
        ("twist_commands", "trailing-edge twist commands", True),
        ("servo_backlash", "servo backlash (full band)", False),
        ("backlash", "servo backlash (full band)", False),
        ("root_band", "free-play band at the wing root, ±", False),
        ("crank_angle", "crank angle", True),
    ),
    _q("yaw_accel", "yaw angular acceleration", "rad/s^2", "deg/s²", DEG, True),
    _q("yaw_accel_order", "order of the yaw acceleration", "rad/s^2", "deg/s²", DEG),
    # frequencies and times
    _q("flap_frequency", "flapping frequency", "Hz", "Hz"),
    _q("flap_frequency_min", "lowest flapping frequency", "Hz", "Hz"),
    _q("frequency", "flapping frequency", "Hz", "Hz"),
    _q("drive_frequency", "drive frequency", "Hz", "Hz"),
    _q("target_frequency", "target flapping frequency", "Hz", "Hz"),
    _q("resonance", "resonance frequency", "Hz", "Hz"),
    _q("period", "wingbeat period", "s", "s"),
    _q("time", "time", "s", "ms", 1e3),
    # forces and torques
    _q("mean_lift", "cycle-mean lift", "N", "mN", 1e3),
    _q("thrust", "cycle-mean thrust", "N", "gf", GF),
    _q("actuator_force_amplitude", "actuator force amplitude", "N", "mN", 1e3),
    _q("max_drive_force", "peak actuator force", "N", "mN", 1e3),
    _q("drive_force", "actuator force", "N", "mN", 1e3, True),
    _q("mean_roll_torque", "cycle-mean roll torque", "N m", "mN·mm", 1e6, True),
    _q("rms_roll_torque", "RMS roll torque", "N m", "mN·mm", 1e6),
    _q("mean_yaw_torque", "cycle-mean yaw torque", "N m", "mN·mm", 1e6, True),
    _q("rms_yaw_torque", "RMS yaw torque", "N m", "mN·mm", 1e6),
    _q("mean_pitch_torque", "cycle-mean pitch torque", "N m", "mN·mm", 1e6, True),
    _q("yaw_torque", "cycle-mean yaw torque", "N m", "mN·mm", 1e6, True),
    _q("yaw_torque_order", "order of the yaw torque", "N m", "mN·mm", 1e6),
    _q("roll_moment", "control roll moment", "N m", "mN·mm", 1e6, True),
    _q("pitch_moment", "control pitch moment", "N m", "mN·mm", 1e6, True),
    _q("yaw_moment", "control yaw moment", "N m", "mN·mm", 1e6, True),
    _q("control_moment", "control moment", "N m", "mN·mm", 1e6, True),
    _q("control_moment_vectors", "control moments (roll, pitch, yaw)", "N m", "mN·mm", 1e6, True),
    _q("max_motor_torque", "peak motor torque", "N m", "mN·m", 1e3),
    _q("motor_torque", "motor torque", "N m", "mN·m", 1e3, True),
    _q("max_aero_torque", "peak aerodynamic torque at the crank", "N m", "mN·m", 1e3),
    _q("max_aero_root_moment", "peak aerodynamic moment at the wing root", "N m", "mN·m", 1e3),
    _q("max_root_moment", "peak moment at the wing root", "N m", "mN·m", 1e3),
    _q(
        "max_abs_multiplier",
        "peak constraint torque of the locked differential",
        "N m",
        "mN·mm",
        1e6,
    ),  # fmt: skip
    _q("aero_stroke_torque", "aerodynamic torque about the stroke axis", "N m", "mN·m", 1e3, True),
    # electrical, speed, power
    _q("max_current", "peak motor current", "A", "A"),
    _q("current", "motor current", "A", "A", 1.0, True),
    _q("voltage", "supply voltage", "V", "V"),
    _q("target_voltage", "supply voltage of the target", "V", "V"),
    _q("max_motor_speed", "peak motor speed", "rad/s", "rpm", RPM),
    _q("motor_speed", "motor speed", "rad/s", "rpm", RPM, True),
    _q("mean_actuator_power", "cycle-mean actuator power", "W", "mW", 1e3),
    _q("mean_aero_power", "cycle-mean aerodynamic power", "W", "mW", 1e3),
    _q("mean_stroke_power", "cycle-mean power into the stroke", "W", "mW", 1e3),
    _q("power", "power", "W", "mW", 1e3, True),
    # lengths
    _q("max_actuator_deflection", "peak actuator deflection", "m", "µm", 1e6),
    _q("deflection", "actuator deflection", "m", "µm", 1e6, True),
    _q("delta1_amplitude", "power actuator amplitude δ1", "m", "µm", 1e6),
    _q("free_play", "free play at the control arm", "m", "mm", 1e3),
    *(_q(n, f"TEC link {n}", "m", "mm", 1e3) for n in ("r1", "r2", "h1", "h2", "h3")),
    _q("span", "wing span", "m", "mm", 1e3),
    _q("thickness", "wing sheet thickness", "m", "mm", 1e3),
    _q("actuator_stiffness", "actuator stiffness", "N/m", "mN/mm"),
    _q("root_stiffness", "wing-root pitch stiffness", "N m/rad", "mN·mm/rad", 1e6),
    _q("hinge_stiffness", "wing-hinge stiffness", "N m/rad", "mN·mm/rad", 1e6),
    _q("flexure_stiffness", "transmission flexure stiffness", "N m/rad", "mN·mm/rad", 1e6),
    _q("transmission_ratio", "transmission ratio at rest", "rad/m", "rad/m"),
    _q("stress", "peak bending stress at the wing root", "Pa", "MPa", 1e-6),
    _q("allowable_stress", "allowable stress of the wing material", "Pa", "MPa", 1e-6),
    # ratios and counts
    _q("yaw_reduction", "reduction of the cycle-mean yaw torque", "1", "%", 100.0, True),
    _q("max_floquet_multiplier", "largest Floquet multiplier modulus", "1", "1"),
    _q("power_balance_residual", "power balance residual (relative)", "1", "1"),
    _q(
        "amplitude_difference_variation_over_band",
        "variation of the difference over the band",
        "1",
        "1",
    ),  # fmt: skip
    _q("peak_ratio", "peak of dφ/dθ over its mean", "1", "1"),
    _q("gear_ratio", "gear ratio", "1", "1"),
    _q("gear_ratios_meeting_target", "gear ratios that reach the target", "1", "1"),
    _q(
        "largest_gear_ratio_meeting_target", "largest gear ratio that reaches the target", "1", "1"
    ),  # fmt: skip
    _q("rod_ratio", "connecting rod over crank offset, ℓ₀/a", "1", "1"),
    _q("crank_ratio", "crank radius over crank offset, R/a", "1", "1"),
    _q("safety_factor", "safety factor of the wing root", "1", "1"),
    _q("required_safety_factor", "required safety factor", "1", "1"),
    _q("half_wave_asymmetry", "half-wave asymmetry of the force", "1", "1"),
    _q("added_harmonics", "force harmonics added by free play", "N", "gf", GF),
    _q("failed_points", "failed points", "1", "1"),
    _q("sweep_points", "sweep points", "1", "1"),
    _q("sweep_failures", "failed sweep points", "1", "1"),
    _q("free_stream", "free-stream speed", "m/s", "m/s"),
    # the papers' design values, as the cases list them beside wingbeat's
    _q("built_crank_radius", "crank radius as built", "m", "mm", 1e3),
    _q("built_crank_offset", "crank offset a as built", "m", "mm", 1e3),
    _q("built_rod_length", "connecting-rod length as built", "m", "mm", 1e3),
    _q("a_N", "normal-force coefficient a_N", "1", "1"),
    _q("integrator_rtol", "integrator relative tolerance", "1", "1"),
    *(_q(f"L{i}", f"four-bar link L{i}", "m", "µm", 1e6) for i in range(1, 5)),
    _q("yaw_inertia", "body yaw inertia", "kg m^2", "g·mm²", 1e9),
    _q("delta2", "control actuator offset δ2", "m", "µm", 1e6, True),
    _q("left_multiplier", "left twist command per input", "1", "1", 1.0, True),
    _q("right_multiplier", "right twist command per input", "1", "1", 1.0, True),
    _q("shaft_length", "TEC shaft length", "m", "mm", 1e3),
    _q("shaft_spacing", "TEC shaft spacing", "m", "mm", 1e3),
    _q("l1", "TEC link l1", "m", "mm", 1e3),
    _q("l2", "TEC link l2", "m", "mm", 1e3),
    _q("mean_length", "mean of r1 and r2", "m", "mm", 1e3),
    _q("length_difference", "r1 − r2", "m", "mm", 1e3, True),
]

# Time series and grids in the written netCDF files (SI there; labels in plots).
_ALL += [
    *_angles(
        ("phi", "stroke angle φ", True),
        ("psi", "wing pitch ψ", True),
        ("theta", "crank angle θ", True),
        ("amplitude", "stroke amplitude, ±", False),
        ("shaft_twist", "trailing-edge shaft twist", True),
        ("tip_twist", "wing tip twist relative to the root", True),
        ("servo_angle", "servo output angle", True),
        ("angle_of_attack", "angle of attack", True),
        ("stroke_pp_eq1", "stroke amplitude, peak to peak, by eq. (1)", False),
        ("stroke_pp_closure", "stroke amplitude, peak to peak, by loop closure", False),
    ),
    _q("phi_dot", "stroke rate φ̇", "rad/s", "deg/s", DEG, True),
    _q("psi_dot", "pitch rate ψ̇", "rad/s", "deg/s", DEG, True),
    _q("theta_dot", "crank speed θ̇", "rad/s", "rpm", RPM, True),
    _q("phi_ddot", "stroke acceleration φ̈", "rad/s^2", "deg/s²", DEG, True),
    _q("dphi_dtheta", "stroke angle per crank angle dφ/dθ", "1", "1", 1.0, True),
    _q("torque", "aerodynamic torque about the stroke axis", "N m", "mN·m", 1e3, True),
    _q("aero_torque", "aerodynamic torque about the stroke axis", "N m", "mN·m", 1e3, True),
    _q("force_B", "force on each wing, body frame", "N", "mN", 1e3, True),
    _q("aero_force_B", "aerodynamic force on each wing, body frame", "N", "mN", 1e3, True),
    _q("torque_B", "torque of each wing, body frame", "N m", "mN·mm", 1e6, True),
    _q("aero_torque_B", "aerodynamic torque of each wing, body frame", "N m", "mN·mm", 1e6, True),
    _q("moment_cm_B", "moment about the centre of mass, body frame", "N m", "mN·mm", 1e6, True),
    _q("mean_torque_B", "cycle-mean torque, body frame", "N m", "mN·mm", 1e6, True),
    _q("root_moment", "moment at the wing root", "N m", "mN·m", 1e3, True),
    _q("servo_torque", "servo output torque", "N m", "mN·m", 1e3, True),
    _q("stroke_torque", "torque driving the stroke", "N m", "mN·m", 1e3, True),
    _q("multiplier", "constraint torque of the locked differential", "N m", "mN·mm", 1e6, True),
    _q("state", "state vector (q, q̇)", "SI (q, q_dot)", "1"),
    _q("floquet_abs", "Floquet multiplier moduli", "1", "1"),
    _q("floquet_multiplier", "Floquet multiplier", "1", "1"),
    _q("success", "point solved (1) or failed (0)", "1", "1"),
]

# The MFI thorax (Yan et al. 2001): its transmission, flexures, modes, sensing and control.
_ALL += [
    *_angles(
        ("spar_swing", "spar motion between the singular positions", False),
        ("spar_angle", "spar angle", True),
        ("cable_spar_angle", "spar angle of the cable-driven four-bar", True),
        ("spar_phase", "spar phase α2 − α1", True),
        ("inverse_kinematics_error", "largest forward-map error of the inverse kinematics", False),
        ("response_phase", "phase of the response", True),
        ("joint_angle", "angle between the links at the joint", False),
    ),
    _q("stiffness_ratio", "stiffness ratio", "1", "1"),
    _q("free_deflection", "unloaded actuator tip deflection", "m", "µm", 1e6, True),
    _q("blocked_force", "actuator blocked force", "N", "mN", 1e3, True),
    _q("stroke_number", "stroke (wingbeat) number", "1", "1"),
    _q("settled_stroke", "first stroke from which the error stays within tolerance", "1", "1"),
    _q("stroke_gain", "half stroke per volt of drive, linearised", "rad/V", "deg/V", DEG),
    _q("differential_ratio", "spar length over spar separation, L/h", "1", "1"),
    _q("spar_ratio", "transmission ratio dθ/dδ", "rad/m", "rad/m"),
    _q("input_swing", "actuator input between the singular positions", "m", "µm", 1e6),
    _q("cable_radius", "cable lever arm of the cable-driven four-bar", "m", "mm", 1e3),
    _q("cable_deflection", "cable displacement", "m", "µm", 1e6, True),
    _q("assembly_margin", "four-bar assembly margin", "1", "1"),
    _q("l_min", "shortest flexure for the joint angle, eq. (3)", "m", "mm", 1e3),
    _q("l_min_floor", "shortest l_min over every Poisson's ratio", "m", "mm", 1e3),
    _q("yield_radius", "flexure yield radius ρ_Y", "m", "mm", 1e3),
    _q("poissons_ratio", "Poisson's ratio", "1", "1"),
    _q("flexure_length", "flexure length", "m", "mm", 1e3),
    _q("flexure_thickness", "flexure thickness", "m", "µm", 1e6),
    _q("flexure_surface_stress", "peak flexure surface stress per cycle", "Pa", "MPa", 1e-6),
    _q("fatigue_life", "fatigue life", "1", "1"),
    _q("required_cycles", "required cycles", "1", "1"),
    _q("lasting_flexure_length", "shortest flexure that lasts the required cycles", "m", "mm", 1e3),
    _q("response_peak", "peak of the frequency response", "Hz", "Hz"),
    _q("modal_damping_ratio", "modal damping ratio", "1", "1"),
    _q("relative_response", "response over its static value", "1", "1"),
    _q("force_resolution", "force resolution", "N", "µN", 1e6),
    _q("moment_resolution", "bending-moment resolution", "N m", "mN·mm", 1e6),
    _q("tracking_rms_error", "RMS force-tracking error, of the reference range", "1", "%", 100.0),
    _q("tracking_peak_error", "peak force-tracking error, of the reference range", "1", "%", 100.0),
    _q("proportional_gain", "proportional gain K_p", "1", "1"),
    _q("derivative_gain", "derivative gain K_d", "s", "ms", 1e3),
    _q("control_bandwidth", "closed-loop natural frequency", "Hz", "Hz"),
    _q("plant_natural_frequency", "open-loop natural frequency of the plant", "Hz", "Hz"),
    _q("reference_force", "reference force", "N", "mN", 1e3, True),
    _q("sensed_force", "sensed spar force k_s x", "N", "mN", 1e3, True),
    _q("command_force", "actuator force command", "N", "mN", 1e3, True),
]

#: name -> Quantity
QUANTITIES: dict[str, Quantity] = {q.name: q for q in _ALL}
assert len(QUANTITIES) == len(_ALL), "a quantity is registered twice"
assert all(q.unit in _SLUGS for q in _ALL)


def quantity(name: str) -> Quantity:
    """The registered quantity ``name`` (KeyError naming the registry if unknown)."""
    try:
        return QUANTITIES[name]
    except KeyError:
        raise KeyError(f"{name!r} is not a quantity in wingbeat.quantities") from None


def variable(name: str) -> Quantity | None:
    """The registered quantity of a netCDF variable or sweep metric ``name`` (SI, no unit
    slug): the longest registered name equal to ``name`` or followed by ``_qualifier``
    (``"stroke_pp_left"`` -> stroke_pp). None if none fits."""
    best = None
    for q in QUANTITIES.values():
        if (name == q.name or name.startswith(q.name + "_")) and (
            best is None or len(q.name) > len(best.name)
        ):
            best = q
    return best


def annotate(ds):
    """Give every registered variable and coordinate of the xarray Dataset ``ds`` its
    registry ``long_name`` (one already set is kept) and return ``ds``. A variable whose
    ``units`` attribute is not the registry's SI unit for its name is left as it is (a
    name that merely starts like a registered one); the suite checks that every written
    variable ends up with ``units`` and ``long_name``."""
    for name in [*ds.data_vars, *ds.coords]:
        q = variable(str(name))
        attrs = ds[name].attrs
        if q is not None and attrs.get("units", q.si_unit) == q.si_unit:
            attrs.setdefault("long_name", q.long_name)
            attrs.setdefault("units", q.si_unit)
    return ds


def lookup(key: str) -> tuple[Quantity, str] | None:
    """Parse a summary key into (quantity, qualifier): the longest registered name that
    ``key`` starts with and whose unit slug follows it (``"stroke_pp_deg_left"`` ->
    (stroke_pp, "left")). None if no registered quantity fits."""
    best = None
    for q in QUANTITIES.values():
        head = q.name + (f"_{q.slug}" if q.slug else "")
        if key == head or key.startswith(head + "_"):
            if best is None or len(q.name) > len(best[0].name):
                best = (q, key[len(head) + 1 :])
    return best


# ----------------------------------------------------------------------------------------
# Drawn in figures only (issue 14, figures): quantities the plots show that no summary
# key reports. Kept in this block of their own, apart from the reported ones above.
# ----------------------------------------------------------------------------------------
_PLOTTED: list[Quantity] = [
    _q("cycle_phase", "time in wingbeat periods, t/T", "1", "1"),
    _q("log_sensitivity", "normalised sensitivity ∂ log M / ∂ log p", "1", "1", signed=True),
    _q("roll_torque", "roll torque on the airframe", "N m", "mN·mm", 1e6, True),
    _q("vertical_force", "vertical force, both wings", "N", "gf", GF, True),
    _q("pitch_change", "wing pitch change from the no-free-play cycle", "rad", "deg", DEG, True),
    _q("harmonic", "harmonic of the flapping frequency", "1", "1"),
    _q("force_harmonic", "force amplitude of the harmonic", "N", "gf", GF),
]
assert not {q.name for q in _PLOTTED} & QUANTITIES.keys(), "a plotted quantity is reported"
QUANTITIES.update({q.name: q for q in _PLOTTED})
assert all(q.unit in _SLUGS for q in _PLOTTED)
