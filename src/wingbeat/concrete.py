"""Concrete values for checks made while a system is built.

A design's system is built by plain Python (assembly checks, branch choices, tables),
and :mod:`wingbeat.studies.sensitivity` differentiates that build by running it once,
eagerly, under ``jax.jvp`` with one design value as the input. Inside that run a value
that depends on the input is a JVP tracer, not a number: a check that turns it into a
numpy array, a float or a Python bool must look at its primal, and the value itself
must go on into the system so that the derivative flows through its arrays.

- :func:`concrete` — the value as a numpy array, derivative stripped (for checks);
- :func:`real_scalar` — a real scalar's value as a float, or None if it is not one;
- :func:`passing` — what a validator returns: the traced value itself, or the float.
"""

from __future__ import annotations

import numbers

import jax
import numpy as np

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)

__all__ = ["concrete", "is_traced", "passing", "real_scalar"]


def is_traced(value) -> bool:
    """True for a JAX tracer (a value being differentiated or traced)."""
    return isinstance(value, jax.core.Tracer)


def concrete(value) -> np.ndarray:
    """``value`` as a numpy array, with any derivative stripped (same units)."""
    return np.asarray(jax.tree_util.tree_map(jax.lax.stop_gradient, value))


def real_scalar(value) -> float | None:
    """A real number's value (a float, an int or a scalar JVP tracer's primal) as a
    float; None for booleans, strings, arrays and the like."""
    if isinstance(value, bool):
        return None
    if isinstance(value, numbers.Real):
        return float(value)
    if is_traced(value):
        try:
            arr = concrete(value)
        except Exception:  # traced under jit: no value to check
            return None
        if arr.shape == () and arr.dtype.kind in "fiu":
            return float(arr)
    return None


def passing(value, checked: float):
    """What a validator returns once ``checked`` (the float :func:`real_scalar` gave)
    passed: ``value`` itself while it is traced (its derivative must reach the system),
    else the plain float."""
    return value if is_traced(value) else checked
