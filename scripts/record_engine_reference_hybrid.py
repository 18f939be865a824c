"""Record the JAX systems' right-hand sides and orbits that the CasADi engine's
hybrid-actuator equations are tested against (issue 37), so the comparison outlives JAX.

Writes ``tests/data/engine_reference/hybrid_actuator_rhs.npz`` for the bundled
``hybrid-actuator`` case's two structures: ``correlated`` (the case's own system,
``q = (δ1,)``, correlated rotation and stroke-plane aerodynamics) and ``passive``
(``[studies.passive_comparison]``: ``q = (δ1, ψ_L, ψ_R)``, compliant hinges and the
passive-rotation aerodynamics), each built as the control sweep builds them
(:func:`~wingbeat.studies.control_sweep.system_at`) at three (drive frequency, δ2)
points of the sweep's range. For each system, 128 random states inside the linkage's
range (``|δ1| ≤ 300 µm``, where it assembles for every δ2 of the sweep), their times,
the parameter vector and JAX's ``vector_field`` there (``{name}_t``, ``{name}_y``,
``{name}_ydot``, ``{name}_parameters``, ``{name}_frequency`` [Hz], ``{name}_delta2``
[m]); at the design point (30 Hz, δ2 = 0) also JAX's ``body_loads`` there
(``{name}_force_B`` etc., (128, 2, 3) [N], [N m]). And for each structure at the design
point the JAX steady state (:func:`jax_orbit`, from rest) at the case's ``[solver]`` settings
(``{structure}_jax_orbit``, ``_jax_multipliers``) and at rtol 1e-11, atol 1e-17
(``_jax_tight_orbit``, ``_jax_tight_multipliers``): their difference is the JAX
orbit's own error at the case's settings. Run from the repository root (about ten
minutes on two shared cores; each JAX steady state takes one to three)::

    python scripts/record_engine_reference_hybrid.py
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "engine_reference"
FILE = "hybrid_actuator_rhs.npz"
N_STATES = 128
#: (name, drive frequency [Hz], δ2 [m]) per structure: the design point and two more
#: points of the control sweep's range (20-40 Hz, δ2 = -75 .. +75 µm)
POINTS = (("design", 30.0, 0.0), ("low", 20.0, -75e-6), ("high", 40.0, 50e-6))
#: half-widths of the sampled states: δ1 [m], ψ [rad], δ1 rate [m/s], ψ rate [rad/s]
#: (the design orbit: δ1 ±300 µm, δ1 rate ±0.06 m/s, ψ within ±1 rad)
SCALE_Q, SCALE_QD = (3e-4, 1.0, 1.0), (0.1, 600.0, 600.0)
TIGHT = {"rtol": 1e-11, "atol": 1e-17}
#: the airframe loads recorded at the design point's states (FlappingSystem.body_loads)
LOADS = ("force_B", "torque_B", "aero_force_B", "aero_torque_B")


def systems(design):
    """``{structure: {point: system}}`` of the case's two structures at :data:`POINTS`."""
    from wingbeat.design.vehicle import passive_comparison_design
    from wingbeat.studies.control_sweep import system_at

    structures = {"correlated": design, "passive": passive_comparison_design(design)}
    return {s: {name: system_at(d, f, d2) for name, f, d2 in POINTS} for s, d in structures.items()}


def sample_states(rng, n_coordinates: int, period: float):
    """``(t, y)``: :data:`N_STATES` random times in one period [s] and states [SI]."""
    scale = np.array(SCALE_Q[:n_coordinates] + SCALE_QD[:n_coordinates])
    ys = rng.uniform(-1.0, 1.0, (N_STATES, 2 * n_coordinates)) * scale
    return rng.uniform(0.0, period, N_STATES), ys


def jax_orbit(system, solver):
    """The JAX steady state of ``system`` with ``solver`` (a ``[solver]`` table) settings,
    from rest: :func:`wingbeat.analysis.periodic.periodic_steady_state` itself (the JAX
    branch of :func:`wingbeat.studies.steady.solve`, which takes a ported structure to
    the CasADi engine)."""
    from wingbeat.analysis.periodic import periodic_steady_state

    return periodic_steady_state(system, system.initial_state(),
                                 transient_periods=solver.transient_periods,
                                 n_samples=solver.samples_per_period, rtol=solver.rtol,
                                 atol=solver.absolute_tolerance)  # fmt: skip


def main() -> None:
    # 64-bit JAX, imported here: the tests import this module for its points and
    # sampling, and need no JAX for it
    import jax

    from wingbeat import _jaxconfig  # noqa: F401
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.dynamics.flapping_equations import flapping_parameters

    d = load_design(CASES["hybrid-actuator"].design_path)
    rng = np.random.default_rng(2026_12_26)
    # one compilation per structure: the system is an argument, its numbers traced
    rhs = jax.jit(lambda s, t, y: s.vector_field(t, y))
    loads = jax.jit(lambda s, t, y: {k: s.body_loads(t, y)[k] for k in LOADS})
    data = {}
    for structure, points in systems(d.design).items():
        for (point, f, d2), system in zip(POINTS, points.values(), strict=True):
            name = f"{structure}_{point}"
            ts, ys = sample_states(rng, len(system.coordinate_names), float(system.period))
            margin = np.asarray(system.kinematics.transmission.assembly_margin(ys[:, 0], d2))
            assert margin.min() > 0.05, (name, margin.min())  # well inside the linkage's range
            want = np.stack([np.asarray(rhs(system, t, y)) for t, y in zip(ts, ys, strict=True)])
            assert np.all(np.isfinite(want)), name
            data.update({f"{name}_t": ts, f"{name}_y": ys, f"{name}_ydot": want,
                         f"{name}_parameters": flapping_parameters(system),
                         f"{name}_frequency": np.float64(f), f"{name}_delta2": np.float64(d2)})  # fmt: skip
            if point == "design":
                for k in LOADS:
                    data[f"{name}_{k}"] = np.stack([np.asarray(loads(system, t, y)[k])
                                                    for t, y in zip(ts, ys, strict=True)])  # fmt: skip
            print(name, "recorded", flush=True)
        system = points["design"]
        for tag, solver in (
            ("jax", d.design.solver),
            ("jax_tight", d.design.solver.model_copy(update=TIGHT)),
        ):
            t0 = time.perf_counter()
            sol = jax_orbit(system, solver)
            assert sol.success, (structure, tag, sol.message)
            data[f"{structure}_{tag}_orbit"] = np.asarray(sol.state)
            data[f"{structure}_{tag}_multipliers"] = np.asarray(sol.floquet_multipliers)
            print(f"{structure} {tag} orbit ({time.perf_counter() - t0:.0f} s)", flush=True)
        own = np.max(
            np.abs(data[f"{structure}_jax_orbit"] - data[f"{structure}_jax_tight_orbit"])
            / np.max(np.abs(data[f"{structure}_jax_tight_orbit"]), axis=0)
        )
        print(f"{structure}: the JAX orbit's own error at the case's settings {own:.2e}")
    OUT.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT / FILE, **data)
    print("wrote", OUT / FILE)


if __name__ == "__main__":
    main()
