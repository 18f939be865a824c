"""The CasADi + SUNDIALS engine against the JAX/diffrax path on drag-parity (Uncut PARITy).

    python benchmarks/engine_drag_parity.py [--rounds N] [--skip-jax] [--skip-jit] [--json PATH]

One model, the drag-parity case's system (``build_system`` of its design: 8 states, the
Uncut linkage with its holonomic constraint), and the design's steady-state settings
(40-period transient from rest, 201 samples, rtol 1e-9, atol 1e-12). Measured:

1. **Build** (fresh processes, median of ``--rounds``): ``import casadi`` (numpy already
   imported), :func:`~wingbeat.dynamics.flapping_equations.flapping_equations` alone
   (the SX expressions), the ``rhs`` Function's creation, and the first steady state in
   that process (CVODES integrators created, then the solve).
2. **Right-hand side** (in process, median of 5 repeats): the CasADi ``rhs`` Function
   with numpy inputs and through ``rhs.call`` with DM inputs, and JAX's jitted
   ``s.vector_field`` (JAX arrays in, ``block_until_ready``; and numpy in and out), in µs
   per call; and, for both, the cost per evaluation without Python in between (a serial
   ``Function.map`` of 1000 points; ``jax.lax.map`` of the same 1000).
3. **CasADi steady state** (:func:`wingbeat.engine.periodic_steady_state`): from rest and
   warm-started (transient 0 from the orbit's first state), on CasADi's virtual machine
   (in process, after a first call that creates the integrators; median of 5). With
   ``jit=True`` (C through CasADi's ``shell`` compiler) in one fresh process: the build,
   the rhs's compilation and the first solve (which compiles the integrators) reported
   separately from the solves after them; an error is reported and the run goes on.
4. **JAX path** (``wingbeat.studies.steady.solve``, Tsit5; fresh processes without a
   persistent compilation cache, equinox's default ``EQX_ON_ERROR``; median of
   ``--rounds``): the first call (trace + compile + solve) and the second. ``--skip-jax``
   leaves this out (and the JAX orbit's accuracy).
5. **Baseline**: scipy ``solve_ivp(method="DOP853", rtol=1e-9, atol=1e-12)`` on the CasADi
   rhs as a Python callable (numpy in and out): one period from the orbit's first state
   (median of 3) and the 40 periods of the transient from rest (once). Every
   steady-state time is also given in these baseline periods.
6. **Accuracy**: each orbit against CasADi references at rtol 1e-11/atol 1e-14 and
   1e-12/1e-15 (from rest, the same transient): the largest over components of
   ``max_samples |Δ| / max_samples |reference|``.

Prints a markdown table (progress on stderr) and then the JSON of every figure, or
writes the JSON to ``--json PATH``. The default run takes about 6-9 minutes on the
2-core machine, most of it the JAX compilations and the jit's C compilations.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import traceback

RTOL, ATOL = 1e-9, 1e-12
REFERENCES = ((1e-11, 1e-14), (1e-12, 1e-15))
TRANSIENT = 40
SAMPLES = 201
REPEATS = 5  # in-process repeats of each timing
BATCH = 1000  # points per batched rhs evaluation


def _log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def _stats(times) -> dict:
    times = [float(t) for t in times]
    return {"median": statistics.median(times), "min": min(times), "n": len(times)}


def _timed(fn, repeats: int = REPEATS):
    """``fn()``'s last result and the wall times of ``repeats`` calls."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, times


def _per_call_us(call, n: int, repeats: int = REPEATS) -> dict:
    """µs per call of ``call()``: ``repeats`` loops of ``n`` calls."""
    call()
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            call()
        per.append((time.perf_counter() - t0) / n * 1e6)
    return _stats(per)


def _system():
    from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX, as wingbeat runs it)
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.design.vehicle import build_system

    d = load_design(CASES["drag-parity"].design_path)
    return d, build_system(d.design)


