import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

HYBRID_GRID = ("drive.frequency=25 Hz:35 Hz:2", "transmission.delta2=-75 um:75 um:2")
"""The grid of the hybrid-actuator sweep that several test modules compare with."""
HYBRID_GRID_CHUNK = 2


@pytest.fixture(scope="session")
def hybrid_grid_sweep(tmp_path_factory):
    """``(dataset, path)``: the hybrid-actuator case swept over :data:`HYBRID_GRID` in
    chunks of :data:`HYBRID_GRID_CHUNK`, in this process — computed once per session
    (tests/unit/test_sweep.py checks it point by point; the Dask test compares the
    distributed run with it)."""
    import tomllib

    from wingbeat.cases import CASES
    from wingbeat.studies.sweep import SweepSpec, parse_grid, run_sweep

    design = tomllib.loads(CASES["hybrid-actuator"].design_path.read_text())
    spec = SweepSpec(axes=tuple(parse_grid(v) for v in HYBRID_GRID), chunk=HYBRID_GRID_CHUNK)
    out = tmp_path_factory.mktemp("hybrid-grid") / "grid.nc"
    return run_sweep(design, spec, out), out
