"""Mutations of design files for fuzzing ``read_toml`` + ``validate`` (issue 19).

Shared by the bounded fuzz test (tests/unit/test_fuzz_designs.py, which imports this
module from its own folder) and the long-running fuzzer (benchmarks/fuzz_designs.py,
which puts tests/unit on ``sys.path``). Nothing here imports wingbeat's design layer
or JAX: it only reads the bundled design files' text and makes mutants of it.

Every mutation is a function of a ``random.Random`` (reproducible from its seed) and
returns a :class:`Mutant`: the bytes of a design file and a one-line description of
what was changed (the key and the value, or the byte edit).

- Key-level mutations work on the parsed TOML (delete a key, add an unknown key,
  replace a value by a value of another type, a non-finite, negative, zero or huge
  quantity, an exponent tower, a long or unicode string, wrong units, another value of
  the same file, path-like ``meta.name``; swap two tables; duplicate or add a variant)
  and are written back with :func:`dumps` (a small TOML emitter: tomli_w is not a
  dependency).
- Byte-level mutations work on the file's text (flip, insert or delete bytes,
  truncate, non-UTF-8 bytes, deep nesting).
"""

from __future__ import annotations

import copy
import datetime as dt
import math
import random
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
DESIGN_FILES: tuple[Path, ...] = tuple(
    sorted((ROOT / "src" / "wingbeat" / "cases").glob("*.toml"))
    + sorted((ROOT / "docs" / "examples").glob("*.toml"))
)
"""Every bundled design: the cases' files and the documentation's examples."""


@dataclass(frozen=True)
class Mutant:
    """A mutated design file: ``content`` (bytes) made from ``base`` by ``mutation``
    (its family, e.g. ``replace:huge``), ``detail`` says exactly what changed."""

    base: str
    mutation: str
    detail: str
    content: bytes


def bundled_designs() -> dict[str, str]:
    """``{file stem: text}`` of every bundled design file."""
    return {p.stem: p.read_text(encoding="utf-8") for p in DESIGN_FILES}


# ----------------------------------------------------------------------------------------
# a small TOML emitter (the value types the mutations make)
# ----------------------------------------------------------------------------------------
_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _str(s: str) -> str:
    out = []
    for ch in s:
        o = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif o < 0x20 or o == 0x7F:
            out.append(f"\\u{o:04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _key(k: str) -> str:
    return k if _BARE_KEY.match(k) else _str(k)


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _str(v)
    if isinstance(v, dt.datetime | dt.date | dt.time):
        return v.isoformat()
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(str(k))} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def dumps(data: dict[str, Any]) -> str:
    """TOML text of ``data``: scalars and arrays as ``key = value``, tables as
    ``[a.b]`` sections (tables inside arrays as inline tables)."""
    lines: list[str] = []

    def table(d: dict, prefix: tuple[str, ...]) -> None:
        subs = [(k, v) for k, v in d.items() if isinstance(v, dict)]
        plain = [(k, v) for k, v in d.items() if not isinstance(v, dict)]
        if prefix and (plain or not subs):
            lines.append("[" + ".".join(_key(p) for p in prefix) + "]")
        for k, v in plain:
            lines.append(f"{_key(str(k))} = {_value(v)}")
        if plain or (prefix and not subs):
            lines.append("")
        for k, v in subs:
            table(v, (*prefix, str(k)))

    table(data, ())
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------------------
# paths into the parsed file
# ----------------------------------------------------------------------------------------
Path_ = tuple  # a path of dict keys (str) and list indices (int)


def paths(data: Any, prefix: Path_ = ()) -> list[Path_]:
    """Every key and array element of ``data``, depth first (tables included)."""
    out: list[Path_] = []
    items = data.items() if isinstance(data, dict) else enumerate(data)
    for k, v in items:
        p = (*prefix, k)
        out.append(p)
        if isinstance(v, dict | list):
            out += paths(v, p)
    return out


