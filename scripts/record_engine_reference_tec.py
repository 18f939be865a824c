"""Record the JAX prescribed-stroke systems' right-hand sides and orbit that the CasADi
engine's ``tec-free-play`` equations are tested against (issue 37), so the comparison
outlives the JAX code.

Writes ``tests/data/engine_reference/tec_free_play_rhs.npz``. For each parameter set of
the bundled rigid quasi-steady structure — the design (24 Hz) and its ``test_wing``
variant (11.4 Hz) as built, and the studies' systems of the same structure: 9° twist
with free play, without it (backlash 0) and on the initial design (servo on the shaft,
``direct = 1``), and the test wing's roll input (9° on one wing) — ``N_STATES`` random
states (half with the wing anywhere, half with the root's relative angle within three
band half-widths of the free play, so the backlash law's corners are sampled), their
times, the parameter vector (and its names) and JAX's ``vector_field`` there; and the
design's orbit and Floquet multipliers from the JAX steady-state solver with the case's
``[solver]`` settings.

Writes likewise, for the design and the test wing and with the design's JAX orbit, the
studies' other structures (:data:`VARIANT_MODELS`): ``tec_free_play_peters_rhs.npz``
(``[studies.unsteady_inflow]``: Peters' inflow on every blade-element strip, 136 states,
the inflow states scattered about their quasi-steady values),
``tec_free_play_flexible_qs_rhs.npz`` and ``tec_free_play_flexible_peters_rhs.npz``
(``[studies.flexible_wing]``: the wing twisting on 4 elements, quasi-steady, 24 states,
and with the inflow, 152 states).

Run from the repository root (minutes, most of it the JAX steady states); name the parts
to record only those (``rigid``, ``peters``, ``flexible_quasi_steady``,
``flexible_peters``)::

    python scripts/record_engine_reference_tec.py [PART ...]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "engine_reference"
N_STATES = 128
TWIST = np.radians(9.0)  # the studies' twist (Table 3.5), [rad]


def sample_states(system, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """``(t, y)``: ``n`` random times in one period [s] and states (n, 8) [rad, rad/s].

    Servo angles within 0.3 rad of the command, pitch rates ±300 rad/s, servo rates
    ±2 rad/s (the orbit's: ψ̇ ±160, θ̇ ±0.25); the first half with ψ ±1 rad, the second
    with the root's relative angle ``χ(θ) + ψ_0 − ψ`` within ±3 band half-widths
    ``|g_0| δ`` (±30 ``|g_0| ε`` without free play).
    """
    pitch = system.pitch
    cmd = np.asarray(pitch.command, dtype=float)
    theta = cmd + rng.uniform(-0.3, 0.3, (n, 2))
    d = float(pitch.direct)
    chi = (1 - d) * np.asarray(pitch.linkage.twist(theta, pitch.arm)) + d * theta
    g0 = (1 - d) * np.asarray(pitch.linkage.twist_derivative(cmd, pitch.arm)) + d
    s = pitch.servo
    half = np.abs(g0) * max(float(s.backlash), 10 * float(s.smoothing))  # no band: 10 ε
    rest = np.array([float(w.hinge_rest_angle) for w in system.wings])
    psi = rng.uniform(-1.0, 1.0, (n, 2))
    m = n // 2
    psi[m:] = chi[m:] + rest - rng.uniform(-3.0, 3.0, (n - m, 2)) * half
    y = np.hstack([psi, theta, rng.uniform(-300, 300, (n, 2)), rng.uniform(-2, 2, (n, 2))])
    return rng.uniform(0.0, float(system.period), n), y


def sample_inflow(system, t, y, rng) -> np.ndarray:
    """Peters inflow states [m/s] for the states ``y`` (n, 8) at times ``t``: each wing's
    quasi-steady state ``μ = −c u_z`` (λ = 0) at its angular velocity, scaled element by
    element by a random factor in (−0.5, 1.5), so the induced velocity λ₀ ranges from
    beyond the steady one to the opposite sign."""
    phi_dot = np.asarray(system.stroke.angle(t)[1])
    out = []
    for k in range(len(t)):
        for i, w in enumerate(system.wings):
            psi, psid = y[k, i], y[k, 4 + i]
            omega = np.array([psid, -phi_dot[k] * np.cos(psi), phi_dot[k] * np.sin(psi)])
            qs = np.asarray(w.aero.quasi_steady_state(omega))
            out.append(qs * rng.uniform(-0.5, 1.5, qs.shape))
    return np.concatenate(out).reshape(len(t), -1)


def systems(d) -> dict:
    """The recorded parameter sets of the rigid quasi-steady structure."""
    from wingbeat.studies.tec_vehicle import initial_design, with_twists, without_free_play

    test_wing = next(v for v in d.variants if v.name == "test_wing").resolved.system
    twisted = with_twists(d.system, TWIST, TWIST)
    return {
        "design": d.system,
        "test_wing": test_wing,
        "twist9_free_play": twisted,
        "twist9_no_free_play": without_free_play(twisted),
        "twist9_initial_design": initial_design(twisted),
        "test_wing_roll": with_twists(test_wing, TWIST, 0.0),
    }


def record_rigid(d, f) -> None:
    """The rigid quasi-steady structure: six parameter sets and the design's JAX orbit."""
    from wingbeat.engine.tree import parameters
    from wingbeat.studies.steady import solve

    rng = np.random.default_rng(2027_01_37)
    data = {}
    for name, system in systems(d).items():
        ts, ys = sample_states(system, N_STATES, rng)
        params = parameters(system)
        data[f"{name}_t"] = ts
        data[f"{name}_y"] = ys
        data[f"{name}_ydot"] = np.asarray(f(system, ts, ys))
        data[f"{name}_parameters"] = params.values
        data["parameter_names"] = np.asarray(params.names)
        print(name, "recorded")
    sol = solve(d.system, d.design.solver)
    assert sol.success, sol.message
    data["design_jax_orbit"] = np.asarray(sol.state)
    data["design_jax_multipliers"] = np.asarray(sol.floquet_multipliers)
    OUT.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT / "tec_free_play_rhs.npz", **data)
    print("wrote", OUT / "tec_free_play_rhs.npz")


