"""One array namespace for numbers and CasADi symbols: the components' equations, one source.

A component writes its equations once with ``from wingbeat import xp`` (``xp.sin``,
``xp.stack``, ``xp.where``, ...). Called with floats or numpy arrays they are numpy;
called with symbols they build CasADi SX expressions; called with JAX arrays (the
engine's test reference while the port lasts) they are ``jax.numpy``. The result has
numpy's semantics in every case: shapes, broadcasting, ``[..., k]`` indexing,
``@``, ``einsum``.

Symbols are :class:`Sym` scalars (one CasADi ``SX`` element each) held in numpy
object arrays, so any array expression numpy can write works unchanged on them;
:func:`symbols` makes them and :func:`to_sx` turns a result back into one ``SX``
column for CasADi's AD and code generation. A Python ``if`` on a symbol is an error
(:class:`SymbolicBranchError`): write ``xp.where`` instead.

This module imports numpy and casadi only (no JAX); it is layer 0.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

__all__ = [
    "Sym",
    "SymbolicBranchError",
    "abs",
    "arccos",
    "arcsin",
    "arcsinh",
    "arctan",
    "arctan2",
    "array",
    "asarray",
    "atleast_1d",
    "broadcast_to",
    "clip",
    "concatenate",
    "cos",
    "deg2rad",
    "diag",
    "einsum",
    "exp",
    "from_sx",
    "full",
    "greater",
    "greater_equal",
    "hypot",
    "is_symbolic",
    "less",
    "less_equal",
    "log",
    "logical_and",
    "maximum",
    "minimum",
    "ones_like",
    "pi",
    "rad2deg",
    "sign",
    "sin",
    "sqrt",
    "square",
    "stack",
    "sum",
    "symbols",
    "tan",
    "tanh",
    "to_sx",
    "where",
    "zeros",
    "zeros_like",
]

pi = math.pi


class SymbolicBranchError(TypeError):
    """A Python ``if`` (or ``bool()``) was asked of a symbol; use :func:`where`."""


def _u(o):
    """The SX (or float) behind an operand, or None if numpy must broadcast it."""
    if isinstance(o, Sym):
        return o.x
    if isinstance(o, int | float | np.integer | np.floating | bool | np.bool_):
        return float(o)
    if isinstance(o, np.ndarray) and o.ndim == 0:
        return _u(o.item())
    return None


class Sym:
    """One symbolic scalar: a CasADi ``SX`` element with Python's number protocol.

    numpy object arrays of :class:`Sym` behave as arrays of numbers (ufuncs call the
    methods below), so component code written for numpy runs on symbols unchanged.
    """

    __slots__ = ("x",)

    def __init__(self, x):
        self.x = x

    def __repr__(self) -> str:
        return f"Sym({self.x})"

    # -- arithmetic: an array operand returns NotImplemented so numpy broadcasts --------
    def _bin(self, o, f):
        v = _u(o)
        return NotImplemented if v is None else Sym(f(self.x, v))

    def __add__(self, o):
        return self._bin(o, lambda a, b: a + b)

    def __radd__(self, o):
        return self._bin(o, lambda a, b: b + a)

    def __sub__(self, o):
        return self._bin(o, lambda a, b: a - b)

    def __rsub__(self, o):
        return self._bin(o, lambda a, b: b - a)

    def __mul__(self, o):
        return self._bin(o, lambda a, b: a * b)

    def __rmul__(self, o):
        return self._bin(o, lambda a, b: b * a)

    def __truediv__(self, o):
        return self._bin(o, lambda a, b: a / b)

    def __rtruediv__(self, o):
        return self._bin(o, lambda a, b: b / a)

    def __pow__(self, o):
        v = _u(o)
        if v is None:
            return NotImplemented
        if isinstance(v, float) and v == 2.0:
            return Sym(self.x * self.x)
        return Sym(self.x**v)

    def __rpow__(self, o):
        return self._bin(o, lambda a, b: b**a)

    def __neg__(self):
        return Sym(-self.x)

    def __pos__(self):
        return self

    def __abs__(self):
        return Sym(ca.fabs(self.x))

    # comparisons give symbolic truth values (0 or 1), for where()
    def __lt__(self, o):
        return self._bin(o, lambda a, b: a < b)

    def __le__(self, o):
        return self._bin(o, lambda a, b: a <= b)

    def __gt__(self, o):
        return self._bin(o, lambda a, b: a > b)

    def __ge__(self, o):
        return self._bin(o, lambda a, b: a >= b)

    def __bool__(self):
        raise SymbolicBranchError(
            "a Python branch on a symbolic value: write xp.where(condition, a, b) instead"
        )

    __hash__ = object.__hash__

    # -- the methods numpy's ufuncs call on object arrays -------------------------------
    def sin(self):
        return Sym(ca.sin(self.x))

    def cos(self):
        return Sym(ca.cos(self.x))

    def tan(self):
        return Sym(ca.tan(self.x))

    def arcsin(self):
        return Sym(ca.asin(self.x))

    def arccos(self):
        return Sym(ca.acos(self.x))

    def arctan(self):
        return Sym(ca.atan(self.x))

    def sqrt(self):
        return Sym(ca.sqrt(self.x))

    def exp(self):
        return Sym(ca.exp(self.x))

    def log(self):
        return Sym(ca.log(self.x))

    def tanh(self):
        return Sym(ca.tanh(self.x))

    def conjugate(self):
        return self


# ----------------------------------------------------------------------------------------
# which backend
# ----------------------------------------------------------------------------------------
def _is_jax(a) -> bool:
    mod = type(a).__module__
    return mod.startswith(("jax", "jaxlib"))


def is_symbolic(a) -> bool:
    """True if ``a`` is a :class:`Sym` or an object array holding any."""
    if isinstance(a, Sym):
        return True
    if isinstance(a, np.ndarray) and a.dtype == object:
        return any(isinstance(v, Sym) for v in a.flat)
    if isinstance(a, list | tuple):
        return any(is_symbolic(v) for v in a)
    return False


def _backend(*args):
    """ "sym", "jax" or "np" for the arguments of one call."""
    jax_seen = False
    for a in args:
        if is_symbolic(a):
            return "sym"
        if isinstance(a, list | tuple):
            jax_seen = jax_seen or any(_is_jax(v) for v in a)
        elif _is_jax(a):
            jax_seen = True
    return "jax" if jax_seen else "np"


def _jnp():
    import jax.numpy as jnp  # only reached with JAX arrays (the port's test reference)

    return jnp


def _obj(a):
    """``a`` as a numpy object array (floats stay floats)."""
    if isinstance(a, np.ndarray) and a.dtype == object:
        return a
    if isinstance(a, Sym):
        out = np.empty((), dtype=object)
        out[()] = a
        return out
    return np.asarray(a, dtype=float).astype(object)


def _result(a):
    """A 0-d object array comes back as its scalar."""
    if isinstance(a, np.ndarray) and a.ndim == 0:
        return a.item()
    return a


def _map1(f_num, f_sym, name):
    def fn(a):
        b = _backend(a)
        if b == "np":
            return f_num(a)
        if b == "jax":
            return getattr(_jnp(), name)(a)
        return _result(np.frompyfunc(lambda v: f_sym(v) if isinstance(v, Sym) else
                                     f_num(v), 1, 1)(_obj(a)))  # fmt: skip

    fn.__name__ = name
    fn.__doc__ = f"Elementwise ``{name}`` (numpy, CasADi or JAX by argument type)."
    return fn


def _map2(f_num, f_sym, name):
    def fn(a, b):
        k = _backend(a, b)
        if k == "np":
            return f_num(a, b)
        if k == "jax":
            return getattr(_jnp(), name)(a, b)

        def one(u, v):
            if isinstance(u, Sym) or isinstance(v, Sym):
                return Sym(f_sym(_u(u), _u(v)))
            return f_num(u, v)

        return _result(np.frompyfunc(one, 2, 1)(_obj(a), _obj(b)))

    fn.__name__ = name
    fn.__doc__ = f"Elementwise ``{name}`` (numpy, CasADi or JAX by argument type)."
    return fn


sin = _map1(np.sin, Sym.sin, "sin")
cos = _map1(np.cos, Sym.cos, "cos")
tan = _map1(np.tan, Sym.tan, "tan")
arcsin = _map1(np.arcsin, Sym.arcsin, "arcsin")
arccos = _map1(np.arccos, Sym.arccos, "arccos")
arctan = _map1(np.arctan, Sym.arctan, "arctan")
sqrt = _map1(np.sqrt, Sym.sqrt, "sqrt")
exp = _map1(np.exp, Sym.exp, "exp")
log = _map1(np.log, Sym.log, "log")
tanh = _map1(np.tanh, Sym.tanh, "tanh")
arcsinh = _map1(np.arcsinh, lambda v: Sym(ca.asinh(v.x)), "arcsinh")
abs = _map1(np.abs, Sym.__abs__, "abs")  # noqa: A001 - numpy's name
sign = _map1(np.sign, lambda v: Sym(ca.sign(v.x)), "sign")
square = _map1(np.square, lambda v: Sym(v.x * v.x), "square")
deg2rad = _map1(np.deg2rad, lambda v: v * (math.pi / 180.0), "deg2rad")
rad2deg = _map1(np.rad2deg, lambda v: v * (180.0 / math.pi), "rad2deg")
arctan2 = _map2(np.arctan2, ca.atan2, "arctan2")
maximum = _map2(np.maximum, ca.fmax, "maximum")
minimum = _map2(np.minimum, ca.fmin, "minimum")
hypot = _map2(np.hypot, ca.hypot, "hypot")


def _compare(np_fn, op, name):
    def fn(a, b):
        k = _backend(a, b)
        if k == "np":
            return np_fn(a, b)
        if k == "jax":
            return getattr(_jnp(), name)(a, b)
        return _result(np.frompyfunc(op, 2, 1)(_obj(a), _obj(b)))

    fn.__name__ = name
    fn.__doc__ = (
        f"Elementwise ``{name}``. On symbolic *arrays* write this, not the operator: numpy "
        "turns an object array's comparisons into Python booleans (a scalar symbol's "
        "operator is fine)."
    )
    return fn


greater = _compare(np.greater, lambda u, v: u > v, "greater")
greater_equal = _compare(np.greater_equal, lambda u, v: u >= v, "greater_equal")
less = _compare(np.less, lambda u, v: u < v, "less")
less_equal = _compare(np.less_equal, lambda u, v: u <= v, "less_equal")


def _logical_and(u, v):
    if isinstance(u, Sym) or isinstance(v, Sym):
        return Sym(ca.logic_and(_u(u), _u(v)))
    return bool(u) and bool(v)


logical_and = _compare(np.logical_and, _logical_and, "logical_and")


def where(condition, a, b):
    """``a`` where ``condition`` holds, else ``b``, elementwise. On symbols both branches
    are built and the unused one is multiplied by an exact zero (CasADi ``if_else``),
    so a NaN or an infinite derivative in the branch not taken does not leak."""
    k = _backend(condition, a, b)
    if k == "np":
        return np.where(condition, a, b)
    if k == "jax":
        return _jnp().where(condition, a, b)

    def one(c, u, v):
        if not isinstance(c, Sym):
            return u if bool(c) else v
        return Sym(ca.if_else(c.x, _u(u), _u(v)))

    return _result(np.frompyfunc(one, 3, 1)(_obj(condition), _obj(a), _obj(b)))


def clip(a, lo, hi):
    """``a`` limited to ``[lo, hi]``, elementwise."""
    if _backend(a, lo, hi) == "np":
        return np.clip(a, lo, hi)
    if _backend(a, lo, hi) == "jax":
        return _jnp().clip(a, lo, hi)
    return minimum(maximum(a, lo), hi)


# ----------------------------------------------------------------------------------------
# construction and shape
# ----------------------------------------------------------------------------------------
def _assemble(np_fn, jnp_name, arrays, **kw):
    k = _backend(*arrays)
    if k == "np":
        return np_fn([np.asarray(a, dtype=float) for a in arrays], **kw)
    if k == "jax":
        return getattr(_jnp(), jnp_name)(list(arrays), **kw)
    return np_fn([_obj(a) for a in arrays], **kw)


def stack(arrays, axis=0):
    """``numpy.stack`` for numbers, symbols or JAX arrays."""
    return _assemble(np.stack, "stack", tuple(arrays), axis=axis)


def concatenate(arrays, axis=0):
    """``numpy.concatenate`` for numbers, symbols or JAX arrays."""
    return _assemble(np.concatenate, "concatenate", tuple(arrays), axis=axis)


def asarray(a, dtype=None):
    """``a`` as an array of its own kind (a symbolic one stays an object array)."""
    k = _backend(a)
    if k == "sym":
        return _obj(np.array(a, dtype=object)) if isinstance(a, list | tuple) else _obj(a)
    if k == "jax":
        return _jnp().asarray(a, dtype=dtype)
    return np.asarray(a, dtype=float if dtype is None else dtype)


array = asarray


def atleast_1d(a):
    """``a`` with at least one axis."""
    k = _backend(a)
    if k == "jax":
        return _jnp().atleast_1d(a)
    out = asarray(a)
    return out.reshape(1) if out.ndim == 0 else out


def zeros(shape, like=None):
    """Zeros of ``shape`` (a JAX array when ``like`` is one)."""
    if like is not None and _backend(like) == "jax":
        return _jnp().zeros(shape)
    return np.zeros(shape)


def zeros_like(a):
    """Zeros with the shape of ``a`` (numbers: a symbol's zero is the number 0)."""
    if _backend(a) == "jax":
        return _jnp().zeros_like(a)
    return np.zeros(np.shape(a)) if np.ndim(a) else 0.0


def ones_like(a):
    """Ones with the shape of ``a``."""
    if _backend(a) == "jax":
        return _jnp().ones_like(a)
    return np.ones(np.shape(a)) if np.ndim(a) else 1.0


def full(shape, value):
    """An array of ``shape`` filled with ``value`` (a number or a symbol)."""
    k = _backend(value)
    if k == "jax":
        return _jnp().full(shape, value)
    if k == "sym":
        out = np.empty(shape, dtype=object)
        out[...] = value
        return out
    return np.full(shape, float(value))


def broadcast_to(a, shape):
    """``numpy.broadcast_to`` (a copy for symbols)."""
    k = _backend(a)
    if k == "jax":
        return _jnp().broadcast_to(a, shape)
    if k == "sym":
        return np.array(np.broadcast_to(_obj(a), shape))
    return np.broadcast_to(a, shape)


def diag(v):
    """A square matrix with ``v`` on its diagonal."""
    k = _backend(v)
    if k == "jax":
        return _jnp().diag(v)
    if k == "sym":
        v = _obj(v)
        out = np.zeros((v.shape[0], v.shape[0])).astype(object)
        out[np.arange(v.shape[0]), np.arange(v.shape[0])] = v
        return out
    return np.diag(v)


def sum(a, axis=None):  # noqa: A001 - numpy's name
    """``numpy.sum``."""
    k = _backend(a)
    if k == "jax":
        return _jnp().sum(a, axis=axis)
    if k == "sym":
        return _result(np.sum(_obj(a), axis=axis))
    return np.sum(a, axis=axis)


def einsum(spec, *operands):
    """``numpy.einsum`` (object arrays: numpy's own object loop, no optimisation)."""
    k = _backend(*operands)
    if k == "jax":
        return _jnp().einsum(spec, *operands)
    if k == "sym":
        return _result(np.einsum(spec, *[_obj(o) for o in operands], optimize=False))
    return np.einsum(spec, *operands)


# ----------------------------------------------------------------------------------------
# symbols in and out
# ----------------------------------------------------------------------------------------
def symbols(sx) -> np.ndarray:
    """An object array of :class:`Sym`, one per element of the CasADi column ``sx``
    (shape ``(n,)``)."""
    n = sx.numel()
    out = np.empty(n, dtype=object)
    for i in range(n):
        out[i] = Sym(sx[i])
    return out


def from_sx(sx, shape) -> np.ndarray:
    """The elements of ``sx`` (column-major, as CasADi stores them) as an object array
    of ``shape`` (row-major)."""
    flat = symbols(ca.vec(ca.SX(sx)))
    return flat.reshape(tuple(reversed(shape))).T if len(shape) > 1 else flat.reshape(shape)


def to_sx(a) -> ca.SX:
    """A number, symbol or array of either as one CasADi ``SX`` column (row-major order)."""
    if isinstance(a, Sym):
        return a.x
    if isinstance(a, ca.SX):
        return a
    arr = np.asarray(a, dtype=object).reshape(-1)
    if arr.size == 0:
        return ca.SX(0, 1)
    return ca.vertcat(*[v.x if isinstance(v, Sym) else ca.SX(float(v)) for v in arr])
