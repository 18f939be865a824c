"""Exact design sensitivities of a forced periodic steady state (implicit function theorem).

A system ``build(p)`` (parameters p in SI) driven with period ``T(p) = build(p).period``
[s] has the periodic steady state whose state at t = 0 is the root y*(p) of the
shooting residual

    F(y, p) = Φ_{T(p)}(y; p) − y,

Φ_T the flow over one drive period. Differentiating F(y*(p), p) = 0 gives

    dy*/dp = −(∂F/∂y)⁻¹ ∂F/∂p,      ∂F/∂y = M − I

with M the monodromy matrix (its eigenvalues are the Floquet multipliers). This module
makes that the derivative of the fixed point: :func:`steady_state_fixed_point` is a
``jax.custom_jvp`` function whose rule is the formula above, so ``jax.jacfwd``,
``jax.jvp`` and ``jax.grad`` of anything computed from y*(p) never differentiate the
Newton iterations (and do not need the solve to have converged in a particular way).

- :func:`steady_state_fixed_point` — traceable, differentiable y*(p) (with M and a flag).
- :func:`orbit_samples` — the sampled period from a start state, differentiable in
  forward mode (or in reverse mode with ``reverse=True``).
- :func:`metric_sensitivities` — value, Jacobian and log-sensitivities of a cycle metric
  ``metric(system, ts, ys)`` on the steady orbit, as a frozen :class:`MetricSensitivities`.

The flow is integrated in scaled time s = t / T ∈ [0, 1] (the vector field times T), so
a period that depends on p (a drive frequency) is an ordinary parameter of the
integration. :func:`metric_sensitivities` integrates the variational equations with the
orbit as one ODE (``_Tangents``: y' = g, Y' = g_y Y + g_p P, per log-parameter), so the
step control sees the tangents: forward mode through diffrax differentiates the scheme
with the orbit's steps frozen (diffrax stops gradients through the step-size
controller), and where the tangent equation is less smooth than the orbit (the
quasi-steady drag's |v|v at a stroke reversal) its error was 10-100x the orbit's.
The custom rule of :func:`steady_state_fixed_point`, :func:`orbit_samples` and the
Floquet stage use forward mode through diffrax with ``diffrax.ForwardMode()``: the
Jacobians wanted are tall (few inputs: state components and parameters) and forward
mode differentiates the adaptive solve without storing or replaying its steps, whereas
diffrax's default ``RecursiveCheckpointAdjoint`` supports reverse mode only. Reverse
mode (``jax.grad``) still works through the fixed point: the rule forms the Jacobian
dy*/dp in forward mode and returns ``(dy*/dp) · dp``, which is linear in dp and
transposes as a matrix product.

The NaN of the earlier nested-forward-mode calibration (``studies/calibration.py``) was
not reproduced; forward mode through ``periodic_samples`` (optimistix's own implicit
adjoint) is finite on the forced oscillator. Likely sources, avoided here: an inner
shooting that had not converged (optimistix's implicit JVP still solves its linear
system there, and lineax raises on a non-finite solution), a Newton tolerance below the
integration's accuracy, and unscaled states (docs/models.md section 31).

Metrics built from sampled extremes (``max``/``min`` over the samples) have a kink where
the extreme moves from one sample to the next; there the derivative is that of the
current extreme's sample only. Prefer smooth metrics (harmonic amplitudes, cycle means).

Cost per evaluation of :func:`metric_sensitivities`: the Newton solve (chord steps, one
period each, plus one Jacobian), one period with m + n_p tangents (the monodromy and
∂Φ/∂p), one LU factorisation of M − I with one triangular solve per parameter, and one
sampled period with n_p tangents.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr
from jax.flatten_util import ravel_pytree

from wingbeat.analysis.periodic import (
    _root,
    _solve,
    _TimeScaled,
    periodic_steady_state,
)
from wingbeat.analysis.results import CONVERGED, Status
from wingbeat.programs import stored_jit

__all__ = [
    "FixedPoint",
    "FixedPointOptions",
    "MetricSensitivities",
    "floquet_modulus_derivative",
    "metric_sensitivities",
    "orbit_samples",
    "refined_peak",
    "steady_state_fixed_point",
]


class FixedPoint(NamedTuple):
    """Traceable result of :func:`steady_state_fixed_point` (a pytree of arrays).

    Attributes
    ----------
    state : (m,) y*(p), the steady state at t = 0 of the drive period [SI];
        differentiable in p (implicit function theorem).
    monodromy : (m, m) M = ∂Φ_T/∂y at y* [-] (no derivative).
    ok : bool — Newton converged, the state is finite and M − I is regular (no Floquet
        multiplier within ``singular_tolerance`` of 1). Where False, the derivatives of
        ``state`` are NaN.
    residual : max |Φ_T(y*) − y*| / scale [-].
    iterations : Newton (chord) steps taken.
    distance_to_one : min |μ − 1| over the Floquet multipliers μ [-].
    """

    state: jnp.ndarray
    monodromy: jnp.ndarray
    ok: jnp.ndarray
    residual: jnp.ndarray
    iterations: jnp.ndarray
    distance_to_one: jnp.ndarray


@dataclass(frozen=True)
class FixedPointOptions:
    """Solver settings of :func:`steady_state_fixed_point` and :func:`metric_sensitivities`
    (hashable: equal options share one compilation).

    Attributes
    ----------
    rtol, atol : integration tolerances (Tsit5, PID step-size controller) [-, SI]
    max_steps : integrator step limit per period
    newton_steps : chord-Newton step limit
    newton_tolerance : Newton stops when the scaled step is below this [-]; default
        ``100 rtol`` (as :func:`~wingbeat.analysis.periodic.periodic_steady_state`):
        tighter than the integration's accuracy, the step never gets there
    singular_tolerance : the fixed point is not ``ok`` when a Floquet multiplier lies
        within this of 1 [-] (M − I singular: the steady state is not isolated and has no
        derivative)
    """

    rtol: float = 1e-10
    atol: float = 1e-13
    max_steps: int = 50_000
    newton_steps: int = 20
    newton_tolerance: float | None = None
    singular_tolerance: float = 1e-6


def _scaled(system):
    """The system in scaled time s = t/T ∈ [0, 1] (its period T becomes a parameter)."""
    return _TimeScaled(system, jnp.asarray(system.period, dtype=float))


def _period_map(build, settings, y, p, data=None):
    """Φ_T(y; p) over one drive period, and the integration's success flag."""
    sol = _solve(
        _scaled(build(p, data)), y, 0.0, 1.0, diffrax.SaveAt(t1=True), settings.rtol,
        settings.atol, settings.max_steps, diffrax.ForwardMode(),
    )  # fmt: skip
    return sol.ys[-1], sol.result == diffrax.RESULTS.successful


