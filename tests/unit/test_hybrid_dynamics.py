"""Hybrid-actuator dynamics: correlated quasi-steady aero, the 1-DOF model and the
passive-rotation variant, against independent references.

References built here, not by the library:

- stroke maps φ_i(δ1) from the paper's eq. (1) (:func:`finio_eq1`, a different formula
  from the loop closure the model uses) and their derivatives by central differences;
- a blade-element strip sum in numpy (midpoint rule) of lift ``½ρC_L(rφ̇)²c dr`` along
  ``z_S``, drag against the motion and their moments ``r e_r × dF``, with the
  Whitney–Wood coefficients written out (``C_L = 1.8 sin 2α``, ``C_D = 1.9 − 1.5 cos 2α``);
- the 1-DOF equation of motion derived by hand from ``T = ½ Σ I_i φ̇_i²``,
  ``V = ½kδ²``: ``m δ̈ + ½ m' δ̇² + k δ = F(t) + Σ M_i φ_i'`` with
  ``m = Σ I_i φ_i'²``, ``m' = 2 Σ I_i φ_i' φ_i''``;
- conservation of T + V, the linearised period ``2π √(m(0)/k)``, and the left/right
  mirror symmetry of the airframe loads; the yaw torque (x_B) written out per wing,
  ``±½ρ C_L(α) φ̇² ∫cr³dr cos φ`` (+ left wing, at +y_B; − right);
- for the passive variant, ``ω_W = (ψ̇, −φ̇ cos ψ, φ̇ sin ψ)`` and ``T = ½ ωᵀ I_W ω``.

Compile time: every model is turned into array leaves (``arrays_as_leaves``, without
weak types) so models that differ only in numbers share a compilation: one integrator
without aero, one with, one evaluation of the 1-DOF model, one of the passive model and
``flapping_cycle``'s. The steady state at the design point is reached by a plain
transient (Floquet multipliers ≈ 0.1, so 13 periods shrink the transient below 1e-12)
instead of ``periodic_steady_state``, whose shooting solver alone takes ~35 s to
compile; periodicity is checked explicitly instead.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
from wingbeat.actuators.piezo import LinearPiezoActuator
from wingbeat.aero.coefficients import whitney_wood2010
from wingbeat.aero.correlated import RotationCorrelation, StrokePlaneAero
from wingbeat.aero.quasi_steady import RHO_AIR
from wingbeat.analysis.periodic import PeriodicSolution, arrays_as_leaves, simulate
from wingbeat.dynamics.flapping import FlappingSystem, SinusoidalVoltage, Wing
from wingbeat.dynamics.hybrid import CorrelatedFlappingSystem, HybridKinematics
from wingbeat.geometry import Rectangular
from wingbeat.mechanisms.hybrid_transmission import HybridTransmission, finio_eq1
from wingbeat.studies.flapping_cycle import flapping_cycle

UM = 1e-6
LINKS = dict(L1=400 * UM, L2=300 * UM, L3=300 * UM, L4=450 * UM)  # the paper's
TR = HybridTransmission(**LINKS)
SIDES = ("left", "right")
SPAN, CHORD = 15e-3, 4e-3
I_WING = 93e-12  # stroke inertia per wing at the design point [kg m²]
I_ASYM = np.array([93e-12, 70e-12])  # unequal wings: catches left/right mix-ups
K_ACT = 100.0  # [N/m]
V_AMP, FREQ = 100.0, 30.0
F_PER_V = 20e-3 / V_AMP  # 20 mN force amplitude at 100 V
PHI_REF = np.deg2rad(56.6)  # half the neutral kinematic stroke at δ1 = ±300 µm
COEFFS = whitney_wood2010()


def cl(a):
    return 1.8 * np.sin(2 * a)


def cd(a):
    return 1.9 - 1.5 * np.cos(2 * a)


def alpha_ref(phi, ref, mid=np.pi / 4, end=np.pi / 2, center=0.0):
    """The correlation as documented: quadratic from mid to end at |φ − φ_c| = ref."""
    return mid + (end - mid) * np.minimum(((phi - center) / ref) ** 2, 1.0)


# ---- stroke maps from eq. (1) and their finite differences ------------------------------
_eq1 = jax.jit(lambda d1, d2, side: finio_eq1(d1, d2, side, **LINKS), static_argnums=2)


def phi_eq1(d1, d2, side):
    """φ [rad] of eq. (1) (jitted: eager dispatch would compile op by op per shape)."""
    return np.asarray(_eq1(jnp.asarray(d1, dtype=float), jnp.asarray(d2, dtype=float), side))


def dphi(d1, d2, side, h=1e-7):
    """φ' [rad/m], five-point stencil. φ varies on a ~100 µm scale ℓ: truncation
    ~(h/ℓ)⁴ ≈ 1e-12 and round-off ~1.5 ε φ/h ≈ 3e-9 rad/m ≈ 1e-12 of φ' ≈ 3e3 rad/m."""
    f = lambda x: phi_eq1(x, d2, side)  # noqa: E731
    return (f(d1 - 2 * h) - 8 * f(d1 - h) + 8 * f(d1 + h) - f(d1 + 2 * h)) / (12 * h)


