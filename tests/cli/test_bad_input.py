"""Bad input through the CLI: exit 2, one line on stderr, nothing written.

The many bad designs go through the CLI's ``main()`` in this process (the same error
boundary as the console script, without starting Python and JAX for each file); the
console script itself is tested by ``test_the_console_script_keeps_the_contract``.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import run_cli
from wingbeat.cases import CASES

APPARATUS = CASES["apparatus"].design_path.read_text()
DRAG_PARITY = CASES["drag-parity"].design_path.read_text()
TEC = CASES["tec-free-play"].design_path.read_text()
WINGBEAT = shutil.which("wingbeat") or str(Path(sys.executable).with_name("wingbeat"))


def _edit(old: str, new: str) -> str:
    assert old in APPARATUS, old  # the edit must really change the file
    return APPARATUS.replace(old, new, 1)


BAD = {
    "unknown_key": (
        _edit('resistance = "8 ohm"', 'resistnce = "8 ohm"'),
        r"^wingbeat: error: actuator\.resistnce: unknown key .*allowed keys: .*resistance",
    ),
    "wrong_unit": (
        _edit('resistance = "8 ohm"', 'resistance = "8 kg"'),
        r"^wingbeat: error: actuator\.resistance: wrong units: kg is not a resistance",
    ),
    "bare_number": (
        _edit('span = "100 mm"', "span = 100"),
        r"^wingbeat: error: wings\.span: a bare number has no units",
    ),
    "negative_value": (
        _edit('thickness = "0.5 mm"', 'thickness = "-0.5 mm"'),
        r"^wingbeat: error: wings\.thickness: must be at least 0 m \(got '-0\.5 mm'",
    ),
    "non_finite": (
        _edit('voltage = "24 V"', 'voltage = "nan V"'),
        r"^wingbeat: error: drive\.voltage: value is not finite",
    ),
    "cannot_assemble": (
        _edit('rod_length = "3.4641016151 cm"', 'rod_length = "0.9 cm"'),
        r"^wingbeat: error: transmission\.rod_length: crank-slider cannot assemble: rod_length l0 = 9 mm must exceed crank_radius R = 10 mm",
    ),
    "unknown_material": (
        _edit('material = "polycarbonate"', 'material = "unobtainium"'),
        r"^wingbeat: error: wings\.material.*unobtainium.*polycarbonate",
    ),
    "bad_gear": (
        _edit("teeth = 60", "teeth = 2"),
        r"^wingbeat: error: actuator\.gear_train\.gears\[5\]\.teeth",
    ),
    "toml_syntax": (
        APPARATUS.replace("[actuator]", "[actuator", 1),
        r"^wingbeat: error: .*not valid TOML",
    ),
    "missing_table": (
        re.sub(r"\[drive\]\ntype = \"dc-supply\"\nvoltage = \"24 V\"\n", "", APPARATUS),
        r"^wingbeat: error: drive: required key is missing",
    ),
    "unknown_component_type": (
        _edit('type = "crank-slider"', 'type = "scotch-yoke"'),
        r"^wingbeat: error: transmission\.type: unknown component type \(got 'scotch-yoke'; one of .*crank-slider",
    ),
    "study_needs_other_components": (
        _edit(
            'type = "dc-supply"\nvoltage = "24 V"',
            'type = "sinusoid"\namplitude = "24 V"\nfrequency = "10 Hz"',
        ),
        r"^wingbeat: error: studies\.gear_ratio: the studies run on a crank drive whose only coordinate",
    ),
}


def _edit_dp(old: str, new: str) -> str:
    assert old in DRAG_PARITY, old
    return DRAG_PARITY.replace(old, new, 1)


BAD.update(
    {
        "dp_variant_unknown_key": (
            _edit_dp('"wings.right.q_span" = "28.7', '"wings.right.q_spam" = "28.7'),
            r"^wingbeat: error: variants\.one_cut\.set\.wings\.right\.q_spam: unknown key "
            r".*allowed keys: .*q_span",
        ),
        "dp_variant_bad_value": (
            _edit_dp('"wings.right.inertia_xy" = "-1.43', '"wings.right.inertia_xy" = "-14.3'),
            r"^wingbeat: error: variants\.one_cut\.set\.wings\.right\.inertia_xy: makes the "
            r"inertia tensor indefinite",
        ),
        "dp_variant_wrong_unit": (
            _edit_dp(
                '"wings.right.q_hinge" = "9.10 mg*mm**2"', '"wings.right.q_hinge" = "9.10 mm"'
            ),
            r"^wingbeat: error: variants\.two_cut\.set\.wings\.right\.q_hinge: wrong units",
        ),
        "dp_variants_without_study": (
            _edit_dp("\n[studies.differential_lock]\n", "\n[studies]\n"),
            r"^wingbeat: error: variants: variants are run by the differential-lock study and by "
            r"prescribed-stroke TEC designs only",
        ),
        "dp_variant_locks_the_differential": (
            _edit_dp(
                "[variants.one_cut.set]\n", '[variants.one_cut.set]\n"transmission.lock" = true\n'
            ),
            r"^wingbeat: error: studies\.differential_lock \(for variants\.one_cut\): "
            r"this study needs .*lock = false",
        ),  # fmt: skip
        "dp_lock_study_on_locked": (
            _edit_dp('bar_half_length = "0.5 mm"', 'bar_half_length = "0.5 mm"\nlock = true'),
            r"^wingbeat: error: studies\.differential_lock: this study needs a "
            r"balance-bar-differential transmission with lock = false",
        ),
        "dp_indefinite_inertia": (
            _edit_dp('inertia_xy = "-1.56 mg*mm**2"', 'inertia_xy = "-15.6 mg*mm**2"'),
            r"^wingbeat: error: wings\.left\.inertia_xy: makes the inertia tensor indefinite",
        ),
        "dp_cannot_assemble": (
            _edit_dp('crank_length = "', 'crank_length = "0.05 mm" #'),
            r"^wingbeat: error: transmission\.crank_length: the coupler-crank loop cannot assemble",
        ),
        "dp_wrong_unit": (
            _edit_dp('stiffness = "467 mN/mm"', 'stiffness = "467 mN"'),
            r"^wingbeat: error: actuator\.stiffness: wrong units",
        ),
        "dp_negative_mass": (
            _edit_dp("# Left, Uncut", '# Left, Uncut\nmass = "-1 mg"'),
            r"^wingbeat: error: wings\.left\.mass: must be greater than 0",
        ),
        "dp_flexure_both_ways": (
            _edit_dp(
                'material = "polyimide_kapton"',
                'stiffness = "8 uN*m/rad"\nmaterial = "polyimide_kapton"',
            ),
            r"^wingbeat: error: transmission\.flexure: .*either stiffness or the flexure geometry",
        ),
    }
)


def _edit_tec(old: str, new: str) -> str:
    assert old in TEC, old
    return TEC.replace(old, new, 1)


BAD.update(
    {
        "tec_cannot_assemble": (
            _edit_tec('theta1 = "31.925 deg"', 'theta1 = "5 deg"'),
            r"^wingbeat: error: transmission\.h1: .*needs theta1 > theta3 = 10 deg",
        ),
        "tec_arm_past_limit": (
            _edit_tec('theta2 = "60 deg"', 'theta2 = "70 deg"'),
            r"^wingbeat: error: transmission\.theta2: .*beyond its turning limit \(got 70 deg",
        ),
        "tec_free_play_wider_than_range": (
            _edit_tec('backlash = "3 deg"', 'backlash = "70 deg"'),
            r"^wingbeat: error: actuator\.backlash: is free play wider than the servo range "
            r"±60 deg.*\(got '70 deg'\)",
        ),
        "tec_twist_past_servo_limit": (
            _edit_tec('frequency = "24 Hz"', 'frequency = "24 Hz"\ntwist_left = "12 deg"'),
            r"^wingbeat: error: drive\.twist_left: needs a servo angle past the servo's ±60 deg "
            r"limit .*a twist within ±10\.00 deg",
        ),
        "tec_study_twist_past_limit": (
            _edit_tec('twist = "9 deg"\ntrial', 'twist = "12 deg"\ntrial'),
            r"^wingbeat: error: studies\.control_moments\.inputs\.roll \(for variants\.test_wing\): "
            r"is a twist command past",
        ),
        "tec_unknown_trial": (
            _edit_tec('trial = "test_wing"', 'trial = "nope"'),
            r"^wingbeat: error: studies\.control_moments\.trial: no such trial .*\"test_wing\"",
        ),
        "tec_servo_range_past_the_arm": (
            _edit_tec('angle_range = "60 deg"', 'angle_range = "100 deg"'),
            r"^wingbeat: error: actuator\.angle_range: is more than a TEC arm can turn .*at most 90",
        ),
        "tec_variant_past_the_servo_reach": (
            _edit_tec(
                '"drive.frequency" = "11.4 Hz"',
                '"drive.frequency" = "11.4 Hz"\n"transmission.design_twist" = "8 deg"',
            ),
            r"^wingbeat: error: studies\.control_moments\.inputs\.roll \(for variants\.test_wing\): "
            r"is a twist command past .*within ±8\.00 deg",
        ),  # fmt: skip
        "tec_input_pair": (
            _edit_tec("roll = [1.0, 0.0]", "roll = [2.0, 0.0]"),
            r"^wingbeat: error: studies\.control_moments\.inputs\.roll: must be \[left, right\]",
        ),
        "tec_stroke_past_90_deg": (
            _edit_tec('amplitude = "82 deg"', 'amplitude = "400 deg"'),
            r"^wingbeat: error: drive\.amplitude: is the half stroke \(±\): at most 90 deg",
        ),
        "tec_smoothing_wider_than_the_band": (
            _edit_tec('backlash = "3 deg"', 'backlash = "3 deg"\nsmoothing = "30 deg"'),
            r"^wingbeat: error: actuator\.smoothing: would round the ±3 deg free play away",
        ),
        "tec_negative_inertia": (
            _edit_tec('output_inertia = "190 g*cm**2"', 'output_inertia = "-190 g*cm**2"'),
            r"^wingbeat: error: actuator\.output_inertia: must be greater than 0",
        ),
        "tec_servo_on_a_crank": (
            APPARATUS.replace(
                APPARATUS[APPARATUS.index("[actuator]") : APPARATUS.index("[actuator.gear_train]")],
                TEC[TEC.index("[actuator]") : TEC.index("# The TEC linkage")],
                1,
            ).replace(
                APPARATUS[APPARATUS.index("[actuator.gear_train]") : APPARATUS.index("# Wing:")], ""
            ),
            r"^wingbeat: error: actuator\.type: has a rotary-position output; a crank-slider "
            r"transmission needs a rotary input",
        ),  # fmt: skip
    }
)


def _console(args, cwd):
    return subprocess.run([WINGBEAT, *args], cwd=cwd, capture_output=True, text=True, timeout=120)


def _run(args, cwd):
    return run_cli(args, cwd)


def test_the_console_script_keeps_the_contract(tmp_path):
    """The installed ``wingbeat`` script: a bad design is one line and exit 2, a valid
    one is accepted, nothing is written by either."""
    text, pattern = BAD["unknown_key"]
    (tmp_path / "design.toml").write_text(text)
    bad = _console(["run", "design.toml", "--out", "out"], tmp_path)
    assert bad.returncode == 2, bad.stderr
    assert re.search(pattern, bad.stderr) and len(bad.stderr.splitlines()) == 1, bad.stderr
    assert bad.stdout == ""
    good = _console(["check", "apparatus"], tmp_path)
    assert good.returncode == 0, good.stderr
    assert "valid design 'apparatus'" in good.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["design.toml"]


@pytest.mark.parametrize("name", sorted(BAD))
@pytest.mark.parametrize("command", ["run", "check"])
def test_bad_design_exits_2_with_one_line(tmp_path, name, command):
    text, pattern = BAD[name]
    design = tmp_path / "design.toml"
    design.write_text(text)
    out = tmp_path / "out"
    args = [command, str(design)] + (["--out", str(out)] if command == "run" else [])
    proc = _run(args, tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert re.search(pattern, lines[0]), lines[0]
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["design.toml"]


def test_missing_file_and_unknown_case(tmp_path):
    for target in ["nope.toml", "no-such-case"]:
        proc = _run(["run", target, "--out", str(tmp_path / "o")], tmp_path)
        assert proc.returncode == 2
        assert len(proc.stderr.strip().splitlines()) == 1
        assert target in proc.stderr
        assert not (tmp_path / "o").exists()


def test_check_accepts_the_bundled_case(tmp_path):
    proc = _run(["check", "apparatus"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (
        "valid design 'apparatus' (dc-motor, gear ratio 18 → crank-slider → "
        "rectangular-plate (fixed rotation, stroke-torque); autonomous at 24 V; 1 coordinate)"
    ) in proc.stdout


def test_cases_lists_apparatus(tmp_path):
    proc = _run(["cases"], tmp_path)
    assert proc.returncode == 0
    assert re.search(r"apparatus \(default\)\s+Rayman, Jawad & Vejdani", proc.stdout)
    assert re.search(r"drag-parity\s+Sreetharan & Wood", proc.stdout)


def test_check_accepts_drag_parity(tmp_path):
    proc = _run(["check", "drag-parity"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (
        "valid design 'drag-parity' (linear-piezo → balance-bar-differential → "
        "left-right (passive rotation, passive-rotation); forced at 110 Hz; 4 coordinates; "
        "3 variants)"
    ) in proc.stdout


# ---- hybrid-actuator design -------------------------------------------------------------
HYBRID = CASES["hybrid-actuator"].design_path.read_text()


def _edit_hy(key: str, value: str) -> str:
    """Replace the value of the first line ``key = ...`` (values may be recalibrated, keys
    stay), checking that exactly that line changed."""
    pattern = re.compile(rf"^{re.escape(key)} = .*$", re.MULTILINE)
    assert pattern.search(HYBRID), key  # the edit must really change the file
    return pattern.sub(f"{key} = {value}", HYBRID, count=1)


BAD_HYBRID = {
    "hy_unknown_key": (
        _edit_hy("chord", '"4 mm"').replace('chord = "4 mm"', 'chrd = "4 mm"', 1),
        r"^wingbeat: error: wings\.chrd: unknown key .*allowed keys: .*chord",
    ),
    "hy_wrong_unit": (
        _edit_hy("L1", '"400 mN"'),
        r"^wingbeat: error: transmission\.L1: wrong units: mN is not a length",
    ),
    "hy_negative_mass": (
        _edit_hy("mass", '"-0.6 mg"'),
        r"^wingbeat: error: wings\.mass: must be greater than 0 kg \(got '-0\.6 mg'",
    ),
    "hy_delta2_equal": (  # the boundary of delta2_max <= delta2_min
        _edit_hy("delta2_max", '"-75 um"'),
        r"^wingbeat: error: studies\.four_bar_kinematics: delta2_max must be greater than "
        r"delta2_min",
    ),
    "hy_cannot_assemble": (
        _edit_hy("delta1_amplitude", '"600 um"'),
        r"^wingbeat: error: studies\.four_bar_kinematics: the hybrid four-bar .*cannot "
        r"assemble at delta1 = -600 um",
    ),
    "hy_marker_beyond_span": (
        _edit_hy("marker_radii", '["7 mm", "16 mm"]'),
        r"^wingbeat: error: wings: marker radius 16 mm lies off the span",
    ),
    "hy_control_sweep_cannot_assemble": (
        HYBRID.replace('delta2 = ["-75 um", "-50 um"', 'delta2 = ["-75 um", "400 um"', 1),
        r"^wingbeat: error: studies\.control_sweep\.delta2: the hybrid four-bar .*cannot "
        r"assemble",
    ),
    "hy_comparison_aero_misfit": (
        _edit_hy("rotational_damping", "5.0")
        .replace('type = "passive-rotation"', 'type = "stroke-plane"')
        .replace("rotational_damping = 5.0\n", "", 1),
        r"^wingbeat: error: studies\.passive_comparison\.aerodynamics\.type: prescribes the "
        r"angle of attack; passively rotating or driven wings",
    ),
    "hy_per_paper_kind": (
        _edit_hy("name", '"hybrid-actuator"\nkind = "hybrid-actuator"'),
        r"^wingbeat: error: meta\.kind: designs have no kind: they are sets of component "
        r"tables \(got 'hybrid-actuator'",
    ),
    "hy_nan": (
        _edit_hy("stiffness", '"nan N/m"'),
        r"^wingbeat: error: actuator\.stiffness: value is not finite",
    ),
}


def _check_exit_2(tmp_path, text, pattern, command):
    design = tmp_path / "design.toml"
    design.write_text(text)
    out = tmp_path / "out"
    args = [command, str(design)] + (["--out", str(out)] if command == "run" else [])
    proc = _run(args, tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert re.search(pattern, lines[0]), lines[0]
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["design.toml"]


@pytest.mark.parametrize("name", sorted(BAD_HYBRID))
def test_bad_hybrid_design_exits_2_with_one_line(tmp_path, name):
    # `check` only (each `run` would start the same validation in a slower process)
    _check_exit_2(tmp_path, *BAD_HYBRID[name], "check")


def test_bad_hybrid_run_writes_nothing(tmp_path):
    # the assembly check comes after parsing: `run` must still fail before writing
    _check_exit_2(tmp_path, *BAD_HYBRID["hy_cannot_assemble"], "run")


def test_check_accepts_hybrid_actuator(tmp_path):
    proc = _run(["check", "hybrid-actuator"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    # 1/L3 = 1/(300 um) = 3333 rad/m: the neutral ratio (tests/unit/test_hybrid_transmission)
    assert (
        "valid design 'hybrid-actuator' (linear-piezo → hybrid-four-bar → rectangular-plate "
        "(correlated rotation, stroke-plane); forced at 30 Hz; 1 coordinate)"
    ) in proc.stdout


MFI = CASES["mfi-thorax"].design_path.read_text()


def _edit_mfi(old: str, new: str) -> str:
    assert MFI.count(old) == 1, old  # the edit must change exactly one line
    return MFI.replace(old, new, 1)


BAD_MFI = {
    "mfi_stroke_past_singular": (
        _edit_mfi('stroke = "46 um"', 'stroke = "60 um"'),
        r"^wingbeat: error: transmission\.stroke: drives the two-stage transmission to or past "
        r"a singular position .*a stroke below 48\.07 um",
    ),
    "mfi_spar_phase": (
        _edit_mfi('spar_phase = "12 deg"', 'spar_phase = "20 deg"'),
        r"^wingbeat: error: studies\.wing_differential\.spar_phase: the wing cannot assemble "
        r"at this spar phase \(got '20 deg'; \|α2 − α1\| < 14\.48 deg",
    ),
    "mfi_unreachable_trajectory": (
        _edit_mfi('stroke_amplitude = "70 deg"', 'stroke_amplitude = "88 deg"'),
        r"^wingbeat: error: studies\.trajectory: the (leading|lagging) spar needs .* beyond its "
        r"transmission's reach",
    ),
    "mfi_unstable_gains": (
        _edit_mfi('bandwidth = "200 Hz"', 'proportional_gain = -2.0\nderivative_gain = "10 ms"'),
        r"^wingbeat: error: studies\.force_control\.proportional_gain: closed loop unstable "
        r"\(poles .*1 \+ K_p > 0",
    ),
    "mfi_study_on_a_crank_slider": (
        APPARATUS + '\n[studies.force_sensing]\ngauge_positions = ["0.5 mm", "2.5 mm"]\n',
        r"^wingbeat: error: studies\.force_sensing: this study needs an mfi-thorax transmission",
    ),
}


@pytest.mark.parametrize("name", sorted(BAD_MFI))
def test_bad_mfi_design_exits_2_with_one_line(tmp_path, name):
    _check_exit_2(tmp_path, *BAD_MFI[name], "check")


def test_bad_mfi_run_writes_nothing(tmp_path):
    # the study checks come before any study runs: `run` fails before writing
    _check_exit_2(tmp_path, *BAD_MFI["mfi_unstable_gains"], "run")