def dotted(path: Path_) -> str:
    """``("a", "b", 0, "c")`` -> ``a.b[0].c``."""
    s = ""
    for p in path:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else str(p))
    return s or "<root>"


def _get(data: Any, path: Path_) -> Any:
    for p in path:
        data = data[p]
    return data


def _set(data: Any, path: Path_, value: Any) -> None:
    _get(data, path[:-1])[path[-1]] = value


def _short(v: Any, n: int = 80) -> str:
    r = repr(v)
    return r if len(r) <= n else f"{r[: n // 2]}...<{len(r)} chars>...{r[-n // 4 :]}"


# ----------------------------------------------------------------------------------------
# replacement values
# ----------------------------------------------------------------------------------------
_QUANTITY = re.compile(r"^\s*([-+0-9.eE_]+)\s*(.*)$")
OTHER_UNITS = ["kg", "V", "Hz", "deg", "m", "s", "N", "N*m", "ohm", "degC", "delta_degC",
               "%", "dimensionless", "m/s", "g*cm**2", "mN/mm", "1/s", "rpm", "parsec",
               "K", "dB", "bit", "m**0.5", "m**-1", "N*m/A", "kg/m**3"]  # fmt: skip
UNICODE = ["２４ V", "24 µV", "24 μm", "10 Ω", "🦋", "\u202e24 V", "24\u00a0V", "24\u2009mm",
           "e\u0301", "1\u2044 2 m", "١٢ mm", "ℌz", "\ufeff24 V", "𝟐𝟒 V", "24 V\u200b",
           "ﬁ", "ß", "İ"]  # fmt: skip
PATHLIKE = ["../x", "/abs", "a\u0000b", "a/b", ".", "..", "", " ", "~", "C:\\x", "con", "x" * 300,
            "a\nb", "-rf", "*", "a\\..\\b", "./", "\u0000"]  # fmt: skip


def _unit_of(v: Any) -> tuple[str | None, str]:
    """``"24 V"`` -> ("24", "V"); anything else (None, "")."""
    if isinstance(v, str):
        m = _QUANTITY.match(v)
        if m:
            return m.group(1), m.group(2)
    return None, ""


def _with_unit(number: str, unit: str) -> str:
    return f"{number} {unit}".strip()


VALUE_KINDS = ("bool", "int", "float", "string", "list", "table", "datetime", "nonfinite",
               "negative", "zero", "huge", "tower", "long", "units", "other", "empty",
               "unicode", "pathlike")  # fmt: skip
"""The families of replacement values (:func:`replacement`)."""