def d2phi(d1, d2, side, h=3e-7):
    """φ'' [rad/m²], five-point stencil: round-off ~5 ε φ/h² ≈ 0.01 rad/m², truncation
    ~(h/ℓ)⁴ φ'' ≈ 1e-10 φ''; ≲ 3e-9 of |φ''| ≈ 8e6 rad/m² in all."""
    f = lambda x: phi_eq1(x, d2, side)  # noqa: E731
    return (-f(d1 - 2 * h) + 16 * f(d1 - h) - 30 * f(d1) + 16 * f(d1 + h) - f(d1 + 2 * h)) / (
        12 * h * h
    )


def reduced_mass(d1, d2, inertia):
    return sum(inertia[i] * dphi(d1, d2, s) ** 2 for i, s in enumerate(SIDES))


# ---- model factories ---------------------------------------------------------------------
def correlated(
    delta2, inertia=(I_WING, I_WING), aero=True, amplitude=V_AMP, aeros=None, corrs=None
):
    wing_aero = StrokePlaneAero.from_planform(Rectangular(span=SPAN, chord=CHORD), COEFFS)
    corr = RotationCorrelation(PHI_REF)
    model = CorrelatedFlappingSystem(
        kinematics=HybridKinematics(TR, delta2),
        stroke_inertia=jnp.asarray(inertia, dtype=float),
        aero=(aeros or (wing_aero, wing_aero)) if aero else None,
        correlations=corrs or (corr, corr),
        actuator=LinearPiezoActuator(K_ACT, F_PER_V),
        drive=SinusoidalVoltage(amplitude, FREQ),
    )
    return _leaves(model)


def _leaves(model):
    """``arrays_as_leaves``, then float64 without weak types: models built from Python
    or NumPy floats then have identical leaf types and share one compilation."""
    return jax.tree_util.tree_map(lambda x: jnp.asarray(x, dtype=float), arrays_as_leaves(model))


