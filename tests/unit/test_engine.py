"""The CasADi + SUNDIALS engine: the array namespace, parameter trees, symbolic linear
algebra, CVODES simulation and periodic steady states (against closed forms), and the
drag-parity equations of motion against the JAX systems they replace.

The JAX comparison uses the values recorded in ``tests/data/engine_reference`` (made by
``scripts/record_engine_reference.py`` from the JAX systems, issue 37) and, while JAX
is still installed, the JAX systems themselves at the same states.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from wingbeat import xp
from wingbeat.engine import IntegratorSettings, OdeEquations, periodic_steady_state, simulate
from wingbeat.engine.linalg import cholesky, constrained_solve, spd_solve
from wingbeat.engine.tree import parameters, structure_key, symbolic_twin

DATA = Path(__file__).resolve().parents[1] / "data" / "engine_reference"


def _fn(inputs, outputs):
    return ca.Function("f", inputs, outputs)


# ---- the array namespace ---------------------------------------------------------------
def test_xp_symbols_evaluate_as_numpy():
    rng = np.random.default_rng(0)
    a_sx, b_sx = ca.SX.sym("a", 6), ca.SX.sym("b", 6)
    A, B = xp.symbols(a_sx), xp.symbols(b_sx)
    a, b = rng.uniform(0.1, 0.9, 6), rng.uniform(-2, 2, 6)

    def expr(m, u, v):
        out = [m.sin(u) * m.cos(v), m.sqrt(u) + m.abs(v), m.arctan2(v, u), m.arccos(u),
               m.where(m.greater(v, 0), m.exp(v), -u), m.clip(v, -0.5, 0.5), m.sign(v) * u**2,
               m.maximum(u, v), m.minimum(u, v), m.deg2rad(m.rad2deg(v)), m.tanh(v) / u]  # fmt: skip
        return [m.stack(out), m.einsum("i,i->", u, v), m.sum(m.stack([u, v], axis=-1), axis=1)]

    sym = expr(xp, A, B)
    f = _fn([a_sx, b_sx], [xp.to_sx(s) for s in sym])
    got = f(a, b)
    want = expr(xp, a, b)  # the numpy branch of the same calls
    for g, w in zip(got, want, strict=True):
        np.testing.assert_allclose(np.asarray(g).ravel(), np.ravel(w), rtol=1e-14, atol=1e-15)
    # and numpy itself, so the numpy branch is not tested against itself only
    np.testing.assert_allclose(want[0][2], np.arctan2(b, a), rtol=0, atol=0)
    np.testing.assert_allclose(want[1], a @ b, rtol=1e-15)


def test_xp_matrix_products_and_shapes_follow_numpy():
    q = ca.SX.sym("q", 2)
    Q = xp.symbols(q)
    from wingbeat.dynamics.wing_kinematics import stroke_rotation

    R = stroke_rotation(Q[0], Q[1])
    assert R.shape == (3, 3) and R.dtype == object
    f = _fn([q], [xp.to_sx(R), xp.to_sx(R.T @ R)])
    R_num, RtR = (np.asarray(v).reshape(3, 3) for v in f([0.3, -0.7]))
    np.testing.assert_allclose(R_num, stroke_rotation(0.3, -0.7), rtol=0, atol=1e-16)
    np.testing.assert_allclose(RtR, np.eye(3), atol=1e-15)
    # from_sx is the inverse of to_sx for a matrix
    M = ca.SX.sym("M", 2, 3)
    back = xp.from_sx(M, (2, 3))
    assert str(back[1, 2].x) == str(M[1, 2])


def test_xp_where_keeps_the_untaken_branch_out_of_values_and_derivatives():
    x = ca.SX.sym("x")
    X = xp.symbols(x)[0]
    safe = xp.where(X > 0, xp.sqrt(xp.where(X > 0, X, 1.0)), 0.0)
    f = _fn([x], [xp.to_sx(safe), ca.gradient(xp.to_sx(safe), x)])
    val, der = (float(v) for v in f(-1.0))
    assert val == 0.0 and der == 0.0
    val, der = (float(v) for v in f(4.0))
    assert val == 2.0 and der == pytest.approx(0.25, rel=1e-15)


def test_xp_refuses_a_python_branch_on_a_symbol():
    X = xp.symbols(ca.SX.sym("x"))[0]
    with pytest.raises(xp.SymbolicBranchError, match="xp.where"):
        if X > 0:
            pass


# ---- parameter trees -------------------------------------------------------------------
def test_parameters_and_twin_of_a_component_tree():
    from wingbeat.aero.passive import LumpedPassiveAero, PassiveAeroIntegrals
    from wingbeat.geometry.planform import Rectangular

    aero = LumpedPassiveAero(
        PassiveAeroIntegrals.from_planform(Rectangular(span=0.016, chord=0.004))
    )
    params = parameters(aero)
    # 7 integrals, A B C, slope offset, C_rd, rho (added_mass None is structure)
    assert len(params) == 14
    assert params.names[0] == "integrals.cr2" and params.names[-1] == "rho"
    assert params.values[params.index("rho")] == aero.rho
    twin = symbolic_twin(aero, xp.symbols(ca.SX.sym("p", 14)))
    assert isinstance(twin.rho, xp.Sym) and twin.added_mass is None
    # the twin's loads equal the component's at the parameter values
    w = ca.SX.sym("w", 3)
    p = ca.SX.sym("p", 14)
    twin = symbolic_twin(aero, xp.symbols(p))
    f_W, m_W = twin.loads_from_omega(xp.symbols(w))
    f = _fn([w, p], [xp.to_sx(f_W), xp.to_sx(m_W)])
    omega = np.array([120.0, -900.0, 1500.0])
    got = [np.asarray(v).ravel() for v in f(omega, params.values)]
    want = aero.loads_from_omega(omega)  # numpy through the same source
    for g, ww in zip(got, want, strict=True):
        np.testing.assert_allclose(g, ww, rtol=1e-13, atol=0)
    with pytest.raises(ValueError, match="more symbols"):
        symbolic_twin(aero, xp.symbols(ca.SX.sym("p", 15)))


def test_structure_key_ignores_numbers_and_sees_structure():
    from wingbeat.dynamics.flapping import DragParityKinematics
    from wingbeat.mechanisms.differential import BalanceBarDifferential

    a = DragParityKinematics(BalanceBarDifferential(3e-4, 2e-3, 5e-4))
    b = DragParityKinematics(BalanceBarDifferential(4e-4, 1e-3, 6e-4))
    c = DragParityKinematics(BalanceBarDifferential(3e-4, 2e-3, 5e-4), reduced=True)
    assert structure_key(a) == structure_key(b)
    assert structure_key(a) != structure_key(c)
    hash(structure_key(a))


# ---- symbolic linear algebra -----------------------------------------------------------
def test_cholesky_solves_match_numpy():
    rng = np.random.default_rng(3)
    n = 5
    Msx, bsx = ca.SX.sym("M", n, n), ca.SX.sym("b", n)
    Gsx, gsx = ca.SX.sym("G", 2, n), ca.SX.sym("g", 2)
    qdd, lam = constrained_solve(Msx, Gsx, bsx, gsx)
    f = _fn([Msx, bsx, Gsx, gsx], [cholesky(Msx), spd_solve(Msx, bsx), qdd, lam])
    A = rng.normal(size=(n, n))
    # entries spanning decades, as in a mass matrix of angles and a metre-scale deflection
    D = np.diag(10.0 ** rng.uniform(-12, -3, n))
    M = np.sqrt(D) @ (A @ A.T + n * np.eye(n)) @ np.sqrt(D)
    b, G, g = rng.normal(size=n), rng.normal(size=(2, n)), rng.normal(size=2)
    L, x, qd, lm = (np.asarray(v) for v in f(M, b, G, g))
    np.testing.assert_allclose(L @ L.T, M, rtol=1e-13, atol=0)
    np.testing.assert_allclose(M @ x.ravel(), b, rtol=1e-10, atol=1e-12 * np.abs(b).max())
    K = np.block([[M, -G.T], [G, np.zeros((2, 2))]])
    ref = np.linalg.solve(K, np.concatenate([b, g]))
    np.testing.assert_allclose(qd.ravel(), ref[:n], rtol=1e-9)
    np.testing.assert_allclose(lm.ravel(), ref[n:], rtol=1e-9)


# ---- solvers against closed forms ------------------------------------------------------
@pytest.fixture(scope="module")
def oscillator():
    """x'' + 2ζω x' + ω² x = F cos(Ω t), parameters (ω, ζ, F, Ω)."""
    t, y, p = ca.SX.sym("t"), ca.SX.sym("y", 2), ca.SX.sym("p", 4)
    w, z, F, W = (p[i] for i in range(4))
    ydot = ca.vertcat(y[1], -2 * z * w * y[1] - w**2 * y[0] + F * ca.cos(W * t))
    return OdeEquations(t, y, p, ydot, ("x", "x_dot"), ("omega", "zeta", "force", "Omega"))


