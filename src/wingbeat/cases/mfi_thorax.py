"""Case ``mfi-thorax``: Yan, Wood, Avadhanula, Sitti & Fearing, *Towards flapping wing
control for a micromechanical flying insect* (the citation: :data:`REFERENCE`).

The design is ``mfi_thorax.toml`` next to this file (what is read, assumed or
illustrative, and why, is written there). This module holds only the paper's published
values and builds the "paper vs wingbeat" rows from the run's summary.
"""

from __future__ import annotations

import numpy as np

from wingbeat.cases.references import REFERENCES
from wingbeat.cases.rows import NOT_COMPARABLE, Row, at_least, holds, within

REFERENCE = REFERENCES["mfi-thorax"]

PAPER = {
    "resonance_hz_flap": 81.9,  # eq. (7) with the printed parameters, Sec. 3.1
    "resonance_hz_rotation": 55.3,
    "resonance_hz_measured_leading": 38.0,  # Sec. 3.2, measured
    "resonance_hz_measured_lagging": 32.0,
    "spar_swing_deg": 180.0,  # Fig. 3(b): "over 180 deg" for ...
    "input_swing_um": 100.0,  # ... 0.1 mm of input (ideal pin joints)
    "transmission_ratio_rad_per_m_prototype": 7000.0,  # later prototypes: about 0.007 rad/µm
    "cable_spar_angle_deg": 70.0,  # Fig. 2(a): ±0.25 mm "should provide as much as ±70 deg"
    "l_min_mm_steel": 10.3,  # Sec. 2.3
    "l_min_mm_polyester": 0.38,
    "stiffness_ratio_thickness_halved": 8.0,  # Sec. 2.3: 12.5 -> 6.25 µm, "a factor of 8"
    "rotation_deg_at_12deg_phase": 45.0,  # Sec. 2.2
    "max_actuator_deflection_um": 50.0,  # Fig. 15(b), read off the plot (about ±0.05 mm)
    "force_resolution_uN": 10.0,  # Sec. 4: "less than 10 µN"
}

_READ = "read off the figure"


