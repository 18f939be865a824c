"""The CasADi engine on the crank drive and on autonomous orbits: the crank components
written with ``xp``, the apparatus's equations of motion against the JAX ``CrankDrive``
they replace, and ``engine.orbit.periodic_orbit`` (unknown period, phase condition,
advancing angle, Floquet multipliers with the trivial one identified) against closed
forms and against today's JAX orbits of the case.

The JAX comparison uses the values recorded in
``tests/data/engine_reference/apparatus_rhs.npz`` (made by
``scripts/record_engine_reference_crank.py`` from the JAX systems, issue 37) and, while
JAX is still installed, the JAX drive itself at new states.
"""

from __future__ import annotations

import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import simpson

from wingbeat import xp
from wingbeat.dynamics.crank_equations import (
    SHIFT,
    crank_angle_equations,
    crank_equations,
    crank_initial_state,
    crank_parameters,
    crank_period_guess,
)
from wingbeat.engine import IntegratorSettings, OdeEquations, Orbit, simulate
from wingbeat.engine.orbit import AutonomousOrbit, periodic_orbit
from wingbeat.engine.tree import parameters, symbolic_twin

REF = Path(__file__).resolve().parents[1] / "data" / "engine_reference" / "apparatus_rhs.npz"


def _sym(n, name="x"):
    sx = ca.SX.sym(name, n)
    return sx, xp.symbols(sx)


# ---- the components on symbols ---------------------------------------------------------
def test_crank_slider_ratio_is_the_derivative_of_its_angle():
    """The written-out ∂φ/∂θ equals CasADi's AD of φ(θ) (for h0 = l0 and h0 ≠ l0), and the
    symbolic φ equals the numeric one."""
    from wingbeat.mechanisms.crank_slider import CrankSlider

    th, TH = _sym(1, "theta")
    thetas = np.linspace(-2 * np.pi, 4 * np.pi, 97)
    for h0 in (None, 0.041):
        mech = CrankSlider(a=0.0175, crank_radius=0.010, rod_length=0.035, h0=h0)
        phi = xp.to_sx(mech.phi(TH[0]))
        f = ca.Function("f", [th], [phi, xp.to_sx(mech.dphi_dtheta(TH[0])), ca.jacobian(phi, th)])
        val, ratio, ad = (np.asarray(v).ravel() for v in f.map(thetas.size)(thetas))
        np.testing.assert_allclose(val, mech.phi(thetas), rtol=0, atol=1e-15)
        np.testing.assert_allclose(ratio, ad, rtol=0, atol=1e-15)
        assert np.ptp(ratio) > 0.5  # a real signal, not zeros


def test_stroke_torque_on_symbols_equals_numbers_on_both_branches():
    """Closed-form and strip torques built on symbols equal their numpy evaluation, on the
    series branch (η ≤ 0.5), the closed-form branch, hover and φ̇ = 0, with finite
    derivatives at φ̇ = 0 (where CVODES's Jacobian is taken at every stroke reversal)."""
    from wingbeat.aero.coefficients import NormalForceSine
    from wingbeat.aero.quasi_steady import RectangularWingAero, StripWingAero

    aero = RectangularWingAero(span=0.1, chord=0.04)
    nodes, weights = np.polynomial.legendre.leggauss(24)
    r = 0.05 * (nodes + 1.0)
    strips = StripWingAero(r=r, c=np.full(24, 0.04), w=0.05 * weights,
                           coefficients=NormalForceSine(3.4))  # fmt: skip
    rates = np.array([0.0, 1e-3, -2.0, 15.0, -39.0, 400.0])  # η = 0 … 10 at 4 m/s
    for model in (aero, strips):
        n = len(parameters(model))
        p, P = _sym(n, "p")
        w, W = _sym(1, "phi_dot")
        twin = symbolic_twin(model, P)
        tau = xp.to_sx(twin.resisting_torque(W[0]))
        f = ca.Function("f", [w, p], [tau, ca.jacobian(tau, w)])
        for v_inf in (0.0, 4.0):
            pv = parameters(model).values.copy()
            pv[parameters(model).index("v_inf")] = v_inf
            num = symbolic_twin(model, pv)  # the same model with these numbers
            got, der = (np.asarray(v).ravel() for v in f.map(rates.size)(rates, pv))
            np.testing.assert_allclose(got, num.resisting_torque(rates), rtol=1e-13, atol=1e-20)
            assert np.all(np.isfinite(der)) and np.all(der >= 0)
    # strips and closed form: the same integral at hover (Gauss-Legendre, 24 nodes)
    np.testing.assert_allclose(strips.resisting_torque(rates), aero.resisting_torque(rates),
                               rtol=1e-12)  # fmt: skip


