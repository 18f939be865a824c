"""Time simulation and periodic steady state of periodically forced models.

Works for any model with ``vector_field(t, y, args) -> ẏ`` (diffrax signature)
whose forcing has period ``period`` [s] — e.g. a
:class:`~wingbeat.dynamics.flapping.FlappingSystem`.

- :func:`simulate` — integrate from an initial state (diffrax Tsit5, adaptive).
- :func:`periodic_steady_state` — integrate a transient, then solve the shooting
  problem ``Φ_T(y0) = y0`` for the state at t = 0 of the periodic orbit by a
  chord-Newton method (optimistix ``Chord``: Newton with the start's Jacobian reused);
  the Jacobian of the one-period flow map ``Φ_T`` comes from forward-mode autodiff
  through the solver. Its eigenvalues at the solution are
  the Floquet multipliers (orbit stable if all have modulus < 1). If Newton fails,
  the transient is continued and Newton tried once more (``attempts`` = 2).
- :func:`periodic_orbit` — the same for an autonomous model with unknown period
  (e.g. a crank drive at constant voltage): Newton on the start state and the period
  with a phase condition; the trivial multiplier 1 is left out of the verdict.
- :func:`periodic_steady_state_batch` — many forced models of one structure in one
  ``vmap``-batched, compiled solve (sweeps).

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

from wingbeat.analysis.results import COMPLETED, CONVERGED, Status
from wingbeat.programs import stored_jit

__all__ = [
    "PeriodicSolution",
    "arrays_as_leaves",
    "Simulation",
    "periodic_orbit",
    "periodic_orbit_arrays",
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
class Simulation(Status):
    """Sampled trajectory: ``time`` (n,) [s], ``state`` (n, m) [SI], ``success``, ``message``."""

    time: np.ndarray
    state: np.ndarray
    success: bool
    message: str


@dataclass(frozen=True)
class PeriodicSolution(Status):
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
    iterations : int
        Newton steps of the attempt that produced the result (chord steps for forced
        shooting, which reuses the first Jacobian).
    attempts : int
        1, or 2 if Newton failed after the first transient and the fallback (a longer
        transient, then Newton again) was used.
    autonomous : bool
        True for an autonomous orbit (:func:`periodic_orbit`): one multiplier is then
        the trivial 1 along the orbit, excluded from the stability verdict.
    shift : (m,) array or None
        Autonomous orbits with an advancing angle: ``y(T) = y(0) + shift``.
    """

    period: float
    time: np.ndarray
    state: np.ndarray
    floquet_multipliers: np.ndarray
    residual: float
    success: bool
    message: str
    iterations: int = 0
    attempts: int = 1
    autonomous: bool = False
    shift: np.ndarray | None = None

    @property
    def nontrivial_multipliers(self) -> np.ndarray:
        """The Floquet multipliers that decide stability (sorted by modulus, largest first).

        For an autonomous orbit the multiplier closest to 1 (the phase direction along
        the orbit) is dropped; otherwise all of them.
        """
        m = np.asarray(self.floquet_multipliers)
        if self.autonomous and m.size:
            m = np.delete(m, int(np.argmin(np.abs(m - 1.0))))
        return m

    @property
    def stable(self) -> bool:
        """True if every non-trivial Floquet multiplier has modulus < 1."""
        m = self.nontrivial_multipliers
        return bool(self.success and (m.size == 0 or np.max(np.abs(m)) < 1.0))

    @property
    def max_multiplier(self) -> float:
        """Largest non-trivial Floquet multiplier modulus [-]."""
        m = self.nontrivial_multipliers
        return float(np.max(np.abs(m))) if m.size else 0.0


@stored_jit
def _jitted_field(model, t, y):
    return model.vector_field(t, y)


def jitted_term(model) -> diffrax.ODETerm:
    """``model.vector_field`` as a diffrax term whose right-hand side is one jitted call,
    traced once per model structure and argument shapes and reused by every solve,
    tangent pass and batch that integrates it (issue 13: a run traced the right-hand
    side dozens of times; the compiled program is the same)."""
    return diffrax.ODETerm(lambda t, y, args: _jitted_field(model, jnp.asarray(t, float), y))


