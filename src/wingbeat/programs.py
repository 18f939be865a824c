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

- function, named by module and qualified name, and wingbeat's source (a hash of every
  module and data file);
- static arguments (everything that is not an array, compared by value, as
  ``filter_jit`` does; a function among them by a name that leads back to it, with a
  hash of its code if it is not wingbeat's) and array shapes, dtypes and weak types;
- versions of Python, jax, jaxlib, equinox, diffrax, optimistix, lineax, numpy and
  scipy, the backend and device kind;
- settings a trace reads: 64-bit mode, matmul precision, dtype and rank promotion, the
  PRNG implementation and equinox's ``EQX_ON_ERROR`` (read at each call).

A call falls back to plain ``filter_jit``, silently and with the same result, when the
store is off (the default: only the command line turns it on), when an argument is
being traced (the call is inside a ``jit``, ``vmap`` or derivative), when a static
argument cannot be compared by value (a closure, a lambda, a transformed function such
as ``jax.grad(f)``, a bound method of a plain object) or is unhashable, or when the
program cannot be exported (it holds host callbacks: equinox's checks under
``EQX_ON_ERROR=raise``).
"""

from __future__ import annotations

import functools
import hashlib
import io
import logging
import marshal
import os
import pickle
import sys
import tempfile
import types
import typing
from pathlib import Path
from typing import Any

import equinox as eqx
import equinox._config as eqx_config
import jax

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)

__all__ = ["default_cache_folder", "enable_store", "store_folder", "stored_jit", "use_cache"]

_log = logging.getLogger(__name__)
_FORMAT = 2  # bump when the file layout below changes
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


def default_cache_folder() -> str:
    """``$WINGBEAT_CACHE_DIR`` if it is set (an empty string means no cache), else
    ``~/.cache/wingbeat/jax``: the folder :func:`use_cache` and the command line use."""
    return os.environ.get("WINGBEAT_CACHE_DIR", str(Path.home() / ".cache" / "wingbeat" / "jax"))


def use_cache(folder: str | os.PathLike | None = None) -> Path | None:
    """Keep compiled programs between Python processes, as the command line does:
    JAX's persistent compilation cache in ``folder`` and, when equinox runs with
    ``EQX_ON_ERROR=nan``, the solvers' traced programs in ``folder/programs``
    (:func:`enable_store`), so a second process skips tracing and compiling them.

    Parameters
    ----------
    folder : path, optional
        Default :func:`default_cache_folder`; an empty string turns nothing on.

    Returns
    -------
    The folder in use, or None if nothing was turned on.

    Notes
    -----
    ``EQX_ON_ERROR`` is read by equinox when it is imported, so set it in the
    environment before Python starts (``EQX_ON_ERROR=nan python script.py``): a failed
    check inside a solve then gives NaN, which every wingbeat solver reports as a failed
    result with its reason, where equinox's default (``raise``) raises, and its checks'
    host callbacks keep the solvers out of both caches. Results are the same either way
    (``tests/unit/test_program_store.py``). The settings are process-wide, like JAX's
    own; the README's worked example takes about 30 s in every process without them and
    about 6 s from the second process on with them (benchmarks/README.md).
    """
    folder = default_cache_folder() if folder is None else os.fspath(folder)
    if not folder:
        return None
    jax.config.update("jax_compilation_cache_dir", folder)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    if eqx_config.EQX_ON_ERROR == "nan":
        enable_store(Path(folder) / "programs")
    return Path(folder)


class _Slot:
    """Where an output array goes in a stored output skeleton."""


class _NotComparable(Exception):
    pass


class _Aval(typing.NamedTuple):
    """An array argument in a key: its shape, dtype and weak type (not its values)."""

    shape: tuple
    dtype: str
    weak_type: bool


def _aval(x) -> _Aval:
    return _Aval(tuple(x.shape), str(x.dtype), bool(getattr(x, "weak_type", False)))


def _resolves_to(obj) -> bool:
    """True if ``obj``'s module and qualified name lead back to ``obj`` itself (or to the
    :func:`stored_jit` wrapper of it): only then does its name say what it computes."""
    mod, qual = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if not isinstance(mod, str) or not isinstance(qual, str) or "<" in qual:
        return False
    found = sys.modules.get(mod)
    for part in qual.split("."):
        found = getattr(found, part, None)
    return found is obj or (isinstance(found, _StoredJit) and found._fn is obj)


class _KeyPickler(pickle.Pickler):
    """Pickles a call's function and static arguments for its key. A function is named
    only if its name leads back to it (a module-level function, a jitted or custom-JVP
    function bound at module level); its code is hashed too unless it is wingbeat's
    (whose source is in the key). Anything else callable that a name would not
    describe — a closure, a lambda, a transformed function (``jax.grad(f)`` wraps
    ``f``), a decorator's product, a bound method of a plain object or a builtin — is
    refused, and the call is not stored."""

    def reducer_override(self, obj):
        if isinstance(obj, _StoredJit):
            obj = obj._fn
        if isinstance(obj, type | eqx.Module):
            return NotImplemented  # classes by reference; modules by value (bound methods too)
        named = isinstance(obj, types.FunctionType | types.BuiltinFunctionType | types.MethodType)
        if not (named or hasattr(obj, "__wrapped__")):
            return NotImplemented
        if getattr(obj, "__closure__", None) or not _resolves_to(obj):
            raise _NotComparable(f"{getattr(obj, '__qualname__', obj)!r} is not a named function")
        name = f"{obj.__module__}.{obj.__qualname__}"
        if isinstance(obj, types.FunctionType) and not obj.__module__.startswith("wingbeat."):
            name += " " + hashlib.sha256(marshal.dumps(obj.__code__)).hexdigest()
        return (str, (f"function {name}",))


@functools.cache
def _environment() -> bytes:
    """What a process keeps for its whole life: wingbeat's source, versions, device."""
    import diffrax
    import jaxlib
    import lineax
    import numpy
    import optimistix
    import scipy

    src = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(src.rglob("*")):
        if path.is_file() and path.suffix in (".py", ".toml"):
            h.update(str(path.relative_to(src)).encode())
            h.update(path.read_bytes())
    dev = jax.devices()[0]
    parts = (
        _FORMAT,
        h.hexdigest(),
        sys.version,
        jax.__version__,
        jaxlib.__version__,
        eqx.__version__,
        diffrax.__version__,
        optimistix.__version__,
        lineax.__version__,
        numpy.__version__,
        scipy.__version__,
        dev.platform,
        dev.device_kind,
    )
    return repr(parts).encode()


