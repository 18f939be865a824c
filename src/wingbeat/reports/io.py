"""Writing results: figures (PNG and vector PDF), datasets (netCDF via h5netcdf) and
``summary.json``.

Everything is first written into a temporary folder next to the destination and
moved into place only when all files are complete, so a failure never leaves a
half-written output folder.
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
from pathlib import Path

import xarray as xr

from wingbeat.reports import style


def write_outputs(
    out_dir: str | Path, summary: dict, datasets: dict[str, xr.Dataset], figures: dict,
    texts: dict[str, str] | None = None,
) -> list[Path]:  # fmt: skip
    """Write ``summary.json``, ``<name>.nc``, ``<name>.png`` and ``<name>.pdf`` into
    ``out_dir`` (each figure as PNG and as vector PDF, :func:`wingbeat.reports.style.save`),
    and each of ``texts`` (file name -> text, e.g. a design file) as it is.

    Returns the list of written paths. Existing files of the same names are replaced.
    """
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".wingbeat-", dir=out.parent))
    try:
        (staging / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        for name, ds in datasets.items():
            ds.to_netcdf(staging / f"{name}.nc", engine="h5netcdf")
        for name, text in (texts or {}).items():
            (staging / name).write_text(text)
        for name, fig in figures.items():
            style.save(fig, staging / name)
            if "matplotlib.pyplot" in sys.modules:  # a figure made with pyplot is let go
                sys.modules["matplotlib.pyplot"].close(fig)
        out.mkdir(parents=True, exist_ok=True)
        written = []
        for f in sorted(staging.iterdir()):
            target = out / f.name
            f.replace(target)
            written.append(target)
        return written
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def load_dataset(path: str | Path) -> xr.Dataset:
    """Reload a result written by :func:`write_outputs` (netCDF, h5netcdf engine)."""
    return xr.load_dataset(path, engine="h5netcdf")
