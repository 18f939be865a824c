"""Strip-wise Peters inflow (wingbeat.aero.unsteady) against what it must reproduce:

- small harmonic plunge of one strip with C_N = 2π sin α: the first harmonic of its
  normal force over the quasi-steady one is the finite-state lift deficiency C_N(k)
  (``peters.lift_deficiency``, itself within 1.1 % of Theodorsen's C(k) at N = 8);
- steady flapping at a large angle of attack: the inflow decays and the torque is the
  quasi-steady strip torque (``quasi_steady.strip_flap_torque``);
- the design table: method = "peters" builds the states into a FlappingSystem whose
  periodic orbit the same solver finds (checked by an independent scipy integration of
  its vector field over one period), and bad keys are refused naming the key.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
from wingbeat.aero.coefficients import NormalForceSine
from wingbeat.aero.peters import lift_deficiency
from wingbeat.aero.quasi_steady import RHO_AIR, strip_flap_torque
from wingbeat.aero.unsteady import PetersStripWingAero
from wingbeat.cases import CASES
from wingbeat.design.load import load_design
from wingbeat.errors import DesignError, ParameterError

B, R0, U = 0.02, 0.05, 5.0  # semichord [m], strip radius [m], free stream [m/s]


@eqx.filter_jit
def _history(aero, phi_dot_amp, omega, ts):
    """Integrate the inflow states for φ̇ = phi_dot_amp · sin(ωt) from rest (Dopri8, tight),
    and return the strips' normal forces at ``ts``."""

    def rate(t, z, args):
        return aero.state_derivative(phi_dot_amp * jnp.sin(omega * t), z)

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(rate), diffrax.Dopri8(), ts[0], ts[-1], 1e-5,
        jnp.zeros(aero.n_states), saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=1e-11, atol=1e-14), max_steps=100_000,
    )  # fmt: skip
    rates = phi_dot_amp * jnp.sin(omega * ts)
    return jax.vmap(aero.strip_normal_forces)(rates, sol.ys)[:, 0], sol.result


@pytest.mark.parametrize("k", [0.05, 0.2, 0.6, 1.0])
def test_harmonic_plunge_gives_the_finite_state_lift_deficiency(k):
    aero = PetersStripWingAero([R0], [2 * B], [1.0], NormalForceSine(2 * np.pi), U)
    omega = k * U / B
    w_hat = 1e-4 * U  # |α| ≤ 1e-4: linear to ~1e-8
    period = 2 * np.pi / omega
    # 40 periods: the slowest inflow mode decays at ≈ 0.03 U/b, i.e. e^-7 and more here
    n_settle, n = 40, 512
    ts = jnp.asarray(np.concatenate([[0.0], n_settle * period + np.arange(n) * period / n]))
    force, result = _history(aero, w_hat / R0, omega, ts)
    assert result == diffrax.RESULTS.successful
    t, f = np.asarray(ts[1:]), np.asarray(force[1:])
    e = np.exp(-1j * omega * t)
    # the force is ≈ 2πρUb·(w − λ₀); the quasi-steady one is 2πρUb·w, w = ŵ sin ωt
    ratio = (2 / n * np.sum(f * e)) / (2 / n * np.sum(2 * np.pi * RHO_AIR * U * B * w_hat
                                                      * np.sin(omega * t) * e))  # fmt: skip
    np.testing.assert_allclose(ratio, lift_deficiency(k, 8), rtol=2e-6, atol=0)


