"""Reports: tables, figures and files made from study results only (no solver is called here).

Per design kind, a module with ``summary(run) -> dict`` (JSON-able, display units),
``figures(run) -> dict[str, Figure]`` and ``datasets(run) -> dict[str, xarray.Dataset]``;
:mod:`~wingbeat.reports.io` writes them, :mod:`~wingbeat.reports.sweep` plots sweeps.

:data:`REPORTS` is the one place a design kind's report module is registered.
"""

from __future__ import annotations

from importlib import import_module
from types import ModuleType

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
from wingbeat.errors import DesignError

REPORTS: dict[str, str] = {
    "vehicle": "wingbeat.reports.vehicle",
    "hybrid-actuator": "wingbeat.reports.hybrid_actuator",
}
"""Design kind -> module with ``summary``, ``figures`` and ``datasets`` (imported on first use)."""


def report_module(kind: str) -> ModuleType:
    """The report module of a design kind (DesignError naming ``meta.kind`` if unknown)."""
    if not isinstance(kind, str) or kind not in REPORTS:
        raise DesignError(
            "meta.kind", kind, "no reports for this design kind", f"one of {sorted(REPORTS)}"
        )
    return import_module(REPORTS[kind])
