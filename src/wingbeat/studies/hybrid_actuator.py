"""The studies of a hybrid-actuator design: the kinematic study (eq. (1) against the
loop-closure solver), the frequency × δ2 sweep of the correlated-rotation model, the
design-frequency cycles of both wing models, the derived resonance and yaw quantities,
and the sweep point of ``wingbeat sweep``.

:func:`run` calls the solvers and returns a frozen :class:`HybridRun`;
:mod:`wingbeat.reports.hybrid_actuator` turns it into tables, figures and files.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from wingbeat.analysis.periodic import (
    arrays_as_leaves,
    periodic_steady_state,
    periodic_steady_state_batch,
)
from wingbeat.design.hybrid_actuator import (
    ResolvedHybridActuator,
    build_correlated_system,
    build_passive_system,
)
from wingbeat.mechanisms.hybrid_transmission import finio_eq1
from wingbeat.studies.flapping_cycle import YAW, FlappingCycle, flapping_cycle

__all__ = [
    "SWEEP_POINT",
    "HybridRun",
    "amplitude_difference",
    "delta2_key",
    "difference_variation",
    "kinematic_stroke_at",
    "peak_frequency",
    "resonance",
    "run",
    "solve_cycle",
    "solve_cycles",
    "yaw_acceleration",
    "yaw_torque",
]


@dataclass(frozen=True)
class HybridRun:
    """All results of one hybrid-actuator run (SI).

    Attributes
    ----------
    resolved : ResolvedHybridActuator
    kin_delta2 : (k,) control positions of the kinematic study [m]
    kin_stroke_eq1, kin_stroke_closure : (k, 2) peak-to-peak stroke (left, right) at
        δ1 = ±A from eq. (1) and from the loop-closure solver [rad]
    frequencies : (f,) [Hz]; delta2 : (d,) [m]
    stroke_pp : (f, d, 2) [rad]; delta1_amplitude : (f, d) [m]
    mean_lift : (f, d, 2) [N]; mean_torque_B : (f, d, 3) [N m]
    success : (f, d) bool; message : (f, d) str; max_multiplier : (f, d)
    correlated, passive : dict δ2 key -> FlappingCycle at the design frequency
        (``passive`` empty if the design turns it off)
    """

    resolved: ResolvedHybridActuator
    kin_delta2: np.ndarray
    kin_stroke_eq1: np.ndarray
    kin_stroke_closure: np.ndarray
    frequencies: np.ndarray
    delta2: np.ndarray
    stroke_pp: np.ndarray
    delta1_amplitude: np.ndarray
    mean_lift: np.ndarray
    mean_torque_B: np.ndarray
    success: np.ndarray
    message: np.ndarray
    max_multiplier: np.ndarray
    correlated: dict
    passive: dict


def delta2_key(delta2: float) -> str:
    """Summary key of a control position [m]: ``delta2_0um``, ``delta2_plus75um``, ..."""
    um = float(np.round(delta2 * 1e6, 6))
    if um == 0:
        return "delta2_0um"
    return f"delta2_{'plus' if um > 0 else 'minus'}{abs(um):g}um"


def solve_cycle(model, resolved: ResolvedHybridActuator, y_guess=None) -> FlappingCycle:
    """Periodic steady state of one model with the design's solver settings."""
    s = resolved.design.solver
    n = len(model.kinematics.coordinate_names)
    sol = periodic_steady_state(
        model,
        jnp.zeros(2 * n) if y_guess is None else y_guess,
        transient_periods=s.transient_periods,
        n_samples=s.samples_per_period,
        rtol=s.rtol,
        atol=s.rtol * 1e-6,
    )
    return flapping_cycle(model, sol)


def solve_cycles(models, resolved: ResolvedHybridActuator) -> list[FlappingCycle]:
    """Periodic steady states of models of one structure in one batched solve.

    :func:`~wingbeat.analysis.periodic.periodic_steady_state_batch` with the design's
    solver settings (one compilation, ``vmap`` over the models), from rest.
    """
    s = resolved.design.solver
    models = [arrays_as_leaves(m) for m in models]
    n = len(models[0].kinematics.coordinate_names)
    sols = periodic_steady_state_batch(
        models,
        jnp.zeros(2 * n),
        transient_periods=s.transient_periods,
        n_samples=s.samples_per_period,
        rtol=s.rtol,
        atol=s.rtol * 1e-6,
    )
    return [flapping_cycle(m, sol) for m, sol in zip(models, sols, strict=True)]