def _steady(eq, s, p, y_guess=None, transient=TRANSIENT, rtol=RTOL, atol=ATOL):
    from wingbeat.engine import IntegratorSettings, periodic_steady_state

    return periodic_steady_state(eq, float(s.period), p, y_guess=y_guess,
                                 transient_periods=transient, n_samples=SAMPLES,
                                 settings=IntegratorSettings(rtol=rtol, atol=atol))  # fmt: skip


def _orbit_summary(o) -> dict:
    import numpy as np

    return {"success": bool(o.success), "message": str(o.message),
            "iterations": int(o.iterations),
            "max_floquet_modulus": float(np.max(np.abs(o.floquet_multipliers)))}  # fmt: skip


def _rhs_timings(eq, t, y, p) -> dict:
    """µs per call of the CasADi rhs with numpy inputs and with DM inputs (``call``)."""
    import casadi as ca

    f = eq.rhs
    args = [ca.DM(t), ca.DM(y), ca.DM(p)]
    return {"numpy_us": _per_call_us(lambda: f(t, y, p), 2000),
            "dm_call_us": _per_call_us(lambda: f.call(args), 5000)}  # fmt: skip


# ----------------------------------------------------------------------------------------
# fresh-process workers
# ----------------------------------------------------------------------------------------
def _worker_build() -> dict:
    """Imports, the equations' build and the first steady state in a fresh process."""
    t0 = time.perf_counter()
    import numpy as np

    numpy_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    import casadi  # noqa: F401

    casadi_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    from wingbeat.dynamics import flapping_equations as fe
    from wingbeat.engine import IntegratorSettings  # noqa: F401

    wingbeat_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    _, s = _system()
    system_s = time.perf_counter() - t0
    p = fe.flapping_parameters(s)
    fe._CACHE.clear()
    t0 = time.perf_counter()
    eq = fe.flapping_equations(s, jit=False)
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    eq.rhs  # noqa: B018  (creates the Function)
    rhs_s = time.perf_counter() - t0
    y0 = np.asarray(s.initial_state(), dtype=float)
    t0 = time.perf_counter()
    o = _steady(eq, s, p, y0)
    first_s = time.perf_counter() - t0
    return {"numpy_import_s": numpy_s, "casadi_import_s": casadi_s,
            "wingbeat_import_s": wingbeat_s, "system_s": system_s, "build_s": build_s,
            "build_seconds_attr": eq.build_seconds, "rhs_function_s": rhs_s,
            "first_steady_s": first_s, "first_steady": _orbit_summary(o),
            "n_states": eq.n_states, "n_parameters": eq.n_parameters}  # fmt: skip


def _worker_jit() -> dict:
    """CasADi with ``jit=True`` in a fresh process; stops at the first error, with its text."""
    import numpy as np

    from wingbeat.dynamics.flapping_equations import flapping_equations, flapping_parameters

    _, s = _system()
    p = flapping_parameters(s)
    y0 = np.asarray(s.initial_state(), dtype=float)
    r: dict = {"stage": "build"}
    try:
        t0 = time.perf_counter()
        eq = flapping_equations(s, jit=True)
        r["build_s"] = time.perf_counter() - t0
        r["stage"] = "rhs compile"
        t0 = time.perf_counter()
        eq.rhs  # noqa: B018  (compiles the Function to C)
        r["rhs_compile_s"] = time.perf_counter() - t0
        r["jit_active"] = bool(eq._function_options())
        r["stage"] = "first steady state"
        t0 = time.perf_counter()
        o = _steady(eq, s, p, y0)
        r["first_steady_s"] = time.perf_counter() - t0
        r["first_steady"] = _orbit_summary(o)
        if not o.success:
            r["error"] = f"first steady state: {o.message}"
            return r
        r["stage"] = "steady states"
        o, times = _timed(lambda: _steady(eq, s, p, y0))
        r["steady_s"], r["steady"] = _stats(times), _orbit_summary(o)
        w, times = _timed(lambda: _steady(eq, s, p, o.state[0], transient=0))
        r["warm_s"], r["warm"] = _stats(times), _orbit_summary(w)
        r["state"] = o.state.tolist()
        r["stage"] = "rhs timing"
        r["rhs"] = _rhs_timings(eq, float(o.time[50]), o.state[50], p)
        r["stage"] = "done"
    except Exception as exc:  # noqa: BLE001  (reported, the benchmark goes on)
        r["error"] = f"{type(exc).__name__}: {exc}"[-4000:]
        r["traceback"] = traceback.format_exc()[-4000:]
    return r


