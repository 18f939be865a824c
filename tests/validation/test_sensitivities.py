"""``wingbeat sensitivity`` on bundled cases, end to end, against central differences.

The hybrid-actuator design (forced at 30 Hz, symmetric at δ2 = 0) differentiated with
respect to three keys of three components — the drive frequency, the actuator's
stiffness and the four-bar's input link L1 — by the CLI in this process with
``--check``: the exact sensitivities (the build by ``jax.jvp``, the steady state by the
implicit function theorem, its tangents integrated with the orbit under one step
control at the design's rtol) against central differences of the full solve, in which
each key is written into the design file at p (1 ± 1e-4), validated and solved again as
``wingbeat run`` solves it, at the design's rtol × 1e-2. Criterion for every finite
log-sensitivity ℓ: |ℓ − ℓ_diff| ≤ 1e-5 |ℓ_diff| + 1e-6. Measured 2026-12-24: every finite
log-sensitivity within 1.2e-6 absolute: at most 1.7e-6 relative where |ℓ| > 0.1 (mean
power per L1: 0.6895317 against 0.6895306), and the stroke per frequency (ℓ = −0.0059)
within 6.5e-8. Before the tangents were under step control (forward mode through the
integrator, the orbit's steps frozen) they were 1e-5 off at the design's rtol (mean
power per L1 0.674216 against 0.6742232 W/m) and 1.8e-6 at 1e-2 of it.

The case's own run is requested first: its steady-state solve is the one the
sensitivity's first solve reuses (one compilation per session).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import assert_log_agrees, run_cli
from wingbeat.reports.io import load_dataset

KEYS = ("drive.frequency", "actuator.stiffness", "transmission.L1")


@pytest.fixture(scope="module")
def hybrid_sensitivity(case_run, tmp_path_factory):
    case_run("hybrid-actuator")
    folder = tmp_path_factory.mktemp("sensitivity")
    args = ["sensitivity", "hybrid-actuator", "--check", "--json", "--out", folder / "out"]
    for k in KEYS:
        args += ["--wrt", k]
    proc = run_cli(args, folder)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout), folder / "out"


def _table(summary, field):
    return np.array([[np.nan if v is None else v for v in m[field]] for m in summary["metrics"]])


def test_exact_sensitivities_equal_central_differences(hybrid_sensitivity):
    summary, _ = hybrid_sensitivity
    assert summary["converged"] and summary["message"] == "converged"
    assert [k["key"] for k in summary["keys"]] == list(KEYS)
    assert [k["unit"] for k in summary["keys"]] == ["Hz", "N/m", "um"]
    exact, diff = _table(summary, "log_sensitivity"), _table(summary, "difference_log_sensitivity")
    names = [m["metric"] for m in summary["metrics"]]
    finite = np.isfinite(exact)
    assert np.array_equal(finite, np.isfinite(diff))
    # stroke, lift and power per wing (zero metrics have no log-sensitivity)
    assert finite.sum() >= 12, names
    err = np.abs(exact[finite] - diff[finite])
    assert np.all(err <= 1e-5 * np.abs(diff[finite]) + 1e-6), (exact, diff)
    # the frequency moves the lift about as the square of the wing speed f·Φ
    lift = names.index("mean_lift_left")
    stroke = names.index("stroke_pp_left")
    assert exact[lift, 0] == pytest.approx(2.0 + 2.0 * exact[stroke, 0], abs=0.01)


def test_symmetric_design_and_kinks_are_reported_as_such(hybrid_sensitivity):
    summary, _ = hybrid_sensitivity
    by = {m["metric"]: m for m in summary["metrics"]}
    for name in ("stroke_pp", "mean_lift"):  # mirror wings: identical rows
        left, right = by[f"{name}_left"], by[f"{name}_right"]
        assert left["value"] == pytest.approx(right["value"], rel=1e-12)
        np.testing.assert_allclose(left["derivative_si"], right["derivative_si"], rtol=1e-9)
    # at δ2 = 0 no net yaw: the mean is 0 with derivative 0, the RMS of 0 has a kink
    assert by["mean_yaw_torque"]["value"] == 0.0
    assert by["mean_yaw_torque"]["derivative_si"] == [0.0, 0.0, 0.0]
    assert by["rms_yaw_torque"]["derivative_si"] == [None, None, None]
    assert by["rms_yaw_torque"]["log_sensitivity"] == [None, None, None]


def test_files_reload_with_the_printed_numbers(hybrid_sensitivity):
    summary, out = hybrid_sensitivity
    names = sorted(p.name for p in out.iterdir())
    assert names == ["sensitivity.nc", "sensitivity.pdf", "sensitivity.png", "summary.json"]
    assert json.loads((out / "summary.json").read_text()) == summary
    ds = load_dataset(out / "sensitivity.nc")
    assert list(ds["key"].values) == list(KEYS)
    assert list(ds["key_unit"].values) == ["Hz", "N/m", "um"]
    assert ds.attrs["status"] == "success" and ds.attrs["source"].endswith("hybrid_actuator.toml")
    np.testing.assert_array_equal(ds["log_sensitivity"].values,
                                  _table(summary, "log_sensitivity"))  # fmt: skip
    np.testing.assert_array_equal(ds["jacobian"].values, _table(summary, "derivative_si"))
    assert ds["jacobian"].attrs["units"] == "metric_unit / key_si_unit"
    assert ds["difference_log_sensitivity"].shape == (len(summary["metrics"]), len(KEYS))


def test_floquet_modulus_derivative_equals_central_differences(hybrid_sensitivity):
    """The largest Floquet multiplier modulus of hybrid-actuator's steady orbit (a damped
    pair: the actuator's δ1 and its rate) differentiated to the same keys on the CasADi
    engine — the monodromy along (dy*/dp, e_k) by CVODES forward sensitivities of the
    variational equations, under the orbit's step control, then the eigenvalue's
    first-order perturbation — against central differences of the engine's multipliers
    of the full solve; the other metrics as in the CLI's call (same compiled program).
    Named explicitly: it is not in the default set. Criterion 1e-4 relative per entry,
    measured 2026-12-25 at most 2.7e-5 (frequency: 7.03409 against 7.03390; the
    differences' own error, a multiplier's integration error over the step h = 1e-4:
    differences of the engine's orbits at rtol 1e-12 meet the exact values to 1e-6).
    Before, through JAX (forward over forward mode, the tangents' error not controlled)
    and against JAX's multipliers, it was 1.9e-3 at 1e-2 of the design's tolerances and
    moved with any rounding change in the equations (7.0351 on 2026-12-24, 7.0241 a day
    later); on a smooth system the rule meets the closed form to 1e-7
    (tests/unit/test_engine.py, tests/unit/test_sensitivity.py)."""
    import tomllib

    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.studies.sensitivity import FLOQUET, design_sensitivities, sensitivity_metrics

    summary, _ = hybrid_sensitivity
    default = [m["metric"] for m in summary["metrics"]]
    assert FLOQUET not in default
    path = CASES["hybrid-actuator"].design_path
    assert FLOQUET in sensitivity_metrics(load_design(path))
    res = design_sensitivities(tomllib.loads(path.read_text()), KEYS, [*default, FLOQUET],
                               check=True)  # fmt: skip
    assert res.success, res.message
    i = res.metrics.index(FLOQUET)
    assert res.value[i] == pytest.approx(res.max_floquet_multiplier, rel=1e-12)
    assert 0 < res.value[i] < 1
    exact, diff = res.log_sensitivity[i], res.difference_log_sensitivity[i]
    assert np.all(np.abs(exact - diff) <= 1e-4 * np.abs(diff)), (exact, diff)
    # the other rows are the CLI's (the default call's) numbers
    for j, name in enumerate(default):
        np.testing.assert_allclose(res.jacobian[j], _nan(summary["metrics"][j]["derivative_si"]),
                                   rtol=1e-12, err_msg=name)  # fmt: skip


def _nan(values):
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def test_crank_drive_sensitivities_equal_central_differences():
    """The apparatus's autonomous crank orbit (the period is its own), with the gearbox as
    a plain ratio (apparatus_ratio.toml): the return map's fixed point differentiated by
    the implicit function theorem, against central differences of the full solve, per
    entry to 1e-5 relative (measured at most 5.2e-6: the motor-speed peak's crank-radius
    entry). Also pinned: the frequency is speed-limited (log-sensitivity −1 to the gear
    ratio within 1 %, +1 to the voltage within 1 %) and the stroke depends on the crank
    radius alone, with dΦ/dR = 2a/(a² + R²) (Φ = 2 atan(R/a): the paper's R/a = 1/√3 for
    ±30°, the crank-slider with h0 = l0)."""
    import math
    import tomllib
    from importlib.resources import files

    from wingbeat.studies.sensitivity import design_sensitivities

    data = tomllib.loads(files("wingbeat.cases").joinpath("apparatus_ratio.toml").read_text())
    keys = ["actuator.gear_ratio", "transmission.crank_radius", "drive.voltage"]
    res = design_sensitivities(data, keys, (), check=True)
    assert res.success, res.message
    assert res.metrics == ("frequency", "max_motor_torque", "max_motor_speed", "stroke_pp")
    exact, diff = res.jacobian, res.difference_jacobian
    scale = np.max(np.abs(diff), axis=1, keepdims=True)
    assert np.all(np.abs(exact - diff) <= 1e-5 * np.abs(diff) + 1e-9 * scale), (exact, diff)
    assert res.value[0] == pytest.approx(10.857, abs=5e-3)  # the case file's 10.87 Hz note
    log = res.log_sensitivity
    assert log[0, 0] == pytest.approx(-1.0, abs=0.01) and log[0, 2] == pytest.approx(1.0, abs=0.01)
    a, r = 1.7320508076e-2, 1.0e-2
    assert res.value[3] == pytest.approx(2 * math.atan(r / a), rel=1e-6)
    assert exact[3, 1] == pytest.approx(2 * a / (a**2 + r**2), rel=1e-6)
    assert exact[3, 0] == 0.0 and exact[3, 2] == 0.0
    assert 0 < res.max_floquet_multiplier < 1


def test_prescribed_stroke_sensitivities_equal_central_differences():
    """tec-free-play (the stroke prescribed, each wing pitching on its root spring behind
    the servo's ±3° free play, the smooth backlash law): wing pitch, mid-stroke angle of
    attack, thrust and stroke power against central differences of the full solve for the
    root stiffness, the servo's backlash and the drive frequency. Measured 2026-12-24:
    the entries with |ℓ| > 0.1 at most 3e-7 relative; the smaller ones (|ℓ| 5e-4-0.03:
    the backlash column, thrust per stiffness) within 3e-7 absolute (pitch amplitude per
    backlash 0.0098695 against 0.0098698).
    With forward mode through the integrator at the design's rtol that column was
    3e-5-1e-4 off. The
    moments about the centre of mass are zero by the design's symmetry (both servos at
    the same twist, a symmetric stroke): their values and derivatives are checked as
    zero to the solve's accuracy instead, against the thrust's lever arm."""
    import tomllib
    from importlib.resources import files

    from wingbeat.studies.sensitivity import PRESCRIBED_STROKE_METRICS, design_sensitivities

    data = tomllib.loads(files("wingbeat.cases").joinpath("tec_free_play.toml").read_text())
    keys = ["wings.rotation.hinge_stiffness", "actuator.backlash", "drive.frequency"]
    res = design_sensitivities(data, keys, (), check=True)
    assert res.success, res.message
    assert res.metrics == tuple(PRESCRIBED_STROKE_METRICS)
    names = list(res.metrics)
    smooth = [i for i, n in enumerate(names) if not n.endswith("_moment")]
    assert_log_agrees(res, smooth)
    # the calibration's target: 45 deg at mid-stroke (the case file's first line)
    aoa = names.index("mid_stroke_angle_of_attack_left")
    assert np.degrees(res.value[aoa]) == pytest.approx(45.0, abs=0.01)
    # mirror wings: identical rows
    for name in ("pitch_amp", "mid_stroke_angle_of_attack"):
        i, j = names.index(f"{name}_left"), names.index(f"{name}_right")
        np.testing.assert_allclose(res.jacobian[i], res.jacobian[j], rtol=1e-9)
    # a stiffer root pitches less; more free play lets the wing pitch more
    amp = names.index("pitch_amp_left")
    assert res.jacobian[amp, 0] < 0 < res.jacobian[amp, 1]
    lever = res.value[names.index("thrust")] * 0.010  # thrust × the 10 mm shoulder height
    p = res._si_values()
    for i in (n for n in range(len(names)) if names[n].endswith("_moment")):
        assert abs(res.value[i]) < 1e-7 * lever
        assert np.all(np.abs(res.jacobian[i] * p) < 1e-5 * lever), names[i]