# =========================================================================================
# 1. Correlated aerodynamics
# =========================================================================================
class TestRotationCorrelation:
    def test_mid_end_and_beyond(self):
        c = RotationCorrelation(PHI_REF)
        assert float(c.angle_of_attack(0.0)) == pytest.approx(np.pi / 4, abs=1e-15)
        for phi in (PHI_REF, -PHI_REF, 1.3 * PHI_REF, -2.0 * PHI_REF, 3.0):
            assert float(c.angle_of_attack(phi)) == pytest.approx(np.pi / 2, abs=1e-15)

    def test_monotone_and_symmetric_between(self):
        c = RotationCorrelation(PHI_REF, center=0.2)
        x = np.linspace(0.0, PHI_REF, 201)
        up = np.asarray(c.angle_of_attack(0.2 + x))
        down = np.asarray(c.angle_of_attack(0.2 - x))
        assert up[0] == pytest.approx(np.pi / 4, abs=1e-15)
        assert np.all(np.diff(up) > 0)
        np.testing.assert_allclose(up, down, rtol=0, atol=1e-15)
        np.testing.assert_allclose(up, alpha_ref(0.2 + x, PHI_REF, center=0.2), atol=1e-15)
        # half way: mid + (end − mid)/4 = 56.25°
        assert float(c.angle_of_attack(0.2 + PHI_REF / 2)) == pytest.approx(np.deg2rad(56.25))

    def test_custom_angles_and_rotation_sign(self):
        c = RotationCorrelation(1.0, mid_angle=np.deg2rad(30), end_angle=np.deg2rad(80))
        assert float(c.angle_of_attack(0.0)) == pytest.approx(np.deg2rad(30), abs=1e-15)
        assert float(c.angle_of_attack(1.0)) == pytest.approx(np.deg2rad(80), abs=1e-15)
        # ψ = −sign(φ̇)(π/2 − α): trailing edge trails, ψ < 0 while φ̇ > 0
        assert float(c.rotation_angle(0.0, 5.0)) == pytest.approx(-np.deg2rad(60), abs=1e-15)
        assert float(c.rotation_angle(0.0, -5.0)) == pytest.approx(np.deg2rad(60), abs=1e-15)
        assert float(c.rotation_angle(1.5, 5.0)) == pytest.approx(-np.deg2rad(10), abs=1e-15)


def strip_loads(phi, phi_dot, alpha, span=SPAN, chord=CHORD, n=4000, rho=RHO_AIR):
    """Midpoint-rule blade element: Σ strip forces and Σ r e_r × dF (stroke frame S)."""
    dr = span / n
    r = (np.arange(n) + 0.5) * dr
    e_r = np.array([np.cos(phi), np.sin(phi), 0.0])
    e_t = np.array([-np.sin(phi), np.cos(phi), 0.0])  # direction of motion for φ̇ > 0
    q = 0.5 * rho * (r * phi_dot) ** 2 * chord * dr  # dynamic pressure × strip area
    d_f = np.outer(q * cl(alpha), [0.0, 0.0, 1.0]) - np.outer(q * cd(alpha) * np.sign(phi_dot), e_t)
    d_m = np.cross(r[:, None] * e_r, d_f)
    return d_f.sum(0), d_m.sum(0)


class TestStrokePlaneAero:
    aero = StrokePlaneAero.from_planform(Rectangular(span=SPAN, chord=CHORD), COEFFS)

    def test_from_planform_closed_forms(self):
        assert self.aero.cr2 == pytest.approx(CHORD * SPAN**3 / 3, rel=1e-13)
        assert self.aero.cr3 == pytest.approx(CHORD * SPAN**4 / 4, rel=1e-13)
        assert float(self.aero.center_of_pressure) == pytest.approx(0.75 * SPAN, rel=1e-13)
        assert self.aero.rho == pytest.approx(RHO_AIR)

    @pytest.mark.parametrize(
        "phi, phi_dot, alpha",
        [(0.0, 400.0, np.pi / 4), (0.7, 250.0, 1.1), (-0.9, -300.0, 0.6), (2.0, -150.0, np.pi / 2)],
    )
    def test_loads_equal_strip_integration(self, phi, phi_dot, alpha):
        f, m = (np.asarray(v) for v in self.aero.loads_S(phi, phi_dot, alpha))
        f_ref, m_ref = strip_loads(phi, phi_dot, alpha)
        # midpoint rule on ∫r² and ∫r³: relative errors 1/(4n²) and 2/n² ≤ 1.3e-7 (n = 4000)
        np.testing.assert_allclose(f, f_ref, rtol=0, atol=1e-6 * np.linalg.norm(f_ref))
        np.testing.assert_allclose(m, m_ref, rtol=0, atol=1e-6 * np.linalg.norm(m_ref))

    @pytest.mark.parametrize("phi_dot", [300.0, -300.0, 42.0, -1e3])
    def test_drag_opposes_motion_lift_up_and_damping_is_moment_z(self, phi_dot):
        phi, alpha = 0.4, 0.9
        f, m = (np.asarray(v) for v in self.aero.loads_S(phi, phi_dot, alpha))
        e_t = np.array([-np.sin(phi), np.cos(phi), 0.0])
        h = 0.5 * RHO_AIR * phi_dot**2
        assert np.sign(f @ e_t) == -np.sign(phi_dot)
        assert f @ e_t == pytest.approx(
            -np.sign(phi_dot) * h * cd(alpha) * self.aero.cr2, rel=1e-13
        )
        assert f[2] > 0 and f[2] == pytest.approx(h * cl(alpha) * self.aero.cr2, rel=1e-13)
        damping = float(self.aero.stroke_damping(phi_dot, alpha))
        assert m[2] == pytest.approx(damping, rel=1e-14)
        assert damping * phi_dot < 0  # dissipates
        assert damping == pytest.approx(
            -0.5 * RHO_AIR * cd(alpha) * phi_dot * abs(phi_dot) * CHORD * SPAN**4 / 4, rel=1e-12
        )

    def test_lift_is_even_in_phi_dot_drag_odd(self):
        f1, m1 = (np.asarray(v) for v in self.aero.loads_S(0.3, 200.0, 0.8))
        f2, m2 = (np.asarray(v) for v in self.aero.loads_S(0.3, -200.0, 0.8))
        assert f1[2] == pytest.approx(f2[2], rel=1e-15)
        np.testing.assert_allclose(f1[:2], -f2[:2], rtol=1e-15)
        assert m1[2] == pytest.approx(-m2[2], rel=1e-15)


