"""wingbeat benchmarks (not part of the test suite).

    python benchmarks/run.py [--quick] [--json]

Each benchmark times wingbeat against a plain scipy ``solve_ivp`` (RK45) + numpy
baseline of the same equations at the same tolerance, in the same run, and prints the
ratio. Compilation is timed separately (``compile_s``). Implemented so far:

- ``hybrid_sweep``: the hybrid-actuator case's system (one coordinate δ1, correlated
  wings; the general ``FlappingSystem`` built from its component tables), a
  21 × 31 frequency × δ2 grid (20–40 Hz × ±75 µm) to periodic steady state.
  wingbeat: :func:`~wingbeat.analysis.periodic.periodic_steady_state_batch` (transient
  + Newton shooting + Floquet multipliers, ``vmap``-batched). Baseline: integrate each
  point with ``solve_ivp`` from rest, period by period, until the state at the start of
  a period changes by less than the tolerance (relative) from one period to the next.
  The baseline's RHS is eq. (1) with its δ1-derivatives by central differences, i.e. the
  paper's equation of motion written out in numpy. ``--quick`` times the baseline on
  every 10th point and scales to the grid.

- ``drag_parity_steady_state``: one Uncut PARITy steady state at rtol 1e-8 against a
  transient integrated until the cycle-to-cycle change is below the tolerance (``--quick``:
  20 baseline periods timed and scaled), plus a warm-started sweep point.
- ``monte_carlo``: drag-parity wing-asymmetry Monte Carlo through ``run_sweep`` on a
  2-worker local Dask cluster at two sample counts (throughput and peak memory).
- ``cli_cold_warm``: ``wingbeat run`` apparatus and drag-parity in fresh processes with
  an empty and then a filled JAX persistent compilation cache, in the console script's
  ``EQX_ON_ERROR=nan`` and in equinox's default ``raise``.
- ``fast_commands``: ``wingbeat --help``, ``cases`` and ``check CASE`` in fresh processes,
  against a fresh python importing scipy's ``solve_ivp``.
- ``compile_structures``: tracing, lowering and XLA compilation of each bundled case's
  steady-state solve in a fresh process, against one solve_ivp period of its model.
- ``calibration``: the drag-parity and hybrid-actuator calibrations (Levenberg–Marquardt on
  exact steady-state Jacobians) against scipy ``least_squares`` with finite differences,
  each evaluation priced at its solve_ivp cost.
- ``sensitivity``: hybrid-actuator's exact design sensitivities (3 keys, 12 metrics)
  against central differences of the solve_ivp baseline, and in steady-state solves.

See benchmarks/README.md for recorded figures and what is missed.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp


# ----------------------------------------------------------------------------------------
# hybrid sweep
# ----------------------------------------------------------------------------------------
def _hybrid_baseline(resolved, f, d2, rtol, max_periods=400):
    """Periods-to-convergence transient of one point with solve_ivp; returns (state, periods)."""
    d = resolved.design
    t = d.transmission
    L1, L2, L3, L4 = t.L1, t.L2, t.L3, t.L4
    # the wing's stroke inertia and Φ_ref as the design's system has them (correlated
    # wings: inertia_W = diag(0, I, I); the correlation's reference amplitude)
    wing = resolved.system.wings[0]
    inertia = float(wing.inertia_W[1, 1])
    k = d.actuator.stiffness
    F0 = d.actuator.force_amplitude
    rho = d.aerodynamics.air_density
    cr3 = d.wings.chord * d.wings.span**4 / 4
    ref = float(wing.aero.correlation.reference_amplitude)
    rot = d.wings.rotation
    mid, end = rot.mid_stroke_angle_of_attack, rot.end_stroke_angle_of_attack

    def phi(d1):
        out = []
        for lx in (L3 + d2, L3 - d2):
            ly = L1 + L2 - L4
            c1 = L3**2 + (L2 - L4) ** 2 - L1**2 + lx**2
            c2 = 2 * np.sqrt(L3**2 + (L2 - L4) ** 2)
            h = ly - d1
            out.append(np.arccos((h**2 + c1) / (c2 * np.sqrt(lx**2 + h**2)))
                       + np.arctan2(lx, h) + np.arctan((L2 - L4) / L3) - np.pi / 2)  # fmt: skip
        return np.array(out)

    def rhs(tt, y):
        x, v = y
        e = 1e-8
        p0, pp, pm = phi(x), phi(x + e), phi(x - e)
        j = (pp - pm) / (2 * e)
        hh = (pp - 2 * p0 + pm) / e**2
        m = inertia * np.sum(j**2)
        dm = 2 * inertia * np.sum(j * hh)
        a = mid + (end - mid) * np.minimum((p0 / ref) ** 2, 1.0)
        cd = 1.9 - 1.5 * np.cos(2 * a)
        w = j * v
        moment = -0.5 * rho * cd * w * np.abs(w) * cr3
        force = F0 * np.sin(2 * np.pi * f * tt) - k * x + np.sum(moment * j)
        return [v, (force - 0.5 * dm * v * v) / m]

    T = 1.0 / f
    y = np.zeros(2)
    scale = None
    for n in range(1, max_periods + 1):
        sol = solve_ivp(rhs, (0.0, T), y, method="RK45", rtol=rtol, atol=rtol * 1e-6)
        y_new = sol.y[:, -1]
        scale = np.maximum(np.abs(y_new), 1e-3 * np.max(np.abs(y_new)) + 1e-30)
        if np.max(np.abs(y_new - y) / scale) < rtol and n > 1:
            return y_new, n
        y = y_new
    return y, max_periods


def bench_hybrid_sweep(quick: bool) -> dict:
    import jax.numpy as jnp

    from wingbeat.analysis.periodic import periodic_steady_state_batch
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.studies.control_sweep import system_at

    resolved = load_design(CASES["hybrid-actuator"].design_path)
    rtol = resolved.design.solver.rtol
    freqs = np.linspace(20, 40, 21)
    d2s = np.linspace(-75e-6, 75e-6, 31)
    points = [(f, d2) for f in freqs for d2 in d2s]
    models = [system_at(resolved.design, f, d2) for f, d2 in points]
    kw = dict(transient_periods=resolved.design.solver.transient_periods, n_samples=201,
              rtol=rtol, atol=rtol * 1e-6)  # fmt: skip
    t0 = time.perf_counter()
    periodic_steady_state_batch(models, jnp.zeros(2), **kw)  # compile + run
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    sols = periodic_steady_state_batch(models, jnp.zeros(2), **kw)
    ours = time.perf_counter() - t0
    step = 10 if quick else 1
    sub = points[::step]
    t0 = time.perf_counter()
    err = []
    for (f, d2), i in zip(sub, range(0, len(points), step), strict=True):
        y, _ = _hybrid_baseline(resolved, f, d2, rtol)
        ref = sols[i].state[0]
        err.append(np.max(np.abs(y - ref) / np.maximum(np.abs(ref), 1e-30)))
    base = (time.perf_counter() - t0) * len(points) / len(sub)
    # the same grid with a 4-period transient (the design's 10 as Newton fallback), in
    # one process and split over two worker processes
    short = dict(kw, transient_periods=4, fallback_periods=kw["transient_periods"])
    periodic_steady_state_batch(models, jnp.zeros(2), **short)  # compile
    t0 = time.perf_counter()
    sols4 = periodic_steady_state_batch(models, jnp.zeros(2), **short)
    ours4 = time.perf_counter() - t0
    diff4 = max(float(np.max(np.abs(a.state - b.state))) for a, b in zip(sols, sols4, strict=True))
    two = _hybrid_two_workers(len(points), short)
    return {
        "ours_s": two["wall_s"],
        "baseline_s": base,
        "ratio": base / two["wall_s"],
        "compile_s": first - ours,
        "one_process_design_transient_s": ours,
        "one_process_transient4_s": ours4,
        "two_workers_transient4_s": two["wall_s"],
        "transient4_max_state_difference": diff4,
        "transient4_converged": int(sum(s.success for s in sols4)),
        "transient4_fallbacks": int(sum(s.attempts > 1 for s in sols4)),
        "points": len(points),
        "converged": int(sum(s.success for s in sols)),
        "baseline_points_timed": len(sub),
        "max_rel_state_difference": float(np.max(err)),
        "target": "<= 10 s wall after compilation",
    }


def _hybrid_half(idx, kw):
    import jax.numpy as jnp

    from wingbeat.analysis.periodic import periodic_steady_state_batch
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.studies.control_sweep import system_at

    resolved = load_design(CASES["hybrid-actuator"].design_path)
    points = [(f, d2) for f in np.linspace(20, 40, 21) for d2 in np.linspace(-75e-6, 75e-6, 31)]
    models = [system_at(resolved.design, *points[i]) for i in idx]
    t0 = time.perf_counter()
    sols = periodic_steady_state_batch(models, jnp.zeros(2), **kw)
    return time.perf_counter() - t0, [s.success for s in sols]


def _hybrid_two_workers(n, kw):
    """The grid split in two halves over a 2-worker local Dask cluster (after warm-up)."""
    from distributed import Client, LocalCluster

    halves = [list(range(0, n, 2)), list(range(1, n, 2))]  # equal sizes ± 1
    n_odd = len(halves[1])
    halves[1] = halves[1] + halves[1][:1] * (len(halves[0]) - n_odd)  # same shape: 1 compile
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster:
        with Client(cluster) as client:
            workers = list(client.scheduler_info()["workers"])

            def run():
                futs = [client.submit(_hybrid_half, h, kw, workers=[w], pure=False)
                        for h, w in zip(halves, workers, strict=True)]  # fmt: skip
                return client.gather(futs)

            run()  # compile on both workers
            t0 = time.perf_counter()
            res = run()
            wall = time.perf_counter() - t0
    ok = sum(res[0][1]) + sum(res[1][1][:n_odd])
    return {"wall_s": wall, "worker_s": [r[0] for r in res], "converged": ok}


# ----------------------------------------------------------------------------------------
# drag-parity steady state
# ----------------------------------------------------------------------------------------
def _transient_to_steady(rhs, y0, period, rtol, max_periods=2000):
    """solve_ivp (RK45) period by period until the period-start state changes < rtol."""
    y = np.asarray(y0, dtype=float)
    for n in range(1, max_periods + 1):
        sol = solve_ivp(rhs, (0.0, period), y, method="RK45", rtol=rtol, atol=rtol * 1e-3)
        y_new = sol.y[:, -1]
        scale = np.maximum(np.abs(y_new), 1e-3 * np.max(np.abs(y_new)) + 1e-30)
        if n > 1 and np.max(np.abs(y_new - y) / scale) < rtol:
            return y_new, n
        y = y_new
    return y, max_periods


def bench_drag_parity_steady(quick: bool) -> dict:
    """One Uncut PARITy steady state at rtol 1e-8, from rest (the design's 40-period
    transient) and warm-started (a sweep point); ``--quick`` times 20 baseline periods
    and scales them to the 1599 a full run measured."""
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    from wingbeat.analysis.periodic import (
        arrays_as_leaves,
        periodic_steady_state,
        periodic_steady_state_batch,
    )
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design

    resolved = load_design(CASES["drag-parity"].design_path)
    rtol = 1e-8
    model = arrays_as_leaves(resolved.system)  # the file's wings (Uncut), PARITy
    y0 = jnp.zeros(8)
    kw = dict(transient_periods=resolved.design.solver.transient_periods, rtol=rtol,
              atol=rtol * 1e-3)  # fmt: skip
    t0 = time.perf_counter()
    periodic_steady_state(model, y0, **kw)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    sol = periodic_steady_state(model, y0, **kw)
    ours = time.perf_counter() - t0
    # batched: 4 copies of the model in one vmapped solve (per-point time)
    batch = [model] * 4
    periodic_steady_state_batch(batch, y0, n_samples=201, **kw)
    t0 = time.perf_counter()
    periodic_steady_state_batch(batch, y0, n_samples=201, **kw)
    per_point_batched = (time.perf_counter() - t0) / len(batch)
    # baseline: the same vector field (jitted, called from scipy with numpy arrays)
    f = jax.jit(lambda t, y: model.vector_field(t, y))
    f(0.0, y0).block_until_ready()

    def rhs(t, y):
        return np.asarray(f(t, y))

    # a sweep point: a 2 % heavier right wing, warm-started from the nominal orbit with a
    # 2-period transient (as `wingbeat sweep --warm-start --transient 2`)
    heavy = eqx.tree_at(
        lambda m: m.wings[1].inertia_W, model, model.wings[1].inertia_W * 1.02
    )  # fmt: skip
    warm = dict(kw, transient_periods=2, fallback_periods=kw["transient_periods"])
    periodic_steady_state(heavy, sol.state[0], **warm)  # compile
    t0 = time.perf_counter()
    sol_w = periodic_steady_state(heavy, sol.state[0], **warm)
    ours_warm = time.perf_counter() - t0
    t0 = time.perf_counter()
    if quick:  # 20 periods timed, scaled to the 1599 periods measured in a full run
        y_base = np.zeros(8)
        for _ in range(20):
            y_base = solve_ivp(rhs, (0.0, float(model.period)), y_base, rtol=rtol,
                               atol=rtol * 1e-3).y[:, -1]  # fmt: skip
        periods = 1599
        base = (time.perf_counter() - t0) / 20 * periods
    else:
        y_base, periods = _transient_to_steady(rhs, np.zeros(8), float(model.period), rtol)
        base = time.perf_counter() - t0
    ref = sol.state[0]
    return {
        "ours_s": ours,
        "baseline_s": base,
        "ratio": base / ours,
        "compile_s": first - ours,
        "ours_batched_per_point_s": per_point_batched,
        "ours_warm_start_s": ours_warm,
        "warm_start_iterations": sol_w.iterations,
        "warm_start_converged": sol_w.success,
        "baseline_periods": periods if not quick else "1599 (measured in a full run; scaled)",
        "max_rel_state_difference": (
            float(
                np.max(np.abs(y_base - ref) / np.maximum(np.abs(ref), 1e-3 * np.max(np.abs(ref))))
            )
            if not quick
            else None
        ),  # fmt: skip
        "baseline_rhs": "the model's jitted vector field called by scipy (not hand-written numpy)",
        "target": ">= 100x faster, <= 50 ms per steady state after compilation",
    }


# ----------------------------------------------------------------------------------------
# Monte Carlo on a local Dask cluster
# ----------------------------------------------------------------------------------------
MC_SAMPLE = "wings.right.inertia_zz=normal(48.6 mg*mm**2, 1.5 mg*mm**2)"


def _peak_rss_mb():
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: kB


def _mc_run(n: int, workers: int, chunk: int, transient: int, out_dir) -> dict:
    """One drag-parity Monte Carlo through run_sweep on a fresh local cluster."""
    import tomllib

    from distributed import Client, LocalCluster

    from wingbeat.cases import CASES
    from wingbeat.studies.sweep import SweepSpec, parse_sample, run_sweep

    design = tomllib.loads(CASES["drag-parity"].design_path.read_text())
    spec = SweepSpec(samples=(parse_sample(MC_SAMPLE),), n_samples=n, seed=1, chunk=chunk,
                     transient_periods=transient, warm_start=True)  # fmt: skip
    stamps = []
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True) as cluster:
        with Client(cluster) as client:
            t0 = time.perf_counter()
            ds = run_sweep(design, spec, out_dir / f"mc_{n}.nc", client=client,
                           progress=lambda done, total: stamps.append((time.perf_counter(), done)))  # fmt: skip
            wall = time.perf_counter() - t0
            worker_rss = list(client.run(_peak_rss_mb).values())
    # steady throughput: from the moment every worker has finished its first chunk
    # (compilation included before that) to the end
    first = [t for t, d in stamps if d >= min(workers * chunk, n)]
    t_first = first[0] if first else t0
    pts = n - min(workers * chunk, n)
    return {
        "samples": n, "wall_s": wall, "first_chunks_s": t_first - t0,
        "points_per_s": pts / (stamps[-1][0] - t_first) if pts else float("nan"),
        "converged": int(ds["success"].sum()), "worker_peak_rss_mb": worker_rss,
        "client_peak_rss_mb": _peak_rss_mb(),
    }  # fmt: skip


def bench_monte_carlo(quick: bool) -> dict:
    """10,000-sample drag-parity wing-asymmetry Monte Carlo on a 2-worker local cluster.

    ``wingbeat sweep drag-parity --sample MC_SAMPLE --samples N --warm-start --transient 2
    --workers 2``, run for two sample counts (1,000 and 10,000; ``--quick``: 64 and 256)
    to show throughput and that peak memory does not grow with N. Baseline: one sample's
    solve_ivp transient-to-steady integration (as in ``drag_parity_steady_state``; in
    ``--quick`` 20 periods timed and scaled to the periods it needs), times N / 2 workers.
    """
    import tempfile
    from pathlib import Path

    sizes = (64, 256) if quick else (1000, 10000)
    workers, chunk, transient = 2, 32, 2
    with tempfile.TemporaryDirectory() as tmp:
        runs = [_mc_run(n, workers, chunk, transient, Path(tmp)) for n in sizes]
    per_point_base, periods = _drag_parity_baseline_point(quick)
    n = sizes[-1]
    ours = runs[-1]["wall_s"]
    base = per_point_base * n / workers
    return {
        "ours_s": ours,
        "baseline_s": base,
        "ratio": base / ours,
        "compile_s": runs[-1]["first_chunks_s"],
        "runs": runs,
        "baseline_per_point_s": per_point_base,
        "baseline_periods": periods,
        "peak_rss_growth": max(runs[-1]["worker_peak_rss_mb"]) / max(runs[0]["worker_peak_rss_mb"]),
        "target": "throughput reported; peak memory flat from 1,000 to 10,000 samples",
    }


def _drag_parity_baseline_point(quick: bool):
    import jax
    import jax.numpy as jnp

    from wingbeat.analysis.periodic import arrays_as_leaves
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design

    resolved = load_design(CASES["drag-parity"].design_path)
    model = arrays_as_leaves(resolved.system)  # the file's wings (Uncut), PARITy
    f = jax.jit(lambda t, y: model.vector_field(t, y))
    f(0.0, jnp.zeros(8)).block_until_ready()

    def rhs(t, y):
        return np.asarray(f(t, y))

    rtol = resolved.design.solver.rtol
    t0 = time.perf_counter()
    if quick:
        y = np.zeros(8)
        for _ in range(20):
            y = solve_ivp(rhs, (0.0, float(model.period)), y, rtol=rtol, atol=rtol * 1e-3).y[:, -1]
        per_period = (time.perf_counter() - t0) / 20
        periods = 1599  # measured by drag_parity_steady_state at rtol 1e-8
        return per_period * periods, periods
    _, periods = _transient_to_steady(rhs, np.zeros(8), float(model.period), rtol)
    return time.perf_counter() - t0, periods


# ----------------------------------------------------------------------------------------
# cold and warm CLI run (JAX persistent compilation cache)
# ----------------------------------------------------------------------------------------
def _wall(args: list[str], env: dict | None = None) -> float:
    """Wall seconds of one fresh process running ``args`` (it must succeed)."""
    import subprocess

    t0 = time.perf_counter()
    subprocess.run(args, env=env, check=True, capture_output=True)
    return time.perf_counter() - t0


def bench_cli_cold_warm(quick: bool) -> dict:
    """Wall time of ``wingbeat run`` (apparatus, then drag-parity) with an empty, then a
    filled, JAX cache; each also with ``EQX_ON_ERROR=raise`` (equinox's default, which
    the console script replaces by ``nan`` so the solvers can be cached).

    Every run is a fresh process; ``WINGBEAT_CACHE_DIR`` points at a new folder per case
    and mode, so the first run compiles everything and the second reads what the cache
    holds back. ``--quick`` runs apparatus only. The headline (``ours_s`` / ``baseline_s``)
    is the last case's warm / cold run in the console script's own mode.
    """
    import os
    import tempfile
    from pathlib import Path

    exe = str(Path(sys.executable).with_name("wingbeat"))
    cases = ["apparatus"] if quick else ["apparatus", "drag-parity"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases:
            for mode in ("nan", "raise"):
                cache = Path(tmp) / f"cache-{case}-{mode}"
                env = dict(os.environ, WINGBEAT_CACHE_DIR=str(cache), EQX_ON_ERROR=mode)
                cold, warm = (
                    _wall(
                        [exe, "run", case, "-q", "--out", str(Path(tmp) / f"{case}-{mode}-{k}")],
                        env,
                    )  # fmt: skip
                    for k in range(2)
                )
                entries = list(cache.rglob("*-cache"))
                rows.append({"case": case, "EQX_ON_ERROR": mode, "cold_s": cold, "warm_s": warm,
                             "cache_entries": len(entries),
                             "cache_mb": sum(p.stat().st_size for p in entries) / 1e6})  # fmt: skip
    head = next(r for r in reversed(rows) if r["EQX_ON_ERROR"] == "nan")
    return {
        "ours_s": head["warm_s"],
        "baseline_s": head["cold_s"],
        "ratio": head["cold_s"] / head["warm_s"],
        "compile_s": head["cold_s"] - head["warm_s"],
        "case": head["case"],
        "runs": rows,
        "target": "apparatus <= 5 s warm, <= 20 s cold; drag-parity <= 20 s warm (issue 13)",
        "note": "baseline = the cold run (empty cache); ours = the warm run",
    }


def bench_fast_commands(quick: bool) -> dict:
    """Wall time of ``wingbeat --help``, ``cases`` and ``check`` of every bundled case
    (the best of 3 fresh processes each, after one untimed run that fills the cache).

    The baseline is what a plain script starts with: a fresh ``python -c "from
    scipy.integrate import solve_ivp"`` (best of 3). ``ours_s`` is the slowest command.
    """
    import os
    import tempfile
    from pathlib import Path

    exe = str(Path(sys.executable).with_name("wingbeat"))
    cases = ["apparatus", "drag-parity"] if quick else [
        "apparatus", "drag-parity", "hybrid-actuator", "mfi-thorax", "tec-free-play"]  # fmt: skip
    commands = [["--help"], ["cases"]] + [["check", c] for c in cases]
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, WINGBEAT_CACHE_DIR=str(Path(tmp) / "cache"))
        rows = {}
        for args in commands:
            _wall([exe, *args], env)
            rows[" ".join(args)] = min(_wall([exe, *args], env) for _ in range(3))
    baseline = min(_wall([sys.executable, "-c", "from scipy.integrate import solve_ivp"])
                   for _ in range(3))  # fmt: skip
    ours = max(rows.values())
    return {
        "ours_s": ours, "baseline_s": baseline, "ratio": baseline / ours, "compile_s": 0.0,
        "commands_s": rows, "target": "each <= 0.5 s (issue 13)",
        "note": "baseline = a fresh python importing scipy's solve_ivp",
    }  # fmt: skip


# ----------------------------------------------------------------------------------------
# compile time per model structure (issue 13)
# ----------------------------------------------------------------------------------------
_COMPILE_PROBE = r"""
import json, sys, time
import numpy as np
from jax import monitoring