def replacement(rng: random.Random, kind: str, old: Any, data: dict, path: Path_) -> Any:
    """A value of family ``kind`` to put where ``old`` is (see :data:`VALUE_KINDS`)."""
    old = "1 mm" if old is None else old  # a new key: TOML has no null
    num, unit = _unit_of(old)
    unit = unit or rng.choice(["V", "mm", "Hz", "", "kg*m**2"])
    if kind == "bool":
        return rng.choice([True, False])
    if kind == "int":
        return rng.choice([0, 1, -1, 7, 2**63 - 1, -(2**63), 10**30, 2**1024])
    if kind == "float":
        return rng.choice([0.0, -0.0, 1.5, -1.5, 1e308, 5e-324, 1e-300, 0.1])
    if kind == "string":
        return rng.choice(["hello", "1", "24 V", "true", "none", "[]", "1 mm", "kinematic"])
    if kind == "list":
        return rng.choice([[], [1, 2], ["1 mm", "2 mm"], [[]], [{}], [True], [old], [old, old]])
    if kind == "table":
        return rng.choice([{}, {"type": "x"}, {"a": 1}, {"type": old}, {"value": old}])
    if kind == "datetime":
        return rng.choice([dt.datetime(2024, 1, 1, 12, 0), dt.date(2024, 1, 1),
                           dt.time(12, 0), dt.datetime(2024, 1, 1, tzinfo=dt.UTC)])  # fmt: skip
    if kind == "nonfinite":
        word = rng.choice(["nan", "inf", "-inf", "NaN", "Infinity", "-infinity"])
        return rng.choice([float(word), _with_unit(word, unit)])
    if kind == "negative":
        if num is not None:
            return _with_unit("-" + num.lstrip("+-"), unit)
        if isinstance(old, int | float) and not isinstance(old, bool):
            return -abs(old) if old else -1
        return _with_unit("-1", unit)
    if kind == "zero":
        return rng.choice([_with_unit("0", unit), _with_unit("-0", unit), 0, 0.0])
    if kind == "huge":
        return rng.choice([_with_unit("1e308", unit), _with_unit("2**1024", unit),
                           _with_unit("1e308*10", unit), _with_unit("1e-320", unit), 1e308,
                           2**1024, _with_unit("9" * 400, unit)])  # fmt: skip
    if kind == "tower":
        base = rng.choice(["10**10**10", "9**9**9", "2**2**2**2**2**2", "10**(10**10)",
                           "(10**10)**(10**10)", "10**-10**10"])  # fmt: skip
        return _with_unit(base, rng.choice([unit, "m/s", "V"]))
    if kind == "long":
        n = rng.choice([1000, 5000, 20000])
        return rng.choice(["x" * n, "1" * n + " " + unit, "(" * n + "1", "1 " + "m*" * n + "m",
                           "1 " + "m/" * n + "m", "-" * n + "1 m", "1" + "e1" * n])  # fmt: skip
    if kind == "units":
        return _with_unit(num or rng.choice(["1", "0.5", "24"]), rng.choice(OTHER_UNITS))
    if kind == "other":
        leaves = [p for p in paths(data) if not isinstance(_get(data, p), dict | list)]
        return copy.deepcopy(_get(data, rng.choice(leaves))) if leaves else old
    if kind == "empty":
        return rng.choice(["", " ", "\t", _with_unit("", unit)])
    if kind == "unicode":
        return rng.choice(UNICODE)
    if kind == "pathlike":
        return rng.choice(PATHLIKE)
    raise ValueError(kind)


# ----------------------------------------------------------------------------------------
# key-level mutations (on the parsed file)
# ----------------------------------------------------------------------------------------
def _tables(data: dict) -> list[Path_]:
    return [p for p in paths(data) if isinstance(_get(data, p), dict)]


def replace_value(rng: random.Random, data: dict, kinds=VALUE_KINDS) -> tuple[str, str]:
    """Replace one key's or array element's value by one of family ``kinds``."""
    kind = rng.choice(kinds)
    if kind == "pathlike" and rng.random() < 0.7:
        path: Path_ = ("meta", "name")
        if not isinstance(data.get("meta"), dict):
            data["meta"] = {}
    else:
        path = rng.choice(paths(data))
    old = _get(data, path) if _has(data, path) else None
    new = replacement(rng, kind, old, data, path)
    _set(data, path, new)
    return f"replace:{kind}", f"{dotted(path)} = {_short(new)} (was {_short(old, 40)})"


def _has(data: Any, path: Path_) -> bool:
    try:
        _get(data, path)
        return True
    except (KeyError, IndexError, TypeError):
        return False


def delete_key(rng: random.Random, data: dict, kinds=VALUE_KINDS) -> tuple[str, str]:
    path = rng.choice(paths(data))
    del _get(data, path[:-1])[path[-1]]
    return "delete", f"deleted {dotted(path)}"


def add_unknown_key(rng: random.Random, data: dict, kinds=VALUE_KINDS) -> tuple[str, str]:
    tables = [(), *_tables(data)]
    where = rng.choice(tables)
    name = rng.choice(["unknown", "typo_key", "", " ", "type", "__class__", "model_config",
                       "meta", "a.b", "😀", "0", "validate", "__dict__"])  # fmt: skip
    table = _get(data, where)
    value = replacement(rng, rng.choice(kinds), table.get(name), data, (*where, name))
    table[name] = value
    return "add-key", f"{dotted((*where, name))} = {_short(value)}"


