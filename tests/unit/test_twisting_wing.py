"""The twisting wing on a prescribed stroke (``wingbeat.dynamics.twisting_wing``).

Checked against what can fail independently of the model's own algebra:
- the mass slices against the rigid plate's inertia (the planform's closed-form moments);
- at zero twist, the strips' loads against the lumped quasi-steady model and the kinetic
  energy against the rigid wing's;
- the power balance d(T + U)/dt = P_stroke + P_air + M_root ψ̇ at random states, with the
  quasi-steady and the Peters air (Lagrange's equations, the stroke torque and the air's
  generalized forces must all agree for it to hold);
- the stroke torque against the angular momentum's rate (a second route to the same load);
- the twist's natural frequencies against the uniform shaft's closed form and against the
  wing beam's independent torsion elements (``structures.beam``), with the h² convergence;
- the design keys.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg

from wingbeat.cases import CASES
from wingbeat.design.load import load_design
from wingbeat.errors import DesignError

GJ = "0.43 mN*m**2"


def _load(**over):
    base = {"wings.twist": {"elements": 4, "torsional_rigidity": GJ}, "studies": {},
            "variants": {}}  # fmt: skip
    base.update(over)
    return load_design(CASES["tec-free-play"].design_path, base)


@pytest.fixture(scope="module")
def systems():
    rigid = load_design(CASES["tec-free-play"].design_path, {"studies": {}, "variants": {}})
    return {"rigid": rigid.system, "qs": _load().system,
            "peters": _load(**{"aerodynamics.inflow": "peters", "aerodynamics.strips": 4,
                               "aerodynamics.inflow_states": 4}).system}  # fmt: skip


def _random_state(system, seed, scale=0.3):
    rng = np.random.default_rng(seed)
    y = np.asarray(system.initial_state())
    return jnp.asarray(y + scale * rng.normal(size=y.shape))


def test_slices_carry_the_plates_inertia(systems):
    s, rigid = systems["qs"], systems["rigid"]
    for tw, w in zip(s.twists, rigid.wings, strict=True):
        I = np.asarray(w.inertia_W)
        total = np.asarray(tw.slice_inertia_W).sum(0)
        assert np.abs(total - I).max() <= 1e-12 * np.abs(I).max()
        assert float(tw.slice_mass.sum()) == pytest.approx(float(w.mass), rel=1e-12)
        assert np.abs(np.asarray(tw.root_inertia_W)).max() <= 1e-12 * np.abs(I).max()
        assert tw.n_nodes == 4 and np.asarray(tw.nodes)[0] == 0.0


def test_untwisted_wing_is_the_rigid_wing(systems):
    from wingbeat.dynamics.wing_kinematics import angular_velocity_W, stroke_rotation

    s, rigid = systems["qs"], systems["rigid"]
    yr = _random_state(rigid, 1)
    n = rigid.n_wings
    zeros = jnp.zeros(2 * 4)
    yt = jnp.concatenate([yr[: 2 * n], zeros, yr[2 * n : 4 * n], zeros])
    t = jnp.asarray(0.0071)
    phi, phid, _ = rigid.stroke.angle(t)
    f_r, m_r = rigid.aero_loads(t, yr)  # the lumped model, root wing axes
    f_t, m_t = s.aero_loads(t, yt)  # the strips, turned to the root's wing axes
    np.testing.assert_allclose(f_t, f_r, rtol=0, atol=1e-12 * np.abs(f_r).max())
    np.testing.assert_allclose(m_t, m_r, rtol=0, atol=1e-12 * np.abs(m_r).max())
    kin = 0.0
    for i, (w, tw) in enumerate(zip(rigid.wings, s.twists, strict=True)):
        om = angular_velocity_W(phi, yr[i], phid, yr[2 * n + i])
        kin += 0.5 * om @ w.inertia_W @ om
        # momenta of the untwisted wing: R I ω and m d/dt(R c) of the rigid wing
        q = jnp.concatenate([yr[i : i + 1], jnp.zeros(4)])
        qd = jnp.concatenate([yr[2 * n + i : 2 * n + i + 1], jnp.zeros(4)])
        R = stroke_rotation(phi, yr[i])
        h = tw.angular_momentum(q, qd, phi, phid)
        np.testing.assert_allclose(h, R @ w.inertia_W @ om, rtol=1e-12, atol=1e-20)
        v = jax.jvp(lambda a, b, w=w: stroke_rotation(a, b) @ w.center_W, (phi, yr[i]),
                    (phid, yr[2 * n + i]))[1]  # fmt: skip
        np.testing.assert_allclose(tw.linear_momentum(q, qd, phi, phid), w.mass * v,
                                   rtol=1e-12, atol=1e-20)  # fmt: skip
    assert float(s.energy(t, yt)) == pytest.approx(float(kin), rel=1e-12)


def test_strips_pitch_with_the_hat_functions(systems):
    """All nodes twisted by δ: a strip beyond the first node is at ψ + δ, one inside the
    first element at ψ + δ (r − r₀)/h, and it meets the air with its own pitch."""
    from wingbeat.dynamics.twisting_wing import strip_omega

    s = systems["qs"]
    y = np.array(s.initial_state())
    psi0, delta, n = 0.2, 0.1, s.n_wings
    y[0], y[2 * n : 2 * n + 4] = psi0, delta  # left root pitch, its twist nodes
    y[s._n_q] = 3.0  # root pitch rate
    t = jnp.asarray(0.004)
    tw, aero = s.twists[0], s.wings[0].aero
    r, nodes = np.asarray(aero.r), np.asarray(tw.nodes)
    psi_k, w_k, f, m = s.strip_loads(t, jnp.asarray(y))[0]
    expected = psi0 + delta * np.minimum(1.0, (r - nodes[0]) / (nodes[1] - nodes[0]))
    np.testing.assert_allclose(psi_k, expected, rtol=1e-14)
    _, phid, _ = s.stroke.angle(t)
    np.testing.assert_allclose(w_k, strip_omega(phid, jnp.asarray(expected), 3.0 * np.ones(8)))
    f_ref, m_ref = aero.strip_loads(w_k)
    np.testing.assert_allclose(f, f_ref)
    np.testing.assert_allclose(m, m_ref)
    assert n == 2 and len(r) == 8


def test_peters_states_and_body_loads_follow_the_wing(systems):
    """At zero twist the inflow states evolve as the rigid wing's (a separately built
    system), and the airframe loads equal the air's load less the rate of the wing's
    momentum along the trajectory (d/dt of the momenta through (1, ẏ), right wing)."""
    from wingbeat.dynamics.wing_kinematics import R_BS_RIGHT

    s = systems["peters"]
    over = {"aerodynamics.inflow": "peters", "aerodynamics.strips": 4,
            "aerodynamics.inflow_states": 4, "studies": {}, "variants": {}}  # fmt: skip
    rigid = load_design(CASES["tec-free-play"].design_path, over).system
    yr = _random_state(rigid, 11)
    n, nz = rigid.n_wings, rigid.n_aero_states
    zeros = jnp.zeros(2 * 4)
    yt = jnp.concatenate([yr[: 2 * n], zeros, yr[2 * n : 4 * n], zeros, yr[4 * n :]])
    t = jnp.asarray(0.013)
    zr = rigid.vector_field(t, yr)[-nz:]
    zt = s.vector_field(t, yt)[-nz:]
    np.testing.assert_allclose(zt, zr, rtol=1e-12, atol=1e-12 * np.abs(zr).max())
    # body loads along the trajectory, at a twisted state
    y = _random_state(s, 12)
    yd = s.vector_field(t, y)
    tw = s.twists[1]

    def momenta(tt, yy):
        phi, phid, _ = s.stroke.angle(tt)
        q, qd = s._wing_coordinates(yy)[1]
        return tw.linear_momentum(q, qd, phi, phid), tw.angular_momentum(q, qd, phi, phid)

    p_dot, h_dot = jax.jvp(momenta, (t, y), (jnp.asarray(1.0), yd))[1]
    f_S, m_S = s.aero_loads_S(t, y)
    loads = s.body_loads(t, y)
    np.testing.assert_allclose(loads["force_B"][1], R_BS_RIGHT @ (f_S[1] - p_dot), rtol=1e-10)
    np.testing.assert_allclose(loads["torque_B"][1], R_BS_RIGHT @ (m_S[1] - h_dot), rtol=1e-10)


@pytest.mark.parametrize("model", ["qs", "peters"])
def test_power_balance_and_stroke_torque(systems, model):
    s = systems[model]
    f = eqx.filter_jit(lambda m, t, y: m.vector_field(t, y))
    for seed, t in ((2, 0.0031), (3, 0.0257)):
        y, t = _random_state(s, seed), jnp.asarray(t)
        yd = f(s, t, y)
        dE = jax.jvp(lambda tt, yy: s.energy(tt, yy), (t, y), (jnp.asarray(1.0), yd))[1]
        pb = s.power_balance(t, y)
        m_root, _, _ = s.root_moments(y)
        supplied = pb["stroke"] + pb["aero"] + jnp.sum(m_root * s._split(y)[2])
        scale = abs(float(pb["stroke"])) + abs(float(pb["aero"]))
        assert abs(float(dE - supplied)) <= 1e-10 * scale
        assert float(pb["aero"]) != 0.0
        # the mechanism's torque about the stroke axis z_S is the rate of the angular
        # momentum's z_S component less the air's moment about it
        phi, phid, phidd = s.stroke.angle(t)
        qs, qdd = s._wing_coordinates(y), s._wing_accelerations(t, y)
        _, m_S = s.aero_loads_S(t, y)
        tau = s.stroke_torques(t, y)
        for i, tw in enumerate(s.twists):
            q, qd = qs[i]
            hd = jax.jvp(tw.angular_momentum, (q, qd, phi, phid), (qd, qdd[i], phid, phidd))[1]
            assert float(tau[i]) == pytest.approx(float(hd[2] - m_S[i][2]), rel=1e-10)
        # twists are states: a twisted wing accelerates its nodes back (elastic restoring)
        assert yd.shape == y.shape and np.all(np.isfinite(np.asarray(yd)))


def test_closed_form_equations_equal_the_autodiff_lagrangian(systems):
    """The vector field's mass matrix and inertial load (closed forms) against Lagrange's
    equations differentiated from the kinetic energy (the reference), at random states."""
    from wingbeat.dynamics.twisting_wing import strip_omega
    from wingbeat.dynamics.wing_kinematics import angular_velocity_W

    rng = np.random.default_rng(7)
    tw = systems["qs"].twists[0]
    # an inertia turning with the root that has every product of inertia (the plate's
    # slices have none about z), so each term of the closed form is exercised
    a = rng.normal(size=(3, 3)) * 1e-8
    tw = eqx.tree_at(lambda w: w.root_inertia_W, tw, jnp.asarray(a @ a.T))
    m = tw.n_nodes + 1

    @jax.jit
    def reference(q, qd, phi, phid, phidd):
        M = jax.hessian(tw.kinetic, argnums=1)(q, qd, phi, phid)
        p = jax.grad(tw.kinetic, argnums=1)
        coupling = jax.jvp(lambda qq, ph, phd: p(qq, qd, ph, phd), (q, phi, phid),
                           (qd, phid, phidd))[1]  # fmt: skip
        return M, jax.grad(tw.kinetic, argnums=0)(q, qd, phi, phid) - coupling

    for _ in range(4):
        q, qd = jnp.asarray(rng.normal(size=m)), jnp.asarray(30 * rng.normal(size=m))
        phi, phid, phidd = (jnp.asarray(v) for v in rng.normal(size=3) * (1, 300, 3e4))
        M, ref = reference(q, qd, phi, phid, phidd)
        np.testing.assert_allclose(tw.mass_matrix(), M, rtol=0, atol=1e-12 * np.abs(M).max())
        got = tw.inertial_force(q, phid, phidd)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
        psi, psid = q[:3], qd[:3]
        ref_w = jnp.stack(
            [angular_velocity_W(phi, a, phid, b) for a, b in zip(psi, psid, strict=True)]
        )
        np.testing.assert_allclose(strip_omega(phid, psi, psid), ref_w, rtol=1e-14, atol=1e-12)


def _torsion_frequencies(elements):
    s = _load(**{"wings.twist": {"elements": elements, "torsional_rigidity": GJ}}).system
    tw = s.twists[0]
    m = tw.n_nodes
    q, qd = jnp.zeros(m + 1), jnp.zeros(m + 1)
    M = jax.jit(jax.hessian(tw.kinetic, argnums=1))(q, qd, 0.0, 0.0)[1:, 1:]  # stroke at rest
    K = tw.stiffness()
    return np.sqrt(scipy.linalg.eigh(np.asarray(K), np.asarray(M), eigvals_only=True)), s, tw


def test_twist_modes_match_the_shaft_closed_form_and_the_beam_elements():
    from wingbeat.structures.beam import WingBeam, modes

    d = load_design(CASES["tec-free-play"].design_path, {"studies": {}, "variants": {}}).design
    sigma = d.wings.density()
    L, c = d.wings.span, d.wings.chord
    t = d.wings.thickness  # the sheet's polar inertia per span about its leading edge
    rho_J = sigma * (c**3 / 3 + c * t**2 / 12)
    gj = 0.43e-3
    errs = {}
    for n in (4, 8, 16):
        w, _, _ = _torsion_frequencies(n)
        exact = (2 * np.arange(1, 4) - 1) * np.pi / 2 * np.sqrt(gj / (rho_J * L**2))
        errs[n] = np.abs(w[:3] / exact - 1)
        # the same linear twist elements, assembled independently in the wing beam
        beam = WingBeam(length_m=L, n_elements=n, EA=1.0, EI=1.0, GJ=gj, rho_A=1.0,
                        rho_I=0.0, rho_J=rho_J)  # fmt: skip
        twist = np.sort(modes(beam).torsion_omega)[:3]
        np.testing.assert_allclose(w[:3], twist, rtol=1e-9)
    # linear elements with consistent mass: ω_h/ω − 1 = (β h)²/24 + O(h⁴), β_k = (2k − 1)π/(2L)
    # (the O(h⁴) rest is 4 % of it for the third mode on 4 elements, β h = 2: checked from 8)
    for n, e in errs.items():
        lead = ((2 * np.arange(1, 4) - 1) * np.pi / (2 * n)) ** 2 / 24
        k = 1 if n == 4 else 3
        np.testing.assert_allclose(e[:k], lead[:k], rtol=0.02)
    assert errs[16][0] < 5e-4  # first mode to 0.05 % at 16 elements
    rate = errs[8] / errs[16]  # the error falls as h²
    assert np.all((rate > 3.9) & (rate < 4.1)), rate


def test_design_keys_are_checked():
    path = CASES["tec-free-play"].design_path
    with pytest.raises(DesignError, match="wings.twist.torsional_rigidity"):
        load_design(path, {"wings.twist": {"torsional_rigidity": "-1 mN*m**2"}})
    with pytest.raises(DesignError, match="wings.twist.torsional_rigidity"):
        load_design(path, {"wings.twist": {"torsional_rigidity": "1 mN*m"}})
    with pytest.raises(DesignError, match="wings.twist.stiffness"):
        load_design(path, {"wings.twist": {"torsional_rigidity": GJ, "stiffness": 1}})
    with pytest.raises(DesignError, match="wings.twist.elements"):
        load_design(path, {"wings.twist": {"torsional_rigidity": GJ, "elements": 0}})
    # every twist element needs a strip of air (Peters on 4 strips, 8 elements: the
    # middle elements hold none); the quasi-steady strips follow the elements
    with pytest.raises(DesignError, match="aerodynamics.strips.*element"):
        r = load_design(path, {"wings.twist": {"torsional_rigidity": GJ, "elements": 8},
                               "aerodynamics.inflow": "peters", "aerodynamics.strips": 4,
                               "studies": {}, "variants": {}})  # fmt: skip
        r.system  # noqa: B018  (building the system raises)
    import tomllib

    from wingbeat.studies.sensitivity import prepare_sensitivities

    data = tomllib.loads(path.read_text())
    data["wings"]["twist"] = {"torsional_rigidity": GJ}
    del data["studies"]
    with pytest.raises(DesignError, match="wings.twist.*differentiated"):
        prepare_sensitivities(data, ["drive.frequency"], source="twisting.toml")
    qs16 = _load(**{"wings.twist": {"torsional_rigidity": GJ, "elements": 16}}).system
    assert qs16.wings[0].aero.r.shape == (32,) and qs16.twists[0].n_nodes == 16
    # the flexible-wing study on a wing that already twists is refused at its key
    with pytest.raises(DesignError, match="studies.flexible_wing"):
        load_design(path, {"wings.twist": {"torsional_rigidity": GJ},
                           "studies.flexible_wing": {"torsional_rigidity": GJ}})  # fmt: skip
    # twisting wings on a system with stroke dynamics (not a prescribed stroke) are refused
    with pytest.raises(DesignError, match="wings.twist"):
        r = load_design(CASES["apparatus"].design_path,
                        {"wings.twist": {"torsional_rigidity": GJ}, "studies": {}})  # fmt: skip
        r.system  # noqa: B018  (building the system raises)
