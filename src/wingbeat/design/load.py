"""Read, validate and resolve design files.

``load_design(path)`` → a resolved design: the validated tables in SI plus what is
built from them (:class:`~wingbeat.design.vehicle.ResolvedVehicle` for a composable
design, with its ``system`` and its resolved ``[variants.*]``; the per-paper kind
``hybrid-actuator`` has its own). Every problem
raises :class:`~wingbeat.errors.DesignError` (key path, value, what is allowed),
:class:`~wingbeat.errors.AssemblyError` (geometry that cannot assemble) or
:class:`~wingbeat.errors.DesignFileError` (missing file, TOML syntax).
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from wingbeat.design import hybrid_actuator, vehicle
from wingbeat.design.components import FAMILIES
from wingbeat.design.hybrid_actuator import ResolvedHybridActuator
from wingbeat.design.kind import is_vehicle, kind_of
from wingbeat.design.values import apply_overrides
from wingbeat.design.vehicle import ResolvedVehicle
from wingbeat.errors import AssemblyError, DesignError
from wingbeat.toml_file import read_toml


@dataclass(frozen=True)
class DesignKind:
    """A design kind: its schema (pydantic model) and ``resolve(design, source)``."""

    schema: type[BaseModel]
    resolve: Callable


KINDS: dict[str, DesignKind] = {
    "hybrid-actuator": DesignKind(hybrid_actuator.HybridActuatorDesign, hybrid_actuator.resolve),
    "vehicle": DesignKind(vehicle.VehicleDesign, vehicle.resolve),
}
"""The one place a design kind is registered (with its studies in :data:`wingbeat.studies.STUDIES`
and its reports in :data:`wingbeat.reports.REPORTS`)."""


def validate(
    data: dict[str, Any], source: str = "<design>"
) -> ResolvedHybridActuator | ResolvedVehicle:
    """Validate a parsed design table and build its derived objects.

    Raises
    ------
    DesignError, AssemblyError
    """
    kind = kind_of(data)
    per_paper = sorted(set(KINDS) - {"vehicle"})
    if not is_vehicle(data) and not (isinstance(kind, str) and kind in per_paper):
        raise DesignError(
            "meta.kind", kind, "unknown design kind",
            f"one of {per_paper}, or no meta.kind for a composable design of component "
            "tables (docs/design-files.md; crank-drive designs are written that way now)",
        )  # fmt: skip
    entry = KINDS[kind]
    try:
        design = entry.schema.model_validate(data)
    except ValidationError as exc:
        raise _first_error(exc, data, entry.schema) from None
    resolved = entry.resolve(design, source)
    if isinstance(resolved, ResolvedVehicle) and design.variants:
        resolved = dataclasses.replace(resolved, variants=_variants(design, data, source))
    return resolved


def _variants(design, data: dict, source: str) -> tuple:
    """Each ``[variants.NAME]``: the file's tables with its ``set`` applied, validated and
    resolved like a design file; errors name ``variants.NAME.set.KEY``."""
    base = {k: v for k, v in data.items() if k != "variants"}
    out = []
    for name, var in design.variants.items():
        where = f"variants.{name}.set"
        try:
            resolved = validate(apply_overrides(base, var.set), source)
        except DesignError as err:
            hit = next((k for k in var.set if err.key == k or err.key.startswith(k + ".")), None)
            key = f"{where}.{err.key}" if hit else f"{where} (gives {err.key})"
            raise DesignError(key, err.value, err.problem, err.allowed) from None
        except AssemblyError as err:
            raise AssemblyError(f"{where}: {err}") from None
        out.append(vehicle.Variant(name, var.label or name, resolved))
    return tuple(out)


def load_design(
    path: str | Path, overrides: dict[str, object] | None = None
) -> ResolvedHybridActuator | ResolvedVehicle:
    """Read and validate a design file (see :func:`validate`).

    ``overrides`` sets values at dotted keys before validation, as a user would write
    them: ``load_design(path, {"drive.voltage": "12 V"})`` (the file is not changed).
    """
    data = read_toml(path)
    if overrides:
        data = apply_overrides(data, overrides)
    return validate(data, source=str(path))


def _first_error(exc: ValidationError, data: dict, schema) -> DesignError:
    errors = exc.errors(include_url=False)
    # A misspelt key shows up twice (unknown + missing): report the unknown key, the typo.
    err = next((e for e in errors if e.get("type") == "extra_forbidden"), errors[0])
    loc = _data_loc(data, err.get("loc", ()))
    key = ".".join(_loc_part(p) for p in loc).replace(".[", "[") or "<root>"
    value = _lookup(data, loc)
    etype = err.get("type", "")
    msg = err.get("msg", "invalid value")
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    if etype == "extra_forbidden":
        return DesignError(key, value, "unknown key", _allowed_keys(loc, schema, data))
    if etype == "missing":
        return DesignError(key, None, "required key is missing", "add it to the design file")
    if etype in ("union_tag_invalid", "union_tag_not_found"):
        tags = (err.get("ctx") or {}).get("expected_tags") or ", ".join(
            repr(t) for t in FAMILIES.get(key, {})
        )
        got = value.get("type") if isinstance(value, dict) else value
        problem = "unknown component type" if etype == "union_tag_invalid" else "needs a type"
        return DesignError(f"{key}.type", got, problem, f"one of {tags}")
    return DesignError(key, value, msg)


def _data_loc(data, loc) -> tuple:
    """``loc`` without the tags pydantic inserts for a component table's ``type``."""
    out, cur = [], data
    for p in loc:
        if isinstance(cur, dict) and p not in cur and cur.get("type") == p:
            continue  # the discriminator tag, not a key of the file
        out.append(p)
        try:
            cur = cur[p]
        except (KeyError, IndexError, TypeError):
            cur = None
    return tuple(out)


def _loc_part(p) -> str:
    return f"[{p}]" if isinstance(p, int) else str(p)


def _lookup(data, loc):
    cur = data
    for p in loc:
        try:
            cur = cur[p]
        except (KeyError, IndexError, TypeError):
            return None
    return cur


def _type_field(model):
    field = model.model_fields.get("type")
    return field.annotation if field is not None else None


def _models_in(ann) -> list:
    """The pydantic models an annotation admits (through Optional, Union, Annotated)."""
    if hasattr(ann, "model_fields"):
        return [ann]
    out = []
    for a in typing.get_args(ann):
        out += _models_in(a)
    return out


def _allowed_keys(loc, schema, data) -> str:
    """List the keys the schema allows in the table that holds ``loc[-1]``."""
    skip = False
    cur = data
    for p in loc[:-1]:
        cur = _lookup(cur, (p,))
        if isinstance(p, int) or skip:
            skip = False
            continue
        field = schema.model_fields.get(p)
        ann = field.annotation if field is not None else None
        if typing.get_origin(ann) is dict:  # [wings.NAME]: the next part is a user key
            ann, skip = typing.get_args(ann)[1], True
        subs = _models_in(ann)
        if len(subs) > 1 and isinstance(cur, dict):  # a component table: choose by its type
            tag = cur.get("type")
            subs = [m for m in subs if tag in typing.get_args(_type_field(m))] or subs
        if not subs:
            return "see docs/design-files.md"
        schema = subs[0]
    return "allowed keys: " + ", ".join(schema.model_fields)
