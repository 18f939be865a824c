"""The study of a composable vehicle design: its periodic steady state, the cycle's wing
motion, airframe loads, actuator outputs and power balance.

Forced or autonomous follows from the system (:attr:`FlappingSystem.autonomous`, i.e.
the drive): a forced vehicle is solved by
:func:`~wingbeat.analysis.periodic.periodic_steady_state` at the drive's period, an
autonomous one (a DC supply) by :func:`~wingbeat.analysis.periodic.periodic_orbit` with
the period unknown and the crank angle advancing 2π per cycle. :func:`run` returns a
frozen :class:`VehicleRun`; :mod:`wingbeat.reports.vehicle` turns it into files.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from wingbeat.analysis.periodic import arrays_as_leaves
from wingbeat.design.vehicle import ResolvedVehicle
from wingbeat.studies.flapping_cycle import flapping_cycle
from wingbeat.studies.steady import solve
from wingbeat.studies.vehicle_run import VehicleRun, cycle_outputs

__all__ = ["VehicleRun", "cycle_outputs", "run", "solve", "sweep_point"]


def run(resolved: ResolvedVehicle, progress=None):
    """Steady state, cycle metrics, outputs and power balance of a vehicle design
    (a :class:`VehicleRun`); for a crank drive whose only coordinate is the crank
    angle, :func:`wingbeat.studies.crank_drive.run_crank_drive`'s
    :class:`~wingbeat.studies.crank_drive.CrankDriveRun`; for a design with
    ``[studies.differential_lock]``,
    :func:`wingbeat.studies.differential_lock.run_differential_lock`'s
    :class:`~wingbeat.studies.differential_lock.DifferentialLockRun`; for a design with
    ``[studies.control_sweep]``, :func:`wingbeat.studies.control_sweep.run_control_sweep`'s
    :class:`~wingbeat.studies.control_sweep.ControlSweepRun`; for a prescribed stroke (a
    ``prescribed-stroke`` drive on a TEC linkage),
    :func:`wingbeat.studies.tec_vehicle.run_tec_vehicle`'s
    :class:`~wingbeat.studies.tec_vehicle.TECRun`; for a design with MFI studies
    (``[studies.two_stage]``, ``[studies.thorax_modes]`` …),
    :func:`wingbeat.studies.mfi_thorax.run_mfi_thorax`'s
    :class:`~wingbeat.studies.mfi_thorax.MFIThoraxRun`.

    Parameters
    ----------
    resolved : ResolvedVehicle
    progress : callable(str) or None
        Called with a short status message before each step.
    """
    from wingbeat.studies.crank_drive import is_crank_drive, run_crank_drive

    if is_crank_drive(resolved.system):  # the crank-angle solver and the crank studies
        return run_crank_drive(resolved, progress)
    if getattr(resolved.design.drive, "prescribes_stroke", False):
        from wingbeat.studies.tec_vehicle import run_tec_vehicle

        return run_tec_vehicle(resolved, progress)
    from wingbeat.studies.mfi_thorax import is_mfi_thorax

    if is_mfi_thorax(resolved):
        from wingbeat.studies.mfi_thorax import run_mfi_thorax

        return run_mfi_thorax(resolved, progress)
    if resolved.design.studies.differential_lock is not None:
        from wingbeat.studies.differential_lock import run_differential_lock

        return run_differential_lock(resolved, progress)
    if resolved.design.studies.control_sweep is not None:
        from wingbeat.studies.control_sweep import run_control_sweep

        return run_control_sweep(resolved, progress)
    say = progress or (lambda _msg: None)
    system = arrays_as_leaves(resolved.system)
    say("autonomous periodic orbit" if system.autonomous else "periodic steady state")
    sol = solve(system, resolved.design.solver)
    if not sol.success:
        return VehicleRun(resolved, sol, None, {}, {})
    say("cycle metrics")
    cycle = flapping_cycle(system, sol)
    outputs, power = cycle_outputs(system, sol)
    return VehicleRun(resolved, sol, cycle, outputs, power)


# ----------------------------------------------------------------------------------------
# sweep point (wingbeat sweep)
# ----------------------------------------------------------------------------------------
def _sweep_model(resolved: ResolvedVehicle):
    from wingbeat.errors import DesignError

    if getattr(resolved.design.drive, "prescribes_stroke", False):
        raise DesignError(
            "drive.type", resolved.design.drive.type,
            "sweeps of prescribed-stroke designs are not supported yet (the TEC studies "
            "sweep the linkage themselves)", 'a "sinusoid" or "dc-supply" drive',
        )  # fmt: skip
    if resolved.system.autonomous:
        raise DesignError(
            "drive.type", resolved.design.drive.type,
            "sweeps of composable designs are forced-only for now (an autonomous vehicle's "
            "orbit solver is not batched yet)", 'a "sinusoid" drive',
        )  # fmt: skip
    return arrays_as_leaves(resolved.system)


def _sweep_metrics(lag: bool):
    def metrics(model, ts, ys):
        """Steady-period metrics (SI; jittable)."""
        from wingbeat.studies.flapping_cycle import ROLL, YAW, cycle_metrics

        m = cycle_metrics(model, ts, ys, ts[-1])
        loads = jax.vmap(model.body_loads)(ts, ys)
        f = jnp.mean(loads["force_B"][:-1], axis=0)
        tq = jnp.sum(loads["torque_B"][:-1], axis=1)
        mean, rms = jnp.mean(tq, axis=0), jnp.sqrt(jnp.mean(tq**2, axis=0))
        power = jax.vmap(model.power_balance)(ts, ys)
        out = {}
        for i, side in enumerate(("left", "right")):
            out[f"stroke_pp_{side}"] = m["stroke_pp"][i]
            out[f"rotation_amp_{side}"] = m["rotation_amplitude"][i]
            if lag:
                out[f"rotation_lag_{side}"] = m["rotation_lag"][i]
            out[f"mean_lift_{side}"] = f[i, 2]
        out["amplitude_difference"] = m["stroke_pp"][1] - m["stroke_pp"][0]
        out.update(
            mean_roll_torque=mean[ROLL], rms_roll_torque=rms[ROLL],
            mean_yaw_torque=mean[YAW], rms_yaw_torque=rms[YAW],
        )  # fmt: skip
        out["mean_actuator_power"] = jnp.mean(power["actuator"][:-1])
        return out

    return metrics


def _forced_sweep_point(lag: bool):
    from wingbeat.studies.point import PointProtocol

    units = {}
    for side in ("left", "right"):
        units |= {f"stroke_pp_{side}": "rad", f"rotation_amp_{side}": "rad"}
        if lag:
            units[f"rotation_lag_{side}"] = "rad"
        units[f"mean_lift_{side}"] = "N"
    units["amplitude_difference"] = "rad"
    units |= {k: "N m" for k in ("mean_roll_torque", "rms_roll_torque", "mean_yaw_torque",
                                 "rms_yaw_torque")}  # fmt: skip
    units |= {"mean_actuator_power": "W", "max_floquet_multiplier": "1"}

    def solver(resolved):
        s = resolved.design.solver
        return {"transient_periods": s.transient_periods, "n_samples": s.samples_per_period,
                "rtol": s.rtol, "atol": s.absolute_tolerance}  # fmt: skip

    return PointProtocol(build=_sweep_model, y_guess=lambda model: model.initial_state(),
                         metrics=_sweep_metrics(lag), units=units, solver=solver)  # fmt: skip


def sweep_point(resolved: ResolvedVehicle):
    """How ``wingbeat sweep`` evaluates a composable design: a crank drive by the batched
    crank-angle orbit solver (flapping frequency, motor torque and speed peaks, Floquet
    multiplier); a forced vehicle (the design itself, not its variants) by its steady
    cycle's stroke, rotation (and, for passively rotating wings, the rotation's lag behind
    the stroke) and lift per wing, the right-minus-left stroke difference, the mean and
    RMS roll and yaw torques on the airframe and the mean actuator power."""
    from wingbeat.studies.crank_drive import SWEEP_POINT as CRANK
    from wingbeat.studies.crank_drive import is_crank_drive

    if is_crank_drive(resolved.system):
        return CRANK
    if getattr(resolved.design.drive, "prescribes_stroke", False):
        _sweep_model(resolved)  # refuses, naming drive.type
    return _FORCED_PASSIVE if resolved.design.wings.rotation.type == "passive" else _FORCED


_FORCED = _forced_sweep_point(lag=False)
_FORCED_PASSIVE = _forced_sweep_point(lag=True)