def test_steady_flapping_recovers_the_quasi_steady_torque():
    r, c, w = np.array([0.02, 0.06, 0.09]), np.array([0.04, 0.03, 0.035]), np.full(3, 0.03)
    coeffs = NormalForceSine(3.4)
    aero = PetersStripWingAero(r, c, w, coeffs, 2.0, inflow_states=6)
    phi_dot = 30.0  # r φ̇ up to 2.7 m/s against 2 m/s: α up to 54°; 20 s ≫ the b/U decay
    z = jnp.asarray(
        scipy.integrate.solve_ivp(
            lambda t, z: np.asarray(aero.state_derivative(phi_dot, jnp.asarray(z))),
            (0.0, 20.0), np.zeros(aero.n_states), rtol=1e-10, atol=1e-14, method="LSODA",
        ).y[:, -1]
    )  # fmt: skip
    tau = float(aero.resisting_torque(phi_dot, z))
    ref = float(strip_flap_torque(r, c, w, phi_dot, 2.0, coeffs))
    np.testing.assert_allclose(tau, ref, rtol=1e-8)
    # and a sudden start gives less (the inflow lags): Wagner's deficit, φ_N(0) = ½
    tau0 = float(aero.resisting_torque(phi_dot, jnp.zeros(aero.n_states)))
    assert tau0 < 0.75 * ref
    with pytest.raises(ParameterError, match="v_inf"):
        PetersStripWingAero(r, c, w, coeffs, 0.0)
    with pytest.raises(DesignError):
        PetersStripWingAero(r, c, w, coeffs, 2.0, inflow_states=16)


def apparatus(**aero):
    """The apparatus design, its studies removed, with ``aero`` set in [aerodynamics]."""
    import tomllib

    from wingbeat.design.load import validate

    data = tomllib.loads(CASES["apparatus"].design_path.read_text())
    data.pop("studies", None)
    data["aerodynamics"].update(aero)
    return validate(data, source="apparatus (test)")


@pytest.fixture(scope="module")
def apparatus_peters():
    """Peters strips in a 5 m/s stream: 4 strips × 2 states per wing (small, to compile
    quickly; the accuracy of N is the harmonic test's business)."""
    return apparatus(method="peters", free_stream="5 m/s", strips=4, inflow_states=2)


def test_peters_design_runs_through_the_periodic_solver(apparatus_peters):
    from wingbeat.studies import steady

    d = apparatus_peters
    system = d.system
    assert system.n_aero_states == 2 * 4 * 2 and system.autonomous
    sol = steady.solve(system, d.design.solver)
    assert sol.success, sol.message
    # independent check: scipy's LSODA from the orbit's start returns there after a period
    f = eqx.filter_jit(lambda t, y: system.vector_field(t, y))
    y0 = np.asarray(sol.state[0])
    end = scipy.integrate.solve_ivp(
        lambda t, y: np.asarray(f(jnp.asarray(t), jnp.asarray(y))), (0.0, sol.period), y0,
        method="LSODA", rtol=1e-10, atol=1e-12,
    ).y[:, -1]  # fmt: skip
    shift = np.asarray(system.shift)
    scale = np.maximum(np.abs(sol.state).max(axis=0), 1e-9)
    assert np.max(np.abs(end - y0 - shift) / scale) < 1e-5
    # the inflow is really excited: λ-states of the order of the strips' normal velocity
    z = np.asarray(sol.state)[:, -system.n_aero_states :]
    assert np.abs(z).max() > 1e-2


def test_peters_design_keys_are_checked():
    with pytest.raises(DesignError) as err:  # hover: no chordwise stream
        apparatus(method="peters")
    assert err.value.key.startswith("aerodynamics") and "free_stream" in str(err.value)
    with pytest.raises(DesignError) as err:  # an unstable number of states
        apparatus(method="peters", free_stream="5 m/s", inflow_states=16)
    assert err.value.key == "aerodynamics.inflow_states" and "unstable" in str(err.value)
    with pytest.raises(DesignError) as err:  # a key of the peters method only
        apparatus(inflow_states=4)
    assert err.value.key.startswith("aerodynamics") and "inflow_states" in str(err.value)
    assert len(load_design(CASES["apparatus"].design_path).system.state_names) == 2  # crank only


