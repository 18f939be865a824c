"""``wingbeat --help``, ``cases`` and a ``check`` that fails on reading the file import no
JAX (issue 13: they must answer at once); the commands that simulate turn on JAX's
compilation cache themselves."""

from __future__ import annotations

import subprocess
import sys

import pytest

PROBE = """
import sys
sys.argv = ["wingbeat", *{args!r}]
from wingbeat.cli.main import main
try:
    main()
except SystemExit as exc:
    code = exc.code
else:
    code = 0
print("JAX-IMPORTED" if "jax" in sys.modules else "NO-JAX", code, file=sys.stderr)
"""


@pytest.mark.parametrize(
    ("args", "code"),
    [(["--help"], 0), (["cases"], 0), (["check", "no-such-file.toml"], 2),
     (["check", "bad.toml"], 2), (["run", "no-such-file.toml"], 2),
     (["calibrate", "no-such-case"], 2), (["optimize", "no-such-file.toml"], 2),
     (["optimize", "hybrid-actuator"], 2),
     (["sweep", "no-such-file.toml", "--vary", "drive.frequency=1 Hz:2 Hz:2", "--out", "x.nc"], 2)],
)  # fmt: skip
def test_command_answers_without_importing_jax(tmp_path, args, code):
    (tmp_path / "bad.toml").write_text("x = [\n")
    _probe(tmp_path, args, code)


def _probe(tmp_path, args, code):
    proc = subprocess.run([sys.executable, "-c", PROBE.format(args=args)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    last = proc.stderr.strip().splitlines()[-1]
    assert last == f"NO-JAX {code}", proc.stderr
    if code == 2:  # the one-line error, then the probe's line
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 2 and lines[0].startswith("wingbeat: error: "), proc.stderr
        return lines[0]
    return None


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("latin1.toml", 'x = "\xff"\n'.encode("latin-1"), "not UTF-8 text (byte 5"),
        ("utf16.toml", '[meta]\nname = "x"\n'.encode("utf-16"), "not UTF-8 text"),
        ("deep.toml", b"x = " + b"[" * 1000 + b"]" * 1000 + b"\n", "nested too deeply"),
        ("big.toml", b"# " + b"x" * 1_100_000 + b"\n", "too big for a design file"),
        ("", None, "the design file name is empty"),
    ],
)
def test_unreadable_files_are_one_line_errors(tmp_path, name, content, message):
    """Issue 19's file-level cases: bytes that are not UTF-8, nesting deeper than the
    parser follows, a huge file and an empty name each give one line and exit 2 (no
    traceback, no JAX), and ``check ""`` does not validate the default case."""
    if content is not None:
        (tmp_path / name).write_bytes(content)
    first = _probe(tmp_path, ["check", name], 2)
    assert message in first, first


def test_library_modules_that_compute_get_64_bit_jax():
    code = "import wingbeat.dynamics, jax.numpy as jnp; print(jnp.zeros(1).dtype)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60).stdout.strip()  # fmt: skip
    assert out == "float64"


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_help_shows_flags_without_a_value_and_keeps_bracketed_text(tmp_path, command):
    """A flag takes no value, so its help line shows none (typer used to print
    ``<bool>``); help text with brackets is not eaten as markup."""
    from conftest import run_cli

    proc = run_cli([command, "--help"], tmp_path)
    assert proc.returncode == 0
    flags = ("--json",) if command == "run" else ("--warm-start", "--overwrite", "--strict-resume")
    lines = proc.stdout.splitlines()
    for flag in flags:
        line = next(ln for ln in lines if flag in ln)
        assert "<bool>" not in line, line
    if command == "sweep":
        assert "the design's  value" not in proc.stdout
        assert "solver.transient_periods" in " ".join(ln.strip("│ ") for ln in lines)
