"""The control studies of a hybrid-four-bar design (Finio et al.): the four-bar kinematics
(``[studies.four_bar_kinematics]``: eq. (1) against the loop-closure solver), the
frequency × δ2 control sweep (``[studies.control_sweep]``) with the design-frequency
cycles, the same cycles with other rotation and aerodynamic models
(``[studies.passive_comparison]``), and the derived resonance and yaw quantities.

:func:`run_control_sweep` calls the solvers and returns a frozen :class:`ControlSweepRun`;
:mod:`wingbeat.reports.control_sweep` turns it into tables, figures and files.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from wingbeat.analysis.periodic import arrays_as_leaves
from wingbeat.design.vehicle import (
    ResolvedVehicle,
    VehicleDesign,
    build_system,
    passive_comparison_design,
)
from wingbeat.mechanisms.hybrid_transmission import HybridTransmission, finio_eq1
from wingbeat.studies.flapping_cycle import YAW, FlappingCycle, flapping_cycle
from wingbeat.studies.steady import steady_states

__all__ = [
    "ControlSweepRun",
    "amplitude_difference",
    "delta2_key",
    "difference_variation",
    "kinematic_stroke_at",
    "peak_frequency",
    "resonance",
    "run_control_sweep",
    "solve_cycles",
    "system_at",
    "yaw_acceleration",
    "yaw_torque",
]


@dataclass(frozen=True)
class ControlSweepRun:
    """All results of the control studies of one design (SI).

    Attributes
    ----------
    resolved : ResolvedVehicle
        The design the results were computed for.
    kin_delta1_amplitude : δ1 amplitude of the kinematic study [m] (NaN without it)
    kin_delta2 : (k,) control positions of the kinematic study [m] (empty without it)
    kin_stroke_eq1, kin_stroke_closure : (k, 2) peak-to-peak stroke (left, right) at
        δ1 = ±A from eq. (1) and from the loop-closure solver [rad]
    frequencies : (f,) [Hz]; delta2 : (d,) [m]
    stroke_pp : (f, d, 2) [rad]; delta1_amplitude : (f, d) [m]
    mean_lift : (f, d, 2) [N]; mean_torque_B : (f, d, 3) [N m]
    success : (f, d) bool; message : (f, d) str; max_multiplier : (f, d)
    cycles, compared : dict δ2 key -> FlappingCycle at the design's drive frequency, with
        the design's own models and with ``[studies.passive_comparison]``'s (``compared``
        empty without that study)
    """

    resolved: ResolvedVehicle
    kin_delta1_amplitude: float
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
    cycles: dict
    compared: dict


def delta2_key(delta2: float) -> str:
    """Summary key of a control position [m]: ``delta2_0um``, ``delta2_plus75um``, ..."""
    um = float(np.round(delta2 * 1e6, 6))
    if um == 0:
        return "delta2_0um"
    return f"delta2_{'plus' if um > 0 else 'minus'}{abs(um):g}um"


def system_at(design: VehicleDesign, frequency: float, delta2: float):
    """The design's system at drive ``frequency`` [Hz] and control position ``delta2`` [m]."""
    drive = design.drive.model_copy(update={"frequency": float(frequency)})
    tr = design.transmission.model_copy(update={"delta2": float(delta2)})
    return build_system(design.model_copy(update={"drive": drive, "transmission": tr}))


def solve_cycles(models, solver, progress=None) -> list[FlappingCycle]:
    """Periodic steady states of models of one structure, each from rest, with a design's
    ``[solver]`` settings (:func:`wingbeat.studies.steady.steady_states`: on the CasADi
    engine where the structure is ported). ``progress`` (callable(str)) hears how far the
    solves are."""
    models = [arrays_as_leaves(m) for m in models]
    sols = steady_states(
        models, models[0].initial_state(), transient_periods=solver.transient_periods,
        n_samples=solver.samples_per_period, rtol=solver.rtol,
        atol=solver.absolute_tolerance, progress=progress,
    )  # fmt: skip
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