def _configuration() -> tuple:
    """What a trace reads from settings that can change while a process runs (read at
    each call: a ``jax.default_matmul_precision`` context changes the program)."""
    c = jax.config
    return (
        bool(c.jax_enable_x64),
        str(c.jax_default_matmul_precision),
        str(c.jax_numpy_dtype_promotion),
        str(c.jax_numpy_rank_promotion),
        str(c.jax_default_prng_impl),
        bool(c.jax_threefry_partitionable),
        str(eqx_config.EQX_ON_ERROR),  # fixed when equinox was imported, as equinox reads it
    )


def _key(fn, args, kwargs) -> str | None:
    described = jax.tree.map(lambda x: _aval(x) if eqx.is_array(x) else x, (args, kwargs))
    buf = io.BytesIO()
    try:
        _KeyPickler(buf, protocol=5).dump((fn, _configuration(), described))
    except Exception as exc:  # not comparable by value: traced as filter_jit does
        _log.debug("program store: %s not stored (%s)", getattr(fn, "__qualname__", fn), exc)
        return None
    h = hashlib.sha256(_environment())
    h.update(buf.getvalue())
    return h.hexdigest()


def _caller(exported, weak: list[bool]):
    """The exported program as a jitted call, its outputs' weak types restored (a
    serialised program keeps dtypes, not weak types); None if that cannot be done."""
    if not any(weak):
        return jax.jit(exported.call)
    try:
        from jax._src.lax.lax import _convert_element_type
    except ImportError:  # a jax without it: such programs are not stored
        return None

    def call(*values):
        out = exported.call(*values)
        return [
            _convert_element_type(o, weak_type=True) if w else o
            for o, w in zip(out, weak, strict=True)
        ]

    return jax.jit(call)


def _entry(record: dict):
    """(jitted call, output skeleton) of a stored record, or None if it cannot run."""
    call = _caller(jax.export.deserialize(bytearray(record["exported"])), record["weak"])
    return None if call is None else (call, record["skeleton"])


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
        try:  # filter_jit hashes the static arguments and refuses what is unhashable
            hash((treedef, jax.tree.structure(static), tuple(jax.tree.leaves(static))))
        except TypeError:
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
            entry = _entry(pickle.loads(blob))
        except Exception as exc:  # a damaged or foreign file: trace and write it again
            _log.debug("program store: %s unreadable (%s)", path.name, exc)
            return None
        if entry is not None:
            _log.debug("program store: %s loaded from %s", self._fn.__qualname__, path.name)
        return entry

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
            captured["weak"] = [bool(x.aval.weak_type) for x in out_leaves]
            return out_leaves

        try:  # an error raised while tracing is raised again by filter_jit's trace
            exported = jax.export.export(jax.jit(flat))(*leaves)
            record = {
                "exported": exported.serialize(),
                "skeleton": captured["skeleton"],
                "weak": captured["weak"],
            }
            blob = pickle.dumps(record, protocol=5)
            # call the program as a later process will, read back from its bytes: the
            # freshly exported one keeps weak types that the bytes do not, so its
            # compiled form would differ and miss XLA's cache in the next process
            entry = _entry(record)
        except Exception as exc:  # host callbacks, an unpicklable output, ...
            _log.debug("program store: %s not exported (%s)", self._fn.__qualname__, exc)
            return None
        if entry is None:
            return None
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
            with os.fdopen(fd, "wb") as f:
                f.write(blob)
            os.replace(tmp, path)
        except OSError as exc:  # a read-only store still runs the program
            _log.debug("program store: %s not written (%s)", path, exc)
        return entry


def stored_jit(fn):
    """``equinox.filter_jit(fn)``, whose traced programs are kept in the store (see the
    module docstring) when :func:`enable_store` has turned it on. Same arguments, same
    results. Only a module-level function's programs are stored (its name must lead back
    to it); any other callable is jitted as ``filter_jit`` does."""
    return _StoredJit(fn)
