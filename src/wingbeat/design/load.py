"""Read, validate and resolve design files.

``load_design(path)`` → a :class:`~wingbeat.design.vehicle.ResolvedVehicle`: the
validated component tables in SI, the ``system`` built from them and the resolved
``[variants.*]``. Every problem
raises :class:`~wingbeat.errors.DesignError` (key path, value, what is allowed),
:class:`~wingbeat.errors.AssemblyError` (geometry that cannot assemble) or
:class:`~wingbeat.errors.DesignFileError` (missing file, TOML syntax).
"""

from __future__ import annotations

import dataclasses
import json
import re
import typing
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from wingbeat.design import vehicle
from wingbeat.design.components import FAMILIES
from wingbeat.design.values import apply_overrides
from wingbeat.design.vehicle import ResolvedVehicle
from wingbeat.errors import AssemblyError, DesignError
from wingbeat.toml_file import read_toml

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def validate(
    data: dict[str, Any],
    source: str = "<design>",
    trials: tuple[str, ...] | None = None,
    trial: str = "design",
) -> ResolvedVehicle:
    """Validate a parsed design table and build its system (and its variants).

    ``trials`` names the trials a study may refer to when ``data`` is a variant of another
    design (its ``"design"`` and variants), and ``trial`` which of them ``data`` is; by
    default the design's own, and ``"design"``.

    Raises
    ------
    DesignError, AssemblyError
    """
    meta = data.get("meta") if isinstance(data, dict) else None
    if isinstance(meta, dict) and "kind" in meta:
        raise DesignError(
            "meta.kind", meta["kind"], "designs have no kind: they are sets of component tables",
            "remove meta.kind and write the design as [actuator], [drive], [transmission], "
            "[wings], [aerodynamics] tables (docs/design-files.md; the bundled cases' files "
            "are examples)",
        )  # fmt: skip
    schema = vehicle.VehicleDesign
    try:
        design = schema.model_validate(data)
    except ValidationError as exc:
        raise _first_error(exc, data, schema) from None
    resolved = vehicle.resolve(design, source, trials, trial)
    if design.variants:
        resolved = dataclasses.replace(resolved, variants=_variants(design, data, source))
    return resolved


def _variants(design, data: dict, source: str) -> tuple:
    """Each ``[variants.NAME]``: the file's tables with its ``set`` applied, validated and
    resolved like a design file — its studies too, so a variant that a study cannot run
    is refused (a study's reference to a trial is checked against the parent design's
    trials); errors name ``variants.NAME.set.KEY``."""
    base = {k: v for k, v in data.items() if k != "variants"}
    trials = ("design", *design.variants)
    out = []
    for name, var in design.variants.items():
        where = f"variants.{name}.set"
        try:
            resolved = validate(apply_overrides(base, var.set), source, trials, name)
        except DesignError as err:
            hit = next((k for k in var.set if err.key == k or err.key.startswith(k + ".")), None)
            if hit:
                key = f"{where}.{err.key}"
            elif err.key.startswith("studies."):  # a study this variant cannot run
                key = f"{err.key} (for variants.{name})"
            else:
                key = f"{where} (gives {err.key})"
            raise DesignError(key, err.value, err.problem, err.allowed) from None
        except AssemblyError as err:
            raise AssemblyError(f"{where}: {err}") from None
        out.append(vehicle.Variant(name, var.label or name, resolved))
    return tuple(out)


def load_design(path: str | Path, overrides: dict[str, object] | None = None) -> ResolvedVehicle:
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
    """One part of a key path as the file spells it: ``[3]`` for a list index, the bare
    key, or the quoted key if it is not bare (``" "``, ``"a.b"``)."""
    if isinstance(p, int):
        return f"[{p}]"
    p = str(p)
    return p if _BARE_KEY.fullmatch(p) else json.dumps(p, ensure_ascii=False)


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