def _residual(build, settings, y, p, data=None):
    return _period_map(build, settings, y, p, data)[0] - y


@functools.partial(jax.custom_jvp, nondiff_argnums=(0, 1))
def _fixed_point(build, settings, p, data, y_start, scale):
    """(y*, M, info) with info = [ok, residual, iterations, min |μ − 1|] as floats.

    ``data``: arrays ``build(p, data)`` reads that are not differentiated (passed as
    arguments, not captured as constants, so one compilation serves every value)."""

    y, root_ok, res, iters = _newton(build, settings, p, data, y_start, scale)
    monodromy, flow_ok = jax.jacfwd(
        lambda y0: _period_map(build, settings, y0, p, data), has_aux=True
    )(y)
    return y, monodromy, _info(settings, y, monodromy, root_ok & flow_ok, res, iters)


def _newton(build, settings, p, data, y_start, scale):
    """Chord-Newton on the shooting residual: (y*, converged, residual, iterations)."""

    def residual(z, _):
        return _residual(build, settings, z * scale, p, data) / scale

    tol = 100 * settings.rtol if settings.newton_tolerance is None else settings.newton_tolerance
    z, root_ok, res, iters = _root(
        residual, y_start / scale, tol / 100, settings.newton_steps,
        final_residual=True, chord=True,
    )  # fmt: skip
    return z * scale, root_ok, res, iters


def _info(settings, y, monodromy, flow_ok, res, iters):
    """[ok, residual, iterations, min |μ − 1|] as floats: ok if converged, finite and
    M − I not singular."""
    dist = jnp.min(jnp.abs(jnp.linalg.eigvals(monodromy) - 1.0))
    ok = (
        flow_ok
        & jnp.all(jnp.isfinite(y))
        & jnp.all(jnp.isfinite(monodromy))
        & (dist > settings.singular_tolerance)
    )
    return jnp.stack([ok.astype(float), res, jnp.asarray(iters, dtype=float), dist])


@_fixed_point.defjvp
def _fixed_point_jvp(build, settings, primals, tangents):
    p, data, y_start, scale = primals
    dp = tangents[0]  # y* depends on neither the start nor Newton's scale; data: not differentiated
    y, monodromy, info = _fixed_point(build, settings, p, data, y_start, scale)
    dy_dp = _state_jacobian(build, settings, y, monodromy, info, p, data)
    return (y, monodromy, info), (dy_dp @ dp, jnp.zeros_like(monodromy), jnp.zeros_like(info))


