"""Periodic steady state, Floquet multipliers and calibration on a forced linear oscillator.

``m ẍ + c ẋ + k x = F sin(ω t)`` has the closed-form steady state
``x = A sin(ω t − δ)`` with ``A = F / √((k − m ω²)² + (c ω)²)``,
``tan δ = c ω / (k − m ω²)``, and Floquet multipliers ``exp(λ T)`` with λ the
eigenvalues of ``[[0, 1], [−k/m, −c/m]]``.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.analysis.calibration import calibrate
from wingbeat.analysis.periodic import periodic_steady_state, simulate


class Oscillator(eqx.Module):
    m: jnp.ndarray
    c: jnp.ndarray
    k: jnp.ndarray
    force: jnp.ndarray
    omega: jnp.ndarray

    def vector_field(self, t, y, args=None):
        x, v = y
        a = (self.force * jnp.sin(self.omega * t) - self.c * v - self.k * x) / self.m
        return jnp.stack([v, a])

    @property
    def period(self):
        return 2 * jnp.pi / self.omega


def _osc(k=4.0, c=0.3):
    f = jnp.asarray
    return Oscillator(f(1.0), f(c), f(k), f(0.5), f(2 * np.pi * 0.5))


def _closed_form(o, t):
    m, c, k, F, w = (float(v) for v in (o.m, o.c, o.k, o.force, o.omega))
    amp = F / np.hypot(k - m * w**2, c * w)
    delta = np.arctan2(c * w, k - m * w**2)
    return amp * np.sin(w * t - delta), amp * w * np.cos(w * t - delta), amp


@pytest.fixture(scope="module")
def solution():
    return periodic_steady_state(_osc(), jnp.zeros(2), transient_periods=2, n_samples=41)


def test_periodic_state_equals_closed_form(solution):
    assert solution.success, solution.message
    x, v, amp = _closed_form(_osc(), solution.time)
    np.testing.assert_allclose(solution.state[:, 0], x, atol=1e-7 * amp)
    np.testing.assert_allclose(solution.state[:, 1], v, atol=1e-6 * amp)


def test_floquet_multipliers_equal_exp_lambda_t(solution):
    o = _osc()
    lam = np.linalg.eigvals(np.array([[0.0, 1.0], [-float(o.k), -float(o.c)]]))
    expected = np.exp(lam * float(o.period))
    got = solution.floquet_multipliers
    np.testing.assert_allclose(np.sort(np.abs(got)), np.sort(np.abs(expected)), rtol=1e-6)
    np.testing.assert_allclose(np.sort(np.angle(got)), np.sort(np.angle(expected)), atol=1e-6)
    assert solution.stable


def test_unstable_orbit_is_reported():
    sol = periodic_steady_state(_osc(c=-0.05), jnp.array([1e-3, 0.0]), transient_periods=0)
    assert sol.success  # the periodic solution exists …
    assert not sol.stable  # … but it repels: |μ| = exp(0.025 T) > 1
    assert sol.max_multiplier == pytest.approx(np.exp(0.025 * 2.0), rel=1e-6)


def test_simulate_reports_failure_instead_of_raising():
    sim = simulate(_osc(), jnp.zeros(2), t_end=100.0, n_samples=11, max_steps=5)
    assert not sim.success
    assert "failed" in sim.message


def test_calibration_recovers_the_stiffness_for_a_target_amplitude():
    base = _osc()
    k_true = 6.0
    *_, target = _closed_form(eqx.tree_at(lambda o: o.k, base, jnp.asarray(k_true)), 0.0)

    def build(p):
        return eqx.tree_at(lambda o: o.k, base, p[0])

    def metrics(model, ts, ys):
        return jnp.array([0.5 * (jnp.max(ys[:, 0]) - jnp.min(ys[:, 0]))])

    res = calibrate(
        build, [4.5], [target], metrics, jnp.zeros(2), float(base.period),
        transient_periods=5, n_samples=401, tolerance=1e-4,
    )  # fmt: skip
    assert res.success, res.message
    # sampled peak is within (1 − cos(π/400)) of the true amplitude, so k agrees to ~1e-4
    assert res.params[0] == pytest.approx(k_true, rel=2e-3)
