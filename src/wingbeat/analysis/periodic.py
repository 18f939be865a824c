"""Time simulation and periodic steady state of periodically forced models.

Works for any model with ``vector_field(t, y, args) -> ẏ`` (diffrax signature)
whose forcing has period ``period`` [s] — e.g. a
:class:`~wingbeat.dynamics.flapping.FlappingSystem`.

- :func:`simulate` — integrate from an initial state (diffrax Tsit5, adaptive).
- :func:`periodic_steady_state` — integrate a transient, then solve the shooting
  problem ``Φ_T(y0) = y0`` for the state at t = 0 of the periodic orbit by Newton's
  method (optimistix); the Jacobian of the one-period flow map ``Φ_T`` comes from
  forward-mode autodiff through the solver. Its eigenvalues at the solution are
  the Floquet multipliers (orbit stable if all have modulus < 1).

Failures (step limit, Newton not converged, non-finite state) are reported in
the result's ``success`` / ``message`` instead of raising, so sweeps can record
them and continue. Solvers never modify the model.
"""

from __future__ import annotations

from dataclasses import dataclass

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

__all__ = [
    "PeriodicSolution",
    "arrays_as_leaves",
    "Simulation",
    "periodic_samples",
    "periodic_steady_state",
    "periodic_steady_state_batch",
    "simulate",
    "stack_models",
    "transient_state",
]


def arrays_as_leaves(model):
    """The model with every Python-float leaf turned into a JAX array.

    Compiled solvers treat Python floats as constants and recompile for each new
    value; with array leaves, models that differ only in numbers share one compilation.
    """
    # NumPy floats too, as weakly typed Python floats: "0.5" and np.float64(0.5) then
    # give identical array leaves (same dtype and weak type, so one compilation)
    return jax.tree_util.tree_map(
        lambda x: jnp.asarray(float(x)) if isinstance(x, float | np.floating) else x, model
    )


@dataclass(frozen=True)
class Simulation:
    """Sampled trajectory: ``time`` (n,) [s], ``state`` (n, m) [SI], ``success``, ``message``."""

    time: np.ndarray
    state: np.ndarray
    success: bool
    message: str


@dataclass(frozen=True)
class PeriodicSolution:
    """A periodic steady state.

    Attributes
    ----------
    period : float [s]
    time : (n,) sample times over one period, from 0 to ``period`` inclusive [s]
    state : (n, m) states at ``time`` [SI]
    floquet_multipliers : (m,) complex eigenvalues of the monodromy matrix, sorted by modulus
    residual : float
        ``max |Φ_T(y0) − y0|`` at the solution, scaled per component (see ``scale``).
    success : bool; message : str
    """

    period: float
    time: np.ndarray
    state: np.ndarray
    floquet_multipliers: np.ndarray
    residual: float
    success: bool
    message: str

    @property
    def stable(self) -> bool:
        """True if every Floquet multiplier has modulus < 1."""
        return bool(self.success and np.max(np.abs(self.floquet_multipliers)) < 1.0)

    @property
    def max_multiplier(self) -> float:
        """Largest Floquet multiplier modulus [-]."""
        return float(np.max(np.abs(self.floquet_multipliers)))


def _solve(model, y0, t0, t1, saveat, rtol, atol, max_steps, adjoint=None):
    return diffrax.diffeqsolve(
        diffrax.ODETerm(model.vector_field),
        diffrax.Tsit5(),
        t0,
        t1,
        (t1 - t0) / 200,
        y0,
        saveat=saveat,
        # dtmin: a state gone non-finite (e.g. a linkage driven through toggle) makes
        # every step fail; stop there instead of shrinking the step until max_steps
        stepsize_controller=diffrax.PIDController(
            rtol=rtol, atol=atol, dtmin=(t1 - t0) * 1e-10, force_dtmin=False
        ),
        max_steps=max_steps,
        throw=False,
        adjoint=adjoint if adjoint is not None else diffrax.RecursiveCheckpointAdjoint(),
    )