def _worker_jax() -> dict:
    """The JAX path's first call (trace + compile + solve) and second call, fresh process."""
    import numpy as np

    from wingbeat.studies.steady import solve

    d, s = _system()
    t0 = time.perf_counter()
    sol = solve(s, d.design.solver)
    state = np.asarray(sol.state)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    sol = solve(s, d.design.solver)
    state = np.asarray(sol.state)
    second = time.perf_counter() - t0
    return {"first_call_s": first, "second_call_s": second, "compile_s": first - second,
            "success": bool(sol.success), "message": str(sol.message),
            "iterations": int(sol.iterations),
            "max_floquet_modulus": float(np.max(np.abs(sol.floquet_multipliers))),
            "state": state.tolist()}  # fmt: skip


WORKERS = {"build": _worker_build, "jit": _worker_jit, "jax": _worker_jax}


def _fresh(kind: str, timeout: float) -> dict:
    """One worker in a new Python process (no JAX persistent cache), its JSON result."""
    env = dict(os.environ, WINGBEAT_CACHE_DIR="")
    for var in ("JAX_COMPILATION_CACHE_DIR", "EQX_ON_ERROR"):
        env.pop(var, None)
    with tempfile.TemporaryDirectory(prefix="engine-bench-") as tmp:
        out = os.path.join(tmp, "result.json")
        cmd = [sys.executable, os.path.abspath(__file__), "--worker", kind, "--out", out]
        t0 = time.perf_counter()
        try:  # cwd: the jit's C files, if any are left, go to the temporary folder
            proc = subprocess.run(cmd, env=env, cwd=tmp, capture_output=True, text=True,
                                  timeout=timeout)  # fmt: skip
        except subprocess.TimeoutExpired:
            return {"error": f"timed out after {timeout:.0f} s"}
        wall = time.perf_counter() - t0
        if proc.returncode != 0 or not os.path.exists(out):
            return {"error": f"exit {proc.returncode}: {proc.stderr[-3000:]}"}
        with open(out) as fh:
            r = json.load(fh)
    r["process_wall_s"] = wall
    return r


def _median_of(rounds: list[dict], key: str):
    vals = [r[key] for r in rounds if key in r]
    return _stats(vals) if vals else None


# ----------------------------------------------------------------------------------------
# the run
# ----------------------------------------------------------------------------------------
def _rel_error(a, ref) -> float:
    """max over components of max_samples |a − ref| / max_samples |ref|."""
    import numpy as np

    a, ref = np.asarray(a, dtype=float), np.asarray(ref, dtype=float)
    return float(np.max(np.max(np.abs(a - ref), axis=0) / np.max(np.abs(ref), axis=0)))