def test_prescribed_stroke_torque():
    """The prescribed-motion analysis: at k = 0.006 the inflow barely lags (the peak within
    1 % of the quasi-steady closed form, and below it); the added mass adds exactly
    ``I_a,yy φ̈``; the cycle reloads from its Dataset."""
    from wingbeat.aero.added_mass import AddedMass
    from wingbeat.aero.quasi_steady import RectangularWingAero
    from wingbeat.analysis.prescribed_aero import prescribed_stroke_torque
    from wingbeat.geometry.planform import Rectangular

    span, chord, amp, f, v = 0.1, 0.04, np.radians(30.0), 5.0, 100.0
    plan = Rectangular(span=span, chord=chord)
    r, c, w = plan.span_nodes(8)
    air = AddedMass.from_planform(plan, RHO_AIR)
    qs = prescribed_stroke_torque(RectangularWingAero(span=span, chord=chord, v_inf=v), amp, f)
    pet = PetersStripWingAero(r, c, w, NormalForceSine(3.4), v, inflow_states=4)
    unsteady = prescribed_stroke_torque(pet, amp, f, cycles=6)
    with_air = prescribed_stroke_torque(eqx.tree_at(lambda m: m.added_mass, pet, air,
                                                    is_leaf=lambda x: x is None), amp, f, cycles=6)  # fmt: skip
    assert qs.success and unsteady.success and with_air.success
    assert 0.99 * qs.peak_torque < unsteady.peak_torque < qs.peak_torque
    phi_dd = -((2 * np.pi * f) ** 2) * with_air.stroke
    term = float(air.inertia_W[1, 1]) * phi_dd
    np.testing.assert_allclose(with_air.torque - unsteady.torque, term, rtol=0,
                               atol=1e-12 * np.abs(term).max())  # fmt: skip
    ds = unsteady.to_xarray()
    np.testing.assert_array_equal(ds["torque"].values, unsteady.torque)
    assert ds.attrs["status"] == "success" and ds["time"].attrs["units"] == "s"


# -- Peters inflow on the passive-rotation blade element (section 38) ---------------------
def _passive_peters(**kw):
    from wingbeat.aero.coefficients import COEFFICIENT_MODELS
    from wingbeat.aero.unsteady import PetersPassiveAero
    from wingbeat.geometry.planform import Rectangular

    plan = Rectangular(span=0.07, chord=0.032, leading_edge_offset=-0.004)
    co = kw.pop("coefficients", COEFFICIENT_MODELS["dickinson1999"]())
    return plan, PetersPassiveAero.from_planform(plan, 8, coefficients=co, **kw)


@pytest.mark.parametrize("omega", [(10.0, 150.0, -200.0), (-30.0, -50.0, 20.0),
                                   (400.0, 1e-3, -2.0), (0.0, 80.0, 0.0)])  # fmt: skip