# =========================================================================================
# 2. The 1-DOF correlated model
# =========================================================================================
N_EVAL = 12  # batch size of every _evaluate call (a new shape would recompile)
# one compilation serves every aero-on CorrelatedFlappingSystem (array leaves)
_evaluate = eqx.filter_jit(
    jax.vmap(lambda model, t, y: (model.vector_field(t, y), model.mass_matrix(y[:1])),
             in_axes=(None, 0, 0))
)  # fmt: skip


def _mass(model, d1):
    """M(δ1) [kg] at the given δ1 (at most N_EVAL values), δ̇1 = 0."""
    d1 = np.atleast_1d(d1)
    y = np.zeros((N_EVAL, 2))
    y[: len(d1), 0] = d1
    _, m = _evaluate(model, jnp.zeros(N_EVAL), jnp.asarray(y))
    assert m.shape == (N_EVAL, 1, 1)
    return np.asarray(m)[: len(d1), 0, 0]


def test_mass_matrix_at_neutral_is_twice_inertia_times_ratio_squared():
    model = correlated(0.0)
    r0 = float(dphi(0.0, 0.0, "left"))  # FD of eq. (1), ~1e-12 relative
    assert r0 == pytest.approx(1 / LINKS["L3"], rel=1e-9)  # the closed form 1/L3
    assert float(_mass(model, 0.0)[0]) == pytest.approx(2 * I_WING * r0**2, rel=1e-8)


def test_mass_matrix_off_neutral():
    d1 = np.array([-250.0, 120.0, 290.0, 0.0]) * UM
    for d2 in (40 * UM, -60 * UM, 75 * UM):
        m = _mass(correlated(d2, inertia=I_ASYM), d1)
        expected = reduced_mass(d1, d2, I_ASYM)
        np.testing.assert_allclose(m, expected, rtol=1e-8)
        # the wings' ratios differ here, so swapping the inertias would be caught
        assert np.all(np.abs(reduced_mass(d1, d2, I_ASYM[::-1]) - m) > 1e-4 * m)


@pytest.fixture(scope="module")
def eom_model():
    """Aero on, all left/right ingredients different, δ2 ≠ 0."""
    a_l = StrokePlaneAero.from_planform(Rectangular(span=SPAN, chord=CHORD), COEFFS)
    a_r = StrokePlaneAero.from_planform(Rectangular(span=13e-3, chord=3.5e-3), COEFFS)
    c_l = RotationCorrelation(PHI_REF)
    c_r = RotationCorrelation(0.8, mid_angle=np.deg2rad(40), end_angle=np.deg2rad(85), center=0.1)
    return correlated(40 * UM, inertia=I_ASYM, aeros=(a_l, a_r), corrs=(c_l, c_r))


