"""The periodic steady state of a system with a design's ``[solver]`` settings: forced
(the drive's period) or autonomous (period solved for, the crank advancing 2π).

A forced system whose structure the CasADi engine builds (:func:`engine_equations`) is
solved there (CVODES, :func:`wingbeat.engine.periodic_steady_state`; docs/models.md
section 40); the others still by the JAX solvers of :mod:`wingbeat.analysis.periodic`
while the port (issue 37) lasts."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from wingbeat.analysis.periodic import (
    PeriodicSolution,
    periodic_orbit,
    periodic_steady_state,
    periodic_steady_state_batch,
)

__all__ = ["engine_equations", "engine_solve", "solve", "steady_states"]


def engine_equations(system):
    """``(equations, parameters)`` of ``system``'s structure on the CasADi engine, or None
    if it is not ported yet (then the JAX solvers take it)."""
    from wingbeat.dynamics.flapping import FlappingSystem

    if type(system) is not FlappingSystem:
        return None
    from wingbeat.dynamics.flapping_equations import (
        NotPorted,
        flapping_equations,
        flapping_parameters,
    )

    try:
        return flapping_equations(system), flapping_parameters(system)
    except NotPorted:
        return None


def engine_solve(system, solver, eq, p) -> PeriodicSolution:
    """The periodic steady state of a forced ``system`` on the engine (``eq``, ``p`` from
    :func:`engine_equations`) at ``solver``'s tolerances, transient from the system's
    initial state [SI]."""
    from wingbeat.engine import IntegratorSettings, periodic_steady_state

    settings = IntegratorSettings(rtol=solver.rtol, atol=solver.absolute_tolerance)
    o = periodic_steady_state(eq, float(system.period), p,
                              y_guess=np.asarray(system.initial_state(), dtype=float),
                              transient_periods=max(int(solver.transient_periods), 1),
                              n_samples=solver.samples_per_period, settings=settings)  # fmt: skip
    return _solution(o)


def _solution(o) -> PeriodicSolution:
    """The engine's ``Orbit`` as the studies' ``PeriodicSolution``."""
    return PeriodicSolution(period=o.period, time=o.time, state=o.state,
                            floquet_multipliers=o.floquet_multipliers, residual=o.residual,
                            success=o.success, message=o.message, iterations=o.iterations)  # fmt: skip


def solve(system, solver, engine: bool = True) -> PeriodicSolution:
    """The periodic steady state of a vehicle system with the design's ``[solver]`` settings.

    ``engine=False`` keeps a ported system on the JAX solvers: the sensitivity check
    differences JAX's solve of its metrics (the engine's orbit error at tight tolerances
    is not smooth enough in the parameters on mfi-thorax, docs/models.md section 40)."""
    kw = dict(transient_periods=solver.transient_periods, n_samples=solver.samples_per_period,
              rtol=solver.rtol, atol=solver.absolute_tolerance)  # fmt: skip
    if system.autonomous:
        guess = float(system.period_guess())
        if not (np.isfinite(guess) and guess > 0):  # a stalled or reversed motor
            n = len(system.state_names)
            return PeriodicSolution(
                period=float("nan"), time=np.full(1, np.nan), state=np.full((1, n), np.nan),
                floquet_multipliers=np.full(n, np.nan), residual=float("nan"), success=False,
                message="no forward-turning cycle: the actuator's no-load speed at this "
                "supply is not positive", autonomous=True,
            )  # fmt: skip
        return periodic_orbit(system, system.initial_state(), guess,
                              shift=jnp.asarray(system.shift), **kw)  # fmt: skip
    built = engine_equations(system) if engine else None
    if built is not None:
        return engine_solve(system, solver, *built)
    return periodic_steady_state(system, system.initial_state(), **kw)


def steady_states(models, y_guess, transient_periods=20, n_samples=201, rtol=1e-9,
                  atol=1e-12, max_steps=50_000, newton_steps=20, fallback_periods=None,
                  progress=None) -> list[PeriodicSolution]:  # fmt: skip
    """Periodic steady states of forced models of one structure, one per model, in order.

    On the CasADi engine where the structure is ported (one set of equations; each
    model's numbers are its parameters), else
    :func:`~wingbeat.analysis.periodic.periodic_steady_state_batch` (one compiled,
    ``vmap``-batched solve). The arguments are that function's: ``y_guess`` (m,) or
    (len(models), m) starts [SI]; at least one transient period; a model whose Newton
    fails continues its transient ``fallback_periods`` more periods (default
    ``transient_periods``; 0: none) and tries again. ``progress`` (callable(str)) hears
    how far the engine's solves are. Failures are results (``success``, ``message``).
    """
    models = list(models)
    built = engine_equations(models[0]) if models else None
    if built is None:
        return periodic_steady_state_batch(
            models, y_guess, transient_periods=transient_periods, n_samples=n_samples,
            rtol=rtol, atol=atol, max_steps=max_steps, newton_steps=newton_steps,
            fallback_periods=fallback_periods,
        )  # fmt: skip
    import time

    from wingbeat.engine import IntegratorSettings
    from wingbeat.engine import periodic_steady_state as engine_steady

    say = progress or (lambda _msg: None)
    eq = built[0]
    n_tr = max(int(transient_periods), 1)
    n_fb = n_tr if fallback_periods is None else int(fallback_periods)
    starts = np.broadcast_to(np.asarray(y_guess, dtype=float),
                             (len(models), eq.n_states))  # fmt: skip
    settings = IntegratorSettings(rtol=rtol, atol=atol, max_steps=int(max_steps))
    out, last = [], time.perf_counter()
    for k, model in enumerate(models):
        _, p = engine_equations(model)
        for periods in (n_tr, n_tr + n_fb) if n_fb > 0 else (n_tr,):
            o = engine_steady(eq, float(model.period), p, y_guess=starts[k],
                              transient_periods=periods, n_samples=n_samples,
                              settings=settings, newton_steps=newton_steps)  # fmt: skip
            if o.success:
                break
        out.append(_solution(o))
        if time.perf_counter() - last > 1.0:
            say(f"steady state {k + 1} of {len(models)}")
            last = time.perf_counter()
    return out