def peak_frequency(frequencies, amplitude) -> float:
    """Frequency of the maximum of a sampled response [Hz], refined by a parabola
    through the largest sample and its neighbours (the grid end if the maximum is there)."""
    f, a = np.asarray(frequencies), np.asarray(amplitude)
    i = int(np.nanargmax(a))
    if i == 0 or i == len(a) - 1:
        return float(f[i])
    am, a0, ap = a[i - 1], a[i], a[i + 1]
    h = f[i + 1] - f[i]
    den = am - 2 * a0 + ap
    return float(f[i] + 0.5 * h * (am - ap) / den) if den < 0 else float(f[i])


def run(resolved: ResolvedHybridActuator, progress=None) -> HybridRun:
    """Kinematic study, frequency × δ2 sweep and design-frequency cycles.

    Parameters
    ----------
    resolved : ResolvedHybridActuator
    progress : callable(str) or None
        Called with a short status message (for a CLI status line).
    """
    say = progress or (lambda _msg: None)
    d = resolved.design
    tr, k = resolved.transmission, d.kinematics
    say("kinematic study")
    kin_d2 = np.union1d(np.linspace(k.delta2_min, k.delta2_max, k.points), resolved.delta2_values)
    amp = k.delta1_amplitude
    closure = np.asarray(tr.stroke_totals(amp, jnp.asarray(kin_d2)))
    t = d.transmission
    eq1 = np.stack(
        [
            np.asarray(
                finio_eq1(amp, kin_d2, s, t.L1, t.L2, t.L3, t.L4)
                - finio_eq1(-amp, kin_d2, s, t.L1, t.L2, t.L3, t.L4)
            )
            for s in ("left", "right")
        ],
        axis=-1,
    )

    freqs, d2s = resolved.frequencies, resolved.delta2_values
    shape = (len(freqs), len(d2s))
    pp = np.full(shape + (2,), np.nan)
    d1a = np.full(shape, np.nan)
    lift = np.full(shape + (2,), np.nan)
    torque = np.full(shape + (3,), np.nan)
    ok = np.zeros(shape, bool)
    msg = np.full(shape, "", dtype=object)
    mult = np.full(shape, np.nan)
    # every frequency × δ2 point and the design-frequency points: one batched solve
    grid = [(i, j) for j in range(len(d2s)) for i in range(len(freqs))]
    say(f"sweep: {len(grid)} + {len(d2s)} steady states in one batch")
    cycles = solve_cycles(
        [build_correlated_system(resolved, freqs[i], d2s[j]) for i, j in grid]
        + [build_correlated_system(resolved, d.drive.frequency, d2) for d2 in d2s],
        resolved,
    )
    for (i, j), c in zip(grid, cycles, strict=False):
        ok[i, j], msg[i, j] = c.success, c.message
        mult[i, j] = np.max(np.abs(c.floquet_multipliers))
        if c.success:
            pp[i, j] = c.stroke_pp
            d1a[i, j] = 0.5 * np.ptp(c.state[:, 0])
            lift[i, j] = c.mean_lift
            torque[i, j] = c.mean_torque_B
    correlated = {delta2_key(d2): c for d2, c in zip(d2s, cycles[len(grid) :], strict=True)}
    passive = {}
    if d.rotation.passive:
        say("passive-rotation comparison")
        passive = dict(
            zip(
                (delta2_key(d2) for d2 in d2s),
                solve_cycles(
                    [build_passive_system(resolved, d.drive.frequency, d2) for d2 in d2s],
                    resolved,
                ),
                strict=True,
            )
        )
    return HybridRun(
        resolved, kin_d2, eq1, closure, freqs, d2s, pp, d1a, lift, torque, ok, msg, mult,
        correlated, passive,
    )  # fmt: skip


# ----------------------------------------------------------------------------------------
# derived quantities
# ----------------------------------------------------------------------------------------
def kinematic_stroke_at(r: HybridRun, d2: float) -> np.ndarray:
    i = int(np.argmin(np.abs(r.kin_delta2 - d2)))
    return r.kin_stroke_closure[i]


