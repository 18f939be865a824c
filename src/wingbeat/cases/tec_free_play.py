"""Case ``tec-free-play``: Choi, *Integrated Design of Tailless FWMAV with free play*
(M.S. thesis; the citation: :data:`REFERENCE`).

The design is ``tec_free_play.toml`` next to this file (what is assumed, read or
calibrated, and why, is written there). This module holds only the thesis's published
values and builds the "thesis vs wingbeat" rows from library results, and
:func:`calibrate`, the rerunnable calibration of the wings' root stiffness.
"""

from __future__ import annotations

import numpy as np

from wingbeat.cases.references import REFERENCES
from wingbeat.cases.rows import CALIBRATED as CALIBRATED_NOTE
from wingbeat.cases.rows import NOT_COMPARABLE, Row, holds, within
from wingbeat.studies.calibration import CalibratedKey

REFERENCE = REFERENCES["tec-free-play"]

PAPER = {
    "r1_mm": 8.2,
    "r2_mm": 8.3,
    "h1_mm": 17.6,
    "h2_mm": 33.3,
    "h3_mm": 5.4,
    "free_play_mm_initial": 2.6,
    "free_play_mm_optimised": 0.9,
    "servo_backlash_deg": 3.0,
    "thrust_gf_24hz_thesis": 6.0,
    "thrust_gf_24hz_fsi": 6.4,
    "thrust_gf_11p4hz_measured": 18.84,
    "thrust_gf_11p4hz_computed": 17.54,
    "roll_moment_mN_mm": 1500.0,  # Table 3.5: 1.5 N·mm
    "yaw_moment_mN_mm": 2200.0,  # 2.2 N·mm
    "pitch_moment_mN_mm": 3600.0,  # 3.6 N·mm
    "pitch_moment_mN_mm_conclusion": 2600.0,  # 2.6 N·mm in the conclusion
    "twist_input_deg": 9.0,
}

#: The mid-stroke angle of attack the root stiffness is calibrated to (not the thesis's:
#: it does not print its wing's pitch; a typical flapping-wing value).
TARGET_AOA_DEG = 45.0

#: The design-file keys :func:`calibrate` solves for, in the order of its ``params``.
CALIBRATED = (
    CalibratedKey("wings.rotation.hinge_stiffness", "N*m/rad", "mN*m/rad", 5),
    CalibratedKey('variants.test_wing.set."wings.rotation.hinge_stiffness"', "N*m/rad",
                  "mN*m/rad", 5),
)  # fmt: skip

_DIM_TOL_MM = 0.1  # the tolerance on Table 2.1 (its values are printed to 0.1 mm)
_FREE_PLAY_TOL_MM = 0.15
_RIGID_NOTE = "rigid quasi-steady wing (not the thesis's flexible beam + Peters)"
_PETERS_NOTE = (
    "[studies.unsteady_inflow]: the quasi-steady row's wing, root spring (calibrated "
    "to 45° with quasi-steady loads) and stroke, with Peters' inflow on its "
    "blade-element strips; the wing then meets the air steeper at mid-stroke, and with the "
    "spring recalibrated to 45° with the inflow the thrust is 37-49 % higher (docs/models.md §38)"
)

_FLEXIBLE_NOTE = (
    "[studies.flexible_wing]: the same wing, root spring (calibrated on the rigid wing) and "
    "stroke, the sheet twisting about its 1 mm carbon leading-edge rod (St-Venant torsion, "
    "GJ assumed from G = 4.4 GPa; no bending, no camber; docs/models.md §39)"
)


