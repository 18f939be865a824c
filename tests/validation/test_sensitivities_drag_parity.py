"""drag-parity's design sensitivities against central differences of the full solve
(a module of its own so that the test suite's two workers can share the sensitivity
tests, each of which compiles a model structure's programs for minutes)."""

from __future__ import annotations

import numpy as np


def test_drag_parity_sensitivities_equal_central_differences():
    """drag-parity (Uncut PARITy, 8 states, two wings with fabricated asymmetry) to the
    crank length, the hinge stiffness and the drive frequency. Criterion per metric row:
    every log-sensitivity within 1e-5 of the row's largest |ℓ| (normwise), except the
    mean roll torque, 5e-5: it is the difference of the wings' torques (3.4e-9 N·m
    between torques of 1e-6 N·m) and its derivatives cancel about 15-fold too (per
    log-frequency 2.4e-7 N·m against about 3.5e-6 N·m per wing, estimated), so an
    error of 1.4e-6 per wing is 2.1e-5 of the row. Measured 2026-12-24: stroke, rotation
    amplitude and lag, lift and power per wing at most 5.6e-7 of their row's largest
    (stroke pp left, frequency: 1.6693775 against 1.6693771), the stroke difference and
    the RMS and mean yaw torques 2.2e-6-4.1e-6, the mean roll torque 2.1e-5. The
    tangents are integrated with the orbit under one step control; with forward mode
    through the integrator (the orbit's steps frozen) the lags were 2.4e-5 and the roll
    torque 9.6e-5 off, because the quasi-steady drag's |v|v has a second derivative that
    jumps at each stroke reversal (docs/models.md section 32)."""
    import tomllib
    from importlib.resources import files

    from wingbeat.studies.sensitivity import design_sensitivities

    data = tomllib.loads(files("wingbeat.cases").joinpath("drag_parity.toml").read_text())
    keys = ["transmission.crank_length", "wings.rotation.hinge_stiffness", "drive.frequency"]
    res = design_sensitivities(data, keys, (), check=True)
    assert res.success, res.message
    exact, diff = res.log_sensitivity, res.difference_log_sensitivity
    names = list(res.metrics)
    for i, name in enumerate(names):
        scale = np.max(np.abs(diff[i]))
        tol = 5e-5 if name == "mean_roll_torque" else 1e-5
        assert np.max(np.abs(exact[i] - diff[i])) <= tol * scale, (name, exact[i], diff[i])
    # the stroke rises with the drive frequency and falls with the hinge stiffness
    s = names.index("stroke_pp_left")
    assert exact[s, 2] > 1.0 and exact[s, 1] < -1.0
    assert 0 < res.max_floquet_multiplier < 1
