"""Run a hybrid-actuator design and turn the results into reports.

:func:`run` does the kinematic study (eq. (1) and the loop-closure solver over δ2 at
δ1 = ±A), the frequency × δ2 sweep of the correlated-rotation model, the design-
frequency cycles of both wing models, and returns a frozen :class:`HybridRun`;
:func:`summary` makes the JSON-able summary (display units: deg, mN·mm, deg/s²),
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

from wingbeat.analysis.flapping_cycle import YAW, FlappingCycle, flapping_cycle  # noqa: E402
from wingbeat.analysis.periodic import (  # noqa: E402
    arrays_as_leaves,
    periodic_steady_state,
    periodic_steady_state_batch,
)
from wingbeat.design.hybrid_actuator import (  # noqa: E402
    ResolvedHybridActuator,
    build_correlated_system,
    build_passive_system,
)
from wingbeat.mechanisms.hybrid_transmission import finio_eq1  # noqa: E402

MN_MM = 1e6  # N m -> mN mm

__all__ = [
    "HybridRun",
    "datasets",
    "delta2_key",
    "figures",
    "peak_frequency",
    "run",
    "solve_cycle",
    "solve_cycles",
    "summary",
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
def _kin_at(r: HybridRun, d2: float) -> np.ndarray:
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
# summary
# ----------------------------------------------------------------------------------------
def _f(x, nd=4):
    return float(np.round(float(x), nd))


def _ends(r: HybridRun):
    return [float(np.min(r.delta2)), float(np.max(r.delta2))]


def summary(r: HybridRun) -> dict:
    """JSON-able summary (display units in the key names)."""
    d = r.resolved.design
    fkey = f"{d.drive.frequency:g}hz"
    kin = {}
    for d2 in sorted({0.0, *_ends(r)}):
        v = np.degrees(_kin_at(r, d2))
        kin[delta2_key(d2)] = {"left": _f(v[0]), "right": _f(v[1])}
    ends = _ends(r)
    diff = {delta2_key(v): _f(np.degrees(np.diff(r.correlated[delta2_key(v)].stroke_pp)[0]))
            for v in ends}  # fmt: skip
    torque = {delta2_key(v): _f(yaw_torque(r.correlated[delta2_key(v)]) * MN_MM) for v in ends}
    accel = {
        delta2_key(v): _f(np.degrees(yaw_acceleration(r, r.correlated[delta2_key(v)])), 1)
        for v in ends
    }
    variation = {delta2_key(v): _f(difference_variation(r, int(np.argmin(np.abs(r.delta2 - v)))))
                 for v in ends}  # fmt: skip
    out = {
        "case": d.meta.name,
        "kinematic_stroke_total_deg": kin,
        "eq1_vs_loop_closure_max_rad": float(
            np.max(np.abs(r.kin_stroke_eq1 - r.kin_stroke_closure))
        ),
        "resonance_hz": _f(resonance(r), 3),
        f"amplitude_difference_deg_{fkey}": diff,
        f"yaw_torque_mN_mm_{fkey}": torque,
        f"yaw_accel_deg_s2_{fkey}": accel,
        "amplitude_difference_variation_over_band": variation,
        f"stroke_total_deg_{fkey}": {
            k: {"left": _f(np.degrees(c.stroke_pp[0])), "right": _f(np.degrees(c.stroke_pp[1]))}
            for k, c in r.correlated.items()
        },
        "sweep_points": int(r.success.size),
        "sweep_failures": int((~r.success).sum()),
        "stable": bool(all(c.stable for c in r.correlated.values())),
        "converged": bool(r.success.all() and all(c.success for c in r.correlated.values())),
    }
    if r.passive:
        out[f"passive_rotation_{fkey}"] = {
            k: {
                "stroke_total_deg": [_f(v) for v in np.degrees(c.stroke_pp)],
                "rotation_amplitude_deg": [_f(v) for v in np.degrees(c.rotation_amplitude)],
                "yaw_torque_mN_mm": _f(yaw_torque(c) * MN_MM),
                "stable": c.stable,
            }
            for k, c in r.passive.items()
        }
        out["converged"] = out["converged"] and all(c.success for c in r.passive.values())
    return out


# ----------------------------------------------------------------------------------------
# datasets
# ----------------------------------------------------------------------------------------
def datasets(r: HybridRun) -> dict[str, xr.Dataset]:
    """netCDF datasets: ``kinematics``, ``sweep`` and one per design-point cycle."""
    wing = ["left", "right"]
    kin = xr.Dataset(
        {
            "stroke_total_eq1": (("delta2", "wing"), r.kin_stroke_eq1, {"units": "rad"}),
            "stroke_total_closure": (("delta2", "wing"), r.kin_stroke_closure, {"units": "rad"}),
        },
        coords={"delta2": ("delta2", r.kin_delta2, {"units": "m"}), "wing": wing},
        attrs={"delta1_amplitude_m": r.resolved.design.kinematics.delta1_amplitude},
    )
    sweep = xr.Dataset(
        {
            "stroke_pp": (("frequency", "delta2", "wing"), r.stroke_pp, {"units": "rad"}),
            "amplitude_difference": (
                ("frequency", "delta2"), amplitude_difference(r),
                {"units": "rad", "long_name": "right minus left stroke amplitude"},
            ),
            "delta1_amplitude": (("frequency", "delta2"), r.delta1_amplitude, {"units": "m"}),
            "mean_lift": (("frequency", "delta2", "wing"), r.mean_lift, {"units": "N"}),
            "mean_torque_B": (("frequency", "delta2", "axis"), r.mean_torque_B, {"units": "N m"}),
            "success": (("frequency", "delta2"), r.success.astype(np.int8)),
            "message": (("frequency", "delta2"), r.message.astype(str)),
            "max_floquet_multiplier": (("frequency", "delta2"), r.max_multiplier, {"units": "1"}),
        },
        coords={
            "frequency": ("frequency", r.frequencies, {"units": "Hz"}),
            "delta2": ("delta2", r.delta2, {"units": "m"}),
            "wing": wing,
            "axis": ["x", "y", "z"],
        },
        attrs={"model": "correlated rotation (1 DOF)", "frame": "B: x fore, y left, z up; yaw = x"},
    )  # fmt: skip
    out = {"kinematics": kin, "sweep": sweep}
    for k, c in r.correlated.items():
        out[f"cycle_correlated_{k}"] = c.to_xarray()
    for k, c in r.passive.items():
        out[f"cycle_passive_{k}"] = c.to_xarray()
    return out


# ----------------------------------------------------------------------------------------
# figures
# ----------------------------------------------------------------------------------------
def figures(r: HybridRun) -> dict[str, plt.Figure]:
    """Figures like the paper's Figs. 5 and 7-10, plus the passive-rotation comparison."""
    figs = {
        "fig5_kinematic_stroke": _fig_kinematic(r),
        "fig7_trajectories": _fig_trajectories(r),
        "fig8_stroke_amplitude": _fig_amplitude(r),
        "fig9_amplitude_difference": _fig_difference(r),
        "fig10_yaw": _fig_yaw(r),
    }
    if r.passive:
        figs["passive_rotation_comparison"] = _fig_passive(r)
    return figs


