"""The prescribed-stroke vehicle with servo-held pitch (``dynamics/prescribed_stroke.py``).

Checked against things that can fail independently of the code under test: the pitch
equation written out by hand for a flat wing, an energy identity (with the servo loop
undamped the stored energy changes only by the work of the stroke and of the air), the
root law's limits (linear spring without backlash, zero moment inside the band), mirror
symmetry of the airframe loads, and one steady cycle's power balance and vanishing mean
inertial load.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.actuators.servo import dead_zone_energy
from wingbeat.cases import CASES
from wingbeat.design.load import load_design
from wingbeat.dynamics.wing_kinematics import angular_velocity_W
from wingbeat.studies.tec_vehicle import (
    initial_design,
    shoulders,
    steady_cycle,
    with_twists,
    without_free_play,
)


@pytest.fixture(scope="module")
def resolved():
    return load_design(CASES["tec-free-play"].design_path)


def _states(system, n, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        psi = rng.uniform(-0.9, 0.9, 2)
        theta = rng.uniform(-0.5, 0.5, 2)
        psid = rng.uniform(-300, 300, 2)
        thetad = rng.uniform(-2, 2, 2)
        out.append((rng.uniform(0, system.period), jnp.asarray(np.r_[psi, theta, psid, thetad])))
    return out


def _undamped_direct(system):
    """Servo on the shaft (g = 1, so the root law's band and stiffness are constant) with
    an undamped position loop and an undamped contact: a conservative servo side."""
    s = initial_design(system)
    s = eqx.tree_at(lambda m: m.pitch.servo.damping_ratio, s, 0.0)
    return eqx.tree_at(lambda m: m.pitch.servo.contact_damping, s, 0.0)


def test_pitch_and_servo_equations_match_the_hand_derivation(resolved):
    """Flat wing, ω_W = (ψ̇, −φ̇ cos ψ, φ̇ sin ψ): I_xx ψ̈ = M + I_xy φ̈ cos ψ +
    (I_zz − I_yy) φ̇² sin ψ cos ψ (aerodynamics off; M the root moment); servo
    J θ̈ = τ_max tanh((K_p (θ_cmd − θ) − K_d θ̇)/τ_max) − g M."""
    system = without_free_play(initial_design(resolved.system))
    system = eqx.tree_at(lambda m: (m.wings[0].aero, m.wings[1].aero), system, (None, None),
                         is_leaf=lambda x: x is None)  # fmt: skip
    servo = system.pitch.servo
    wing = system.wings[1]
    i = np.asarray(wing.inertia_W)
    assert abs(i[0, 1]) > 0  # the plate's product of inertia couples stroke and pitch
    k_root = wing.hinge_stiffness
    k = 1.0 / (1.0 / k_root + 1.0 / servo.contact_stiffness)  # g = 1 on the shaft
    kp, kd = servo.proportional_gain, servo.derivative_gain
    for t, y in _states(system, 5):
        psidd, thetadd = system.accelerations(t, y)
        phi, phid, phidd = system.stroke.angle(t)
        psi, theta, psid, thetad = np.split(np.asarray(y), 4)
        m = k * (theta + wing.hinge_rest_angle - psi)
        want = (m + i[0, 1] * phidd * np.cos(psi)
                + (i[2, 2] - i[1, 1]) * phid**2 * np.sin(psi) * np.cos(psi)) / i[0, 0]  # fmt: skip
        np.testing.assert_allclose(psidd, want, rtol=1e-10)
        cmd = np.asarray(system.pitch.command)
        u = kp * (cmd - theta) - kd * thetad
        tau = servo.torque_limit * np.tanh(u / servo.torque_limit)
        np.testing.assert_allclose(thetadd, (tau - m) / servo.output_inertia, rtol=1e-10,
                                   atol=1e-12 * abs(tau).max() / servo.output_inertia)  # fmt: skip


def test_energy_changes_only_by_the_work_of_stroke_and_air(resolved):
    """``dE/dt = P_stroke + P_aero`` for ``E = T_wings + ½ J θ̇² + V_motor + k E_dz``
    with the servo loop and contact undamped, at random states (aerodynamics on)."""
    system = _undamped_direct(resolved.system)
    servo = system.pitch.servo
    k = jnp.stack([1.0 / (1.0 / w.hinge_stiffness + 1.0 / servo.contact_stiffness)
                   for w in system.wings])  # fmt: skip
    rest = jnp.stack([w.hinge_rest_angle for w in system.wings])

    def energy(t, y):
        psi, theta, psid, thetad = jnp.split(y, 4)
        phi, phid, _ = system.stroke.angle(t)
        e = 0.0
        for j, w in enumerate(system.wings):
            om = angular_velocity_W(phi, psi[j], phid, psid[j])
            e = e + 0.5 * om @ w.inertia_W @ om
        e = e + 0.5 * servo.output_inertia * jnp.sum(thetad**2)
        e = e + jnp.sum(jax.vmap(servo.motor_potential)(system.pitch.command, theta))
        band, eps = servo.backlash, servo.smoothing
        return e + jnp.sum(k * dead_zone_energy(theta + rest - psi, band, eps))

    for t, y in _states(system, 6, seed=1):
        f = system.vector_field(t, y)
        de = jax.jvp(energy, (jnp.asarray(t), y), (jnp.asarray(1.0), f))[1]
        p = system.power_balance(t, y)
        assert abs(p["servo"] + jax.jvp(lambda th: jnp.sum(jax.vmap(servo.motor_potential)(
            system.pitch.command, th)), (y[2:4],), (y[6:8],))[1]) < 1e-12  # fmt: skip
        total = p["stroke"] + p["aero"]
        scale = abs(p["stroke"]) + abs(p["aero"])
        assert abs(de - total) <= 1e-9 * scale, (de, total)


def test_root_law_limits(resolved):
    """No backlash: exactly the linear root spring. With backlash: no moment inside the
    band carried to the shaft (``|g| δ``), the series stiffness outside it."""
    sys0 = without_free_play(resolved.system)
    s = resolved.system
    servo = s.pitch.servo
    theta = jnp.asarray(s.pitch.command)
    chi, g = s.pitch.twist(theta)
    k = 1.0 / (1.0 / s.wings[0].hinge_stiffness + g**2 / servo.contact_stiffness)
    half = np.abs(np.asarray(g)) * servo.backlash
    for frac in (-0.5, -0.2, 0.0, 0.3, 0.5):
        psi = chi - frac * half  # deflection Δ = χ − ψ = frac · band
        y = jnp.concatenate([psi, theta, jnp.zeros(4)])
        m0 = sys0.root_moments(y)[0]
        np.testing.assert_allclose(m0, k * (chi - psi), rtol=1e-12, atol=1e-18)
        m = s.root_moments(y)[0]
        assert np.all(np.abs(m) <= 1e-3 * k * half)
    for frac in (2.0, -3.0):
        y = jnp.concatenate([chi - frac * half, theta, jnp.zeros(4)])
        m = s.root_moments(y)[0]
        want = k * (frac - np.sign(frac)) * half
        np.testing.assert_allclose(m, want, rtol=2e-3)


def test_mirror_symmetric_state_loads_the_airframe_symmetrically(resolved):
    """Equal angles on the two sides are mirror-symmetric motion: no side force, no roll
    (x_B) or yaw (z_B) moment about the centre of mass, at every instant."""
    s = resolved.system
    arms = jnp.asarray(shoulders(0.015, 0.01))
    for t, y in _states(s, 4, seed=2):
        ys = jnp.concatenate([jnp.repeat(y[k : k + 1], 2) for k in (0, 2, 4, 6)])
        loads = s.body_loads(t, ys)
        f, tq = loads["force_B"], loads["torque_B"]
        np.testing.assert_allclose(f[0], f[1] * jnp.array([1, -1, 1]), rtol=1e-12, atol=1e-15)
        m = jnp.sum(tq + jnp.cross(arms, f), axis=0)
        scale = float(jnp.abs(tq).max() + jnp.abs(f).max() * 0.01)
        assert abs(m[0]) < 1e-12 * scale and abs(m[2]) < 1e-12 * scale
        assert abs(jnp.sum(f[:, 1])) < 1e-12 * float(jnp.abs(f).max())


def test_stroke_and_commands():
    from wingbeat.dynamics.prescribed_stroke import SinusoidalStroke

    st = SinusoidalStroke(np.radians(82.0), 24.0)
    for t in (0.0, 0.004, 0.031):
        phi, phid, phidd = st.angle(t)
        d1 = jax.jvp(lambda u: st.angle(u)[0], (t,), (1.0,))[1]
        d2 = jax.jvp(lambda u: st.angle(u)[1], (t,), (1.0,))[1]
        np.testing.assert_allclose([phid, phidd], [d1, d2], rtol=1e-12)
    assert st.period == pytest.approx(1 / 24.0)


def test_twist_commands_through_the_linkage_and_on_the_shaft(resolved):
    s = resolved.system
    lk = s.pitch.linkage
    for twist in (0.0, np.radians(5.0), np.radians(-9.0)):
        sys_t = with_twists(s, twist, -twist)
        chi, _ = sys_t.pitch.twist(sys_t.pitch.command)
        np.testing.assert_allclose(chi, [twist, -twist], atol=1e-14)
        direct = initial_design(sys_t)
        np.testing.assert_allclose(direct.pitch.command, [twist, -twist], atol=1e-14)
        np.testing.assert_allclose(direct.pitch.twist(direct.pitch.command)[1], [1.0, 1.0])
    # the design twist at the pitching-yawing arm's design angle (thesis eq. 7)
    assert float(lk.twist(lk.theta2, "pitch_yaw")) == pytest.approx(float(lk.design_twist))


def test_one_steady_cycle_balances_its_power_and_its_inertial_loads(resolved):
    """Over the steady cycle the stored energy returns: ∮(P_stroke + P_servo + P_aero) dt
    vanishes; the inertial reactions (total minus aerodynamic load) average to zero. The
    bound is the trapezoid rule's on 200 intervals: the aerodynamic power has kinks where
    the flow over a strip reverses (sgn terms), so the error is O(h²) ≈ 2.5e-5 of their
    size, not spectral (the identity itself holds to 1e-9 at every state, above)."""
    s = resolved.system
    c = steady_cycle(s, resolved.design.solver, shoulders(0.015, 0.01))
    assert c.success, c.solution.message
    ts, ys = jnp.asarray(c.time), jnp.asarray(c.solution.state)
    p = eqx.filter_jit(lambda m, a, b: jax.vmap(m.power_balance)(a, b))(s, ts, ys)
    t = np.asarray(ts)
    total = np.trapezoid(np.asarray(p["stroke"] + p["servo"] + p["aero"]), t)
    assert abs(total) < 1e-5 * np.trapezoid(np.abs(np.asarray(p["aero"])), t)
    loads = eqx.filter_jit(lambda m, a, b: jax.vmap(m.body_loads)(a, b))(s, ts, ys)
    inertial = np.asarray(loads["force_B"] - loads["aero_force_B"])[:-1].mean(axis=0)
    # the same O(h²) quadrature bound: ψ̈ inherits the kinks of the aerodynamic moment
    assert np.abs(inertial).max() < 5e-5 * np.abs(np.asarray(loads["force_B"])).max()
    # both wings alike (mirror-symmetric design at zero twist)
    np.testing.assert_allclose(c.outputs["psi"][:, 0], c.outputs["psi"][:, 1], atol=1e-9)
    assert c.thrust > 0


def test_moments_about_the_centre_of_mass_add_the_arms_of_the_forces():
    """``M_cm = Σ (τ_i + r_i × F_i)`` with the shoulders at (0, ±s/2, h): a forward force on
    the left wing 10 mm above the centre of mass and 7.5 mm to its left pitches the body
    by +h F (about y_B) and yaws it by −(s/2) F (about z_B); the same force on both wings
    pitches by 2hF and does not yaw; the pitch moment grows with the height at the rate of
    the summed fore-aft force."""
    from wingbeat.studies.tec_vehicle import SteadyCycle

    f = np.zeros((3, 2, 3))
    f[:, 0, 0] = 1.0  # 1 N forward on the left wing
    zero = np.zeros((3, 2, 3))
    one = SteadyCycle(None, np.arange(3.0), {}, f, zero, shoulders(0.015, 0.010))
    np.testing.assert_allclose(one.moment_cm_B[0], [0.0, 0.010, -0.0075], atol=1e-15)
    both = f.copy()
    both[:, 1, 0] = 1.0
    two = SteadyCycle(None, np.arange(3.0), {}, both, zero, shoulders(0.015, 0.010))
    np.testing.assert_allclose(two.moment_cm_B[0], [0.0, 0.020, 0.0], atol=1e-15)
    higher = SteadyCycle(None, np.arange(3.0), {}, both, zero, shoulders(0.015, 0.011))
    dm = (higher.mean_moment_cm_B - two.mean_moment_cm_B)[1] / 0.001
    assert dm == pytest.approx(two.mean_force_B[0])
    tq = np.zeros((3, 2, 3))
    tq[:, :, 2] = [0.5, -0.2]  # each wing's own torque adds as it is
    own = SteadyCycle(None, np.arange(3.0), {}, zero, tq, shoulders(0.015, 0.010))
    np.testing.assert_allclose(own.moment_cm_B[0], [0.0, 0.0, 0.3], atol=1e-15)
