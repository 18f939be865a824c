"""Studies: what a design is run for, built on the solvers of :mod:`wingbeat.analysis`.

Cycle metrics (:mod:`~wingbeat.studies.flapping_cycle`), trade studies
(:mod:`~wingbeat.studies.crank_studies`), sweeps (:mod:`~wingbeat.studies.sweep`),
calibration (:mod:`~wingbeat.studies.calibration`) and, per design kind, the module
whose ``run(resolved, progress=None)`` runs every study the design asks for and whose
``SWEEP_POINT`` says how ``wingbeat sweep`` evaluates one point. Studies return frozen
result objects (SI); :mod:`wingbeat.reports` turns them into tables, figures and files.

:data:`STUDIES` is the one place a design kind's study module is registered.
"""

from __future__ import annotations

from importlib import import_module
from types import ModuleType

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
from wingbeat.errors import DesignError

STUDIES: dict[str, str] = {
    "vehicle": "wingbeat.studies.vehicle",
    "hybrid-actuator": "wingbeat.studies.hybrid_actuator",
}
"""Design kind -> module with ``run`` and ``SWEEP_POINT`` (imported on first use)."""


def study_module(kind: str) -> ModuleType:
    """The study module of a design kind (DesignError naming ``meta.kind`` if unknown)."""
    if not isinstance(kind, str) or kind not in STUDIES:
        raise DesignError(
            "meta.kind", kind, "no studies for this design kind", f"one of {sorted(STUDIES)}"
        )
    return import_module(STUDIES[kind])