def _state_jacobian(build, settings, y, monodromy, info, p, data=None):
    """dy*/dp = −(M − I)⁻¹ ∂F/∂p (m, n_p); NaN where the fixed point is not ``ok``."""
    f_p = jax.jacfwd(lambda q: _residual(build, settings, y, q, data))(p)
    eye = jnp.eye(y.shape[0])
    dy_dp = -jnp.linalg.solve(monodromy - eye, f_p)
    return jnp.where(info[0] > 0.5, dy_dp, jnp.nan)


@stored_jit
def _monodromy_derivative(build, settings, y, p, data, dy_dp):
    """(M, dM/dp_k (n_p, m, m)): the monodromy M = ∂Φ_T/∂y at y*(p) and its derivative
    along (dy*/dp_k, e_k) — forward mode over the forward-mode Jacobian of the period map
    (M as that scheme has it, so that the eigenvectors and dM are of one scheme)."""

    def monodromy(yy, q):
        return jax.jacfwd(lambda y0: _period_map(build, settings, y0, q, data)[0])(yy)

    def along(dy, dq):
        return jax.jvp(monodromy, (y, p), (dy, dq))

    eye = jnp.eye(p.shape[0], dtype=dy_dp.dtype)
    return jax.vmap(along, out_axes=(None, 0))(dy_dp.T, eye)


@stored_jit
def _floquet_stage(build, settings, p, data, y_start, scale):
    """(M, dM/dp) for the Floquet modulus's derivative, all of one scheme: the fixed point
    refined at ``settings``, dy*/dp by the custom rule (forward mode through the period
    map) and the monodromy's derivative along it. Mixing in the step-controlled
    first-order tangents of :func:`_metric_core` (another scheme's dy*/dp and M) gave
    hybrid-actuator's d log ρ/d log f as 7.0257 against 7.0375 from differences; of one
    scheme it is 7.0351 (2026-12-24)."""
    y, monodromy, info = _fixed_point(build, settings, p, data, y_start, scale)
    dy_dp = _state_jacobian(build, settings, y, monodromy, info, p, data)
    return _monodromy_derivative(build, settings, y, p, data, dy_dp)


def floquet_modulus_derivative(monodromy, d_monodromy, tie_tolerance=1e-9):
    """Largest Floquet multiplier modulus ρ = max |μ| of a monodromy matrix and its
    derivative (numpy, at a result).

    For a simple eigenvalue μ with right and left eigenvectors v, w,
    ``dμ = wᴴ dM v / (wᴴ v)`` and ``dρ = Re(μ̄ dμ) / |μ|`` (a complex pair shares its
    modulus, so either member gives the same dρ).

    Parameters
    ----------
    monodromy : (m, m) M [-]
    d_monodromy : (n_p, m, m) dM/dp_k [per parameter unit]
    tie_tolerance : two multipliers of the largest modulus that are not a conjugate pair
        (relative to ρ) make ρ a maximum of two smooth functions, which has a kink

    Returns
    -------
    rho : float [-]; d_rho : (n_p,) [per parameter unit], NaN at a kink or where μ is not
    simple (wᴴ v = 0)
    """
    import scipy.linalg

    a = np.asarray(monodromy, dtype=float)
    dm = np.asarray(d_monodromy, dtype=float)
    mu, left, right = scipy.linalg.eig(a, left=True, right=True)
    order = np.argsort(-np.abs(mu))
    i = order[0]
    rho = float(np.abs(mu[i]))
    nan = np.full(dm.shape[0], np.nan)
    if len(mu) > 1:
        j = order[1]
        pair = abs(mu[j] - np.conj(mu[i])) <= tie_tolerance * max(rho, 1e-300) and mu[i].imag != 0
        if not pair and abs(np.abs(mu[j]) - rho) <= tie_tolerance * max(rho, 1e-300):
            return rho, nan
    v, w = right[:, i], left[:, i]
    denom = np.conj(w) @ v
    if rho == 0 or abs(denom) <= 1e-12 * np.linalg.norm(w) * np.linalg.norm(v):
        return rho, nan
    d_mu = np.einsum("i,kij,j->k", np.conj(w), dm, v) / denom
    return rho, np.real(np.conj(mu[i]) * d_mu) / rho


def _default_scale(y):
    mag = jnp.abs(y)
    return jnp.maximum(mag, 1e-3 * jnp.max(mag) + 1e-30)


