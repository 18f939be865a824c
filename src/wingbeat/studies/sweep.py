"""Parameter sweeps over design-file keys: grids and Monte Carlo, batched, chunked, resumable.

A sweep takes a design (the parsed TOML table), a :class:`SweepSpec` — grid axes
``KEY=START:STOP:N`` or random samples ``KEY=normal(MEAN, STD)`` /
``KEY=uniform(LOW, HIGH)`` with a seed — and evaluates every point:

1. the point's values are written into a copy of the design table at their dotted
   keys (as unit strings, exactly as a user would write them) and the copy is
   validated like any design file, so units and ranges are checked per point;
2. the design's *point protocol* (:func:`point_protocol`) builds the numerical
   model, and the points of a chunk are solved by
   :func:`~wingbeat.studies.steady.steady_states` — on the CasADi engine where the
   structure is ported (one set of equations, each point's numbers its parameters),
   else :func:`~wingbeat.analysis.periodic.periodic_steady_state_batch` (one compiled,
   ``vmap``-batched solve) — or, for autonomous models with their own orbit solver
   (crank drives), by the protocol's batched ``evaluate``;
3. the protocol's metrics (jittable, SI) are evaluated on each steady period.

A point that fails — invalid at that value (e.g. a linkage that cannot assemble) or
numerically (no convergence) — gets NaN metrics and its reason in ``reason``; the
sweep goes on. Results are an :class:`xarray.Dataset` whose dimensions are the swept
keys (or ``sample``), with the metrics as variables and the design, the spec and the
versions as attributes.

Storage (:func:`run_sweep`). Each finished chunk is written to ``OUT.nc.parts/`` as an
``.npz`` file (tmp file + ``os.replace``: a chunk is either there or not), and its
SHA-256 is recorded in the sweep's manifest ``OUT.nc.parts/sweep.json`` (the sweep's
fingerprint, the warm-start state and the chunks' checksums; also replaced atomically).
An interrupted sweep rerun with the same arguments continues where it stopped — no
point lost or repeated. Before anything is computed every stored chunk is verified: a
chunk that is missing from the manifest, unreadable, empty, truncated, edited (checksum
mismatch) or of the wrong arrays or shape is reported in one line (the ``warn``
callback) and computed again; with ``strict`` the sweep refuses instead (a
:class:`~wingbeat.errors.DesignError` naming the chunk file). An unreadable manifest
makes every chunk unverifiable: all are computed again (``strict``: refused). Stray
``.tmp`` files are removed.

At the end ``OUT.nc`` is assembled (again via a tmp file) with the sweep's fingerprint as
its ``sweep_fingerprint`` attribute. A finished ``OUT.nc`` — or any other file there —
is never replaced by a different sweep without ``overwrite``; rerunning the identical
finished sweep computes nothing and returns the stored result. A lock file
``OUT.nc.lock`` (pid, host, time; created exclusively) keeps two sweeps from writing the
same target at once; a lock left by a dead process on this host is taken over. The
result path (``.nc``, not a directory, in a writable folder) is checked before anything
is computed or written. Chunks can be evaluated in this process or on a Dask cluster
(``client``); the result is the same.
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import math
import os
import re
import shutil
import socket
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from wingbeat.design.values import apply_values
from wingbeat.errors import AssemblyError, DesignError, WingbeatError
from wingbeat.quantities import annotate
from wingbeat.studies.point import PointProtocol
from wingbeat.units import convert, split_quantity, to_si

__all__ = [
    "GridAxis",
    "PointProtocol",
    "SampleParameter",
    "SweepSpec",
    "check_out",
    "evaluate_chunk",
    "nominal_start",
    "parse_grid",
    "parse_sample",
    "point_protocol",
    "run_sweep",
]

DEFAULT_CHUNK = 32


# ----------------------------------------------------------------------------------------
# specification
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GridAxis:
    """One grid dimension: ``n`` evenly spaced values of ``key`` from ``start`` to ``stop``.

    ``unit`` is the unit of ``start`` (values are written into the design in it; "" for
    a bare number).
    """

    key: str
    start: float
    stop: float
    n: int
    unit: str

    @property
    def values(self) -> np.ndarray:
        """Values in ``unit``."""
        return np.linspace(self.start, self.stop, self.n)


@dataclass(frozen=True)
class SampleParameter:
    """A randomly sampled key: ``dist`` "normal" (a = mean, b = std) or "uniform" (a, b = bounds)."""

    key: str
    dist: str
    a: float
    b: float
    unit: str


@dataclass(frozen=True)
class SweepSpec:
    """What to vary: grid ``axes`` or random ``samples`` (``n_samples`` draws, ``seed``).

    ``transient_periods`` overrides the design's ``[solver] transient_periods`` for the
    points (the design's value then serves as the Newton fallback). ``warm_start``
    starts every point from the nominal design's periodic state instead of from rest:
    for Monte Carlo around a design, a short transient then suffices.
    """

    axes: tuple[GridAxis, ...] = ()
    samples: tuple[SampleParameter, ...] = ()
    n_samples: int = 0
    seed: int = 0
    metrics: tuple[str, ...] = ()
    chunk: int = DEFAULT_CHUNK
    transient_periods: int | None = None
    warm_start: bool = False

    def __post_init__(self):
        if bool(self.axes) == bool(self.samples):
            raise DesignError(
                "--vary/--sample", None, "give grid axes (--vary) or samples (--sample), "
                "not both and not neither",
            )  # fmt: skip
        if self.samples and self.n_samples < 1:
            raise DesignError("--samples", self.n_samples, "must be at least 1")
        keys = [a.key for a in self.axes] + [s.key for s in self.samples]
        if len(set(keys)) != len(keys):
            raise DesignError("--vary/--sample", keys, "a key is given twice")
        if self.chunk < 1:
            raise DesignError("--chunk", self.chunk, "must be at least 1")
        if self.transient_periods is not None and not 1 <= self.transient_periods <= 2000:
            raise DesignError(
                "--transient", self.transient_periods, "must be a whole number of periods",
                "1 to 2000",
            )  # fmt: skip

    @property
    def keys(self) -> tuple[str, ...]:
        """The varied keys, in order."""
        return tuple(a.key for a in self.axes) + tuple(s.key for s in self.samples)

    @property
    def shape(self) -> tuple[int, ...]:
        """Result shape: grid axis lengths, or ``(n_samples,)``."""
        return tuple(a.n for a in self.axes) if self.axes else (self.n_samples,)

    @property
    def n_points(self) -> int:
        """Number of points."""
        return int(np.prod(self.shape))

    def point_values(self) -> np.ndarray:
        """Every point's values, shape (n_points, n_keys), in each key's unit."""
        if self.axes:
            grids = np.meshgrid(*[a.values for a in self.axes], indexing="ij")
            return np.stack([g.ravel() for g in grids], axis=-1)
        rng = np.random.default_rng(self.seed)
        cols = []
        for s in self.samples:
            if s.dist == "normal":
                cols.append(rng.normal(s.a, s.b, self.n_samples))
            else:
                cols.append(rng.uniform(s.a, s.b, self.n_samples))
        return np.stack(cols, axis=-1)

    def units(self) -> tuple[str, ...]:
        """Unit of each key's values."""
        return tuple(a.unit for a in self.axes) + tuple(s.unit for s in self.samples)

    def fingerprint(self, design: dict) -> str:
        """Hash of the spec and the design: partial results are reused only if equal."""
        spec = asdict(self)
        # options added later are hashed only when set, so older partial sweeps still resume
        for key, default in (("transient_periods", None), ("warm_start", False)):
            if spec[key] == default:
                del spec[key]
        blob = json.dumps({"spec": spec, "design": design}, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


_KEY = re.compile(r"^[A-Za-z_][\w-]*(\.[\w-]+)*$")


def _key(text: str, what: str) -> tuple[str, str]:
    if "=" not in text:
        raise DesignError(what, text, "expected KEY=VALUE", f"e.g. {_EXAMPLES[what]}")
    key, rest = (p.strip() for p in text.split("=", 1))
    if not _KEY.match(key):
        raise DesignError(
            what, text, f"{key!r} is not a dotted design-file key", "e.g. drive.frequency"
        )
    return key, rest


_EXAMPLES = {
    "--vary": '"drive.frequency=20 Hz:40 Hz:21"',
    "--sample": '"wings.mass=normal(0.6 mg, 0.03 mg)"',
}


def parse_grid(text: str) -> GridAxis:
    """``"drive.frequency=20 Hz:40 Hz:21"`` -> :class:`GridAxis` (DesignError if malformed)."""
    key, rest = _key(text, "--vary")
    parts = rest.split(":")
    if len(parts) != 3:
        raise DesignError(
            "--vary", text, "expected KEY=START:STOP:N", f"e.g. {_EXAMPLES['--vary']}"
        )
    start, unit = split_quantity(parts[0], key)
    stop_v, stop_u = split_quantity(parts[1], key)
    stop = convert(stop_v, stop_u, unit, key)
    try:
        n = int(parts[2])
    except ValueError:
        n = -1
    if n < 1 or str(n) != parts[2].strip():
        raise DesignError("--vary", text, f"N = {parts[2].strip()!r} is not a whole number >= 1")
    if n > 1 and start == stop:
        raise DesignError("--vary", text, "START equals STOP with N > 1")
    return GridAxis(key, start, stop, n, unit)


def parse_sample(text: str) -> SampleParameter:
    """``"wings.mass=normal(0.6 mg, 0.03 mg)"`` or ``uniform(LOW, HIGH)`` -> :class:`SampleParameter`."""
    key, rest = _key(text, "--sample")
    m = re.fullmatch(r"(normal|uniform)\((.+),(.+)\)", rest.strip())
    if not m:
        raise DesignError(
            "--sample", text, "expected normal(MEAN, STD) or uniform(LOW, HIGH)",
            f"e.g. {_EXAMPLES['--sample']}",
        )  # fmt: skip
    dist = m.group(1)
    a, unit = split_quantity(m.group(2), key)
    bv, bu = split_quantity(m.group(3), key)
    b = convert(bv, bu, unit, key)
    if dist == "normal" and not b > 0:
        raise DesignError("--sample", text, "the standard deviation must be > 0")
    if dist == "uniform" and not b > a:
        raise DesignError("--sample", text, "uniform(LOW, HIGH) needs HIGH > LOW")
    return SampleParameter(key, dist, a, b, unit)


# ----------------------------------------------------------------------------------------
# points
# ----------------------------------------------------------------------------------------
def point_protocol(design: dict) -> PointProtocol:
    """The :class:`PointProtocol` of a parsed design table:
    :func:`wingbeat.studies.vehicle.sweep_point` of the validated nominal design (e.g.
    the crank solver for a crank drive). Raises the design's own errors if it is invalid.
    """
    from wingbeat.design.load import validate
    from wingbeat.studies.vehicle import sweep_point

    return sweep_point(validate(design, "<sweep nominal>"))


def _solver_kwargs(proto: PointProtocol, resolved, spec: SweepSpec) -> dict:
    kw = dict(proto.solver(resolved))
    if spec.transient_periods is not None:
        # the design's own transient becomes the fallback when Newton fails
        kw["fallback_periods"] = kw["transient_periods"]
        kw["transient_periods"] = spec.transient_periods
    return kw


def nominal_start(design: dict, spec: SweepSpec) -> list[float]:
    """Start state [SI] of the nominal design's periodic orbit (for ``warm_start``).

    Solved with the design's full transient, as a batch of the sweep's chunk size with
    the same step bound (so it shares the chunks' compilation). Raises ``DesignError``
    if it does not converge.
    """
    design = swept_design(design)
    from wingbeat.design.load import validate
    from wingbeat.studies.steady import engine_equations, steady_states

    proto = point_protocol(design)
    resolved = validate(design, "<sweep nominal>")
    model = proto.build(resolved)
    kw = _solver_kwargs(proto, resolved, spec)
    # the design's full transient; the swapped fallback keeps the chunks' step bound
    # (max of the two), so this solve shares their compilation
    kw["transient_periods"], kw["fallback_periods"] = (
        kw.get("fallback_periods", kw["transient_periods"]),
        kw["transient_periods"],
    )
    # on JAX a batch of the chunk size (it shares the chunks' compilation); the engine
    # solves one
    batch = [model] if engine_equations(model) is not None else [model] * spec.chunk
    sol = steady_states(batch, proto.y_guess(model), **kw)[0]
    if not sol.success:
        raise DesignError(
            "--warm-start", True, f"the nominal design has no steady state ({sol.message})",
            "run without --warm-start",
        )  # fmt: skip
    return [float(x) for x in sol.state[0]]


def evaluate_chunk(
    design: dict, spec: SweepSpec, start: int, stop: int, y_start: list | None = None
) -> dict:
    """Evaluate points ``start … stop−1`` of a sweep (in this process; also a Dask task).

    ``y_start`` (state at t = 0 [SI]) replaces the point protocol's start from rest
    (``warm_start``). Returns a dict of arrays: one (n,) float array per metric,
    ``success`` (n,) bool and ``reason`` (n,) str.
    """
    import jax.numpy as jnp

    from wingbeat.analysis.periodic import stack_models
    from wingbeat.design.load import validate
    from wingbeat.studies.steady import engine_equations, steady_states

    values = spec.point_values()[start:stop]
    n = len(values)
    proto = point_protocol(design)
    names = list(spec.metrics or proto.units)
    out = {k: np.full(n, np.nan) for k in names}
    out["success"] = np.zeros(n, bool)
    out["reason"] = np.array([""] * n, dtype=object)
    models, idx, solver = [], [], None
    for i, v in enumerate(values):
        try:
            resolved = validate(apply_values(design, spec.keys, v, spec.units()), "<sweep point>")
            models.append(proto.build(resolved))
            solver = solver or _solver_kwargs(proto, resolved, spec)
            idx.append(i)
        except WingbeatError as err:
            out["reason"][i] = f"invalid design: {err}"
    if models:
        # pad to the chunk size so every chunk shares one compilation
        pad = models + [models[0]] * max(spec.chunk - len(models), 0)
        dyn, static = stack_models(pad)
        if proto.evaluate is not None:
            m, ok = proto.evaluate(dyn, static)
            ok, m = np.asarray(ok), {k: np.asarray(v) for k, v in m.items()}
            results = [
                (bool(ok[j]), proto.failure, {k: float(v[j]) for k, v in m.items()})
                for j in range(len(idx))
            ]
        else:
            y0 = proto.y_guess(models[0]) if y_start is None else jnp.asarray(y_start)
            # the engine solves the points themselves; JAX's batch the padded chunk
            on_engine = engine_equations(models[0]) is not None
            sols = steady_states(models if on_engine else pad, y0, **solver)
            sols = sols + [sols[0]] * (len(pad) - len(sols))
            ts = jnp.stack([jnp.asarray(s.time) for s in sols])
            ys = jnp.stack([jnp.asarray(s.state) for s in sols])
            m = _metrics(proto.metrics, dyn, static, ts, ys)
            results = []
            for j in range(len(idx)):
                vals = {k: float(np.asarray(m[k])[j]) for k in names if k in m}
                vals["max_floquet_multiplier"] = sols[j].max_multiplier
                results.append((sols[j].success, sols[j].message, vals))
        for (success, message, vals), i in zip(results, idx, strict=True):
            if not success:
                out["reason"][i] = message
                continue
            if not all(math.isfinite(vals[k]) for k in names):
                out["reason"][i] = "non-finite metric"
                continue
            for k in names:
                out[k][i] = vals[k]
            out["success"][i] = True
    return out


@functools.lru_cache(maxsize=1)
def _batched_metrics():
    """The compiled, vmapped metrics evaluator (built on first use: no JAX at import)."""
    import equinox as eqx
    import jax

    @eqx.filter_jit
    def batched(fn, dyn, static, ts, ys):
        return jax.vmap(lambda d, t, y: fn(eqx.combine(d, static), t, y))(dyn, ts, ys)

    return batched


def _metrics(fn, dyn, static, ts, ys):
    return _batched_metrics()(fn, dyn, static, ts, ys)


# ----------------------------------------------------------------------------------------
# running and storing
# ----------------------------------------------------------------------------------------
def _check_metrics(spec: SweepSpec, proto: PointProtocol) -> None:
    unknown = [m for m in spec.metrics if m not in proto.units]
    if unknown:
        raise DesignError(
            "--metric", unknown[0], "unknown metric", "one of " + ", ".join(proto.units)
        )


def check_sweep(design: dict, spec: SweepSpec) -> None:
    """Validate the spec against the design before anything runs (raises DesignError).

    The first and last points must be valid designs: a wrong key or unit fails here,
    with the key named, and nothing is computed or written. Their models must have the
    design's structure (a swept count or strip number would change array shapes).
    """
    design = swept_design(design)
    from wingbeat.design.load import validate

    proto = point_protocol(design)
    _check_metrics(spec, proto)
    if proto.evaluate is not None:
        for opt, value in (
            ("--transient", spec.transient_periods),
            ("--warm-start", spec.warm_start),
        ):
            if value is not None and value is not False:
                raise DesignError(
                    opt, value,
                    "does not apply to crank drives (their orbit solver warms up on its own)",
                    "leave it out",
                )  # fmt: skip
    if spec.axes:  # both grid corners: a wrong key, unit or range fails here
        probes = spec.point_values()[[0, -1]]
    else:  # the distributions' centres (a tail draw may be invalid: that point fails)
        probes = [[s.a if s.dist == "normal" else 0.5 * (s.a + s.b) for s in spec.samples]]
    models = []
    for v in [None, *probes]:  # the design itself, then the probes
        try:
            data = design if v is None else apply_values(design, spec.keys, v, spec.units())
            models.append(proto.build(validate(data, "<sweep>")))
        except AssemblyError:
            pass  # impossible geometry at some points is a result (NaN + reason), not bad input
    from wingbeat.analysis.periodic import stack_models

    try:  # the points of a chunk share one compiled solve: the structure must not change
        if len(models) > 1:
            stack_models(models)
    except ValueError as err:
        raise DesignError(
            "--vary/--sample", ", ".join(spec.keys),
            f"changes the model's structure ({err})",
            "continuous parameters (not counts, strip numbers or choices)",
        ) from None  # fmt: skip


def swept_design(design: dict) -> dict:
    """The design a sweep varies: the file's own tables, without its ``[variants.*]`` and
    ``[studies.*]`` (trials and studies of the design, not part of a sweep point)."""
    return {k: v for k, v in design.items() if k not in ("variants", "studies")}


def _chunks(spec: SweepSpec) -> list[tuple[int, int]]:
    n = spec.n_points
    return [(a, min(a + spec.chunk, n)) for a in range(0, n, spec.chunk)]


def run_sweep(
    design: dict,
    spec: SweepSpec,
    out: str | Path,
    source: str = "<design>",
    client=None,
    progress: Callable | None = None,
    stop_after: int | None = None,
    overwrite: bool = False,
    strict: bool = False,
    warn: Callable[[str], None] | None = None,
) -> xr.Dataset | None:
    """Run (or resume) a sweep and write ``out`` (netCDF).

    Parameters
    ----------
    design : dict
        The parsed design table (TOML).
    spec : SweepSpec
    out : path
        Result file, ending in ``.nc``. Finished chunks are kept in ``out + ".parts/"``
        (with their checksums in its ``sweep.json``) until the sweep is complete;
        rerunning the same sweep verifies them and continues from them. ``out + ".lock"``
        exists while the sweep runs.
    source : str
        Where the design came from (stored as an attribute).
    client : dask.distributed.Client, optional
        Evaluate chunks on this cluster instead of in this process.
    progress : callable(done_points, total_points), optional
        First called once every check has passed and the stored chunks are verified,
        before the first new chunk is computed.
    stop_after : int, optional
        Stop after this many new chunks (returns None): for tests of resumption.
    overwrite : bool
        Replace whatever ``out`` holds (another sweep's result, any other file, or the
        same sweep's finished result: it is computed again) and discard partial results
        of a different sweep in ``out.parts/``. Without it these are refused.
    strict : bool
        Refuse (DesignError naming the file) to resume from a stored chunk or manifest
        that fails verification, instead of computing it again.
    warn : callable(message), optional
        Receives a one-line message for each stored chunk (or manifest) that failed
        verification and is computed again; default :func:`warnings.warn`
        (RuntimeWarning).

    Returns
    -------
    xarray.Dataset or None (stopped early)
        If ``out`` already holds this very sweep's result (same fingerprint) and
        ``overwrite`` is false, nothing is computed and that result is returned.

    Raises
    ------
    DesignError
        Before anything is computed or written: bad spec, bad ``out`` path (not ``.nc``,
        a directory, folder not writable), ``out`` holding something else, another sweep
        holding the lock, partial results of a different sweep, or (``strict``) a stored
        chunk that fails verification.
    """
    design = swept_design(design)
    check_sweep(design, spec)
    out = Path(out)
    _check_path(out)
    fp = spec.fingerprint(design)
    say_warn = warn or (lambda msg: warnings.warn(msg, RuntimeWarning, stacklevel=3))
    out.parent.mkdir(parents=True, exist_ok=True)
    with _locked(out):
        if _finished(out, fp, overwrite):
            return xr.load_dataset(out, engine="h5netcdf")
        parts = _parts_dir(out)
        info = _resume(design, spec, parts, fp, overwrite, strict, say_warn)
        return _compute(design, spec, out, parts, info, source, client, progress, stop_after)


def _compute(design, spec, out, parts, info, source, client, progress, stop_after):
    # solved once and kept with the parts, so a resumed sweep starts from the same state
    y_start = info.get("warm_start") if spec.warm_start else None
    chunks = _chunks(spec)
    todo = [c for c in chunks if _part_name(c) not in info["chunks"]]
    done_pts = spec.n_points - sum(b - a for a, b in todo)
    say = progress or (lambda done, total: None)
    say(done_pts, spec.n_points)
    new = 0

    def store(c, res):
        arrays = {k: np.asarray(v, dtype=str if k == "reason" else None) for k, v in res.items()}
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        data = buf.getvalue()
        name = _part_name(c)
        tmp = parts / (name + ".tmp")
        tmp.write_bytes(data)
        os.replace(tmp, parts / name)  # atomic: a chunk is either there or not
        # recorded after the chunk: a chunk missing from the manifest is recomputed
        info["chunks"][name] = hashlib.sha256(data).hexdigest()
        _write_manifest(parts, info)

    if client is None:
        for c in todo:
            if stop_after is not None and new >= stop_after:
                return None
            store(c, evaluate_chunk(design, spec, *c, y_start=y_start))
            new += 1
            done_pts += c[1] - c[0]
            say(done_pts, spec.n_points)
    else:
        from distributed import as_completed

        futures = {
            client.submit(evaluate_chunk, design, spec, *c, y_start=y_start, pure=False): c
            for c in todo
        }
        for fut in as_completed(futures, loop=client.loop):  # not a default client
            c = futures[fut]
            store(c, fut.result())
            new += 1
            done_pts += c[1] - c[0]
            say(done_pts, spec.n_points)
            if stop_after is not None and new >= stop_after:
                for f in futures:
                    f.cancel()
                return None
    ds = _assemble(design, spec, parts, chunks, source)
    ds.attrs["sweep_fingerprint"] = info["fingerprint"]
    tmp = out.with_name(out.name + ".tmp")
    try:
        ds.to_netcdf(tmp, engine="h5netcdf")
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    shutil.rmtree(parts, ignore_errors=True)
    return ds


def _part_name(c) -> str:
    return f"chunk_{c[0]:09d}_{c[1]:09d}.npz"


def _parts_dir(out: Path) -> Path:
    return Path(str(out) + ".parts")


_MANIFEST = "sweep.json"
_REPLACE = "choose another --out, or --overwrite to replace it"


def check_out(design: dict, spec: SweepSpec, out: str | Path, overwrite: bool = False) -> bool:
    """Check the result path of a sweep before anything runs (raises DesignError).

    ``out`` must end in ``.nc`` and not be a directory, and the nearest existing folder
    above it must be writable. An existing ``out`` must be this sweep's finished result
    (returns True: rerunning computes nothing), unless ``overwrite`` (returns False).
    Nothing is written. :func:`run_sweep` makes the same checks (under its lock).
    """
    out = Path(out)
    _check_path(out)
    return _finished(out, spec.fingerprint(swept_design(design)), overwrite)


def _check_path(out: Path) -> None:
    if out.suffix != ".nc":
        raise DesignError("--out", str(out), "must end in .nc", "e.g. map.nc")
    if out.is_dir():
        raise DesignError("--out", str(out), "is a directory", "give a file name ending in .nc")
    parts = _parts_dir(out)
    if parts.exists() and not parts.is_dir():
        raise DesignError("--out", str(out), f"{parts} exists and is not a folder",
                          "remove it or choose another --out")  # fmt: skip
    folder = out.parent
    while not folder.exists() and folder != folder.parent:  # the folders to create
        folder = folder.parent
    if not folder.is_dir():
        raise DesignError("--out", str(out), f"{folder} is not a folder", "choose another --out")
    for d in (folder, parts):
        if d.is_dir() and not os.access(d, os.W_OK | os.X_OK):
            raise DesignError("--out", str(out), f"the folder {d} is not writable",
                              "choose another --out")  # fmt: skip


def _finished(out: Path, fp: str, overwrite: bool) -> bool:
    """True if ``out`` holds the result of the sweep with fingerprint ``fp``."""
    if overwrite or not out.exists():
        return False
    found = _result_fingerprint(out)
    if found is None:
        raise DesignError("--out", str(out), "exists and is not a wingbeat sweep result", _REPLACE)
    if found != fp:
        raise DesignError("--out", str(out), "holds the result of a different sweep", _REPLACE)
    return True


def _result_fingerprint(path: Path) -> str | None:
    """The ``sweep_fingerprint`` of a sweep result; "" for a sweep result without one
    (an older wingbeat's); None if the file is not a sweep result."""
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            attrs = dict(ds.attrs)
    except Exception:  # not netCDF, unreadable, ...: not a sweep result
        return None
    if "sweep_spec_json" not in attrs:
        return None
    return str(attrs.get("sweep_fingerprint", ""))


def _write_manifest(parts: Path, info: dict) -> None:
    tmp = parts / (_MANIFEST + ".tmp")
    tmp.write_text(json.dumps(info))
    os.replace(tmp, parts / _MANIFEST)


def _read_manifest(parts: Path) -> dict | None:
    """The parsed manifest, or None if it is missing, unreadable or malformed."""
    try:
        info = json.loads((parts / _MANIFEST).read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(info, dict) or not isinstance(info.get("fingerprint"), str):
        return None
    chunks = info.setdefault("chunks", {})  # none recorded: every chunk is unverified
    if not isinstance(chunks, dict) or not all(isinstance(v, str) for v in chunks.values()):
        return None
    return info


def _resume(design, spec, parts: Path, fp, overwrite, strict, warn) -> dict:
    """The manifest to continue from, with only the stored chunks that pass verification
    (the others removed, after one ``warn`` line each); a fresh one if there is none."""
    if parts.is_dir():
        info = _read_manifest(parts)
        if info is None:
            if strict:
                raise DesignError("--strict-resume", str(parts / _MANIFEST),
                                  "the sweep's manifest is missing or unreadable, so its "
                                  "chunks cannot be verified", f"remove the folder {parts}")  # fmt: skip
            warn(f"{parts / _MANIFEST}: missing or unreadable; every chunk is computed again")
            shutil.rmtree(parts)
        elif info["fingerprint"] != fp:
            if not overwrite:
                raise DesignError(
                    "--out", str(parts.with_suffix("")), f"{parts} holds partial results of a "
                    "different sweep", "remove that folder, choose another --out, or --overwrite",
                )  # fmt: skip
            warn(f"{parts}: partial results of a different sweep discarded (--overwrite)")
            shutil.rmtree(parts)
        else:
            _verify(spec, design, parts, info, strict, warn)
            _write_manifest(parts, info)
            return info
    info = {"fingerprint": fp, "chunks": {}}
    if spec.warm_start:  # before anything is written: a failure leaves no output
        info["warm_start"] = nominal_start(design, spec)
    parts.mkdir(parents=True)
    _write_manifest(parts, info)
    return info


def _verify(spec, design, parts: Path, info: dict, strict: bool, warn) -> None:
    """Check every file in ``parts`` against the manifest ``info`` (modified in place)."""
    expected = {_part_name(c): c for c in _chunks(spec)}
    names = {*(spec.metrics or point_protocol(design).units), "success", "reason"}
    bad = []
    for f in sorted(parts.iterdir()):
        if f.name == _MANIFEST:
            continue
        if f.name.endswith(".tmp"):  # an interrupted write: never a finished chunk
            f.unlink()
            continue
        if f.name in expected:
            problem = _chunk_problem(f, expected[f.name], names, info["chunks"].get(f.name))
        else:
            problem = "not a chunk of this sweep"
        if problem is not None:
            bad.append((f, problem))
    if strict and bad:
        f, problem = bad[0]
        more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
        raise DesignError("--strict-resume", str(f), f"stored chunk is {problem}{more}",
                          "remove it to compute it again, or resume without --strict-resume")  # fmt: skip
    for f, problem in bad:
        warn(f"{f}: {problem}; computed again")
        _remove(f)
    present = {f.name for f in parts.iterdir()}
    info["chunks"] = {k: v for k, v in info["chunks"].items() if k in expected and k in present}


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink()


def _chunk_problem(path: Path, c, names: set, digest: str | None) -> str | None:
    """Why the stored chunk ``c`` at ``path`` cannot be used (None if it can)."""
    if digest is None:
        return "not recorded in the manifest"
    try:
        data = path.read_bytes()
    except OSError as err:
        return f"unreadable ({err.strerror or err})"
    if not data:
        return "empty (0 bytes)"
    if hashlib.sha256(data).hexdigest() != digest:
        return "not the chunk that was stored (checksum mismatch: truncated or modified)"
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except Exception:  # any failure to parse: the same verdict
        return "not a readable .npz file"
    if set(arrays) != names:
        return "missing arrays or holding others"
    if any(a.shape != (c[1] - c[0],) for a in arrays.values()):
        return "of the wrong shape"
    return None


_UNREADABLE_LOCK_AGE = 60.0
"""A lock file that cannot be read is stale once it is this old [s] (it is written
within microseconds of being created)."""


@contextmanager
def _locked(out: Path) -> Iterator[None]:
    """Hold ``out + ".lock"`` (created exclusively; JSON pid, host, time) while the body
    runs. A lock held by a live process, by another host, or unreadable and recent is
    refused; one left by a dead process on this host, or unreadable for more than
    :data:`_UNREADABLE_LOCK_AGE` seconds, is stale and taken over."""
    lock = Path(str(out) + ".lock")
    for attempt in (1, 2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            break
        except FileExistsError:
            try:
                text = lock.read_text()
            except OSError:
                text = None
            try:
                holder = json.loads(text)
                pid, host = int(holder["pid"]), str(holder["host"])
            except (ValueError, KeyError, TypeError):
                pid = host = None
            stale = host == socket.gethostname() and not _pid_alive(pid)
            if pid is None:  # empty or garbled: a crash between creating and writing it
                with suppress(OSError):
                    stale = time.time() - lock.stat().st_mtime > _UNREADABLE_LOCK_AGE
            if attempt == 1 and stale:
                with suppress(OSError):
                    if lock.read_text() == text:  # still the stale one
                        lock.unlink()
                continue
            who = f"pid {pid} on {host}" if pid is not None else "unreadable lock"
            raise DesignError(
                "--out", str(out), f"another sweep is writing it ({lock}: {who})",
                "wait for it to finish; remove the lock file if no sweep is running",
            ) from None  # fmt: skip
    with os.fdopen(fd, "w") as fh:
        json.dump({"pid": os.getpid(), "host": socket.gethostname(), "time": time.time()}, fh)
    try:
        yield
    finally:
        lock.unlink(missing_ok=True)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _assemble(design, spec: SweepSpec, parts: Path, chunks, source) -> xr.Dataset:
    import importlib.metadata as md

    proto = point_protocol(design)
    names = list(spec.metrics or proto.units)
    cols = {k: [] for k in [*names, "success", "reason"]}
    for c in chunks:
        with np.load(parts / _part_name(c), allow_pickle=False) as z:
            for k in cols:
                cols[k].append(z[k])
    flat = {k: np.concatenate(v) for k, v in cols.items()}
    shape = spec.shape
    vals = spec.point_values()
    if spec.axes:
        dims = spec.keys
        coords = {}
        for a in spec.axes:
            si, u = zip(*(to_si(v, a.unit) for v in a.values), strict=True)
            coords[a.key] = (
                a.key,
                np.array(si),
                {
                    "units": u[0],
                    "long_name": f"design key {a.key}",
                    "design_unit": a.unit,
                    "design_values": [float(v) for v in a.values],
                },
            )
    else:
        dims = ("sample",)
        coords = {"sample": ("sample", np.arange(spec.n_samples), {"long_name": "sample number"})}
    data_vars = {}
    for k in names:
        data_vars[k] = (dims, flat[k].reshape(shape), {"units": proto.units[k]})
    data_vars["success"] = (dims, flat["success"].astype(np.int8).reshape(shape),
                            {"units": "1", "long_name": "point solved (1) or failed (0)"})  # fmt: skip
    data_vars["reason"] = (dims, flat["reason"].astype(str).reshape(shape),
                           {"long_name": "why the point failed (empty if solved)"})  # fmt: skip
    if spec.samples:
        for j, s in enumerate(spec.samples):
            si, u = zip(*(to_si(v, s.unit) for v in vals[:, j]), strict=True)
            data_vars[s.key] = (
                ("sample",),
                np.array(si),
                {"units": u[0], "long_name": f"design key {s.key}",
                 "distribution": f"{s.dist}({s.a!r}, {s.b!r}) {s.unit}",
                 "design_unit": s.unit, "design_values": [float(v) for v in vals[:, j]]},
            )  # fmt: skip
    versions = {p: md.version(p) for p in ("wingbeat", "jax", "diffrax", "optimistix", "equinox")}
    attrs = {
        "design_name": str((design.get("meta") or {}).get("name", "design")),
        "design_source": source,
        "design_toml_json": json.dumps(design, default=str),
        "sweep_spec_json": json.dumps(asdict(spec), default=str),
        "versions_json": json.dumps(versions),
        "failed_points": int((~flat["success"].astype(bool)).sum()),
    }
    if spec.samples:
        attrs["seed"] = spec.seed
    return annotate(xr.Dataset(data_vars, coords=coords, attrs=attrs))
