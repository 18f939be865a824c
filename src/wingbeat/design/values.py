"""Write values into a parsed design table at dotted keys (sweeps, overrides, calibration).

``apply_values(design, ["drive.voltage"], [12.0], ["V"])`` returns a copy of the table with
``drive.voltage = "12.0 V"`` — written as a unit string, exactly as a user would write it,
so the copy is validated like any design file (units and ranges checked).
"""

from __future__ import annotations

import copy

from wingbeat.errors import DesignError

__all__ = ["apply_overrides", "apply_values"]


def _format(value: float, unit: str):
    """``12.0, "V"`` -> ``"12.0 V"``; a bare number stays a number, an integral one an int
    (so a swept count such as ``aerodynamics.strips`` is an integer, as in a file)."""
    if unit:
        return f"{float(value)!r} {unit}"
    value = float(value)
    return int(value) if value.is_integer() else value


def apply_values(design: dict, keys, values, units) -> dict:
    """A copy of the design table with ``values`` written at the dotted ``keys``.

    A key naming a list (e.g. ``studies.control_sweep.delta2``) is replaced by the
    one-element list.
    """
    data = copy.deepcopy(design)
    for key, v, u in zip(keys, values, units, strict=True):
        _set(data, key, _format(v, u))
    return data


def apply_overrides(design: dict, overrides: dict[str, object]) -> dict:
    """A copy of the design table with ``{"drive.voltage": "12 V", …}`` set at their keys.

    Values are written exactly as given — strings with units, bare numbers, booleans,
    names — as in a file, and checked when the copy is validated.
    """
    data = copy.deepcopy(design)
    for key, value in overrides.items():
        _set(data, key, value)
    return data


def _set(data: dict, key: str, value) -> None:
    """Write ``value`` at dotted ``key`` in ``data`` (in place), making missing tables; a
    key naming a list gets the one-element list."""
    parts = key.split(".")
    cur = data
    for i, p in enumerate(parts[:-1]):
        nxt = cur.get(p)
        if nxt is None:
            nxt = cur.setdefault(p, {})
        if not isinstance(nxt, dict):
            raise DesignError(".".join(parts[: i + 1]), nxt, "is not a table; cannot set " + key)
        cur = nxt
    old = cur.get(parts[-1])
    cur[parts[-1]] = [value] if isinstance(old, list) and not isinstance(value, list) else value
