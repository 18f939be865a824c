"""The periodic steady state of a system with a design's ``[solver]`` settings: forced
(the drive's period) or autonomous (period solved for, the crank advancing 2π).

A forced system whose structure the CasADi engine builds (:func:`engine_equations`) is
solved there (CVODES, :func:`wingbeat.engine.periodic_steady_state`; docs/models.md
section 40); the others still by the JAX solvers of :mod:`wingbeat.analysis.periodic`
while the port (issue 37) lasts."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from wingbeat.analysis.periodic import PeriodicSolution, periodic_orbit, periodic_steady_state

__all__ = ["engine_equations", "engine_solve", "engine_structure", "solve"]


def engine_structure(system):
    """``(equations, parameters)`` of ``system``'s structure on the CasADi engine, or None
    if it is not ported (whether or not the run path takes it, :func:`engine_equations`)."""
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


def engine_equations(system):
    """``(equations, parameters)`` of ``system`` on the CasADi engine for the run path, or
    None if its structure is not ported yet (then the JAX solvers take it)."""
    from wingbeat.dynamics.hybrid import HybridKinematics

    # kept on JAX for now although its equations are ported (tests/unit/test_engine_hybrid.py):
    # its first-order sensitivity checks (through JAX against central differences of the
    # JAX solve) want the run's orbit from the same solver; it moves when they do
    if type(getattr(system, "kinematics", None)) is HybridKinematics:
        return None
    return engine_structure(system)


def engine_solve(system, solver, eq, p) -> PeriodicSolution:
    """The periodic steady state of a forced ``system`` on the engine (``eq``, ``p`` from
    :func:`engine_structure`) at ``solver``'s tolerances, transient from the system's
    initial state [SI]."""
    from wingbeat.engine import IntegratorSettings, periodic_steady_state

    settings = IntegratorSettings(rtol=solver.rtol, atol=solver.absolute_tolerance)
    o = periodic_steady_state(eq, float(system.period), p,
                              y_guess=np.asarray(system.initial_state(), dtype=float),
                              transient_periods=max(int(solver.transient_periods), 1),
                              n_samples=solver.samples_per_period, settings=settings)  # fmt: skip
    return PeriodicSolution(period=o.period, time=o.time, state=o.state,
                            floquet_multipliers=o.floquet_multipliers, residual=o.residual,
                            success=o.success, message=o.message, iterations=o.iterations)  # fmt: skip


def solve(system, solver, engine: bool = True) -> PeriodicSolution:
    """The periodic steady state of a vehicle system with the design's ``[solver]`` settings.

    ``engine=False`` keeps a ported system on the JAX solvers: the sensitivity check
    differences the same solver its exact derivatives are taken through."""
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
