"""The CasADi equations of the bundled ``mfi-thorax`` system against the JAX system they
replace (issue 37): four actuator-tip coordinates on
:class:`~wingbeat.dynamics.mfi_thorax.ThoraxKinematics` (two two-stage transmissions and
a wing differential per wing), four linear piezos on four phase-shifted sinusoids,
driven wing rotation, quasi-steady aerodynamics.

The comparison uses the values recorded in
``tests/data/engine_reference/mfi_thorax_rhs.npz`` (made by
``scripts/record_engine_reference_mfi.py`` from the JAX system) and, while JAX is still
installed, the JAX system itself at new states.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wingbeat.engine import IntegratorSettings, periodic_steady_state

DATA = Path(__file__).resolve().parents[1] / "data" / "engine_reference"


@pytest.fixture(scope="module")
def mfi():
    """``(system, equations, parameters, design)`` of the bundled case, built once."""
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.dynamics.flapping_equations import flapping_equations, flapping_parameters

    d = load_design(CASES["mfi-thorax"].design_path)
    system = d.system
    return system, flapping_equations(system), flapping_parameters(system), d


@pytest.fixture(scope="module")
def reference():
    return np.load(DATA / "mfi_thorax_rhs.npz")


def _states(kinematics, rng, n):
    """``n`` random states ``(q, q̇)`` [m, m/s] where both wings assemble: leading tips
    within ±25 µm, lagging − leading within ±10 µm, spar phase within 90 % of the
    differential's limit, tip rates within ±5 mm/s (the recording script's box)."""
    lim = 0.9 * kinematics.differential.max_phase
    out = []
    while len(out) < n:
        lead = rng.uniform(-25e-6, 25e-6, 2)
        lag = lead + rng.uniform(-10e-6, 10e-6, 2)
        q = np.array([lead[0], lag[0], lead[1], lag[1]])
        a1, a2 = (np.asarray(a, dtype=float) for a in kinematics.spar_angles(q))
        if np.all(np.isfinite(a1) & np.isfinite(a2)) and np.max(np.abs(a2 - a1)) < lim:
            out.append(np.concatenate([q, rng.uniform(-5e-3, 5e-3, 4)]))
    return np.stack(out)


def _error(got, want):
    """Largest error relative to each state component's largest rate over the sample."""
    return float(np.max(np.abs(got - want) / np.max(np.abs(want), axis=0)))


def test_mfi_structure_builds_once_with_every_number_a_parameter(mfi, reference):
    from wingbeat.dynamics.flapping_equations import flapping_equations

    system, eq, p, _ = mfi
    np.testing.assert_array_equal(p, reference["parameters"])
    assert eq.n_states == 8 and eq.n_parameters == p.size
    assert eq.state_names[:4] == ("leading_left", "lagging_left", "leading_right",
                                  "lagging_right")  # fmt: skip
    # the four drives (each its own phase) and actuators are parameters, not constants
    for k in range(4):
        assert f"drives[{k}].phase" in eq.parameter_names
        assert f"actuators[{k}].force_per_volt" in eq.parameter_names
    # another design of the same structure (other drive numbers) shares the equations
    import equinox as eqx

    other = eqx.tree_at(lambda s: s.drives[1].amplitude, system, 50.0)
    assert flapping_equations(other) is eq


def test_mfi_equations_equal_the_recorded_jax_ones(mfi, reference):
    _, eq, p, _ = mfi
    ts, ys, want = reference["t"], reference["y"], reference["ydot"]
    assert len(ts) >= 128 and np.all(np.isfinite(want))
    got = np.asarray(eq.rhs.map(len(ts))(ts, ys.T, p)).T
    assert _error(got, want) < 1e-10  # measured 3.0e-13


def test_mfi_equations_equal_the_jax_system_at_new_states(mfi):
    jax = pytest.importorskip("jax")
    system, eq, p, _ = mfi
    rng = np.random.default_rng(37)
    ys = _states(system.kinematics, rng, 24)
    ts = rng.uniform(0.0, system.period, 24)
    f = jax.jit(lambda t, y: system.vector_field(t, y))  # the module's one JAX compile
    want = np.stack([np.asarray(f(t, y)) for t, y in zip(ts, ys, strict=True)])
    got = np.asarray(eq.rhs.map(24)(ts, ys.T, p)).T
    assert _error(got, want) < 1e-10


def test_mfi_equations_refuse_a_wing_that_cannot_assemble(mfi):
    """Past the differential's phase limit the wing's rotation is NaN (as the JAX system's),
    and so are its spars' accelerations: a transient that goes there stops CVODES instead
    of running on a wrong branch. The other wing is a separate block of the mass matrix."""
    system, eq, p, _ = mfi
    y = np.zeros(8)
    y[0], y[1] = -8e-6, 8e-6  # left spar phase ≈ 0.35 rad > asin(h/L) = 0.25 rad
    assert np.isnan(np.asarray(system.kinematics.wing_angles(y[:4]))[0, 1])
    ydot = np.asarray(eq.rhs(0.0, y, p)).ravel()
    assert np.all(np.isnan(ydot[4:6])) and np.all(np.isfinite(ydot[6:]))
    y[1] = -4e-6  # 0.09 rad: assembles
    assert np.all(np.isfinite(np.asarray(eq.rhs(0.0, y, p))))


def test_mfi_orbit_at_the_case_settings_and_the_jax_one(mfi, reference):
    """The steady state at the case's ``[solver]`` settings (those of
    ``[studies.thorax_steady_state]``: 20 transient periods, 201 samples, rtol 1e-9, atol
    1e-12) is within 1e-6 of each state's range of the orbit at rtol 1e-11 (measured
    3.9e-7: Newton stops at a residual below 1e-6, and the slow mode's multiplier 0.9992
    amplifies it). The recorded JAX orbit (Tsit5, its Newton converged to 2e-10) is within
    its own error of the same reference: measured 1.1e-8 of the range."""
    system, eq, p, d = mfi
    sv = d.design.solver
    o = periodic_steady_state(eq, system.period, p, transient_periods=sv.transient_periods,
                              n_samples=sv.samples_per_period,
                              settings=IntegratorSettings(sv.rtol, sv.absolute_tolerance))  # fmt: skip
    r = periodic_steady_state(eq, system.period, p, y_guess=o.state[0], transient_periods=0,
                              n_samples=sv.samples_per_period,
                              settings=IntegratorSettings(1e-11, 1e-14))  # fmt: skip
    assert o.success and r.success, (o.message, r.message)
    assert o.state.shape == (201, 8)
    span = np.max(np.abs(r.state), axis=0)
    assert np.max(np.abs(o.state - r.state) / span) < 1e-6
    jax_orbit = reference["jax_orbit"]
    assert np.max(np.abs(jax_orbit - r.state) / span) < 3e-8
    assert np.max(np.abs(o.state - jax_orbit) / span) < 1e-6
    np.testing.assert_allclose(np.abs(o.floquet_multipliers), np.abs(r.floquet_multipliers),
                               rtol=1e-6)  # fmt: skip
    np.testing.assert_allclose(np.abs(r.floquet_multipliers),
                               np.abs(reference["jax_multipliers"]), rtol=1e-6)  # fmt: skip
    assert o.stable
