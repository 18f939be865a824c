"""Simulation and periodic steady states on CVODES (SUNDIALS), for any :class:`OdeEquations`.

- :func:`simulate` — integrate from a state over a time grid.
- :func:`periodic_steady_state` — a transient of whole forcing periods, then Newton on
  the one-period return map ``Φ_T(y₀) = y₀``, its Jacobian (the monodromy matrix) from
  the variational equations integrated beside the state; the Floquet multipliers are
  the monodromy's eigenvalues at the solution, and one more variational pass over the
  period gives the sampled orbit and the monodromy together. Newton reuses the first
  Jacobian while it converges fast (a chord step costs one plain period), and takes
  a new one when it does not.

Failures (CVODES stopping, Newton not converging, a non-finite state) are results with
``success = False`` and the reason, never exceptions; bad arguments raise ``ValueError``.
Solvers never modify their inputs; every result carries the inputs it was computed for.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from wingbeat.engine.ode import IntegratorSettings, OdeEquations
from wingbeat.engine.ode import run_integrator as _integrate

__all__ = ["Orbit", "Trajectory", "periodic_steady_state", "simulate"]

CONVERGED = "converged"
COMPLETED = "completed"


class _Status:
    @property
    def status(self) -> str:
        """``"success"`` or ``"failure"``."""
        return "success" if self.success else "failure"


@dataclass(frozen=True)
class Trajectory(_Status):
    """A simulation: ``time`` (n,) [s], ``state`` (n, m) [SI], ``success``, ``message``,
    and its inputs (``y0``, ``parameters``, ``settings``)."""

    time: np.ndarray
    state: np.ndarray
    success: bool
    message: str
    state_names: tuple[str, ...]
    y0: np.ndarray
    parameters: np.ndarray
    settings: IntegratorSettings

    def to_xarray(self):
        """The trajectory as an ``xarray.Dataset`` (``state`` over ``time`` and ``state_name``)."""
        import xarray as xr

        return xr.Dataset(
            {"state": (("time", "state_name"), self.state)},
            coords={"time": self.time, "state_name": list(self.state_names)},
            attrs={"status": self.status, "message": self.message,
                   "rtol": self.settings.rtol, "atol": self.settings.atol},
        )  # fmt: skip


@dataclass(frozen=True)
class Orbit(_Status):
    """A periodic steady state.

    Attributes
    ----------
    period : [s]; time : (n,) from 0 to ``period`` [s]; state : (n, m) [SI]
    floquet_multipliers : (m,) complex, sorted by modulus, largest first
    monodromy : (m, m) Jacobian of the one-period flow map at the solution
    residual : ``max |Φ_T(y₀) − y₀| / scale`` at the solution [-]
    success, message; iterations : Newton steps; jacobians : monodromies computed
    y_guess, parameters, settings, transient_periods : the inputs
    transient_run : periods of transient integrated (fewer than ``transient_periods``
        when the return map converged before: its last period closed within ``tol``)
    timings : seconds spent per stage (``transient``, ``newton``, ``samples``)
    """

    period: float
    time: np.ndarray
    state: np.ndarray
    floquet_multipliers: np.ndarray
    monodromy: np.ndarray
    residual: float
    success: bool
    message: str
    iterations: int
    jacobians: int
    state_names: tuple[str, ...]
    y_guess: np.ndarray
    parameters: np.ndarray
    settings: IntegratorSettings
    transient_periods: int
    timings: dict = field(default_factory=dict)
    autonomous: bool = False
    transient_run: int = 0

    @property
    def stable(self) -> bool:
        """True if every Floquet multiplier has modulus < 1."""
        m = np.asarray(self.floquet_multipliers)
        return bool(self.success and (m.size == 0 or np.max(np.abs(m)) < 1.0))

    @property
    def max_multiplier(self) -> float:
        """Largest Floquet multiplier modulus [-]."""
        m = np.asarray(self.floquet_multipliers)
        return float(np.max(np.abs(m))) if m.size else 0.0

    def to_xarray(self):
        """The orbit as an ``xarray.Dataset``: ``state`` over ``time`` and ``state_name``,
        ``floquet_multiplier`` (real and imaginary parts), status and settings as attributes."""
        import xarray as xr

        m = np.asarray(self.floquet_multipliers)
        return xr.Dataset(
            {
                "state": (("time", "state_name"), self.state),
                "floquet_real": (("multiplier",), m.real),
                "floquet_imag": (("multiplier",), m.imag),
            },
            coords={"time": self.time, "state_name": list(self.state_names),
                    "multiplier": np.arange(m.size)},
            attrs={"status": self.status, "message": self.message, "period": self.period,
                   "residual": self.residual, "rtol": self.settings.rtol,
                   "atol": self.settings.atol, "transient_periods": self.transient_periods},
        )  # fmt: skip


def _check(eq: OdeEquations, y, p):
    y = np.asarray(y, dtype=float).reshape(-1)
    p = np.asarray(p, dtype=float).reshape(-1)
    if y.size != eq.n_states:
        raise ValueError(f"the state has {eq.n_states} components, got {y.size}")
    if p.size != eq.n_parameters:
        raise ValueError(f"the model has {eq.n_parameters} parameters, got {p.size}")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(p))):
        raise ValueError("the initial state and the parameters must be finite")
    return y, p


def simulate(eq: OdeEquations, y0, t_end: float, p, n_samples: int = 2001,
             settings: IntegratorSettings | None = None) -> Trajectory:  # fmt: skip
    """Integrate from ``y0`` at t = 0 to ``t_end`` [s], sampled at ``n_samples`` even times.

    Parameters
    ----------
    eq : the structure's equations; y0 : (m,) initial state [SI]; t_end : [s], > 0
    p : (n_p,) parameter values [SI]; n_samples : ≥ 2; settings : CVODES tolerances
    """
    y0, p = _check(eq, y0, p)
    settings = settings or IntegratorSettings()
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be a finite time > 0 [s], got {t_end}")
    if int(n_samples) < 2:
        raise ValueError(f"n_samples must be at least 2, got {n_samples}")
    tau = np.linspace(0.0, 1.0, int(n_samples))
    F = eq.flow(tuple(tau[1:]), False, settings)
    out, why = _integrate(F, y0, np.concatenate([p, [t_end]]))
    ok = out is not None
    state = np.vstack([y0, out.T]) if ok else np.full((tau.size, y0.size), np.nan)
    return Trajectory(time=tau * t_end, state=state, success=ok,
                      message=COMPLETED if ok else why, state_names=eq.state_names,
                      y0=y0, parameters=p, settings=settings)  # fmt: skip


_CHUNK = 4  # transient periods per integrator call (16 samples each)


def _scale(samples, floor=1e-3):
    mag = np.max(np.abs(samples), axis=0)
    return np.maximum(mag, floor * np.max(mag) + 1e-30)


def periodic_steady_state(
    eq: OdeEquations,
    period: float,
    p,
    y_guess=None,
    transient_periods: int = 20,
    n_samples: int = 201,
    settings: IntegratorSettings | None = None,
    newton_steps: int = 20,
    tol: float | None = None,
) -> Orbit:
    """The periodic steady state of a model forced with period ``period`` [s].

    Parameters
    ----------
    eq : the structure's equations; period : forcing period [s], > 0
    p : (n_p,) parameter values [SI]
    y_guess : (m,) start of the transient at t = 0 [SI] (default: zeros, at rest)
    transient_periods : at most this many whole periods integrated before Newton,
        stopping early once a period closes on itself within ``tol`` (0: Newton from
        ``y_guess``, a warm start)
    n_samples : samples of the orbit over one period, both ends included (≥ 2)
    settings : CVODES tolerances
    newton_steps : at most this many Newton steps
    tol : converged when ``max |Φ_T(y₀) − y₀| / scale`` is below it (default
        ``100 · rtol``), or below ``100 · tol`` once a Newton step on a fresh Jacobian
        no longer halves it (the one-period flow's own error, a few hundred steps of
        local error ``rtol``, is the floor Newton can reach); ``scale`` is each component's magnitude over the last
        transient period, floored at 1e-3 of the largest

    Returns
    -------
    Orbit
    """
    settings = settings or IntegratorSettings()
    y_guess = np.zeros(eq.n_states) if y_guess is None else y_guess
    y_guess, p = _check(eq, y_guess, p)
    if not (np.isfinite(period) and period > 0):
        raise ValueError(f"period must be a finite time > 0 [s], got {period}")
    if int(n_samples) < 2:
        raise ValueError(f"n_samples must be at least 2, got {n_samples}")
    tol = 100 * settings.rtol if tol is None else float(tol)
    floor = 100 * tol  # what a residual stalled at the flow's own error may still be
    m = eq.n_states
    pT = np.concatenate([p, [period]])
    timings = {}

    def failed(msg, y0=y_guess, iters=0, jacs=0):
        return Orbit(period=float(period), time=np.linspace(0, period, int(n_samples)),
                     state=np.full((int(n_samples), m), np.nan),
                     floquet_multipliers=np.full(m, np.nan + 0j),
                     monodromy=np.full((m, m), np.nan), residual=float("nan"), success=False,
                     message=msg, iterations=iters, jacobians=jacs, state_names=eq.state_names,
                     y_guess=y_guess, parameters=p, settings=settings,
                     transient_periods=int(transient_periods), timings=timings)  # fmt: skip

    # 1. transient, in chunks of whole periods sampled 16 times each; the last period
    # sets Newton's scale, and the transient stops early once that period closes on
    # itself within tol (the return map has converged: Newton has nothing to do)
    t0 = time.perf_counter()
    y, done, settled, scale = y_guess, 0, False, None
    n_tr = int(transient_periods)
    while True:
        k = min(_CHUNK, n_tr - done) if n_tr > 0 else 1
        grid = tuple(np.arange(1, 16 * k + 1) / 16.0)
        out, why = _integrate(eq.flow(grid, False, settings), y, pT)
        if out is None:
            return failed(f"transient {why}")
        start = y if k == 1 else out[:, -17]
        scale = _scale(np.vstack([start, out[:, -16:].T]))
        if n_tr == 0:  # a warm start: Newton from y_guess itself
            break
        y, done = out[:, -1], done + k
        # y is then within about tol / (1 − |μ|max) of the fixed point
        if np.max(np.abs(y - start) / scale) < tol:
            settled = True
            break
        if done >= n_tr:
            break
    timings["transient"] = time.perf_counter() - t0

    # 2. Newton on the scaled return map, Jacobian reused while it contracts fast
    t0 = time.perf_counter()
    jac, iters, jacs, prev, fresh_step = None, 0, 0, np.inf, False
    while not settled:
        out, why = _integrate(eq.flow((1.0,), False, settings), y, pT)
        if out is None:
            return failed(f"shooting {why}", iters=iters, jacs=jacs)
        r = (out[:, -1] - y) / scale
        res = float(np.max(np.abs(r)))
        if res < tol:
            break
        if fresh_step and res > 0.5 * prev and res < floor:
            break  # a step on a fresh Jacobian no longer helps: the flow's own noise floor
        if iters >= newton_steps:
            timings["newton"] = time.perf_counter() - t0
            return failed(f"shooting did not converge (residual {res:.2e} after {iters} "
                          "Newton steps)", iters=iters, jacs=jacs)  # fmt: skip
        fresh_step = jac is None or res > 0.25 * prev
        if fresh_step:
            # no Jacobian yet, or the reused one contracts slowly: a new one here
            y_var = np.concatenate([y, np.eye(m).ravel(order="F")])
            out, why = _integrate(eq.flow((1.0,), True, settings), y_var, pT)
            if out is None:
                return failed(f"shooting {why}", iters=iters, jacs=jacs)
            jac = out[m:, -1].reshape((m, m), order="F")
            jacs += 1
        # (M − I) Δ = −(Φ(y) − y), in scaled coordinates
        A = jac * scale[None, :] / scale[:, None] - np.eye(m)
        try:
            dz = np.linalg.solve(A, -r)
        except np.linalg.LinAlgError:
            return failed("shooting failed (singular Jacobian: a multiplier of exactly 1)",
                          iters=iters, jacs=jacs)  # fmt: skip
        y = y + dz * scale
        prev = res
        iters += 1
    timings["newton"] = time.perf_counter() - t0

    # 3. the sampled orbit and the monodromy at the solution, one variational pass
    t0 = time.perf_counter()
    grid = tuple(np.linspace(0.0, 1.0, int(n_samples))[1:])
    out, why = _integrate(eq.flow(grid, True, settings),
                          np.concatenate([y, np.eye(m).ravel(order="F")]), pT)  # fmt: skip
    if out is None:
        return failed(f"sampling {why}", iters=iters, jacs=jacs)
    states = np.vstack([y, out[:m].T])
    mono = out[m:, -1].reshape((m, m), order="F")
    res = float(np.max(np.abs(states[-1] - y) / scale))
    mults = np.linalg.eigvals(mono)
    mults = mults[np.argsort(-np.abs(mults))]
    timings["samples"] = time.perf_counter() - t0
    ok = res < floor
    return Orbit(period=float(period), time=np.linspace(0.0, period, int(n_samples)),
                 state=states, floquet_multipliers=mults, monodromy=mono, residual=res,
                 success=ok, message=CONVERGED if ok else
                 f"the sampled period does not close (residual {res:.2e})",
                 iterations=iters, jacobians=jacs + 1, state_names=eq.state_names,
                 y_guess=y_guess, parameters=p, settings=settings,
                 transient_periods=n_tr, transient_run=done, timings=timings)  # fmt: skip
