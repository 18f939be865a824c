import contextlib
import io
import os
import subprocess
import sys
from pathlib import Path
from unittest import mock

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# The tests run with JAX's persistent compilation cache off (WINGBEAT_CACHE_DIR = ""; the
# CLI turns it on otherwise when a test runs a case). With it on, two CI runs of the suite
# segfaulted inside the cache itself: once reading an entry of the shared
# ~/.cache/wingbeat/jax (compilation_cache.get_executable_and_time, in test_two_stage) and
# once writing one to a fresh per-process folder (put_executable_and_time, compiling the
# sweep metrics in test_sweep). Each model structure still compiles once per process
# (the session fixtures); set WINGBEAT_CACHE_DIR to a folder to test with the cache on.
os.environ.setdefault("WINGBEAT_CACHE_DIR", "")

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


class CaseRun:
    """One ``wingbeat run CASE --json --out DIR`` in this process: ``summary`` (the JSON
    it printed), ``out`` (the folder it wrote), ``figures`` (the Figure objects it saved,
    by file stem, still drawable after the run closed them) and ``stderr``."""

    def __init__(self, summary: dict, out, figures: dict, stderr: str):
        self.summary, self.out, self.figures, self.stderr = summary, out, figures, stderr


@pytest.fixture(scope="session")
def case_run(tmp_path_factory):
    """``case_run(NAME) -> CaseRun``: each bundled case (or design file, NAME a path) is run
    once per test session by
    the CLI in this process (so its models compile once, shared with every test module
    that asks for it): the validation tests check its numbers, the figure and quantity
    tests its figures, files and units."""
    import json

    import wingbeat.reports.io as report_io

    runs: dict[str, CaseRun] = {}

    def get(name: str) -> CaseRun:
        if name not in runs:
            folder = tmp_path_factory.mktemp(Path(name).stem)
            figures: dict = {}
            real = report_io.write_outputs

            def spy(out_dir, summary, datasets, figs):
                figures.update(figs)
                return real(out_dir, summary, datasets, figs)

            with mock.patch.object(report_io, "write_outputs", spy):
                proc = run_cli(["run", name, "--json", "--out", str(folder / "out")], folder)
            assert proc.returncode == 0, proc.stderr[-2000:]
            runs[name] = CaseRun(json.loads(proc.stdout), folder / "out", figures, proc.stderr)
        return runs[name]

    return get