# ---- the apparatus: equations against the JAX drive ------------------------------------
@pytest.fixture(scope="module")
def apparatus():
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design

    d = load_design(CASES["apparatus"].design_path)
    s = d.system
    return d, s, crank_equations(s), crank_parameters(s)


@pytest.fixture(scope="module")
def ref():
    return np.load(REF)


def test_crank_equations_equal_the_recorded_jax_ones(apparatus, ref):
    d, system, eq, p = apparatus
    assert tuple(ref["parameter_names"]) == eq.parameter_names == parameters(system).names
    np.testing.assert_array_equal(p, ref["apparatus_parameters"])
    # one structure: the other operating point reuses these equations with its numbers
    other = symbolic_twin(system, ref["apparatus_wind_parameters"])
    assert crank_equations(other) is eq
    for name in ("apparatus", "apparatus_wind"):
        ts, ys, want = ref[f"{name}_t"], ref[f"{name}_y"], ref[f"{name}_ydot"]
        assert len(ts) >= 128
        got = np.asarray(eq.rhs.map(len(ts))(ts, ys.T, ref[f"{name}_parameters"])).T
        # relative to each state's largest rate over the sample (θ̈ up to 1e4 rad/s²)
        err = np.max(np.abs(got - want) / np.max(np.abs(want), axis=0))
        assert err < 1e-10, (name, err)  # measured 3.7e-16
    assert not ca.depends_on(eq.ydot, eq.t)  # autonomous: a constant supply


def test_crank_equations_equal_the_jax_drive_at_new_states(apparatus, ref):
    jax = pytest.importorskip("jax")
    from wingbeat.analysis.periodic import arrays_as_leaves

    _, system, eq, p = apparatus
    # the model is an argument: both operating points share one compilation
    field = jax.jit(jax.vmap(lambda m, y: m.vector_field(0.0, y), in_axes=(None, 0)))
    rng = np.random.default_rng(12)
    for pv in (p, ref["apparatus_wind_parameters"]):
        model = arrays_as_leaves(symbolic_twin(system, pv))
        ys = np.stack([rng.uniform(-np.pi, 3 * np.pi, 24), rng.uniform(-30, 110, 24)], axis=1)
        want = np.asarray(field(model, ys))
        got = np.asarray(eq.rhs.map(24)(np.zeros(24), ys.T, pv)).T
        assert np.max(np.abs(got - want) / np.max(np.abs(want), axis=0)) < 1e-10


def test_crank_outputs_equal_the_recorded_jax_signals(apparatus, ref):
    """At the recorded JAX orbit's samples (θ, θ̇): the wing angle, rates, motor and
    aerodynamic signals of the CasADi outputs equal those of the JAX crank orbit."""
    _, _, eq, p = apparatus
    theta, rate = ref["jax_crank_theta"], ref["jax_crank_theta_dot"]
    names = ("phi", "phi_dot", "phi_ddot", "current", "motor_torque", "motor_speed",
             "aero_stroke_torque")  # fmt: skip
    keys = ("phi", "phi_dot", "phi_ddot", "current", "motor_torque", "motor_speed", "aero_torque")
    outs = eq.output_function(names).map(theta.size)(0.0, np.stack([theta, rate]), p)
    for name, key, got in zip(names, keys, outs, strict=True):
        want = ref[f"jax_crank_{key}"]
        got = np.asarray(got).ravel()
        assert np.max(np.abs(got - want)) < 1e-12 * np.max(np.abs(want)), name