def _oscillator_orbit(pv, time):
    wn, ze, F, W = pv
    H = F / (wn**2 - W**2 + 2j * ze * wn * W)
    return np.real(H * np.exp(1j * W * time)), np.real(1j * W * H * np.exp(1j * W * time))


@pytest.mark.parametrize("stiff", [False, True])
def test_steady_state_of_a_forced_oscillator_is_the_closed_form(oscillator, stiff):
    pv = np.array([2 * np.pi * 3, 0.1, 1.0, 2 * np.pi * 2])
    period = 0.5
    st = IntegratorSettings(rtol=1e-10, atol=1e-13, stiff=stiff)
    for transient in (5, 0):  # after a transient, and Newton from rest (no transient)
        o = periodic_steady_state(oscillator, period, pv, transient_periods=transient,
                                  settings=st, n_samples=51)  # fmt: skip
        assert o.success, o.message
        x, v = _oscillator_orbit(pv, o.time)
        amp = np.max(np.abs(x))
        assert np.max(np.abs(o.state[:, 0] - x)) < 1e-8 * amp
        assert np.max(np.abs(o.state[:, 1] - v)) < 1e-8 * np.max(np.abs(v))
        # the multipliers of a damped oscillator: exp((−ζω ± iω_d) T)
        wd = pv[0] * np.sqrt(1 - pv[1] ** 2)
        exact = np.exp((-pv[1] * pv[0] + 1j * wd) * period)
        np.testing.assert_allclose(np.abs(o.floquet_multipliers), abs(exact), rtol=1e-7)
        np.testing.assert_allclose(np.sort(np.angle(o.floquet_multipliers)),
                                   np.sort([np.angle(exact), -np.angle(exact)]), atol=1e-7)  # fmt: skip
        assert o.stable and o.time[-1] == period
    assert o.iterations >= 1 and o.jacobians >= 2  # Newton did the work from rest
    ds = o.to_xarray()
    assert ds["state"].shape == (51, 2) and ds.attrs["status"] == "success"
    np.testing.assert_array_equal(o.parameters, pv)  # the inputs ride with the result


