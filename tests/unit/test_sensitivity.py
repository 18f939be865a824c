"""IFT sensitivities of a periodic steady state (``analysis/sensitivity.py``).

On the small systems of ``test_periodic.py``: a forced linear oscillator
``m ẍ + c ẋ + k x = F sin(ω t)`` has the steady amplitude
``A = F / √((k − m ω²)² + (c ω)²)`` and the steady state at t = 0
``x0 = −F c ω / D``, ``v0 = F ω (k − m ω²) / D`` (D the squared denominator), whose
derivatives in k, c and ω (ω also sets the period) are exact; a damped Duffing
oscillator is checked against central differences of the full steady-state solve.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from test_periodic import Duffing, Oscillator  # the small systems of the shooting tests

from wingbeat.analysis.periodic import periodic_steady_state
from wingbeat.analysis.sensitivity import (
    FixedPointOptions,
    metric_sensitivities,
    orbit_samples,
    steady_state_fixed_point,
)

M, F = 1.0, 0.5
OSC_P = {"k": 4.0, "c": 0.3, "omega": 2 * np.pi * 0.5}


def build_osc(p):
    f = jnp.asarray
    return Oscillator(f(M), f(p["c"]), f(p["k"]), f(F), f(p["omega"]))


def closed_form(p):
    """(A, x0, v0) of the steady state, differentiable by jax (it is a formula)."""
    k, c, w = p["k"], p["c"], p["omega"]
    d = (k - M * w**2) ** 2 + (c * w) ** 2
    return jnp.stack([F / jnp.sqrt(d), -F * c * w / d, F * w * (k - M * w**2) / d])


def amplitude(system, ts, ys):
    """Half stroke amplitude from the state at t = 0 (exact for a sinusoid) and the
    first-harmonic amplitude of x over the sampled period (periodic trapezoid)."""
    x0, v0 = ys[0]
    w = system.omega
    a_state = jnp.sqrt(x0**2 + (v0 / w) ** 2)
    x = ys[:-1, 0]
    th = w * ts[:-1]
    a1 = 2 * jnp.mean(x * jnp.sin(th))
    b1 = 2 * jnp.mean(x * jnp.cos(th))
    return jnp.stack([a_state, jnp.hypot(a1, b1)])


NAMES = ("c", "k", "omega")  # a dict's keys in sorted order (jax flattens it so)


@pytest.fixture(scope="module")
def osc_sens():
    return metric_sensitivities(
        build_osc, OSC_P, amplitude, jnp.zeros(2), transient_periods=3, n_samples=65,
        units={"k": "N/m", "c": "N*s/m", "omega": "rad/s"}, metric_names=("A", "A1"),
        metric_units=("m", "m"),
    )  # fmt: skip


def _fd(fun, p, rel=1e-5):
    """Central differences of ``fun(dict) -> array`` in each parameter (columns)."""
    cols = []
    for name in sorted(p):
        h = rel * abs(p[name])
        hi, lo = dict(p), dict(p)
        hi[name] += h
        lo[name] -= h
        cols.append((np.asarray(fun(hi)) - np.asarray(fun(lo))) / (2 * h))
    return np.stack(cols, axis=-1)


def _full_solve_state(build, y_guess, transient=30):
    def state(p):
        sol = periodic_steady_state(build(p), y_guess, transient_periods=transient, n_samples=3)
        assert sol.success, sol.message
        return sol.state[0]

    return state


def test_oscillator_sensitivities_equal_the_closed_form(osc_sens):
    s = osc_sens
    assert s.success, s.message
    assert s.names == NAMES
    exact = np.asarray(closed_form({k: jnp.asarray(v) for k, v in OSC_P.items()}))
    jac = np.asarray(jax.jacfwd(lambda q: closed_form(dict(zip(NAMES, q, strict=True))))(
        jnp.asarray([OSC_P[n] for n in NAMES])))  # fmt: skip
    np.testing.assert_allclose(s.value, [exact[0], exact[0]], rtol=1e-8)
    np.testing.assert_allclose(s.state, exact[1:], rtol=1e-8)
    np.testing.assert_allclose(s.jacobian[0], jac[0], rtol=1e-6)
    np.testing.assert_allclose(s.jacobian[1], jac[0], rtol=1e-6)
    np.testing.assert_allclose(s.state_jacobian, jac[1:], rtol=1e-6)
    p = np.array([OSC_P[n] for n in NAMES])
    np.testing.assert_allclose(s.log_sensitivity[0], jac[0] * p / exact[0], rtol=1e-6)


def test_oscillator_sensitivities_equal_finite_differences_of_the_full_solve(osc_sens):
    fd = _fd(_full_solve_state(build_osc, jnp.zeros(2)), OSC_P)
    np.testing.assert_allclose(osc_sens.state_jacobian, fd, rtol=1e-5)


def test_result_to_xarray(osc_sens):
    ds = osc_sens.to_xarray()
    assert list(ds["parameter"].values) == list(NAMES)
    assert list(ds["parameter_unit"].values) == ["N*s/m", "N/m", "rad/s"]
    assert ds.attrs["status"] == "success"
    np.testing.assert_array_equal(ds["jacobian"].values, osc_sens.jacobian)
    np.testing.assert_array_equal(ds["params"].values, [OSC_P[n] for n in NAMES])


# ----------------------------------------------------------------------------------------
# nonlinear: damped, forced Duffing oscillator
# ----------------------------------------------------------------------------------------
#: ẍ + c ẋ + x + k3 x³ = F cos(ω t): cubic stiffness, damping, drive amplitude and frequency
DUF_P = {"k3": 0.5, "c": 0.2, "force": 0.4, "omega": 1.3}


def build_duffing(p):
    f = jnp.asarray
    return Duffing(f(p["c"]), f(p["k3"]), f(p["force"]), f(p["omega"]))


def test_duffing_sensitivities_equal_finite_differences_of_the_full_solve():
    def metric(system, ts, ys):  # cycle mean of x², and x at t = 0
        return jnp.stack([jnp.mean(ys[:-1, 0] ** 2), ys[0, 0]])

    s = metric_sensitivities(
        build_duffing, DUF_P, metric, jnp.zeros(2), transient_periods=30, n_samples=129
    )
    assert s.success, s.message
    assert np.max(np.abs(s.floquet_multipliers)) < 1

    def full(p):  # the full solve (transient + shooting) at p: y*, then the metric
        sol = periodic_steady_state(build_duffing(p), jnp.zeros(2), transient_periods=40,
                                    n_samples=129)  # fmt: skip
        assert sol.success, sol.message
        got = metric(build_duffing(p), jnp.asarray(sol.time), jnp.asarray(sol.state))
        return np.concatenate([sol.state[0], np.asarray(got)])

    fd = _fd(full, DUF_P)
    np.testing.assert_allclose(s.state_jacobian, fd[:2], rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(s.jacobian, fd[2:], rtol=1e-5, atol=1e-9)


class QuadraticDrag(eqx.Module):
    """ẍ = sin(ω t) − c_q |ẋ| ẋ − k x: the quasi-steady drag's |v|v, whose second
    derivative jumps at every reversal of ẋ (the tangent equation's Jacobian has a kink
    there, the orbit's does not)."""

    k: jnp.ndarray
    cq: jnp.ndarray
    omega: jnp.ndarray

    def vector_field(self, t, y, args=None):
        x, v = y
        return jnp.stack([v, jnp.sin(self.omega * t) - self.cq * jnp.abs(v) * v - self.k * x])

    @property
    def period(self):
        return 2 * jnp.pi / self.omega


def test_tangents_under_step_control_through_drag_reversals():
    """The variational equations integrated with the orbit under one step control
    (``_Tangents``) on a forced oscillator with |v|v drag, at rtol 1e-8: the Jacobian of
    the cycle means of x² and of the drag's power against central differences
    (h = 1e-4 p) of the full solve at rtol 1e-12. Criterion normwise per row 1e-6;
    measured 2026-12-24 at most 1e-7 of the row's largest entry."""
    p0 = {"cq": 0.8, "k": 2.0, "omega": np.pi}

    def build(p):
        return QuadraticDrag(*(jnp.asarray(p[n]) for n in ("k", "cq", "omega")))

    def metric(system, ts, ys):
        v = ys[:-1, 1]
        return jnp.stack([jnp.mean(ys[:-1, 0] ** 2), jnp.mean(system.cq * jnp.abs(v) ** 3)])

    s = metric_sensitivities(build, p0, metric, jnp.zeros(2), transient_periods=20,
                             n_samples=129, options=FixedPointOptions(rtol=1e-8, atol=1e-11))  # fmt: skip
    assert s.success, s.message

    def full(p):
        sol = periodic_steady_state(build(p), jnp.zeros(2), transient_periods=40,
                                    n_samples=129, rtol=1e-12, atol=1e-15)  # fmt: skip
        assert sol.success, sol.message
        return metric(build(p), jnp.asarray(sol.time), jnp.asarray(sol.state))

    fd = _fd(full, p0, rel=1e-4)
    err = np.max(np.abs(s.jacobian - fd), axis=1) / np.max(np.abs(fd), axis=1)
    assert np.all(err < 1e-6), err
    # driven above resonance (ω² > k): x² rises with the stiffness, falls with ω and c_q
    assert s.jacobian[0, 1] > 0 and s.jacobian[0, 2] < 0 and s.jacobian[0, 0] < 0


# ----------------------------------------------------------------------------------------
# autodiff through the fixed point uses the custom rule
# ----------------------------------------------------------------------------------------
def _arrays(p):
    return {k: jnp.asarray(v) for k, v in p.items()}


def test_grad_and_jacfwd_through_the_fixed_point_use_the_rule(osc_sens, monkeypatch):
    import wingbeat.analysis.sensitivity as sens

    calls = []
    rule = sens._state_jacobian
    monkeypatch.setattr(sens, "_state_jacobian", lambda *a: calls.append(1) or rule(*a))
    y_start = jnp.asarray(osc_sens.state) + jnp.array([1e-3, -2e-3])  # near, not at, y*

    def amp(q, newton_steps=20):
        fp = steady_state_fixed_point(
            build_osc, q, y_start, options=FixedPointOptions(newton_steps=newton_steps)
        )
        x0, v0 = fp.state
        return jnp.sqrt(x0**2 + (v0 / q["omega"]) ** 2)

    # reverse mode: the rule forms dy*/dp in forward mode, only its product transposes
    # (reverse mode through the diffrax/optimistix solve itself is not possible here)
    g = jax.grad(amp)(_arrays(OSC_P))
    assert calls, "the implicit-function rule was not used"
    got = np.array([g[n] for n in NAMES])
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, osc_sens.jacobian[0], rtol=1e-9)
    # forward mode; the same derivative with fewer Newton steps allowed
    jf = jax.jacfwd(lambda q: amp(q, newton_steps=3))(_arrays(OSC_P))
    np.testing.assert_allclose([jf[n] for n in NAMES], osc_sens.jacobian[0], rtol=1e-9)


