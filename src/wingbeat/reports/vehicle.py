"""Reports of a vehicle run: the JSON-able summary, figures and netCDF datasets.

Everything here reads a :class:`~wingbeat.studies.vehicle.VehicleRun` (or hands a crank
drive's, a differential-lock study's or a control sweep's run to :mod:`.crank_drive`,
:mod:`.differential_lock` or :mod:`.control_sweep`); nothing here calls a solver. Display units: Hz, deg, mN, mW, A, mN·m, rpm, µm — the same as the bundled
cases' summaries.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from wingbeat.quantities import annotate, quantity
from wingbeat.reports import steady_cycle, style
from wingbeat.studies.vehicle_run import VehicleRun

if TYPE_CHECKING:
    from wingbeat.studies.control_sweep import ControlSweepRun
    from wingbeat.studies.crank_drive import CrankDriveRun
    from wingbeat.studies.differential_lock import DifferentialLockRun
    from wingbeat.studies.mfi_thorax import MFIThoraxRun
    from wingbeat.studies.tec_vehicle import TECRun

__all__ = ["datasets", "figures", "summary"]

SIDES = ("left", "right")

_REPORT_OF = {
    "CrankDriveRun": "crank_drive",
    "DifferentialLockRun": "differential_lock",
    "ControlSweepRun": "control_sweep",
    "TECRun": "tec_vehicle",
    "MFIThoraxRun": "mfi_thorax",
}
"""A study's run class -> the report module that writes it, imported only when such a
run is written (importing them all cost every run about a second); a
:class:`VehicleRun` is written here."""


def _report(r):
    """The report module of run ``r``, or None for a :class:`VehicleRun`."""
    name = _REPORT_OF.get(type(r).__name__)
    return None if name is None else importlib.import_module(f"wingbeat.reports.{name}")


_OUTPUTS = {
    "current": "max_current",
    "motor_torque": "max_motor_torque",
    "motor_speed": "max_motor_speed",
    "drive_force": "max_drive_force",
    "deflection": "max_actuator_deflection",
}
"""Actuator outputs -> the registered quantity of their peak in the summary."""


def _f(x, nd=4):
    x = float(x)
    return round(x, nd) if np.isfinite(x) else None


def summary(
    r: VehicleRun | CrankDriveRun | DifferentialLockRun | ControlSweepRun | TECRun | MFIThoraxRun,
) -> dict:
    """JSON-able summary (keys carry the display unit)."""
    if (report := _report(r)) is not None:
        return report.summary(r)
    d, sol, c = r.resolved.design, r.solution, r.cycle
    ok = sol.success
    out = {
        "case": d.meta.name,
        "source": r.resolved.source,
        "components": {
            "actuator": d.actuator.type,
            "drive": d.drive.type,
            "transmission": d.transmission.type,
            "wings": d.wings.type,
            "rotation": d.wings.rotation.type,
            "aerodynamics": d.aerodynamics.type,
        },  # fmt: skip
        "converged": ok,
        "message": sol.message,
        "autonomous": bool(r.resolved.system.autonomous),
        "flap_frequency_hz": _f(1.0 / sol.period if ok else np.nan),
        "max_floquet_multiplier": _f(sol.max_multiplier, 6),
        "stable": sol.stable if ok else None,
    }
    if not ok:
        return out
    for i, side in enumerate(SIDES):
        out[f"stroke_pp_deg_{side}"] = _f(np.degrees(c.stroke_pp[i]), 3)
        out[f"rotation_amp_deg_{side}"] = _f(np.degrees(c.rotation_amplitude[i]), 3)
        out[f"mean_lift_mN_{side}"] = _f(c.mean_lift[i] * 1e3, 5)
    if d.wings.rotation.type == "passive":
        out["rotation_phase_lag_deg"] = _f(np.degrees(np.mean(c.rotation_lag)), 2)
    t = np.asarray(c.time)
    mean = lambda v: np.trapezoid(v, t) / (t[-1] - t[0])  # noqa: E731
    out["mean_actuator_power_mW"] = _f(mean(r.power["actuator"]) * 1e3, 5)
    out["mean_aero_power_mW"] = _f(mean(r.power["aero"]) * 1e3, 5)
    out["power_balance_residual"] = float(f"{r.power_balance_residual:.3g}")
    for name, peak in _OUTPUTS.items():
        if name in r.outputs:
            q = quantity(peak)
            out[q.key()] = _f(q.display(np.max(np.abs(r.outputs[name]))), 4)
    return out


def datasets(
    r: VehicleRun | CrankDriveRun | DifferentialLockRun | ControlSweepRun | TECRun,
) -> dict[str, xr.Dataset]:
    """The run's results as netCDF-ready datasets, keyed by file stem (SI ``units`` and a
    ``long_name`` from :mod:`wingbeat.quantities` on every variable)."""
    return {k: annotate(ds) for k, ds in _datasets(r).items()}


def _datasets(r) -> dict[str, xr.Dataset]:
    """The steady cycle (wing motion, loads, outputs, power) as one dataset."""
    if (report := _report(r)) is not None:
        return report.datasets(r)
    return steady_cycle.datasets(r)


def figures(
    r: VehicleRun | CrankDriveRun | DifferentialLockRun | ControlSweepRun,
) -> dict[str, Figure]:
    """The steady cycle: wing angles, actuator outputs and the power balance."""
    if (report := _report(r)) is not None:
        return report.figures(r)
    if not r.solution.success:
        return {}
    return {"steady_cycle": _fig_steady(r)}


@style.styled
def _fig_steady(r: VehicleRun):
    c = r.cycle
    phase = np.asarray(c.time) / c.period
    outs = [n for n in _OUTPUTS if n in r.outputs]
    passive = r.resolved.design.wings.rotation.type == "passive"
    panels = ["stroke", *(["rotation"] if passive else []), *outs[:1], "power"]
    fig, ax = style.figure(style.TWO_COLUMN, 1.6 * len(panels) + 0.6, len(panels), 1,
                           sharex=True)  # fmt: skip
    for a, name in zip(ax, panels, strict=True):
        q = quantity(name)
        a.set_ylabel(q.label)
        if name in ("stroke", "rotation"):
            values = c.stroke if name == "stroke" else c.rotation
            for i, side in enumerate(SIDES):
                a.plot(phase, q.display(np.asarray(values[:, i])), style.SIDE_STYLES[i],
                       color=style.SIDE_COLORS[i], label=f"{side} wing")  # fmt: skip
        elif name == "power":
            for key, ls, label in (("actuator", "-", "actuator"), ("aero", "--", "aerodynamic"),
                                   ("stored", ":", "d(T + V)/dt, stored")):  # fmt: skip
                a.plot(phase, q.display(r.power[key]), ls, label=label)
            a.axhline(0, color="0.6", lw=0.6, zorder=1)
            a.legend(loc="upper left", ncols=3)
        else:
            a.plot(phase, q.display(np.asarray(r.outputs[name])), color=style.CYCLE[2])
    ax[0].legend(loc="lower left", ncols=2)
    ax[-1].set_xlabel(quantity("cycle_phase").label)
    freq = 1.0 / c.period
    fig.suptitle(f"{r.resolved.design.meta.name}: steady cycle at {freq:.2f} Hz "
                 f"(power balance residual {r.power_balance_residual:.1e})")  # fmt: skip
    return fig
