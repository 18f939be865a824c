"""Figures of a sweep result (``wingbeat plot FILE.nc``).

Two swept keys give a heatmap per metric, one gives a line per metric, random samples
give a histogram per metric. Axes are labelled in the units the sweep was written in
(e.g. Hz, µm); metrics are shown in display units (deg, mN, mN·mm, µm). Failed points
are blank (NaN) and counted in the title.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from wingbeat.errors import DesignError, DesignFileError  # noqa: E402

__all__ = ["plot_sweep"]

#: SI unit -> (display unit, factor)
DISPLAY = {"rad": ("deg", 180 / np.pi), "N m": ("mN·mm", 1e6), "N": ("mN", 1e3), "m": ("µm", 1e6)}


def _coord(ds: xr.Dataset, dim: str):
    c = ds[dim]
    if "design_values" in c.attrs:
        return np.atleast_1d(np.asarray(c.attrs["design_values"], dtype=float)), c.attrs.get(
            "design_unit", ""
        )
    return np.asarray(c.values), c.attrs.get("units", "")


def plot_sweep(path, metrics=None, out_dir=None) -> list[Path]:
    """Write one PNG per metric of the sweep file ``path``; returns the paths.

    Raises DesignFileError for a file that is not a wingbeat sweep, DesignError for an
    unknown metric.
    """
    p = Path(path)
    if not p.is_file():
        raise DesignFileError(f"{p}: no such file")
    try:
        ds = xr.load_dataset(p, engine="h5netcdf")
    except Exception as exc:  # h5py/xarray raise several types for a non-netCDF file
        raise DesignFileError(f"{p}: not a netCDF file ({type(exc).__name__})") from None
    if "sweep_spec_json" not in ds.attrs:
        raise DesignFileError(f"{p}: not a wingbeat sweep result (no sweep_spec_json attribute)")
    names = [
        v
        for v in ds.data_vars
        if v not in ("success", "reason") and ds[v].dims == ds["success"].dims
    ]
    if metrics:
        for m in metrics:
            if m not in names:
                raise DesignError("--metric", m, "not in this sweep", "one of " + ", ".join(names))
        names = list(metrics)
    out = Path(out_dir) if out_dir is not None else p.parent
    out.mkdir(parents=True, exist_ok=True)
    dims = ds["success"].dims
    failed = int((ds["success"].values == 0).sum())
    written = []
    for name in names:
        unit = ds[name].attrs.get("units", "")
        disp, factor = DISPLAY.get(unit, (unit, 1.0))
        z = np.asarray(ds[name].values, dtype=float) * factor
        fig, ax = plt.subplots(figsize=(5.2, 3.8), layout="constrained")
        label = f"{name} [{disp}]" if disp else name
        if dims == ("sample",):
            ax.hist(z[np.isfinite(z)], bins=min(50, max(5, int(np.sqrt(z.size)))))
            ax.set(xlabel=label, ylabel="samples")
        elif len(dims) == 1:
            x, xu = _coord(ds, dims[0])
            ax.plot(x, z, "o-")
            ax.set(xlabel=f"{dims[0]} [{xu}]" if xu else dims[0], ylabel=label)
            ax.grid(alpha=0.3)
        elif len(dims) == 2:
            x, xu = _coord(ds, dims[0])
            y, yu = _coord(ds, dims[1])
            mesh = ax.pcolormesh(x, y, z.T, shading="nearest", cmap="viridis")
            fig.colorbar(mesh, ax=ax, label=label)
            ax.set(xlabel=f"{dims[0]} [{xu}]" if xu else dims[0],
                   ylabel=f"{dims[1]} [{yu}]" if yu else dims[1])  # fmt: skip
        else:
            plt.close(fig)
            raise DesignFileError(f"{p}: {len(dims)} swept keys; plot draws one or two")
        title = ds.attrs.get("design_name", "")
        ax.set_title(f"{title}: {name}" + (f" ({failed} failed points blank)" if failed else ""),
                     fontsize=9)  # fmt: skip
        target = out / f"{p.stem}_{name}.png"
        fig.savefig(target, dpi=130)
        plt.close(fig)
        written.append(target)
    return written