def steady_state_fixed_point(
    build: Callable,
    params,
    y_start,
    scale=None,
    options: FixedPointOptions = FixedPointOptions(),  # noqa: B008 (frozen, hashable)
) -> FixedPoint:
    """The periodic steady state y*(p) at t = 0, differentiable by the implicit function theorem.

    Solves ``Φ_{T(p)}(y; p) = y`` by chord-Newton from ``y_start`` (no transient: start
    near the orbit, e.g. from :func:`~wingbeat.analysis.periodic.periodic_steady_state`
    or :func:`~wingbeat.analysis.periodic.transient_state`). Traceable and jittable;
    ``jax.jvp``/``jax.jacfwd``/``jax.grad`` with respect to ``params`` use the rule
    ``dy* = −(M − I)⁻¹ (∂F/∂p · dp)``, never the Newton iterations.

    Parameters
    ----------
    build : callable params -> system
        Traceable (e.g. ``eqx.tree_at`` on a base system). The system has
        ``vector_field(t, y, args)`` and ``period`` [s] (which may depend on params).
        Pass the same function object each time to reuse compilations.
    params : pytree of float arrays
        Design parameters [SI].
    y_start : array (m,)
        Newton's start [SI]; no derivative flows through it.
    scale : array (m,), optional
        Typical magnitude per state component [SI] (Newton works on y / scale);
        default ``|y_start|`` floored at 1e-3 of its largest component.
    options : FixedPointOptions
        Integration tolerances, Newton's limits, the singularity threshold.

    Returns
    -------
    FixedPoint
        ``state`` y* [SI] (derivatives NaN where ``ok`` is False), ``monodromy``,
        ``ok``, ``residual``, ``iterations``, ``distance_to_one``.
    """
    flat = jnp.asarray(ravel_pytree(params)[0], dtype=float)
    y_start = jax.lax.stop_gradient(jnp.asarray(y_start, dtype=float))
    scale = _default_scale(y_start) if scale is None else jnp.asarray(scale, dtype=float)
    scale = jax.lax.stop_gradient(scale)
    y, monodromy, info = _fixed_point(_Build(build, params), options, flat, None, y_start, scale)
    return FixedPoint(y, monodromy, info[0] > 0.5, info[1], info[2], info[3])


class _Build:
    """``build`` on the flattened parameters; hashable by the user's function and the
    parameters' structure, so equal calls share one compilation."""

    def __init__(self, build, params):
        flat, self.unravel = ravel_pytree(params)
        self.build = build
        leaves, treedef = jax.tree_util.tree_flatten(params)
        self._key = (build, treedef, tuple(jnp.shape(x) for x in leaves), flat.size)

    def __call__(self, p, data=None):
        q = self.unravel(p)
        return self.build(q) if data is None else self.build(q, data)

    def __hash__(self):
        return hash(self._key)

    def __eq__(self, other):
        return isinstance(other, _Build) and other._key == self._key


def orbit_samples(
    system,
    y0,
    n_samples: int = 201,
    rtol: float = 1e-10,
    atol: float = 1e-13,
    max_steps: int = 50_000,
    reverse: bool = False,
):
    """One drive period from ``y0`` at t = 0, sampled at ``n_samples`` even times.

    Differentiable in the system's arrays and ``y0``: forward mode (``reverse=False``,
    diffrax ``ForwardMode``) or reverse mode (``reverse=True``,
    ``RecursiveCheckpointAdjoint``, for ``jax.grad``). Integrated in scaled time, so the
    samples move with a period that depends on the parameters. Traceable.

    Returns
    -------
    ts : (n_samples,) from 0 to ``system.period`` [s]; ys : (n_samples, m) [SI];
    ok : bool array (integration succeeded, all finite)
    """
    scaled = _scaled(system)
    s = jnp.linspace(0.0, 1.0, int(n_samples))
    adjoint = diffrax.RecursiveCheckpointAdjoint() if reverse else diffrax.ForwardMode()
    sol = _solve(scaled, jnp.asarray(y0, dtype=float), 0.0, 1.0, diffrax.SaveAt(ts=s), rtol,
                 atol, max_steps, adjoint)  # fmt: skip
    ok = (sol.result == diffrax.RESULTS.successful) & jnp.all(jnp.isfinite(sol.ys))
    return s * scaled.period, sol.ys, ok