def resonance(r: HybridRun) -> float:
    """Frequency of the peak mean (L, R) stroke amplitude at δ2 closest to 0 [Hz]."""
    j = int(np.argmin(np.abs(r.delta2)))
    return peak_frequency(r.frequencies, np.mean(r.stroke_pp[:, j], axis=-1))


def amplitude_difference(r: HybridRun) -> np.ndarray:
    """Right minus left stroke amplitude over the sweep [rad], shape (f, d)."""
    return r.stroke_pp[..., 1] - r.stroke_pp[..., 0]


def difference_variation(r: HybridRun, j: int) -> float:
    """``(max − min)/|mean|`` of the amplitude difference over frequency at δ2 index j [-]."""
    a = amplitude_difference(r)[:, j]
    return float(np.ptp(a) / abs(np.mean(a)))


def yaw_torque(cycle: FlappingCycle) -> float:
    """Cycle-mean yaw torque (about x_B, from lift asymmetry) [N m]."""
    return float(cycle.mean_torque_B[YAW])


def yaw_acceleration(r: HybridRun, cycle: FlappingCycle) -> float:
    """Yaw angular acceleration ``τ_yaw / I_yaw`` [rad/s²] (body damping ignored, as in the paper)."""
    return yaw_torque(cycle) / r.resolved.design.body.yaw_inertia


# ----------------------------------------------------------------------------------------
# sweep point (wingbeat sweep)
# ----------------------------------------------------------------------------------------
def _sweep_model(resolved: ResolvedHybridActuator):
    """The correlated-rotation model at ``drive.frequency`` and the largest |δ2| listed."""
    d = resolved.design
    d2 = max(d.drive.delta2, key=lambda v: (abs(v), v))  # ties: the positive one
    return arrays_as_leaves(build_correlated_system(resolved, d.drive.frequency, d2))


def _sweep_metrics(model, ts, ys):
    """Steady-period metrics (SI; jittable)."""
    import jax

    n = ys.shape[-1] // 2
    phi = jax.vmap(model.stroke)(ys[:, :n])
    pp = jnp.max(phi, 0) - jnp.min(phi, 0)
    loads = jax.vmap(model.body_loads)(ts, ys)
    f = jnp.mean(loads["force_B"][:-1], axis=0)  # (wing, axis)
    tq = jnp.mean(jnp.sum(loads["torque_B"][:-1], axis=1), axis=0)
    return {
        "stroke_pp_left": pp[0],
        "stroke_pp_right": pp[1],
        "amplitude_difference": pp[1] - pp[0],
        "delta1_amplitude": 0.5 * (jnp.max(ys[:, 0]) - jnp.min(ys[:, 0])),
        "mean_lift_left": f[0, 2],
        "mean_lift_right": f[1, 2],
        "mean_yaw_torque": tq[YAW],
        "mean_pitch_torque": tq[1],
    }


def _sweep_solver(resolved: ResolvedHybridActuator) -> dict:
    s = resolved.design.solver
    return {
        "transient_periods": s.transient_periods,
        "n_samples": s.samples_per_period,
        "rtol": s.rtol,
        "atol": s.rtol * 1e-6,
    }


def _sweep_point():
    from wingbeat.studies.sweep import PointProtocol

    return PointProtocol(
        build=_sweep_model,
        y_guess=lambda model: jnp.zeros(2),
        metrics=_sweep_metrics,
        units={
            "stroke_pp_left": "rad",
            "stroke_pp_right": "rad",
            "amplitude_difference": "rad",
            "delta1_amplitude": "m",
            "mean_lift_left": "N",
            "mean_lift_right": "N",
            "mean_yaw_torque": "N m",
            "mean_pitch_torque": "N m",
            "max_floquet_multiplier": "1",
        },
        solver=_sweep_solver,
    )


SWEEP_POINT = _sweep_point()
"""How ``wingbeat sweep`` evaluates a hybrid-actuator design: the correlated-rotation
model at ``drive.frequency`` and the listed δ2 of largest magnitude (sweep ``drive.delta2``
to vary it)."""