def _label(key: str) -> str:
    """``delta2_plus75um`` -> ``δ2 = +75 µm``."""
    v = key.removeprefix("delta2_").replace("plus", "+").replace("minus", "−")
    return f"δ2 = {v.removesuffix('um')} µm"


def _fig_kinematic(r: HybridRun):
    fig, ax = plt.subplots(figsize=(5, 3.6), layout="constrained")
    um = r.kin_delta2 * 1e6
    for i, (name, color) in enumerate((("left", "C0"), ("right", "C3"))):
        ax.plot(um, np.degrees(r.kin_stroke_eq1[:, i]), color=color, label=f"{name}, eq. (1)")
        ax.plot(um[::3], np.degrees(r.kin_stroke_closure[::3, i]), "o", color=color, mfc="none",
                label=f"{name}, loop closure")  # fmt: skip
    a = r.resolved.design.kinematics.delta1_amplitude * 1e6
    ax.set(xlabel="control actuator δ2 [µm]", ylabel="stroke amplitude φ_tot [deg]",
           title=f"Kinematic model, δ1 = ±{a:g} µm")  # fmt: skip
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def _fig_trajectories(r: HybridRun):
    keys = [
        delta2_key(v) for v in (min(r.delta2), 0.0, max(r.delta2)) if delta2_key(v) in r.correlated
    ]
    fig, axes = plt.subplots(len(keys), 1, figsize=(5.5, 1.9 * len(keys) + 0.6), sharex=True,
                             layout="constrained", squeeze=False)  # fmt: skip
    for ax, k in zip(axes[:, 0], keys, strict=True):
        c = r.correlated[k]
        t = np.concatenate([c.time, c.time[1:] + c.period]) * 1e3
        for i, (name, color) in enumerate((("left", "C0"), ("right", "C3"))):
            y = np.degrees(np.concatenate([c.stroke[:, i], c.stroke[1:, i]]))
            ax.plot(t, y, color=color, label=f"φ_{name[0].upper()}")
        ax.set(ylabel="φ [deg]", title=_label(k))
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=2)
    axes[-1, 0].set_xlabel("time [ms]")
    return fig


