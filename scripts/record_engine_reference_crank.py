"""Record the JAX crank drive's right-hand side and orbits that the CasADi crank equations
and the autonomous orbit solver are tested against (issue 37), so the comparison outlives
the JAX code.

Writes ``tests/data/engine_reference/apparatus_rhs.npz``:

- for the bundled ``apparatus`` drive (``apparatus``) and the same structure at another
  operating point that exercises every term (``apparatus_wind``: 4 m/s in-plane free
  stream, so both branches of the closed-form torque integral, 12 V, N_g = 14, a crank
  inertia, h0 ≠ l0, more friction): 128 random states (θ over three turns, θ̇ from
  backwards to beyond the no-load speed) and four special ones (the dead centres, θ̇ = 0),
  random times, the parameter vector and JAX's ``vector_field`` there;
- today's JAX steady state of the case (``wingbeat.studies.steady.solve``: autonomous
  shooting with the case's ``[solver]`` settings): time, state, period, multipliers;
- today's JAX crank orbit (``analysis.crank_orbit.crank_steady_state``, what the case
  reports): its samples uniform in crank angle, period, Liouville multiplier and signals.

Run from the repository root (about two minutes)::

    python scripts/record_engine_reference_crank.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "engine_reference"
N_STATES = 128


def wind_variant(system):
    """The case's drive with other numbers, same structure (see the module docstring)."""
    import equinox as eqx

    l0 = float(system.mechanism.rod_length)
    return eqx.tree_at(
        lambda m: (m.voltage, m.gear_ratio, m.crank_inertia, m.aero.v_inf, m.mechanism.h0,
                   m.motor.viscous_friction),
        system, (12.0, 14.0, 2e-6, 4.0, 1.05 * l0, 3e-6),
    )  # fmt: skip


def states(rng, n=N_STATES):
    """``(t, y)``: n random states and four special ones [s], [rad, rad/s]."""
    theta = rng.uniform(-2 * np.pi, 4 * np.pi, n)
    rate = rng.uniform(-40.0, 120.0, n)
    special = np.array([[0.0, 60.0], [np.pi, 60.0], [1.0, 0.0], [0.0, 0.0]])
    ys = np.vstack([np.stack([theta, rate], axis=1), special])
    return rng.uniform(0.0, 1.0, len(ys)), ys


def main() -> None:
    import jax

    from wingbeat.analysis.crank_orbit import crank_steady_state
    from wingbeat.analysis.periodic import arrays_as_leaves
    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.dynamics.crank_equations import crank_parameters
    from wingbeat.engine.tree import parameters
    from wingbeat.studies.steady import solve

    d = load_design(CASES["apparatus"].design_path)
    rng = np.random.default_rng(2026_12_26)
    field = jax.jit(jax.vmap(lambda m, t, y: m.vector_field(t, y), in_axes=(None, 0, 0)))
    data = {"parameter_names": np.array(parameters(d.system).names)}
    for name, system in (("apparatus", d.system), ("apparatus_wind", wind_variant(d.system))):
        ts, ys = states(rng)
        data[f"{name}_t"] = ts
        data[f"{name}_y"] = ys
        data[f"{name}_ydot"] = np.asarray(field(arrays_as_leaves(system), ts, ys))
        data[f"{name}_parameters"] = crank_parameters(system)
        print(name, "recorded")

    sol = solve(d.system, d.design.solver)
    assert sol.success, sol.message
    data["jax_orbit_time"] = np.asarray(sol.time)
    data["jax_orbit_state"] = np.asarray(sol.state)
    data["jax_orbit_period"] = np.float64(sol.period)
    data["jax_orbit_multipliers"] = np.asarray(sol.floquet_multipliers)
    print("steady state recorded, period", sol.period)

    o = crank_steady_state(d.system)
    assert o.success, o.message
    data["jax_crank_period"] = np.float64(o.period)
    data["jax_crank_multiplier"] = np.float64(o.floquet_multiplier)
    data["jax_crank_theta"] = np.asarray(o.crank_angle)
    for key in ("time", "theta_dot", "phi", "phi_dot", "phi_ddot", "current", "motor_torque",
                "motor_speed", "aero_torque"):  # fmt: skip
        data[f"jax_crank_{key}"] = np.asarray(getattr(o, key))
    print("crank orbit recorded, frequency", o.frequency)
    OUT.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT / "apparatus_rhs.npz", **data)
    print("wrote", OUT / "apparatus_rhs.npz")


if __name__ == "__main__":
    main()
