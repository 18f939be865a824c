"""The optimiser's plumbing and its KKT check against closed forms.

The steady-state solve is replaced by a stand-in with closed-form metrics of the keys'
values (same result type), so these tests check the scaling, signs, constraint handling,
path record, written design and KKT multipliers of :func:`optimize` in seconds; the real
drag-parity optimisation is in tests/validation/test_optimize.py.

Stand-in: x = k / k₀ (hinge stiffness), y = f / f₀ (frequency); each wing's mean lift
x y / 2 [N], mean power 1 W, each wing's stroke x + y [rad]. Maximising lift per power
(x y) with stroke ≤ 120° = 2π/3 rad gives x* = y* = π/3 with the constraint active; in
the solver's normalised problem (f = −x y / 1, g = (2π/3 − x − y)/(2π/3), variables in
[0, 1] over the bounds) its multiplier is λ = x* (2π/3) (since ∂f/∂x = −y and
∂g/∂x = −1/(2π/3)) times 1 for each of the two identical constraints, shared.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from wingbeat.studies import optimize as opt

K0, F0 = 4.2290e-6, 110.0
CAP = 2.0 * math.pi / 3.0

PROBLEM = """
[optimize]
design = "drag-parity"
method = "{method}"
tolerance = 1e-10
max_iterations = 300

[objective]
maximize = ["mean_lift_left", "mean_lift_right"]
per = "mean_actuator_power"

[variables]
"wings.rotation.hinge_stiffness" = {{ min = "2 uN*m/rad", max = "8 uN*m/rad" }}
"drive.frequency" = {{ min = "90 Hz", max = "130 Hz" }}

[[constraints]]
metric = "stroke_pp_left"
max = "120 deg"