def test_equation_of_motion_equals_hand_derivation(eom_model):
    d2 = 40 * UM
    rng = np.random.default_rng(7)
    n = N_EVAL
    d1 = rng.uniform(-290, 290, n) * UM
    v = rng.uniform(-0.4, 0.4, n)  # [m/s]: 0.06 m/s is the design point's peak rate
    t = rng.uniform(0, 1 / FREQ, n)
    out, mass = _evaluate(eom_model, jnp.asarray(t), jnp.stack([d1, v], -1))
    out, mass = np.asarray(out), np.asarray(mass)[:, 0, 0]
    np.testing.assert_array_equal(out[:, 0], v)
    # hand derivation
    spans, chords = (SPAN, 13e-3), (CHORD, 3.5e-3)
    alphas = (
        lambda p: alpha_ref(p, PHI_REF),
        lambda p: alpha_ref(p, 0.8, np.deg2rad(40), np.deg2rad(85), 0.1),
    )
    m = np.zeros(n)
    mp = np.zeros(n)
    gen_aero = np.zeros(n)
    for i, s in enumerate(SIDES):
        p, dp, ddp = phi_eq1(d1, d2, s), dphi(d1, d2, s), d2phi(d1, d2, s)
        m += I_ASYM[i] * dp**2
        mp += 2 * I_ASYM[i] * dp * ddp
        w = dp * v  # φ̇_i
        moment = -0.5 * RHO_AIR * cd(alphas[i](p)) * w * np.abs(w) * chords[i] * spans[i] ** 4 / 4
        gen_aero += moment * dp
    drive = F_PER_V * V_AMP * np.sin(2 * np.pi * FREQ * t)
    np.testing.assert_allclose(mass, m, rtol=1e-8)
    terms = np.stack([drive, -K_ACT * d1, -0.5 * mp * v**2, gen_aero])
    expected = terms.sum(0) / m
    scale = np.abs(terms).sum(0) / m
    # FD derivatives: ~1e-12 relative in m, ≲ 3e-9 in m' (see dphi, d2phi)
    np.testing.assert_allclose(out[:, 1], expected, rtol=0, atol=1e-8 * scale.max())
    np.testing.assert_array_less(np.abs(out[:, 1] - expected), 1e-8 * scale)
    # every term is large enough that dropping it (or a factor 2 on it) would be caught
    assert np.all(np.abs(terms[2:]).max(1) > 1e-4 * scale.max())


# ---- free oscillations (aero off, zero drive) -------------------------------------------
FREE_D2 = 40 * UM
N_FREE = 2001  # shared by both free runs: one compilation


@pytest.fixture(scope="module")
def free_model():
    return correlated(FREE_D2, inertia=I_ASYM, aero=False, amplitude=0.0)


def _linear_period():
    return 2 * np.pi * np.sqrt(float(reduced_mass(0.0, FREE_D2, I_ASYM)) / K_ACT)


def test_energy_is_conserved_without_aero_and_drive(free_model):
    t0 = _linear_period()
    sim = simulate(free_model, [200 * UM, 0.0], 20 * t0, n_samples=N_FREE, rtol=1e-11, atol=1e-18)
    assert sim.success
    x = sim.state[:, 0]
    assert np.ptp(x) > 350 * UM  # a large, nonlinear swing through most of the range
    e = np.asarray(jax.vmap(free_model.energy)(jnp.asarray(sim.state)))
    assert e[0] == pytest.approx(0.5 * K_ACT * (200 * UM) ** 2, rel=1e-14)
    # Tsit5 at rtol 1e-11: local errors ~1e-11 per step that partly cancel; 1e-8 allows
    # hundreds of steps' worth of one-signed drift
    assert np.max(np.abs(e / e[0] - 1)) < 1e-8


