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
     (["check", "bad.toml"], 2), (["run", "no-such-file.toml"], 2)],
)  # fmt: skip
def test_command_answers_without_importing_jax(tmp_path, args, code):
    (tmp_path / "bad.toml").write_text("x = [\n")
    proc = subprocess.run([sys.executable, "-c", PROBE.format(args=args)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    last = proc.stderr.strip().splitlines()[-1]
    assert last == f"NO-JAX {code}", proc.stderr
    if code == 2:  # the one-line error, then the probe's line
        assert proc.stderr.strip().splitlines()[0].startswith("wingbeat: error: ")


def test_library_modules_that_compute_get_64_bit_jax():
    code = "import wingbeat.dynamics, jax.numpy as jnp; print(jnp.zeros(1).dtype)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60).stdout.strip()  # fmt: skip
    assert out == "float64"
