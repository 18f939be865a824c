"""Run every trial of a drag-parity design and turn the results into reports.

:func:`run` computes the periodic steady state of each trial with the differential
free (PARITy) and locked (baseline) and returns a frozen :class:`DragParityRun`;
:func:`summary` makes the JSON-able summary (display units: deg, mN, mN·mm),
:func:`figures` the figures and :func:`datasets` the netCDF datasets. No physics here.
"""

from __future__ import annotations

from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import jax.numpy as jnp  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from wingbeat.analysis.flapping_cycle import PITCH, ROLL, YAW, FlappingCycle, flapping_cycle  # noqa: E402
from wingbeat.analysis.periodic import arrays_as_leaves, periodic_steady_state  # noqa: E402
from wingbeat.design.drag_parity import ResolvedDragParity, build_flapping_system  # noqa: E402

MODES = ("parity", "baseline")
MN_MM = 1e6  # N m -> mN mm

__all__ = ["DragParityRun", "datasets", "figures", "run", "summary", "yaw_reduction_pct"]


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


# ----------------------------------------------------------------------------------------
# summary
# ----------------------------------------------------------------------------------------
def _f(x, nd=4):
    return float(np.round(float(x), nd))


def cycle_summary(c: FlappingCycle) -> dict:
    """Display-unit metrics of one cycle (the CLI contract's per-mode block)."""
    pp, amp, lag = (
        np.degrees(c.stroke_pp),
        np.degrees(c.rotation_amplitude),
        np.degrees(c.rotation_lag),
    )
    lift = c.mean_lift * 1e3
    return {
        "converged": bool(c.success),
        "stable": c.stable,
        "max_floquet_multiplier": _f(np.max(np.abs(c.floquet_multipliers)), 5),
        "stroke_pp_deg_left": _f(pp[0], 2),
        "stroke_pp_deg_right": _f(pp[1], 2),
        "rotation_amplitude_deg_left": _f(amp[0], 2),
        "rotation_amplitude_deg_right": _f(amp[1], 2),
        "rotation_phase_lag_deg": _f(np.mean(lag), 2),
        "rotation_phase_lag_deg_left": _f(lag[0], 2),
        "rotation_phase_lag_deg_right": _f(lag[1], 2),
        "mean_lift_mN_left": _f(lift[0], 4),
        "mean_lift_mN_right": _f(lift[1], 4),
        "mean_roll_torque_mN_mm": _f(c.mean_torque_B[ROLL] * MN_MM, 5),
        "rms_roll_torque_mN_mm": _f(c.rms_torque_B[ROLL] * MN_MM, 5),
        "mean_yaw_torque_mN_mm": _f(c.mean_torque_B[YAW] * MN_MM, 5),
        "rms_yaw_torque_mN_mm": _f(c.rms_torque_B[YAW] * MN_MM, 5),
        "mean_pitch_torque_mN_mm": _f(c.mean_torque_B[PITCH] * MN_MM, 5),
        "max_abs_multiplier_uN_m": _f(np.max(np.abs(c.multiplier)) * 1e6, 4)
        if c.multiplier.size
        else None,
    }


def yaw_reduction_pct(parity: FlappingCycle, baseline: FlappingCycle) -> float:
    """``1 − |PARITy mean yaw| / |baseline mean yaw|`` [%]."""
    b = abs(baseline.mean_torque_B[YAW])
    return float(100.0 * (1.0 - abs(parity.mean_torque_B[YAW]) / b)) if b > 0 else float("nan")


def summary(r: DragParityRun) -> dict:
    """JSON-able summary (display units)."""
    d = r.resolved.design
    trials = {}
    for name, modes in r.cycles.items():
        block = {m: cycle_summary(c) for m, c in modes.items()}
        block["label"] = d.trials[name].label or name
        block["yaw_reduction_pct"] = _f(yaw_reduction_pct(modes["parity"], modes["baseline"]), 2)
        trials[name] = block
    conv = all(c.success for modes in r.cycles.values() for c in modes.values())
    return {
        "case": d.meta.name,
        "kind": d.meta.kind,
        "design": r.resolved.source,
        "converged": conv,
        "drive_frequency_hz": d.drive.frequency,
        "actuator_force_amplitude_mN": _f(
            r.resolved.actuator.force_per_volt * d.drive.voltage_amplitude * 1e3, 3
        ),
        "transmission_ratio_rad_per_m": _f(r.resolved.transmission.transmission_ratio, 1),
        "flexure_stiffness_uN_m_per_rad": _f(r.resolved.flexure_stiffness * 1e6, 4),
        "hinge_stiffness_uN_m_per_rad": _f(d.hinge.stiffness * 1e6, 4),
        "trials": trials,
    }