[[constraints]]
metric = "mean_lift_left"
min = "start"
"""


def _stand_in(calls):
    import wingbeat.studies.sensitivity as sens

    def solve(request, **_):
        k, f = request.p0
        x, y = k / K0, f / F0
        calls.append((x, y))
        vals = {"mean_lift_left": (0.5 * x * y, (0.5 * y / K0, 0.5 * x / F0)),
                "mean_lift_right": (0.5 * x * y, (0.5 * y / K0, 0.5 * x / F0)),
                "mean_actuator_power": (1.0, (0.0, 0.0)),
                "stroke_pp_left": (x + y, (1.0 / K0, 1.0 / F0))}  # fmt: skip
        value = np.array([vals[m][0] for m in request.metrics])
        jac = np.array([vals[m][1] for m in request.metrics])
        return sens.DesignSensitivities(
            source=request.source, keys=request.keys, key_units=request.key_units,
            key_values=request.key_values, si_units=request.si_units, metrics=request.metrics,
            metric_units=request.metric_units, value=value, jacobian=jac,
            log_sensitivity=jac * np.asarray(request.p0)[None, :] / value[:, None],
            difference_jacobian=None, difference_step=1e-4, max_floquet_multiplier=0.3,
            period=1 / f, elapsed=0.0, success=True, message="converged",
        )  # fmt: skip

    return solve


@pytest.fixture(scope="module")
def design():
    from importlib.resources import files

    path = files("wingbeat.cases").joinpath("drag_parity.toml")
    return tomllib.loads(path.read_text()), path.read_text()


@pytest.mark.parametrize("method", ["SLSQP", "trust-constr"])
def test_optimum_and_multipliers_match_the_closed_form(design, method, monkeypatch):
    import wingbeat.studies.sensitivity as sens

    data, text = design
    calls = []
    monkeypatch.setattr(sens, "design_sensitivities", _stand_in(calls))
    prob = opt.prepare_optimization(tomllib.loads(PROBLEM.format(method=method)), data,
                                    source="problem.toml", design_source="drag_parity.toml",
                                    design_text=text)  # fmt: skip
    res = opt.optimize(prob)
    assert res.success, res.message
    x, y = res.optimum[0] * 1e-6 / K0, res.optimum[1] / F0
    assert x == pytest.approx(math.pi / 3, rel=1e-5)
    assert y == pytest.approx(math.pi / 3, rel=1e-5)
    assert res.objective_optimum == pytest.approx((math.pi / 3) ** 2, rel=1e-6)
    assert res.gain == pytest.approx((math.pi / 3) ** 2, rel=1e-6)  # the start is x = y = 1
    # the stroke cap is active, the lift floor (its start value, x y / 2 = 1/2) is not
    assert list(res.constraint_active) == [True, False]
    assert res.constraint_bounds[1] == pytest.approx(0.5)
    assert res.constraint_optimum[0] == pytest.approx(CAP, rel=1e-6)
    assert list(res.bound_active) == [0, 0]
    # normalised multiplier of the cap: ∂f/∂z = λ ∂g/∂z per variable (z over the bounds)
    span_x = (8e-6 - 2e-6) / K0
    grad_f = -(math.pi / 3) * span_x  # ∂(−x y)/∂z_x at the optimum
    grad_g = -span_x / CAP
    assert res.multipliers[0] == pytest.approx(grad_f / grad_g, rel=1e-4)
    assert res.multipliers[1] == 0.0
    assert res.kkt_residual < 1e-5
    # the path starts at the design, ends at the optimum, every point is an evaluation
    assert res.path_values[0] == pytest.approx([4.2290, 110.0])
    assert res.path_values[-1] == pytest.approx(res.optimum)
    assert res.evaluations == len(calls) and res.evaluations <= 150
    # the written design holds the optimum at its keys, everything else as it was
    written = tomllib.loads(res.optimized_design)
    assert written["drive"]["frequency"] == f"{res.optimum[1]:.6g} Hz"
    assert written["wings"]["rotation"]["hinge_stiffness"] == f"{res.optimum[0]:.6g} uN*m/rad"
    assert written["actuator"] == data["actuator"]
    assert res.optimized_design.splitlines()[0].startswith(
        "# Optimised by `wingbeat optimize` (problem.toml): maximize"
    )
    ds = res.to_xarray()
    assert ds["objective"].shape == (len(res.path_objective),)
    assert float(ds.attrs["gain"]) == pytest.approx(res.gain)


def test_kkt_residual_of_a_bound_and_a_constraint():
    """min x² + y² s.t. g = x + y − 1 ≥ 0, x ≤ 0.3 (upper bound): optimum (0.3, 0.7),
    ∇f = (0.6, 1.4) = λ ∇g − μ e_x with λ = 1.4, μ = 0.8."""
    res, lam = opt.kkt_residual(np.array([0.6, 1.4]), np.array([[1.0, 1.0]]),
                                np.array([True]), np.array([1, 0]))  # fmt: skip
    assert res < 1e-12 and lam[0] == pytest.approx(1.4)
    # the same gradient with the constraint inactive (a point inside it) is not stationary:
    # only the upper bound's −μ e_x (μ ≥ 0) is left, which cannot give ∇f_x = +0.6, so
    # the whole gradient stays as the residual
    res, lam = opt.kkt_residual(np.array([0.6, 1.4]), np.array([[1.0, 1.0]]),
                                np.array([False]), np.array([1, 0]))  # fmt: skip
    assert res == pytest.approx(1.0) and lam[0] == 0.0
    # a multiplier of the wrong sign is not accepted: ∇f = −∇g would need λ = −1
    res, lam = opt.kkt_residual(np.array([-1.0, -1.0]), np.array([[1.0, 1.0]]),
                                np.array([True]), np.array([0, 0]))  # fmt: skip
    assert res == pytest.approx(1.0) and lam[0] == 0.0


def test_a_failed_solve_ends_the_search_with_its_reason(design, monkeypatch):
    import dataclasses

    import wingbeat.studies.sensitivity as sens

    data, text = design
    calls = []
    good = _stand_in(calls)

    def flaky(request, **kw):
        out = good(request, **kw)
        if len(calls) > 2:
            return dataclasses.replace(out, success=False, message="Newton did not converge")
        return out

    monkeypatch.setattr(sens, "design_sensitivities", flaky)
    prob = opt.prepare_optimization(tomllib.loads(PROBLEM.format(method="SLSQP")), data,
                                    source="problem.toml", design_text=text)  # fmt: skip
    res = opt.optimize(prob)
    assert not res.success
    assert "steady state failed at wings.rotation.hinge_stiffness = " in res.message
    assert "Newton did not converge" in res.message
    assert res.evaluations == 2 and res.path_values.shape[0] >= 1


def test_the_apparatus_problem_design_is_the_case_with_its_ratio():
    """apparatus_ratio.toml (the design of the bundled apparatus problem) is apparatus.toml
    with the gear train written as its ratio and without the studies: nothing else may
    drift apart."""
    from importlib.resources import files

    from wingbeat.design.load import validate

    folder = files("wingbeat.cases")
    case = tomllib.loads(folder.joinpath("apparatus.toml").read_text())
    ratio = tomllib.loads(folder.joinpath("apparatus_ratio.toml").read_text())
    train = case["actuator"].pop("gear_train")
    assert (
        ratio["actuator"].pop("gear_ratio")
        == validate(
            {**case, "actuator": {**case["actuator"], "gear_train": train}}
        ).design.actuator.ratio()
    )
    case.pop("studies")
    case["notes"].pop("gear_topology")
    assert ratio.pop("meta")["name"] == "apparatus-ratio"
    case.pop("meta")
    assert ratio == case
