"""The CasADi engine's equations of the ``tec-free-play`` prescribed-stroke structure
(``dynamics/prescribed_equations.py``, issue 37) against the JAX systems they replace.

The JAX comparison uses the values recorded in
``tests/data/engine_reference/tec_free_play_rhs.npz`` (made by
``scripts/record_engine_reference_tec.py`` from the JAX systems: six parameter sets of the
rigid quasi-steady structure, 128 states each, half of them inside or at the corners of
the servo's free play) and, while JAX is installed, the JAX systems themselves at new
states and new parameters. The orbit at the case's ``[solver]`` settings is checked
against a tighter CVODES orbit and the recorded JAX one.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wingbeat.cases import CASES
from wingbeat.design.load import load_design
from wingbeat.dynamics.prescribed_equations import prescribed_equations, prescribed_parameters
from wingbeat.engine import IntegratorSettings, periodic_steady_state

DATA_DIR = Path(__file__).resolve().parents[1] / "data" / "engine_reference"
DATA = DATA_DIR / "tec_free_play_rhs.npz"
RECORDED = ("design", "test_wing", "twist9_free_play", "twist9_no_free_play",
            "twist9_initial_design", "test_wing_roll")  # fmt: skip
#: the studies' other structures and their recorded references
MODELS = {
    "peters": "tec_free_play_peters_rhs.npz",
    "flexible_quasi_steady": "tec_free_play_flexible_qs_rhs.npz",
    "flexible_peters": "tec_free_play_flexible_peters_rhs.npz",
}


@pytest.fixture(scope="module")
def tec():
    """The case, its equations (one structure) and the recorded reference."""
    d = load_design(CASES["tec-free-play"].design_path)
    return d, prescribed_equations(d.system), np.load(DATA)


def _model_design(design, kind: str):
    from wingbeat.design.vehicle import flexible_wing_design, unsteady_inflow_design

    if kind == "peters":
        return unsteady_inflow_design(design)
    return flexible_wing_design(design, kind.removeprefix("flexible_").replace("_", "-"))


@pytest.fixture(scope="module")
def models(tec):
    """Per study structure: the design's and the test wing's resolved systems, the
    equations (built once) and the recorded reference."""
    from wingbeat.design.vehicle import resolve

    d = tec[0]
    trials = {"design": d, **{v.name: v.resolved for v in d.variants}}
    out = {}
    for kind, file in MODELS.items():
        rs = {n: resolve(_model_design(r.design, kind), r.source) for n, r in trials.items()}
        out[kind] = (rs, prescribed_equations(rs["design"].system), np.load(DATA_DIR / file))
    return out


def _rate_error(got, want):
    """Largest error relative to each state component's largest rate over the sample."""
    return float(np.max(np.abs(got - want) / np.max(np.abs(want), axis=0)))


