"""Write values into a parsed design table at dotted keys (sweeps, overrides, calibration).

``apply_values(design, ["drive.voltage"], [12.0], ["V"])`` returns a copy of the table with
``drive.voltage = "12.0 V"`` — written as a unit string, exactly as a user would write it,
so the copy is validated like any design file (units and ranges checked).
"""

from __future__ import annotations

import copy

from wingbeat.errors import DesignError
from wingbeat.units import split_quantity

__all__ = ["apply_overrides", "apply_values"]


def _format(value: float, unit: str):
    return f"{float(value)!r} {unit}" if unit else float(value)


def apply_values(design: dict, keys, values, units) -> dict:
    """A copy of the design table with ``values`` written at the dotted ``keys``.

    A key naming a list (e.g. ``studies.control_sweep.delta2``) is replaced by the
    one-element list.
    """
    data = copy.deepcopy(design)
    for key, v, u in zip(keys, values, units, strict=True):
        parts = key.split(".")
        cur = data
        for i, p in enumerate(parts[:-1]):
            nxt = cur.get(p) if isinstance(cur, dict) else None
            if nxt is None:
                nxt = cur.setdefault(p, {}) if isinstance(cur, dict) else None
            if not isinstance(nxt, dict):
                raise DesignError(
                    ".".join(parts[: i + 1]), nxt, "is not a table; cannot set " + key
                )
            cur = nxt
        old = cur.get(parts[-1])
        cur[parts[-1]] = [_format(v, u)] if isinstance(old, list) else _format(v, u)
    return data


def apply_overrides(design: dict, overrides: dict[str, object]) -> dict:
    """A copy of the design table with ``{"drive.voltage": "12 V", …}`` set at their keys.

    Values are strings with units (or bare numbers for dimensionless keys), as in a file.
    """
    keys, values, units = [], [], []
    for key, text in overrides.items():
        if isinstance(text, str):
            v, u = split_quantity(text, key)
        else:
            v, u = text, ""
        keys.append(key)
        values.append(v)
        units.append(u)
    return apply_values(design, keys, values, units)