@eqx.filter_jit
def _simulate(model, y0, ts, rtol, atol, max_steps):
    sol = _solve(model, y0, ts[0], ts[-1], diffrax.SaveAt(ts=ts), rtol, atol, max_steps)
    ok = (sol.result == diffrax.RESULTS.successful) & jnp.all(jnp.isfinite(sol.ys))
    return sol.ys, ok


def simulate(
    model, y0, t_end, n_samples=2001, t_start=0.0, rtol=1e-9, atol=1e-12, max_steps=1_000_000
):
    """Integrate ``model`` from state ``y0`` at ``t_start`` to ``t_end`` [s].

    Parameters
    ----------
    model : object with ``vector_field(t, y, args)``
    y0 : array (m,)
        Initial state [SI].
    t_end, t_start : float [s]
    n_samples : int
        Evenly spaced output samples (including both ends).
    rtol, atol : float
        Step-size controller tolerances.

    Returns
    -------
    Simulation
    """
    ts = jnp.linspace(t_start, t_end, n_samples)
    ys, ok = _simulate(model, jnp.asarray(y0, dtype=float), ts, rtol, atol, max_steps)
    ok = bool(ok)
    return Simulation(
        time=np.asarray(ts),
        state=np.asarray(ys),
        success=ok,
        message="" if ok else "integration failed (step limit or non-finite state)",
    )


def _flow(model, y0, period, rtol, atol, max_steps):
    sol = _solve(
        model,
        y0,
        0.0,
        period,
        diffrax.SaveAt(t1=True),
        rtol,
        atol,
        max_steps,
        diffrax.ForwardMode(),
    )
    return sol.ys[-1], sol.result == diffrax.RESULTS.successful


def _shoot(model, y_start, period, scale, rtol, atol, max_steps, newton_steps):
    """Newton on the scaled one-period residual; differentiable in the model (implicit)."""

    def residual(z, _):
        y = z * scale
        return (_flow(model, y, period, rtol, atol, max_steps)[0] - y) / scale

    newton = optx.Newton(rtol=100 * rtol, atol=100 * rtol)
    root = optx.root_find(residual, newton, y_start / scale, max_steps=newton_steps, throw=False)
    res = jnp.max(jnp.abs(residual(root.value, None)))
    return root.value * scale, root.result == optx.RESULTS.successful, res


def _sample(model, y_star, period, n_samples, rtol, atol, max_steps):
    ts = jnp.linspace(0.0, period, n_samples)
    samp = _solve(
        model, y_star, 0.0, period, diffrax.SaveAt(ts=ts), rtol, atol, max_steps,
        diffrax.ForwardMode(),
    )  # fmt: skip
    ok = (samp.result == diffrax.RESULTS.successful) & jnp.all(jnp.isfinite(samp.ys))
    return ts, samp.ys, ok


def _transient(model, y_guess, period, transient, rtol, atol, max_steps):
    sol = _solve(
        model, y_guess, 0.0, transient * period, diffrax.SaveAt(t1=True), rtol, atol, max_steps
    )
    return sol.ys[-1], sol.result == diffrax.RESULTS.successful


def _periodic_core(model, y_start, period, scale, n_samples, rtol, atol, max_steps, newton_steps):
    y_star, root_ok, res = _shoot(
        model, y_start, period, scale, rtol, atol, max_steps, newton_steps
    )
    monodromy = jax.jacfwd(lambda y: _flow(model, y, period, rtol, atol, max_steps)[0])(y_star)
    mults = jnp.linalg.eigvals(monodromy)
    ts, ys, samp_ok = _sample(model, y_star, period, n_samples, rtol, atol, max_steps)
    ok = root_ok & samp_ok & (res < 1e4 * rtol)
    return ts, ys, mults, res, ok


_periodic = eqx.filter_jit(_periodic_core)


