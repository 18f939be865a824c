"""Added mass (wingbeat.aero.added_mass) against closed forms that can fail:

- the rectangle's added-inertia and impulse integrals written out by hand;
- Theodorsen's non-circulatory lift and moment at U = 0 (the lift through
  ``PetersInflow.lift``, an independent implementation; the moment as printed), from
  Lagrange's equations on one strip's air energy;
- Sane & Dickinson's (2002) translational added-mass force and stroke torque,
  ``ρπc²/4 ∫ r^k φ̈ sin α dr``, from the air's impulses at ψ̇ = φ̇ = 0;
- the design path: ``aerodynamics.added_mass`` builds the air into the system (and
  ``I_a,yy = (π/2) q_hinge`` for an inertia table), is refused on a prescribed stroke,
  and is off in every bundled case.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
from wingbeat.aero.added_mass import AddedMass, added_mass_of
from wingbeat.aero.peters import PetersInflow
from wingbeat.aero.quasi_steady import RHO_AIR
from wingbeat.cases import CASES
from wingbeat.design.load import load_design
from wingbeat.dynamics.wing_kinematics import angular_velocity_W, stroke_rotation
from wingbeat.errors import DesignError, ParameterError
from wingbeat.geometry.planform import Rectangular

R0, SPAN, CHORD, LE = 2e-3, 16e-3, 4.5e-3, -1.2e-3  # root offset, span, chord, LE y_W [m]


def test_rectangle_closed_forms():
    plan = Rectangular(span=SPAN, chord=CHORD, root_offset=R0, leading_edge_offset=LE)
    am = AddedMass.from_planform(plan, RHO_AIR, n=8)
    k, b2, ym, R1 = np.pi * RHO_AIR, CHORD**2 / 4, LE + CHORD / 2, R0 + SPAN
    I, L = np.asarray(am.inertia_W), np.asarray(am.impulse_W)
    np.testing.assert_allclose(I[1, 1], k * b2 * (R1**3 - R0**3) / 3, rtol=1e-13)
    np.testing.assert_allclose(I[0, 1], -k * b2 * ym * (R1**2 - R0**2) / 2, rtol=1e-13)
    np.testing.assert_allclose(I[1, 0], I[0, 1], rtol=0)
    np.testing.assert_allclose(I[0, 0], k * (b2 * ym**2 + b2**2 / 8) * SPAN, rtol=1e-13)
    np.testing.assert_allclose(L[2, 0], k * b2 * ym * SPAN, rtol=1e-13)
    np.testing.assert_allclose(L[2, 1], -k * b2 * (R1**2 - R0**2) / 2, rtol=1e-13)
    # turning in its own plane moves no air; the impulse is normal to the plate
    assert np.all(I[2] == 0) and np.all(I[:, 2] == 0) and np.all(L[:2] == 0) and L[2, 2] == 0
    # positive semi-definite, rank 2 (a real fluid energy)
    eig = np.linalg.eigvalsh(I)
    assert eig[0] == 0 and eig[1] > 0
    with pytest.raises(ParameterError, match="air_density"):
        AddedMass.from_planform(plan, -1.0)
    # the build differentiates (design sensitivities): linear in ρ, so dI/dρ = I/ρ
    dI = jax.jvp(lambda rho: AddedMass.from_planform(plan, rho, n=8).inertia_W, (RHO_AIR,), (1.0,))[
        1
    ]
    np.testing.assert_allclose(np.asarray(dI), I / RHO_AIR, rtol=1e-13, atol=0)


@pytest.mark.parametrize("a", [-1.0, -0.5, 0.0, 0.3])
def test_one_strip_gives_theodorsen_non_circulatory_loads(a):
    """A strip of unit width at radius r0, pitched about its hinge (a semichords aft of
    mid-chord): plunge ḣ (down = +z_W) is ``−ω_y r0``, pitch α̇ (nose up) is ``ω_x``."""
    b, r0 = 2e-3, 0.01
    am = AddedMass.from_strips([r0], [2 * b], [-(1 + a) * b], [1.0], RHO_AIR)

    def energy(rates):  # T′(ḣ, α̇) per unit span [J/m]
        h_dot, alpha_dot = rates
        return am.kinetic_energy(jnp.stack([alpha_dot, -h_dot / r0, 0.0]))

    rng = np.random.default_rng(3)
    for _ in range(4):
        rates, acc = rng.normal(size=2), rng.normal(size=2) * 1e3
        # d/dt ∂T′/∂(ḣ, α̇): the air's reaction; T′ is quadratic in the rates
        p_dot = jax.jvp(jax.grad(energy), (jnp.asarray(rates),), (jnp.asarray(acc),))[1]
        lift = float(p_dot[0])  # the reaction to accelerating down is up: L = +d/dt ∂T′/∂ḣ
        moment = -float(p_dot[1])  # nose-up moment on the plate
        h_dd, a_dd = acc
        ref_lift = float(PetersInflow(b, a).lift(jnp.zeros(8), 0.0, rates[0], h_dd, 0.0,
                                                 rates[1], a_dd))  # fmt: skip
        ref_moment = np.pi * RHO_AIR * b**2 * (b * a * h_dd - b**2 * (1 / 8 + a**2) * a_dd)
        np.testing.assert_allclose(lift, ref_lift, rtol=1e-12)
        np.testing.assert_allclose(moment, ref_moment, rtol=1e-12)


@pytest.mark.parametrize("psi", [0.0, 0.4, -0.9])
def test_sane_dickinson_translational_added_mass(psi):
    plan = Rectangular(span=SPAN, chord=CHORD, root_offset=R0, leading_edge_offset=LE)
    am = AddedMass.from_planform(plan, RHO_AIR, n=8)
    phi, phi_dd = 0.3, 2.5e5  # [rad], [rad/s²], at rest (φ̇ = ψ̇ = 0)

    def impulses(phi, psi, phi_dot, psi_dot):
        w = angular_velocity_W(phi, psi, phi_dot, psi_dot)
        R = stroke_rotation(phi, psi)
        return R @ (am.impulse_W @ w), R @ (am.inertia_W @ w)

    # rates of change along (φ̇, ψ̇) = 0 with (φ̈, ψ̈) = (phi_dd, 0): only ω̇ contributes
    (P_dot, H_dot) = jax.jvp(lambda u, v: impulses(phi, psi, u, v), (0.0, 0.0), (phi_dd, 0.0))[1]
    alpha = np.pi / 2 - abs(psi)
    R1 = R0 + SPAN
    sd_force = np.pi * RHO_AIR * CHORD**2 / 4 * (R1**2 - R0**2) / 2 * phi_dd * np.sin(alpha)
    sd_torque = np.pi * RHO_AIR * CHORD**2 / 4 * (R1**3 - R0**3) / 3 * phi_dd * np.sin(alpha) ** 2
    np.testing.assert_allclose(np.linalg.norm(P_dot), sd_force, rtol=1e-12)
    # φ̈ > 0 turns the wing about +z_S; the air's moment on it, −Ḣ, opposes that
    np.testing.assert_allclose(-float(H_dot[2]), -sd_torque, rtol=1e-12)


def test_design_switch_builds_the_air_into_the_system():
    path = CASES["drag-parity"].design_path
    off, on = load_design(path), load_design(path, {"aerodynamics.added_mass": True})
    assert not off.system.has_added_mass and on.system.has_added_mass
    air = added_mass_of(on.system.wings[0].aero, 0.0, 0.0)
    q_hinge = on.design.wings.q_hinge if hasattr(on.design.wings, "q_hinge") else None
    if q_hinge is None:  # a left-right pair: the right wing's table
        q_hinge = on.design.wings.right.q_hinge
        air = added_mass_of(on.system.wings[1].aero, 0.0, 0.0)
    np.testing.assert_allclose(float(air.inertia_W[1, 1]), np.pi / 2 * q_hinge, rtol=1e-12)
    # the mass matrix gains exactly the air's inertia, reflected through the linkage
    q = jnp.zeros(len(on.system.coordinate_names))
    dM = np.asarray(on.system.mass_matrix(q) - off.system.mass_matrix(q))
    assert np.all(np.linalg.eigvalsh(0.5 * (dM + dM.T)) >= -1e-18) and np.max(np.diag(dM)) > 0


def test_added_mass_refused_on_a_prescribed_stroke():
    with pytest.raises(DesignError) as err:
        load_design(CASES["tec-free-play"].design_path, {"aerodynamics.added_mass": True})
    assert err.value.key == "aerodynamics.added_mass"


def test_bundled_cases_have_no_added_mass():
    """The papers' models have none; a case turns it on only with a stated reason."""
    for name, case in CASES.items():
        d = load_design(case.design_path)
        assert not getattr(d.design.aerodynamics, "added_mass", False), name


