"""Periodic orbits of autonomous systems (unknown period) on CVODES, for any :class:`OdeEquations`.

:func:`periodic_orbit` finds a limit cycle of ``ẏ = f(y, p)`` (no explicit time): the
unknowns are the start state ``y₀`` and the period ``T``, the equations

- periodicity ``Ψ(y₀, T) − y₀ − s = 0``, with ``Ψ`` the flow over one period and ``s``
  the ``shift`` of a coordinate that advances by a whole turn each cycle (a crank angle:
  ``s = (2π, 0, …)``; ``f`` must be periodic in it);
- one phase condition pinning where on the orbit ``y₀`` lies: the section
  ``y₀[i] = y_ref[i]`` (``phase_index = i``; component i must move there, e.g. a crank
  angle) or the plane through ``y_ref`` orthogonal to the flow there (default).

Derivatives (docs/models.md). :meth:`OdeEquations.flow` integrates
``dx/dτ = T f(x, p)`` on the normalised time ``τ ∈ [0, 1]`` with ``T`` a parameter, so
``Ψ(y₀, T) = x(1)``. ``∂Ψ/∂y₀`` is the monodromy matrix ``M = Φ(1)`` of the variational
equations ``dΦ/dτ = T (∂f/∂y) Φ``, ``Φ(0) = I``. ``S(τ) = ∂x/∂T`` obeys
``dS/dτ = f(x) + T (∂f/∂y) S``, ``S(0) = 0``, whose solution is ``S(τ) = τ f(x(τ))``
(differentiate: ``f + τ (∂f/∂y) T f``), so ``∂Ψ/∂T = f(x(1))`` — the scaled field at the
end point divided by ``T``, in the system's own time units; no extra integration. (This
holds because ``f`` does not depend on time; :func:`periodic_orbit` refuses equations that
do.) Newton's step solves, in scaled units (``D = diag(scale)``),

``[D⁻¹(M − I)D   D⁻¹ f(Ψ) T_ref] [Δu]     [D⁻¹(Ψ − y₀ − s)]``
``[     cᵀ              0     ] [Δv] = − [      phase    ]``,

``y₀ += D Δu``, ``T += T_ref Δv``, with ``c`` the phase condition's normal (scaled). The
Jacobian is reused while the residual falls by 4× a step (a chord step costs one plain
period), as :func:`~wingbeat.engine.solve.periodic_steady_state` does; once the residual is
below the tolerance, one more step on a Jacobian taken there polishes the solution (the
tolerance is the flow's error floor, well above the error a last step leaves). Newton
starts from the first return of the transient's end to the phase section (its basin in
the period is narrow: from a rough guess it readily finds 2T).

Floquet multipliers: the eigenvalues of ``M`` at the solution. One is the trivial 1 of
the phase direction (``M f(y₀) = f(y₀)``); it is identified as the eigenvalue whose
eigenvector is most nearly parallel to ``f(y₀)`` (:attr:`AutonomousOrbit.trivial_index`)
and left out of the stability verdict. The product of the others is also computed by
Liouville's formula, ``exp ∮ tr(∂f/∂y) dt`` (one more integration), which stays accurate
when a multiplier is far below the eigenvalue route's resolution (about ``rtol · ‖M‖``):
for a two-state orbit (a crank drive) it *is* the non-trivial multiplier.

Failures (CVODES stopping, Newton not converging, a period that is not positive, a
non-finite state) are results with ``success = False`` and the reason, never exceptions;
bad arguments raise ``ValueError``. The inputs are never modified and ride with the result.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from wingbeat.engine.ode import IntegratorSettings, OdeEquations
from wingbeat.engine.ode import run_integrator as _integrate
from wingbeat.engine.solve import Orbit

__all__ = ["AutonomousOrbit", "periodic_orbit"]

CONVERGED = "converged"
_SINGULAR = (
    "shooting failed (singular Jacobian: the phase condition is not transversal, "
    "or a second multiplier is exactly 1)"
)
_PER_PERIOD = 64  # samples per guessed period in the first-return search


@dataclass(frozen=True)
class AutonomousOrbit(Orbit):
    """A periodic orbit of an autonomous system (an :class:`~wingbeat.engine.solve.Orbit`
    with ``autonomous = True``; ``period`` is the solved period [s]).

    Additional attributes
    ---------------------
    shift : (m,) ``y(T) − y(0)`` [SI] (zeros without an advancing coordinate)
    phase_index : the section ``y₀[i] = y_ref[i]``, or None (the plane orthogonal to the flow)
    trivial_index : position of the trivial multiplier in ``floquet_multipliers`` (−1 if
        not computed)
    liouville_exponent : ``∮ tr(∂f/∂y) dt`` over the orbit [-]; ``exp`` of it is the
        product of the non-trivial multipliers (NaN if that integration failed)
    period_guess : the input period estimate [s]; period_start : where Newton started [s]
    """

    shift: np.ndarray | None = None
    phase_index: int | None = None
    trivial_index: int = -1
    liouville_exponent: float = float("nan")
    period_guess: float = float("nan")
    period_start: float = float("nan")

    @property
    def trivial_multiplier(self) -> complex:
        """The multiplier of the phase direction (1 up to the integration error) [-]."""
        if self.trivial_index < 0:
            return complex("nan")
        return complex(np.asarray(self.floquet_multipliers)[self.trivial_index])

    @property
    def liouville_multiplier(self) -> float:
        """``exp ∮ tr(∂f/∂y) dt``: the product of the non-trivial multipliers [-]."""
        return math.exp(self.liouville_exponent) if np.isfinite(self.liouville_exponent) \
            else float("nan")  # fmt: skip

    @property
    def nontrivial_multipliers(self) -> np.ndarray:
        """The multipliers that decide stability, sorted by modulus, largest first: the
        eigenvalues without the trivial one; for a two-state orbit the one non-trivial
        multiplier by Liouville's formula (accurate however small it is)."""
        m = np.asarray(self.floquet_multipliers)
        if m.size == 0 or self.trivial_index < 0:
            return m
        if m.size == 2 and np.isfinite(self.liouville_exponent):
            return np.array([self.liouville_multiplier + 0j])
        return np.delete(m, self.trivial_index)

    @property
    def stable(self) -> bool:
        """True if every non-trivial multiplier has modulus < 1."""
        m = self.nontrivial_multipliers
        return bool(self.success and (m.size == 0 or np.max(np.abs(m)) < 1.0))

    @property
    def max_multiplier(self) -> float:
        """Largest non-trivial multiplier modulus [-]."""
        m = self.nontrivial_multipliers
        return float(np.max(np.abs(m))) if m.size else 0.0

    @property
    def frequency(self) -> float:
        """``1 / period`` [Hz] (NaN if the orbit was not found)."""
        return 1.0 / self.period if self.success and self.period > 0 else float("nan")


