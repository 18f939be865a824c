"""Record the JAX MFI-thorax system's right-hand side and orbit that the CasADi engine is
tested against (issue 37), so the comparison outlives the JAX code.

Writes ``tests/data/engine_reference/mfi_thorax_rhs.npz`` for the bundled ``mfi-thorax``
case (one structure: four actuator-tip coordinates on
:class:`~wingbeat.dynamics.mfi_thorax.ThoraxKinematics`):

- ``t`` (128,) [s], ``y`` (128, 8) [m, m/s]: random states where both wings assemble
  (:func:`sample_states`) at random times of the drive period;
- ``ydot`` (128, 8) [m/s, m/s²]: JAX's ``FlappingSystem.vector_field`` there;
- ``parameters`` (n_p,) [SI]: the system's parameter vector
  (:func:`~wingbeat.dynamics.flapping_equations.flapping_parameters`);
- ``jax_orbit`` (201, 8), ``jax_multipliers`` (8,): the periodic steady state of the JAX
  solver (:func:`wingbeat.analysis.periodic.periodic_steady_state`, Tsit5 + Newton) at
  the case's ``[solver]`` settings (what ``[studies.thorax_steady_state]`` ran before the
  port), and its ``jax_residual`` [-].

Run from the repository root (about five minutes, most of it XLA compiling the solver)::

    python scripts/record_engine_reference_mfi.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "engine_reference"
N_STATES = 128
TIP = 25e-6
"""Half-range of the leading spars' tip deflections sampled [m] (the case's orbit:
±16 µm; the transmissions' singular positions: ±48 µm)."""
SPREAD = 10e-6
"""Half-range of lagging − leading tip deflection sampled [m] (the differential's phase
limit asin(h/L) = 14.5° is about 11.6 µm of it at rest)."""
RATE = 5e-3
"""Half-range of the tip velocities sampled [m/s] (the orbit's: ±3.6 mm/s)."""


def sample_states(kinematics, rng, n: int) -> np.ndarray:
    """``n`` states ``(q, q̇)`` [m, m/s], shape (n, 8), uniform in the boxes above and kept
    only where both wings assemble with their spar phase within 90 % of the
    differential's limit (rejection sampling on the numpy kinematics)."""
    lim = 0.9 * kinematics.differential.max_phase
    out = []
    while len(out) < n:
        lead = rng.uniform(-TIP, TIP, 2)
        lag = lead + rng.uniform(-SPREAD, SPREAD, 2)
        q = np.array([lead[0], lag[0], lead[1], lag[1]])
        a1, a2 = (np.asarray(a, dtype=float) for a in kinematics.spar_angles(q))
        if not (np.all(np.isfinite(a1)) and np.all(np.isfinite(a2))):
            continue
        if np.max(np.abs(a2 - a1)) >= lim:
            continue
        out.append(np.concatenate([q, rng.uniform(-RATE, RATE, 4)]))
    return np.stack(out)


def main() -> None:
    import jax

    from wingbeat.analysis.periodic import arrays_as_leaves, periodic_steady_state
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.dynamics.flapping_equations import flapping_parameters

    d = load_design(CASES["mfi-thorax"].design_path)
    system = d.system
    rng = np.random.default_rng(2026_37_04)
    ys = sample_states(system.kinematics, rng, N_STATES)
    ts = rng.uniform(0.0, float(system.period), N_STATES)
    f = jax.jit(lambda t, y: system.vector_field(t, y))
    data = {
        "t": ts,
        "y": ys,
        "ydot": np.stack([np.asarray(f(t, y)) for t, y in zip(ts, ys, strict=True)]),
        "parameters": flapping_parameters(system),
    }
    print("right-hand side recorded")
    solver = d.design.solver
    sol = periodic_steady_state(
        arrays_as_leaves(system), system.initial_state(),
        transient_periods=solver.transient_periods, n_samples=solver.samples_per_period,
        rtol=solver.rtol, atol=solver.absolute_tolerance,
    )  # fmt: skip
    assert sol.success, sol.message
    data["jax_orbit"] = np.asarray(sol.state)
    data["jax_multipliers"] = np.asarray(sol.floquet_multipliers)
    data["jax_residual"] = np.asarray(float(sol.residual))
    print("orbit recorded, residual", float(sol.residual))
    OUT.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT / "mfi_thorax_rhs.npz", **data)
    print("wrote", OUT / "mfi_thorax_rhs.npz")


if __name__ == "__main__":
    main()