def test_simulation_conserves_a_pendulums_energy():
    t, y, p = ca.SX.sym("t"), ca.SX.sym("y", 2), ca.SX.sym("p", 1)
    eq = OdeEquations(t, y, p, ca.vertcat(y[1], -p[0] * ca.sin(y[0])), ("a", "a_dot"), ("g",))
    y0 = np.array([2.5, 0.0])  # a large swing: strongly nonlinear
    tr = simulate(eq, y0, 20.0, [9.81], n_samples=401,
                  settings=IntegratorSettings(rtol=1e-11, atol=1e-13))  # fmt: skip
    assert tr.success and tr.message == "completed"
    E = 0.5 * tr.state[:, 1] ** 2 - 9.81 * np.cos(tr.state[:, 0])
    assert np.max(np.abs(E - E[0])) < 1e-8 * abs(E[0])
    assert tr.time[0] == 0.0 and tr.time[-1] == 20.0
    np.testing.assert_array_equal(tr.state[0], y0)
    assert tr.to_xarray()["state"].shape == (401, 2)


def test_orbit_derivatives_of_a_forced_oscillator_are_the_closed_forms(oscillator):
    """dy*/d log p against the closed-form orbit's (differenced at h = 1e-6, error ~1e-10)
    and the monodromy's derivative through the largest multiplier modulus
    ρ = exp(−ζωT) against its closed form, along the four log-parameters (Ω with
    T = 2π/Ω, the period moving with it)."""
    from wingbeat.analysis.sensitivity import floquet_modulus_derivative
    from wingbeat.engine.sensitivity import orbit_derivatives

    pv = np.array([2 * np.pi * 3, 0.1, 1.0, 2 * np.pi * 2])
    period = 2 * np.pi / pv[3]
    st = IntegratorSettings(rtol=1e-10, atol=1e-13)
    o = periodic_steady_state(oscillator, period, pv, transient_periods=5, settings=st,
                              n_samples=2)  # fmt: skip
    directions = np.vstack([np.diag(pv), [0.0, 0.0, 0.0, -period]])
    d = orbit_derivatives(oscillator, o.state[0], period, pv, directions, st, n_samples=21)
    assert d.success, d.message
    tau = np.linspace(0.0, 1.0, 21)

    def samples(q):  # (21, 2) at t = τ T(q), the sample times moving with the period
        return np.stack(_oscillator_orbit(q, tau * 2 * np.pi / q[3]), axis=-1)

    h = 1e-6
    fd = np.stack([(samples(pv * np.exp(h * e)) - samples(pv * np.exp(-h * e))) / (2 * h)
                   for e in np.eye(4)], axis=-1)  # fmt: skip
    assert np.max(np.abs(d.d_state - fd[0])) < 1e-8 * np.max(np.abs(fd[0]))
    np.testing.assert_allclose(
        d.samples, samples(pv), rtol=0, atol=1e-8 * np.max(np.abs(d.samples))
    )
    assert np.max(np.abs(d.d_samples - fd)) < 1e-8 * np.max(np.abs(fd))
    assert d.closure < 1e-7  # M dy* + ∂Φ/∂p d = dy* on the second pass
    rho, d_rho = floquet_modulus_derivative(d.monodromy, d.d_monodromy)
    decay = pv[1] * pv[0] * period  # ζωT
    assert rho == pytest.approx(np.exp(-decay), rel=1e-8)
    # ∂ log ρ/∂ log (ω, ζ, F, Ω) = (−ζωT, −ζωT, 0, +ζωT)
    np.testing.assert_allclose(d_rho / rho, [-decay, -decay, 0.0, decay], rtol=1e-7, atol=1e-9)
    ds = d.to_xarray()
    assert ds["d_monodromy"].shape == (4, 2, 2) and ds.attrs["status"] == "success"
    # an undamped oscillator whose free motion (4 Hz) is also T-periodic: M = I, no
    # isolated orbit, and a result that says so
    undamped = np.array([2 * np.pi * 4, 0.0, 1.0, pv[3]])
    bad = orbit_derivatives(oscillator, o.state[0], period, undamped, directions, st)
    assert not bad.success and "singular" in bad.message
    with pytest.raises(ValueError, match="directions"):
        orbit_derivatives(oscillator, o.state[0], period, pv, directions[:3], st)