def test_passive_peters_steady_limit_is_the_quasi_steady_model(omega):
    """At μ = −c u_z (λ = 0) the loads are the lumped quasi-steady model's and the states
    are at rest; away from it they differ (the inflow does something)."""
    from wingbeat.aero.passive import LumpedPassiveAero, PassiveAeroIntegrals

    plan, pp = _passive_peters()
    lumped = LumpedPassiveAero(PassiveAeroIntegrals.from_planform(plan), pp.coefficients)
    om = jnp.asarray(omega)
    z = pp.quasi_steady_state(om)
    f, m = pp.loads_from_omega(om, z)
    f0, m0 = lumped.loads_from_omega(om)
    scale = float(jnp.max(jnp.abs(jnp.concatenate([f0, m0 / 0.07]))))
    np.testing.assert_allclose(np.asarray(f), np.asarray(f0), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(np.asarray(m), np.asarray(m0), rtol=0, atol=1e-12 * scale * 0.07)
    np.testing.assert_allclose(np.asarray(pp.state_rate_from_omega(om, z)), 0.0, atol=1e-9)
    np.testing.assert_allclose(np.asarray(pp.induced_velocity(om, z)), 0.0, atol=1e-12)
    if abs(omega[1]) > 1.0:  # a normal velocity: at z = 0 about half of it is induced at
        # once, 1 − φ_N(0) of it (Wagner's φ(0) = ½; the N-state model's is 0.5001)
        from wingbeat.aero.peters import wagner_finite_state

        lam0 = np.asarray(pp.induced_velocity(om, jnp.zeros_like(z)))
        share = 1.0 - float(wagner_finite_state(0.0))
        assert share == pytest.approx(0.5, abs=2e-4)
        np.testing.assert_allclose(lam0, share * np.asarray(-pp.r * om[1]), rtol=1e-10)


def test_passive_peters_loads_are_the_quasi_steady_ones_at_the_effective_normal_velocity():
    """Off the steady limit: one strip's force and moment (C_N, C_T, centre of pressure,
    damping) at (ω, z) equal the quasi-steady loads at the angular velocity whose normal
    hinge velocity is u_z − λ₀ (ω_y' = −(u_z − λ₀)/r), to 1e-12; and at rest the model
    is finite with finite derivatives (forward mode, first and second order)."""
    from wingbeat.aero.coefficients import COEFFICIENT_MODELS
    from wingbeat.aero.unsteady import PetersPassiveAero

    one = PetersPassiveAero([0.05], [0.032], [-0.004], [0.01],
                            COEFFICIENT_MODELS["dickinson1999"]())  # fmt: skip
    rng = np.random.default_rng(3)
    for _ in range(4):
        om = jnp.asarray(rng.normal(0.0, 150.0, 3))
        z = jnp.asarray(rng.normal(0.0, 2.0, one.n_states))
        lam0 = float(one.induced_velocity(om, z)[0])
        u_ze = float(-0.05 * om[1]) - lam0
        om_e = om.at[1].set(-u_ze / 0.05)
        f, m = one.loads_from_omega(om, z)
        f0, m0 = one.loads_from_omega(om_e, one.quasi_steady_state(om_e))
        scale = float(jnp.max(jnp.abs(f0)))
        np.testing.assert_allclose(np.asarray(f), np.asarray(f0), rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(np.asarray(m), np.asarray(m0), rtol=0,
                                   atol=1e-12 * scale * 0.05)  # fmt: skip
    z = jnp.asarray(rng.normal(0.0, 2.0, one.n_states))
    zero = jnp.zeros(3)
    for fn in (lambda o: one.loads_from_omega(o, z)[1], lambda o: one.state_rate_from_omega(o, z)):
        assert np.all(np.isfinite(np.asarray(fn(zero))))
        assert np.all(np.isfinite(np.asarray(jax.jacfwd(fn)(zero))))
        assert np.all(np.isfinite(np.asarray(jax.jacfwd(jax.jacfwd(fn))(zero))))
    np.testing.assert_array_equal(np.asarray(one.state_rate_from_omega(zero, z)), 0.0)


def test_passive_peters_step_in_angle_of_attack_follows_the_finite_state_wagner_function():
    """A wing translating at constant ω_z meets a small step in ω_y (α ≈ 1e-4): each strip's
    normal force rises as Wagner's φ_N(s) with s = U t / b its own distance travelled in
    semichords (``peters.wagner_finite_state``, a matrix exponential — an independent route
    to the model's integrated states). Linear thin-airfoil coefficients, no damping."""
    from wingbeat.aero.peters import wagner_finite_state

    plan, pp = _passive_peters(coefficients=NormalForceSine(2 * np.pi), rotational_damping=0.0)
    wz, alpha = 150.0, 1e-4
    om = jnp.asarray([0.0, -wz * np.tan(alpha), wz])  # u_z = r ω_z tan α > 0
    b = 0.5 * np.asarray(pp.c)
    U = np.asarray(pp.r) * wz / np.cos(alpha)
    ts = jnp.linspace(0.0, 40 * b[0] / U[0], 81)

    def rate(t, z, args):
        return pp.state_rate_from_omega(om, z)

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(rate), diffrax.Dopri8(), ts[0], ts[-1], 1e-7, jnp.zeros(pp.n_states),
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=1e-11, atol=1e-14), max_steps=100_000,
    )  # fmt: skip
    fz = np.asarray(jax.vmap(lambda z: pp.loads_from_omega(om, z)[0][2])(sol.ys))
    # the expected history: each strip's steady force times φ_N of its own distance
    n = len(U)
    steady = np.array([float(pp.loads_from_omega(om, pp.quasi_steady_state(om))[0][2])])
    per_strip = []
    for i in range(n):
        one = eqx.tree_at(lambda m: m.w, pp, pp.w * (jnp.arange(n) == i))
        per_strip.append(float(one.loads_from_omega(om, one.quasi_steady_state(om))[0][2]))
    per_strip = np.asarray(per_strip)
    assert per_strip.sum() == pytest.approx(steady[0], rel=1e-12)
    expected = (per_strip[None, :] * wagner_finite_state(np.asarray(ts)[:, None] * U / b)).sum(1)
    np.testing.assert_allclose(fz, expected, rtol=0, atol=2e-7 * abs(steady[0]))
    assert fz[0] == pytest.approx(0.5 * steady[0], rel=3e-4)  # half the lift at once
    assert 0.85 < fz[-1] / steady[0] < 1.0  # and most of it after 40 semichords