def test_crank_angle_equations_are_the_time_equations_divided_by_the_rate(apparatus, ref):
    _, system, eq, p = apparatus
    ea = crank_angle_equations(system)
    assert crank_angle_equations(system) is ea and ea.state_names == ("time", "theta_dot")
    ys = ref["apparatus_y"][:128]
    ys = ys[ys[:, 1] > 1.0]  # forward-turning states
    n = len(ys)
    f = np.asarray(eq.rhs.map(n)(np.zeros(n), ys.T, p)).T
    z = np.stack([np.full(n, 0.3), ys[:, 1]])  # the time does not enter
    g = np.asarray(ea.rhs.map(n)(ys[:, 0], z, p)).T
    np.testing.assert_allclose(g[:, 0], 1.0 / ys[:, 1], rtol=1e-15)
    np.testing.assert_allclose(g[:, 1], f[:, 1] / ys[:, 1], rtol=1e-14)


# ---- autonomous orbits: closed forms ---------------------------------------------------
@pytest.fixture(scope="module")
def hopf():
    """ṙ = λ r (1 − r²), θ̇ = ω in Cartesian (x, y), and ż = −κ z: the limit cycle r = 1,
    z = 0 with period 2π/ω and multipliers 1 (trivial), exp(−2λT), exp(−κT)."""
    t, y, p = ca.SX.sym("t"), ca.SX.sym("y", 3), ca.SX.sym("p", 3)
    lam, om, kap = p[0], p[1], p[2]
    r2 = y[0] ** 2 + y[1] ** 2
    ydot = ca.vertcat(lam * y[0] * (1 - r2) - om * y[1], lam * y[1] * (1 - r2) + om * y[0],
                      -kap * y[2])  # fmt: skip
    return OdeEquations(t, y, p, ydot, ("x", "y", "z"), ("lambda", "omega", "kappa"))


@pytest.mark.parametrize(
    ("phase_index", "transient", "y_guess", "guess", "stiff"),
    [
        (None, 10, (0.3, 0.2, 0.5), 1.2, False),  # plane phase condition after a transient
        (0, 10, (0.3, 0.2, 0.5), 0.9, False),  # the section x = x_ref
        (None, 0, (1.0, 0.0, 0.01), 1.1, False),  # Newton from the guess (warm start)
        (None, 10, (0.3, 0.2, 0.5), 1.2, True),  # BDF
    ],
)
def test_orbit_of_the_hopf_normal_form_is_the_closed_form(hopf, phase_index, transient, y_guess,
                                                          guess, stiff):  # fmt: skip
    pv = np.array([0.7, 2 * np.pi * 3, 2.0])
    T = 2 * np.pi / pv[1]
    st = IntegratorSettings(rtol=1e-10, atol=1e-13, stiff=stiff)
    o = periodic_orbit(hopf, guess * T, pv, y_guess, phase_index=phase_index,
                       transient_periods=transient, settings=st, n_samples=101)  # fmt: skip
    assert isinstance(o, Orbit) and isinstance(o, AutonomousOrbit) and o.autonomous
    assert o.success, o.message
    err = 1e-9 if not stiff else 1e-8  # measured 4e-11 (Adams), 4e-10 (BDF)
    assert o.period == pytest.approx(T, rel=err)
    # the samples: x + iy = exp(i(ωt + φ0)), z = 0 (measured 4e-9 Adams, 1.6e-8 BDF)
    phase0 = np.arctan2(o.state[0, 1], o.state[0, 0])
    exact = np.exp(1j * (phase0 + pv[1] * o.time))
    assert np.max(np.abs(o.state[:, 0] + 1j * o.state[:, 1] - exact)) < 10 * err
    assert np.max(np.abs(o.state[:, 2])) < 1e-12
    # multipliers: the trivial 1 identified, the others exp(−2λT) and exp(−κT)
    want = np.sort([np.exp(-2 * pv[0] * T), np.exp(-pv[2] * T)])
    assert o.trivial_index == 0 and abs(o.trivial_multiplier - 1.0) < 1e-7
    np.testing.assert_allclose(np.sort(np.abs(o.nontrivial_multipliers)), want, rtol=1e-6)
    assert o.liouville_multiplier == pytest.approx(np.prod(want), rel=1e-7)
    assert o.stable and o.max_multiplier == pytest.approx(want[-1], rel=1e-6)
    assert o.frequency == pytest.approx(1 / T, rel=err)
    assert o.time[0] == 0.0 and o.time[-1] == o.period and o.iterations + o.jacobians >= 1
    ds = o.to_xarray()
    assert ds["state"].shape == (101, 3) and ds.attrs["status"] == "success"
    np.testing.assert_array_equal(o.parameters, pv)  # the inputs ride with the result
    np.testing.assert_array_equal(o.y_guess, y_guess)


