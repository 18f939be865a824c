"""Which schema a parsed design table uses (no JAX, no pydantic: cheap to import)."""

from __future__ import annotations

from typing import Any


def is_vehicle(data: dict[str, Any]) -> bool:
    """True for a composable design (component tables, no ``meta.kind``)."""
    meta = data.get("meta") if isinstance(data, dict) else None
    return not (isinstance(meta, dict) and "kind" in meta)


def kind_of(data: dict[str, Any]):
    """The design kind of a parsed table: ``meta.kind`` of a per-paper design (whatever
    its value; :func:`wingbeat.design.load.validate` checks it), or ``"vehicle"`` for a
    composable design."""
    if is_vehicle(data):
        return "vehicle"
    return data["meta"]["kind"]