@dataclass(frozen=True)
class MetricSensitivities(Status):
    """Sensitivities of cycle metrics of a periodic steady state (:func:`metric_sensitivities`).

    Attributes
    ----------
    names, units : parameter names and their SI units (``units`` "" where not given)
    params : (n_p,) parameter values [SI]
    metric_names, metric_units : names and SI units of the metric components
    value : (n_k,) metric values [metric units]
    jacobian : (n_k, n_p) total derivative dmetric/dparams [metric unit / parameter unit]
        (through y*(p) by the implicit function theorem plus the explicit dependence)
    log_sensitivity : (n_k, n_p) ∂ log metric / ∂ log p = (p / metric) · jacobian [-];
        NaN where a metric value is 0
    state : (m,) y* at t = 0 [SI]; state_jacobian : (m, n_p) dy*/dp
    period : drive period [s]; floquet_multipliers : (m,) complex, by modulus
    residual : scaled shooting residual at y* [-]; iterations : chord steps
    success, message : failures (no steady state, M − I singular) give success False,
        NaN values and the reason in ``message``
    floquet_modulus_jacobian : (n_p,) d max|μ| / dp [per parameter unit] when asked for
        (``floquet=True``), else None; NaN where the largest modulus has a kink
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    params: np.ndarray
    metric_names: tuple[str, ...]
    metric_units: tuple[str, ...]
    value: np.ndarray
    jacobian: np.ndarray
    log_sensitivity: np.ndarray
    state: np.ndarray
    state_jacobian: np.ndarray
    period: float
    floquet_multipliers: np.ndarray
    residual: float
    iterations: int
    success: bool
    message: str
    floquet_modulus_jacobian: np.ndarray | None = None

    @classmethod
    def failure(cls, message, *, names, units, params, metric_names, metric_units, n_states,
                period, floquet_multipliers=None, residual=np.nan, iterations=0):  # fmt: skip
        """A failed result: NaN values, derivatives and state, the reason in ``message``
        (``n_states`` m; the multipliers NaN unless given)."""
        n_k, n_p = len(metric_names), len(params)
        mults = floquet_multipliers
        return cls(
            names=tuple(names), units=tuple(units), params=np.asarray(params, dtype=float),
            metric_names=tuple(metric_names), metric_units=tuple(metric_units),
            value=np.full(n_k, np.nan), jacobian=np.full((n_k, n_p), np.nan),
            log_sensitivity=np.full((n_k, n_p), np.nan), state=np.full(n_states, np.nan),
            state_jacobian=np.full((n_states, n_p), np.nan), period=float(period),
            floquet_multipliers=np.full(n_states, np.nan, complex) if mults is None else mults,
            residual=float(residual), iterations=int(iterations), success=False,
            message=message,
        )  # fmt: skip

    def to_xarray(self) -> xr.Dataset:
        """Dataset over ``metric`` × ``parameter`` (and ``state``), units as attributes."""
        coords = {
            "metric": list(self.metric_names),
            "parameter": list(self.names),
            "state": np.arange(len(self.state)),
            "parameter_unit": ("parameter", list(self.units)),
            "metric_unit": ("metric", list(self.metric_units)),
        }
        data = {
            "params": xr.Variable(
                ("parameter",), self.params,
                {"long_name": "parameter value", "units": "SI (see parameter_unit)"},
            ),
            "value": xr.Variable(
                ("metric",), self.value,
                {"long_name": "metric value", "units": "SI (see metric_unit)"},
            ),
            "jacobian": xr.Variable(
                ("metric", "parameter"), self.jacobian,
                {"long_name": "d metric / d parameter", "units": "metric_unit / parameter_unit"},
            ),
            "log_sensitivity": xr.Variable(
                ("metric", "parameter"), self.log_sensitivity,
                {"long_name": "d log metric / d log parameter", "units": "1"},
            ),
            "steady_state": xr.Variable(
                ("state",), self.state, {"long_name": "steady state at t = 0", "units": "SI"}
            ),
            "state_jacobian": xr.Variable(
                ("state", "parameter"), self.state_jacobian,
                {"long_name": "d steady state / d parameter", "units": "SI / parameter_unit"},
            ),
        }  # fmt: skip
        if self.floquet_modulus_jacobian is not None:
            data["floquet_modulus_jacobian"] = xr.Variable(
                ("parameter",), self.floquet_modulus_jacobian,
                {"long_name": "d max |Floquet multiplier| / d parameter",
                 "units": "1 / parameter_unit"},
            )  # fmt: skip
        attrs = {
            **self.status_attrs(),
            "period_s": self.period,
            "residual": self.residual,
            "iterations": self.iterations,
            "max_floquet_multiplier": float(np.max(np.abs(self.floquet_multipliers)))
            if self.success
            else float("nan"),
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)


class _Tangents(eqx.Module):
    """The scaled-time flow with k tangent directions, one augmented ODE:

        y' = g(s, y; p),     Y' = g_y Y + g_p P

    (g = T(p) f(sT(p), y; p), Y (m, k) the state's tangents, P (n_p, k) the parameters'),
    so that the integrator's step control sees the tangents as well as the orbit."""

    build: object = eqx.field(static=True)
    p: jnp.ndarray
    data: object
    directions: jnp.ndarray

    def vector_field(self, s, state, args=None):
        y, tangents = state

        def g(yy, q):
            return _scaled(self.build(q, self.data)).vector_field(s, yy, None)

        def along(dy, dq):
            return jax.jvp(g, (y, self.p), (dy, dq))

        primal, dy_ds = jax.vmap(along, in_axes=(1, 1), out_axes=(None, 1))(
            tangents, self.directions
        )
        return primal, dy_ds


