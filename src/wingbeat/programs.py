"""Stored programs: a solver's traced program kept on disk, so a later process skips
tracing it.

A warm ``wingbeat run`` reads its compiled executables from JAX's persistent
compilation cache, but JAX traces every program again first to find its cache key, and
tracing a solver through diffrax and optimistix costs seconds (benchmarks/README.md,
"Warm runs and fast commands"). :func:`stored_jit` wraps a function like
:func:`equinox.filter_jit` and, once :func:`enable_store` has been given a folder, keeps
each program it traces there as a :mod:`jax.export` artifact; a later call with the same
program (another process, same code and versions) loads that artifact instead of
tracing, and its XLA compilation comes from the persistent cache as before.

The store changes how fast a result comes, never the result: a loaded program is the
program the function traced, and the tests check bit-identical results. A program is
found again only for the same

- function (module and qualified name) and wingbeat source (a hash of every module),
- static arguments (everything that is not an array, compared by value, as
  ``filter_jit`` does) and array shapes, dtypes and weak types,
- versions of jax, jaxlib, equinox, diffrax, optimistix and lineax, the backend and
  device kind, 64-bit mode and ``EQX_ON_ERROR``.

A call falls back to plain ``filter_jit``, silently and with the same result, when the
store is off (the default: only the command line turns it on), when an argument is
being traced (the call is inside a ``jit``, ``vmap`` or derivative), when a static
argument cannot be compared by value (a closure or lambda), or when the program cannot
be exported (it holds host callbacks: equinox's checks under ``EQX_ON_ERROR=raise``).
"""

from __future__ import annotations

import functools
import hashlib
import io
import logging
import os
import pickle
import types
from pathlib import Path
from typing import Any

import equinox as eqx
import jax

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)

__all__ = ["enable_store", "store_folder", "stored_jit"]

_log = logging.getLogger(__name__)
_FORMAT = 1  # bump when the file layout below changes
_folder: Path | None = None


def enable_store(folder: str | os.PathLike | None) -> None:
    """Keep traced programs in ``folder`` (created when first written); None turns the
    store off. Called by the command line next to JAX's persistent cache; a process-wide
    setting like that cache, which changes run time and never results."""
    global _folder
    _folder = None if folder is None else Path(folder)


def store_folder() -> Path | None:
    """The folder programs are kept in, or None when the store is off."""
    return _folder


class _Slot:
    """Where an output array goes in a stored output skeleton."""

    def __eq__(self, other):
        return isinstance(other, _Slot)

    def __hash__(self):
        return 0


class _NotComparable(Exception):
    pass


class _KeyPickler(pickle.Pickler):
    """Pickles a call's static arguments for its key: functions by qualified name, and
    refuses closures and lambdas (two of them can share a name but not a value)."""

    def reducer_override(self, obj):
        fn = getattr(obj, "__wrapped__", None) if not isinstance(obj, type) else None
        if fn is not None and callable(fn) and not isinstance(obj, eqx.Module):
            obj = fn  # jax.jit / functools.wraps wrappers: the function they wrap
        if isinstance(obj, types.FunctionType):
            name = obj.__qualname__
            if obj.__closure__ or "<" in name:
                raise _NotComparable(f"{obj.__module__}.{name} is a closure or lambda")
            return (str, (f"function {obj.__module__}.{name}",))
        if isinstance(obj, types.BuiltinFunctionType):
            return (str, (f"builtin {getattr(obj, '__module__', '')}.{obj.__qualname__}",))
        return NotImplemented


def _aval(x) -> tuple:
    return ("array", tuple(x.shape), str(x.dtype), bool(getattr(x, "weak_type", False)))


@functools.cache
def _environment() -> bytes:
    import diffrax
    import jaxlib
    import lineax
    import optimistix

    src = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(src.rglob("*.py")):
        h.update(str(path.relative_to(src)).encode())
        h.update(path.read_bytes())
    dev = jax.devices()[0]
    parts = (
        _FORMAT,
        h.hexdigest(),
        jax.__version__,
        jaxlib.__version__,
        eqx.__version__,
        diffrax.__version__,
        optimistix.__version__,
        lineax.__version__,
        dev.platform,
        dev.device_kind,
        bool(jax.config.jax_enable_x64),
        str(jax.config.jax_default_matmul_precision),
        os.environ.get("EQX_ON_ERROR", "raise"),
    )
    return repr(parts).encode()


