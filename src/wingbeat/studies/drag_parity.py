"""The studies of a drag-parity design: every trial's periodic steady state with the
differential free (PARITy) and locked (baseline), cycle-level comparisons, and the sweep
point of ``wingbeat sweep``.

:func:`run` calls the solvers and returns a frozen :class:`DragParityRun`;
:mod:`wingbeat.reports.drag_parity` turns it into tables, figures and files.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp

from wingbeat.analysis.periodic import arrays_as_leaves, periodic_steady_state
from wingbeat.design.drag_parity import ResolvedDragParity, build_flapping_system
from wingbeat.studies.flapping_cycle import ROLL, YAW, FlappingCycle, flapping_cycle

MODES = ("parity", "baseline")

__all__ = ["MODES", "SWEEP_POINT", "DragParityRun", "run", "yaw_reduction_pct"]


@dataclass(frozen=True)
class DragParityRun:
    """All results of one drag-parity run: ``cycles[trial][mode]`` (mode: parity/baseline)."""

    resolved: ResolvedDragParity
    cycles: dict[str, dict[str, FlappingCycle]]


def run(resolved: ResolvedDragParity, progress=None) -> DragParityRun:
    """Periodic steady state of every trial, PARITy and baseline.

    Parameters
    ----------
    resolved : ResolvedDragParity
    progress : callable(str) or None
        Called before each solve (for a CLI status line).
    """
    say = progress or (lambda _msg: None)
    d = resolved.design
    cycles: dict[str, dict[str, FlappingCycle]] = {}
    for trial in d.trials:
        cycles[trial] = {}
        for mode in MODES:
            say(f"{trial} {mode}")
            model = arrays_as_leaves(build_flapping_system(resolved, trial, mode))
            n = len(model.kinematics.coordinate_names)
            sol = periodic_steady_state(
                model,
                jnp.zeros(2 * n),
                transient_periods=d.solver.transient_periods,
                n_samples=d.solver.samples_per_period,
                rtol=d.solver.rtol,
                atol=d.solver.rtol * 1e-3,
            )
            cycles[trial][mode] = flapping_cycle(model, sol)
    return DragParityRun(resolved, cycles)


def yaw_reduction_pct(parity: FlappingCycle, baseline: FlappingCycle) -> float:
    """``1 − |PARITy mean yaw| / |baseline mean yaw|`` [%]."""
    b = abs(baseline.mean_torque_B[YAW])
    return float(100.0 * (1.0 - abs(parity.mean_torque_B[YAW]) / b)) if b > 0 else float("nan")


# ----------------------------------------------------------------------------------------
# sweep point (wingbeat sweep)
# ----------------------------------------------------------------------------------------
def _sweep_model(resolved: ResolvedDragParity):
    """The first trial with the differential free (PARITy)."""
    trial = next(iter(resolved.design.trials))
    return arrays_as_leaves(build_flapping_system(resolved, trial, "parity"))


def _sweep_metrics(model, ts, ys):
    """Steady-period metrics (SI; jittable)."""
    import jax

    from wingbeat.studies.flapping_cycle import cycle_metrics

    m = cycle_metrics(model, ts, ys, ts[-1])
    loads = jax.vmap(model.body_loads)(ts, ys)
    f = jnp.mean(loads["force_B"][:-1], axis=0)
    tq = jnp.sum(loads["torque_B"][:-1], axis=1)
    mean, rms = jnp.mean(tq, axis=0), jnp.sqrt(jnp.mean(tq**2, axis=0))
    out = {}
    for i, side in enumerate(("left", "right")):
        out[f"stroke_pp_{side}"] = m["stroke_pp"][i]
        out[f"rotation_amplitude_{side}"] = m["rotation_amplitude"][i]
        out[f"rotation_lag_{side}"] = m["rotation_lag"][i]
        out[f"mean_lift_{side}"] = f[i, 2]
    out.update(
        mean_roll_torque=mean[ROLL], rms_roll_torque=rms[ROLL],
        mean_yaw_torque=mean[YAW], rms_yaw_torque=rms[YAW],
    )  # fmt: skip
    return out


def _sweep_point():
    from wingbeat.studies.sweep import PointProtocol

    units = {}
    for side in ("left", "right"):
        units |= {f"stroke_pp_{side}": "rad", f"rotation_amplitude_{side}": "rad",
                  f"rotation_lag_{side}": "rad", f"mean_lift_{side}": "N"}  # fmt: skip
    units |= {k: "N m" for k in ("mean_roll_torque", "rms_roll_torque", "mean_yaw_torque",
                                 "rms_yaw_torque")}  # fmt: skip
    units["max_floquet_multiplier"] = "1"

    def y_guess(model):
        return jnp.zeros(2 * len(model.kinematics.coordinate_names))

    def solver(resolved):
        s = resolved.design.solver
        return {"transient_periods": s.transient_periods, "n_samples": s.samples_per_period,
                "rtol": s.rtol, "atol": s.rtol * 1e-3}  # fmt: skip

    return PointProtocol(build=_sweep_model, y_guess=y_guess, metrics=_sweep_metrics,
                         units=units, solver=solver)  # fmt: skip


SWEEP_POINT = _sweep_point()
"""How ``wingbeat sweep`` evaluates a drag-parity design: the first trial, PARITy."""
