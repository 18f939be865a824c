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
# CLI turns it on otherwise when a test runs a case), so that every CI run compiles what it
# tests. Two CI runs with it on segfaulted inside the cache (a read, then a write) and one
# with it off in XLA's compiler: all three at the same depth into the suite, where the
# process had run out of memory mappings (see MAX_MAPPINGS below), not a fault of the cache.
# Set WINGBEAT_CACHE_DIR to a folder to test with the cache on.
os.environ.setdefault("WINGBEAT_CACHE_DIR", "")

MAX_MAPPINGS = 30_000
"""Memory mappings this process may hold before the compiled programs are released.

Every program XLA compiles for the CPU keeps about 3.3 memory mappings of its own until
its cache entry is dropped, and Linux refuses a process more than ``vm.max_map_count``
(65,530 here). The unit suite in one process held 17,700 mappings six minutes in, and
growing; past the limit the next mapping fails inside XLA and the process segfaults
(three CI runs did, 96 % of the way through, in compilation, a cache read and a write)
or aborts (one validation run, 2026-12-24, compiling mfi-thorax's sensitivity program
after five other cases' in the same module; that one compilation alone grew a fresh
process past 13,000 mappings, so the limit leaves room for one such test). After each
test the count is read from
/proc/self/maps and, above this many, ``jax.clear_caches()`` releases every compiled
program (the next call of a kept function compiles again)."""


def _mappings() -> int:
    try:
        with open("/proc/self/maps", "rb") as f:
            return sum(1 for _ in f)
    except OSError:  # not Linux: no such limit to watch
        return 0


@pytest.fixture(autouse=True)
def _release_compiled_programs():
    """After each test: release JAX's compiled programs when this process holds more
    than :data:`MAX_MAPPINGS` memory mappings (see there)."""
    yield
    if "jax" in sys.modules and _mappings() > MAX_MAPPINGS:
        import gc

        sys.modules["jax"].clear_caches()
        gc.collect()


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


def assert_refused(proc, pattern, out, folder, keep=()) -> None:
    """A CLI refusal of bad input: exit 2, one line on stderr that starts with
    ``wingbeat: error:`` and matches ``pattern``, no traceback, nothing on stdout, the
    output ``out`` not made and ``folder`` holding only the files ``keep``."""
    import re

    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("wingbeat: error: "), lines[0]
    assert re.search(pattern, lines[0]), lines[0]
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""
    assert not out.exists()
    assert sorted(p.name for p in folder.iterdir()) == sorted(keep)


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


def assert_log_agrees(res, rows):
    """Each finite log-sensitivity of ``rows`` within 1e-5 relative (+1e-6) of the
    central differences'."""
    import numpy as np

    exact, diff = res.log_sensitivity[rows], res.difference_log_sensitivity[rows]
    assert np.array_equal(np.isfinite(exact), np.isfinite(diff))
    ok = np.isfinite(exact)
    err = np.abs(exact[ok] - diff[ok])
    assert np.all(err <= 1e-5 * np.abs(diff[ok]) + 1e-6), (exact, diff)
