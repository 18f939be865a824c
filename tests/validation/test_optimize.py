"""``wingbeat optimize drag-parity``: the bundled problem solved from the CLI, and its
optimum checked against the first-order (KKT) conditions by an independent evaluation.

The problem (src/wingbeat/cases/drag_parity_optimize.toml): maximise the two wings'
cycle-mean lift per mean actuator power over the hinge stiffness, the crank length and
the drive frequency, with each wing's stroke ≤ 120° peak to peak, the lift at least the
starting design's, and a stable orbit.

The KKT check does not reuse the optimiser's numbers: it reads the optimised design file
the CLI wrote, solves its steady state and exact Jacobian again
(:func:`design_sensitivities` on that file), forms the normalised problem's gradients
(variables scaled to their bounds, objective by its starting value, constraints by their
bounds) and asks for non-negative multipliers of the active constraints and bounds that
make the objective's gradient stationary (non-negative least squares). A point that is
not a constrained optimum leaves a residual of the order of the gradient (1); the
optimiser stops at ftol 1e-6, so a residual below 1e-2 of the gradient is the
stationarity it can reach and well below what a non-optimal point leaves.
"""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

from conftest import run_cli


@pytest.fixture(scope="module")
def optimized(tmp_path_factory):
    folder = tmp_path_factory.mktemp("optimize")
    out = folder / "out"
    proc = run_cli(["optimize", "drag-parity", "--out", out, "-q"], folder)
    assert proc.returncode == 0, proc.stderr
    return proc, out, json.loads((out / "summary.json").read_text())


def test_the_cli_writes_the_path_the_figure_and_the_optimised_design(optimized):
    from wingbeat.reports.io import load_dataset

    proc, out, summary = optimized
    names = sorted(p.name for p in out.iterdir())
    assert names == ["drag_parity-optimized.toml", "optimization.nc", "optimization.pdf",
                     "optimization.png", "summary.json"]  # fmt: skip
    assert "wingbeat optimize · drag-parity (SLSQP" in proc.stdout
    assert "KKT residual" in proc.stdout
    ds = load_dataset(out / "optimization.nc")
    assert ds.attrs["success"] == 1
    assert ds.sizes["iteration"] >= 2 and ds.sizes["key"] == 3 and ds.sizes["constraint"] == 3
    # summary in mN/mW (the display units of lift and power), the file in SI: N/W
    assert summary["objective_unit"] == "mN/mW"
    assert float(ds["objective"][-1]) == pytest.approx(summary["objective_optimum"], rel=1e-9)
    assert summary["converged"] and summary["gain"] > 1.0
    assert summary["max_floquet_multiplier_optimum"] < 1.0