def _one_steady_state(model, y_guess, period, transient, n_samples, rtol, atol, max_steps,
                      newton_steps):  # fmt: skip
    """Transient (its last period sets the Newton scale) + shooting, all traceable."""
    t_end = transient * period
    ts = t_end - period + period * jnp.linspace(0.0, 1.0, 17)
    sol = _solve(
        model, y_guess, 0.0, t_end, diffrax.SaveAt(ts=ts), rtol, atol,
        max_steps * max(transient, 1),
    )  # fmt: skip
    tr_ok = (sol.result == diffrax.RESULTS.successful) & jnp.all(jnp.isfinite(sol.ys))
    mag = jnp.max(jnp.abs(sol.ys), axis=0)
    scale = jnp.maximum(mag, 1e-3 * jnp.max(mag) + 1e-30)
    scale = jnp.where(tr_ok, scale, 1.0)
    y_start = jnp.where(tr_ok, sol.ys[-1], y_guess)
    ts, ys, mults, res, ok = _periodic_core(
        model, y_start, period, scale, n_samples, rtol, atol, max_steps, newton_steps
    )
    ok = ok & tr_ok & jnp.all(jnp.isfinite(ys))
    code = jnp.where(tr_ok, jnp.where(ok, 0, 2), 1)
    return ts, ys, mults, res, code


_BATCH_MESSAGES = (
    "",
    "transient integration failed (step limit or non-finite state)",
    "shooting did not converge",
)


@eqx.filter_jit
def _batch(dynamic, static, y_guess, periods, transient, n_samples, rtol, atol, max_steps,
           newton_steps):  # fmt: skip
    def one(dyn, period):
        model = eqx.combine(dyn, static)
        return _one_steady_state(
            model, y_guess, period, transient, n_samples, rtol, atol, max_steps, newton_steps
        )

    return jax.vmap(one)(dynamic, periods)


def stack_models(models):
    """Stack models that differ only in array leaves into one batched model.

    Returns ``(dynamic, static)`` for :func:`periodic_steady_state_batch`: array leaves
    stacked on a new leading axis, everything else shared. Raises ``ValueError`` if the
    models differ in structure or in a non-array leaf (then they cannot share a batch).
    """
    models = [arrays_as_leaves(m) for m in models]
    parts = [eqx.partition(m, eqx.is_array) for m in models]
    static = parts[0][1]
    s_leaves, s_def = jax.tree_util.tree_flatten(static)
    for _, st in parts[1:]:
        leaves, tdef = jax.tree_util.tree_flatten(st)
        if tdef != s_def or any(
            a is not b and a != b for a, b in zip(leaves, s_leaves, strict=True)
        ):
            raise ValueError("models differ in structure or in a non-array value; cannot batch")
    dynamic = jax.tree_util.tree_map(lambda *xs: jnp.stack(xs), *[p[0] for p in parts])
    return dynamic, static


def periodic_steady_state_batch(
    models,
    y_guess,
    transient_periods=20,
    n_samples=201,
    rtol=1e-9,
    atol=1e-12,
    max_steps=50_000,
    newton_steps=20,
):
    """Periodic steady states of many models at once (``vmap`` over one compiled solve).

    Parameters
    ----------
    models : sequence of models
        Same structure, differing only in numbers (e.g. one design at several drive
        frequencies); each needs ``vector_field`` and ``period``.
    y_guess : array (m,)
        Common starting state at t = 0 [SI].
    transient_periods, n_samples, rtol, atol, max_steps, newton_steps
        As in :func:`periodic_steady_state` (the Newton scale comes from the last
        transient period).

    Returns
    -------
    list of PeriodicSolution
        One per model, in order; failures reported in ``success`` / ``message``.
    """
    dynamic, static = stack_models(models)
    periods = jnp.asarray([float(m.period) for m in models])
    ts, ys, mults, res, code = _batch(
        dynamic, static, jnp.asarray(y_guess, dtype=float), periods, int(transient_periods),
        int(n_samples), rtol, atol, max_steps, newton_steps,
    )  # fmt: skip
    ts, ys, mults, res, code = (np.asarray(a) for a in (ts, ys, mults, res, code))
    out = []
    for i in range(len(models)):
        c = int(code[i])
        msg = _BATCH_MESSAGES[c]
        if c == 2:
            msg += f" (residual {float(res[i]):.2e})"
        m = mults[i]
        out.append(
            PeriodicSolution(
                period=float(periods[i]),
                time=ts[i],
                state=ys[i],
                floquet_multipliers=m[np.argsort(-np.abs(m))],
                residual=float(res[i]),
                success=c == 0,
                message=msg,
            )
        )
    return out