def _kinematics(d: VehicleDesign, extra_delta2):
    k, t = d.studies.four_bar_kinematics, d.transmission
    if k is None:
        empty = np.zeros((0, 2))
        return float("nan"), np.zeros(0), empty, empty
    tr = HybridTransmission(t.L1, t.L2, t.L3, t.L4)
    kin_d2 = np.union1d(np.linspace(k.delta2_min, k.delta2_max, k.points), extra_delta2)
    amp = k.delta1_amplitude
    closure = np.asarray(tr.stroke_totals(amp, jnp.asarray(kin_d2)))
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
    return float(amp), kin_d2, eq1, closure


def run_control_sweep(resolved: ResolvedVehicle, progress=None) -> ControlSweepRun:
    """Kinematic study, frequency × δ2 sweep, design-frequency cycles and comparison.

    Parameters
    ----------
    resolved : ResolvedVehicle
        A design with ``[studies.control_sweep]``.
    progress : callable(str) or None
        Called with a short status message (for a CLI status line).
    """
    say = progress or (lambda _msg: None)
    d = resolved.design
    cs = d.studies.control_sweep
    freqs = np.linspace(cs.frequency_min, cs.frequency_max, cs.frequency_points)
    d2s = np.array(sorted(cs.delta2))
    say("kinematic study")
    kin = _kinematics(d, d2s)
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
    say(f"sweep: {len(grid)} + {len(d2s)} steady states")
    f0 = d.drive.frequency
    cycles = solve_cycles(
        [system_at(d, freqs[i], d2s[j]) for i, j in grid] + [system_at(d, f0, v) for v in d2s],
        d.solver,
        say,
    )
    for (i, j), c in zip(grid, cycles, strict=False):
        ok[i, j], msg[i, j] = c.success, c.message
        mult[i, j] = np.max(np.abs(c.floquet_multipliers))
        if c.success:
            pp[i, j] = c.stroke_pp
            d1a[i, j] = 0.5 * np.ptp(c.state[:, 0])
            lift[i, j] = c.mean_lift
            torque[i, j] = c.mean_torque_B
    own = {delta2_key(v): c for v, c in zip(d2s, cycles[len(grid) :], strict=True)}
    compared = {}
    if d.studies.passive_comparison is not None:
        say("passive-rotation comparison")
        other = passive_comparison_design(d)
        found = solve_cycles([system_at(other, f0, v) for v in d2s], d.solver, say)
        compared = {delta2_key(v): c for v, c in zip(d2s, found, strict=True)}
    return ControlSweepRun(
        resolved, *kin, freqs, d2s, pp, d1a, lift, torque, ok, msg, mult, own, compared,
    )  # fmt: skip


# ----------------------------------------------------------------------------------------
# derived quantities
# ----------------------------------------------------------------------------------------
def kinematic_stroke_at(r: ControlSweepRun, d2: float) -> np.ndarray:
    i = int(np.argmin(np.abs(r.kin_delta2 - d2)))
    return r.kin_stroke_closure[i]


def resonance(r: ControlSweepRun) -> float:
    """Frequency of the peak mean (L, R) stroke amplitude at δ2 closest to 0 [Hz]."""
    j = int(np.argmin(np.abs(r.delta2)))
    return peak_frequency(r.frequencies, np.mean(r.stroke_pp[:, j], axis=-1))


def amplitude_difference(r: ControlSweepRun) -> np.ndarray:
    """Right minus left stroke amplitude over the sweep [rad], shape (f, d)."""
    return r.stroke_pp[..., 1] - r.stroke_pp[..., 0]


def difference_variation(r: ControlSweepRun, j: int) -> float:
    """``(max − min)/|mean|`` of the amplitude difference over frequency at δ2 index j [-]."""
    a = amplitude_difference(r)[:, j]
    return float(np.ptp(a) / abs(np.mean(a)))


def yaw_torque(cycle: FlappingCycle) -> float:
    """Cycle-mean yaw torque (about x_B, from lift asymmetry) [N m]."""
    return float(cycle.mean_torque_B[YAW])


def yaw_acceleration(r: ControlSweepRun, cycle: FlappingCycle) -> float:
    """Yaw angular acceleration ``τ_yaw / I_yaw`` [rad/s²] (body damping ignored, as in the
    paper); NaN without ``body.yaw_inertia``."""
    inertia = r.resolved.design.body.yaw_inertia
    return yaw_torque(cycle) / inertia if inertia is not None else float("nan")