# ----------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------
def _liouville_flow(eq: OdeEquations, settings: IntegratorSettings) -> ca.Function:
    """CVODES over one period of ``(x, ℓ)``, ``dℓ/dτ = T tr(∂f/∂y)`` (cached on ``eq``)."""

    def build():
        tau, T, ell = ca.SX.sym("tau"), ca.SX.sym("T"), ca.SX.sym("ell")
        f = ca.substitute(eq.ydot, eq.t, tau * T)
        div = ca.trace(ca.jacobian(f, eq.y))
        dae = {"x": ca.vertcat(eq.y, ell), "p": ca.vertcat(eq.p, T), "t": tau,
               "ode": T * ca.vertcat(f, div)}  # fmt: skip
        return ca.integrator("liouville", "cvodes", dae, 0.0, [1.0], settings.options())

    return eq.memo(("orbit.liouville", settings), build)


def _scale_from(samples, y_ref):
    """Per-component magnitude for Newton's units: the larger of the excursion from
    ``y_ref`` over ``samples`` and ``|y_ref|``, floored at 1e-3 of the largest."""
    mag = np.maximum(np.max(np.abs(samples - y_ref), axis=0), np.abs(y_ref))
    return np.maximum(mag, 1e-3 * np.max(mag) + 1e-30)


def _reduce(y, shift):
    """``y`` minus the whole turns of its first advancing coordinate, and that multiple."""
    j = np.flatnonzero(shift)
    if not j.size:
        return 0.0
    return float(np.floor(y[j[0]] / shift[j[0]]))


