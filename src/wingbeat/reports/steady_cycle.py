"""The plain steady cycle of a :class:`~wingbeat.studies.vehicle_run.VehicleRun` as a
dataset: wing motion and loads (the cycle's own), the system's outputs and the power
balance. Shared by :mod:`.vehicle` and the studies' reports that embed a steady state
(:mod:`.mfi_thorax`), which import it from here rather than from each other."""

from __future__ import annotations

import xarray as xr

from wingbeat.studies.vehicle_run import VehicleRun

__all__ = ["datasets"]


def datasets(r: VehicleRun) -> dict[str, xr.Dataset]:
    """``{"steady_state": Dataset}`` over time (and wing), SI; ``{}`` if the solve failed."""
    from wingbeat import __version__

    if r.cycle is None:
        return {}
    ds = r.cycle.to_xarray()
    for name, v in r.outputs.items():
        if v.ndim == 1:
            ds[name] = ("time", v)
    ds["aero_stroke_torque"] = (("time", "wing"), r.outputs["aero_stroke_torque"], {"units": "N m"})
    for name, v in r.power.items():
        ds[f"power_{name}"] = ("time", v, {"units": "W"})
    ds.attrs.update(design=r.resolved.source, wingbeat_version=__version__,
                    **r.solution.status_attrs(), period_s=r.solution.period)  # fmt: skip
    return {"steady_state": ds}
