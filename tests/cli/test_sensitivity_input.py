"""``wingbeat sensitivity`` refuses bad input before computing: exit 2, one line on
stderr naming the option or key, its value and what is allowed, nothing written.

Every refusal here comes from the design's validation or the key table (the eager
differentiation of the build takes milliseconds): no steady state is solved.
"""

from __future__ import annotations

import re

import pytest

from conftest import assert_refused, run_cli

BAD = {
    "no_key": (["drag-parity"], r"--wrt: give at least one design key"),
    "misspelt_key": (
        ["drag-parity", "--wrt", "drive.frequncy"],
        r"--wrt: is not written in this design file \(got 'drive\.frequncy'; \d+ keys of this "
        r"file can be differentiated, e\.g\. actuator\.stiffness, .*drive\.frequency",
    ),
    "not_a_number": (
        ["drag-parity", "--wrt", "transmission.type"],
        r"--wrt: is not a number \('balance-bar-differential'\) \(got 'transmission\.type'; "
        r"\d+ keys of this file can be differentiated",
    ),
    "solver_key": (
        ["drag-parity", "--wrt", "solver.rtol"],
        r"--wrt: is not a component value of the design \(got 'solver\.rtol'",
    ),
    "twice": (
        ["drag-parity", "--wrt", "drive.frequency", "--wrt", "drive.frequency"],
        r"--wrt: is given twice \(got 'drive\.frequency'; each key once\)",
    ),
    "unknown_metric": (
        ["drag-parity", "--wrt", "drive.frequency", "--metric", "lift"],
        r"--metric: is not a cycle metric of this design \(got 'lift'; one of "
        r"stroke_pp_left/right, rotation_amp_left/right, .*mean_actuator_power, "
        r"max_floquet_multiplier\)",
    ),
    "metric_of_a_forced_design_on_a_prescribed_stroke": (
        ["tec-free-play", "--wrt", "drive.frequency", "--metric", "mean_lift_left"],
        r"--metric: is not a cycle metric of this design \(got 'mean_lift_left'; one of "
        r"pitch_amp_left/right, mid_stroke_angle_of_attack_left/right, thrust, .*"
        r"mean_stroke_power, max_floquet_multiplier\)",
    ),
    "not_differentiable": (
        ["drag-parity", "--wrt", "wings.left.q_span"],
        r"--wrt: its value is refused while differentiating the build .*\(got "
        r"'wings\.left\.q_span'; \d+ keys of this file can be differentiated",
    ),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_sensitivity_input_exits_2_with_one_line(tmp_path, name):
    args, pattern = BAD[name]
    out = tmp_path / "out"
    proc = run_cli(["sensitivity", *args, "--out", out], tmp_path)
    assert_refused(proc, pattern, out, tmp_path)


def test_an_output_path_that_is_a_file_is_refused_first(tmp_path):
    blocker = tmp_path / "taken"
    blocker.write_text("")
    proc = run_cli(["sensitivity", "drag-parity", "--wrt", "drive.frequency", "--out", blocker],
                   tmp_path)  # fmt: skip
    assert proc.returncode == 2
    assert re.search(r"--out: .*taken exists and is not a folder", proc.stderr)
    assert blocker.read_text() == ""