def test_small_oscillation_period(free_model):
    t0 = _linear_period()
    amp = 1 * UM
    sim = simulate(free_model, [amp, 0.0], 20 * t0, n_samples=N_FREE, rtol=1e-11, atol=1e-18)
    assert sim.success
    x, t = sim.state[:, 0], sim.time
    i = np.nonzero((x[:-1] > 0) & (x[1:] <= 0))[0]
    crossings = t[i] + (t[i + 1] - t[i]) * x[i] / (x[i] - x[i + 1])
    assert len(crossings) >= 19
    period = np.mean(np.diff(crossings))
    # the nonlinear correction is second order in A m'/m ≈ 1e-6 m · 6e3 /m ≈ 6e-3, i.e.
    # ≲ 4e-5; linear interpolation of the crossings (100 samples per period) ≲ 1e-6
    assert period == pytest.approx(t0, rel=1e-4)
    # and the frequency is not the one with the neutral closed form 2I/L3² (δ2 ≠ 0, I_L ≠ I_R)
    naive = 2 * np.pi * np.sqrt(I_ASYM.sum() / LINKS["L3"] ** 2 / K_ACT)
    assert abs(period / naive - 1) > 1e-3


# ---- design point: steady flapping, symmetry and yaw ------------------------------------
N_PER = 100  # samples per period
N_TRANSIENT = 13  # periods before the sampled one; Floquet multipliers ≲ 0.1


@pytest.fixture(scope="module")
def cycles():
    out = {}
    period = 1 / FREQ
    for d2 in (0.0, 50 * UM, -50 * UM):
        model = correlated(d2)
        n_total = (N_TRANSIENT + 1) * N_PER + 1
        sim = simulate(
            model, jnp.zeros(2), (N_TRANSIENT + 1) * period, n_samples=n_total,
            rtol=1e-10, atol=1e-14,
        )  # fmt: skip
        assert sim.success
        last = slice(N_TRANSIENT * N_PER, None)
        sol = PeriodicSolution(
            period=period,
            time=sim.time[last] - N_TRANSIENT * period,
            state=sim.state[last],
            floquet_multipliers=np.zeros(2, complex),
            residual=0.0,
            success=True,
            message="",
        )
        before = sim.state[(N_TRANSIENT - 1) * N_PER]
        out[d2] = (model, sol, flapping_cycle(model, sol), before)
    return out


@pytest.mark.parametrize("d2_um", [0.0, 50.0, -50.0])
def test_transient_reached_the_periodic_state(cycles, d2_um):
    _, sol, cyc, before = cycles[d2_um * UM]
    scale = np.max(np.abs(sol.state), axis=0)
    # one period earlier the state was the same: the transient (0.1^13 ≈ 1e-13) has died
    # out; what is left is the integrator's global error over a period, a few hundred
    # steps at rtol 1e-10: ≲ 1e-8 of the orbit
    np.testing.assert_array_less(np.abs(sol.state[-1] - sol.state[0]), 1e-8 * scale)
    np.testing.assert_array_less(np.abs(sol.state[0] - before), 1e-8 * scale)
    assert 200 * UM < 0.5 * np.ptp(sol.state[:, 0]) < 400 * UM  # a realistic, assembled swing


def test_symmetric_control_gives_equal_strokes_and_no_yaw(cycles):
    _, _, cyc, _ = cycles[0.0]
    # the two wings are computed by the same operations on the same numbers
    np.testing.assert_allclose(cyc.stroke[:, 0], cyc.stroke[:, 1], rtol=0, atol=1e-15)
    yaw = cyc.torque_B[:, :, 0]
    per_wing = np.sqrt(np.mean(yaw**2))
    assert per_wing > 1e-7  # each wing's yaw torque is large; they cancel
    assert abs(cyc.mean_torque_B[0]) < 1e-13 * per_wing
    np.testing.assert_allclose(yaw[:, 0], -yaw[:, 1], rtol=0, atol=1e-13 * per_wing)
    # mirror symmetry also cancels roll (z) and keeps lift equal
    roll = cyc.torque_B[:, :, 2]
    np.testing.assert_allclose(roll[:, 0], -roll[:, 1], atol=1e-13 * np.abs(roll).max())
    np.testing.assert_allclose(cyc.mean_lift[0], cyc.mean_lift[1], rtol=1e-14)