def _fig_amplitude(r: HybridRun):
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True, layout="constrained")
    cmap = plt.get_cmap("coolwarm")
    n = len(r.delta2)
    for i, name in enumerate(("left", "right")):
        ax = axes[i]
        for j, d2 in enumerate(r.delta2):
            ax.plot(r.frequencies, np.degrees(r.stroke_pp[:, j, i]), color=cmap(j / max(n - 1, 1)),
                    label=f"{d2 * 1e6:+.0f} µm")  # fmt: skip
        ax.set(xlabel="drive frequency [Hz]", title=f"{name} wing")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("stroke amplitude φ_tot [deg]")
    axes[1].legend(title="δ2", fontsize=7, ncol=2)
    return fig


def _fig_difference(r: HybridRun):
    fig, ax = plt.subplots(figsize=(5, 3.6), layout="constrained")
    cmap = plt.get_cmap("coolwarm")
    n = len(r.delta2)
    diff = np.degrees(amplitude_difference(r))
    for j, d2 in enumerate(r.delta2):
        ax.plot(
            r.frequencies, diff[:, j], color=cmap(j / max(n - 1, 1)), label=f"{d2 * 1e6:+.0f} µm"
        )
    ax.set(xlabel="drive frequency [Hz]", ylabel="φ_tot,R − φ_tot,L [deg]",
           title="Stroke amplitude difference")  # fmt: skip
    ax.legend(title="δ2", fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    return fig


def _fig_yaw(r: HybridRun):
    fig, ax = plt.subplots(figsize=(5, 3.6), layout="constrained")
    um = r.delta2 * 1e6
    tq = np.array([yaw_torque(r.correlated[delta2_key(v)]) for v in r.delta2]) * MN_MM
    ax.plot(um, tq, "o-", color="C0", label="correlated rotation (paper's model)")
    if r.passive:
        tp = np.array([yaw_torque(r.passive[delta2_key(v)]) for v in r.delta2]) * MN_MM
        ax.plot(um, tp, "s--", color="C2", label="passive rotation (comparison)")
    ax.set(xlabel="control actuator δ2 [µm]", ylabel="mean yaw torque [mN·mm]",
           title=f"Yaw torque at {r.resolved.design.drive.frequency:g} Hz")  # fmt: skip
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    sec = ax.secondary_yaxis(
        "right",
        functions=(
            lambda t: np.degrees(t / MN_MM / r.resolved.design.body.yaw_inertia),
            lambda a: np.radians(a) * r.resolved.design.body.yaw_inertia * MN_MM,
        ),
    )
    sec.set_ylabel("yaw acceleration [deg/s²]")
    return fig


def _fig_passive(r: HybridRun):
    k = delta2_key(max(r.delta2))
    fig, axes = plt.subplots(2, 1, figsize=(5.5, 4.6), sharex=True, layout="constrained")
    for c, style, label in ((r.correlated[k], "-", "correlated"), (r.passive[k], "--", "passive")):
        t = c.time * 1e3
        for i, color in enumerate(("C0", "C3")):
            axes[0].plot(t, np.degrees(c.stroke[:, i]), style, color=color,
                         label=f"{label}, {'LR'[i]}")  # fmt: skip
            axes[1].plot(t, np.degrees(c.rotation[:, i]), style, color=color)
    axes[0].set(ylabel="stroke φ [deg]", title=f"Rotation models at {_label(k)}")
    axes[1].set(ylabel="rotation ψ [deg]", xlabel="time [ms]")
    axes[0].legend(fontsize=7, ncol=2)
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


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
    from wingbeat.analysis.sweep import PointProtocol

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