def _adler():
    """θ̇ = Ω + a sin θ (an advancing angle whose speed varies), u̇ = −k u: period
    2π/√(Ω² − a²), θ(t) in closed form, multipliers 1 (trivial) and exp(−kT)."""
    t, y, p = ca.SX.sym("t"), ca.SX.sym("y", 2), ca.SX.sym("p", 3)
    ydot = ca.vertcat(p[0] + p[1] * ca.sin(y[0]), -p[2] * y[1])
    return OdeEquations(t, y, p, ydot, ("theta", "u"), ("Omega", "a", "k"))


@pytest.mark.parametrize("phase_index", [None, 0])
def test_orbit_of_an_advancing_angle_is_the_closed_form(phase_index):
    eq = _adler()
    Om, a, k = 10.0, 6.0, 3.0
    pv = np.array([Om, a, k])
    w = math.sqrt(Om**2 - a**2)
    T = 2 * np.pi / w
    st = IntegratorSettings(rtol=1e-10, atol=1e-13)
    # the guess is the mean speed Ω's turn, 20 % off; the transient ends after 5 turns
    o = periodic_orbit(eq, 2 * np.pi / Om, pv, [0.3, 1.0], shift=SHIFT, phase_index=phase_index,
                       transient_periods=5, settings=st, n_samples=65)  # fmt: skip
    assert o.success, o.message
    assert o.period == pytest.approx(T, rel=1e-8)  # measured 1.2e-9
    assert 0.0 <= o.state[0, 0] < 2 * np.pi  # reduced to the first turn
    np.testing.assert_allclose(o.state[-1] - o.state[0], SHIFT, atol=1e-7)
    # tan(θ/2) = (w tan(w(t − t0)/2) − a)/Ω, with t0 from the start
    c0 = np.arctan((Om * np.tan(o.state[0, 0] / 2) + a) / w)
    theta = 2 * np.arctan((w * np.tan(w * o.time / 2 + c0) - a) / Om)
    d = np.angle(np.exp(1j * (o.state[:, 0] - theta)))
    assert np.max(np.abs(d)) < 1e-7
    assert o.trivial_multiplier == pytest.approx(1.0, abs=1e-7)
    assert o.max_multiplier == pytest.approx(math.exp(-k * T), rel=1e-7)
    np.testing.assert_array_equal(o.shift, SHIFT)