def test_failures_are_results_and_bad_arguments_raise(oscillator):
    t, y, p = ca.SX.sym("t"), ca.SX.sym("y", 1), ca.SX.sym("p", 1)
    blow_up = OdeEquations(t, y, p, p[0] * y**2, ("y",), ("k",))  # y = 1/(1 − t): t = 1
    tr = simulate(blow_up, [1.0], 2.0, [1.0], settings=IntegratorSettings(max_steps=2000))
    assert not tr.success and tr.message.startswith("integration failed")
    assert np.all(np.isnan(tr.state))
    o = periodic_steady_state(blow_up, 2.0, [1.0], y_guess=[1.0], transient_periods=1)
    assert not o.success and "transient" in o.message and o.status == "failure"
    pv = np.array([2 * np.pi * 3, 0.1, 1.0, 2 * np.pi * 2])
    o = periodic_steady_state(oscillator, 0.5, pv, transient_periods=0, newton_steps=0)
    assert not o.success and "did not converge" in o.message
    with pytest.raises(ValueError, match="2 components"):
        simulate(oscillator, [0.0], 1.0, pv)
    with pytest.raises(ValueError, match="4 parameters"):
        simulate(oscillator, [0.0, 0.0], 1.0, pv[:3])
    with pytest.raises(ValueError, match="period"):
        periodic_steady_state(oscillator, -1.0, pv)
    with pytest.raises(ValueError, match="finite"):
        simulate(oscillator, [np.nan, 0.0], 1.0, pv)