def comparison(run) -> list[Row]:
    """Thesis-vs-wingbeat rows for every number the thesis states (and the calibration)."""
    from wingbeat.reports.tec_vehicle import summary

    s = summary(run)
    rows = []
    tec = s.get("tec")
    if tec is not None:
        for k, label in (("r1", "rolling linkage r1"), ("r2", "pitching-yawing linkage r2"),
                         ("h1", "upper actuator to main wing axis h1"),
                         ("h2", "lower actuator to main wing axis h2"),
                         ("h3", "multi-DOF link h3")):  # fmt: skip
            v = tec[f"{k}_mm"]
            rows.append(Row(f"TEC {label} (Table 2.1)", f"{PAPER[k + '_mm']:g}", f"{v:.3f}", "mm",
                            *within(v, PAPER[k + "_mm"], abs=_DIM_TOL_MM, unit="mm"),
                            "SLSQP optimum, |r1 - r2| < 0.1 mm; the thesis prints 0.1 mm"))  # fmt: skip
        rows.append(Row("optimum arm angles θ1, θ2", "not printed (Fig. 2.8 cross)",
                        f"{tec['theta1_deg']:.2f}, {tec['theta2_deg']:.2f}", "deg", NOT_COMPARABLE,
                        note="the thesis marks the optimum on Fig. 2.8 and prints no number; dense "
                        f"grid: {tec['grid_theta1_deg']:.2f}, {tec['grid_theta2_deg']:.2f}; "
                        "θ2 on the 60° limit"))  # fmt: skip
        for k, label, note in (
            ("initial", "intensified free play (arc at the arm tip), initial design",
             "servo on the main shaft: 25 mm × 6° (±3°)"),
            ("optimised", "intensified free play (arc at the arm tip), optimised design",
             "the longer arm r2 × 6°"),
        ):  # fmt: skip
            v = tec[f"free_play_mm_{k}"]
            rows.append(Row(label, f"{PAPER['free_play_mm_' + k]:g}", f"{v:.3f}", "mm",
                            *within(v, PAPER["free_play_mm_" + k], abs=_FREE_PLAY_TOL_MM, unit="mm"),
                            note))  # fmt: skip
    trials = s["trials"]
    aoa = [np.mean([t["mid_stroke_angle_of_attack_deg_left"] or np.nan,
                    t["mid_stroke_angle_of_attack_deg_right"] or np.nan])
           for t in trials.values()]  # fmt: skip
    rows.append(Row("mid-stroke angle of attack (design; test wing)", "not printed",
                    "; ".join(f"{a:.2f}" for a in aoa), "deg", NOT_COMPARABLE,
                    note=f"{CALIBRATED_NOTE}: the root stiffness is calibrated to "
                    f"{TARGET_AOA_DEG:g}° (wingbeat calibrate tec-free-play); the thesis does not "
                    "print its wing's pitch"))  # fmt: skip
    design = trials.get("design")
    if design is not None:
        v = design["thrust_gf"] or float("nan")
        rows.append(Row("thrust at 24 Hz, ±82°, 70 mm wing", "6.0 (thesis); 6.4 (3-D FSI)",
                        f"{v:.2f}", "gf", *within(v, PAPER["thrust_gf_24hz_thesis"], rel=0.25),
                        _RIGID_NOTE + "; judged against the thesis's 6.0"))  # fmt: skip
    test = trials.get("test_wing")
    if test is not None:
        v = test["thrust_gf"] or float("nan")
        rows.append(Row("thrust at 11.4 Hz, ±82°, 125 mm test wing",
                        "18.84 (measured); 17.54 (thesis)", f"{v:.2f}", "gf",
                        *within(v, PAPER["thrust_gf_11p4hz_measured"], rel=0.25),
                        _RIGID_NOTE + "; chord 57 mm assumed; judged against the measured 18.84"))  # fmt: skip
    unsteady = s.get("unsteady_inflow")
    if unsteady is not None:
        ut = unsteady["trials"]
        if "design" in ut:
            v = ut["design"]["thrust_gf"] or float("nan")
            rows.append(Row("thrust at 24 Hz, ±82°, 70 mm wing: rigid wing + Peters inflow",
                            "6.0 (thesis: flexible wing + Peters); 6.4 (3-D FSI)", f"{v:.2f}",
                            "gf", *within(v, PAPER["thrust_gf_24hz_thesis"], rel=0.25),
                            _PETERS_NOTE + "; judged against the thesis's 6.0"))  # fmt: skip
        if "test_wing" in ut:
            v = ut["test_wing"]["thrust_gf"] or float("nan")
            rows.append(Row("thrust at 11.4 Hz, ±82°, 125 mm test wing: rigid wing + Peters inflow",
                            "17.54 (thesis: flexible wing + Peters); 18.84 (measured)", f"{v:.2f}",
                            "gf", *within(v, PAPER["thrust_gf_11p4hz_computed"], rel=0.25),
                            _PETERS_NOTE + "; judged against the thesis's computed 17.54, the "
                            "model with the same inflow"))  # fmt: skip
    flexible = s.get("flexible_wing")
    if flexible is not None:
        for inflow, combo in (("quasi-steady", "quasi-steady"), ("peters", "Peters inflow")):
            ft = flexible.get(inflow, {}).get("trials", {})
            for trial, label, ref, paper, judged in (
                ("design", "24 Hz, ±82°, 70 mm wing",
                 "6.0 (thesis: flexible wing + Peters); 6.4 (3-D FSI)",
                 PAPER["thrust_gf_24hz_thesis"], "the thesis's 6.0"),
                ("test_wing", "11.4 Hz, ±82°, 125 mm test wing",
                 "17.54 (thesis: flexible wing + Peters); 18.84 (measured)",
                 PAPER["thrust_gf_11p4hz_computed"], "the thesis's computed 17.54"),
            ):  # fmt: skip
                if trial not in ft:
                    continue
                v = ft[trial]["thrust_gf"] or float("nan")
                tip = ft[trial]["tip_twist_amplitude_deg"]
                rows.append(Row(f"thrust at {label}: twisting wing + {combo}", ref, f"{v:.2f}",
                                "gf", *within(v, paper, rel=0.25),
                                _FLEXIBLE_NOTE + f"; tip twist ±{tip:.1f}° about the root; "
                                f"judged against {judged}"))  # fmt: skip
    cm = s.get("control_moment_mN_mm")
    if cm is not None:
        for name in ("roll", "yaw", "pitch"):
            if name not in cm:
                continue
            v = abs(cm[name]) if cm[name] is not None else float("nan")
            ref = PAPER[name + "_moment_mN_mm"]
            paper = f"{ref:g}"
            if name == "pitch":
                paper += f" ({PAPER['pitch_moment_mN_mm_conclusion']:g} in the conclusion)"
            rows.append(Row(f"{name} moment, 9° input, 11.4 Hz (Table 3.5)", paper, f"{v:.0f}",
                            "mN·mm", *within(v, ref, rel=0.5), _moment_note(name)))  # fmt: skip
    fp = s.get("free_play")
    if fp is not None:
        for key, modes in fp.items():
            twist = key.removeprefix("twist_").replace("deg", "°")
            tec, ini = modes["free_play"], modes["initial_design"]
            rows.append(Row(f"free-play band of the root twist, ±, twist {twist} (TEC; initial design)",
                            "not printed", f"{tec['root_band_deg']:.3f}; {ini['root_band_deg']:.3f}",
                            "deg", NOT_COMPARABLE,
                            note="the thesis prints no number; servo ±3° through the linkage's "
                            "gain dχ/dθ"))  # fmt: skip
            rows.append(Row(f"wing pitch wander from free play, RMS, twist {twist} (TEC; initial)",
                            "optimised TEC reduces it",
                            f"{tec['pitch_deviation_rms_deg']:.3f}; {ini['pitch_deviation_rms_deg']:.3f}",
                            "deg", *holds(tec["pitch_deviation_rms_deg"] < ini["pitch_deviation_rms_deg"],
                                          "TEC's RMS below the initial design's"),
                            "|ψ − ψ without free play| over the steady cycle"))  # fmt: skip
    return rows


