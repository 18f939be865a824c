"""The ``wingbeat`` console script runs equinox's runtime checks in ``nan`` mode, so that
JAX's persistent compilation cache can store its solvers (issue 13; see
``wingbeat.cli.main.console_main``)."""

import os
import subprocess
import sys
import textwrap

import pytest

from wingbeat.cli import main as cli

# A diffrax solve saved at given times, as wingbeat's solvers save their samples. Under
# equinox's default ("raise") its checks are host callbacks, which JAX refuses to store
# in the persistent cache ("Not writing persistent cache entry ... uses host callbacks").
_PROGRAM = textwrap.dedent(
    """
    import diffrax, jax, jax.numpy as jnp
    def solve(y0):
        term = diffrax.ODETerm(lambda t, y, a: -y + jnp.sin(t))
        sol = diffrax.diffeqsolve(
            term, diffrax.Tsit5(), 0.0, 1.0, 0.1, y0,
            saveat=diffrax.SaveAt(ts=jnp.linspace(0.0, 1.0, 5)),
            stepsize_controller=diffrax.PIDController(rtol=1e-8, atol=1e-8), throw=False)
        return sol.ys
    hlo = jax.jit(solve).lower(jnp.ones(2)).as_text()
    print("callback" in hlo, float(jax.jit(solve)(jnp.ones(2))[-1, 0]))
    """
)


@pytest.mark.parametrize("user_value", [None, "raise"])
def test_console_main_sets_nan_mode_unless_the_user_chose(monkeypatch, user_value):
    seen = {}
    if user_value is None:
        monkeypatch.delenv("EQX_ON_ERROR", raising=False)
    else:
        monkeypatch.setenv("EQX_ON_ERROR", user_value)
    monkeypatch.setattr(cli, "main", lambda: seen.setdefault("mode", os.environ["EQX_ON_ERROR"]))
    cli.console_main()
    assert seen["mode"] == (user_value or "nan")


def test_nan_mode_removes_the_host_callbacks_and_keeps_the_result():
    out = {}
    for mode in ("raise", "nan"):
        env = dict(os.environ, EQX_ON_ERROR=mode)
        proc = subprocess.run([sys.executable, "-c", _PROGRAM], env=env, capture_output=True,
                              text=True, check=True, timeout=120)  # fmt: skip
        has_callback, value = proc.stdout.split()
        out[mode] = (has_callback == "True", float(value))
    assert out["raise"][0], "the reason for nan mode is gone: the program has no callback"
    assert not out["nan"][0]
    assert out["nan"][1] == out["raise"][1]  # the same program otherwise, bit for bit


def test_the_console_script_is_console_main():
    from importlib.metadata import entry_points

    (ep,) = [e for e in entry_points(group="console_scripts") if e.name == "wingbeat"]
    assert ep.value == "wingbeat.cli.main:console_main"
