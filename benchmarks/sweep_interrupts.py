"""Interrupted sweeps end with the same result as an uninterrupted one (issue 19).

Runs ``wingbeat sweep`` as a real process and interrupts it once its first chunk is
stored — SIGINT (Ctrl-C) and SIGKILL of the client, and SIGKILL of one worker of a
local Dask cluster — then reruns the same command to completion and compares the result
with an uninterrupted run by ``xarray.identical``. Each scenario starts fresh
processes, so each pays the model's compilation (minutes in all on a 2-core machine);
this is why it is a script here and not a test in the suite (the suite's resume tests
stop a sweep in process: ``tests/unit/test_sweep.py``).

    python benchmarks/sweep_interrupts.py [--out DIR]

Prints one row per scenario (the interrupted run's exit code, the chunks it left, the
rerun's exit code, identical or not) and exits 1 if any result differs. (A killed Dask
worker is replaced by its nanny and its chunk resubmitted, so that run usually finishes
by itself: exit 0, no chunks left.)
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import xarray as xr

SWEEP = [
    sys.executable, "-m", "wingbeat.cli.main", "sweep", "apparatus",
    "--vary", "drive.voltage=12 V:24 V:40", "--chunk", "1",
]  # fmt: skip


def _sigint_default() -> None:
    """Ctrl-C as in a terminal: a shell starts background jobs with SIGINT ignored, and
    the sweep process would inherit that."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _sweep(out: Path, *extra: str, wait: bool = True):
    cmd = [*SWEEP, "--out", str(out), *extra]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_sigint_default
    )
    if wait:
        proc.communicate(timeout=1800)
    return proc


def _chunks(out: Path) -> int:
    parts = Path(str(out) + ".parts")
    return len(list(parts.glob("chunk_*.npz"))) if parts.is_dir() else 0


def _interrupt(out: Path, how: str) -> tuple[int, int]:
    """Start a sweep, interrupt it ``how`` once a chunk is stored; its exit code and the
    chunks stored by then."""
    extra = ("--workers", "2") if how == "kill-worker" else ()
    proc = _sweep(out, *extra, wait=False)
    deadline = time.time() + 1500
    while _chunks(out) < 1:
        if proc.poll() is not None or time.time() > deadline:
            raise RuntimeError(f"{how}: the sweep ended before storing a chunk")
        time.sleep(0.02)
    if how == "sigint":
        proc.send_signal(signal.SIGINT)
    elif how == "sigkill":
        proc.kill()
    else:  # kill one worker process of the client's local cluster
        workers = _children(proc.pid)
        if not workers:
            raise RuntimeError("no worker process found")
        os.kill(workers[-1], signal.SIGKILL)
    proc.communicate(timeout=1800)
    return proc.returncode, _chunks(out)


def _children(pid: int) -> list[int]:
    """Every descendant process of ``pid`` that runs a Dask worker (from /proc)."""
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text().split()
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if "spawn_main" in cmd:
            ppid = int(stat[3])
            chain = ppid
            while chain not in (0, 1, pid):
                try:
                    chain = int((Path("/proc") / str(chain) / "stat").read_text().split()[3])
                except OSError:
                    break
            if chain == pid:
                found.append(int(d.name))
    return sorted(found)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="working folder (default: a temp)")
    args = ap.parse_args()
    work = args.out or Path(tempfile.mkdtemp(prefix="wingbeat-interrupts-"))
    work.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    ref = work / "reference.nc"
    p = _sweep(ref)
    if p.returncode != 0:
        print(p.stderr)
        return 1
    expected = xr.load_dataset(ref, engine="h5netcdf")
    rows, bad = [], 0
    for how in ("sigint", "sigkill", "kill-worker"):
        out = work / f"{how}.nc"
        code, stored = _interrupt(out, how)
        rerun = _sweep(out)
        same = rerun.returncode == 0 and expected.identical(
            xr.load_dataset(out, engine="h5netcdf").assign_attrs(
                design_source=expected.attrs["design_source"]
            )
        )
        bad += not same
        leftovers = sorted(p.name for p in work.iterdir() if p.name.startswith(out.name + "."))
        rows.append((how, code, stored, rerun.returncode, same, leftovers))
    head = (
        f"{'interruption':<12} {'exit':>5} {'chunks kept':>11} {'rerun exit':>10} {'identical':>9}"
    )
    print(head + "  leftovers after the rerun")
    for how, code, stored, rerun_code, same, left in rows:
        print(f"{how:<12} {code:>5} {stored:>11} {rerun_code:>10} {str(same):>9}  {left or '-'}")
    print(f"{len(rows)} scenarios, {bad} differ; {time.perf_counter() - start:.0f} s in all")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
