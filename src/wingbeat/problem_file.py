"""Read an optimisation problem file and the design it names (``wingbeat optimize``),
without importing JAX: the CLI refuses a missing or unreadable file at once. The problem
itself is checked by :func:`wingbeat.studies.optimize.prepare_optimization`."""

from __future__ import annotations

from pathlib import Path

from wingbeat.errors import DesignError

__all__ = ["load_problem"]


def load_problem(
    path: str | Path, named: dict[str, Path] | None = None
) -> tuple[dict, dict, str, str]:
    """Read a problem file and its design: (problem table, design table, design source,
    design text). ``optimize.design`` is a name in ``named`` (the CLI passes the bundled
    cases' design files) or a file path relative to the problem file. DesignFileError /
    DesignError if either cannot be read."""
    from wingbeat.toml_file import read_toml

    named = named or {}
    path = Path(path)
    problem = read_toml(path)
    name = (problem.get("optimize") or {}).get("design") if isinstance(problem, dict) else None
    if not isinstance(name, str) or not name.strip():
        raise DesignError("optimize.design", name, "required: the design to optimise",
                          "a bundled case name or a design file")  # fmt: skip
    dpath = named.get(name, path.parent / name)
    if not dpath.is_file():
        cases = f"one of {', '.join(named)} or " if named else ""
        raise DesignError("optimize.design", name, "is not a bundled case and no such file",
                          f"{cases}a design file relative to {path}")  # fmt: skip
    data = read_toml(dpath)
    return problem, data, str(dpath), dpath.read_text()
