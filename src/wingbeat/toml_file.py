"""Read a design file's TOML (no JAX: ``wingbeat check`` reports a missing file or a
syntax error before anything heavy is imported)."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from wingbeat.errors import DesignFileError

__all__ = ["read_toml"]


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