def _solve(model, y0, t0, t1, saveat, rtol, atol, max_steps, adjoint=None, norm=None):
    return diffrax.diffeqsolve(
        jitted_term(model),
        diffrax.Tsit5(),
        t0,
        t1,
        (t1 - t0) / 200,
        y0,
        saveat=saveat,
        # dtmin: a state gone non-finite (e.g. a linkage driven through toggle) makes
        # every step fail; stop there instead of shrinking the step until max_steps
        stepsize_controller=diffrax.PIDController(
            rtol=rtol,
            atol=atol,
            dtmin=(t1 - t0) * 1e-10,
            force_dtmin=False,
            **({} if norm is None else {"norm": norm}),
        ),
        max_steps=max_steps,
        throw=False,
        adjoint=adjoint if adjoint is not None else diffrax.RecursiveCheckpointAdjoint(),
    )


@stored_jit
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
        message=COMPLETED if ok else "integration failed (step limit or non-finite state)",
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


def _root(residual, z0, rtol, newton_steps, final_residual=True, chord=False):
    """Newton (optimistix), or with ``chord=True`` the chord variant: the start's
    Jacobian only, reused every step.

    For forced shooting after a transient the chord pays: a Jacobian costs a
    forward-mode pass with a tangent per state component (about 18 periods' worth for
    drag-parity), a chord step one period, and the start is close to the root, where
    the chord's linear rate is tiny. Autonomous orbits keep Newton: their start (a
    first-return time) is rougher and their Jacobians are few tangents.
    ``final_residual=False`` skips re-evaluating the residual at the root (one more
    period) when the caller gets it from a later pass anyway.
    """
    solver = optx.Chord if chord else optx.Newton
    newton = solver(rtol=100 * rtol, atol=100 * rtol)
    root = optx.root_find(residual, newton, z0, max_steps=newton_steps, throw=False)
    res = jnp.max(jnp.abs(residual(root.value, None))) if final_residual else jnp.nan
    return root.value, root.result == optx.RESULTS.successful, res, root.stats["num_steps"]


def _shoot(model, y_start, period, scale, rtol, atol, max_steps, newton_steps,
           final_residual=True):  # fmt: skip
    """Chord-Newton on the scaled one-period residual; differentiable in the model
    (implicit function theorem at the root)."""

    def residual(z, _):
        y = z * scale
        return (_flow(model, y, period, rtol, atol, max_steps)[0] - y) / scale

    z, ok, res, iters = _root(
        residual, y_start / scale, rtol, newton_steps, final_residual, chord=True
    )
    return z * scale, ok, res, iters


def _monodromy_and_samples(model, y_star, period, n_samples, rtol, atol, max_steps):
    """One forward-mode pass over a period: the monodromy matrix and the sampled orbit."""
    ts = jnp.linspace(0.0, period, n_samples)

    def sampled(y0):
        sol = _solve(
            model, y0, 0.0, period, diffrax.SaveAt(ts=ts), rtol, atol, max_steps,
            diffrax.ForwardMode(),
        )  # fmt: skip
        ok = (sol.result == diffrax.RESULTS.successful) & jnp.all(jnp.isfinite(sol.ys))
        return sol.ys[-1], (sol.ys, ok)

    monodromy, (ys, ok) = jax.jacfwd(sampled, has_aux=True)(y_star)
    return monodromy, ts, ys, ok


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
    y_star, root_ok, _, iters = _shoot(
        model, y_start, period, scale, rtol, atol, max_steps, newton_steps, False
    )
    monodromy, ts, ys, samp_ok = _monodromy_and_samples(
        model, y_star, period, n_samples, rtol, atol, max_steps
    )
    res = jnp.max(jnp.abs(ys[-1] - y_star) / scale)  # the sampled period ends at Φ_T(y*)
    mults = jnp.linalg.eigvals(monodromy)
    ok = root_ok & samp_ok & (res < 1e4 * rtol)
    return ts, ys, mults, res, ok, iters