def _max_rms(ratios):
    """The step controller's error norm of (y, Y): the larger of the orbit's RMS and the
    tangents' (neither is averaged away by the other's number of components)."""
    y, tangents = ratios
    return jnp.maximum(jnp.sqrt(jnp.mean(y**2)), jnp.sqrt(jnp.mean(tangents**2)))


def _tangent_flow(build, settings, y0, tangents0, directions, p, data, saveat):
    """The orbit from ``y0`` and its tangents from ``tangents0`` (m, k) along parameter
    directions ``directions`` (n_p, k) over one scaled period, with step control on both
    (error per component ``rtol |·| + atol``; tangents should be in state units, i.e.
    directions scaled to the parameters' magnitudes). Returns (ys, Ys, ok)."""
    model = _Tangents(build, p, data, directions)
    sol = _solve(model, (y0, tangents0), 0.0, 1.0, saveat, settings.rtol, settings.atol,
                 settings.max_steps, diffrax.ForwardMode(), norm=_max_rms)  # fmt: skip
    ys, tangents = sol.ys
    ok = (sol.result == diffrax.RESULTS.successful) & jnp.all(jnp.isfinite(ys))
    return ys, tangents, ok & jnp.all(jnp.isfinite(tangents))


@stored_jit
def _metric_core(build, metric, settings, flat, data, y_start, scale, n_samples):
    """Value and Jacobian of ``metric`` on the steady orbit, dy*/dp, the fixed point and
    the sampling's flag.

    Not forward mode through the integrator: there the steps are those chosen for the
    orbit (diffrax stops gradients through the step-size controller) and the tangents'
    own error is not controlled, which loses accuracy where the tangent equation is less
    smooth than the orbit (the quasi-steady drag's |v|v at stroke reversals). Instead the
    variational equations are integrated with the orbit under one step control
    (:class:`_Tangents`), per log-parameter (directions ``|p_k| e_k``, so the tangents
    are in state units): one pass from y* with Y₀ = [I, 0] for the monodromy M and ∂Φ/∂p,
    dy*/dp = −(M − I)⁻¹ ∂Φ/∂p, and one sampled pass from (y*, dy*/dp) for the samples'
    tangents, which carry the metric's Jacobian by forward mode through ``metric``."""
    y, root_ok, res, iters = _newton(build, settings, flat, data, y_start, scale)
    m, n_p = y.shape[0], flat.shape[0]
    pscale = jnp.where(flat != 0, jnp.abs(flat), 1.0)
    directions = jnp.concatenate([jnp.zeros((n_p, m)), jnp.diag(pscale)], axis=1)
    start = jnp.concatenate([jnp.eye(m), jnp.zeros((m, n_p))], axis=1)
    _, ends, flow_ok = _tangent_flow(build, settings, y, start, directions, flat, data,
                                     diffrax.SaveAt(t1=True))  # fmt: skip
    monodromy, phi_p = ends[-1][:, :m], ends[-1][:, m:]
    info = _info(settings, y, monodromy, root_ok & flow_ok, res, iters)
    dy_dlog = -jnp.linalg.solve(monodromy - jnp.eye(m), phi_p)
    s = jnp.linspace(0.0, 1.0, int(n_samples))
    ys, samples, samp_ok = _tangent_flow(build, settings, y, dy_dlog, jnp.diag(pscale), flat,
                                         data, diffrax.SaveAt(ts=s))  # fmt: skip

    def of(q, yy):
        system = build(q, data)
        return jnp.atleast_1d(jnp.asarray(metric(system, s * system.period, yy), dtype=float))

    def along(dq, dys):
        return jax.jvp(of, (flat, ys), (dq, dys))

    value, d_value = jax.vmap(along, in_axes=(1, 2), out_axes=(None, 1))(jnp.diag(pscale), samples)
    ok = info[0] > 0.5
    jac = jnp.where(ok, d_value / pscale, jnp.nan)
    dy_dp = jnp.where(ok, dy_dlog / pscale, jnp.nan)
    return value, jac, dy_dp, (y, monodromy, info), samp_ok


def _names(params, names, n):
    if names is not None:
        names = tuple(str(s) for s in names)
    elif isinstance(params, dict) and all(np.size(v) == 1 for v in params.values()):
        names = tuple(str(s) for s in sorted(params))  # jax flattens a dict by sorted key
    else:
        names = tuple(f"p{i}" for i in range(n))
    if len(names) != n:
        raise ValueError(f"names: {len(names)} given for {n} parameters")
    return names