def _key(fn, args, kwargs) -> str | None:
    described = jax.tree.map(lambda x: _aval(x) if eqx.is_array(x) else x, (args, kwargs))
    buf = io.BytesIO()
    try:
        _KeyPickler(buf, protocol=5).dump((fn.__module__, fn.__qualname__, described))
    except (_NotComparable, pickle.PicklingError, TypeError, AttributeError) as exc:
        _log.debug("program store: %s not stored (%s)", fn.__qualname__, exc)
        return None
    h = hashlib.sha256(_environment())
    h.update(buf.getvalue())
    return h.hexdigest()


class _StoredJit:
    """:func:`equinox.filter_jit` of ``fn``, with its programs kept in the store."""

    def __init__(self, fn):
        self._fn = fn
        self._jit = eqx.filter_jit(fn)
        self._calls: dict[str, Any] = {}  # key -> (jitted exported call, output skeleton)
        self._refused: set[str] = set()  # keys whose program could not be exported
        functools.update_wrapper(self, fn)

    def __reduce__(self):  # to a Dask worker: the function, wrapped again there
        return (stored_jit, (self._fn,))

    def __get__(self, obj, objtype=None):  # used as a method: bind like a function
        return self if obj is None else functools.partial(self, obj)

    def __call__(self, *args, **kwargs):
        folder = _folder
        if folder is None:
            return self._jit(*args, **kwargs)
        dyn, static = eqx.partition((args, kwargs), eqx.is_array)
        leaves, treedef = jax.tree.flatten(dyn)
        if any(isinstance(x, jax.core.Tracer) for x in leaves):
            return self._jit(*args, **kwargs)
        key = _key(self._fn, args, kwargs)
        if key is None or key in self._refused:
            return self._jit(*args, **kwargs)
        entry = self._calls.get(key)
        if entry is None:
            entry = self._load(folder / f"{key}.jaxprog")
        if entry is None:
            entry = self._export(folder / f"{key}.jaxprog", static, treedef, leaves)
            if entry is None:
                self._refused.add(key)
                return self._jit(*args, **kwargs)
        self._calls[key] = entry
        call, skeleton = entry
        it = iter(call(*leaves))
        return jax.tree.map(lambda x: next(it) if isinstance(x, _Slot) else x, skeleton)

    def _load(self, path: Path):
        try:
            blob = path.read_bytes()
        except OSError:
            return None
        try:
            record = pickle.loads(blob)
            exported = jax.export.deserialize(bytearray(record["exported"]))
            skeleton = record["skeleton"]
        except Exception as exc:  # a damaged or foreign file: trace and write it again
            _log.debug("program store: %s unreadable (%s)", path.name, exc)
            return None
        _log.debug("program store: %s loaded from %s", self._fn.__qualname__, path.name)
        return jax.jit(exported.call), skeleton

    def _export(self, path: Path, static, treedef, leaves):
        captured = {}

        def flat(*values):
            args, kwargs = eqx.combine(jax.tree.unflatten(treedef, values), static)
            out = self._fn(*args, **kwargs)
            out_leaves = []

            def slot(x):
                if eqx.is_array(x):
                    out_leaves.append(x)
                    return _Slot()
                return x

            captured["skeleton"] = jax.tree.map(slot, out)
            return out_leaves

        try:
            exported = jax.export.export(jax.jit(flat))(*leaves)
            record = {"exported": exported.serialize(), "skeleton": captured["skeleton"]}
            blob = pickle.dumps(record, protocol=5)
        except Exception as exc:  # host callbacks, an unpicklable output, ...
            _log.debug("program store: %s not exported (%s)", self._fn.__qualname__, exc)
            return None
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_bytes(blob)
            os.replace(tmp, path)
        except OSError as exc:  # a read-only store still runs the program
            _log.debug("program store: %s not written (%s)", path, exc)
        return jax.jit(exported.call), captured["skeleton"]


def stored_jit(fn):
    """``equinox.filter_jit(fn)``, whose traced programs are kept in the store (see the
    module docstring) when :func:`enable_store` has turned it on. Same arguments, same
    results; for a module-level function."""
    return _StoredJit(fn)
