"""Record the JAX systems' right-hand sides and orbits that the CasADi engine is tested
against (issue 37), so the comparison outlives the JAX code.

Writes ``tests/data/engine_reference/drag_parity_rhs.npz``: for each bundled drag-parity
system (three wing sets, differential free and locked) 128 random states inside the
linkage's range, their times, the parameter vector and JAX's ``vector_field`` there; and
the Uncut PARITy orbit and Floquet multipliers of the JAX steady-state solver with the
case's ``[solver]`` settings. Run from the repository root (about a minute)::

    python scripts/record_engine_reference.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "engine_reference"
N_STATES = 128


def main() -> None:
    import jax

    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.dynamics.flapping_equations import flapping_parameters
    from wingbeat.studies.differential_lock import locked
    from wingbeat.studies.steady import solve

    d = load_design(CASES["drag-parity"].design_path)
    rng = np.random.default_rng(2026_12_25)
    data = {}
    for v in d.variants:
        for mode, system in (("parity", v.resolved.system), ("baseline", locked(v.resolved))):
            name = f"{v.name}_{mode}"
            n = len(system.coordinate_names)
            # |x| ≤ 0.1 mm, |q2| ≤ 0.1 rad, |ψ| ≤ 1 rad; rates of the orbit's size
            scale = np.array([1e-4, 0.1, 1.0, 1.0, 0.3, 60.0, 600.0, 600.0])
            if n == 3:
                scale = np.array([1e-4, 1.0, 1.0, 0.3, 600.0, 600.0])
            ys = rng.uniform(-1.0, 1.0, (N_STATES, 2 * n)) * scale
            ts = rng.uniform(0.0, float(system.period), N_STATES)
            f = jax.jit(lambda t, y, s=system: s.vector_field(t, y))
            data[f"{name}_t"] = ts
            data[f"{name}_y"] = ys
            data[f"{name}_ydot"] = np.stack(
                [np.asarray(f(t, y)) for t, y in zip(ts, ys, strict=True)]
            )
            data[f"{name}_parameters"] = flapping_parameters(system)
            print(name, "recorded")
    sol = solve(d.variants[0].resolved.system, d.design.solver)
    assert sol.success, sol.message
    data["uncut_parity_jax_orbit"] = np.asarray(sol.state)
    data["uncut_parity_jax_multipliers"] = np.asarray(sol.floquet_multipliers)
    OUT.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT / "drag_parity_rhs.npz", **data)
    print("wrote", OUT / "drag_parity_rhs.npz")


if __name__ == "__main__":
    main()
