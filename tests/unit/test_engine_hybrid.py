"""The CasADi engine's equations of the bundled ``hybrid-actuator`` case against the JAX
systems they replace (issue 37).

Two structures: ``correlated`` (the case's own system: ``q = (δ1,)`` on the hybrid
four-bar, rotation correlated with the stroke, stroke-plane aerodynamics) and
``passive`` (``[studies.passive_comparison]``: ``q = (δ1, ψ_L, ψ_R)``, compliant hinges,
passive-rotation aerodynamics). The comparison uses the values recorded in
``tests/data/engine_reference/hybrid_actuator_rhs.npz`` (made by
``scripts/record_engine_reference_hybrid.py`` from the JAX systems) and, while JAX is
installed, the JAX systems themselves at new states and new control positions.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from wingbeat.engine import IntegratorSettings, periodic_steady_state

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "engine_reference" / "hybrid_actuator_rhs.npz"
STRUCTURES = ("correlated", "passive")


def _recorder():
    """``scripts/record_engine_reference_hybrid.py`` as a module (its points and sampling)."""
    name = "record_engine_reference_hybrid"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
        sys.modules[name] = module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    return sys.modules[name]


@pytest.fixture(scope="module")
def case():
    """The case's design, its systems at the recorded points and their equations (each
    structure built once)."""
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.dynamics.flapping_equations import flapping_equations, flapping_parameters

    d = load_design(CASES["hybrid-actuator"].design_path)
    out = {}
    for structure, points in _recorder().systems(d.design).items():
        for point, system in points.items():
            out[f"{structure}_{point}"] = (
                system, flapping_equations(system), flapping_parameters(system)
            )  # fmt: skip
    return d, out


@pytest.fixture(scope="module")
def reference():
    return dict(np.load(DATA))


def _relative_error(got, want):
    """Largest error relative to each state component's largest rate over the sample."""
    return float(np.max(np.abs(got - want) / np.max(np.abs(want), axis=0)))


def test_one_equation_set_per_structure(case):
    d, systems = case
    assert d.system.kinematics.passive_rotation is False
    eqs = {name: eq for name, (_, eq, _) in systems.items()}
    for s in STRUCTURES:  # frequency and δ2 are parameters: one structure each
        assert eqs[f"{s}_design"] is eqs[f"{s}_low"] is eqs[f"{s}_high"]
    assert eqs["correlated_design"] is not eqs["passive_design"]
    assert eqs["correlated_design"].state_names == ("delta1", "delta1_dot")
    assert eqs["passive_design"].n_states == 6
    # the control position is a parameter, not a constant of the equations
    names = eqs["correlated_design"].parameter_names
    assert "kinematics.delta2" in names and "drives[0].frequency" in names
    # the run takes this structure to the engine (studies.steady), with the design's numbers
    from wingbeat.studies.steady import engine_equations

    eq, p = engine_equations(d.system)
    assert eq is eqs["correlated_design"]
    np.testing.assert_array_equal(p, systems["correlated_design"][2])


def test_equations_equal_the_recorded_jax_ones(case, reference):
    _, systems = case
    for name, (_, eq, p) in systems.items():
        np.testing.assert_array_equal(p, reference[f"{name}_parameters"])
        ts, ys, want = (reference[f"{name}_{k}"] for k in ("t", "y", "ydot"))
        assert len(ts) >= 128
        got = np.asarray(eq.rhs.map(len(ts))(ts, ys.T, p)).T
        err = _relative_error(got, want)
        assert err < 1e-10, (name, err)  # measured: ≤ 3e-15


def test_airframe_loads_equal_the_recorded_jax_ones(case, reference):
    """The engine's load outputs (what :mod:`wingbeat.studies.flapping_cycle` reads for a
    ported structure) equal ``FlappingSystem.body_loads`` at the recorded states, each
    relative to its largest magnitude over the sample."""
    _, systems = case
    keys = _recorder().LOADS
    for structure in STRUCTURES:
        name = f"{structure}_design"
        _, eq, p = systems[name]
        ts, ys = reference[f"{name}_t"], reference[f"{name}_y"]
        out = eq.output_function(keys).map(len(ts))(ts, ys.T, p)
        for key, v in zip(keys, out, strict=True):
            want = reference[f"{name}_{key}"].reshape(len(ts), -1)
            err = float(np.max(np.abs(np.asarray(v).T - want)) / np.max(np.abs(want)))
            assert err < 1e-10, (name, key, err)


