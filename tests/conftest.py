import contextlib
import io
import os
import subprocess
import sys
from unittest import mock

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


def run_cli(args, cwd) -> subprocess.CompletedProcess:
    """``wingbeat ARGS`` run by the CLI's ``main()`` in this process, in folder ``cwd``:
    the console script's error boundary without a Python + JAX start per call (tests of
    bad input; the console script itself is tested in tests/cli/test_bad_input.py)."""
    from wingbeat.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    code = 0
    with (
        contextlib.chdir(cwd),
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
        mock.patch.object(sys, "argv", ["wingbeat", *map(str, args)]),
    ):
        try:
            main()
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())