def datasets(r: DragParityRun) -> dict[str, xr.Dataset]:
    """One dataset per trial and mode, keyed ``<trial>_<mode>``."""
    from wingbeat import __version__

    out = {}
    for trial, modes in r.cycles.items():
        for mode, c in modes.items():
            ds = c.to_xarray()
            ds.attrs.update(
                design=r.resolved.source, trial=trial, mode=mode, wingbeat_version=__version__
            )
            out[f"{trial}_{mode}"] = ds
    return out


# ----------------------------------------------------------------------------------------
# figures
# ----------------------------------------------------------------------------------------
def figures(r: DragParityRun) -> dict[str, plt.Figure]:
    """Figures like the paper's Fig. 5 (roll torque), Fig. 6 (wing motion), Fig. 9 (trials)."""
    figs = {"roll_torque": _fig_roll(r), "trial_summary": _fig_trials(r)}
    first = next(iter(r.cycles))
    figs["wing_motion"] = _fig_motion(
        r.cycles[first]["parity"], r.resolved.design.trials[first].label
    )
    return figs


def _phase(c: FlappingCycle):
    return c.time / c.period


def _fig_roll(r: DragParityRun):
    n = len(r.cycles)
    fig, axes = plt.subplots(n, 1, figsize=(7, 2.4 * n), sharex=True, layout="constrained")
    axes = np.atleast_1d(axes)
    for ax, (trial, modes) in zip(axes, r.cycles.items(), strict=True):
        for mode, style in (("baseline", "--"), ("parity", "-")):
            c = modes[mode]
            ax.plot(_phase(c), c.total_torque_B[:, ROLL] * MN_MM, style, label=mode)
        ax.axhline(0, color="0.6", lw=0.8)
        ax.set_ylabel("roll torque [mN·mm]")
        ax.set_title(r.resolved.design.trials[trial].label or trial, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("time [wingbeat periods]")
    fig.suptitle("Roll torque on the airframe (both wings, inertial + aerodynamic)")
    return fig


def _fig_motion(c: FlappingCycle, label: str):
    fig, ax = plt.subplots(2, 1, figsize=(7, 5), sharex=True, layout="constrained")
    t = _phase(c)
    for i, side in enumerate(("left", "right")):
        ax[0].plot(t, np.degrees(c.stroke[:, i]), label=f"stroke φ {side}")
        ax[1].plot(t, np.degrees(c.rotation[:, i]), label=f"rotation ψ {side}")
    ax[0].set_ylabel("stroke angle [deg]")
    ax[1].set_ylabel("rotation angle [deg]")
    ax[1].set_xlabel("time [wingbeat periods]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"Wing motion at steady state, PARITy, {label}")
    return fig


def _fig_trials(r: DragParityRun):
    trials = list(r.cycles)
    labels = [r.resolved.design.trials[t].label or t for t in trials]
    x = np.arange(len(trials))
    fig, ax = plt.subplots(1, 3, figsize=(12, 3.6), layout="constrained")
    w = 0.38
    for k, (mode, off) in enumerate((("baseline", -w / 2), ("parity", w / 2))):
        yaw = [r.cycles[t][mode].mean_torque_B[YAW] * MN_MM for t in trials]
        roll = [r.cycles[t][mode].mean_torque_B[ROLL] * MN_MM for t in trials]
        ax[0].bar(x + off, yaw, w, label=mode, color=f"C{k}")
        ax[1].bar(x + off, roll, w, label=mode, color=f"C{k}")
    for i, side in enumerate(("left", "right")):
        pp = [np.degrees(r.cycles[t]["parity"].stroke_pp[i]) for t in trials]
        ax[2].plot(x, pp, "o-", label=f"PARITy {side}")
    base = [np.degrees(r.cycles[t]["baseline"].stroke_pp[0]) for t in trials]
    ax[2].plot(x, base, "k--", label="baseline (both)")
    ax[0].set_ylabel("mean yaw torque [mN·mm]")
    ax[1].set_ylabel("mean roll torque [mN·mm]")
    ax[2].set_ylabel("stroke peak to peak [deg]")
    for a in ax:
        a.set_xticks(x, labels)
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle("Trials: PARITy vs conventional transmission")
    return fig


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

    from wingbeat.analysis.flapping_cycle import cycle_metrics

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
    from wingbeat.analysis.sweep import PointProtocol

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