def swap_tables(rng: random.Random, data: dict, kinds=VALUE_KINDS) -> tuple[str, str]:
    tables = _tables(data)
    if len(tables) < 2:
        return delete_key(rng, data)
    a, b = rng.sample(tables, 2)
    if a[: len(b)] == b or b[: len(a)] == a:  # one inside the other: copy instead
        va = copy.deepcopy(_get(data, a))
        _set(data, b, va)
        return "swap-tables", f"{dotted(b)} = copy of {dotted(a)}"
    va, vb = _get(data, a), _get(data, b)
    _set(data, a, vb)
    _set(data, b, va)
    return "swap-tables", f"swapped {dotted(a)} and {dotted(b)}"


def duplicate_variant(rng: random.Random, data: dict, kinds=VALUE_KINDS) -> tuple[str, str]:
    """Copy a ``[variants.*]`` table under a new name, or add a variant whose ``set``
    overrides a random key (existing or not) with a random value."""
    variants = data.get("variants")
    if isinstance(variants, dict) and variants and rng.random() < 0.4:
        name = rng.choice(list(variants))
        new = rng.choice(["copy", name.upper(), "", "a b", "x" * 200])
        variants[new] = copy.deepcopy(variants[name])
        return "variant", f"variants.{new} = copy of variants.{name}"
    leaves = [p for p in paths(data) if all(isinstance(x, str) for x in p)]
    key = rng.choice([*(".".join(p) for p in leaves),
                      "", ".", "a..b", "meta", "variants", "variants.x.set", "nope.nope",
                      "wings.left.extra", "drive.type", "solver.rtol"])  # fmt: skip
    old = _get(data, tuple(key.split("."))) if _has(data, tuple(key.split("."))) else None
    value = replacement(rng, rng.choice(kinds), old, data, ())
    if not isinstance(data.get("variants"), dict):
        data["variants"] = {}
    data["variants"]["fuzz"] = {"label": "fuzz", "set": {key: value}}
    return "variant", f'variants.fuzz.set."{key}" = {_short(value)}'


KEY_MUTATIONS = {
    "replace": replace_value,
    "delete": delete_key,
    "add-key": add_unknown_key,
    "swap-tables": swap_tables,
    "variant": duplicate_variant,
}
KEY_WEIGHTS = {"replace": 10, "delete": 3, "add-key": 2, "swap-tables": 1, "variant": 2}


def key_mutant(rng: random.Random, base: str, text: str, n: int = 1, kinds=None) -> Mutant:
    """``n`` key-level mutations of the design ``text`` (named ``base``), written back as
    TOML; new values are of the families ``kinds`` (default :data:`VALUE_KINDS`)."""
    kinds = kinds or VALUE_KINDS
    data = tomllib.loads(text)
    done, details = [], []
    for _ in range(n):
        if not paths(data):
            data["meta"] = {"name": "x"}
        fn = KEY_MUTATIONS[rng.choices(list(KEY_WEIGHTS), list(KEY_WEIGHTS.values()))[0]]
        kind, detail = fn(rng, data, kinds)
        done.append(kind)
        details.append(detail)
    return Mutant(base, "+".join(done), "; ".join(details), dumps(data).encode("utf-8"))


# ----------------------------------------------------------------------------------------
# byte-level mutations (on the text)
# ----------------------------------------------------------------------------------------
NON_UTF8 = [b"\xff", b"\xfe", b"\xc3", b"\xed\xa0\x80", b"\x80", b"\xc0\xaf", b"\xf8\x88\x80\x80"]
_TOML_BYTES = b"[]{}=\"'.,#\n\\ -+_:0123456789abcdefinatruesl"


