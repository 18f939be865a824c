"""The general :class:`FlappingSystem` built from components, against independent models.

- A geared DC motor + crank-slider + wings held at 90° with the closed-form stroke
  torque is the apparatus model: its vector field must equal :class:`CrankDrive`'s (a
  separately written 1-DOF Lagrangian with the motor and aero terms by hand) at random
  states, and so must the motor outputs.
- The hybrid-actuator case (correlated wings: slender-rod inertia ``diag(0, I, I)`` and
  the stroke-plane aerodynamics at the correlated angle of attack, on the hybrid
  four-bar) is the paper's 1-DOF model: the vector field and the airframe loads must
  equal :class:`CorrelatedFlappingSystem`'s; its passive comparison equals a
  hand-assembled passive system.
- A composition no paper has (the DC motor + crank-slider driving passively rotating
  wings): the power balance ``Σ F_k ẋ_k + P_aero = d(T + V)/dt`` at random states,
  energy conservation along a simulation with the supply and aerodynamics off, and the
  system protocol (autonomous, 2π shift on the crank angle, a speed guess at the motor's
  no-load speed).
- An aerodynamic model with an internal state (a first-order lag of the passive
  moment) is appended to the state; with a lag far below the flapping period the
  motion equals the quasi-steady one.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
from wingbeat.actuators.dc_motor import GearedMotor
from wingbeat.aero.coefficients import whitney_wood2010
from wingbeat.aero.passive import LinearCenterOfPressure, LumpedPassiveAero, PassiveAeroIntegrals
from wingbeat.analysis.periodic import simulate
from wingbeat.cases import CASES
from wingbeat.design.load import load_design, validate
from wingbeat.dynamics.crank_drive import CrankDrive
from wingbeat.dynamics.flapping import (
    ConstantVoltage,
    CrankSliderKinematics,
    FlappingSystem,
    Wing,
)
from wingbeat.dynamics.hybrid import HybridKinematics
from wingbeat.geometry import Rectangular

RNG = np.random.default_rng(20261215)


@pytest.fixture(scope="module")
def crank_pair():
    resolved = load_design(CASES["apparatus"].design_path)
    cd = resolved.system  # the builder's 1-DOF form of this structure
    assert isinstance(cd, CrankDrive)
    wing = Wing(
        inertia_W=jnp.diag(jnp.array([0.3, 1.0, 1.3]) * cd.wing_inertia),
        mass=1e-3,
        center_W=jnp.array([0.05, 0.02, 0.0]),
        hinge_stiffness=0.0,
        aero=cd.aero,
    )
    fs = FlappingSystem(
        kinematics=CrankSliderKinematics(cd.mechanism, crank_inertia=2e-6, n_wings=2),
        wings=(wing, wing),
        flexure_stiffness=jnp.zeros(0),
        actuators=(GearedMotor(cd.motor, cd.gear_ratio),),
        drives=(ConstantVoltage(cd.voltage),),
    )
    return eqx.tree_at(lambda m: m.crank_inertia, cd, 2e-6), fs


def test_crank_drive_equations_from_components(crank_pair):
    cd, fs = crank_pair
    f_cd, f_fs = eqx.filter_jit(cd.vector_field), eqx.filter_jit(fs.vector_field)
    for theta, rate in zip(RNG.uniform(-7, 7, 12), RNG.uniform(5, 120, 12), strict=True):
        y = jnp.array([theta, rate])
        a, b = np.asarray(f_cd(0.0, y)), np.asarray(f_fs(0.0, y))
        np.testing.assert_allclose(b, a, rtol=1e-11, atol=1e-9)
        out = fs.outputs(0.0, y)
        np.testing.assert_allclose(out["motor_torque"], cd.motor_torque(rate), rtol=1e-13)
        np.testing.assert_allclose(out["current"], cd.current(rate), rtol=1e-13)
        np.testing.assert_allclose(
            out["aero_stroke_torque"][0], cd.aero_torque(theta, rate), rtol=1e-12
        )
        np.testing.assert_allclose(out["phi"], cd.mechanism.phi(theta), rtol=1e-14)
    assert fs.autonomous and fs.period is None
    np.testing.assert_allclose(fs.shift, [2 * np.pi, 0.0])
    speed = cd.motor.no_load_speed(cd.voltage) / cd.gear_ratio
    np.testing.assert_allclose(fs.initial_state(), [0.0, speed])
    np.testing.assert_allclose(fs.period_guess(), 2 * np.pi / speed)
    assert fs.state_names == ("theta", "theta_dot")


def _passive_wing(plan, aero=True):
    props = plan.mass_properties(mass=2e-4, thickness=0.5e-3)
    return Wing(
        inertia_W=jnp.asarray(props.inertia_W),
        mass=2e-4,
        center_W=jnp.asarray(props.center_W),
        hinge_stiffness=2e-3,
        aero=LumpedPassiveAero(
            PassiveAeroIntegrals.from_planform(plan), whitney_wood2010(), LinearCenterOfPressure()
        )
        if aero
        else None,
    )


@pytest.fixture(scope="module")
def motor_on_passive_wings(crank_pair):
    cd, _ = crank_pair
    plan = Rectangular(span=0.1, chord=0.04)
    wing = _passive_wing(plan)
    return FlappingSystem(
        kinematics=CrankSliderKinematics(cd.mechanism, 1e-6, n_wings=2, passive_rotation=True),
        wings=(wing, wing),
        flexure_stiffness=jnp.zeros(0),
        actuators=(GearedMotor(cd.motor, cd.gear_ratio),),
        drives=(ConstantVoltage(cd.voltage),),
    )


def test_power_balance_of_a_composed_system(motor_on_passive_wings):
    fs = motor_on_passive_wings
    assert fs.state_names == ("theta", "psi_L", "psi_R", "theta_dot", "psi_L_dot", "psi_R_dot")
    pb = eqx.filter_jit(fs.power_balance)
    for _ in range(8):
        y = jnp.asarray(np.concatenate([RNG.uniform(-3, 3, 1), RNG.uniform(-0.8, 0.8, 2),
                                        RNG.uniform(10, 80, 1), RNG.uniform(-50, 50, 2)]))  # fmt: skip
        p = {k: float(v) for k, v in pb(0.0, y).items()}
        assert p["aero"] < 0  # quasi-steady drag and rotational damping dissipate
        scale = abs(p["actuator"]) + abs(p["aero"])
        assert p["actuator"] + p["aero"] == pytest.approx(p["stored"], abs=1e-10 * scale)


def test_energy_is_conserved_with_supply_and_aero_off(crank_pair):
    cd, _ = crank_pair
    plan = Rectangular(span=0.1, chord=0.04, leading_edge_offset=0.005)
    wing = _passive_wing(plan, aero=False)
    free = FlappingSystem(
        kinematics=CrankSliderKinematics(cd.mechanism, 1e-6, n_wings=2, passive_rotation=True),
        wings=(wing, wing),
        flexure_stiffness=jnp.zeros(0),
        # a motor with no voltage and no back-EMF coupling path: k_m tiny, no friction
        actuators=(
            GearedMotor(
                eqx.tree_at(
                    lambda m: (m.torque_constant, m.viscous_friction), cd.motor, (1e-12, 0.0)
                ),
                cd.gear_ratio,
            ),
        ),  # fmt: skip
        drives=(ConstantVoltage(0.0),),
    )
    y0 = jnp.array([0.3, 0.2, -0.1, 20.0, 5.0, -3.0])
    sim = simulate(free, y0, 0.3, n_samples=61, rtol=1e-11, atol=1e-12)
    assert sim.success
    e = np.asarray(jax.vmap(free.energy)(jnp.asarray(sim.state)))
    assert np.ptp(e) < 1e-8 * e[0]


class LaggedPassiveAero(eqx.Module):
    """Test model with one internal state per moment component: ż = (M_qs − z)/τ."""

    qs: LumpedPassiveAero
    tau: float
    n_states = 3

    def loads(self, motion, z):
        f, _ = self.qs.loads(motion)
        return f, z

    def state_rate(self, motion, z):
        _, m = self.qs.loads(motion)
        return (m - z) / self.tau


def test_internal_aero_states_are_appended(motor_on_passive_wings):
    fs = motor_on_passive_wings
    lag = tuple(eqx.tree_at(lambda w: w.aero, w, LaggedPassiveAero(w.aero, 1e-5)) for w in fs.wings)
    fl = eqx.tree_at(lambda m: m.wings, fs, lag)
    assert fl.n_aero_states == 6 and len(fl.state_names) == 12
    assert fl.state_names[6:8] == ("aero_0_0", "aero_0_1")
    y0 = jnp.concatenate([fs.initial_state(), jnp.zeros(6)])
    t = 0.15
    qs = simulate(fs, fs.initial_state(), t, n_samples=31, rtol=1e-9, atol=1e-10)
    lagged = simulate(fl, y0, t, n_samples=31, rtol=1e-9, atol=1e-10)
    assert qs.success and lagged.success
    # the lag is 1e-5 s against a ~0.1 s wingbeat: the motions agree to ~1e-4 relative
    a, b = np.asarray(qs.state), np.asarray(lagged.state)[:, :6]
    assert np.max(np.abs(a[:, 0] - b[:, 0])) < 1e-3 * np.max(np.abs(a[:, 0]))
    assert np.max(np.abs(a[:, 1:3] - b[:, 1:3])) < 1e-2 * np.max(np.abs(a[:, 1:3]))
    # and the lag is real: with τ = 5 ms the motion differs
    slow = eqx.tree_at(lambda m: [w.aero.tau for w in m.wings], fl, [5e-3, 5e-3])
    c = np.asarray(simulate(slow, y0, t, n_samples=31, rtol=1e-9, atol=1e-10).state)[:, 1:3]
    assert np.max(np.abs(a[:, 1:3] - c)) > 10 * np.max(np.abs(a[:, 1:3] - b[:, 1:3]))


def test_builder_crank_form_equals_its_general_system():
    """The builder gives a dc-motor + crank-slider + fixed wings + stroke-torque design as
    the 1-DOF CrankDrive (faster to compile); it must be the same equations as the
    general system built from the same tables."""
    r = load_design(CASES["apparatus"].design_path)
    cd, fs = r.system, r.general_system
    assert isinstance(cd, CrankDrive) and isinstance(fs, FlappingSystem)
    f_cd, f_fs = eqx.filter_jit(cd.vector_field), eqx.filter_jit(fs.vector_field)
    for theta, rate in zip(RNG.uniform(-7, 7, 8), RNG.uniform(5, 120, 8), strict=True):
        y = jnp.array([theta, rate])
        np.testing.assert_allclose(f_fs(0.0, y), f_cd(0.0, y), rtol=1e-11, atol=1e-9)
    assert r.gear_ratio == 18.0 and fs.actuators[0].gear_ratio == 18.0


def _hybrid_case(delta2_um: float):
    from wingbeat.design.values import apply_overrides
    from wingbeat.toml_file import read_toml

    data = read_toml(CASES["hybrid-actuator"].design_path)
    return validate(apply_overrides(data, {"transmission.delta2": f"{delta2_um} um"}), "case")


def _paper_model(d, delta2):
    """The paper's 1-DOF model written by hand from the case's numbers (the deleted
    per-paper builder): slender-rod wings of stroke inertia I_wing + m Σ r², the
    stroke-plane aerodynamics at the correlated α, the bimorph on δ1."""
    from wingbeat.actuators.piezo import LinearPiezoActuator
    from wingbeat.aero.correlated import RotationCorrelation, StrokePlaneAero
    from wingbeat.dynamics.flapping import SinusoidalVoltage
    from wingbeat.dynamics.hybrid import CorrelatedFlappingSystem
    from wingbeat.mechanisms.hybrid_transmission import HybridTransmission

    t, w, rot = d.transmission, d.wings, d.wings.rotation
    tr = HybridTransmission(t.L1, t.L2, t.L3, t.L4)
    plan = Rectangular(span=w.span, chord=w.chord)
    inertia = float(plan.mass_properties(mass=w.mass).inertia_W[1, 1])
    inertia += w.marker_mass * sum(r**2 for r in w.marker_radii)
    ref = 0.5 * float(tr.stroke_totals(t.delta1_range, 0.0)[0])  # "kinematic"
    corr = RotationCorrelation(ref, rot.mid_stroke_angle_of_attack, rot.end_stroke_angle_of_attack)
    aero = StrokePlaneAero.from_planform(plan, whitney_wood2010(), 1.225)
    a = d.actuator
    return CorrelatedFlappingSystem(
        kinematics=HybridKinematics(tr, delta2),
        stroke_inertia=jnp.full(2, inertia),
        aero=(aero, aero),
        correlations=(corr, corr),
        actuator=LinearPiezoActuator.from_force_amplitude(a.stiffness, a.force_amplitude,
                                                          a.at_voltage_amplitude),
        drive=SinusoidalVoltage(d.drive.amplitude, d.drive.frequency),
    )  # fmt: skip


def _passive_model(d, delta2, hinge_stiffness):
    """The passive-rotation comparison written by hand: q = (δ1, ψ_L, ψ_R), the plate's
    tensor plus the markers on the hinge line, Whitney–Wood passive aerodynamics."""
    from wingbeat.actuators.piezo import LinearPiezoActuator
    from wingbeat.dynamics.flapping import SinusoidalVoltage
    from wingbeat.mechanisms.hybrid_transmission import HybridTransmission

    t, w, a = d.transmission, d.wings, d.actuator
    plan = Rectangular(span=w.span, chord=w.chord)
    props = plan.mass_properties(mass=w.mass)
    m, radii = w.marker_mass, w.marker_radii
    extra = m * sum(r**2 for r in radii)
    total = w.mass + m * len(radii)
    center = (w.mass * np.asarray(props.center_W) + m * np.array([sum(radii), 0.0, 0.0])) / total
    aero = LumpedPassiveAero(PassiveAeroIntegrals.from_planform(plan), whitney_wood2010(),
                             LinearCenterOfPressure(), 5.0, 1.225)  # fmt: skip
    wing = Wing(inertia_W=jnp.asarray(np.asarray(props.inertia_W) + np.diag([0, extra, extra])),
                mass=float(total), center_W=jnp.asarray(center), hinge_stiffness=hinge_stiffness,
                aero=aero)  # fmt: skip
    tr = HybridTransmission(t.L1, t.L2, t.L3, t.L4)
    return FlappingSystem(
        kinematics=HybridKinematics(tr, delta2, passive_rotation=True),
        wings=(wing, wing),
        flexure_stiffness=jnp.zeros(0),
        actuators=(LinearPiezoActuator.from_force_amplitude(a.stiffness, a.force_amplitude,
                                                            a.at_voltage_amplitude),),
        drives=(SinusoidalVoltage(d.drive.amplitude, d.drive.frequency),),
    )  # fmt: skip


@pytest.mark.parametrize("model", ["correlated", "passive"])
def test_hybrid_case_models_equal_hand_written_ones(model):
    """The hybrid-actuator case's design (correlated wings, stroke-plane aerodynamics) and
    its passive comparison, built from component tables by the general builder, give the
    same equations and airframe loads as the paper's models written by hand: the 1-DOF
    :class:`CorrelatedFlappingSystem` and a hand-assembled passive system."""
    from wingbeat.design.vehicle import build_system, passive_comparison_design

    case = _hybrid_case(50.0)
    d = case.design
    if model == "correlated":
        composed, ref = case.system, _paper_model(d, 50e-6)
    else:
        pc = d.studies.passive_comparison
        composed = build_system(passive_comparison_design(d))
        ref = _passive_model(d, 50e-6, pc.rotation.hinge_stiffness)
    assert isinstance(composed, FlappingSystem)
    n = len(ref.kinematics.coordinate_names)
    assert composed.coordinate_names == tuple(ref.kinematics.coordinate_names)
    assert not composed.autonomous and composed.period == pytest.approx(1 / 30.0)
    for _ in range(6):
        q = np.concatenate([RNG.uniform(-2.5e-4, 2.5e-4, 1), RNG.uniform(-0.8, 0.8, n - 1)])
        qd = np.concatenate([RNG.uniform(-0.5, 0.5, 1), RNG.uniform(-400, 400, n - 1)])
        y, t = jnp.asarray(np.concatenate([q, qd])), float(RNG.uniform(0, 1 / 30))
        a, b = np.asarray(composed.vector_field(t, y)), np.asarray(ref.vector_field(t, y))
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10 * np.max(np.abs(b)))
        la, lb = composed.body_loads(t, y), ref.body_loads(t, y)
        for key in ("aero_force_B", "aero_torque_B", "torque_B"):
            scale = float(np.max(np.abs(lb[key]))) + 1e-30
            np.testing.assert_allclose(la[key], lb[key], rtol=0, atol=1e-10 * scale)
