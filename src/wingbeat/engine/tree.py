"""A model's numbers as one parameter vector, and the model with symbols in their place.

A built system is a tree of frozen dataclasses (components), tuples, lists, dicts,
numbers and arrays. :func:`parameters` walks it in field order and collects every
float (and every element of every float array) as a named parameter; integers,
booleans, strings, ``None`` and fields marked static (``metadata["static"]``, as
equinox writes them) are the model's *structure*. :func:`symbolic_twin` returns the
same tree with a :class:`~wingbeat.xp.Sym` in place of each parameter, so the
components' equations (written with :mod:`wingbeat.xp`) build CasADi expressions in
those symbols: the equations of a structure are built once and called with any
design's parameter vector (no number is baked in as a constant).

Two models share their equations exactly when their :func:`structure_key` is equal
(same tree, same static values, same array shapes).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

__all__ = ["Parameters", "parameters", "structure_key", "symbolic_model", "symbolic_twin"]


@dataclass(frozen=True)
class Parameters:
    """A model's numbers in tree order.

    Attributes
    ----------
    names : tuple of str
        Dotted path of each number (``wings[0].inertia_W[1,1]``).
    values : (n,) float array
        The numbers, SI.
    """

    names: tuple[str, ...]
    values: np.ndarray

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Position of the parameter called ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no parameter {name!r}; the model has {len(self.names)}") from None


def _is_float_array(v) -> bool:
    if isinstance(v, np.ndarray):
        return v.dtype.kind == "f"
    mod = type(v).__module__
    if mod.startswith(("jax", "jaxlib")) and hasattr(v, "dtype"):
        return np.dtype(v.dtype).kind == "f"
    return False


def _fields(obj):
    """(name, value, static) of a dataclass instance's fields."""
    return [
        (f.name, getattr(obj, f.name), bool(f.metadata.get("static", False)))
        for f in dataclasses.fields(obj)
        if hasattr(obj, f.name)
    ]


def _walk(obj, path, leaf, static_leaf):
    """Rebuild ``obj`` with ``leaf(path, value)`` for every number and array of numbers."""
    if isinstance(obj, bool | np.bool_ | int | np.integer | str | type(None)):
        return static_leaf(path, obj)
    if isinstance(obj, float | np.floating):
        return leaf(path, float(obj))
    if _is_float_array(obj):
        return leaf(path, np.asarray(obj, dtype=float))
    if isinstance(obj, np.ndarray):  # integer or boolean arrays: structure
        return static_leaf(path, obj)
    if isinstance(obj, tuple | list):
        items = [_walk(v, f"{path}[{i}]", leaf, static_leaf) for i, v in enumerate(obj)]
        return type(obj)(items) if not hasattr(obj, "_fields") else type(obj)(*items)
    if isinstance(obj, dict):
        return {k: _walk(v, f"{path}.{k}" if path else str(k), leaf, static_leaf)
                for k, v in obj.items()}  # fmt: skip
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        new = object.__new__(type(obj))
        for name, value, static in _fields(obj):
            sub = f"{path}.{name}" if path else name
            v = static_leaf(sub, value) if static else _walk(value, sub, leaf, static_leaf)
            object.__setattr__(new, name, v)
        return new
    return static_leaf(path, obj)  # functions, enums, other objects: structure


def parameters(model) -> Parameters:
    """Every number of ``model`` with its dotted path, in tree order (SI)."""
    names, values = [], []

    def leaf(path, v):
        a = np.asarray(v, dtype=float)
        if a.ndim == 0:
            names.append(path)
            values.append(float(a))
        else:
            for idx in np.ndindex(a.shape):
                names.append(f"{path}[{','.join(map(str, idx))}]")
                values.append(float(a[idx]))
        return v

    _walk(model, "", leaf, lambda path, v: v)
    return Parameters(tuple(names), np.asarray(values, dtype=float))


def symbolic_twin(model, p: np.ndarray):
    """``model`` with parameter k replaced by ``p[k]`` (an object array of
    :class:`~wingbeat.xp.Sym`, length ``len(parameters(model))``), arrays kept in shape."""
    counter = iter(range(len(p)))

    def leaf(path, v):
        a = np.asarray(v, dtype=float)
        if a.ndim == 0:
            return p[next(counter)]
        out = np.empty(a.shape, dtype=object)
        for idx in np.ndindex(a.shape):
            out[idx] = p[next(counter)]
        return out

    twin = _walk(model, "", leaf, lambda path, v: v)
    if next(counter, None) is not None:
        raise ValueError("more symbols than the model has parameters")
    return twin


def structure_key(model) -> tuple:
    """A hashable key equal for two models exactly when they share their equations: the
    tree, every static value, and every array's shape (not the numbers)."""
    parts = []

    def leaf(path, v):
        parts.append((path, np.shape(v)))
        return v

    def static_leaf(path, v):
        if isinstance(v, np.ndarray):
            parts.append((path, "array", v.dtype.str, v.shape, v.tobytes()))
        else:
            try:
                hash(v)
                parts.append((path, type(v).__qualname__, v))
            except TypeError:
                parts.append((path, type(v).__qualname__, repr(v)))
        return v

    def typed(obj, path):
        if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
            parts.append((path, "type", type(obj).__module__, type(obj).__qualname__))
            for name, value, static in _fields(obj):
                sub = f"{path}.{name}"
                if static:
                    static_leaf(sub, value)
                else:
                    typed(value, sub)
        elif isinstance(obj, tuple | list):
            parts.append((path, type(obj).__qualname__, len(obj)))
            for i, v in enumerate(obj):
                typed(v, f"{path}[{i}]")
        elif isinstance(obj, dict):
            parts.append((path, "dict", tuple(obj)))
            for k, v in obj.items():
                typed(v, f"{path}.{k}")
        else:
            _walk(obj, path, leaf, static_leaf)

    typed(model, "")
    return tuple(parts)


def symbolic_model(model):
    """``(parameters, p, twin)``: the model's :class:`Parameters`, a CasADi SX column ``p``
    of that many symbols, and :func:`symbolic_twin` of the model in them — what every
    equation builder starts from."""
    import casadi as ca

    from wingbeat.xp import symbols

    params = parameters(model)
    p = ca.SX.sym("p", len(params))
    return params, p, symbolic_twin(model, symbols(p))