def _first_return(eq, y_ref, period_guess, pv, scale, shift, normal, settings):
    """The time at which the trajectory from ``y_ref`` first crosses the phase section
    through ``y_ref + shift`` in the flow's direction, nearest to it, within three
    ``period_guess`` (linear interpolation between 64 samples a guessed period); None if
    it does not. Newton's basin in the period is narrow (it readily converges to 2T from
    a rough guess), so Newton starts from this time."""
    n = 3 * _PER_PERIOD
    F = eq.flow(tuple(np.linspace(0.0, 3.0, n + 1)[1:]), False, settings)
    out, _ = _integrate(F, y_ref, np.concatenate([pv, [period_guess]]))
    if out is None:
        return None
    ys = (np.vstack([y_ref, out.T]) - y_ref - shift) / scale
    g = ys @ normal
    k = np.flatnonzero((g[1:-1] < 0) & (g[2:] >= 0)) + 1  # upward crossings after t = 0
    if k.size == 0:
        return None
    w = -g[k] / (g[k + 1] - g[k])
    times = np.linspace(0.0, 3.0 * period_guess, n + 1)
    t = times[k] + w * (times[k + 1] - times[k])
    y = ys[k] + w[:, None] * (ys[k + 1] - ys[k])
    dist = np.max(np.abs(y), axis=1)
    near = np.flatnonzero(dist <= max(0.1, 2 * np.min(dist)))
    return float(t[near[0]])


def _trivial(mono, f0, scale):
    """Index of the eigenvalue of ``mono`` whose eigenvector is most nearly parallel to
    ``f0`` (both in scaled coordinates), with the eigenvalues."""
    Ms = mono * scale[None, :] / scale[:, None]
    vals, vecs = np.linalg.eig(Ms)
    fs = f0 / scale
    nf = np.linalg.norm(fs)
    if not (np.all(np.isfinite(vals)) and nf > 0):
        return vals, -1
    align = np.abs(vecs.conj().T @ (fs / nf)) / np.linalg.norm(vecs, axis=0)
    return vals, int(np.argmax(align))


def _jacobian(var, eq, y0, T, p, scale, normal, t_ref):
    """Newton's matrix at ``(y0, T)`` in scaled units (see the module docstring), or
    (None, reason): ``[D⁻¹(M − I)D, D⁻¹ f(Ψ) T_ref; cᵀ, 0]``."""
    m = eq.n_states
    x0 = np.concatenate([y0, np.eye(m).ravel(order="F")])
    out, why = _integrate(var, x0, np.concatenate([p, [T]]))
    if out is None:
        return None, why
    mono = out[m:, -1].reshape((m, m), order="F")
    f_end = np.asarray(eq.rhs(0.0, out[:m, -1], p)).ravel()
    A = np.zeros((m + 1, m + 1))
    A[:m, :m] = mono * scale[None, :] / scale[:, None] - np.eye(m)
    A[:m, m] = f_end / scale * t_ref
    A[m, :m] = normal
    return A, ""


def _check(eq, y, p, period_guess, shift, phase_index, n_samples):
    if ca.depends_on(eq.ydot, eq.t):
        raise ValueError("periodic_orbit is for autonomous equations: ẏ depends on time "
                         "(use periodic_steady_state for a forced system)")  # fmt: skip
    y = np.asarray(y, dtype=float).reshape(-1)
    p = np.asarray(p, dtype=float).reshape(-1)
    m = eq.n_states
    if y.size != m:
        raise ValueError(f"the state has {m} components, got {y.size}")
    if p.size != eq.n_parameters:
        raise ValueError(f"the model has {eq.n_parameters} parameters, got {p.size}")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(p))):
        raise ValueError("the initial state and the parameters must be finite")
    if not (np.isfinite(period_guess) and period_guess > 0):
        raise ValueError(f"period_guess must be a finite time > 0 [s], got {period_guess}")
    shift = np.zeros(m) if shift is None else np.asarray(shift, dtype=float).reshape(-1)
    if shift.shape != (m,) or not np.all(np.isfinite(shift)):
        raise ValueError(f"shift must be {m} finite numbers, got {shift}")
    if phase_index is not None and not 0 <= int(phase_index) < m:
        raise ValueError(f"phase_index must be in 0..{m - 1} or None, got {phase_index}")
    if int(n_samples) < 2:
        raise ValueError(f"n_samples must be at least 2, got {n_samples}")
    return y, p, shift