def test_grad_of_an_orbit_metric_in_reverse_mode(osc_sens):
    y_start = jnp.asarray(osc_sens.state)

    def harmonic_amplitude(q):
        system = build_osc(q)
        fp = steady_state_fixed_point(build_osc, q, y_start)
        ts, ys, _ = orbit_samples(system, fp.state, 65, reverse=True)
        return amplitude(system, ts, ys)[1]

    g = jax.grad(harmonic_amplitude)(_arrays(OSC_P))
    np.testing.assert_allclose([g[n] for n in NAMES], osc_sens.jacobian[1], rtol=1e-8)


# ----------------------------------------------------------------------------------------
# failures are reported, not NaN
# ----------------------------------------------------------------------------------------
#: undamped, natural frequency 2ω: ω_n T = 4π, so M = I and every state is periodic
SINGULAR_P = {"k": 4 * np.pi**2, "c": 0.0, "omega": np.pi}


def test_a_multiplier_at_one_is_reported():
    p = _arrays(SINGULAR_P)
    fp = steady_state_fixed_point(build_osc, p, jnp.array([1e-3, 0.2]))
    assert not bool(fp.ok)
    assert float(fp.distance_to_one) < 1e-6
    g = jax.jacfwd(lambda q: steady_state_fixed_point(build_osc, q, jnp.array([1e-3, 0.2])).state)(
        p
    )
    assert np.all(np.isnan(g["k"]))  # the derivative does not exist, and ok says so

    s = metric_sensitivities(build_osc, SINGULAR_P, amplitude, jnp.zeros(2),
                             transient_periods=2, n_samples=33)  # fmt: skip
    assert not s.success
    assert s.status == "failure"
    assert "M − I is singular: Floquet multiplier" in s.message, s.message
    assert np.all(np.isnan(s.jacobian)) and np.all(np.isnan(s.value))