def _units(units, names, what):
    if units is None:
        return ("",) * len(names)
    if isinstance(units, dict):
        return tuple(str(units.get(n, "")) for n in names)
    units = tuple(str(u) for u in units)
    if len(units) != len(names):
        raise ValueError(f"{what}: {len(units)} given for {len(names)} entries")
    return units


def metric_sensitivities(
    build: Callable,
    params,
    metric: Callable,
    y_guess,
    *,
    names: Sequence[str] | None = None,
    units=None,
    metric_names: Sequence[str] | None = None,
    metric_units=None,
    transient_periods: int = 20,
    n_samples: int = 201,
    options: FixedPointOptions = FixedPointOptions(),  # noqa: B008 (frozen, hashable)
    data=None,
    derivative_options: FixedPointOptions | None = None,
    floquet: bool = False,
    floquet_options: FixedPointOptions | None = None,
) -> MetricSensitivities:
    """Value and exact derivatives of a cycle metric of the periodic steady state.

    The steady orbit of ``build(params)`` is found by
    :func:`~wingbeat.analysis.periodic.periodic_steady_state` (transient from ``y_guess``,
    then shooting), refined by chord-Newton on the scaled-time flow, and sampled over one
    period from y*(p). The derivatives: one pass of the orbit with m + n_p tangents
    under one step control gives M and ∂Φ/∂p, the implicit function theorem
    dy*/dp = −(M − I)⁻¹ ∂Φ/∂p, a sampled pass with n_p tangents from dy*/dp gives the
    samples' derivatives, and forward mode through ``metric(build(p), ts(p), ys)`` (the
    system's parameters, the sample times through the period) the metric's Jacobian.

    Parameters
    ----------
    build : callable params -> system
        Traceable; ``system.period`` [s] may depend on params.
    params : dict of name -> float, or 1-D array
        Parameter values [SI]; ``build`` receives the same structure (as arrays).
    metric : callable (system, ts, ys) -> scalar or 1-D array
        Jittable metric of one sampled period: ``ts`` (n,) [s] from 0 to T, ``ys``
        (n, m) [SI] (the last sample is the period's end, equal to the first).
    y_guess : array (m,)
        Start of the transient [SI].
    names : parameter names (default: a dict's keys in sorted order, the order in which
        jax flattens it and the order of the result's axes; else p0, p1, …)
    units, metric_units : SI unit strings (sequence, or dict by name), for the result
    metric_names : names of the metric components (default m0, m1, …)
    transient_periods, n_samples : as in ``periodic_steady_state`` (``n_samples``
        samples of the steady period go to ``metric``)
    options : FixedPointOptions
        Of the transient and the first shooting solve (as
        :func:`~wingbeat.analysis.periodic.periodic_steady_state`'s)
    derivative_options : FixedPointOptions, optional
        Of the fixed point refined from there, the sampled period and their derivatives
        (default ``options``). The tangents are integrated with the orbit under one step
        control (the larger of the orbit's and the tangents' error norms), so they are
        as accurate as the orbit at the same tolerance (docs/models.md section 32)
    floquet : also the derivative of the largest Floquet multiplier modulus
        (``floquet_modulus_jacobian``): the monodromy differentiated along
        (dy*/dp, e_k), second-order forward mode through the period map — one more
        compiled program, whose cost grows with the number of states. Its steps are the
        orbit's and its tangents' error is not controlled
    floquet_options : FixedPointOptions, optional
        Of that second-order stage (default: as the derivatives'); tighter tolerances
        buy its accuracy at the cost of steps, not of a compilation
    data : pytree of arrays, optional
        Then the system is ``build(params, data)``: arrays it reads that are **not**
        differentiated (their tangents are dropped), passed to the compiled program as
        arguments, so a second call with other ``data`` of the same shapes (and an equal
        ``build``) reuses the compilation.

    Returns
    -------
    MetricSensitivities
        ``success`` False (NaN values, reason in ``message``) if the steady state was
        not found, M − I is singular (a Floquet multiplier at 1) or the result is not
        finite.
    """
    flat, _ = ravel_pytree(params)
    flat = np.asarray(flat, dtype=float)
    pnames = _names(params, names, flat.size)
    punits = _units(units, pnames, "units")
    y_guess = jnp.asarray(y_guess, dtype=float)
    m = y_guess.shape[-1]
    system0 = _Build(build, params)(jnp.asarray(flat), data)
    period = float(system0.period)

    def failed(message, n_k=None, mult=None, res=np.nan, iters=0):
        n_k = len(metric_names) if metric_names is not None else (n_k or 1)
        mnames = _metric_names(metric_names, n_k)
        return MetricSensitivities.failure(
            message, names=pnames, units=punits, params=flat, metric_names=mnames,
            metric_units=_units(metric_units, mnames, "metric_units"), n_states=m,
            period=period, floquet_multipliers=mult, residual=res, iterations=iters,
        )  # fmt: skip

    pre = periodic_steady_state(
        system0, y_guess, transient_periods=transient_periods, n_samples=int(n_samples),
        rtol=options.rtol, atol=options.atol, max_steps=options.max_steps,
        newton_steps=options.newton_steps,
    )  # fmt: skip
    if not pre.success:
        mults = np.asarray(pre.floquet_multipliers)
        if np.all(np.isfinite(mults)) and np.min(np.abs(mults - 1.0)) <= options.singular_tolerance:
            # every start near a continuum of periodic orbits: Newton's Jacobian M − I
            # is singular, which is why the shooting failed
            return failed(f"no steady state: {singular_message(mults)}", mult=mults)
        return failed(f"no steady state: {pre.message}")
    y_start = jnp.asarray(pre.state[0])
    # Newton's scale: each component's magnitude over the orbit (floored), not at t = 0
    scale = _default_scale(jnp.max(jnp.abs(jnp.asarray(pre.state)), axis=0))
    settings = options if derivative_options is None else derivative_options
    value, jac, dy_dp, fp, samp_ok = _metric_core(
        _Build(build, params), metric, settings, jnp.asarray(flat), data, y_start, scale,
        int(n_samples),
    )  # fmt: skip
    y_star, monodromy, info = fp
    mults = np.asarray(jnp.linalg.eigvals(monodromy))
    mults = mults[np.argsort(-np.abs(mults))]
    value, jac = np.asarray(value), np.asarray(jac)
    ok, res, iters, dist = (float(v) for v in np.asarray(info))
    if not ok:
        if not np.all(np.isfinite(mults)) or dist > options.singular_tolerance:
            msg = f"shooting did not converge on the scaled-time flow (residual {res:.2e})"
        else:
            msg = singular_message(mults)
        return failed(msg, value.size, mults, res, iters)
    if not bool(samp_ok):
        return failed("sampling the steady period failed (step limit or non-finite state)",
                      value.size, mults, res, iters)  # fmt: skip
    if not (np.all(np.isfinite(value)) and np.all(np.isfinite(jac))):
        return failed("the metric or its derivative is not finite at the steady state",
                      value.size, mults, res, iters)  # fmt: skip
    d_rho = None
    if floquet:
        second = settings if floquet_options is None else floquet_options
        mono, d_mono = _floquet_stage(_Build(build, params), second, jnp.asarray(flat), data,
                                      jnp.asarray(y_star), scale)  # fmt: skip
        _, d_rho = floquet_modulus_derivative(mono, d_mono)
    mnames = _metric_names(metric_names, value.size)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_s = np.where(value[:, None] != 0, jac * flat[None, :] / value[:, None], np.nan)
    return MetricSensitivities(
        names=pnames, units=punits, params=flat, metric_names=mnames,
        metric_units=_units(metric_units, mnames, "metric_units"), value=value, jacobian=jac,
        log_sensitivity=log_s, state=np.asarray(y_star), state_jacobian=np.asarray(dy_dp),
        period=period, floquet_multipliers=mults, residual=res, iterations=int(iters),
        success=True, message=CONVERGED, floquet_modulus_jacobian=d_rho,
    )  # fmt: skip