def _in_process(res: dict) -> dict:
    """VM steady states, rhs timings, the solve_ivp baseline and the references."""
    import jax
    import jax.numpy as jnp
    import numpy as np
    from scipy.integrate import solve_ivp

    from wingbeat.dynamics.flapping_equations import flapping_equations, flapping_parameters

    _, s = _system()
    p = flapping_parameters(s)
    y0 = np.asarray(s.initial_state(), dtype=float)
    period = float(s.period)
    eq = flapping_equations(s, jit=False)

    _log("CasADi VM steady states")
    t0 = time.perf_counter()
    _steady(eq, s, p, y0)
    first = time.perf_counter() - t0
    orbit, times = _timed(lambda: _steady(eq, s, p, y0))
    vm = {"first_call_s": first, "steady_s": _stats(times), "steady": _orbit_summary(orbit),
          "stage_timings_s": {k: float(v) for k, v in orbit.timings.items()}}  # fmt: skip
    warm, times = _timed(lambda: _steady(eq, s, p, orbit.state[0], transient=0))
    vm["warm_s"], vm["warm"] = _stats(times), _orbit_summary(warm)
    vm["warm_stage_timings_s"] = {k: float(v) for k, v in warm.timings.items()}
    res["casadi_vm"] = vm

    _log("right-hand side timings")
    i = 50  # a sample a quarter period in: a generic state
    t, y = float(orbit.time[i]), orbit.state[i]
    rhs = _rhs_timings(eq, t, y, p)
    ts = np.resize(orbit.time[:-1], BATCH)
    ys = np.resize(orbit.state[:-1], (BATCH, y.size))
    fmap = eq.rhs.map(BATCH, "serial")
    mapped = lambda: fmap(ts[None, :], ys.T, p)  # noqa: E731
    rhs["map_per_eval_us"] = {k: v / BATCH if k != "n" else v
                              for k, v in _per_call_us(mapped, 5).items()}  # fmt: skip
    f = jax.jit(lambda t, y: s.vector_field(t, y))
    yj = jnp.asarray(y)
    jax_rhs = {"jax_array_us": _per_call_us(lambda: f(t, yj).block_until_ready(), 2000),
               "numpy_us": _per_call_us(lambda: np.asarray(f(t, y)), 2000)}  # fmt: skip
    g = jax.jit(lambda ts, ys: jax.lax.map(lambda a: s.vector_field(a[0], a[1]), (ts, ys)))
    tsj, ysj = jnp.asarray(ts), jnp.asarray(ys)
    ok = np.allclose(np.asarray(g(tsj, ysj)), np.asarray(fmap(ts[None, :], ys.T, p)).T,
                     rtol=1e-9, atol=1e-9)  # fmt: skip
    laxmap = _per_call_us(lambda: g(tsj, ysj).block_until_ready(), 5)
    jax_rhs["lax_map_per_eval_us"] = {k: v / BATCH if k != "n" else v for k, v in laxmap.items()}
    jax_rhs["agrees_with_casadi"] = bool(ok)
    res["rhs"] = {"casadi_vm": rhs, "jax": jax_rhs, "point": {"t": t, "sample": i}}

    _log("solve_ivp baseline")

    def fun(tt, yy):
        return np.asarray(eq.rhs(tt, yy, p)).ravel()

    ivp = dict(method="DOP853", rtol=RTOL, atol=ATOL)
    one, times = _timed(lambda: solve_ivp(fun, (0.0, period), orbit.state[0], **ivp), 3)
    base = {"one_period_s": _stats(times), "one_period_nfev": int(one.nfev),
            "one_period_closure": _rel_error(one.y[:, -1:].T, orbit.state[-1:])}  # fmt: skip
    t0 = time.perf_counter()
    tr = solve_ivp(fun, (0.0, TRANSIENT * period), y0, **ivp)
    base["transient_s"] = time.perf_counter() - t0
    base["transient_nfev"], base["transient_status"] = int(tr.nfev), int(tr.status)
    res["baseline"] = base

    _log("references")
    refs = {}
    for rtol, atol in REFERENCES:
        t0 = time.perf_counter()
        o = _steady(eq, s, p, y0, rtol=rtol, atol=atol)
        refs[f"{rtol:g}/{atol:g}"] = {"orbit": o, "s": time.perf_counter() - t0}
    res["references"] = {k: {"steady_s": v["s"], **_orbit_summary(v["orbit"])}
                         for k, v in refs.items()}  # fmt: skip
    return {"orbit": orbit.state, "refs": {k: v["orbit"].state for k, v in refs.items()}}