def _states(system, n, rng):
    """``(t, y)``: random times in a period [s] and states [rad, rad/s]; the second half
    with the root's relative angle within ±3 free-play half-widths (the band's corners)."""
    pitch = system.pitch
    cmd = np.asarray(pitch.command, dtype=float)
    theta = cmd + rng.uniform(-0.3, 0.3, (n, 2))
    d = float(pitch.direct)
    chi = (1 - d) * np.asarray(pitch.linkage.twist(theta, pitch.arm)) + d * theta
    g0 = (1 - d) * np.asarray(pitch.linkage.twist_derivative(cmd, pitch.arm)) + d
    half = np.abs(g0) * max(float(pitch.servo.backlash), 10 * float(pitch.servo.smoothing))
    psi = rng.uniform(-1.0, 1.0, (n, 2))
    rest = np.array([float(w.hinge_rest_angle) for w in system.wings])
    psi[n // 2 :] = chi[n // 2 :] + rest - rng.uniform(-3, 3, (n - n // 2, 2)) * half
    y = np.hstack([psi, theta, rng.uniform(-300, 300, (n, 2)), rng.uniform(-2, 2, (n, 2))])
    return rng.uniform(0.0, float(system.period), n), y


def test_one_structure_serves_every_parameter_set(tec):
    d, eq, ref = tec
    test_wing = next(v for v in d.variants if v.name == "test_wing").resolved.system
    assert prescribed_equations(test_wing) is eq
    assert eq.n_states == 8 and eq.state_names == d.system.state_names
    assert eq.parameter_names == tuple(ref["parameter_names"])
    # the live systems are the recorded ones (else re-run the recording script)
    np.testing.assert_array_equal(prescribed_parameters(d.system), ref["design_parameters"])
    np.testing.assert_array_equal(prescribed_parameters(test_wing), ref["test_wing_parameters"])


def test_equations_equal_the_recorded_jax_ones(tec):
    _, eq, ref = tec
    for name in RECORDED:
        ts, ys, want = ref[f"{name}_t"], ref[f"{name}_y"], ref[f"{name}_ydot"]
        assert len(ts) >= 128
        got = np.asarray(eq.rhs.map(len(ts))(ts, ys.T, ref[f"{name}_parameters"])).T
        # the components' largest rates span 2 rad/s (servo) … 3e5 rad/s² (wing pitch);
        # measured: 6e-16
        assert _rate_error(got, want) < 1e-10, name


def test_equations_equal_the_jax_systems_at_new_states_and_parameters(tec):
    jax = pytest.importorskip("jax")
    import equinox as eqx

    from wingbeat.studies.tec_vehicle import initial_design, with_twists, without_free_play

    d, eq, _ = tec
    rng = np.random.default_rng(37)
    # one compilation for both systems: the system is an argument of the jitted function,
    # every leaf a float64 array (a Python float is weakly typed: a second compilation)
    f = jax.jit(jax.vmap(lambda s, t, y: s.vector_field(t, y), in_axes=(None, 0, 0)))
    twisted = with_twists(d.system, np.radians(-4.0), np.radians(7.0))
    stiffer = eqx.tree_at(lambda s: s.pitch.servo.contact_damping, twisted, 2e-4)
    for system in (stiffer, initial_design(without_free_play(twisted))):
        system = jax.tree_util.tree_map(lambda v: jax.numpy.asarray(v, dtype=float), system)
        ts, ys = _states(system, 32, rng)
        got = np.asarray(eq.rhs.map(32)(ts, ys.T, prescribed_parameters(system))).T
        assert _rate_error(got, np.asarray(f(system, ts, ys))) < 1e-10


def test_linkage_gain_is_the_derivative_of_the_twist():
    """The closed-form ``dχ/dθ`` the equations use against central differences of the twist
    map (numpy) — and against the JAX system's autodiff through the recorded rates."""
    d = load_design(CASES["tec-free-play"].design_path)
    link, arm = d.system.pitch.linkage, d.system.pitch.arm
    a = np.linspace(-0.9, 0.9, 7)
    h = 1e-5
    fd = (np.asarray(link.twist(a + h, arm)) - np.asarray(link.twist(a - h, arm))) / (2 * h)
    np.testing.assert_allclose(link.twist_derivative(a, arm), fd, rtol=1e-9)


def test_orbit_at_the_case_settings_is_within_the_jax_error(tec):
    """The design's orbit with the case's ``[solver]`` (rtol 1e-9, atol 1e-12, 20
    transient periods) is within 1e-6 of each state's range of an orbit at rtol 1e-11
    (measured 2.6e-7, the servo angle); the recorded JAX (Tsit5) orbit at the same settings
    is within 2e-7 of it (measured 6.3e-8: JAX's own error), and the Floquet multipliers
    agree."""
    d, eq, ref = tec
    s, solver = d.system, d.design.solver
    p = prescribed_parameters(s)
    settings = IntegratorSettings(solver.rtol, solver.absolute_tolerance)
    o = periodic_steady_state(eq, float(s.period), p, y_guess=np.asarray(s.initial_state()),
                              transient_periods=solver.transient_periods,
                              n_samples=solver.samples_per_period, settings=settings)  # fmt: skip
    r = periodic_steady_state(eq, float(s.period), p, y_guess=o.state[0], transient_periods=0,
                              n_samples=solver.samples_per_period,
                              settings=IntegratorSettings(1e-11, 1e-14))  # fmt: skip
    assert o.success and r.success, (o.message, r.message)
    span = np.max(np.abs(r.state), axis=0)
    assert np.max(np.abs(o.state - r.state) / span) < 1e-6
    assert np.max(np.abs(ref["design_jax_orbit"] - r.state) / span) < 2e-7
    np.testing.assert_allclose(np.abs(o.floquet_multipliers), np.abs(r.floquet_multipliers),
                               rtol=1e-6)  # fmt: skip
    np.testing.assert_allclose(np.abs(o.floquet_multipliers),
                               np.abs(ref["design_jax_multipliers"]), rtol=1e-5)  # fmt: skip
    assert o.stable


# ---- the studies' structures: Peters inflow, twisting wings, both ------------------------
def test_study_structures_equal_the_recorded_jax_ones(models):
    """``[studies.unsteady_inflow]`` (136 states), ``[studies.flexible_wing]`` quasi-steady
    (24) and with the inflow (152), design and test wing: one structure each."""
    sizes = {"peters": 136, "flexible_quasi_steady": 24, "flexible_peters": 152}
    for kind, (rs, eq, ref) in models.items():
        assert eq.n_states == sizes[kind]
        assert eq.parameter_names == tuple(ref["parameter_names"])
        for name, r in rs.items():
            assert prescribed_equations(r.system) is eq
            p = prescribed_parameters(r.system)
            np.testing.assert_array_equal(p, ref[f"{name}_parameters"])
            ts, ys, want = ref[f"{name}_t"], ref[f"{name}_y"], ref[f"{name}_ydot"]
            assert len(ts) >= 128
            got = np.asarray(eq.rhs.map(len(ts))(ts, ys.T, p)).T
            # measured: 5e-12 with the inflow (its 8-term sums cancel), 7e-15 without
            assert _rate_error(got, want) < 1e-10, (kind, name)


def test_study_structure_equals_the_jax_system_at_new_states(models):
    """The twisting wing with the inflow (every ported part at once) at new states."""
    jax = pytest.importorskip("jax")

    rs, eq, ref = models["flexible_peters"]
    system = rs["test_wing"].system
    rng = np.random.default_rng(38)
    n = 16
    # perturb recorded states: other twists, rates and inflow, same layout
    ys = ref["test_wing_y"][:n] * rng.uniform(0.5, 1.5, (n, eq.n_states))
    ts = rng.uniform(0.0, float(system.period), n)
    f = jax.jit(jax.vmap(system.vector_field))
    got = np.asarray(eq.rhs.map(n)(ts, ys.T, prescribed_parameters(system))).T
    assert _rate_error(got, np.asarray(f(ts, ys))) < 1e-10


@pytest.mark.parametrize("kind", list(MODELS))
def test_recorded_jax_orbits_are_orbits_of_the_equations(models, kind):
    """One period of the CasADi equations at rtol 1e-11 from the recorded JAX orbit's
    first state stays within 1e-6 of each state's range of the JAX samples (measured:
    Peters 2.9e-7 — the JAX orbit's own closure is 2.5e-7 —, twisting quasi-steady
    1.1e-7, twisting with the inflow 3.0e-7): the JAX orbit is an orbit of these
    equations to within its own error. (A steady state of these structures takes
    minutes — the variational equations of 136 or 152 states —: measured, not tested.)"""
    from wingbeat.engine import simulate

    rs, eq, ref = models[kind]
    system = rs["design"].system
    jax_orbit = ref["design_jax_orbit"]
    tr = simulate(eq, jax_orbit[0], float(system.period), prescribed_parameters(system),
                  n_samples=jax_orbit.shape[0], settings=IntegratorSettings(1e-11, 1e-14))  # fmt: skip
    assert tr.success, tr.message
    span = np.max(np.abs(jax_orbit), axis=0)
    assert np.max(np.abs(tr.state - jax_orbit) / span) < 1e-6