PHASES = {"/jax/core/compile/jaxpr_trace_duration": "trace_s",
          "/jax/core/compile/jaxpr_to_mlir_module_duration": "lower_s",
          "/jax/core/compile/backend_compile_duration": "xla_compile_s"}
spent = dict.fromkeys(PHASES.values(), 0.0)

def listen(event, duration, **_):
    if event in PHASES:
        spent[PHASES[event]] += duration

monitoring.register_event_duration_secs_listener(listen)
import jax
import jax.numpy as jnp
from scipy.integrate import solve_ivp
from wingbeat.cases import CASES
from wingbeat.design.load import load_design

case = sys.argv[1]
resolved = load_design(CASES[case].design_path)
if case == "apparatus":
    from wingbeat.analysis.crank_orbit import crank_steady_state
    model = resolved.system
    steady = lambda: crank_steady_state(model)
    period = float(model.period_guess())
else:
    from wingbeat.analysis.periodic import arrays_as_leaves
    from wingbeat.studies.steady import solve
    model = arrays_as_leaves(resolved.system)
    steady = lambda: solve(model, resolved.design.solver)
    period = float(model.period_guess()) if model.autonomous else float(model.period)
before = dict(spent)
t0 = time.perf_counter(); sol = steady(); first = time.perf_counter() - t0
phases = {k: spent[k] - before[k] for k in spent}
t0 = time.perf_counter(); sol = steady(); second = time.perf_counter() - t0
f = jax.jit(lambda t, y: model.vector_field(t, y))
y0 = np.asarray(model.initial_state(), dtype=float)
f(0.0, jnp.asarray(y0)).block_until_ready()
t0 = time.perf_counter()
y = y0
for _ in range(3):
    y = solve_ivp(lambda t, y: np.asarray(f(t, y)), (0.0, period), y, rtol=1e-8,
                  atol=1e-11).y[:, -1]