def periodic_samples(
    model, y_start, period, scale, n_samples=101, rtol=1e-9, atol=1e-12, max_steps=50_000,
    newton_steps=20,
):  # fmt: skip
    """Differentiable core of :func:`periodic_steady_state` (no transient, no Floquet).

    Solves the shooting problem from ``y_start`` and samples one period. The result
    is differentiable with respect to the model's array leaves (implicit function
    theorem through Newton's method, forward mode through the integrator), which is
    what calibration and gradient-based design use. Jittable.

    Returns
    -------
    ts : (n_samples,) [s]; ys : (n_samples, m); ok : bool array (converged and finite)
    """
    y_star, root_ok, res = _shoot(
        model, y_start, period, scale, rtol, atol, max_steps, newton_steps
    )
    ts, ys, samp_ok = _sample(model, y_star, period, n_samples, rtol, atol, max_steps)
    return ts, ys, root_ok & samp_ok & (res < 1e4 * rtol)


def periodic_steady_state(
    model,
    y_guess,
    period=None,
    transient_periods=20,
    scale=None,
    n_samples=201,
    rtol=1e-10,
    atol=1e-13,
    max_steps=50_000,
    newton_steps=20,
):
    """Periodic steady state of a periodically forced model by shooting.

    Parameters
    ----------
    model : object with ``vector_field(t, y, args)`` (and ``period`` if not given)
    y_guess : array (m,)
        Starting state at t = 0 [SI]; the transient starts here.
    period : float, optional
        Forcing period [s]; default ``model.period``.
    transient_periods : int
        Whole periods integrated before Newton's method starts.
    scale : array (m,), optional
        Typical magnitude of each state component (Newton works on ``y / scale``);
        default: the magnitude of the transient's end state, floored.
    n_samples : int
        Samples over one period in the result.
    rtol, atol : float
        Integration tolerances.

    Returns
    -------
    PeriodicSolution
        Starting at phase t = 0 of the forcing. ``success`` is False (with the
        reason in ``message``) if the integration or Newton's method failed.
    """
    period = float(model.period if period is None else period)
    y_guess = jnp.asarray(y_guess, dtype=float)
    # one sampled transient: its end state starts Newton, its second half sets the scale
    pre = simulate(
        model, y_guess, transient_periods * period, n_samples=4 * transient_periods + 1,
        rtol=rtol, atol=atol, max_steps=max_steps * max(transient_periods, 1),
    )  # fmt: skip
    transient_ok = pre.success
    y_start = jnp.asarray(pre.state[-1]) if transient_ok else y_guess
    if scale is None:
        if transient_ok:
            mag = np.max(np.abs(pre.state[len(pre.state) // 2 :]), axis=0)
            scale = np.maximum(mag, 1e-3 * np.max(mag) + 1e-30)
        else:
            scale = np.ones_like(np.asarray(y_guess))
    scale = jnp.asarray(scale, dtype=float)
    # the period goes in as an array: a Python float would be a compile-time constant
    ts, ys, mults, res, ok = _periodic(
        model, y_start, jnp.asarray(period), scale, n_samples, rtol, atol, max_steps, newton_steps
    )
    ok = bool(ok) and transient_ok
    if ok:
        msg = ""
    elif not transient_ok:
        msg = "transient integration failed (step limit or non-finite state)"
    else:
        msg = f"shooting did not converge (residual {float(res):.2e})"
    mults = np.asarray(mults)
    return PeriodicSolution(
        period=period,
        time=np.asarray(ts),
        state=np.asarray(ys),
        floquet_multipliers=mults[np.argsort(-np.abs(mults))],
        residual=float(res),
        success=ok,
        message=msg,
    )


@eqx.filter_jit
def transient_state(
    model, y_guess, period, transient_periods, rtol=1e-9, atol=1e-12, max_steps=50_000
):
    """State after ``transient_periods`` whole periods from ``y_guess`` (and a success flag)."""
    return _transient(model, y_guess, period, transient_periods, rtol, atol, max_steps)