# ---- drag-parity: the CasADi equations against the JAX systems ------------------------
def _drag_parity_systems():
    """The bundled drag-parity systems: three wing sets, differential free and locked."""
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.studies.differential_lock import locked

    d = load_design(CASES["drag-parity"].design_path)
    out = {}
    for v in d.variants:
        out[f"{v.name}_parity"] = v.resolved.system
        out[f"{v.name}_baseline"] = locked(v.resolved)
    return out


@pytest.fixture(scope="module")
def drag_parity():
    from wingbeat.dynamics.flapping_equations import flapping_equations, flapping_parameters

    systems = _drag_parity_systems()
    return {k: (s, flapping_equations(s), flapping_parameters(s)) for k, s in systems.items()}


def test_drag_parity_equations_equal_the_recorded_jax_ones(drag_parity):
    ref = np.load(DATA / "drag_parity_rhs.npz")
    # one structure per mode: the three wing sets share their equations
    assert drag_parity["uncut_parity"][1] is drag_parity["two_cut_parity"][1]
    assert drag_parity["uncut_parity"][1] is not drag_parity["uncut_baseline"][1]
    for name, (_, eq, p) in drag_parity.items():
        np.testing.assert_array_equal(p, ref[f"{name}_parameters"])
        ts, ys, want = ref[f"{name}_t"], ref[f"{name}_y"], ref[f"{name}_ydot"]
        assert len(ts) >= 100
        got = np.asarray(eq.rhs.map(len(ts))(ts, ys.T, p)).T
        # relative to each state's largest rate over the sample (rates span 1e-1 … 1e7)
        err = np.max(np.abs(got - want) / np.max(np.abs(want), axis=0))
        assert err < 1e-10, (name, err)


def test_drag_parity_equations_equal_the_jax_systems_at_new_states(drag_parity):
    jax = pytest.importorskip("jax")
    rng = np.random.default_rng(11)
    # two structures (the recorded test covers all six): each JAX compile costs seconds
    for name in ("uncut_parity", "two_cut_baseline"):
        system, eq, p = drag_parity[name]
        f = jax.jit(lambda t, y, s=system: s.vector_field(t, y))
        n = len(system.coordinate_names)
        scale = np.array([1e-4, 0.1, 1.0, 1.0][:n] + [0.3, 60.0, 600.0, 600.0][:n])
        if n == 3:
            scale = np.array([1e-4, 1.0, 1.0, 0.3, 600.0, 600.0])
        ys = rng.uniform(-1, 1, (24, 2 * n)) * scale
        ts = rng.uniform(0, system.period, 24)
        want = np.stack([np.asarray(f(t, y)) for t, y in zip(ts, ys, strict=True)])
        got = np.asarray(eq.rhs.map(24)(ts, ys.T, p)).T
        err = np.max(np.abs(got - want) / np.max(np.abs(want), axis=0))
        assert err < 1e-10, (name, err)


def test_drag_parity_orbit_is_more_accurate_than_the_jax_one(drag_parity):
    """The Uncut orbit at the case's rtol 1e-9 is within 1e-6 (relative to each state's
    range) of the orbit at rtol 1e-11; the recorded JAX (Tsit5) orbit agrees with the
    same reference to its own error, and the multipliers agree."""
    ref = np.load(DATA / "drag_parity_rhs.npz")
    system, eq, p = drag_parity["uncut_parity"]
    o = periodic_steady_state(eq, system.period, p, transient_periods=40,
                              settings=IntegratorSettings(1e-9, 1e-12))  # fmt: skip
    r = periodic_steady_state(eq, system.period, p, y_guess=o.state[0], transient_periods=0,
                              settings=IntegratorSettings(1e-11, 1e-14))  # fmt: skip
    assert o.success and r.success, (o.message, r.message)
    rng_ = np.max(np.abs(r.state), axis=0)
    assert np.max(np.abs(o.state - r.state) / rng_) < 1e-6
    jax_orbit = ref["uncut_parity_jax_orbit"]
    assert np.max(np.abs(jax_orbit - r.state) / rng_) < 2e-6  # Tsit5 at rtol 1e-9: 6e-7
    np.testing.assert_allclose(np.abs(o.floquet_multipliers), np.abs(r.floquet_multipliers),
                               rtol=1e-6)  # fmt: skip
    np.testing.assert_allclose(np.abs(o.floquet_multipliers),
                               np.abs(ref["uncut_parity_jax_multipliers"]), rtol=1e-4)  # fmt: skip
    assert o.stable
