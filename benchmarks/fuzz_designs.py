"""Design-file fuzzer (issue 19): mutate every bundled design and check that reading and
validating it either succeeds or raises a one-line :class:`~wingbeat.errors.WingbeatError`.

    python benchmarks/fuzz_designs.py --count 2000 --seed 1 --out fuzz-out [--timeout 10]
        [--cases apparatus drag_parity ...]

The mutants come from tests/unit/design_fuzzing.py (shared with the bounded fuzz test
tests/unit/test_fuzz_designs.py; this script puts tests/unit on ``sys.path``); the i-th
file depends only on ``--seed`` and i. Each file goes through ``read_toml`` +
``validate`` (what ``wingbeat check FILE`` runs) in one persistent worker subprocess, so
JAX is imported once. A file that takes longer than ``--timeout`` seconds is a hang:
the worker (which dumps its stack just before the timeout) is killed and restarted.

Outcomes:

- ``ok``: the design validates;
- ``input-error``: a WingbeatError, whose message must be one line and name a key (or the
  file); those that do not are listed;
- ``traceback``: any other exception (type, message, last frames; the file is saved);
- ``hang``: no answer within the timeout (stack at the timeout; the file is saved);
- ``crash``: the worker died (e.g. out of memory; the file is saved).

Tracebacks, hangs and crashes are grouped into classes by exception type and innermost
wingbeat frame, each with its smallest reproducer. Writes DIR/summary.json,
DIR/results.jsonl (one line per file) and DIR/files/ (the failing files).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import select
import signal
import subprocess
import sys
import time
import traceback
from collections import Counter, defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "tests" / "unit"))

import design_fuzzing  # noqa: E402  (tests/unit, see the module docstring)

MEMORY_LIMIT = 6 * 2**30
"""Address-space limit of the worker [bytes]: an exponent tower must not take the machine."""


# ----------------------------------------------------------------------------------------
# worker (one process, JAX imported once)
# ----------------------------------------------------------------------------------------
def _frames(tb) -> list[str]:
    return [f"{_rel(f.filename)}:{f.lineno} {f.name}" for f in traceback.extract_tb(tb)]


def _rel(filename: str) -> str:
    i = filename.find("/wingbeat/")
    if i >= 0:
        return filename[i + 1 :]
    return "/".join(Path(filename).parts[-2:])


def innermost_wingbeat(frames: list[str]) -> str:
    """The innermost frame in wingbeat's own code (or the innermost frame at all)."""
    own = [f for f in frames if f.startswith("wingbeat/")]
    return (own or frames or ["<no frame>"])[-1]


def _names_key(msg: str, source: str, data, key: str | None = None) -> bool:
    """Does the one-line message name the file or a key of the design at its start?
    (``key``: a DesignError's own key, which may hold any character.)"""
    if msg.startswith(source):
        return True
    if key is not None:
        return bool(key.strip()) and key != "<root>" and msg.startswith(key + ": ")
    m = re.match(r"^([^\s:]+)(?: \([^)]*\))?: ", msg)
    if not m or m.group(1) == "<root>":
        return False
    top = re.split(r"[.\[]", m.group(1), maxsplit=1)[0]
    return bool(top) and (not isinstance(data, dict) or top in data or top in _TOP_KEYS)


_TOP_KEYS: set[str] = set()


def check_file(path: str) -> dict:
    """Read and validate one design file, as ``wingbeat check`` does; the outcome."""
    from wingbeat.design.load import validate
    from wingbeat.errors import DesignError, WingbeatError
    from wingbeat.toml_file import read_toml

    data = None
    try:
        data = read_toml(path)
        validate(data, source=path)
        return {"outcome": "ok"}
    except WingbeatError as exc:
        msg = str(exc)
        out = {"outcome": "input-error", "type": type(exc).__name__, "message": msg[:2000],
               "message_chars": len(msg), "one_line": "\n" not in msg and "\r" not in msg,
               "names_key": _names_key(msg, path, data,
                                       exc.key if isinstance(exc, DesignError) else None)}  # fmt: skip
        if isinstance(exc, DesignError):
            out["key"] = exc.key
        return out
    except BaseException as exc:  # noqa: BLE001  (everything else is the bug being looked for)
        if isinstance(exc, KeyboardInterrupt | SystemExit):
            raise
        frames = _frames(exc.__traceback__)
        return {"outcome": "traceback", "type": type(exc).__name__,
                "message": str(exc)[:500].replace("\n", " | "), "frames": frames[-8:],
                "innermost": innermost_wingbeat(frames)}  # fmt: skip