def _flip(rng: random.Random, b: bytearray) -> str:
    i = rng.randrange(len(b))
    bit = rng.randrange(8)
    b[i] ^= 1 << bit
    return f"flipped bit {bit} of byte {i}"


def _insert(rng: random.Random, b: bytearray) -> str:
    i = rng.randrange(len(b) + 1)
    ins = bytes(rng.choice(_TOML_BYTES) for _ in range(rng.randint(1, 8)))
    b[i:i] = ins
    return f"inserted {ins!r} at byte {i}"


def _delete(rng: random.Random, b: bytearray) -> str:
    i = rng.randrange(len(b))
    n = rng.randint(1, 16)
    gone = bytes(b[i : i + n])
    del b[i : i + n]
    return f"deleted {gone!r} at byte {i}"


def _truncate(rng: random.Random, b: bytearray) -> str:
    i = rng.randrange(len(b))
    del b[i:]
    return f"truncated at byte {i}"


def _non_utf8(rng: random.Random, b: bytearray) -> str:
    i = rng.randrange(len(b) + 1)
    ins = rng.choice(NON_UTF8)
    b[i:i] = ins
    return f"inserted {ins!r} at byte {i}"


DEPTHS = (50, 500, 1000, 5000, 100_000)
"""How deep :func:`_deep` nests (100,000: a file of a few hundred kB)."""


def _deep(rng: random.Random, b: bytearray, depths=DEPTHS) -> str:
    n = rng.choice(depths)
    form = rng.choice(["array", "inline", "header", "dotted"])
    if form == "array":
        line = "deep = " + "[" * n + "]" * n
    elif form == "inline":
        line = "deep = " + "{a = " * n + "1" + "}" * n
    elif form == "header":
        line = "[" + ".".join(["a"] * n) + "]\nx = 1"
    else:
        line = ".".join(["a"] * n) + " = 1"
    where = "end" if form == "header" else rng.choice(["top", "end"])
    if where == "top":
        b[:0] = (line + "\n").encode()
    else:
        b += ("\n" + line + "\n").encode()
    return f"{form} nested {n} deep ({where})"


BYTE_MUTATIONS = {
    "flip": _flip,
    "insert": _insert,
    "delete-bytes": _delete,
    "truncate": _truncate,
    "non-utf8": _non_utf8,
    "deep": _deep,
}


def byte_mutant(rng: random.Random, base: str, text: str, n: int = 1, depths=DEPTHS) -> Mutant:
    """``n`` byte-level mutations of the design ``text`` (named ``base``); deep nesting
    ``depths`` levels deep."""
    b = bytearray(text.encode("utf-8"))
    kinds, details = [], []
    for _ in range(n):
        kind = rng.choice(list(BYTE_MUTATIONS))
        if not b:
            b += b"x"
        fn = BYTE_MUTATIONS[kind]
        details.append(fn(rng, b, depths) if fn is _deep else fn(rng, b))
        kinds.append(kind)
    return Mutant(base, "bytes:" + "+".join(kinds), "; ".join(details), bytes(b))


def mutant(rng: random.Random, designs: dict[str, str], kinds=None) -> Mutant:
    """One random mutant of one of ``designs``: mostly key-level (1-3 mutations, new values
    of the families ``kinds``), a quarter byte-level (1-3 edits)."""
    base = rng.choice(sorted(designs))
    n = rng.choices([1, 2, 3], [6, 2, 1])[0]
    if rng.random() < 0.25:
        return byte_mutant(rng, base, designs[base], n)
    return key_mutant(rng, base, designs[base], n, kinds)


def mutants(seed: int, count: int, designs: dict[str, str] | None = None):
    """``count`` reproducible mutants from ``seed`` (the i-th depends only on seed and i)."""
    designs = designs if designs is not None else bundled_designs()
    for i in range(count):
        yield mutant(random.Random(f"{seed}:{i}"), designs)