def test_reversed_control_swaps_strokes_and_flips_yaw(cycles):
    _, _, plus, _ = cycles[50 * UM]
    _, _, minus, _ = cycles[-50 * UM]
    # integrator error (rtol 1e-10) over one period: 1e-8 relative is a safe bound
    np.testing.assert_allclose(plus.stroke_pp, minus.stroke_pp[::-1], rtol=1e-8)
    assert plus.stroke_pp[1] > plus.stroke_pp[0] * 1.05  # δ2 > 0: right stroke bigger
    yaw_p, yaw_m = plus.mean_torque_B[0], minus.mean_torque_B[0]
    assert yaw_p == pytest.approx(-yaw_m, rel=1e-7)
    # the bigger right stroke lifts more on the −y_B side: torque −y_B × z_B = −x_B
    assert yaw_p < 0
    assert plus.mean_lift[1] > plus.mean_lift[0]
    assert abs(yaw_p) > 0.01 * np.sqrt(np.mean(plus.torque_B[:, :, 0] ** 2))


@pytest.mark.parametrize("d2_um", [50.0, -50.0])
def test_body_loads_equal_per_wing_lift_and_yaw_written_out(cycles, d2_um):
    d2 = d2_um * UM
    _, sol, cyc, _ = cycles[d2]
    d1, v = sol.state[:, 0], sol.state[:, 1]
    cr2, cr3 = CHORD * SPAN**3 / 3, CHORD * SPAN**4 / 4
    for i, (s, sign) in enumerate(zip(SIDES, (1.0, -1.0), strict=True)):
        phi = phi_eq1(d1, d2, s)
        w = dphi(d1, d2, s) * v
        a = alpha_ref(phi, PHI_REF)
        lift = 0.5 * RHO_AIR * cl(a) * w**2 * cr2
        yaw = sign * 0.5 * RHO_AIR * cl(a) * w**2 * cr3 * np.cos(phi)
        np.testing.assert_allclose(cyc.stroke[:, i], phi, rtol=0, atol=1e-12)
        # equivalent rotation ψ = −sign(φ̇)(π/2 − α) (wing_motion); skip the two turning
        # points, where sign(φ̇) is decided by round-off
        turning = np.abs(w) < 1e-3 * np.abs(w).max()
        psi = -np.sign(w) * (np.pi / 2 - a)
        np.testing.assert_allclose(cyc.rotation[~turning, i], psi[~turning], atol=1e-12)
        # φ̇ from FD of eq. (1): ~1e-12 relative; integrator error does not enter (both
        # sides use the same sampled state); 1e-8 of the peak
        np.testing.assert_allclose(cyc.force_B[:, i, 2], lift, rtol=0, atol=1e-8 * lift.max())
        np.testing.assert_allclose(
            cyc.torque_B[:, i, 0], yaw, rtol=0, atol=1e-8 * np.abs(yaw).max()
        )
        np.testing.assert_array_equal(cyc.aero_torque_B[:, i, 0], cyc.torque_B[:, i, 0])
        assert np.all(cyc.force_B[:, i, 2] >= 0)  # lift up on both half strokes


# =========================================================================================
# 3. Passive-rotation variant
# =========================================================================================
PASSIVE_D2 = 40 * UM


