"""Calibrate model parameters so the periodic steady state shows target metrics.

:func:`calibrate` solves ``metrics(θ) = targets`` for positive parameters θ by
Newton's method (optimistix) on ``log θ``. Each residual evaluation computes the
periodic steady state (transient, then shooting) of ``build(θ)``; the Jacobian
comes from forward-mode autodiff through the shooting problem (implicit function
theorem) and the integrator — no finite differences. The transient is treated as
a fixed starting guess (its derivative is not needed: the orbit does not depend on
where the transient started).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from wingbeat.analysis.periodic import _transient, periodic_samples

__all__ = ["Calibration", "calibrate"]


@dataclass(frozen=True)
class Calibration:
    """Result of :func:`calibrate`: ``params`` (SI), achieved ``metrics``, ``success``, ``message``."""

    params: np.ndarray
    metrics: np.ndarray
    targets: np.ndarray
    success: bool
    message: str


def calibrate(
    build: Callable,
    params0,
    targets,
    metrics: Callable,
    y_guess,
    period: float,
    transient_periods: int = 20,
    n_samples: int = 101,
    rtol: float = 1e-8,
    atol: float = 1e-11,
    tolerance: float = 1e-4,
    max_iterations: int = 12,
    scale=None,
) -> Calibration:
    """Find parameters θ > 0 with ``metrics(build(θ), ts, ys) == targets``.

    Parameters
    ----------
    build : callable θ (array) -> model
        Must be traceable (e.g. ``eqx.tree_at`` on a base model).
    params0 : array
        Starting parameters [SI], > 0.
    targets : array
        Target metric values (same length as θ) [SI].
    metrics : callable (model, ts, ys) -> array
        Metrics of one sampled period.
    y_guess : array
        Initial state for the transient.
    period : float
        Forcing period [s].
    tolerance : float
        Newton tolerance on the relative metric error and on log θ.

    Returns
    -------
    Calibration
    """
    p0 = jnp.asarray(params0, dtype=float)
    tgt = jnp.asarray(targets, dtype=float)
    y_guess = jnp.asarray(y_guess, dtype=float)
    sc = jnp.ones_like(y_guess) if scale is None else jnp.asarray(scale, dtype=float)

    def residual(logp, _):
        model = build(jnp.exp(logp))
        # the transient only supplies a starting guess: no derivatives through it
        fixed = jax.tree_util.tree_map(
            lambda v: jax.lax.stop_gradient(v) if eqx.is_array(v) else v, model
        )
        y_start, _ = _transient(fixed, y_guess, period, transient_periods, rtol, atol, 50_000)
        ts, ys, _ = periodic_samples(model, y_start, period, sc, n_samples, rtol, atol)
        return metrics(model, ts, ys) / tgt - 1.0

    solve = eqx.filter_jit(
        lambda x: optx.root_find(
            residual,
            optx.Newton(rtol=tolerance, atol=tolerance),
            x,
            max_steps=max_iterations,
            throw=False,
        )
    )
    sol = solve(jnp.log(p0))
    err = residual(sol.value, None)
    ok = bool(sol.result == optx.RESULTS.successful) and bool(
        jnp.all(jnp.abs(err) < 10 * tolerance)
    )
    return Calibration(
        params=np.asarray(jnp.exp(sol.value)),
        metrics=np.asarray((err + 1.0) * tgt),
        targets=np.asarray(tgt),
        success=ok,
        message="" if ok else f"calibration did not converge (relative errors {np.asarray(err)})",
    )
