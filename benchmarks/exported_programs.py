"""What a shipped program would save a warm run (issue 13's plan, measured on one program).

A warm ``wingbeat run`` reads its compiled programs from JAX's persistent cache but
traces every one of them again first. This times, in fresh processes, the first call of
one solver program — the apparatus crank drive's autonomous-orbit solve
(``analysis.crank_orbit._general_orbit``: warm start, shooting with its Jacobian,
Floquet multiplier) — two ways, with the persistent compilation cache warm both times:

- ``trace``: ``jax.jit`` of the program, as wingbeat does now (trace, lower, cache read);
- ``load``: the same program exported once with ``jax.export`` and read back from its
  serialised bytes (no tracing; lowering the call and a cache read).

Both run with ``EQX_ON_ERROR=nan``, as the console script does (a program holding
equinox's host callbacks can be neither cached nor exported). The model's arrays are the
exported program's arguments; its static structure is closed over, so a store keyed on
that structure is what a real implementation needs. Run:

    (flatbuffers, which jax.export's serialisation needs, is a wingbeat dependency since the store)
    python benchmarks/exported_programs.py [--rounds 2]

Prints each process's wall time for the first and the second call and checks that the
two ways give the same result, bit for bit.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import equinox as eqx, jax
jax.config.update("jax_compilation_cache_dir", sys.argv[2])
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
from wingbeat.analysis import crank_orbit
from wingbeat.cases import CASES
from wingbeat.design.load import load_design

model = load_design(CASES["apparatus"].design_path).system
dyn, static = eqx.partition(model, eqx.is_array)
leaves, treedef = jax.tree.flatten(dyn)

def program(*leaves):
    m = eqx.combine(jax.tree.unflatten(treedef, leaves), static)
    return crank_orbit._general_orbit(m, 0.0, 1e-9, 1e-9, 3, 40)

mode, blob = sys.argv[1], sys.argv[3]
t1 = time.perf_counter()
if mode == "export":
    exp = jax.export.export(jax.jit(program))(*leaves)
    open(blob, "wb").write(exp.serialize())
    call = exp.call
elif mode == "load":
    call = jax.export.deserialize(bytearray(open(blob, "rb").read())).call
else:
    call = jax.jit(program)
out = jax.block_until_ready(call(*leaves))
t2 = time.perf_counter()
jax.block_until_ready(call(*leaves))
t3 = time.perf_counter()
print(json.dumps({"mode": mode, "setup_s": t1 - t0, "first_call_s": t2 - t1,
                  "second_call_s": t3 - t2, "result": [float(x) for x in out]}))
"""


def _child(mode: str, cache: Path, blob: Path) -> dict:
    env = dict(os.environ, EQX_ON_ERROR="nan")
    proc = subprocess.run([sys.executable, "-c", _CHILD, mode, str(cache), str(blob)],
                          env=env, capture_output=True, text=True, check=True)  # fmt: skip
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2, help="interleaved trace/load rounds")
    args = ap.parse_args(argv)
    try:
        import flatbuffers  # noqa: F401
    except ImportError:
        print("exported_programs: jax.export needs flatbuffers: pip install flatbuffers")
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        cache, blob = Path(tmp) / "cache", Path(tmp) / "orbit.jax"
        rows = [_child("trace", cache, blob), _child("export", cache, blob)]  # fill both
        for _ in range(args.rounds):
            rows += [_child("trace", cache, blob), _child("load", cache, blob)]
        size = blob.stat().st_size
    for r in rows:
        print(f"{r['mode']:>6}: setup {r['setup_s']:.2f} s, first call {r['first_call_s']:.2f} s, "
              f"second call {r['second_call_s'] * 1e3:.1f} ms")  # fmt: skip
    same = all(r["result"] == rows[0]["result"] for r in rows)
    print(f"serialised program: {size / 1e3:.0f} kB; same result in every process: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
