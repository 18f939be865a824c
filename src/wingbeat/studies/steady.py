"""The periodic steady state of a system with a design's ``[solver]`` settings: forced
(the drive's period) or autonomous (period solved for, the crank advancing 2π)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from wingbeat.analysis.periodic import PeriodicSolution, periodic_orbit, periodic_steady_state

__all__ = ["solve"]


def solve(system, solver) -> PeriodicSolution:
    """The periodic steady state of a vehicle system with the design's ``[solver]`` settings."""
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
    return periodic_steady_state(system, system.initial_state(), **kw)