def _moment_note(name: str) -> str:
    what = {
        "roll": "input read as one wing twisted: a rigid wing's lift changes only to second "
        "order in its root twist, so the model's roll is small; the thesis twists a "
        "flexible wing",
        "yaw": "opposite twists: fore-aft forces in opposite directions on the two wings",
        "pitch": "equal twists: mostly the wings' own moments about their roots, less the "
        "fore-aft force 10 mm above the centre of mass (assumed height)",
    }[name]
    return what


def calibrate(resolved=None, verbose=True):
    """Calibrate each wing's root stiffness (the design's and the test wing's) so its
    mid-stroke angle of attack is :data:`TARGET_AOA_DEG` at zero twist, with
    :func:`wingbeat.studies.tec_vehicle.calibrate_root_stiffness` (Brent on ``log k``).
    Returns a :class:`~wingbeat.studies.calibration.Calibration` (params in the order of
    :data:`CALIBRATED`). About a minute on 2 cores (``wingbeat calibrate tec-free-play``)."""
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.studies.calibration import Calibration
    from wingbeat.studies.tec_vehicle import calibrate_root_stiffness, trial_designs

    if resolved is None:
        resolved = load_design(CASES["tec-free-play"].design_path)
    target = np.radians(TARGET_AOA_DEG)
    params, metrics, messages, ok = [], [], [], True
    for name, _, trial in trial_designs(resolved):
        if name not in ("design", "test_wing"):  # the trials CALIBRATED names
            continue
        k0 = trial.design.wings.rotation.hinge_stiffness
        k, achieved, msg, good = calibrate_root_stiffness(trial, target, k0)
        if verbose:
            print(f"{name}: root stiffness {k * 1e3:.5f} mN*m/rad, mid-stroke angle of attack "
                  f"{np.degrees(achieved):.3f} deg ({msg})")  # fmt: skip
        params.append(k)
        metrics.append(achieved)
        messages.append(f"{name}: {msg}")
        ok = ok and good
    return Calibration(params=np.asarray(params), metrics=np.asarray(metrics),
                       targets=np.full(len(params), target), success=ok,
                       message="; ".join(messages))  # fmt: skip


def calibration_note(result) -> str:
    """What the calibration achieved, for the calibrated file's header and the CLI."""
    got = ", ".join(f"{np.degrees(a):.2f}" for a in result.metrics)
    return (f"calibrated by `wingbeat calibrate tec-free-play`: mid-stroke angle of attack "
            f"{got} deg (target {TARGET_AOA_DEG:g}) for the design and the test wing "
            f"({result.message})")  # fmt: skip
