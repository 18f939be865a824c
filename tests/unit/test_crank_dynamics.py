"""Motor → gears → crank-slider → wings: equations of motion, energy, steady cycle.

Model: the paper apparatus (Rayman, Jawad & Vejdani) with a representative small
brushed motor and the wing sheet's own inertia. Every reference is derived here
by hand: ∂φ/∂θ from the paper's eq. (4) in numpy (its derivative by complex step),
the hover aerodynamic torque ½ρ c a_N φ̇|φ̇| R⁴/4, and the motor/aero powers from
the constants.

Compile time: equinox's ``filter_jit`` treats Python-float leaves as static, so
every model with different float values would recompile the solvers (~10 s each).
The models below are therefore converted to 0-d array leaves (``_arrays``), which
makes models of the same structure share one compilation. The values are identical.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import simpson
from scipy.interpolate import CubicHermiteSpline
from scipy.optimize import brentq

from wingbeat.actuators.dc_motor import DCMotor
from wingbeat.aero.quasi_steady import RHO_AIR, RectangularWingAero
from wingbeat.analysis.crank_orbit import crank_steady_state, simulate
from wingbeat.dynamics.crank_drive import CrankDrive
from wingbeat.mechanisms.crank_slider import CrankSlider

# ---- constants of the test model (SI) --------------------------------------------------
A_PIVOT = 0.0175
CRANK_R = A_PIVOT / math.sqrt(3.0)
ROD_L = 0.035
K_M, R_M, J_M, B_M = 0.0191, 8.0, 5e-7, 1e-6
N_G = 18.0
SPAN, CHORD, A_N = 0.1, 0.04, 3.4
WING_MASS = SPAN * CHORD * 0.00025 * 1390  # 0.25 mm sheet, 1390 kg/m³
I_W = WING_MASS * SPAN**2 / 3  # thin plate about its root edge
N_W = 2
VOLTAGE = 24.0


def _arrays(tree):
    """Same module with 0-d float arrays as leaves (shared jit compilation, see above)."""
    return jax.tree_util.tree_map(lambda x: jnp.asarray(x, dtype=float), tree)


def build_model(voltage=VOLTAGE, crank_inertia=0.0):
    mech = CrankSlider(a=A_PIVOT, crank_radius=CRANK_R, rod_length=ROD_L)
    motor = DCMotor(torque_constant=K_M, resistance=R_M, rotor_inertia=J_M, viscous_friction=B_M)
    return CrankDrive(
        mechanism=mech,
        motor=motor,
        gear_ratio=N_G,
        wing_inertia=I_W,
        aero=RectangularWingAero(SPAN, CHORD),
        voltage=voltage,
        crank_inertia=crank_inertia,
    )


# ---- hand-derived references ------------------------------------------------------------
def phi_theta(theta):
    """∂φ/∂θ from eq. (4) with h0 = l0 (numpy; works for complex θ, for complex steps)."""
    ra, la = CRANK_R / A_PIVOT, ROD_L / A_PIVOT
    s, c = np.sin(theta), np.cos(theta)
    root = np.sqrt(la**2 - ra**2 * s**2)
    tan_phi = la + ra * c - root
    return (-ra * s + ra**2 * s * c / root) / (1.0 + tan_phi**2)


def phi_theta_theta(theta):
    """∂²φ/∂θ² by complex step of :func:`phi_theta` (exact to rounding, no cancellation)."""
    h = 1e-30
    return np.imag(phi_theta(np.asarray(theta, dtype=float) + 1j * h)) / h


def hand_D(theta, crank_inertia=0.0):
    return N_G**2 * J_M + crank_inertia + N_W * I_W * phi_theta(theta) ** 2


def hand_D_prime(theta):
    return 2.0 * N_W * I_W * phi_theta(theta) * phi_theta_theta(theta)


def hover_aero_torque(phi_dot):
    return 0.5 * RHO_AIR * CHORD * A_N * phi_dot * np.abs(phi_dot) * SPAN**4 / 4.0


def hand_Q(theta, theta_dot, voltage=VOLTAGE):
    i = (voltage - K_M * N_G * theta_dot) / R_M
    motor = N_G * (K_M * i - B_M * N_G * theta_dot)
    pt = phi_theta(theta)
    return motor - N_W * hover_aero_torque(pt * theta_dot) * pt


def random_states(n=16, seed=20240601):
    rng = np.random.default_rng(seed)
    theta = rng.uniform(0.0, 2 * np.pi, n)
    # from stall-ish to beyond the no-load speed (≈ 68.6 rad/s at the crank), and backwards
    theta_dot = rng.uniform(-20.0, 120.0, n)
    return theta, theta_dot


# ---- shared, expensive results ----------------------------------------------------------
@pytest.fixture(scope="module")
def model():
    return _arrays(build_model())


@pytest.fixture(scope="module")
def orbit(model):
    return crank_steady_state(model)


@pytest.fixture(scope="module")
def transient(model):
    # from rest; the speed-up time constant D/(N_g² k²/R) ≈ 11 ms, and the cycle's
    # multiplier ~2e-4 per turn, so the last of the ~6.5 turns are steady to ~1e-20.
    return simulate(model, 0.6, n_samples=12001)


# ---- inertia and equation of motion ------------------------------------------------------
def test_generalized_inertia_matches_hand_formula():
    jc = 3e-6  # a non-zero crank inertia so that the J_c term is exercised
    m = build_model(crank_inertia=jc)
    theta = np.linspace(0.0, 2 * np.pi, 73)
    D = np.asarray(m.generalized_inertia(theta))
    np.testing.assert_allclose(D, hand_D(theta, jc), rtol=1e-12, atol=0)
    # and the constant part alone at the dead centres (∂φ/∂θ = 0 at θ = 0, π)
    assert D[0] == pytest.approx(N_G**2 * J_M + jc, rel=1e-14)
    assert D[36] == pytest.approx(N_G**2 * J_M + jc, rel=1e-12)


def test_acceleration_satisfies_hand_euler_lagrange(model):
    # T = ½ D(θ) θ̇² ⇒ d/dt ∂T/∂θ̇ − ∂T/∂θ = D θ̈ + ½ D'(θ) θ̇² = Q.
    theta, theta_dot = random_states()
    tdd = np.asarray(model.acceleration(theta, theta_dot))
    lhs = hand_D(theta) * tdd + 0.5 * hand_D_prime(theta) * theta_dot**2
    rhs = hand_Q(theta, theta_dot)
    # every term is evaluated to ~1e-15 relative (complex-step D', closed-form τ;
    # observed residual ≈ 2e-15), so 1e-12 of the largest term is only rounding room.
    scale = np.maximum.reduce([np.abs(hand_D(theta) * tdd), np.abs(lhs - rhs), np.abs(rhs)])
    np.testing.assert_array_less(np.abs(lhs - rhs), 1e-12 * scale)


def test_power_terms_balance_pointwise(model):
    theta, theta_dot = random_states(seed=7)
    p_in, joule, fric, aero, stored = (np.asarray(p) for p in model.power_terms(theta, theta_dot))
    scale = np.max(np.abs([p_in, joule, fric, aero, stored]), axis=0)
    np.testing.assert_array_less(np.abs(p_in - (joule + fric + aero + stored)), 1e-12 * scale)
    # the individual terms against hand formulas
    i = (VOLTAGE - K_M * N_G * theta_dot) / R_M
    np.testing.assert_allclose(p_in, VOLTAGE * i, rtol=1e-14)
    np.testing.assert_allclose(joule, i**2 * R_M, rtol=1e-14)
    np.testing.assert_allclose(fric, B_M * (N_G * theta_dot) ** 2, rtol=1e-14)
    phi_dot = phi_theta(theta) * theta_dot
    np.testing.assert_allclose(
        aero, N_W * hover_aero_torque(phi_dot) * phi_dot, rtol=1e-12, atol=1e-300
    )
    assert np.all(aero >= 0.0) and np.all(joule >= 0.0)


def test_power_balance_along_simulated_trajectory(transient):
    tr = transient
    assert tr.success
    t, th, thd = tr.time, tr.theta, tr.theta_dot
    T = 0.5 * hand_D(th) * thd**2
    dt = t[1] - t[0]
    dTdt = np.gradient(T, dt)
    i = tr.current
    np.testing.assert_allclose(i, (VOLTAGE - K_M * N_G * thd) / R_M, rtol=0, atol=1e-12)
    net = VOLTAGE * i - (i**2 * R_M + B_M * tr.motor_speed**2)
    net -= N_W * hover_aero_torque(tr.phi_dot) * tr.phi_dot
    # Interior points: np.gradient's central difference errs by (a) truncation
    # dt²/6·|T'''|, bounded from the samples' own third differences, and (b) the
    # integrator's ~1e-9 relative noise in the samples, δT ≈ 2e-9·T, amplified by the
    # differencing to δT/dt (≈1.5e-5 W here, the floor seen in the steady part). The
    # observed error reaches ~0.97 of (a)+(b); a factor 3 covers the crude estimates.
    tol = 1e-9
    t3 = np.abs(np.diff(T, 3)) / dt**3  # |T'''| centred between samples k+1 and k+2
    t3_local = np.maximum(t3[:-1], t3[1:])  # both windows touching interior sample k+2
    bound = 3.0 * (dt**2 / 6.0 * t3_local + 2.0 * tol * np.max(T) / dt)
    err = np.abs(dTdt - net)[2:-2]  # interior samples 2 … n−3; endpoints are one-sided
    assert err.shape == bound.shape
    assert np.all(err <= bound)
    # and the bound is meaningful: far below the powers being balanced (72 W at the
    # start, ~2 W in steady flapping)
    assert np.max(bound) < 1e-4 * np.max(np.abs(VOLTAGE * i))
    steady = tr.time[2:-2] > 0.2
    assert np.max(bound[steady]) < 1e-3 * np.min(np.abs(VOLTAGE * i[2:-2][steady]))


# ---- steady cycle -------------------------------------------------------------------
def test_cycle_energy_balance(orbit):
    o = orbit
    assert o.success
    # the result carries the operating point it was computed at
    assert o.voltage == VOLTAGE and o.to_xarray().attrs["voltage_V"] == VOLTAGE
    wd = o.theta_dot
    p_in = VOLTAGE * o.current
    losses = o.current**2 * R_M + B_M * o.motor_speed**2 + N_W * o.aero_torque * o.phi_dot
    # time integrals over one cycle as crank-angle integrals (dt = dθ/θ̇); Simpson on
    # 721 samples of a smooth periodic integrand is accurate to ≪1e-9
    e_in = simpson(p_in / wd, x=o.crank_angle)
    e_out = simpson(losses / wd, x=o.crank_angle)
    # ΔT = ½D(0)(θ̇_end² − θ̇_start²) over a cycle is zero to the Newton residual
    dT = 0.5 * hand_D(0.0) * (wd[-1] ** 2 - wd[0] ** 2)
    assert abs(dT) < 1e-9 * e_in
    # the samples come from 1e-9-tolerance solves (observed mismatch ≈ 3e-9); 1e-7 is
    # tighter than the 1e-6 the steady-state accuracy needs, yet 30× above the noise
    assert e_in == pytest.approx(e_out, rel=1e-7)
    # the period is the same crank-angle integral of 1/θ̇
    assert simpson(1.0 / wd, x=o.crank_angle) == pytest.approx(o.period, rel=1e-9)
    # the period comes from the time-domain shooting, the samples from a separate
    # crank-angle integration: two integrations at 1e-9 that agree to ~1e-9
    assert o.time[-1] == pytest.approx(o.period, rel=1e-8)


def test_orbit_converged_stable_thirty_degrees(orbit):
    o = orbit
    assert o.success and o.message == "converged"
    assert o.residual < 1e-6
    assert o.stable and 0.0 < o.floquet_multiplier < 1.0
    assert math.isfinite(o.frequency) and o.frequency == pytest.approx(1.0 / o.period)
    # the samples include θ = 0 and θ = π (dead centres) where φ = ±30° exactly
    assert o.stroke_amplitude == pytest.approx(math.radians(30.0), abs=1e-12)


def floquet_closed_form(theta, theta_dot):
    """Non-trivial multiplier of the crank-angle return map, derived by hand.

    With E = T = ½ D θ̇², dE/dθ = Q(θ, θ̇) (T is quadratic in θ̇, so dT/dt = Q θ̇). A
    perturbation obeys d δE/dθ = (∂Q/∂θ̇) δθ̇ = (∂Q/∂θ̇)/(D θ̇) δE, and D, θ̇ return to
    their values after a turn, so μ = exp ∮ (∂Q/∂θ̇)/(D θ̇) dθ with
    ∂Q/∂θ̇ = −N_g²(k²/R + B) − n_w τ'(φ̇) (∂φ/∂θ)², τ' = ½ρ c a_N R⁴ |φ̇|/2 (hover).
    """
    pt = phi_theta(theta)
    tau_prime = 0.5 * RHO_AIR * CHORD * A_N * SPAN**4 * np.abs(pt * theta_dot) / 2.0
    dq = -(N_G**2) * (K_M**2 / R_M + B_M) - N_W * tau_prime * pt**2
    return math.exp(simpson(dq / (hand_D(theta) * theta_dot), x=theta))


def test_floquet_multiplier_matches_hand_derivation(orbit):
    mu = floquet_closed_form(orbit.crank_angle, orbit.theta_dot)
    # ln μ ≈ −8.5; Simpson on 721 samples (the integrand has |φ̇|-kinks only at the dead
    # centres, where it is C²) and the 1e-9 solves give ln μ to ≲1e-7 absolute
    assert orbit.floquet_multiplier == pytest.approx(mu, rel=1e-6)


def test_period_equals_crank_turn_time_of_transient(orbit, transient):
    tr = transient
    assert tr.success
    spline = CubicHermiteSpline(tr.time, tr.theta, tr.theta_dot)  # O(dt⁴) interpolation
    k_last = int(tr.theta[-1] // (2 * np.pi))
    crossings = []
    for k in (k_last - 1, k_last):
        target = 2 * np.pi * k
        j = int(np.searchsorted(tr.theta, target))  # θ increases monotonically here
        crossings.append(
            brentq(lambda s, y=target: spline(s) - y, tr.time[j - 1], tr.time[j], xtol=1e-15)
        )
    turn_time = crossings[1] - crossings[0]
    # dt = 5e-5 s: Hermite error ~dt⁴·θ''''/384 ≪ 1e-10 s; both solves at tolerance
    # 1e-9 (observed agreement ≈ 3e-11), so 1e-8 is strict but safe
    assert np.all(np.diff(tr.theta) > 0)
    assert turn_time == pytest.approx(orbit.period, rel=1e-8)


# ---- conservative limit ----------------------------------------------------------------
class NoAero(eqx.Module):
    """Aerodynamics switched off (zero resisting torque, differentiable)."""

    def resisting_torque(self, phi_dot):
        return 0.0 * phi_dot


def test_kinetic_energy_conserved_without_losses():
    # v = 0, B = 0, no aero, and R = 1e15 Ω: the only dissipation left is the motor's
    # electrical damping N_g²k²/R ≈ 1.2e-16 N m s/rad, i.e. ≤ 1.2e-16·(≈60 rad/s)²·2 s
    # ≈ 1e-12 J against T ≈ 0.2 J, so T must stay constant to the integrator's accuracy.
    mech = CrankSlider(a=A_PIVOT, crank_radius=CRANK_R, rod_length=ROD_L)
    motor = DCMotor(torque_constant=K_M, resistance=1e15, rotor_inertia=J_M, viscous_friction=0.0)
    m = _arrays(
        CrankDrive(mech, motor, gear_ratio=N_G, wing_inertia=I_W, aero=NoAero(), voltage=0.0)
    )
    tr = simulate(m, 2.0, theta0=0.3, theta_dot0=50.0, n_samples=2001, rtol=1e-11, atol=1e-11)
    assert tr.success
    T = 0.5 * hand_D(tr.theta) * tr.theta_dot**2
    # θ̇ itself varies by ~1 % (D(θ) does), so T is not a trivially constant signal
    assert np.ptp(tr.theta_dot) > 0.3
    assert tr.theta[-1] > 2 * np.pi * 10
    np.testing.assert_allclose(T, T[0], rtol=1e-8, atol=0)


# ---- motor -----------------------------------------------------------------------------
def test_dc_motor_no_load_speed_and_stall_torque():
    motor = DCMotor(torque_constant=K_M, resistance=R_M, rotor_inertia=J_M, viscous_friction=B_M)
    for v in (3.0, 24.0):
        w0 = float(motor.no_load_speed(v))
        i = (v - K_M * w0) / R_M
        # torque balance with no load: k i = B ω, to rounding
        assert K_M * i == pytest.approx(B_M * w0, rel=1e-12)
        assert float(motor.shaft_torque(v, w0)) == pytest.approx(0.0, abs=1e-15)
        assert float(motor.stall_torque(v)) == pytest.approx(K_M * v / R_M, rel=1e-15)
        assert float(motor.electromagnetic_torque(v, 0.0)) == pytest.approx(
            K_M * v / R_M, rel=1e-15
        )
    assert float(motor.effective_damping()) == pytest.approx(B_M + K_M**2 / R_M, rel=1e-15)


# ---- failure reporting -------------------------------------------------------------------
def test_orbit_failure_is_reported_not_raised():
    # Finding a load the motor "cannot drive": with no gravity and no static friction
    # the stall torque k v/R > 0 always exceeds the aerodynamic torque near θ̇ = 0
    # (τ ∝ φ̇²), so θ̈ > 0 whenever θ̇ = 0 and the crank creeps round for ANY v > 0:
    # v = 0.01 V converges (period ≈ 221 s), and so does a chord of 1e4 m (≈ 1.4 s; the
    # aero torque vanishes at the dead centres). The genuinely cycle-free setting is
    # v = 0: no drive torque, the only steady state is rest, so no forward-turning
    # cycle exists. (A chord of 1e8 m also fails, but only by exhausting max_steps.)
    m = _arrays(build_model(voltage=0.0))
    o = crank_steady_state(m)
    assert o.success is False
    assert isinstance(o.message, str) and o.message and o.message != "converged"
    assert math.isnan(o.frequency) and math.isnan(o.period)
    assert np.all(np.isnan(o.theta_dot))


def test_slow_orbit_is_reported_stable():
    # At 0.01 V the cycle takes ~221 s while perturbations decay on D/(N_g²k²/R) ≈ 11 ms,
    # so μ = exp ∮ (∂Q/∂θ̇)/(D θ̇) dθ underflows to 0; every forward cycle of this model
    # has 0 < μ < 1 because ∂Q/∂θ̇ < 0 everywhere (see floquet_closed_form).
    o = crank_steady_state(_arrays(build_model(voltage=0.01)))
    assert o.success
    assert floquet_closed_form(o.crank_angle, o.theta_dot) < 1e-100
    assert o.stable


@pytest.mark.parametrize("voltage", [6.0, 24.0])
def test_general_shooting_agrees_with_the_angle_domain_return_map(voltage):
    # two independent formulations of the same cycle: wingbeat's general autonomous
    # shooting in time (unknowns θ0, θ̇0, T; section θ = θ0; shift 2π) and Newton on the
    # 1-D crank-angle return map θ̇(θ0) → θ̇(θ0 + 2π) whose derivative is μ
    from wingbeat.analysis.crank_orbit import _solve_angle_map, _solve_general

    m = _arrays(build_model(voltage=voltage))
    w_g, t_g, _, _, mu_g, ok_g = _solve_general(m, 0.0, 1e-10, 1e-10, 3, 40)
    w_a, t_a, _, _, mu_a, ok_a = _solve_angle_map(m, 0.0, 1e-10, 1e-10, 3, 40)
    assert bool(ok_g) and bool(ok_a)
    assert float(t_g) == pytest.approx(float(t_a), rel=1e-8)
    assert float(w_g) == pytest.approx(float(w_a), rel=1e-7)
    assert float(mu_g) == pytest.approx(float(mu_a), rel=1e-4, abs=1e-9)


def test_liouville_multiplier_equals_the_monodromy_determinant():
    # μ from Liouville's formula (what periodic_orbit reports) against the product of the
    # eigenvalues of the 2 × 2 monodromy from forward-mode tangents (non-stiff: 24 V)
    from wingbeat.analysis.crank_orbit import _liouville_multiplier, _solve_general
    from wingbeat.analysis.periodic import periodic_orbit as general

    m = _arrays(build_model(voltage=24.0))
    w0, period, _, _, mu, ok = _solve_general(m, 0.0, 1e-10, 1e-10, 3, 40)
    sol = general(m, jnp.stack([0.0, w0]), float(period), shift=[2 * np.pi, 0.0],
                  phase_index=0, transient_periods=0, rtol=1e-10, atol=1e-10)  # fmt: skip
    assert sol.success, sol.message
    assert float(np.real(np.prod(sol.floquet_multipliers))) == pytest.approx(float(mu), rel=1e-5)
    assert sol.max_multiplier == pytest.approx(float(mu), rel=1e-5)
    mu_again, mu_ok = _liouville_multiplier(m, w0, 0.0, 1e-10, 1e-10)
    assert bool(mu_ok) and float(mu_again) == pytest.approx(float(mu))