#: the studies' structures beyond the rigid quasi-steady one: output file, rng seed
VARIANT_MODELS = {
    "peters": ("tec_free_play_peters_rhs.npz", 2027_01_38),
    "flexible_quasi_steady": ("tec_free_play_flexible_qs_rhs.npz", 2027_01_39),
    "flexible_peters": ("tec_free_play_flexible_peters_rhs.npz", 2027_01_40),
}


def model_design(design, kind: str):
    """The design of a study's model: ``[studies.unsteady_inflow]`` (``peters``) or
    ``[studies.flexible_wing]`` (``flexible_<inflow>``)."""
    from wingbeat.design.vehicle import flexible_wing_design, unsteady_inflow_design

    if kind == "peters":
        return unsteady_inflow_design(design)
    return flexible_wing_design(design, kind.removeprefix("flexible_").replace("_", "-"))


def sample_twisting(system, t, y, rng) -> np.ndarray:
    """States of a twisting wing from the rigid wing's ``y`` (n, 8): twists ±0.2 rad and
    twist rates ±100 rad/s at every node inserted after the servo angles and rates."""
    n, nq = len(t), system._n_q
    twist = rng.uniform(-0.2, 0.2, (n, nq - 4))
    twist_rate = rng.uniform(-100, 100, (n, nq - 4))
    return np.hstack([y[:, :4], twist, y[:, 4:8], twist_rate])


def record_model(d, f, kind: str) -> None:
    """A study's structure (:data:`VARIANT_MODELS`): the design and the test wing, and the
    design's JAX orbit."""
    from wingbeat.design.vehicle import resolve
    from wingbeat.engine.tree import parameters
    from wingbeat.studies.steady import solve

    path, seed = VARIANT_MODELS[kind]
    rng = np.random.default_rng(seed)
    data = {}
    trials = {"design": d, **{v.name: v.resolved for v in d.variants}}
    for name, r in trials.items():
        ru = resolve(model_design(r.design, kind), r.source)
        system = ru.system
        ts, ys = sample_states(system, N_STATES, rng)
        if system.n_aero_states:
            ys = np.hstack([ys, sample_inflow(system, ts, ys, rng)])
        if kind.startswith("flexible"):
            ys = np.hstack([sample_twisting(system, ts, ys, rng), ys[:, 8:]])
        params = parameters(system)
        data[f"{name}_t"] = ts
        data[f"{name}_y"] = ys
        data[f"{name}_ydot"] = np.asarray(f(system, ts, ys))
        data[f"{name}_parameters"] = params.values
        data["parameter_names"] = np.asarray(params.names)
        print(kind, name, "recorded")
        if name == "design":
            sol = solve(system, ru.design.solver)
            assert sol.success, sol.message
            data["design_jax_orbit"] = np.asarray(sol.state)
            data["design_jax_multipliers"] = np.asarray(sol.floquet_multipliers)
    np.savez_compressed(OUT / path, **data)
    print("wrote", OUT / path)


def main(parts=("rigid", *VARIANT_MODELS)) -> None:
    import jax

    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design

    d = load_design(CASES["tec-free-play"].design_path)
    # one compilation per structure: the system is an argument
    f = jax.jit(jax.vmap(lambda s, t, y: s.vector_field(t, y), in_axes=(None, 0, 0)))
    if "rigid" in parts:
        record_rigid(d, f)
    for kind in VARIANT_MODELS:
        if kind in parts:
            record_model(d, f, kind)


if __name__ == "__main__":
    main(tuple(sys.argv[1:]) or ("rigid", *VARIANT_MODELS))