def _accuracy(states: dict, refs: dict) -> dict:
    """Each orbit against each reference (and the references against each other)."""
    out = {}
    for name, st in states.items():
        if st is not None:
            out[name] = {ref: _rel_error(st, r) for ref, r in refs.items()}
    (k1, r1), (k2, r2) = refs.items()
    out[f"reference {k1}"] = {k2: _rel_error(r1, r2)}
    return out


def run(rounds: int, skip_jax: bool, skip_jit: bool, jit_timeout: float) -> dict:
    import casadi
    import numpy as np

    res: dict = {
        "benchmark": "engine_drag_parity",
        "machine": {"platform": platform.platform(), "python": platform.python_version(),
                    "cpus": os.cpu_count(), "casadi": casadi.__version__},
        "settings": {"rtol": RTOL, "atol": ATOL, "transient_periods": TRANSIENT,
                     "n_samples": SAMPLES, "rounds": rounds, "repeats": REPEATS,
                     "references": [list(r) for r in REFERENCES]},
        "load_average_start": list(os.getloadavg()),
    }  # fmt: skip
    t_start = time.perf_counter()

    builds = []
    for k in range(rounds):
        _log(f"build, fresh process {k + 1}/{rounds}")
        builds.append(_fresh("build", 600))
    res["build_rounds"] = builds
    res["build"] = {key: _median_of(builds, key) for key in (
        "numpy_import_s", "casadi_import_s", "wingbeat_import_s", "build_s",
        "rhs_function_s", "first_steady_s")}  # fmt: skip

    orbits = _in_process(res)

    jit_state = None
    if not skip_jit:
        _log("CasADi jit=True, fresh process (C compilation: minutes)")
        res["casadi_jit"] = _fresh("jit", jit_timeout)
        jit_state = res["casadi_jit"].pop("state", None)

    jax_state = None
    if not skip_jax:
        jax_rounds = []
        for k in range(rounds):
            _log(f"JAX path, fresh process {k + 1}/{rounds} (compiles)")
            jax_rounds.append(_fresh("jax", 1800))
        states = [r.pop("state", None) for r in jax_rounds]
        jax_state = next((np.asarray(x) for x in states if x is not None), None)
        res["jax_rounds"] = jax_rounds
        res["jax"] = {key: _median_of(jax_rounds, key)
                      for key in ("first_call_s", "second_call_s", "compile_s")}  # fmt: skip

    res["accuracy"] = _accuracy(
        {"casadi_vm": orbits["orbit"], "casadi_jit": jit_state, "jax": jax_state}, orbits["refs"]
    )
    if jit_state is not None:
        res["accuracy"]["casadi_jit"]["casadi_vm"] = _rel_error(jit_state, orbits["orbit"])
    if jax_state is not None:
        res["accuracy"]["jax"]["casadi_vm"] = _rel_error(jax_state, orbits["orbit"])
    res["load_average_end"] = list(os.getloadavg())
    res["wall_s"] = time.perf_counter() - t_start
    return res


# ----------------------------------------------------------------------------------------
# the table
# ----------------------------------------------------------------------------------------
def _t(x) -> str:
    """A time [s] with 3 significant digits, in ms below 1 s."""
    if x is None:
        return "—"
    return f"{x:.3g} s" if x >= 0.9995 else f"{x * 1e3:.3g} ms"


def _us(x) -> str:
    return "—" if x is None else f"{x:.3g} µs"


def _med(d, *keys):
    for k in keys:
        if not isinstance(d, dict) or k not in d or d[k] is None:
            return None
        d = d[k]
    return d["median"] if isinstance(d, dict) and "median" in d else d