# ----------------------------------------------------------------------------------------
# the solver
# ----------------------------------------------------------------------------------------
def periodic_orbit(
    eq: OdeEquations,
    period_guess: float,
    p,
    y_guess,
    shift=None,
    phase_index: int | None = None,
    transient_periods: int = 10,
    n_samples: int = 201,
    settings: IntegratorSettings | None = None,
    newton_steps: int = 20,
    tol: float | None = None,
    scale=None,
) -> AutonomousOrbit:
    """A periodic orbit of the autonomous equations ``eq``, its period unknown.

    Parameters
    ----------
    eq : the structure's equations (``ẏ`` must not depend on ``t``)
    period_guess : estimate of the period [s], > 0 (the transient lasts
        ``transient_periods`` of it; Newton starts from the first return to the phase
        section, or from it if there is none)
    p : (n_p,) parameter values [SI]
    y_guess : (m,) start of the transient [SI]
    shift : (m,) ``y(T) − y(0)`` [SI] for a coordinate advancing by a whole turn each
        cycle (default zeros); the start state is reduced by whole shifts
    phase_index : phase condition: None (default) the plane through the transient's end
        orthogonal to the flow there; i: the section ``y₀[i] = `` its value at the end of
        the transient
    transient_periods : guessed periods integrated before Newton (0: Newton from
        ``y_guess``, a warm start)
    n_samples : samples of the orbit over one period, both ends included (≥ 2)
    settings : CVODES tolerances
    newton_steps : at most this many Newton steps
    tol : converged when ``max |Ψ − y₀ − shift| / scale`` is below it (default
        ``1000 · rtol``, the one-period flow's own error, as in
        :func:`~wingbeat.engine.solve.periodic_steady_state`)
    scale : (m,) typical magnitude per component [SI] (default: from the transient's last
        guessed period, floored at 1e-3 of the largest)

    Returns
    -------
    AutonomousOrbit
        ``time`` runs from 0 to the solved ``period``; ``state[-1] = state[0] + shift``.
    """
    settings = settings or IntegratorSettings()
    period_guess = float(period_guess)
    y_guess, p, shift = _check(eq, y_guess, p, period_guess, shift, phase_index, n_samples)
    tol = 1e3 * settings.rtol if tol is None else float(tol)
    m, n_tr = eq.n_states, int(transient_periods)
    timings: dict = {}
    book = {"iters": 0, "jacs": 0, "period": period_guess, "start": float("nan")}

    def failed(msg):
        T = book["period"] if np.isfinite(book["period"]) else period_guess
        return AutonomousOrbit(
            period=float(T), time=np.linspace(0.0, T, int(n_samples)),
            state=np.full((int(n_samples), m), np.nan),
            floquet_multipliers=np.full(m, np.nan + 0j), monodromy=np.full((m, m), np.nan),
            residual=float("nan"), success=False, message=msg, iterations=book["iters"],
            jacobians=book["jacs"], state_names=eq.state_names, y_guess=y_guess,
            parameters=p, settings=settings, transient_periods=n_tr, timings=timings,
            autonomous=True, shift=shift, phase_index=phase_index, period_guess=period_guess,
            period_start=book["start"],
        )  # fmt: skip

    # 1. transient; its last guessed period sets Newton's scale
    t0 = time.perf_counter()
    y = y_guess
    pT = np.concatenate([p, [period_guess]])
    if n_tr > 1:
        out, why = _integrate(eq.flow((float(n_tr - 1),), False, settings), y, pT)
        if out is None:
            return failed(f"transient {why}")
        y = out[:, -1]
    last, why = _integrate(eq.flow(tuple(np.linspace(0.0, 1.0, 17)[1:]), False, settings), y, pT)
    if last is None:
        return failed(f"transient {why}")
    samples = np.vstack([y, last.T])
    if n_tr >= 1:
        y = last[:, -1]
    k = _reduce(y, shift)
    y_ref = y - k * shift
    samples = samples - k * shift
    sc = _scale_from(samples, y_ref) if scale is None else np.asarray(scale, dtype=float)
    if sc.shape != (m,) or not np.all(sc > 0):
        raise ValueError(f"scale must be {m} positive numbers, got {sc}")
    f_ref = np.asarray(eq.rhs(0.0, y_ref, p)).ravel()
    if phase_index is None:
        normal = f_ref / sc
        if not (np.all(np.isfinite(normal)) and np.linalg.norm(normal) > 0):
            return failed("the flow vanishes at the end of the transient (an equilibrium): "
                          "no phase plane")  # fmt: skip
        normal = normal / np.linalg.norm(normal)
    else:
        normal = np.zeros(m)
        normal[int(phase_index)] = 1.0 if f_ref[int(phase_index)] >= 0 else -1.0
    timings["transient"] = time.perf_counter() - t0

    # 2. the period Newton starts from: the first return to the phase section
    t0 = time.perf_counter()
    T = _first_return(eq, y_ref, period_guess, p, sc, shift, normal, settings) or period_guess
    book["period"] = book["start"] = T
    t_ref = T
    timings["first_return"] = time.perf_counter() - t0

    # 3. Newton on (y0, T), Jacobian reused while it contracts fast
    t0 = time.perf_counter()
    one = eq.flow((1.0,), False, settings)
    var = eq.flow((1.0,), True, settings)
    eye = np.eye(m).ravel(order="F")
    y0, A, prev = y_ref.copy(), None, np.inf

    def jacobian_here(y0, T):
        """Newton's matrix at ``(y0, T)``, or ``(None, the failed result)``."""
        A, why = _jacobian(var, eq, y0, T, p, sc, normal, t_ref)
        if A is None:
            timings["newton"] = time.perf_counter() - t0
            return None, failed(f"shooting {why}")
        book["jacs"] += 1
        return A, None

    def step(A, r, phase):
        """Newton's step for residual ``(r, phase)``, or ``(None, the failed result)``."""
        try:
            return np.linalg.solve(A, -np.concatenate([r, [phase]])), None
        except np.linalg.LinAlgError:
            timings["newton"] = time.perf_counter() - t0
            return None, failed(_SINGULAR)

    while True:
        pT = np.concatenate([p, [T]])
        out, why = _integrate(one, y0, pT)
        if out is None:
            timings["newton"] = time.perf_counter() - t0
            return failed(f"shooting {why}")
        end = out[:, -1]
        r = (end - y0 - shift) / sc
        phase = float(normal @ ((y0 - y_ref) / sc))
        res = float(np.max(np.abs(r)))
        if res < tol and abs(phase) < tol:
            break
        if book["iters"] >= newton_steps:
            timings["newton"] = time.perf_counter() - t0
            return failed(f"shooting did not converge (residual {res:.2e} after "
                          f"{book['iters']} Newton steps)")  # fmt: skip
        if A is None or res > 0.25 * prev:
            A, failure = jacobian_here(y0, T)
            if A is None:
                return failure
        dz, failure = step(A, r, phase)
        if dz is None:
            return failure
        y0 = y0 + dz[:m] * sc
        T = T + dz[m] * t_ref
        book["period"] = T
        prev = res
        book["iters"] += 1
        if not (np.isfinite(T) and T > 0 and np.all(np.isfinite(y0))):
            timings["newton"] = time.perf_counter() - t0
            return failed(f"shooting diverged (period {T:.3g} s)")
    # one more Newton step from the converged point, on a Jacobian taken there: the test
    # above accepts a residual up to tol (and a warm start, or the first return after a
    # long transient, may pass it with a period interpolated between samples); the step
    # removes nearly all of it (the closed forms at rtol 1e-10: period error 2e-8 → 4e-11;
    # the apparatus at rtol 1e-9, converged by its transient: 2e-7 → 3e-10)
    A, failure = jacobian_here(y0, T)
    if A is None:
        return failure
    dz, failure = step(A, r, phase)
    if dz is None:
        return failure
    y0, T = y0 + dz[:m] * sc, T + dz[m] * t_ref
    timings["newton"] = time.perf_counter() - t0

    # 4. the sampled orbit, the monodromy and Liouville's exponent at the solution
    t0 = time.perf_counter()
    pT = np.concatenate([p, [T]])
    grid = tuple(np.linspace(0.0, 1.0, int(n_samples))[1:])
    out, why = _integrate(eq.flow(grid, True, settings), np.concatenate([y0, eye]), pT)
    if out is None:
        return failed(f"sampling {why}")
    states = np.vstack([y0, out[:m].T])
    mono = out[m:, -1].reshape((m, m), order="F")
    res = float(np.max(np.abs(states[-1] - y0 - shift) / sc))
    lv, why = _integrate(_liouville_flow(eq, settings), np.concatenate([y0, [0.0]]), pT)
    liouville = float(lv[m, -1]) if lv is not None else float("nan")
    f0 = np.asarray(eq.rhs(0.0, y0, p)).ravel()
    vals, trivial = _trivial(mono, f0, sc)
    order = np.argsort(-np.abs(vals), kind="stable")
    vals = vals[order]
    trivial = int(np.flatnonzero(order == trivial)[0]) if trivial >= 0 else -1
    timings["samples"] = time.perf_counter() - t0
    ok = res < 10 * tol
    return AutonomousOrbit(
        period=float(T), time=np.linspace(0.0, T, int(n_samples)), state=states,
        floquet_multipliers=vals, monodromy=mono, residual=res, success=ok,
        message=CONVERGED if ok else f"the sampled period does not close (residual {res:.2e})",
        iterations=book["iters"], jacobians=book["jacs"] + 1, state_names=eq.state_names,
        y_guess=y_guess, parameters=p, settings=settings, transient_periods=n_tr,
        timings=timings, autonomous=True, shift=shift, phase_index=phase_index,
        trivial_index=trivial, liouville_exponent=liouville, period_guess=period_guess,
        period_start=book["start"],
    )  # fmt: skip