_periodic = stored_jit(_periodic_core)


def _one_steady_state(model, y_guess, period, transient, transient_cap, n_samples, rtol, atol,
                      max_steps, newton_steps):  # fmt: skip
    """Transient (its last period sets the Newton scale) + shooting, all traceable.

    ``transient`` (whole periods, ≥ 1) is traced; ``transient_cap`` (static) bounds it
    for the step limit, so the fallback pass with another length shares the compilation.
    """
    t_end = transient * period
    ts = t_end - period + period * jnp.linspace(0.0, 1.0, 17)
    sol = _solve(
        model, y_guess, 0.0, t_end, diffrax.SaveAt(ts=ts), rtol, atol,
        max_steps * max(transient_cap, 1),
    )  # fmt: skip
    tr_ok = (sol.result == diffrax.RESULTS.successful) & jnp.all(jnp.isfinite(sol.ys))
    mag = jnp.max(jnp.abs(sol.ys), axis=0)
    scale = jnp.maximum(mag, 1e-3 * jnp.max(mag) + 1e-30)
    scale = jnp.where(tr_ok, scale, 1.0)
    y_start = jnp.where(tr_ok, sol.ys[-1], y_guess)
    ts, ys, mults, res, ok, iters = _periodic_core(
        model, y_start, period, scale, n_samples, rtol, atol, max_steps, newton_steps
    )
    ok = ok & tr_ok & jnp.all(jnp.isfinite(ys))
    code = jnp.where(tr_ok, jnp.where(ok, 0, 2), 1)
    return ts, ys, mults, res, code, iters, y_start


_TRANSIENT_FAILED = "transient integration failed (step limit or non-finite state)"


def _fallback_plan(transient_periods, fallback_periods):
    """Transient lengths to try: the transient, then the fallback (default
    ``max(transient, 10)``; 0 turns it off)."""
    n_fb = max(int(transient_periods), 10) if fallback_periods is None else int(fallback_periods)
    return [int(transient_periods)] + ([n_fb] if n_fb > 0 else [])


def _transient_failed(attempt):
    if attempt == 1:
        return _TRANSIENT_FAILED
    return f"shooting did not converge, and the fallback transient failed: {_TRANSIENT_FAILED}"


def _shooting_message(ok, res, plan):
    if ok:
        return CONVERGED
    msg = f"shooting did not converge (residual {float(res):.2e})"
    if len(plan) > 1:
        msg += f", also after a {plan[-1]}-period fallback transient"
    return msg


