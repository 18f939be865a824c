"""Set values in a TOML design file's text, keeping its comments, order and layout.

``set_values(text, {"wings.rotation.hinge_stiffness": '"4.2290 uN*m/rad"'})`` replaces
the value of ``hinge_stiffness`` under the ``[wings.rotation]`` header (or adds the line
right after the header when the key is not there yet) and leaves every other line, comment and blank line as it was.
The result is checked to parse and to hold the new values. Keys must live in a
``[table]`` header of their own (``a.b.c`` → header ``[a.b]``, key ``c``) or at the top
level; a key inside an inline table or an array of tables raises ``ValueError``. A part
of the key may be quoted, as in TOML: ``variants.test_wing.set."wings.span"`` is the key
``"wings.span"`` under ``[variants.test_wing.set]``.
"""

from __future__ import annotations

import re
import tomllib

_HEADER = re.compile(r"^\s*\[([^\[\]]+)\]\s*(#.*)?$")


def _split_value_comment(rest: str) -> tuple[str, str]:
    """Split ``'"4.2 uN*m/rad"   # note'`` into the value and the trailing comment."""
    in_str, quote, escaped = False, "", False
    for i, ch in enumerate(rest):
        if in_str:
            if escaped:
                escaped = False
            elif ch == "\\" and quote == '"':
                escaped = True
            elif ch == quote:
                in_str = False
        elif ch in "\"'":
            in_str, quote = True, ch
        elif ch == "#":
            return rest[:i].rstrip(), rest[i:]
    return rest.rstrip(), ""


def _dotted(header: str) -> str:
    """``" a . b "`` -> ``"a.b"`` (TOML allows blanks around the dots of a bare header)."""
    return ".".join(part.strip() for part in header.split("."))


def _key_parts(key: str) -> list[str]:
    """``'a.b."c.d"'`` -> ``["a", "b", '"c.d"']``: split at the dots outside quotes."""
    parts, cur, quote = [], "", ""
    for ch in key:
        if quote:
            cur += ch
            if ch == quote:
                quote = ""
        elif ch in "\"'":
            quote, cur = ch, cur + ch
        elif ch == ".":
            parts.append(cur.strip())
            cur = ""
        else:
            cur += ch
    parts.append(cur.strip())
    return parts


def set_values(text: str, values: dict[str, str]) -> str:
    """Return ``text`` with each dotted key set to the TOML literal given (e.g. ``'"2 mm"'``)."""
    lines = text.splitlines(keepends=True)
    for key, literal in values.items():
        parts = _key_parts(key)
        table, leaf = ".".join(parts[:-1]), parts[-1]
        start, end = 0, len(lines)
        if table:
            hdr = [
                i
                for i, ln in enumerate(lines)
                if (m := _HEADER.match(ln)) and _dotted(m.group(1)) == table
            ]
            if not hdr:
                raise ValueError(f"{key}: no [{table}] table in the file")
            start = hdr[0] + 1
        nxt = [
            i
            for i in range(start, len(lines))
            if _HEADER.match(lines[i]) or lines[i].lstrip().startswith("[[")
        ]
        end = nxt[0] if nxt else len(lines)
        pat = re.compile(rf"^(\s*{re.escape(leaf)}\s*=\s*)(.*?)(\r?\n)?$")
        for i in range(start, end):
            m = pat.match(lines[i])
            if m:
                value, comment = _split_value_comment(m.group(2))
                gap = " " * max(1, len(m.group(2)) - len(value) - len(comment)) if comment else ""
                lines[i] = f"{m.group(1)}{literal}{gap}{comment}{m.group(3) or ''}"
                break
        else:
            if start and not lines[start - 1].endswith("\n"):
                lines[start - 1] += "\n"
            lines.insert(start, f"{leaf} = {literal}\n")
    out = "".join(lines)
    data = tomllib.loads(out)
    for key, literal in values.items():
        cur = data
        for part in (p.strip("\"'") for p in _key_parts(key)):
            cur = cur.get(part) if isinstance(cur, dict) else None
        if cur != tomllib.loads(f"v = {literal}")["v"]:
            raise ValueError(f"{key}: could not be set in the file's text")
    return out