def test_equations_equal_the_jax_systems_at_new_states(case):
    """At a control position and frequency not recorded (δ2 = 33 µm, 27 Hz), 24 new states
    per structure, JAX compiled once per structure."""
    jax = pytest.importorskip("jax")
    from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
    from wingbeat.design.vehicle import passive_comparison_design
    from wingbeat.dynamics.flapping_equations import flapping_equations, flapping_parameters
    from wingbeat.studies.control_sweep import system_at

    rec = _recorder()
    d, _ = case
    designs = {"correlated": d.design, "passive": passive_comparison_design(d.design)}
    rng = np.random.default_rng(37)
    rhs = jax.jit(lambda s, t, y: s.vector_field(t, y))  # one compilation per structure
    for structure, design in designs.items():
        system = system_at(design, 27.0, 33e-6)
        eq, p = flapping_equations(system), flapping_parameters(system)
        ts, ys = rec.sample_states(rng, len(system.coordinate_names), float(system.period))
        ts, ys = ts[:24], ys[:24]
        want = np.stack([np.asarray(rhs(system, t, y)) for t, y in zip(ts, ys, strict=True)])
        got = np.asarray(eq.rhs.map(len(ts))(ts, ys.T, p)).T
        err = _relative_error(got, want)
        assert err < 1e-10, (structure, err)


def test_equations_are_nan_where_the_linkage_cannot_assemble(case):
    """As the JAX systems: a state outside the four-bar's range is not finite (so a
    solver stops), not a system with the unassembled wing left out."""
    _, systems = case
    for structure in STRUCTURES:
        system, eq, p = systems[f"{structure}_high"]  # δ2 = +50 µm
        n = len(system.coordinate_names)
        tr, d2 = system.kinematics.transmission, system.kinematics.delta2
        inside, outside = -3e-4, -5e-4  # δ1 [m]: the left side fails to assemble at -5e-4
        assert float(tr.assembly_margin(np.asarray(outside), d2)) < 0
        for d1, finite in ((inside, True), (outside, False)):
            y = np.zeros(2 * n)
            y[0], y[n] = d1, 0.01
            ydot = np.asarray(eq.rhs(0.3 * system.period, y, p)).ravel()
            assert bool(np.all(np.isfinite(ydot))) is finite, (structure, d1, ydot)


def test_added_mass_is_refused(case):
    from wingbeat.design.vehicle import build_system
    from wingbeat.dynamics.flapping_equations import NotPorted, flapping_equations

    d, _ = case
    aero = d.design.aerodynamics.model_copy(update={"added_mass": True})
    system = build_system(d.design.model_copy(update={"aerodynamics": aero}))
    assert system.has_added_mass
    with pytest.raises(NotPorted, match="added mass"):
        flapping_equations(system)


@pytest.mark.parametrize("structure", STRUCTURES)
def test_orbit_is_more_accurate_than_the_jax_one(case, reference, structure):
    """The design-point orbit at the case's ``[solver]`` settings (rtol 1e-8, from rest) is
    within 1e-6 (relative to each state's range) of the orbit at rtol 1e-11 (measured:
    1.8e-8 correlated, 1.9e-7 passive). The recorded JAX (Tsit5) orbit at rtol 1e-11
    agrees with that reference to 1e-9 (1.0e-10, 4.3e-10); the JAX orbit at the case's
    settings to its own error (its distance from the rtol 1e-11 JAX orbit: 2.6e-8,
    4.3e-7), and the CasADi orbit at the same settings is closer. The multipliers at the
    two tolerances agree to 6e-7; JAX's (``jacfwd`` through its solver, not
    error-controlled) are 4e-5 off at rtol 1e-11 and 2e-4 at the case's settings."""
    d, systems = case
    system, eq, p = systems[f"{structure}_design"]
    sv = d.design.solver
    o = periodic_steady_state(eq, system.period, p, transient_periods=sv.transient_periods,
                              n_samples=sv.samples_per_period,
                              settings=IntegratorSettings(sv.rtol, sv.absolute_tolerance))  # fmt: skip
    r = periodic_steady_state(eq, system.period, p, y_guess=o.state[0], transient_periods=0,
                              n_samples=sv.samples_per_period,
                              settings=IntegratorSettings(**_recorder().TIGHT))  # fmt: skip
    assert o.success and r.success, (o.message, r.message)
    scale = np.max(np.abs(r.state), axis=0)

    def dist(a, b):
        return float(np.max(np.abs(a - b) / scale))

    jax_case, jax_tight = (reference[f"{structure}_{k}_orbit"] for k in ("jax", "jax_tight"))
    own = dist(jax_case, jax_tight)  # the JAX orbit's own error at the case's settings
    assert own < 1e-6
    assert dist(o.state, r.state) < 1e-6
    assert dist(jax_tight, r.state) < 1e-9
    assert dist(jax_case, r.state) < 1.1 * own
    assert dist(o.state, r.state) < dist(jax_case, r.state)
    mult = np.abs(o.floquet_multipliers)
    np.testing.assert_allclose(mult, np.abs(r.floquet_multipliers), rtol=1e-5)
    np.testing.assert_allclose(
        mult, np.abs(reference[f"{structure}_jax_tight_multipliers"]), rtol=1e-4
    )
    np.testing.assert_allclose(mult, np.abs(reference[f"{structure}_jax_multipliers"]), rtol=1e-3)
    assert o.stable