base = (time.perf_counter() - t0) / 3
print(json.dumps({"first_call_s": first, "solve_s": second, **phases,
                  "baseline_period_s": base, "states": int(y0.size),
                  "converged": bool(getattr(sol, "success", True))}))
"""


def bench_compile_structures(quick: bool) -> dict:
    """Compilation per model structure: each bundled case's steady-state solve (the crank
    drive's :func:`~wingbeat.analysis.crank_orbit.crank_steady_state` for apparatus,
    :func:`wingbeat.studies.steady.solve` of the design's system otherwise), in a fresh
    process with no cache, as a library user meets it (equinox's default
    ``EQX_ON_ERROR``).

    ``compile_s`` is the first call minus the second; it is split into JAX's own
    tracing, lowering and XLA-compile durations (``jax.monitoring`` events, summed over
    the top-level programs). The baseline is one period of the same model's jitted
    vector field integrated by ``solve_ivp`` at rtol 1e-8 (the mean of the first three
    from its initial state):
    ``break_even_periods`` is how many of those periods one compilation costs.
    ``--quick`` measures apparatus and drag-parity only.
    """
    import os
    import subprocess

    cases = ["apparatus", "drag-parity"] if quick else [
        "apparatus", "drag-parity", "hybrid-actuator", "mfi-thorax", "tec-free-play"]  # fmt: skip
    env = dict(os.environ, WINGBEAT_CACHE_DIR="")  # the library never turns a cache on
    env.pop("EQX_ON_ERROR", None)
    rows = {}
    for case in cases:
        out = subprocess.run([sys.executable, "-c", _COMPILE_PROBE, case], env=env,
                             capture_output=True, text=True, check=True)  # fmt: skip
        r = json.loads(out.stdout.strip().splitlines()[-1])
        r["compile_s"] = r["first_call_s"] - r["solve_s"]
        r["break_even_periods"] = r["compile_s"] / r["baseline_period_s"]
        rows[case] = r
    worst = max(rows, key=lambda c: rows[c]["compile_s"])
    return {
        "ours_s": rows[worst]["solve_s"],
        "baseline_s": rows[worst]["baseline_period_s"],
        "ratio": rows[worst]["baseline_period_s"] / rows[worst]["solve_s"],
        "compile_s": rows[worst]["compile_s"],
        "case": worst,
        "structures": rows,
        "target": "compilation <= 10 s per model structure (issue 13)",
        "note": "baseline = one period of solve_ivp on the jitted vector field; ours = one "
        "steady-state solve after compilation",
    }


# ----------------------------------------------------------------------------------------
# calibrations (issue 17)
# ----------------------------------------------------------------------------------------
#: the derivative-free simplex's fits before issue 17 (docs/cases/*.md, the files' values):
#: relative errors of the two targets
SIMPLEX_FIT = {"drag-parity": (-0.0411, 0.0332), "hybrid-actuator": (0.0, 0.0)}
#: the search starts away from the files' (calibrated) values by these factors
START_FACTORS = {"drag-parity": (1.3, 0.85), "hybrid-actuator": (0.6, 1.25)}


def _baseline_evaluation_s(case: str, resolved) -> float:
    """Seconds one residual evaluation costs the baseline: every operating point's steady
    state by solve_ivp period by period from rest (drag-parity: 20 periods of the jitted
    vector field timed and scaled to the 1,599 a full run needs; hybrid: the hand-written
    numpy eq. (1) at 28, 30 and 32 Hz until the period-start state settles)."""
    import jax
    import jax.numpy as jnp

    from wingbeat.analysis.periodic import arrays_as_leaves

    if case == "hybrid-actuator":
        from wingbeat.cases.hybrid_actuator import PEAK_STENCIL

        t0 = time.perf_counter()
        for f in PEAK_STENCIL:
            _hybrid_baseline(resolved, f, 0.0, resolved.design.solver.rtol)
        return time.perf_counter() - t0
    model = arrays_as_leaves(resolved.system)
    f = jax.jit(lambda t, y: model.vector_field(t, y))
    f(0.0, jnp.zeros(8)).block_until_ready()
    y = np.zeros(8)
    t0 = time.perf_counter()
    for _ in range(20):
        y = solve_ivp(lambda t, y: np.asarray(f(t, y)), (0.0, float(model.period)), y,
                      rtol=1e-8, atol=1e-11).y[:, -1]  # fmt: skip
    return (time.perf_counter() - t0) / 20 * 1599


def bench_calibration(quick: bool) -> dict:
    """Both bundled least-squares calibrations (drag-parity, hybrid-actuator) by
    Levenberg–Marquardt on exact Jacobians, compile and solve timed apart, against a
    baseline of scipy ``least_squares`` (2-point finite-difference Jacobian) priced at the
    solve_ivp cost of each residual evaluation: the number of evaluations is counted by
    running scipy on wingbeat's own compiled residual in this run, each evaluation is
    priced with :func:`_baseline_evaluation_s` (the baseline is not run end to end: about
    10⁴ s for drag-parity). Both start from the files' calibrated values times
    :data:`START_FACTORS`. The fit is compared with the simplex's, which it replaced."""
    import jax
    from scipy.optimize import least_squares

    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.studies.calibration import calibrate_multi, calibration_residual

    out = {}
    for case in ("drag-parity", "hybrid-actuator"):
        mod = CASES[case].load_module()
        resolved = load_design(CASES[case].design_path)
        start = mod.calibration_problem(resolved)["params0"]
        params0 = [p * f for p, f in zip(start, START_FACTORS[case], strict=True)]
        problem = mod.calibration_problem(resolved, params0)
        res = calibrate_multi(**problem)
        kw = {k: v for k, v in problem.items() if k not in ("tolerance", "max_iterations")}
        residual = jax.jit(calibration_residual(**kw))
        count = [0]

        def fun(u, residual=residual, count=count):
            count[0] += 1
            return np.asarray(residual(u))

        fun(np.zeros(len(problem["params0"])))  # compile (not counted below)
        count[0] = 0
        t0 = time.perf_counter()
        ref = least_squares(fun, np.zeros(len(problem["params0"])), method="trf",
                            x_scale=1.0, xtol=1e-8, ftol=1e-10)  # fmt: skip
        scipy_on_ours = time.perf_counter() - t0
        per_eval = _baseline_evaluation_s(case, resolved)
        simplex = float(np.sum(np.square(SIMPLEX_FIT[case])))
        out[case] = {
            "start_si": params0,
            "file_si": list(start),
            "ours_s": res.solve_seconds,
            "compile_s": res.compile_seconds,
            "iterations": res.iterations,
            "params_si": res.params.tolist(),
            "relative_errors": res.relative_errors.tolist(),
            "objective": res.objective,
            "simplex_objective": simplex,
            "message": res.message,
            "scipy_fd_evaluations": count[0],
            "scipy_fd_objective": float(2 * ref.cost),
            "scipy_fd_on_compiled_residual_s": scipy_on_ours,
            "baseline_evaluation_s": per_eval,
            "baseline_s": count[0] * per_eval,
            "ratio": count[0] * per_eval / res.solve_seconds,
            "target": "<= 60 s after compilation; fit as good as the simplex's or better",
        }
        print(f"calibration {case}: {json.dumps(out[case])}", file=sys.stderr, flush=True)
    total = {k: sum(v[k] for v in out.values()) for k in ("ours_s", "baseline_s", "compile_s")}
    return {**out, **total, "ratio": total["baseline_s"] / total["ours_s"]}