@stored_jit
def _batch(dynamic, static, y_guess, periods, transient, transient_cap, n_samples, rtol, atol,
           max_steps, newton_steps):  # fmt: skip
    def one(dyn, y0, period):
        model = eqx.combine(dyn, static)
        return _one_steady_state(
            model, y0, period, transient, transient_cap, n_samples, rtol, atol, max_steps,
            newton_steps,
        )  # fmt: skip

    return jax.vmap(one)(dynamic, y_guess, periods)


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
    shapes = [[jnp.shape(x) for x in jax.tree_util.tree_leaves(d)] for d, _ in parts]
    if any(sh != shapes[0] for sh in shapes[1:]):
        raise ValueError("models differ in array shapes; cannot batch")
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
    fallback_periods=None,
):
    """Periodic steady states of many models at once (``vmap`` over one compiled solve).

    Parameters
    ----------
    models : sequence of models
        Same structure, differing only in numbers (e.g. one design at several drive
        frequencies); each needs ``vector_field`` and ``period``.
    y_guess : array (m,) or (len(models), m)
        Starting state(s) at t = 0 [SI], common or one per model.
    transient_periods : int
        Whole periods integrated before Newton's method; at least 1 is used (its last
        period sets the scale).
    n_samples, rtol, atol, max_steps, newton_steps
        As in :func:`periodic_steady_state`.
    fallback_periods : int, optional
        Fallback when Newton fails: the failed points continue their transient for this
        many more periods (default ``transient_periods``) and Newton starts again, in
        one more batch of the same size (so it shares the compilation). 0 disables it.

    Returns
    -------
    list of PeriodicSolution
        One per model, in order; failures reported in ``success`` / ``message``.
    """
    _check_samples(n_samples)
    # at least one period: the transient's last period sets Newton's scale
    n_tr = max(int(transient_periods), 1)
    n_fb = n_tr if fallback_periods is None else int(fallback_periods)
    models = list(models)
    periods = jnp.asarray([float(m.period) for m in models])
    y_guess = jnp.asarray(y_guess, dtype=float)
    y0 = jnp.broadcast_to(y_guess, (len(models), y_guess.shape[-1]))
    dynamic, static = stack_models(models)
    cap = max(n_tr, n_fb)

    def run(dyn, y_start, per, n):
        out = _batch(
            dyn, static, y_start, per, jnp.asarray(float(n)), cap, int(n_samples), rtol, atol,
            max_steps, newton_steps,
        )  # fmt: skip
        return [np.array(a) for a in out]  # writable copies (the fallback fills them)

    ts, ys, mults, res, code, iters, y_end = run(dynamic, y0, periods, n_tr)
    attempts = np.ones(len(models), int)
    failed = np.flatnonzero(code == 2)
    if n_fb > 0 and failed.size:
        # pad the failed points to the batch size: the same shapes reuse the compilation
        take = np.resize(failed, len(models))
        dyn_f = jax.tree_util.tree_map(lambda a: a[take], dynamic)
        out = run(dyn_f, jnp.asarray(y_end[take]), periods[take], n_fb)
        for arr, new in zip((ts, ys, mults, res, code, iters), out[:6], strict=True):
            arr[failed] = new[: failed.size]
        attempts[failed] = 2
    sols = []
    for i in range(len(models)):
        c = int(code[i])
        plan = [n_tr, n_fb][: attempts[i]]
        msg = (CONVERGED, _transient_failed(attempts[i]), _shooting_message(False, res[i], plan))[c]
        m = mults[i]
        sols.append(
            PeriodicSolution(
                period=float(periods[i]),
                time=ts[i],
                state=ys[i],
                floquet_multipliers=m[np.argsort(-np.abs(m))],
                residual=float(res[i]),
                success=c == 0,
                message=msg,
                iterations=int(iters[i]),
                attempts=int(attempts[i]),
            )
        )
    return sols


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
    y_star, root_ok, res, _ = _shoot(
        model, y_start, period, scale, rtol, atol, max_steps, newton_steps
    )
    ts, ys, samp_ok = _sample(model, y_star, period, n_samples, rtol, atol, max_steps)
    return ts, ys, root_ok & samp_ok & (res < 1e4 * rtol)


def _check_samples(n_samples):
    # the last sample is Φ_T(y*): the residual and the monodromy are taken from it
    if int(n_samples) < 2:
        raise ValueError(f"n_samples must be at least 2 (both ends of the period), got {n_samples}")