@pytest.fixture(scope="module")
def passive():
    plan = Rectangular(span=SPAN, chord=CHORD)
    wings = []
    for mass, hinge in ((0.6e-6, 0.5e-6), (0.45e-6, 0.7e-6)):  # unequal wings
        props = plan.mass_properties(mass=mass)
        wings.append(
            Wing(
                inertia_W=jnp.asarray(props.inertia_W),
                mass=mass,
                center_W=jnp.asarray(props.center_W),
                hinge_stiffness=hinge,
                aero=None,
            )
        )
    model = FlappingSystem(
        kinematics=HybridKinematics(TR, PASSIVE_D2, passive_rotation=True),
        wings=tuple(wings),
        flexure_stiffness=jnp.zeros(0),
        actuators=(LinearPiezoActuator(K_ACT, F_PER_V),),
        drives=(SinusoidalVoltage(0.0, FREQ),),
    )
    return _leaves(model)


def _passive_power(model, t, y):
    """``(dE/dt, Σ|spring power|, M(q))`` at one state; dE/dt = ∇E · f(y)."""
    f = model.vector_field(t, y)
    q, qd = y[:3], y[3:]
    springs = jnp.sum(jnp.abs(jax.grad(model.potential_energy)(q) * qd))
    return jax.jvp(model.energy, (y,), (f,))[1], springs, model.mass_matrix(q)


_passive_eval = eqx.filter_jit(jax.vmap(_passive_power, in_axes=(None, 0, 0)))
N_PASSIVE = 8
Q_CHECK = np.array([-150 * UM, 0.4, -0.7])  # mass matrix check point


@pytest.fixture(scope="module")
def passive_eval(passive):
    rng = np.random.default_rng(3)
    n = N_PASSIVE
    y = np.column_stack(
        [
            rng.uniform(-280, 280, n) * UM,
            rng.uniform(-1.0, 1.0, (n, 2)),
            rng.uniform(-0.1, 0.1, n),
            rng.uniform(-500, 500, (n, 2)),
        ]
    )
    y[0, :3] = Q_CHECK
    t = rng.uniform(0, 1 / FREQ, n)
    return tuple(np.asarray(v) for v in _passive_eval(passive, jnp.asarray(t), jnp.asarray(y)))


def test_passive_coordinates_and_mass_matrix(passive, passive_eval):
    assert passive.kinematics.coordinate_names == ("delta1", "psi_L", "psi_R")
    q = Q_CHECK
    ang = np.asarray(passive.kinematics.wing_angles(jnp.asarray(q)))
    np.testing.assert_allclose(ang[:, 1], q[1:], rtol=0, atol=0)
    m = passive_eval[2][0]
    expected = np.zeros((3, 3))
    for i, s in enumerate(SIDES):
        inertia = np.asarray(passive.wings[i].inertia_W)
        c, sn = np.cos(q[1 + i]), np.sin(q[1 + i])
        r = float(dphi(q[0], PASSIVE_D2, s))
        np.testing.assert_allclose(ang[i, 0], phi_eq1(q[0], PASSIVE_D2, s), atol=1e-12)
        # ω_W = (ψ̇, −φ' δ̇ cos ψ, φ' δ̇ sin ψ): T = ½ ωᵀ I ω
        b = np.array([0.0, -r * c, r * sn])  # ∂ω/∂δ̇
        e = np.array([1.0, 0.0, 0.0])  # ∂ω/∂ψ̇
        expected[0, 0] += b @ inertia @ b
        expected[0, 1 + i] = expected[1 + i, 0] = e @ inertia @ b
        expected[1 + i, 1 + i] = e @ inertia @ e
    assert np.all(np.abs(expected[0, 1:]) > 0)  # the wings' product of inertia couples ψ, δ1
    # FD of φ' (~1e-12 relative) enters squared: 1e-8 of each entry's natural scale
    tol = 1e-8 * np.sqrt(np.outer(np.diag(expected), np.diag(expected)))
    np.testing.assert_array_less(np.abs(m - expected), tol)


def test_passive_variant_conserves_energy(passive_eval):
    """Hinge and actuator springs only: dE/dt = ∇E · f(y) = 0 at arbitrary states."""
    de, scale, _ = passive_eval
    assert np.all(scale > 1e-7)
    # round-off of a sum of terms of size `scale`: 1e-12 is ~1e4 ε
    np.testing.assert_array_less(np.abs(de), 1e-12 * scale)
