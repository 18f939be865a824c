"""``wingbeat run apparatus`` on the CasADi engine (issue 37): the crank-drive run
(:func:`wingbeat.studies.crank_drive.run_crank_drive`) solves its steady cycle, start-up
transient and gear-ratio study with :mod:`wingbeat.analysis.crank_engine` and its phase
portraits and torque cycle with numpy, so it compiles no JAX program; its results are the
same typed results the reports read.

Compared with today's JAX crank orbit of the case as recorded in
``tests/data/engine_reference/apparatus_rhs.npz``
(``scripts/record_engine_reference_crank.py``: 721 samples uniform in crank angle, the
JAX solver at rtol = atol = 1e-9), with the
engine's own cycles at rtol 1e-11 (references), with closed forms, and, while JAX is
installed, with the JAX batched orbit at two grid points of the gear study.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from wingbeat.analysis.crank_engine import engine_simulate, engine_steady_state
from wingbeat.analysis.crank_orbit import PeriodicOrbit, Trajectory, operating_point
from wingbeat.studies.crank_studies import (
    NO_STEADY_CYCLE,
    SMOOTH,
    GearStudyResult,
    _jax_gear_study,
    aero_torque_cycle,
    gear_study,
    phase_portrait_grid,
)

REF = Path(__file__).resolve().parents[1] / "data" / "engine_reference" / "apparatus_rhs.npz"
REFERENCE_TOL = {"rtol": 1e-11, "atol": 1e-14}


def _at(system, gear_ratio, voltage):
    import equinox as eqx

    return eqx.tree_at(operating_point(system), system, (float(gear_ratio), float(voltage)))


@pytest.fixture(scope="module")
def ref():
    return np.load(REF)


@pytest.fixture(scope="module")
def run():
    """The case's run (its design loaded first), with every JAX trace, lowering, compile
    and compilation-cache request during it recorded (after clearing JAX's in-memory
    caches, so any JAX program would be traced again)."""
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.studies.crank_drive import run_crank_drive

    resolved = load_design(CASES["apparatus"].design_path)
    events = None
    try:
        import jax
    except ImportError:  # the run needs no JAX program: nothing to watch
        return run_crank_drive(resolved), events
    events = []

    def duration(name, _seconds, **_kw):
        events.append(name)

    def event(name, **_kw):
        events.append(name)

    jax.clear_caches()
    jax.monitoring.register_event_duration_secs_listener(duration)
    jax.monitoring.register_event_listener(event)
    try:
        result = run_crank_drive(resolved)
    finally:
        jax.monitoring.unregister_event_duration_listener(duration)
        jax.monitoring.unregister_event_listener(event)
    return result, events


def test_the_run_compiles_no_jax_program_and_keeps_its_result_types(run):
    result, events = run
    if events is not None:
        assert [e for e in events if "compil" in e or "trace" in e] == [], sorted(set(events))
    assert isinstance(result.orbit, PeriodicOrbit) and result.orbit.success
    assert isinstance(result.transient, Trajectory) and result.transient.success
    assert isinstance(result.gears, GearStudyResult) and result.gears.ok.all()
    assert result.portraits is not None and result.aero_cycle is not None
    assert result.strength is not None and result.strength.passes
    o = result.orbit
    assert (o.voltage, o.gear_ratio) == (24.0, 18.0)
    assert o.crank_angle.shape == o.time.shape == o.aero_torque.shape == (721,)
    assert o.message == "converged" and o.to_xarray().attrs["status"] == "success"


# ---- the steady cycle -----------------------------------------------------------------
_SIGNALS = ("theta_dot", "phi", "phi_dot", "phi_ddot", "current", "motor_torque",
            "motor_speed", "aero_torque")  # fmt: skip


def test_steady_cycle_against_the_recorded_jax_crank_orbit(run, ref):
    """The cycle the run reports against today's JAX one, sample by sample, within JAX's
    own error (against the rtol 1e-11 reference: θ̇ and the motor signals 3.0e-7 of their
    range, φ̇ 1.7e-9, period 5e-11, multiplier 3.6e-9; measured apart: θ̇ 3.0e-7, φ̇ 1.8e-9,
    φ̈ 4.3e-9, period 8e-11, multiplier 4.8e-9, sample times 2e-10 T, torque peak 3.1e-8)."""
    o = run[0].orbit
    jT = float(ref["jax_crank_period"])
    np.testing.assert_allclose(o.crank_angle, ref["jax_crank_theta"], rtol=0, atol=1e-14)
    assert o.period == pytest.approx(jT, rel=5e-10)
    assert o.floquet_multiplier == pytest.approx(float(ref["jax_crank_multiplier"]), rel=2e-8)
    np.testing.assert_allclose(o.time, ref["jax_crank_time"], rtol=0, atol=1e-9 * jT)
    for name in _SIGNALS:
        want = ref[f"jax_crank_{name}"]
        err = np.max(np.abs(getattr(o, name) - want)) / np.ptp(want)
        assert err < 1e-6, (name, err)
    # what the summary reports, to its printed digits and beyond
    jax_amp = 0.5 * np.ptp(ref["jax_crank_phi"])
    assert o.stroke_amplitude == pytest.approx(jax_amp, rel=1e-12)
    assert math.degrees(o.stroke_amplitude) == pytest.approx(30.0, rel=1e-9)
    for name, attr in (("motor_torque", "max_motor_torque"), ("motor_speed", "max_motor_speed"),
                       ("aero_torque", "max_aero_torque")):  # fmt: skip
        assert getattr(o, attr) == pytest.approx(np.max(np.abs(ref[f"jax_crank_{name}"])),
                                                 rel=1e-7), name  # fmt: skip


def test_steady_cycle_against_a_reference(run):
    """Within 2e-7 of each signal's range of the cycle at rtol 1e-11, less than JAX's own
    3e-7 (measured: θ̇ and the motor signals 4.0e-8, φ̇ 3e-10, φ̈ 7e-10; period 1.3e-10,
    multiplier 1.1e-9, sample times 1e-10 T); the sampled turn's time and the solved period
    agree (measured 2.3e-10; the run's file checks them at 1e-9)."""
    o = run[0].orbit
    system = run[0].resolved.system
    r = engine_steady_state(system, **REFERENCE_TOL)
    assert r.success and o.iterations == r.iterations == 0  # the warm turns converge it
    assert o.period == pytest.approx(r.period, rel=5e-10)
    assert o.floquet_multiplier == pytest.approx(r.floquet_multiplier, rel=1e-8)
    assert o.time[-1] == pytest.approx(o.period, rel=5e-10)
    np.testing.assert_allclose(o.time, r.time, rtol=0, atol=5e-10 * r.period)
    for name in _SIGNALS:
        want = getattr(r, name)
        err = np.max(np.abs(getattr(o, name) - want)) / np.ptp(want)
        assert err < 2e-7, (name, err)
    # the drive's own relations on the samples: i = (v − k_m N_g θ̇)/R_m, τ_m = k_m i
    m = system.motor
    i = (o.voltage - m.torque_constant * o.gear_ratio * o.theta_dot) / m.resistance
    np.testing.assert_allclose(o.current, i, rtol=1e-12)
    np.testing.assert_allclose(o.motor_torque, m.torque_constant * o.current, rtol=1e-14)
    np.testing.assert_allclose(o.motor_speed, o.gear_ratio * o.theta_dot, rtol=1e-15)
    # t(θ) integrates dθ/θ̇ (trapezoid on 721 samples, second order: measured 2.5e-8 T)
    dt = 0.5 * np.diff(o.crank_angle) * (1 / o.theta_dot[1:] + 1 / o.theta_dot[:-1])
    t = np.concatenate([[0.0], np.cumsum(dt)])
    assert np.max(np.abs(t - o.time)) < 1e-7 * o.period


def test_steady_state_failures_are_results():
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.errors import WingbeatError

    system = load_design(CASES["apparatus"].design_path).system
    o = engine_steady_state(_at(system, 18.0, 0.0))
    assert not o.success and "no-load speed" in o.message and math.isnan(o.frequency)
    assert np.all(np.isnan(o.theta_dot)) and not o.stable
    assert o.voltage == 0.0 and o.crank_angle.shape == (721,)
    # one turn from the no-load speed leaves θ̇ 3e-4 rad/s off; no Newton step allowed
    o = engine_steady_state(system, max_newton=0, warm_turns=1, n_samples=11)
    assert not o.success and "did not converge" in o.message, o.message
    assert engine_steady_state(system, warm_turns=1, n_samples=11).success
    with pytest.raises(WingbeatError):
        engine_simulate(system, -1.0)
    with pytest.raises(WingbeatError):
        engine_steady_state(system, n_samples=1)


# ---- the start-up transient -----------------------------------------------------------
def test_transient_against_a_reference(run):
    """From rest over the case's 0.6 s: within 1e-8 of each signal's range of the rtol 1e-11
    integration (measured: θ 5e-11, θ̇ and the motor signals 1.2e-9, φ̇ 1.0e-9); the last
    turn's frequency is the cycle's (measured 3e-9; the run's file checks 1e-4)."""
    tr = run[0].transient
    system = run[0].resolved.system
    r = engine_simulate(system, 0.6, **REFERENCE_TOL)
    assert tr.time.shape == (2001,) and tr.time[-1] == 0.6 and tr.voltage == 24.0
    for name in ("theta", "theta_dot", "phi_dot", "current", "motor_torque"):
        want = getattr(r, name)
        err = np.max(np.abs(getattr(tr, name) - want)) / np.ptp(want)
        assert err < 1e-8, (name, err)
    k = math.floor(tr.theta[-1] / (2 * math.pi))
    t_k, t_k1 = np.interp(2 * np.pi * np.array([k, k - 1]), tr.theta, tr.time)
    assert 1 / (t_k - t_k1) == pytest.approx(run[0].orbit.frequency, rel=3e-8)
    # φ̈ is the derivative of φ̇ along the motion (central differences, O(dt²): 2.3e-4)
    fd = np.gradient(tr.phi_dot, tr.time)
    assert np.max(np.abs(fd[2:-2] - tr.phi_ddot[2:-2])) < 1e-3 * np.max(np.abs(tr.phi_ddot))


# ---- the gear-ratio study -------------------------------------------------------------
_CORNERS = ((0, 0), (0, -1), (-1, 0), (-1, -1), (7, 6), (5, 3))  # (18, 24 V) is (7, 6)


def test_gear_study_against_references_and_cold_starts(run):
    """At the corners, the design point and one inside: each warm-started point as its cold
    start (measured 2e-11) and as the rtol 1e-11 cycle (measured: frequency 4.4e-10, motor
    torque peak 7.2e-9, speed peak 3.2e-10, multiplier 3.3e-9; over the whole grid 1.0e-9,
    2.4e-8, 7.7e-10, 1.2e-8, where the JAX study's own are 1.2e-9, 2.4e-6, 2.5e-9,
    1.1e-8)."""
    g = run[0].gears
    system = run[0].resolved.system
    assert g.frequency.shape == (17, 7) and g.ok.all() and set(g.reason.ravel()) == {""}
    for i, j in _CORNERS:
        point = _at(system, g.gear_ratios[i], g.voltages[j])
        cold = engine_steady_state(point, n_samples=361)
        r = engine_steady_state(point, n_samples=361, **REFERENCE_TOL)
        assert g.frequency[i, j] == pytest.approx(cold.frequency, rel=1e-9)
        assert g.frequency[i, j] == pytest.approx(r.frequency, rel=2e-9)
        assert g.max_motor_torque[i, j] == pytest.approx(r.max_motor_torque, rel=5e-8)
        assert g.max_motor_speed[i, j] == pytest.approx(r.max_motor_speed, rel=2e-9)
        assert g.floquet_multiplier[i, j] == pytest.approx(r.floquet_multiplier, rel=2e-8)
    # the frequency rises with the voltage and falls with the gear ratio
    assert np.all(np.diff(g.frequency, axis=1) > 0) and np.all(np.diff(g.frequency, axis=0) < 0)
    assert g.ratios_meeting(10.0, 24.0).max() == 18.0


def test_gear_study_design_point_against_the_recorded_jax_crank_orbit(run, ref):
    """The study's 361 samples a turn are every other one of the recorded 721 (measured:
    frequency 8e-11, torque peak 3.1e-8, speed peak 8e-10, multiplier 4.8e-9 apart)."""
    g = run[0].gears
    i, j = 7, 6
    assert (g.gear_ratios[i], g.voltages[j]) == (18.0, 24.0)
    assert g.frequency[i, j] == pytest.approx(1 / float(ref["jax_crank_period"]), rel=5e-10)
    assert g.max_motor_torque[i, j] == pytest.approx(
        np.max(np.abs(ref["jax_crank_motor_torque"][::2])), rel=1e-7)  # fmt: skip
    assert g.max_motor_speed[i, j] == pytest.approx(
        np.max(np.abs(ref["jax_crank_motor_speed"][::2])), rel=5e-9)  # fmt: skip
    assert g.floquet_multiplier[i, j] == pytest.approx(float(ref["jax_crank_multiplier"]),
                                                       rel=2e-8)  # fmt: skip


def test_gear_study_marks_a_failed_point_with_its_reason(run):
    system = run[0].resolved.system
    g = gear_study(system, [18.0, 30.0], [0.0, 24.0])
    np.testing.assert_array_equal(g.ok, [[False, True], [False, True]])
    for i in range(2):
        assert g.reason[i, 0].startswith(NO_STEADY_CYCLE) and "no-load speed" in g.reason[i, 0]
        assert np.isnan([g.frequency[i, 0], g.max_motor_torque[i, 0], g.max_motor_speed[i, 0],
                         g.floquet_multiplier[i, 0]]).all()  # fmt: skip
        assert g.reason[i, 1] == ""
    assert g.frequency[0, 1] == pytest.approx(run[0].gears.frequency[7, 6], rel=1e-8)
    ds = g.to_xarray()
    assert ds["ok"].values.tolist() == [[0, 1], [0, 1]] and "no-load" in str(
        ds["reason"][0, 0].values
    )


def test_gear_study_against_the_live_jax_orbit(run):
    """The JAX batched orbit (the path a crank system the engine has no equations for
    takes) at two new operating points (measured apart: frequency 3e-10, torque peak 4.8e-8
    (JAX's own error 4.9e-8 against rtol 1e-12, the engine's 1.7e-9), speed peak 1.1e-9,
    multiplier 3.7e-9)."""
    pytest.importorskip("jax")
    system = run[0].resolved.system
    ratios, volts = [11.0, 25.0], [13.5]
    jx = _jax_gear_study(system, ratios, volts)
    ours = gear_study(system, ratios, volts)
    assert jx.ok.all() and ours.ok.all()
    np.testing.assert_allclose(ours.frequency, jx.frequency, rtol=2e-9)
    np.testing.assert_allclose(ours.max_motor_torque, jx.max_motor_torque, rtol=2e-7)
    np.testing.assert_allclose(ours.max_motor_speed, jx.max_motor_speed, rtol=5e-9)
    np.testing.assert_allclose(ours.floquet_multiplier, jx.floquet_multiplier, rtol=2e-8)


# ---- kinematics: phase portraits and the torque cycle (numpy) --------------------------
def test_phase_portraits_are_the_closed_forms(run):
    p = run[0].portraits
    assert p.verdict.shape == (3, 3) and p.verdict[1, 0] == SMOOTH
    for i, lr in enumerate(p.rod_ratios):
        for j, cr in enumerate(p.crank_ratios):
            if np.all(np.isnan(p.phi[i, j])):
                assert lr <= cr * (1 + 1e-9)  # singular or cannot assemble
                continue
            # h0 = l0: the stroke is ±atan(R/a), and ∂φ/∂θ is the paper's eq. (4)
            assert p.amplitude[i, j] == pytest.approx(math.atan(cr), rel=1e-14)
            ra, la, th = cr, lr, p.crank_angle
            s, c = np.sin(th), np.cos(th)
            eq4 = (-ra * s + ra**2 * s * c / np.sqrt(la**2 - ra**2 * s**2)) / (
                1 + np.tan(p.phi[i, j]) ** 2)  # fmt: skip
            np.testing.assert_allclose(p.dphi_dtheta[i, j], eq4, rtol=0, atol=1e-14)
    # the same numbers as the kinematics evaluated on JAX arrays (as the run did before)
    jnp = pytest.importorskip("jax.numpy")
    from wingbeat.mechanisms.crank_slider import CrankSlider

    mech = CrankSlider(a=1.0, crank_radius=float(p.crank_ratios[0]), rod_length=2.0)
    np.testing.assert_allclose(p.phi[1, 0], np.asarray(mech.phi(jnp.asarray(p.crank_angle))),
                               rtol=0, atol=1e-15)  # fmt: skip
    grid = phase_portrait_grid([2.0], [0.5], n_samples=9)
    assert grid.phi.shape == (1, 1, 9) and grid.amplitude[0, 0] == pytest.approx(math.atan(0.5))


def test_aero_torque_cycle_is_the_closed_form(run):
    from wingbeat.aero.quasi_steady import flap_torque_closed_form

    c = run[0].aero_cycle
    system = run[0].resolved.system
    a = system.aero
    assert c.torque.shape == (5, 401) and c.flap_frequency == 5.0
    np.testing.assert_allclose(c.phi_dot, system.mechanism.dphi_dtheta(2 * np.pi * 5.0 * c.time)
                               * 2 * np.pi * 5.0, rtol=1e-15)  # fmt: skip
    # hover: ½ ρ c a_N φ̇|φ̇| R⁴/4
    hover = 0.5 * a.rho * a.chord * a.a_N * c.phi_dot * np.abs(c.phi_dot) * a.span**4 / 4
    np.testing.assert_allclose(c.torque[0], hover, rtol=1e-12, atol=1e-18)
    for k, v in enumerate(c.free_streams):
        want = flap_torque_closed_form(c.phi_dot, v, a.span, a.chord, a.a_N, a.rho)
        np.testing.assert_allclose(c.torque[k], want, rtol=1e-15)
    jnp = pytest.importorskip("jax.numpy")
    want = flap_torque_closed_form(jnp.asarray(c.phi_dot), 8.0, a.span, a.chord, a.a_N, a.rho)
    np.testing.assert_allclose(c.torque[-1], np.asarray(want), rtol=1e-13, atol=1e-20)
    one = aero_torque_cycle(system, 10.0, [], n_samples=5)
    assert one.torque.shape == (0, 5)