def test_passive_peters_design_keys():
    """``inflow = "peters"`` builds the states into the prescribed-stroke system; its keys
    are checked, and the study refuses what it cannot run on."""
    path = CASES["tec-free-play"].design_path
    d = load_design(path, {"aerodynamics.inflow": "peters", "aerodynamics.strips": 4,
                           "aerodynamics.inflow_states": 3, "studies": {}})  # fmt: skip
    assert d.system.n_aero_states == 2 * 4 * 3
    assert d.system.state_names[-1] == "aero_1_11" and len(d.system.initial_state()) == 8 + 24
    with pytest.raises(DesignError) as err:  # a key of the peters inflow only
        load_design(path, {"aerodynamics.strips": 4})
    assert err.value.key == "aerodynamics.strips" and "inflow = 'peters'" in str(err.value)
    with pytest.raises(DesignError) as err:
        load_design(path, {"aerodynamics.inflow": "peters", "aerodynamics.inflow_states": 16})
    assert err.value.key == "aerodynamics.inflow_states" and "unstable" in str(err.value)
    with pytest.raises(DesignError) as err:  # named at the key, with its value
        load_design(path, {"aerodynamics.inflow_states": 4})
    assert err.value.key == "aerodynamics.inflow_states" and err.value.value == 4
    with pytest.raises(DesignError) as err:  # strips need an outline (an inertia table has none)
        load_design(CASES["drag-parity"].design_path, {"aerodynamics.inflow": "peters"})
    assert err.value.key == "aerodynamics.inflow" and "rectangular-plate" in str(err.value)
    with pytest.raises(DesignError) as err:  # the study needs quasi-steady aerodynamics
        load_design(path, {"aerodynamics.inflow": "peters"})
    assert err.value.key == "studies.unsteady_inflow"
    with pytest.raises(DesignError) as err:  # and a TEC vehicle
        load_design(CASES["drag-parity"].design_path, {"studies.unsteady_inflow": {}})
    assert err.value.key == "studies.unsteady_inflow"


def test_passive_peters_flapping_system_runs_through_the_sweep_engine(tmp_path):
    """A FlappingSystem (the hybrid-actuator's drive, its wings rotating passively) with
    Peters' inflow on 2 strips × 2 states per wing: the batched sweep solves it like any
    design, each point equals the single (unbatched) steady state of that design, and the
    mirror-symmetric vehicle gives equal wings."""
    import tomllib

    from wingbeat.design.load import validate
    from wingbeat.studies import steady
    from wingbeat.studies.flapping_cycle import flapping_cycle
    from wingbeat.studies.sweep import SweepSpec, parse_grid, run_sweep

    d = tomllib.loads(CASES["hybrid-actuator"].design_path.read_text())
    d.pop("studies", None)
    d["wings"]["rotation"] = {"type": "passive", "hinge_stiffness": "0.5 uN*m/rad"}
    d["aerodynamics"] = {"type": "passive-rotation", "inflow": "peters", "strips": 2,
                         "inflow_states": 2}  # fmt: skip
    spec = SweepSpec(axes=(parse_grid("drive.frequency=28Hz:32Hz:2"),), chunk=2)
    ds = run_sweep(d, spec, tmp_path / "peters.nc")
    assert ds["success"].values.all() and ds.attrs["failed_points"] == 0
    np.testing.assert_allclose(ds["mean_lift_left"], ds["mean_lift_right"], rtol=1e-9)
    assert (ds["max_floquet_multiplier"] < 1).all()
    d["drive"]["frequency"] = "32 Hz"
    one = validate(d, "peters point")
    assert one.system.n_aero_states == 2 * 2 * 2
    sol = steady.solve(one.system, one.design.solver)
    cyc = flapping_cycle(one.system, sol)
    point = ds.sel({"drive.frequency": 32.0})
    assert float(point["stroke_pp_left"]) == pytest.approx(cyc.stroke_pp[0], rel=1e-6)
    assert float(point["mean_lift_left"]) == pytest.approx(cyc.mean_lift[0], rel=1e-5)