@pytest.mark.parametrize("case", ["drag-parity", "hybrid-actuator"])
def test_air_load_power_is_minus_the_air_energy_rate(case):
    """The air's reported moment on each wing does work ``Σ M_air·ω_S = −dT_a/dt`` at any
    state (Lagrange's equations with T_a; the correlated wings of hybrid-actuator have an
    added inertia that depends on φ, which −dH/dt alone would get wrong)."""
    import equinox as eqx

    system = load_design(CASES[case].design_path, {"aerodynamics.added_mass": True}).system

    @eqx.filter_jit
    def check(q, qd, qdd):
        _, m_S = system.added_mass_loads_S(q, qd, qdd)
        a, ad = system.wing_rates(q, qd)
        power = 0.0
        for i in range(len(system.wings)):
            w = angular_velocity_W(a[i, 0], a[i, 1], ad[i, 0], ad[i, 1])
            power = power + m_S[i] @ (stroke_rotation(a[i, 0], a[i, 1]) @ w)

        def t_air(z, zd):
            b, bd = system.wing_rates(z, zd)
            return sum(added_mass_of(system.wings[i].aero, b[i, 0], b[i, 1]).kinetic_energy(
                angular_velocity_W(b[i, 0], b[i, 1], bd[i, 0], bd[i, 1])) for i in range(2))  # fmt: skip

        return power, jax.jvp(t_air, (q, qd), (qd, qdd))[1]

    n = len(system.coordinate_names)
    rng = np.random.default_rng(7)
    for _ in range(3):
        q = jnp.asarray(rng.uniform(-1e-4, 1e-4, n)).at[1:].set(rng.uniform(-0.5, 0.5, n - 1))
        qd = jnp.asarray(rng.uniform(-0.1, 0.1, n)).at[1:].set(rng.uniform(-300, 300, n - 1))
        qdd = jnp.asarray(rng.normal(size=n) * 1e3)
        power, dT = (float(v) for v in check(q, qd, qdd))
        assert abs(dT) > 0
        np.testing.assert_allclose(power, -dT, rtol=1e-10)


def test_crank_drive_carries_the_air_in_its_stroke_inertia():
    from wingbeat.design.vehicle import crank_drive

    off = load_design(CASES["apparatus"].design_path)
    on = load_design(CASES["apparatus"].design_path, {"aerodynamics.added_mass": True})
    plate = on.design.wings.added_mass(on.design.aerodynamics.air_density)
    gain = crank_drive(on.design).wing_inertia - crank_drive(off.design).wing_inertia
    np.testing.assert_allclose(gain, float(plate.inertia_W[1, 1]), rtol=1e-12)
    span, chord = on.design.wings.span, on.design.wings.chord  # ρπ c²/4 · R³/3
    np.testing.assert_allclose(gain, np.pi * 1.225 * chord**2 / 4 * span**3 / 3, rtol=1e-12)


def test_added_mass_refused_with_the_mfi_studies():
    with pytest.raises(DesignError) as err:
        load_design(CASES["mfi-thorax"].design_path, {"aerodynamics.added_mass": True})
    assert err.value.key == "aerodynamics.added_mass" and "linear thorax" in str(err.value)
