"""Calibrate model parameters so the periodic steady state shows target metrics.

:func:`calibrate` solves ``metrics(θ) = targets`` for positive parameters θ by
minimising ``Σ (metrics/targets − 1)²`` over ``log θ`` with optimistix's
Nelder–Mead simplex. Each evaluation computes the periodic steady state
(transient, then shooting with an autodiff Jacobian) of ``build(θ)``; the whole
search is one compiled program.

Why derivative-free: Newton with the Jacobian from autodiff through the shooting
solve (nested forward mode: parameters → implicit function theorem → flow-map
Jacobian) returned non-finite tangents on the drag-parity model (lineax reported a
NaN linear solve). Until that is tracked down, the simplex is robust for the two or
three parameters a case calibrates; :func:`~wingbeat.analysis.periodic.periodic_samples`
stays differentiable for gradient-based design.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from wingbeat.analysis.periodic import periodic_samples, transient_state
from wingbeat.analysis.results import CONVERGED, Status

__all__ = [
    "CalibratedKey",
    "Calibration",
    "calibrate",
    "calibrate_multi",
    "calibrated_design",
    "calibrated_values",
]


@dataclass(frozen=True)
class Calibration(Status):
    """Result of :func:`calibrate`: ``params`` (SI), achieved ``metrics``, ``success``, ``message``.

    ``success`` means every metric is within 10 × tolerance of its target. Otherwise
    ``params`` is the least-squares best fit and ``message`` says whether the search
    settled (targets not reachable together) or ran out of steps.
    """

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
    tolerance: float = 1e-3,
    max_iterations: int = 200,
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
        Target relative metric error: the simplex stops when its spread in log θ and in
        the objective is below tolerance²; success requires every relative error below
        10 × tolerance.
    max_iterations : int
        Simplex steps.

    Returns
    -------
    Calibration
    """
    return calibrate_multi(
        lambda p: (build(p),), params0, targets,
        lambda models, samples: metrics(models[0], *samples[0]),
        y_guess, (period,), transient_periods, n_samples, rtol, atol, tolerance,
        max_iterations, scale,
    )  # fmt: skip


def calibrate_multi(
    build: Callable,
    params0,
    targets,
    metrics: Callable,
    y_guess,
    periods,
    transient_periods: int = 20,
    n_samples: int = 101,
    rtol: float = 1e-8,
    atol: float = 1e-11,
    tolerance: float = 1e-3,
    max_iterations: int = 200,
    scale=None,
) -> Calibration:
    """:func:`calibrate` with several operating points per evaluation.

    ``build(θ)`` returns a tuple of models, one per entry of ``periods`` [s] (e.g. the
    same device at three drive frequencies); ``metrics(models, samples)`` gets the
    tuple of models and a tuple of ``(ts, ys)``, one sampled steady period each.
    Other parameters as in :func:`calibrate`.
    """
    p0 = jnp.asarray(params0, dtype=float)
    tgt = jnp.asarray(targets, dtype=float)
    y_guess = jnp.asarray(y_guess, dtype=float)
    sc = jnp.ones_like(y_guess) if scale is None else jnp.asarray(scale, dtype=float)
    periods = tuple(float(T) for T in periods)

    def residual(u):  # u = log(θ / θ0)
        models = build(p0 * jnp.exp(u))
        samples, good = [], True
        for model, period in zip(models, periods, strict=True):
            # the transient only supplies a starting guess: no derivatives through it
            fixed = jax.tree_util.tree_map(
                lambda v: jax.lax.stop_gradient(v) if eqx.is_array(v) else v, model
            )
            y_start, _ = transient_state(fixed, y_guess, period, transient_periods, rtol, atol)
            ts, ys, ok = periodic_samples(model, y_start, period, sc, n_samples, rtol, atol)
            samples.append((ts, ys))
            good = good & ok
        err = metrics(tuple(models), tuple(samples)) / tgt - 1.0
        return jnp.where(good & jnp.all(jnp.isfinite(err)), err, jnp.full_like(err, 1e3))

    def objective(logp, _):
        return jnp.sum(residual(logp) ** 2)

    solve = eqx.filter_jit(
        lambda x: optx.minimise(
            objective,
            optx.NelderMead(rtol=tolerance**2, atol=tolerance**2),
            x,
            max_steps=max_iterations,
            throw=False,
        )
    )
    sol = solve(jnp.zeros_like(p0))
    err = eqx.filter_jit(residual)(sol.value)
    ok = bool(jnp.all(jnp.abs(err) < 10 * tolerance))
    settled = bool(sol.result == optx.RESULTS.successful)
    rel = ", ".join(f"{100 * float(e):+.2f} %" for e in np.asarray(err))
    if ok:
        msg = CONVERGED
    elif settled:
        msg = (
            f"best fit misses the targets (relative errors {rel}): the targets are not "
            "reachable together with these parameters"
        )
    else:
        msg = f"search did not settle within {max_iterations} steps (relative errors {rel})"
    return Calibration(
        params=np.asarray(p0 * jnp.exp(sol.value)),
        metrics=np.asarray((err + 1.0) * tgt),
        targets=np.asarray(tgt),
        success=ok,
        message=msg,
    )


@dataclass(frozen=True)
class CalibratedKey:
    """A design-file key a calibration solves for: its dotted ``key``, the SI unit of the
    calibrated parameter, and the unit and decimals it is written with."""

    key: str
    si_unit: str
    unit: str
    decimals: int = 4


def calibrated_values(keys: tuple[CalibratedKey, ...], params) -> dict[str, str]:
    """The calibrated ``params`` (SI, in the order of ``keys``) as design-file literals,
    e.g. ``{"wings.rotation.hinge_stiffness": '"4.2290 uN*m/rad"'}``."""
    from wingbeat.units import convert

    out = {}
    for k, p in zip(keys, np.asarray(params, dtype=float), strict=True):
        v = convert(float(p), k.si_unit, k.unit, k.key)
        out[k.key] = f'"{v:.{k.decimals}f} {k.unit}"'
    return out


def calibrated_design(text: str, keys: tuple[CalibratedKey, ...], params, note: str = "") -> str:
    """A design file's text with the calibrated values written at their keys (comments,
    order and every other value kept), plus a comment line saying what was calibrated."""
    from wingbeat.design.toml_edit import set_values

    out = set_values(text, calibrated_values(keys, params))
    if note:
        out = f"# {note}\n" + out
    return out