def test_the_optimum_meets_the_kkt_conditions(optimized):
    from importlib.resources import files

    from wingbeat.studies.optimize import kkt_residual
    from wingbeat.studies.sensitivity import design_sensitivities
    from wingbeat.units import to_si

    _, out, summary = optimized
    problem = tomllib.loads(files("wingbeat.cases").joinpath("drag_parity_optimize.toml")
                            .read_text())  # fmt: skip
    data = tomllib.loads((out / "drag_parity-optimized.toml").read_text())
    keys = list(problem["variables"])
    metrics = ["mean_lift_left", "mean_lift_right", "mean_actuator_power", "stroke_pp_left",
               "stroke_pp_right"]  # fmt: skip
    res = design_sensitivities(data, keys, metrics, source="optimized")
    assert res.success, res.message
    v, jac = dict(zip(metrics, res.value, strict=True)), res.jacobian
    row = {m: i for i, m in enumerate(metrics)}
    lift = v["mean_lift_left"] + v["mean_lift_right"]
    dlift = jac[row["mean_lift_left"]] + jac[row["mean_lift_right"]]
    power, dpower = v["mean_actuator_power"], jac[row["mean_actuator_power"]]
    obj = lift / power
    dobj = (dlift * power - lift * dpower) / power**2
    # the file writes the optimum to 6 significant digits: the same point to ~1e-6
    assert obj == pytest.approx(summary["objective_optimum"], rel=1e-5)

    # the normalised problem: z over the bounds, f = −J/J₀, g ≥ 0 scaled by the bounds
    entry = {k["key"]: k for k in summary["keys"]}
    span = np.array([to_si(entry[k]["max"] - entry[k]["min"], entry[k]["unit"])[0]
                     for k in keys])  # fmt: skip
    j0 = summary["objective_start"]
    grad_f = -dobj * span / j0
    cap = math.radians(120.0)
    lift0 = summary["constraints"][2]["bound"] * 1e-3  # mN -> N
    g = np.array([(cap - v["stroke_pp_left"]) / cap, (cap - v["stroke_pp_right"]) / cap,
                  (lift - lift0) / lift0])  # fmt: skip
    dg = np.stack([-jac[row["stroke_pp_left"]] / cap, -jac[row["stroke_pp_right"]] / cap,
                   dlift / lift0]) * span[None, :]  # fmt: skip
    assert np.all(g >= -1e-5), g  # feasible
    active = np.abs(g) <= 1e-4
    assert active.tolist() == [c["active"] for c in summary["constraints"]]
    z = np.array([(entry[k]["optimum"] - entry[k]["min"]) / (entry[k]["max"] - entry[k]["min"])
                  for k in keys])  # fmt: skip
    at_bound = np.where(z <= 1e-6, -1, np.where(z >= 1 - 1e-6, 1, 0))
    assert active.any() or at_bound.any()  # a constrained optimum, not an interior one
    resid, lam = kkt_residual(grad_f, dg, active, at_bound)
    assert resid < 1e-2, (resid, lam, grad_f, dg, active, at_bound)
    assert np.all(lam >= 0.0)
    # the CLI's multipliers are the same conditions on the same numbers
    assert lam[active] == pytest.approx(
        [c["multiplier"] for c, a in zip(summary["constraints"], active, strict=True) if a],
        rel=1e-3,
        abs=1e-6,
    )
    # without the active constraints the gradient would not vanish: they matter
    free, _ = kkt_residual(grad_f, dg, np.zeros(3, dtype=bool), at_bound)
    assert free > 10 * resid


def test_the_apparatus_gear_ratio_reaches_10_hz_at_the_lowest_torque(tmp_path):
    """``wingbeat optimize apparatus``: minimise the peak motor torque over the gear ratio
    and the crank radius with f ≥ 10 Hz and the stroke kept. Both constraints bind (two
    variables, two active constraints: a vertex, so the KKT multipliers are exact). The
    frequency is speed-limited (f ∝ 1/N_g within 1 % near the design, section 32's
    log-sensitivity −0.996), so the ratio that gives exactly 10 Hz is about
    18 × 10.857/10 = 19.54; checked here independently by solving the written design
    again: 10 Hz to 1e-6 and the stroke at ±30°."""
    import math

    from wingbeat.studies.sensitivity import design_sensitivities

    out = tmp_path / "out"
    proc = run_cli(["optimize", "apparatus", "--out", out, "-q"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    ratio, radius = (k["optimum"] for k in summary["keys"])
    assert ratio == pytest.approx(18 * 10.857 / 10, rel=5e-3)
    assert radius == pytest.approx(1.0, rel=1e-6)  # cm: the stroke floor holds it
    assert [c["active"] for c in summary["constraints"]] == [True, True]
    assert all(c["multiplier"] > 0 for c in summary["constraints"])
    assert summary["gain"] < 1.0  # a lower torque than N_g = 18's
    data = tomllib.loads((out / "apparatus_ratio-optimized.toml").read_text())
    assert data["actuator"]["gear_ratio"] == pytest.approx(ratio, rel=1e-5)
    res = design_sensitivities(data, ["actuator.gear_ratio"], ("frequency", "stroke_pp",
                                                               "max_motor_torque"))  # fmt: skip
    assert res.success, res.message
    assert res.value[0] == pytest.approx(10.0, rel=1e-5)  # the file rounds to 6 digits
    assert res.value[1] == pytest.approx(math.radians(60.0), rel=1e-6)
    assert res.value[2] * 1e3 == pytest.approx(summary["objective_optimum"], rel=1e-5)
    # the torque falls with the ratio: only the frequency floor stops it
    assert res.jacobian[2, 0] < 0 and res.jacobian[0, 0] < 0