def table(res: dict) -> str:
    per = _med(res, "baseline", "one_period_s")
    n = res["settings"]["rounds"]

    def ratio(x):
        return "—" if x is None or not per else f"{x / per:.3g}"

    rows = []

    def row(what, value, r="", how=""):
        cells = (str(c).replace("|", "\\|") for c in (what, value, r, how))
        rows.append("| " + " | ".join(cells) + " |")

    b = res["build"]
    fresh = f"median of {n} fresh processes" if n > 1 else "one fresh process"
    row("import casadi (numpy already imported)", _t(_med(b, "casadi_import_s")), "", fresh)
    row("import wingbeat's engine + equations (JAX included)",
        _t(_med(b, "wingbeat_import_s")), "", fresh)  # fmt: skip
    row("`flapping_equations(s)` build (SX)", _t(_med(b, "build_s")), "", fresh)
    row("`eq.rhs` Function creation", _t(_med(b, "rhs_function_s")), "", fresh)
    first = _med(b, "first_steady_s")
    row("first steady state in the process (integrators created + solve)", _t(first),
        ratio(first), fresh)  # fmt: skip

    rc, rj = res["rhs"]["casadi_vm"], res["rhs"]["jax"]
    inproc = f"median of {REPEATS} loops"
    row("rhs, CasADi VM, `rhs(t, y, p)` numpy inputs", _us(_med(rc, "numpy_us")), "",
        inproc + " of 2000 calls")  # fmt: skip
    row("rhs, CasADi VM, `rhs.call([DM…])`", _us(_med(rc, "dm_call_us")), "",
        inproc + " of 5000 calls")  # fmt: skip
    row("rhs, CasADi VM, per evaluation in a serial `map` of 1000",
        _us(_med(rc, "map_per_eval_us")), "", "no Python per evaluation")  # fmt: skip
    jit = res.get("casadi_jit", {})
    if "rhs" in jit:
        row("rhs, CasADi jit, numpy inputs", _us(_med(jit, "rhs", "numpy_us")), "",
            inproc + " of 2000 calls")  # fmt: skip
        row("rhs, CasADi jit, `rhs.call([DM…])`", _us(_med(jit, "rhs", "dm_call_us")), "",
            inproc + " of 5000 calls")  # fmt: skip
    row("rhs, JAX jitted `s.vector_field`, JAX array + `block_until_ready`",
        _us(_med(rj, "jax_array_us")), "", inproc + " of 2000 calls")  # fmt: skip
    row("rhs, JAX jitted `s.vector_field`, numpy in and out", _us(_med(rj, "numpy_us")), "",
        inproc + " of 2000 calls")  # fmt: skip
    row("rhs, JAX, per evaluation in a jitted `lax.map` of 1000",
        _us(_med(rj, "lax_map_per_eval_us")), "", "no Python per evaluation")  # fmt: skip

    vm = res["casadi_vm"]
    reps = f"median of {REPEATS} in process"
    for what, x, how in (
        ("CasADi VM steady state, first call (integrators created)", vm["first_call_s"],
         "once, in process"),
        (f"CasADi VM steady state from rest ({TRANSIENT} periods)", _med(vm, "steady_s"),
         reps + f"; {vm['steady']['iterations']} Newton steps"),
        ("CasADi VM steady state warm-started (transient 0)", _med(vm, "warm_s"),
         reps + f"; {vm['warm']['iterations']} Newton steps"),
    ):  # fmt: skip
        row(what, _t(x), ratio(x), how)

    if "error" in jit:
        row("CasADi jit=True", "**failed**", "",
            f"at {jit.get('stage')}: {' '.join(jit['error'].split())[-300:]}")  # fmt: skip
    one = "one fresh process"
    for what, key, how in (
        ("CasADi jit: `flapping_equations(s, jit=True)` build", "build_s", one),
        ("CasADi jit: rhs C compilation", "rhs_compile_s", one),
        ("CasADi jit: first steady state (integrators compiled + solve)", "first_steady_s", one),
        ("CasADi jit: steady state from rest", "steady_s", f"{one}, median of {REPEATS}"),
        ("CasADi jit: steady state warm-started", "warm_s", f"{one}, median of {REPEATS}"),
    ):  # fmt: skip
        if key in jit:
            x = _med(jit, key)
            row(what, _t(x), ratio(x) if "steady" in key or "warm" in key else "", how)

    if "jax" in res:
        j = res["jax"]
        errs = [r["error"] for r in res["jax_rounds"] if "error" in r]
        how = fresh + (f"; {len(errs)} failed: {errs[0][-200:]}" if errs else "")
        for what, key in (("JAX `solve`, first call (trace + compile + solve)", "first_call_s"),
                          ("JAX `solve`, second call", "second_call_s"),
                          ("JAX compilation (first − second)", "compile_s")):  # fmt: skip
            x = _med(j, key)
            row(what, _t(x), ratio(x), how)

    base = res["baseline"]
    row("baseline: one period, solve_ivp DOP853 on the CasADi rhs", _t(per), "1",
        f"median of 3; {base['one_period_nfev']} rhs calls")  # fmt: skip
    x = base["transient_s"]
    row(f"baseline: {TRANSIENT} periods from rest", _t(x), ratio(x),
        f"once; {base['transient_nfev']} rhs calls")  # fmt: skip

    acc = res["accuracy"]
    ref_keys = [f"{a:g}/{b:g}" for a, b in REFERENCES]
    for name, label in (("casadi_vm", "CasADi VM"), ("casadi_jit", "CasADi jit"),
                        ("jax", "JAX (Tsit5)")):  # fmt: skip
        if name in acc:
            vals = ", ".join(f"{acc[name][k]:.3g} (ref {k})" for k in ref_keys)
            vm_diff = acc[name].get("casadi_vm")
            extra = "" if vm_diff is None else f"; vs CasADi VM {vm_diff:.3g}"
            row(f"accuracy: {label} orbit at rtol {RTOL:g}", vals, "",
                "max over components of max_t abs(Δ) / max_t abs(ref)" + extra)  # fmt: skip
    k1, k2 = ref_keys
    row(f"accuracy: reference {k1} vs {k2}", f"{acc[f'reference {k1}'][k2]:.3g}", "", "")
    mults = [f"CasADi VM {vm['steady']['max_floquet_modulus']:.6f}"]
    if res.get("jax_rounds") and "max_floquet_modulus" in res["jax_rounds"][0]:
        mults.append(f"JAX {res['jax_rounds'][0]['max_floquet_modulus']:.6f}")
    row("largest Floquet multiplier modulus", ", ".join(mults), "", "")

    head = ["| measurement | value | in baseline periods | how |", "|---|---|---|---|"]
    la0, la1 = res["load_average_start"], res["load_average_end"]
    foot = (f"\nMachine: {res['machine']['platform']}, {res['machine']['cpus']} CPUs, Python "
            f"{res['machine']['python']}, casadi {res['machine']['casadi']}. Load average "
            f"(1 min) {la0[0]:.2f} at the start, {la1[0]:.2f} at the end; whole run "
            f"{res['wall_s']:.0f} s.")  # fmt: skip
    return "\n".join(head + rows) + "\n" + foot


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="fresh processes per build/JAX timing")
    ap.add_argument("--skip-jax", action="store_true", help="leave out the JAX path")
    ap.add_argument("--skip-jit", action="store_true", help="leave out CasADi's jit=True")
    ap.add_argument("--json", metavar="PATH", help="write the JSON here (default: stdout)")
    ap.add_argument("--jit-timeout", type=float, default=900.0,
                    help="seconds allowed for the jit=True process")  # fmt: skip
    ap.add_argument("--worker", choices=sorted(WORKERS), help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        r = WORKERS[args.worker]()
        with open(args.out, "w") as fh:
            json.dump(r, fh)
        return 0
    if args.rounds < 1:
        ap.error("--rounds must be at least 1")
    res = run(args.rounds, args.skip_jax, args.skip_jit, args.jit_timeout)
    print(table(res))
    text = json.dumps(res, indent=1)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text + "\n")
    else:
        print("\n" + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
