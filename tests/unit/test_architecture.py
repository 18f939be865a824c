"""The layering of the package (docs/architecture.md), checked on the source text.

Data flows one way — components → systems → design/build → solvers → studies →
reports → cases → CLI — so no module may import a module of a higher layer (at the
top of the file or inside a function), module-level imports have no cycle, and the
report modules call no solver. These are static checks of the import statements
(no module is imported here), so they are cheap and exact.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src" / "wingbeat"

#: rank of each top-level part of the package; a module may import only ranks <= its own
LAYERS = {
    "": 0,  # wingbeat/__init__.py
    "_jaxconfig": 0,
    "concrete": 0,
    "errors": 0,
    "units": 0,
    "quantities": 0,
    "toml_file": 0,
    "problem_file": 0,
    "programs": 0,  # the store of traced programs (imports only jax and equinox)
    "xp": 0,  # the array namespace for numbers, CasADi symbols and JAX arrays
    "engine": 0,  # the CasADi + SUNDIALS engine (numpy, casadi only)
    "geometry": 1,
    "aero": 1,
    "mechanisms": 1,
    "actuators": 1,
    "structures": 1,
    "sensing": 1,
    "dynamics": 2,
    "control": 2,
    "design": 3,
    "analysis": 4,
    "studies": 5,
    "reports": 6,
    "cases": 7,
    "cli": 8,
}


def _modules():
    out = {}
    for p in sorted(SRC.rglob("*.py")):
        parts = p.relative_to(SRC.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = p
    return out


MODULES = _modules()


def _layer(module: str) -> int:
    parts = module.split(".")
    top = parts[1] if len(parts) > 1 else ""
    assert top in LAYERS, f"{module}: package part {top!r} has no layer in this test"
    return LAYERS[top]


def _imports(path: Path, module: str):
    """(imported module, names, at module level?) for every wingbeat import in the file."""
    tree = ast.parse(path.read_text())
    top_level = {id(n) for n in tree.body}
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:  # relative import
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "wingbeat":
                continue
            names = [a.name for a in node.names]
            # `from wingbeat.x import submodule` imports the submodule
            subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in MODULES]
            for t in subs or [target]:
                found.append((t, names, id(node) in top_level))
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "wingbeat":
                    found.append((a.name, [], id(node) in top_level))
    return found


GRAPH = {m: _imports(p, m) for m, p in MODULES.items()}


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_upward_import(module):
    here = _layer(module)
    for target, _, _ in GRAPH[module]:
        assert _layer(target) <= here, (
            f"{module} (layer {here}) imports {target} (layer {_layer(target)}): "
            "data flows one way, see docs/architecture.md"
        )


def test_module_level_imports_have_no_cycle():
    edges = {
        m: {t for t, _, top in deps if top and t in MODULES and t != m} for m, deps in GRAPH.items()
    }
    # a package's __init__ importing its own submodules is not a cycle of modules
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for t in edges[m]:
            if state.get(t) == 1:
                cycles.append(stack[stack.index(t) :] + [t])
            elif t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in edges:
        if m not in state:
            visit(m)
    assert not cycles, f"import cycles: {cycles}"


#: pure functions of study results (no solver inside) that reports may call
DERIVED = {
    "yaw_reduction_pct", "amplitude_difference", "delta2_key", "difference_variation",
    "kinematic_stroke_at", "resonance", "yaw_acceleration", "yaw_torque",
}  # fmt: skip


def test_reports_call_no_solver():
    """Report modules may import result classes, constants and pure derived quantities
    from solvers and studies, never a function that computes a solution (everything they
    show comes from a study's result)."""
    for module, deps in GRAPH.items():
        if not module.startswith("wingbeat.reports"):
            continue
        for target, names, _ in deps:
            lower = [n for n in names if not n[:1].isupper()]
            if target.startswith(("wingbeat.analysis", "wingbeat.design", "wingbeat.dynamics")):
                assert not lower, f"{module} imports {lower} from {target}"
            if target.startswith("wingbeat.studies"):
                assert set(lower) <= DERIVED, (
                    f"{module} imports {set(lower) - DERIVED} from {target}"
                )


def test_no_dispatch_on_kind_and_one_periodic_orbit():
    src = {m: p.read_text() for m, p in MODULES.items()}
    on_kind = re.compile(r"(?<![\w.])kind\s*[!=]=")  # a design-kind branch (not strength_kind)
    assert not [m for m, s in src.items() if on_kind.search(s)]
    defs = [
        m
        for m, s in src.items()
        for node in ast.walk(ast.parse(s))
        if isinstance(node, ast.FunctionDef) and node.name == "periodic_orbit"
    ]
    # the JAX solver and its CasADi replacement, until the port (issue 37) retires the first
    assert sorted(defs) == ["wingbeat.analysis.periodic", "wingbeat.engine.orbit"]