def test_orbit_failures_are_results_and_bad_arguments_raise(hopf):
    pv = np.array([0.7, 2 * np.pi * 3, 2.0])
    T = 1 / 3
    o = periodic_orbit(hopf, T, pv, [0.3, 0.2, 0.5], newton_steps=0, transient_periods=0)
    assert not o.success and "did not converge" in o.message and o.status == "failure"
    assert np.all(np.isnan(o.state)) and not o.stable
    o = periodic_orbit(hopf, T, pv, [0.0, 0.0, 0.0])  # the equilibrium at the origin
    assert not o.success and "equilibrium" in o.message
    t, y, p = ca.SX.sym("t"), ca.SX.sym("y", 1), ca.SX.sym("p", 1)
    blow_up = OdeEquations(t, y, p, p[0] * y**2, ("y",), ("k",))  # y = 1/(1 − t): t = 1
    o = periodic_orbit(blow_up, 2.0, [1.0], [1.0], settings=IntegratorSettings(max_steps=2000))
    assert not o.success and o.message.startswith("transient integration failed")
    forced = OdeEquations(t, y, p, -y + ca.sin(p[0] * t), ("y",), ("w",))
    with pytest.raises(ValueError, match="autonomous"):
        periodic_orbit(forced, 1.0, [1.0], [0.0])
    with pytest.raises(ValueError, match="3 components"):
        periodic_orbit(hopf, T, pv, [1.0, 0.0])
    with pytest.raises(ValueError, match="3 parameters"):
        periodic_orbit(hopf, T, pv[:2], [1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="period_guess"):
        periodic_orbit(hopf, -1.0, pv, [1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="shift"):
        periodic_orbit(hopf, T, pv, [1.0, 0.0, 0.0], shift=[1.0, 0.0])
    with pytest.raises(ValueError, match="phase_index"):
        periodic_orbit(hopf, T, pv, [1.0, 0.0, 0.0], phase_index=3)


# ---- the apparatus orbit against references and today's JAX results -------------------
@pytest.fixture(scope="module")
def case_orbit(apparatus):
    """The steady cycle at the case's ``[solver]`` settings, from the no-load speed."""
    d, system, eq, p = apparatus
    sol = d.design.solver
    settings = IntegratorSettings(sol.rtol, sol.absolute_tolerance)
    o = periodic_orbit(eq, crank_period_guess(system), p, crank_initial_state(system),
                       shift=SHIFT, transient_periods=sol.transient_periods,
                       n_samples=sol.samples_per_period, settings=settings)  # fmt: skip
    return o, settings


def _through(eq, p, y0, period, n, rtol):
    """The orbit through the section θ = y0[0] (a warm start at y0) at tolerance rtol."""
    o = periodic_orbit(eq, period, p, y0, shift=SHIFT, phase_index=0, transient_periods=0,
                       n_samples=n, settings=IntegratorSettings(rtol, 1e-3 * rtol))  # fmt: skip
    assert o.success, o.message
    return o


def test_apparatus_orbit_at_the_case_settings_against_a_reference(apparatus, case_orbit):
    """At rtol 1e-9 the cycle is within 1e-6 of each state's range of the cycle at rtol
    1e-11 through the same section (measured: θ 1.3e-10, θ̇ 1.0e-7; period 3e-10)."""
    _, _, eq, p = apparatus
    o, _ = case_orbit
    assert o.success, o.message
    r = _through(eq, p, o.state[0], o.period, o.state.shape[0], 1e-11)
    span = np.ptp(r.state, axis=0)
    assert np.max(np.abs(o.state - r.state) / span) < 1e-6
    assert o.period == pytest.approx(r.period, rel=2e-9)
    # one crank turn per cycle, and the multipliers: the trivial 1, and μ ≈ 2.07e-4
    np.testing.assert_allclose(o.state[-1] - o.state[0], SHIFT, atol=1e-6)
    assert abs(o.trivial_multiplier - 1.0) < 1e-7 and abs(r.trivial_multiplier - 1.0) < 1e-9
    assert o.max_multiplier == pytest.approx(r.max_multiplier, rel=1e-7)  # measured 6e-9
    # the eigenvalue and Liouville's formula agree on a multiplier this large
    mu_eig = np.abs(np.delete(r.floquet_multipliers, r.trivial_index))[0]
    assert mu_eig == pytest.approx(r.liouville_multiplier, rel=1e-6)  # measured 2.4e-10
    assert o.stable and 1e-4 < o.max_multiplier < 1e-3


def test_apparatus_orbit_against_the_recorded_jax_orbit(apparatus, case_orbit, ref):
    """Today's JAX steady state (autonomous shooting, the case's settings) is within its own
    error of the CasADi reference through its start (measured: θ̇ 3.2e-7 of its range,
    period 1.0e-10, non-trivial multiplier from its monodromy 1.5e-7), and so is the
    CasADi cycle at the case's settings through the same start (θ̇ 1.5e-7 from the
    reference, 3.6e-7 from JAX; period 3.9e-10 from JAX)."""
    _, _, eq, p = apparatus
    js, jT = ref["jax_orbit_state"], float(ref["jax_orbit_period"])
    r = _through(eq, p, js[0], jT, js.shape[0], 1e-11)
    span = np.ptp(r.state, axis=0)
    jax_err = np.max(np.abs(js - r.state) / span)
    assert jax_err < 1e-6
    assert jT == pytest.approx(r.period, rel=1e-9)
    jax_mu = np.sort(np.abs(ref["jax_orbit_multipliers"]))[0]
    assert jax_mu == pytest.approx(r.liouville_multiplier, rel=1e-6)
    o = _through(eq, p, js[0], jT, js.shape[0], case_orbit[1].rtol)
    assert np.max(np.abs(o.state - js) / span) < 1e-6
    assert o.period == pytest.approx(jT, rel=1e-9)


def test_apparatus_reported_numbers_against_the_recorded_jax_crank_orbit(apparatus, case_orbit,
                                                                         ref):  # fmt: skip
    """What the case reports, from the CasADi cycle at the case's settings sampled in crank
    angle as the JAX crank orbit is (721 samples): period and flapping frequency, the
    Floquet multiplier, stroke amplitude, motor torque, speed and current peaks, the
    aerodynamic torque peak, and the cycle means of the motor torque and electrical power
    (JAX's own errors, against rtol 1e-12: period 1.3e-10, multiplier 2.6e-9, θ̇ 3.0e-7 of
    its range, torque and current peaks 2.4e-8: the current is a difference of nearly equal
    terms, 3 % of v/R_m)."""
    _, system, eq, p = apparatus
    o, settings = case_orbit
    # the orbit through θ = 0 and one turn of it in crank angle
    z = _through(eq, p, [0.0, o.state[0, 1]], o.period, 2, settings.rtol)
    theta = ref["jax_crank_theta"]
    tr = simulate(crank_angle_equations(system), [0.0, z.state[0, 1]], 2 * np.pi, p,
                  n_samples=theta.size, settings=settings)  # fmt: skip
    assert tr.success
    np.testing.assert_allclose(tr.time, theta, rtol=0, atol=1e-14)
    t_turn, rate = tr.state[:, 0], tr.state[:, 1]
    jT = float(ref["jax_crank_period"])
    assert t_turn[-1] == pytest.approx(z.period, rel=1e-9)
    assert z.period == pytest.approx(jT, rel=1e-9)  # measured 6.3e-10 (JAX's own 1.3e-10)
    assert z.frequency == pytest.approx(1 / jT, rel=1e-9)
    assert z.frequency == pytest.approx(10.857, abs=5e-4)  # docs/cases/apparatus.md
    # measured: μ 1.5e-9 apart (JAX's own error 2.6e-9), sample times 4e-10 T, θ̇ 5e-7 of
    # its range (each about 3e-7 from the rtol 1e-12 reference)
    assert z.max_multiplier == pytest.approx(float(ref["jax_crank_multiplier"]), rel=1e-8)
    np.testing.assert_allclose(t_turn, ref["jax_crank_time"], rtol=0, atol=2e-9 * jT)
    assert np.max(np.abs(rate - ref["jax_crank_theta_dot"])) < 1e-6 * np.ptp(rate)
    names = ("phi", "motor_torque", "motor_speed", "current", "aero_stroke_torque",
             "electrical_power", "aero_power", "kinetic_energy")  # fmt: skip
    outs = (
        crank_angle_equations(system).output_function(names).map(theta.size)(theta, tr.state.T, p)
    )
    s = {n: np.asarray(v).ravel() for n, v in zip(names, outs, strict=True)}
    keys = ("phi", "motor_torque", "motor_speed", "current", "aero_torque")
    jx = {n: ref[f"jax_crank_{k}"] for n, k in zip(names[:5], keys, strict=True)}
    assert np.ptp(s["phi"]) / 2 == pytest.approx(np.ptp(jx["phi"]) / 2, rel=1e-12)
    assert math.degrees(np.ptp(s["phi"]) / 2) == pytest.approx(30.0, rel=1e-6)
    # peaks, measured apart: torque and current 4.6e-9, speed 7e-10, aerodynamic 5.8e-9
    for n, rel in (("motor_torque", 1e-7), ("current", 1e-7), ("motor_speed", 1e-8),
                   ("aero_stroke_torque", 1e-7)):  # fmt: skip
        assert np.max(np.abs(s[n])) == pytest.approx(np.max(np.abs(jx[n])), rel=rel), n

    # cycle means ⟨x⟩ = ∮ x dθ/θ̇ / ∮ dθ/θ̇ on the same grid (Simpson), and exactly from the
    # period: ⟨θ̇⟩ = 2π/T, so ⟨i⟩ = (v − k_m N_g 2π/T)/R_m (1.30693 mN·m, 1.64221 W; the
    # current is 3 % of v/R_m, so ⟨i⟩ carries 40× the period's relative error)
    def mean(x, r, turn):
        return simpson(x / r, x=theta) / turn

    k, R, N, v = (system.motor.torque_constant, system.motor.resistance, system.gear_ratio,
                  system.voltage)  # fmt: skip
    jr, jt = ref["jax_crank_theta_dot"], ref["jax_crank_time"][-1]
    means_in = mean(s["electrical_power"], rate, t_turn[-1])
    for n, factor, jax_signal in (("motor_torque", k, jx["motor_torque"]),
                                  ("electrical_power", v, v * jx["current"])):  # fmt: skip
        exact = factor * (v - k * N * 2 * np.pi / z.period) / R
        ours = mean(s[n], rate, t_turn[-1])
        assert ours == pytest.approx(exact, rel=1e-7), n  # measured 2.8e-8
        assert ours == pytest.approx(mean(jax_signal, jr, jt), rel=1e-7), n  # measured 3.7e-9
        jax_exact = factor * (v - k * N * 2 * np.pi / jT) / R
        assert exact == pytest.approx(jax_exact, rel=1e-7)  # measured 2.7e-8
    # the energy balance over the turn: what the supply gives is lost in the winding, to
    # friction and to the air, or stored (the kinetic energy returns, to the closure)
    losses = R * s["current"] ** 2 + system.motor.viscous_friction * s["motor_speed"] ** 2
    stored = (s["kinetic_energy"][-1] - s["kinetic_energy"][0]) / t_turn[-1]
    balance = mean(s["electrical_power"] - losses - s["aero_power"], rate, t_turn[-1]) - stored
    # measured 1.6e-8 of the 1.64 W supplied (the terms: friction 93 %, air 5 %, winding 2 %)
    assert abs(balance) < 1e-7 * means_in, balance