def _scale_from(samples, y_ref):
    """Per-component magnitude for Newton's scaling, floored at 1e-3 of the largest."""
    mag = np.maximum(np.max(np.abs(samples - y_ref), axis=0), np.abs(y_ref))
    return np.maximum(mag, 1e-3 * np.max(mag) + 1e-30)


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
    fallback_periods=None,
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
        default: the magnitude of the transient's second half, floored.
    n_samples : int
        Samples over one period in the result.
    rtol, atol : float
        Integration tolerances.
    fallback_periods : int, optional
        If Newton fails, integrate this many more periods from where the transient
        ended and start Newton again (default ``max(transient_periods, 10)``; 0 turns
        the fallback off). ``attempts`` in the result says whether it was used.

    Returns
    -------
    PeriodicSolution
        Starting at phase t = 0 of the forcing. ``success`` is False (with the
        reason in ``message``) if the integration or Newton's method failed.
    """
    _check_samples(n_samples)
    period = float(model.period if period is None else period)
    y_guess = jnp.asarray(y_guess, dtype=float)
    plan = _fallback_plan(transient_periods, fallback_periods)
    user_scale = scale
    y_start = y_guess
    for attempt, n_tr in enumerate(plan, start=1):  # noqa: B007 (used after the loop)
        # one sampled transient: its end starts Newton, its second half sets the scale
        pre = simulate(
            model, y_start, n_tr * period, n_samples=4 * n_tr + 1, rtol=rtol, atol=atol,
            max_steps=max_steps * max(n_tr, 1),
        )  # fmt: skip
        if not pre.success:
            transient_ok = False
            break
        transient_ok = True
        y_start = jnp.asarray(pre.state[-1])
        if user_scale is None:
            mag = np.max(np.abs(pre.state[len(pre.state) // 2 :]), axis=0)
            scale = np.maximum(mag, 1e-3 * np.max(mag) + 1e-30)
        # the period goes in as an array: a Python float would be a compile-time constant
        ts, ys, mults, res, ok, iters = _periodic(
            model, y_start, jnp.asarray(period), jnp.asarray(scale, dtype=float), n_samples,
            rtol, atol, max_steps, newton_steps,
        )  # fmt: skip
        if bool(ok):
            break
    if not transient_ok:
        return _failed(period, n_samples, len(y_guess), _transient_failed(attempt), attempt)
    ok = bool(ok)
    msg = _shooting_message(ok, res, plan)
    mults = np.asarray(mults)
    return PeriodicSolution(
        period=period,
        time=np.asarray(ts),
        state=np.asarray(ys),
        floquet_multipliers=mults[np.argsort(-np.abs(mults))],
        residual=float(res),
        success=ok,
        message=msg,
        iterations=int(iters),
        attempts=attempt,
    )


def _failed(period, n_samples, m, message, attempts=1, autonomous=False):
    nan = np.full((int(n_samples), m), np.nan)
    return PeriodicSolution(
        period=float(period), time=np.full(int(n_samples), np.nan), state=nan,
        floquet_multipliers=np.full(m, np.nan, dtype=complex), residual=float("nan"),
        success=False, message=message, attempts=attempts, autonomous=autonomous,
    )  # fmt: skip


class _TimeScaled(eqx.Module):
    """``dy/ds = T f(sT, y)`` on s ∈ [0, 1]: the period T becomes a parameter."""

    model: object
    period: jnp.ndarray

    def vector_field(self, s, y, args=None):
        return self.period * self.model.vector_field(s * self.period, y, args)


@stored_jit
def periodic_orbit_arrays(model, y_ref, period_guess, scale, shift, phase_index, n_samples, rtol,
                          atol, max_steps, newton_steps):  # fmt: skip
    """Traceable core of :func:`periodic_orbit` (no transient, no fallback); ``vmap``-able.

    Newton on (y0, T) from ``(y_ref, period_guess)`` with the phase condition
    ``phase_index`` (−1: the plane through ``y_ref`` orthogonal to the flow; i ≥ 0:
    ``y0[i] = y_ref[i]``), then the monodromy and ``n_samples`` samples in one
    forward-mode pass. ``scale`` (m,) sets Newton's units, ``shift`` (m,) the advance
    per cycle.

    Returns
    -------
    time (n,) [s], state (n, m), multipliers (m,) complex, period [s], residual,
    ok (bool), iterations
    """
    f_ref = model.vector_field(0.0, y_ref, None) * period_guess / scale
    f_ref = f_ref / jnp.linalg.norm(f_ref)
    t_scale = period_guess

    def split(z):
        return z[:-1] * scale, z[-1] * t_scale

    def residual(z, _):
        y, period = split(z)
        end, _ = _flow(_TimeScaled(model, period), y, 1.0, rtol, atol, max_steps)
        periodicity = (end - y - shift) / scale
        if phase_index < 0:  # the plane through y_ref orthogonal to the flow there
            phase = jnp.dot((y - y_ref) / scale, f_ref)
        else:  # the section y[i] = y_ref[i]
            phase = (y[phase_index] - y_ref[phase_index]) / scale[phase_index]
        return jnp.concatenate([periodicity, phase[None]])

    z0 = jnp.concatenate([y_ref / scale, jnp.ones(1)])
    z, root_ok, _, iters = _root(residual, z0, rtol, newton_steps, final_residual=False)
    y_star, period = split(z)
    scaled = _TimeScaled(model, period)
    monodromy, s, ys, samp_ok = _monodromy_and_samples(
        scaled, y_star, 1.0, n_samples, rtol, atol, max_steps
    )
    res = jnp.max(jnp.abs(ys[-1] - y_star - shift) / scale)  # periodicity at the root
    ok = root_ok & samp_ok & (res < 1e4 * rtol) & (period > 0)
    return s * period, ys, jnp.linalg.eigvals(monodromy), period, res, ok, iters


def _first_return(model, y_ref, period_guess, scale, shift, phase, rtol, atol, max_steps,
                  per_period=64):  # fmt: skip
    """Period estimate: the first return to the phase section within 3 ``period_guess``.

    Newton's basin in the period is narrow (it readily converges to 2T, 3T, … from a
    rough guess), so Newton starts from the time at which the trajectory from ``y_ref``
    next crosses the section in the same direction, nearest to ``y_ref`` (linear
    interpolation between samples). Falls back to ``period_guess`` if there is no
    crossing.
    """
    n = 3 * per_period
    sim = simulate(
        model, jnp.asarray(y_ref), 3 * period_guess, n_samples=n + 1, rtol=rtol, atol=atol,
        max_steps=3 * max_steps,
    )  # fmt: skip
    if not sim.success:
        return period_guess
    ys = (sim.state - y_ref - shift) / scale  # section through y_ref + shift
    f = np.asarray(model.vector_field(0.0, jnp.asarray(y_ref), None)) / scale
    if phase < 0:
        g = ys @ (f / np.linalg.norm(f))
    else:
        g = ys[:, phase] * (1.0 if f[phase] >= 0 else -1.0)
    k = np.flatnonzero((g[1:-1] < 0) & (g[2:] >= 0)) + 1  # upward crossings after t = 0
    if k.size == 0:
        return period_guess
    w = -g[k] / (g[k + 1] - g[k])
    t = sim.time[k] + w * (sim.time[k + 1] - sim.time[k])
    y = ys[k] + w[:, None] * (ys[k + 1] - ys[k])
    dist = np.max(np.abs(y), axis=1)
    near = np.flatnonzero(dist <= max(0.1, 2 * np.min(dist)))
    return float(t[near[0]])


def periodic_orbit(
    model,
    y_guess,
    period_guess,
    shift=None,
    phase_index=None,
    transient_periods=10,
    scale=None,
    n_samples=201,
    rtol=1e-10,
    atol=1e-13,
    max_steps=50_000,
    newton_steps=20,
    fallback_periods=None,
):
    """Periodic orbit of an autonomous model whose period is unknown, by shooting.

    The unknowns are the start state ``y0`` and the period ``T``; the equations are
    periodicity ``Φ_T(y0) − y0 − shift = 0`` and one phase condition that pins where on
    the orbit ``y0`` lies. Newton's method (optimistix) solves them with the Jacobian
    from forward-mode autodiff through the diffrax solve (time is rescaled to
    s = t/T ∈ [0, 1], so T is an ordinary parameter). The Floquet multipliers are the
    eigenvalues of ∂Φ_T/∂y0 at the solution; one of them is the trivial 1 along the
    orbit, which :attr:`PeriodicSolution.stable` leaves out.

    Parameters
    ----------
    model : object with ``vector_field(t, y, args)`` not depending on t
    y_guess : array (m,)
        Starting state [SI]; the transient starts here.
    period_guess : float
        Estimate of the period [s] (the transient lasts ``transient_periods`` of it and
        Newton starts from it).
    shift : array (m,), optional
        For a coordinate that advances by a fixed amount per cycle (a crank angle:
        ``shift = (2π, 0, …)``); default zeros. The vector field must be periodic in it;
        the start state is reduced modulo the shift.
    phase_index : int, optional
        Phase condition. None (default): ``y0`` lies on the plane through the transient's
        end state orthogonal to the flow there (always transversal). An index i: ``y0[i]``
        keeps its start value (a Poincaré section ``y[i] = const``; component i must be
        moving there, e.g. a crank angle).
    transient_periods : int
        Transient length in units of ``period_guess`` before Newton (0: start at
        ``y_guess``).
    scale : array (m,), optional
        Typical magnitude per component (default: from the transient's last period).
    n_samples, rtol, atol, max_steps, newton_steps
        As in :func:`periodic_steady_state`.
    fallback_periods : int, optional
        If Newton fails, integrate this many more ``period_guess`` from where the first
        transient ended and try again (default ``max(transient_periods, 10)``; 0: off).

    Returns
    -------
    PeriodicSolution
        ``autonomous=True``; ``period`` is the solved period, ``time`` runs from 0 to it.
    """
    _check_samples(n_samples)
    y_guess = jnp.asarray(y_guess, dtype=float)
    m = y_guess.shape[-1]
    period_guess = float(period_guess)
    if not (np.isfinite(period_guess) and period_guess > 0):
        raise ValueError(f"period_guess must be a positive number of seconds, got {period_guess}")
    shift = np.zeros(m) if shift is None else np.asarray(shift, dtype=float)
    if shift.shape != (m,):
        raise ValueError(f"shift must have shape ({m},), got {shift.shape}")
    if phase_index is not None and not 0 <= int(phase_index) < m:
        raise ValueError(f"phase_index must be in 0..{m - 1} or None, got {phase_index}")
    phase = -1 if phase_index is None else int(phase_index)
    plan = _fallback_plan(transient_periods, fallback_periods)
    y_start = np.asarray(y_guess)
    for attempt, n_tr in enumerate(plan, start=1):
        if n_tr > 0:
            pre = simulate(
                model, jnp.asarray(y_start), n_tr * period_guess, n_samples=16 * n_tr + 1,
                rtol=rtol, atol=atol, max_steps=max_steps * n_tr,
            )  # fmt: skip
            if not pre.success:
                msg = _transient_failed(attempt)
                return _failed(period_guess, n_samples, m, msg, attempt, autonomous=True)
            y_start, last = pre.state[-1], pre.state[-17:]
        else:
            last = y_start[None, :]
        j = np.flatnonzero(shift)
        if j.size:  # reduce the advancing coordinate(s) to the first cycle
            k = np.floor(y_start[j[0]] / shift[j[0]])
            y_start, last = y_start - k * shift, last - k * shift
        sc = _scale_from(last, y_start) if scale is None else np.asarray(scale, dtype=float)
        t_guess = _first_return(
            model, y_start, period_guess, sc, shift, phase, rtol, atol, max_steps
        )
        ts, ys, mults, period, res, ok, iters = periodic_orbit_arrays(
            model, jnp.asarray(y_start), jnp.asarray(t_guess), jnp.asarray(sc),
            jnp.asarray(shift), phase, int(n_samples), rtol, atol, max_steps, newton_steps,
        )  # fmt: skip
        if bool(ok):
            break
    ok = bool(ok)
    msg = _shooting_message(ok, res, plan)
    mults = np.asarray(mults)
    return PeriodicSolution(
        period=float(period),
        time=np.asarray(ts),
        state=np.asarray(ys),
        floquet_multipliers=mults[np.argsort(-np.abs(mults))],
        residual=float(res),
        success=ok,
        message=msg,
        iterations=int(iters),
        attempts=attempt,
        autonomous=True,
        shift=shift if j.size else None,
    )


@stored_jit
def transient_state(
    model, y_guess, period, transient_periods, rtol=1e-9, atol=1e-12, max_steps=50_000
):
    """State after ``transient_periods`` whole periods from ``y_guess`` (and a success flag)."""
    return _transient(model, y_guess, period, transient_periods, rtol, atol, max_steps)