def test_no_steady_state_is_reported():
    s = metric_sensitivities(build_osc, OSC_P, amplitude, jnp.zeros(2), transient_periods=2,
                             n_samples=33, options=FixedPointOptions(max_steps=4))  # fmt: skip
    assert not s.success
    assert s.message.startswith("no steady state: ")
    assert np.all(np.isnan(s.jacobian))
    assert s.to_xarray().attrs["status"] == "failure"


# ----------------------------------------------------------------------------------------
# data passed as arguments: one compilation for every value (issue 17)
# ----------------------------------------------------------------------------------------
class _ForceBuild:
    """``(p, data) -> oscillator`` with the force amplitude from ``data`` (not differentiated);
    equal instances hash equal, and every trace is counted."""

    traces = 0

    def __call__(self, p, data):
        from wingbeat.concrete import is_traced

        if is_traced(p["k"]):
            _ForceBuild.traces += 1
        f = jnp.asarray
        return Oscillator(f(M), f(p["c"]), f(p["k"]), data["force"], f(p["omega"]))

    def __hash__(self):
        return 0

    def __eq__(self, other):
        return isinstance(other, _ForceBuild)


def test_data_arguments_reuse_the_compilation_and_scale_the_result():
    """The amplitude is linear in F and its derivatives too: the second call, with twice the
    force as data, gives twice the first call's value and Jacobian (closed form), without
    tracing the sensitivity program again."""
    kw = dict(transient_periods=3, n_samples=65)
    first = metric_sensitivities(_ForceBuild(), OSC_P, amplitude, jnp.zeros(2),
                                 data={"force": jnp.asarray(F)}, **kw)  # fmt: skip
    traces = _ForceBuild.traces
    assert traces > 0
    second = metric_sensitivities(_ForceBuild(), OSC_P, amplitude, jnp.zeros(2),
                                  data={"force": jnp.asarray(2 * F)}, **kw)  # fmt: skip
    assert first.success and second.success, (first.message, second.message)
    assert _ForceBuild.traces == traces, "the second call traced the program again"
    exact = np.asarray(closed_form({k: jnp.asarray(v) for k, v in OSC_P.items()}))
    np.testing.assert_allclose(first.value, [exact[0], exact[0]], rtol=1e-8)
    np.testing.assert_allclose(second.value, 2 * first.value, rtol=1e-8)
    np.testing.assert_allclose(second.jacobian, 2 * first.jacobian, rtol=1e-6)
    np.testing.assert_allclose(second.log_sensitivity, first.log_sensitivity, rtol=1e-6)


