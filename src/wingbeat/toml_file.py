"""Read a design file's TOML (no JAX: ``wingbeat check`` reports a missing file or a
syntax error before anything heavy is imported)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

from wingbeat.errors import DesignFileError

__all__ = ["read_toml"]


MAX_BYTES = 1_000_000
"""Largest design file read [bytes]: design files are a few kB; anything this big is not one."""

MAX_KEY_PARTS = 64
"""Most parts of one dotted key (``a.b.c`` has 3) read: the TOML parser's time and memory
grow with the square of a dotted key's length (20,000 parts: 1.6 GB), so longer ones are
refused before it runs."""

_PART = r"(?:(?<![A-Za-z0-9_-])[A-Za-z0-9_-]++|\"[^\"\n]*+\"|'[^'\n]*+')"
_LONG_KEY = re.compile(rf"(?:{_PART}[ \t]*+\.[ \t]*+){{{MAX_KEY_PARTS},}}")


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML design file (UTF-8, at most :data:`MAX_BYTES`).

    A missing or unreadable file, one that is too big, not UTF-8, not valid TOML or
    nested deeper than the parser can follow raises :class:`DesignFileError` (one line
    naming the file and the problem).
    """
    p = Path(path)
    if not str(path).strip():
        raise DesignFileError("the design file name is empty: give a file or a bundled case")
    if not p.is_file():
        raise DesignFileError(f"{p}: design file not found")
    try:
        if p.stat().st_size > MAX_BYTES:
            raise DesignFileError(
                f"{p}: {p.stat().st_size / 1e6:.1f} MB is too big for a design file "
                f"(at most {MAX_BYTES / 1e6:g} MB)"
            )
        raw = p.read_bytes()
    except OSError as exc:
        raise DesignFileError(f"{p}: cannot read ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DesignFileError(
            f"{p}: not UTF-8 text (byte {exc.start}: {raw[exc.start : exc.start + 1]!r}); "
            "save the file as UTF-8"
        ) from None
    long_key = _LONG_KEY.search(text)
    if long_key is not None:
        line = text.count("\n", 0, long_key.start()) + 1
        raise DesignFileError(
            f"{p}: line {line}: a dotted key of more than {MAX_KEY_PARTS} parts "
            "(design files nest a few tables deep)"
        )
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignFileError(f"{p}: not valid TOML ({exc})") from None
    except RecursionError:
        raise DesignFileError(f"{p}: not valid TOML (nested too deeply to read)") from None