def _metric_names(metric_names, n_k):
    if metric_names is None:
        return tuple(f"m{i}" for i in range(n_k))
    names = tuple(str(s) for s in metric_names)
    if len(names) != n_k:
        raise ValueError(f"metric_names: {len(names)} given for a metric of {n_k} components")
    return names


def singular_message(mults) -> str:
    """Why a steady state has no derivative: the Floquet multiplier nearest 1 and its
    distance (``mults``: complex multipliers [-])."""
    dist = np.abs(mults - 1.0)
    near = mults[np.argmin(dist)]
    return (
        f"M − I is singular: Floquet multiplier {near:.8g} within {np.min(dist):.1e} of 1 "
        "(the steady state is not isolated; it has no derivative in the parameters)"
    )


def refined_peak(x):
    """Largest value of a periodic sampled signal (give it without the repeated last
    sample), refined by the parabola through the largest sample and its two neighbours
    (traceable). The bare sampled maximum has a kink wherever two samples tie; the refined
    one follows the signal's true extreme to the interpolation's accuracy."""
    i = jnp.argmax(x)
    n = x.shape[0]
    a, b, c = x[(i - 1) % n], x[i], x[(i + 1) % n]
    curv = 2.0 * b - a - c
    return b + jnp.where(curv > 0, (a - c) ** 2 / (8.0 * jnp.where(curv > 0, curv, 1.0)), 0.0)