SENSITIVITY_KEYS = ("drive.frequency", "actuator.stiffness", "transmission.L1")


def bench_sensitivity(quick: bool) -> dict:
    """Exact sensitivities of hybrid-actuator's 12 cycle metrics to
    :data:`SENSITIVITY_KEYS` (``design_sensitivities``, the second call of the process:
    the first compiles) against the baseline's central differences: each key at
    p₀ (1 ± 1e-4) written into the design, validated, and the perturbed design's steady
    state found by solve_ivp period by period from rest (the hand-written numpy eq. (1),
    :func:`_hybrid_baseline`; the metrics' evaluation from its state is not timed). Also
    the cost in wingbeat's own steady-state solves (``studies.steady.solve``, compiled,
    second call). ``--quick`` times one of the baseline's 2 n_p solves and scales."""
    import tomllib

    from wingbeat.analysis.periodic import arrays_as_leaves
    from wingbeat.cases import CASES
    from wingbeat.design.load import validate
    from wingbeat.design.values import apply_values
    from wingbeat.studies.sensitivity import design_sensitivities, prepare_sensitivities
    from wingbeat.studies.steady import solve

    path = CASES["hybrid-actuator"].design_path
    data = tomllib.loads(path.read_text())
    keys = list(SENSITIVITY_KEYS)
    t0 = time.perf_counter()
    first = design_sensitivities(data, keys)
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = design_sensitivities(data, keys)
    ours = time.perf_counter() - t0
    resolved = validate(data, str(path))
    system = arrays_as_leaves(resolved.system)
    solve(system, resolved.design.solver)
    t0 = time.perf_counter()
    sol = solve(system, resolved.design.solver)
    solve_s = time.perf_counter() - t0
    prob = prepare_sensitivities(data, keys)
    points = [(k, v * (1 + s * 1e-4), u) for k, v, u in zip(keys, prob.key_values,
              prob.key_units, strict=True) for s in (1.0, -1.0)]  # fmt: skip
    timed = points[:1] if quick else points
    t0 = time.perf_counter()
    for key, value, unit in timed:
        r = validate(apply_values(data, [key], [value], [unit]), str(path))
        _hybrid_baseline(r, r.design.drive.frequency, 0.0, r.design.solver.rtol)
    baseline = (time.perf_counter() - t0) * len(points) / len(timed)
    return {
        "keys": keys, "metrics": len(res.metrics), "message": res.message,
        "same_as_first_call": bool(np.array_equal(first.jacobian, res.jacobian, equal_nan=True)),
        "ours_s": ours, "compile_s": compile_s, "steady_state_solve_s": solve_s,
        "steady_state_converged": bool(sol.success),
        "in_steady_state_solves": ours / solve_s, "baseline_solves": len(points),
        "baseline_s": baseline, "ratio": baseline / ours,
        "target": "at most a few steady-state solves' time (issue 17)",
    }  # fmt: skip


BENCHMARKS = {
    "hybrid_sweep": bench_hybrid_sweep,
    "drag_parity_steady_state": bench_drag_parity_steady,
    "monte_carlo": bench_monte_carlo,
    "cli_cold_warm": bench_cli_cold_warm,
    "fast_commands": bench_fast_commands,
    "compile_structures": bench_compile_structures,
    "calibration": bench_calibration,
    "sensitivity": bench_sensitivity,
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="time the baselines on a subset")
    ap.add_argument("--json", action="store_true", help="print results as JSON")
    ap.add_argument("--only", choices=sorted(BENCHMARKS), action="append", help="run only these")
    args = ap.parse_args(argv)
    names = args.only or list(BENCHMARKS)
    results = {name: BENCHMARKS[name](args.quick) for name in names}
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        print(
            f"machine: {platform.machine()} {platform.processor()} python {sys.version.split()[0]}"
        )
        for name, r in results.items():
            print(f"{name}: ours {r['ours_s']:.2f} s, baseline {r['baseline_s']:.2f} s, "
                  f"ratio {r['ratio']:.1f}x, compile {r['compile_s']:.1f} s")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
