"""Read, validate and resolve design files.

``load_design(path)`` → :class:`ResolvedCrankDrive` (validated tables in SI plus
the objects built from them: gear train, material, crank-slider). Every problem
raises :class:`~wingbeat.errors.DesignError` (key path, value, what is allowed),
:class:`~wingbeat.errors.AssemblyError` (geometry that cannot assemble) or
:class:`~wingbeat.errors.DesignFileError` (missing file, TOML syntax).
"""

from __future__ import annotations

import tomllib
import typing
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from wingbeat.design import crank_drive, drag_parity, hybrid_actuator
from wingbeat.design.crank_drive import (  # noqa: F401  (re-exported: the public names)
    ResolvedCrankDrive,
    build_crank_drive,
    wing_inertia,
    wing_planform,
)
from wingbeat.design.drag_parity import ResolvedDragParity
from wingbeat.design.hybrid_actuator import ResolvedHybridActuator
from wingbeat.errors import DesignError, DesignFileError


@dataclass(frozen=True)
class DesignKind:
    """A design kind: its schema (pydantic model) and ``resolve(design, source)``."""

    schema: type[BaseModel]
    resolve: Callable


KINDS: dict[str, DesignKind] = {
    "crank-drive": DesignKind(crank_drive.CrankDriveDesign, crank_drive.resolve),
    "drag-parity": DesignKind(drag_parity.DragParityDesign, drag_parity.resolve),
    "hybrid-actuator": DesignKind(hybrid_actuator.HybridActuatorDesign, hybrid_actuator.resolve),
}
"""The one place a design kind is registered (with its studies in :data:`wingbeat.studies.STUDIES`
and its reports in :data:`wingbeat.reports.REPORTS`)."""


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file; missing files and syntax errors raise DesignFileError."""
    p = Path(path)
    if not p.is_file():
        raise DesignFileError(f"{p}: design file not found")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise DesignFileError(f"{p}: not valid TOML ({exc})") from None
    except OSError as exc:
        raise DesignFileError(f"{p}: cannot read ({exc.strerror})") from None


def validate(
    data: dict[str, Any], source: str = "<design>"
) -> ResolvedCrankDrive | ResolvedDragParity | ResolvedHybridActuator:
    """Validate a parsed design table and build its derived objects.

    Raises
    ------
    DesignError, AssemblyError
    """
    meta = data.get("meta")
    kind = meta.get("kind") if isinstance(meta, dict) else None
    if not isinstance(kind, str) or kind not in KINDS:
        raise DesignError(
            "meta.kind", kind, "unknown or missing design kind", f"one of {sorted(KINDS)}"
        )
    entry = KINDS[kind]
    try:
        design = entry.schema.model_validate(data)
    except ValidationError as exc:
        raise _first_error(exc, data, entry.schema) from None
    return entry.resolve(design, source)


def load_design(
    path: str | Path,
) -> ResolvedCrankDrive | ResolvedDragParity | ResolvedHybridActuator:
    """Read and validate a design file (see :func:`validate`)."""
    return validate(read_toml(path), source=str(path))


def _first_error(exc: ValidationError, data: dict, schema) -> DesignError:
    errors = exc.errors(include_url=False)
    # A misspelt key shows up twice (unknown + missing): report the unknown key, the typo.
    err = next((e for e in errors if e.get("type") == "extra_forbidden"), errors[0])
    loc = err.get("loc", ())
    key = ".".join(_loc_part(p) for p in loc).replace(".[", "[") or "<root>"
    value = _lookup(data, loc)
    etype = err.get("type", "")
    msg = err.get("msg", "invalid value")
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    if etype == "extra_forbidden":
        return DesignError(key, value, "unknown key", _allowed_keys(loc, schema))
    if etype == "missing":
        return DesignError(key, None, "required key is missing", "add it to the design file")
    return DesignError(key, value, msg)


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


def _allowed_keys(loc, schema) -> str:
    """List the keys the schema allows in the table that holds ``loc[-1]``."""
    skip = False
    for p in loc[:-1]:
        if isinstance(p, int) or skip:
            skip = False
            continue
        field = schema.model_fields.get(p)
        ann = field.annotation if field is not None else None
        if typing.get_origin(ann) is dict:  # [wings.NAME]: the next part is a user key
            ann, skip = typing.get_args(ann)[1], True
        sub = next(
            (a for a in getattr(ann, "__args__", (ann,)) if hasattr(a, "model_fields")), None
        )
        if sub is None:
            return "see docs/design-files.md"
        schema = sub
    return "allowed keys: " + ", ".join(schema.model_fields)
