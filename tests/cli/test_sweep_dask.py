"""``wingbeat sweep --scheduler``: a real Dask scheduler and two worker processes on
127.0.0.1 run a sweep whose result equals the in-process run exactly; bad sweep input
exits 2 with one line and writes nothing; ``wingbeat plot`` draws the result."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from conftest import HYBRID_GRID, HYBRID_GRID_CHUNK, run_cli

VARY = ["--vary", "drive.frequency=25 Hz:35 Hz:2", "--vary", "transmission.delta2=-75 um:75 um:2"]
WINGBEAT = [sys.executable, "-m", "wingbeat.cli.main"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def scheduler():
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                str(port),
                "--no-dashboard",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )  # fmt: skip
    ]
    try:
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [
                        sys.executable,
                        "-m",
                        "distributed.cli.dask_worker",
                        address,
                        "--nworkers",
                        "1",
                        "--nthreads",
                        "1",
                        "--no-dashboard",
                    ],
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )  # fmt: skip
            )
        from distributed import Client

        deadline = time.time() + 120
        while True:
            try:
                with Client(address, timeout=10) as c:
                    c.wait_for_workers(2, timeout=100)
                break
            except OSError:
                if time.time() > deadline:
                    raise
                time.sleep(1)
        yield address
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs:
            p.wait(timeout=30)


def _sweep(*args, cwd):
    return subprocess.run([*WINGBEAT, "sweep", "hybrid-actuator", *VARY, "--chunk", "2", *args],
                          capture_output=True, text=True, timeout=1200, cwd=cwd)  # fmt: skip


def test_scheduler_sweep_equals_in_process(scheduler, hybrid_grid_sweep, tmp_path):
    """``wingbeat sweep --scheduler`` equals the same sweep run in this process
    (``hybrid_grid_sweep``, tests/conftest.py: the same grid and chunks)."""
    assert VARY[1::2] == list(HYBRID_GRID) and HYBRID_GRID_CHUNK == 2
    dist = _sweep("--scheduler", scheduler, "--out", str(tmp_path / "dist.nc"), cwd=tmp_path)
    assert dist.returncode == 0, dist.stderr[-2000:]
    a = xr.load_dataset(tmp_path / "dist.nc", engine="h5netcdf")
    b = hybrid_grid_sweep[0]
    assert int(a["success"].sum()) == 4
    for v in ("stroke_pp_left", "stroke_pp_right", "mean_yaw_torque", "amplitude_difference"):
        np.testing.assert_array_equal(a[v].values, b[v].values)
    plot = subprocess.run([*WINGBEAT, "plot", str(tmp_path / "dist.nc"), "--metric",
                           "amplitude_difference"], capture_output=True, text=True, timeout=300)  # fmt: skip
    assert plot.returncode == 0, plot.stderr
    assert (tmp_path / "dist_amplitude_difference.png").is_file()


@pytest.mark.parametrize(
    "args, key",
    [
        (["--vary", "drive.frequncy=20 Hz:40 Hz:3"], "drive.frequncy"),
        (["--vary", "drive.frequency=20 mm:40 mm:3"], "drive.frequency"),
        (["--vary", "drive.frequency=20 Hz:40 Hz"], "--vary"),
        (["--vary", "drive.frequency=20 Hz:40 Hz:3", "--metric", "lift"], "--metric"),
        (["--sample", "wings.mass=normal(0.6 mg, 0.1 mg)"], "--samples"),
        (["--vary", "drive.frequency=20 Hz:40 Hz:3", "--workers", "0"], "--workers"),
    ],
)
def test_bad_sweep_input_exits_2_and_writes_nothing(tmp_path, args, key):
    out = tmp_path / "bad.nc"
    p = run_cli(["sweep", "hybrid-actuator", *args, "--out", out], tmp_path)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in p.stderr
    assert list(tmp_path.iterdir()) == []


def test_plot_rejects_a_non_sweep_file(tmp_path):
    f = tmp_path / "x.nc"
    f.write_text("not netcdf")
    p = run_cli(["plot", f], tmp_path)
    assert p.returncode == 2 and "not a netCDF file" in p.stderr


def _one_line_exit_2(p, key):
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()  # no progress line, no traceback
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in p.stderr, p.stderr


@pytest.mark.parametrize("case", ["directory", "not_a_sweep", "read_only", "scheduler"])
def test_bad_out_or_scheduler_exits_2_before_computing(tmp_path, case):
    """--out a directory, a file that is not a sweep result, a folder that cannot be
    written, or a scheduler that does not answer: one line, exit 2, nothing written."""
    out, args, key = tmp_path / "r.nc", [], "--out"
    if case == "directory":
        out.mkdir()
    elif case == "not_a_sweep":
        out.write_text("my notes")
    elif case == "read_only":
        if os.geteuid() == 0:
            pytest.skip("root ignores folder permissions")
        tmp_path.chmod(0o555)
    else:
        args, key = ["--scheduler", "tcp://127.0.0.1:1"], "--scheduler"
    before = sorted(tmp_path.iterdir())
    try:
        cmd = ["sweep", "hybrid-actuator", *VARY, "--chunk", "2", "--out", out, *args]
        _one_line_exit_2(run_cli(cmd, tmp_path), key)
        assert sorted(tmp_path.iterdir()) == before
    finally:
        tmp_path.chmod(0o755)
    if case == "not_a_sweep":
        assert out.read_text() == "my notes"


def test_malformed_scheduler_address_is_one_design_error(tmp_path):
    """One line naming --scheduler, and dask's global configuration left as it was (a
    Client failing on a malformed address had set the scheduler to "dask.distributed",
    which broke every later to_netcdf in the process)."""
    import dask
    from distributed import default_client

    from wingbeat.cli.main import _sweep_scheduler
    from wingbeat.errors import DesignError

    before = dask.config.get("scheduler", None)
    for address in ("bogus:address:x", "udp://127.0.0.1:1"):
        with pytest.raises(DesignError, match="--scheduler: cannot connect") as err:
            _sweep_scheduler(address)
        assert "\n" not in str(err.value)
        assert dask.config.get("scheduler", None) == before
        # while the error (and through it the failed Client) is alive, that Client is
        # not the process's default: as the default, it made a later to_netcdf take a
        # distributed lock at the bad address (a CI run failed so, in test_readme)
        with pytest.raises(ValueError, match="No clients found"):
            default_client()
        xr.Dataset({"a": ("x", np.arange(3.0))}).to_netcdf(tmp_path / f"{len(address)}.nc")
