"""mfi-thorax's design sensitivities against central differences of the full solve
(a module of its own so that the test suite's two workers can share the sensitivity
tests: this one compiles for about 12 minutes)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import assert_log_agrees


def test_mfi_thorax_sensitivities_equal_central_differences():
    """mfi-thorax (the two-actuator thorax driven by spar sinusoids, symmetric wings) to
    the drive frequency, the spar stiffness and the wings' inertia. Criterion: every
    log-sensitivity of the metrics that are not zero by symmetry within 1e-5 relative
    (+1e-6); measured 2026-12-23 at most 1.4e-6 relative (rotation amplitude, left, per
    spar stiffness), the rest below 3e-7. The stroke difference and the airframe torques
    are zero by the design's mirror symmetry (1e-15 rad, 1e-20 N·m: round-off), so their
    differences are round-off over a step and only the values are checked."""
    import tomllib
    from importlib.resources import files

    from wingbeat.studies.sensitivity import design_sensitivities

    data = tomllib.loads(files("wingbeat.cases").joinpath("mfi_thorax.toml").read_text())
    keys = ["drive.frequency", "transmission.spar_stiffness", "wings.inertia_zz"]
    res = design_sensitivities(data, keys, (), check=True)
    assert res.success, res.message
    names = list(res.metrics)
    zero = [i for i, n in enumerate(names) if n == "amplitude_difference" or "_torque" in n]
    assert len(zero) == 5
    assert np.all(np.abs(res.value[names.index("amplitude_difference")]) < 1e-12)
    assert np.all(np.abs(res.value[zero[1:]]) < 1e-15)
    assert_log_agrees(res, [i for i in range(len(names)) if i not in zero])
    s = names.index("stroke_pp_left")
    assert res.value[s] == pytest.approx(res.value[names.index("stroke_pp_right")], rel=1e-12)