def comparison(run) -> list[Row]:
    """Paper-vs-wingbeat rows for every number the paper states, misses included."""
    from wingbeat.reports.mfi_thorax import summary

    s = summary(run)
    rows: list[Row] = []
    modes = s.get("thorax_modes")
    if modes is not None:
        f = modes["resonance_hz"]
        for mode, label in (("flap", "f1, flapping (in-phase) mode"),
                            ("rotation", "f2, rotation (out-of-phase) mode")):  # fmt: skip
            ref = PAPER[f"resonance_hz_{mode}"]
            rows.append(Row(f"{label}, eq. (7)", f"{ref:g}", f"{f[mode]:.3f}", "Hz",
                            *within(f[mode], ref, abs=0.1, unit="Hz"),
                            "the printed parameters of Sec. 3.1 (T = 50, λ = 1.25)"))  # fmt: skip
        meas = (PAPER["resonance_hz_measured_leading"], PAPER["resonance_hz_measured_lagging"])
        rows.append(Row("f1, f2 against the measured resonances", f"{meas[0]:g}; {meas[1]:g} "
                        "(measured, leading; lagging spar)", f"{f['flap']:.1f}; {f['rotation']:.1f}",
                        "Hz", *within([f["flap"], f["rotation"]], np.mean(meas), rel=0.25),
                        "the paper's own model misses its measurement the same way: its stiffness "
                        "ignores the flexures' translational compliance and its transmission "
                        "ratios are local minima (Sec. 3.2)"))  # fmt: skip
    t = s.get("two_stage")
    if t is not None:
        rows.append(Row("spar motion between the singular positions (Fig. 3b)", "over 180",
                        f"{t['spar_swing_deg']:.1f}", "deg",
                        *at_least(t["spar_swing_deg"], PAPER["spar_swing_deg"], unit="deg"),
                        "ideal pin joints; Fig. 3(a) read as CF = CD = DE = 6, EF = BC = 0.5 mm"))  # fmt: skip
        rows.append(Row("actuator input for that motion (Fig. 3b)", f"{PAPER['input_swing_um']:g}",
                        f"{t['input_swing_um']:.1f}", "µm",
                        *within(t["input_swing_um"], PAPER["input_swing_um"], rel=0.1),
                        "between the two singular positions (the curve cannot go beyond them)"))  # fmt: skip
        v = t["transmission_ratio_rad_per_m_prototype"]
        rows.append(Row("ratio at rest, 1.5 mm slider-crank attachment", "about 7000 "
                        "(0.007 rad/µm, later prototypes)", f"{v:.0f}", "rad/m",
                        *within(v, PAPER["transmission_ratio_rad_per_m_prototype"], rel=0.1),
                        "the same four-bar; the published ratio belongs to the MFI group's "
                        "prototype, not to this paper"))  # fmt: skip
        lo, hi = sorted(t["cable_spar_angle_deg_at_stroke"])
        rows.append(Row("cable-driven four-bar, ±0.25 mm (Fig. 2a)",
                        f"±{PAPER['cable_spar_angle_deg']:g} (achieved ≈ 60)",
                        f"{lo:+.1f} to {hi:+.1f}", "deg", NOT_COMPARABLE,
                        note=f"Fig. 2's dimensions are not printed: the cable lever arm "
                        f"{t['cable_radius_mm']:.2f} mm is solved from ±0.25 mm → ±70°, so this "
                        "is not a prediction"))  # fmt: skip
    fl = s.get("flexures")
    if fl is not None:
        for name, label in (("steel", "AISI 302, ε_Y = 0.14 %"),
                            ("polyester", "polyester, ε_Y = 4 %")):  # fmt: skip
            m = fl["materials"].get(name)
            if m is None:
                continue
            ref = PAPER[f"l_min_mm_{name}"]
            rows.append(Row(f"l_min, {label}, 12.5 µm, θ = 40° (eq. 3)", f"{ref:g}",
                            f"{m['l_min_mm']:.3f}", "mm", *within(m["l_min_mm"], ref, rel=0.05),
                            f"at ν = {m['poissons_ratio']:g} (assumed; the paper gives no ν)"))  # fmt: skip
            nus = m["poissons_ratio_for_reference"]
            got = (" or ".join(f"{n:.4f}" for n in nus) if nus else
                   f"none in [0, 0.5): the shortest eq. 3 gives is {m['l_min_floor_mm']:.2f} mm "
                   f"at ν = {m['poissons_ratio_at_floor']:.3f}")  # fmt: skip
            rows.append(Row(f"ν for which eq. 3 gives the paper's {ref:g} mm ({name})",
                            "not stated", got, "1", NOT_COMPARABLE,
                            note="what the paper's number needs; nothing is tuned to it"))  # fmt: skip
        k = fl["flexure_stiffness_mN_mm_per_rad_shortest"]
        if "6.25_um" in k and "12.5_um" in k:
            ratio = k["12.5_um"] / k["6.25_um"]
            ref = PAPER["stiffness_ratio_thickness_halved"]
            rows.append(Row("stiffness, 12.5 µm over 6.25 µm polyester (Fig. 8b)", f"{ref:g}",
                            f"{ratio:.4f}", "1", *holds(abs(ratio - ref) < 1e-3, "κ ∝ t³: 8 to 1e-3"),
                            f"κ = EI/l at the shortest length, {k['6.25_um']:.3g} mN·mm/rad for "
                            "6.25 µm with the table's PET modulus (4.8 GPa; not printed)"))  # fmt: skip
    w = s.get("wing_differential")
    if w is not None:
        ref = PAPER["rotation_deg_at_12deg_phase"]
        rows.append(Row(f"rotation β at +{w['spar_phase_deg']:g}° of spar phase (Sec. 2.2)",
                        f"{ref:g}", f"{w['rotation_deg_exact']:.2f}", "deg",
                        *within(w["rotation_deg_exact"], ref, rel=0.1),
                        f"exact geometry of 4 mm spars 1 mm apart, a chord of fixed length: "
                        f"sin β = (L/h) sin Δ; read as a tangent {w['rotation_deg_tangent_reading']:.1f}°, "
                        f"linear (L/h) Δ {w['rotation_deg_linear']:.0f}°: the paper does not fix the "
                        "geometry behind its 45°"))  # fmt: skip
    tr = s.get("trajectory")
    if tr is not None:
        v = max(tr["max_actuator_deflection_um_leading"], tr["max_actuator_deflection_um_lagging"])
        ref = PAPER["max_actuator_deflection_um"]
        rows.append(Row("unimorph displacement for the Fig. 15 trajectory", f"about ±{ref:g}",
                        f"±{v:.1f}", "µm", *within(v, ref, rel=0.2),
                        f"{_READ}; through wingbeat's reading of the Fig. 3 transmission"))  # fmt: skip
        e = tr["inverse_kinematics_error_deg"]
        rows.append(Row("inverse kinematics, forward-map check", "exact (closed form)",
                        f"{e:.1e}", "deg", *holds(e < 1e-6, "largest error < 1e-6 deg"),
                        "the inverse of both transmissions and the differential is closed form"))  # fmt: skip
    fs = s.get("force_sensing")
    if fs is not None:
        one, two = fs["force_resolution_uN_single_gauge"], fs["force_resolution_uN_two_gauge"]
        ref = PAPER["force_resolution_uN"]
        rows.append(Row("force resolution, 1.3× spar, 0.1 µε (Sec. 4)", f"less than {ref:g}",
                        f"{one:.2f} (one gauge, tip load); {two:.2f} (two gauges)", "µN",
                        *holds(max(one, two) < ref, f"both below {ref:g} µN"),
                        "gauges at 0.5 and 2.5 mm from the root assumed (not given)"))  # fmt: skip
    ss = s.get("thorax_steady_state")
    if ss is not None:
        f = ss["resonance_hz_components"]
        meas = (PAPER["resonance_hz_measured_leading"], PAPER["resonance_hz_measured_lagging"])
        rows.append(Row("f1, f2 of the thorax built from the components (its linearisation)",
                        f"{meas[0]:g}; {meas[1]:g} (measured, leading; lagging spar)",
                        f"{f['flap']:.1f}; {f['rotation']:.1f}", "Hz",
                        *within([f["flap"], f["rotation"]], np.mean(meas), rel=0.25),
                        "the flexure stiffnesses are assumed (0.125 mm polyester flexures) and "
                        "the wing inertias are the paper's; the exact differential's λ = L/h = 4 "
                        "(the paper's λ = 1.25) makes the rotation mode's inertia λ² J_r ten "
                        "times the paper's"))  # fmt: skip
        if ss.get("converged"):
            rows.append(Row(f"nonlinear thorax at {ss['drive_frequency_hz']:g} Hz: ± stroke, "
                            "exact (linear model)", "not printed (Fig. 11 shows the motion)",
                            f"{ss['stroke_amp_deg']:.1f} ({ss['stroke_amp_deg_linear_model']:.1f})",
                            "deg", NOT_COMPARABLE,
                            note="a demonstration the paper did not do: the periodic steady "
                            "state of the nonlinear thorax (exact transmissions and "
                            "differential, quasi-steady aerodynamics) against the undamped "
                            "2-DOF model of the same components at the same drive"))  # fmt: skip
    sc = s.get("stroke_control")
    if sc is not None:
        settled = sc["settled_stroke"]
        rows.append(Row("stroke-by-stroke amplitude control on the nonlinear thorax",
                        "not done (proposed: control acts stroke by stroke)",
                        f"±{sc['stroke_amp_deg_final']:.2f} at {sc['voltage_V_final']:.1f} V "
                        f"(target ±{sc['stroke_amp_deg_target']:g})", "deg", NOT_COMPARABLE,
                        note="a demonstration the paper did not do: a PD in velocity form on the "
                        "drive amplitude, once per stroke, K_p from the linearised thorax; "
                        + (f"settled (within 2 %) from stroke {settled}" if settled is not None
                           else "not settled within 2 % in the strokes run")))  # fmt: skip
    fc = s.get("force_control")
    if fc is not None:
        rows.append(Row("PD force tracking of the Fig. 16 sawtooth, RMS error", "not printed",
                        f"{fc['tracking_rms_error_pct']:.2f} (peak {fc['tracking_peak_error_pct']:.1f})",
                        "%", NOT_COMPARABLE,
                        note="the paper's 5× plant is not given: 1 g, 40 N/m, ζ = 0.1 assumed; "
                        f"poles at {fc['control_bandwidth_hz']:.0f} Hz, ζ = 0.7 (pole placement)"))  # fmt: skip
    return rows