def worker(stack_file: str) -> None:
    """Answer one JSON line per path read on stdin (``{"path", "timeout"}``)."""
    import faulthandler
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # anything the code prints goes to stderr, not into the protocol
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 1000))
    from wingbeat.design import vehicle  # imports JAX once

    _TOP_KEYS.update(vehicle.VehicleDesign.model_fields)
    stack = open(stack_file, "w")  # noqa: SIM115  (kept open for faulthandler)
    proto.write(json.dumps({"ready": True}) + "\n")
    for line in sys.stdin:
        job = json.loads(line)
        stack.seek(0)
        stack.truncate()
        faulthandler.dump_traceback_later(max(job["timeout"] - 0.5, 0.1), file=stack)
        t0 = time.perf_counter()
        try:
            res = check_file(job["path"])
        except MemoryError:
            res = {"outcome": "traceback", "type": "MemoryError", "message": "",
                   "frames": [], "innermost": "<memory>"}  # fmt: skip
        faulthandler.cancel_dump_traceback_later()
        res["seconds"] = time.perf_counter() - t0
        proto.write(json.dumps(res) + "\n")


class Worker:
    """The parent's handle on the worker subprocess."""

    def __init__(self, out: Path):
        self.stack_file = out / "worker-stack.txt"
        self.log = open(out / "worker-stderr.log", "ab")  # noqa: SIM115
        self.proc: subprocess.Popen | None = None
        self.restarts = -1

    def start(self) -> None:
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(
            [str(ROOT / "src"), *filter(None, [env.get("PYTHONPATH")])]
        )
        self.proc = subprocess.Popen(
            [sys.executable, __file__, "--worker", str(self.stack_file)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.log, env=env,
            start_new_session=True, text=True, bufsize=1,
        )  # fmt: skip
        self.restarts += 1
        ready = self._read(120)
        if ready is None or not ready.get("ready"):
            raise RuntimeError(f"worker did not start (see {self.log.name})")

    def _read(self, timeout: float) -> dict | None:
        r, _, _ = select.select([self.proc.stdout], [], [], timeout)
        if not r:
            return None
        line = self.proc.stdout.readline()
        return json.loads(line) if line else {"outcome": "crash"}

    def kill(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
        self.proc = None

    def run(self, path: str, timeout: float) -> dict:
        if self.proc is None:
            self.start()
        t0 = time.perf_counter()
        self.proc.stdin.write(json.dumps({"path": path, "timeout": timeout}) + "\n")
        self.proc.stdin.flush()
        res = self._read(timeout)
        if res is None or res.get("outcome") == "crash":
            outcome = "hang" if res is None else "crash"
            self.kill()
            code = None if outcome == "hang" else "died"
            stack = self.stack_file.read_text(errors="replace") if self.stack_file.exists() else ""
            frames = [f"{_rel(m[0])}:{m[1]} {m[2]}" for m in
                      re.findall(r'File "([^"]+)", line (\d+) in (\S+)', stack)]  # fmt: skip
            frames.reverse()  # faulthandler prints the innermost frame first
            res = {"outcome": outcome, "type": outcome if code is None else "worker died",
                   "frames": frames[-8:], "innermost": innermost_wingbeat(frames),
                   "message": f"no answer in {timeout:g} s" if outcome == "hang" else ""}  # fmt: skip
            res["seconds"] = time.perf_counter() - t0
        return res


# ----------------------------------------------------------------------------------------
# the run
# ----------------------------------------------------------------------------------------
def _class_of(res: dict) -> str:
    inner = re.sub(r":\d+ ", " ", res.get("innermost", ""))  # line numbers drift
    return f"{res['outcome']}: {res.get('type')} at {inner}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--count", type=int, default=1000, help="number of mutated files")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--timeout", type=float, default=10.0, help="per-file wall clock [s]")
    p.add_argument("--cases", nargs="*", help="design file stems (default: all bundled)")
    args = p.parse_args(argv)

    designs = design_fuzzing.bundled_designs()
    if args.cases:
        unknown = set(args.cases) - set(designs)
        if unknown:
            p.error(f"unknown design(s) {sorted(unknown)}; bundled: {sorted(designs)}")
        designs = {k: designs[k] for k in args.cases}
    out: Path = args.out
    (out / "files").mkdir(parents=True, exist_ok=True)
    scratch = out / "current.toml"
    w = Worker(out)
    counts: Counter = Counter()
    classes: dict[str, list[dict]] = defaultdict(list)
    unnamed: dict[str, dict] = {}
    multiline: dict[str, dict] = {}
    seconds: list[float] = []
    t_start = time.perf_counter()
    with open(out / "results.jsonl", "w") as results:
        for i, m in enumerate(design_fuzzing.mutants(args.seed, args.count, designs)):
            scratch.write_bytes(m.content)
            res = w.run(str(scratch), args.timeout)
            res.update(index=i, base=m.base, mutation=m.mutation, detail=m.detail,
                       bytes=len(m.content))  # fmt: skip
            counts[res["outcome"]] += 1
            seconds.append(res["seconds"])
            if res["outcome"] in ("traceback", "hang", "crash"):
                f = out / "files" / f"{i:05d}-{res['outcome']}-{m.base}.toml"
                f.write_bytes(m.content)
                res["file"] = str(f)
                classes[_class_of(res)].append(res)
            elif res["outcome"] == "input-error":
                shape = re.sub(r"\(got .*", "(got …", res["message"])[:120]
                if not res["names_key"]:
                    unnamed.setdefault(shape, res)
                if not res["one_line"]:
                    multiline.setdefault(shape, res)
            results.write(json.dumps(res) + "\n")
            if (i + 1) % 100 == 0:
                print(f"  {i + 1}/{args.count} files, {dict(counts)}", file=sys.stderr)
    w.kill()
    wall = time.perf_counter() - t_start

    summary = {
        "seed": args.seed,
        "count": args.count,
        "timeout_s": args.timeout,
        "designs": sorted(designs),
        "wall_s": round(wall, 1),
        "per_file_s": {
            "mean": round(sum(seconds) / max(len(seconds), 1), 4),
            "median": round(sorted(seconds)[len(seconds) // 2], 4) if seconds else None,
            "max": round(max(seconds), 3) if seconds else None,
        },
        "worker_restarts": w.restarts,
        "outcomes": dict(counts),
        "classes": [
            {
                "class": name,
                "count": len(rs),
                "reproducer": min(rs, key=lambda r: r["bytes"])["file"],
                "base": min(rs, key=lambda r: r["bytes"])["base"],
                "detail": min(rs, key=lambda r: r["bytes"])["detail"],
                "message": min(rs, key=lambda r: r["bytes"]).get("message", ""),
                "frames": min(rs, key=lambda r: r["bytes"]).get("frames", []),
            }
            for name, rs in sorted(classes.items(), key=lambda kv: -len(kv[1]))
        ],
        "messages_not_naming_a_key": [
            {"message": r["message"][:300], "base": r["base"], "detail": r["detail"]}
            for r in unnamed.values()
        ],
        "multi_line_messages": [
            {"message": r["message"][:300], "base": r["base"], "detail": r["detail"]}
            for r in multiline.values()
        ],
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    _print_summary(summary)
    return 1 if any(k in counts for k in ("traceback", "hang", "crash")) else 0


def _print_summary(s: dict) -> None:
    pf = s["per_file_s"]
    print(f"\n{s['count']} files from {', '.join(s['designs'])} (seed {s['seed']}), "
          f"{s['wall_s']} s wall, per file mean {pf['mean']} s, max {pf['max']} s, "
          f"{s['worker_restarts']} worker restarts")  # fmt: skip
    print("\n| outcome | files |\n|---|---|")
    for k in ("ok", "input-error", "traceback", "hang", "crash"):
        print(f"| {k} | {s['outcomes'].get(k, 0)} |")
    if s["classes"]:
        print("\n| class | count | reproducer | mutation |\n|---|---|---|---|")
        for c in s["classes"]:
            print(f"| {c['class']} | {c['count']} | {c['reproducer']} | {c['detail'][:160]} |")
    for title, key in (("messages that do not name a key", "messages_not_naming_a_key"),
                       ("multi-line messages", "multi_line_messages")):  # fmt: skip
        if s[key]:
            print(f"\n{title}:")
            for r in s[key]:
                print(f"  {r['message'][:160]}  [{r['base']}: {r['detail'][:100]}]")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--worker":
        worker(sys.argv[2])
    else:
        sys.exit(main())
