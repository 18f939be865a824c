"""``wingbeat optimize`` refuses bad input: exit 2, one line on stderr naming the key of
the problem file, its value and what is allowed, nothing written.

Every refusal but the last comes from the problem file's schema, the design's validation
or the key table (milliseconds to seconds): no steady state is solved. The infeasible
start by a constraint needs the starting design's metrics; that test replaces the
steady-state solve by a stand-in (the same result type, fixed values), so it checks the
refusal path, not the physics.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from conftest import assert_refused, run_cli

GOOD = """
[optimize]
design = "drag-parity"

[objective]
maximize = ["mean_lift_left", "mean_lift_right"]
per = "mean_actuator_power"

[variables]
"wings.rotation.hinge_stiffness" = { min = "2 uN*m/rad", max = "8 uN*m/rad" }
"drive.frequency" = { min = "90 Hz", max = "130 Hz" }

[[constraints]]
metric = "stroke_pp_left"
max = "120 deg"
"""


def _edit(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new)


BAD = {
    "unknown_key": (
        _edit("[objective]", "tolerence = 1e-6\n\n[objective]"),
        r"optimize\.tolerence: unknown key \(got 1e-06; .*tolerance",
    ),
    "unknown_variable": (
        _edit('"drive.frequency"', '"drive.frequncy"'),
        r"variables\.drive\.frequncy: is not written in this design file",
    ),
    "unknown_metric": (
        _edit('per = "mean_actuator_power"', 'per = "power"'),
        r"objective\.per: is not a cycle metric of this design \(got 'power'; one of "
        r"stroke_pp_left/right, .*mean_actuator_power\)",
    ),
    "unknown_constraint_metric": (
        _edit('metric = "stroke_pp_left"', 'metric = "stroke"'),
        r"constraints\[0\]\.metric: is not a cycle metric of this design \(got 'stroke'",
    ),
    "floquet_constraint": (
        _edit(
            'metric = "stroke_pp_left"\nmax = "120 deg"',
            'metric = "max_floquet_multiplier"\nmax = 1',
        ),
        r"constraints\[0\]\.metric: is checked, not optimised .*require_stable",
    ),
    "bound_wrong_units": (
        _edit('max = "130 Hz"', 'max = "130 mm"'),
        r"variables\.drive\.frequency\.max: units do not match Hz \(got '130 mm'",
    ),
    "bound_without_unit": (
        _edit('max = "130 Hz"', "max = 130"),
        r"variables\.drive\.frequency\.max: needs a unit \(the key is written in Hz\)",
    ),
    "constraint_wrong_units": (
        _edit('max = "120 deg"', 'max = "120 mN"'),
        r"constraints\[0\]\.max: units do not match rad \(got '120 mN'",
    ),
    "bounds_reversed": (
        _edit('min = "90 Hz", max = "130 Hz"', 'min = "130 Hz", max = "90 Hz"'),
        r"variables\.drive\.frequency: min is not below max",
    ),
    "start_outside_bounds": (
        _edit('min = "90 Hz", max = "130 Hz"', 'min = "120 Hz", max = "130 Hz"'),
        r"variables\.drive\.frequency: does not contain the design's value 110 Hz \(an "
        r"infeasible start\)",
    ),
    "both_senses": (
        _edit('per = "mean_actuator_power"', 'minimize = "mean_actuator_power"'),
        r"objective: give exactly one of maximize or minimize",
    ),
    "not_differentiable": (
        _edit('"drive.frequency"', '"wings.left.q_span"').replace(
            '{ min = "90 Hz", max = "130 Hz" }', '{ min = "40 mg*mm**2", max = "50 mg*mm**2" }'
        ),
        r"variables\.wings\.left\.q_span: its value is refused while differentiating the build",
    ),
    "forced_metric_on_a_prescribed_stroke": (
        _edit('design = "drag-parity"', 'design = "tec-free-play"'),
        r"objective\.maximize\[0\]: is not a cycle metric of this design \(got "
        r"'mean_lift_left'; one of pitch_amp_left/right, mid_stroke_angle_of_attack_left/right, "
        r"thrust, roll_moment, pitch_moment, yaw_moment, mean_stroke_power\)",
    ),
    "metric_of_another_structure": (
        _edit('design = "drag-parity"', 'design = "apparatus"'),
        r"objective\.maximize\[0\]: is not a cycle metric of this design \(got "
        r"'mean_lift_left'; one of frequency, max_motor_torque, max_motor_speed, stroke_pp\)",
    ),
    "missing_design": (
        _edit('design = "drag-parity"', 'design = "nowhere.toml"'),
        r"optimize\.design: is not a bundled case and no such file \(got 'nowhere\.toml'",
    ),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_problem_exits_2_with_one_line(tmp_path, name):
    text, pattern = BAD[name]
    tomllib.loads(text)  # the file is valid TOML: the refusal is wingbeat's
    (tmp_path / "problem.toml").write_text(text)
    out = tmp_path / "out"
    proc = run_cli(["optimize", "problem.toml", "--out", out], tmp_path)
    assert_refused(proc, pattern, out, tmp_path, keep=["problem.toml"])


def test_a_case_without_a_problem_is_refused(tmp_path):
    out = tmp_path / "out"
    proc = run_cli(["optimize", "hybrid-actuator", "--out", out], tmp_path)
    assert_refused(proc, r"hybrid-actuator: this case has no bundled optimisation problem "
                   r"\(cases with one: apparatus, drag-parity\)", out, tmp_path)  # fmt: skip


def test_infeasible_start_by_a_constraint_is_refused_after_the_first_solve(tmp_path, monkeypatch):
    """The start's stroke (stand-in: 100° pp) is above a 90° cap: refused with the key,
    the bound and the value, exit 2, nothing written (stand-in solve)."""
    import wingbeat.studies.sensitivity as sens

    def stand_in(request, **_):
        n = len(request.metrics)
        value = np.array([np.radians(100.0) if m.startswith("stroke") else 1e-3
                          for m in request.metrics])  # fmt: skip
        return sens.DesignSensitivities(
            source=request.source, keys=request.keys, key_units=request.key_units,
            key_values=request.key_values, si_units=request.si_units, metrics=request.metrics,
            metric_units=request.metric_units, value=value,
            jacobian=np.ones((n, len(request.keys))), log_sensitivity=np.ones((n, 2)),
            difference_jacobian=None, difference_step=1e-4, max_floquet_multiplier=0.2,
            period=1 / 110, elapsed=0.0, success=True, message="converged",
        )  # fmt: skip

    monkeypatch.setattr(sens, "design_sensitivities", stand_in)
    monkeypatch.setenv("WINGBEAT_CACHE_DIR", "")
    (tmp_path / "problem.toml").write_text(_edit('max = "120 deg"', 'max = "90 deg"'))
    out = tmp_path / "out"
    proc = run_cli(["optimize", "problem.toml", "--out", out, "-q"], tmp_path)
    assert_refused(proc, r"constraints\[0\]\.max: is violated at the starting design \(the sum "
                   r"is 1\.745\d* rad\): an infeasible start \(got '90 deg'", out, tmp_path,
                   keep=["problem.toml"])  # fmt: skip