def test_floquet_modulus_derivative_equals_the_closed_form():
    """The damped oscillator's multipliers are exp(λT), λ = −c/2m ± i√(k/m − c²/4m²): the
    largest modulus ρ = exp(−cT/2m) with T = 2π/ω, so dρ/dc = −(T/2m) ρ, dρ/dk = 0 and
    dρ/dω = (c/2m) ρ (2π/ω²) — the monodromy differentiated along (dy*/dp, e_k) by
    forward mode over its forward-mode Jacobian, then the eigenvalue's first-order
    perturbation (a complex pair here)."""
    s = metric_sensitivities(
        build_osc, OSC_P, amplitude, jnp.zeros(2), transient_periods=3, n_samples=65,
        floquet=True,
    )  # fmt: skip
    assert s.success, s.message
    c, w = OSC_P["c"], OSC_P["omega"]
    period = 2 * np.pi / w
    rho = np.exp(-c * period / (2 * M))
    assert np.max(np.abs(s.floquet_multipliers)) == pytest.approx(rho, rel=1e-8)
    expected = {
        "c": -period / (2 * M) * rho,
        "k": 0.0,
        "omega": c / (2 * M) * rho * 2 * np.pi / w**2,
    }
    got = dict(zip(s.names, s.floquet_modulus_jacobian, strict=True))
    for name, value in expected.items():
        assert got[name] == pytest.approx(value, rel=1e-7, abs=1e-9), name
    ds = s.to_xarray()
    np.testing.assert_array_equal(ds["floquet_modulus_jacobian"].values, s.floquet_modulus_jacobian)


def test_the_floquet_derivative_is_computed_only_when_asked(osc_sens):
    assert osc_sens.floquet_modulus_jacobian is None
    assert "floquet_modulus_jacobian" not in osc_sens.to_xarray()


def test_floquet_modulus_derivative_of_real_multipliers_and_a_kink():
    from wingbeat.analysis.sensitivity import floquet_modulus_derivative

    dm = np.array([[[1.0, 0.0], [0.0, 0.0]], [[0.0, 2.0], [3.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]]])
    rho, d = floquet_modulus_derivative(np.diag([-0.5, 0.3]), dm)
    # μ = −0.5 moves by dM₀₀ (ρ = |μ| moves by −dM₀₀); off-diagonals are second order
    assert rho == 0.5
    np.testing.assert_allclose(d, [-1.0, 0.0, 0.0], atol=1e-15)
    # two real multipliers of one modulus: a maximum of two smooth functions, no derivative
    rho, d = floquet_modulus_derivative(np.diag([0.5, -0.5]), dm)
    assert rho == 0.5 and np.all(np.isnan(d))
    # against central differences of the eigenvalues on a random matrix
    rng = np.random.default_rng(3)
    a, da = rng.normal(size=(4, 4)), rng.normal(size=(1, 4, 4))
    rho, d = floquet_modulus_derivative(a, da)
    h = 1e-6
    fd = (np.max(np.abs(np.linalg.eigvals(a + h * da[0])))
          - np.max(np.abs(np.linalg.eigvals(a - h * da[0])))) / (2 * h)  # fmt: skip
    assert d[0] == pytest.approx(fd, rel=1e-6)
