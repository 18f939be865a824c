"""Bundled cases: a design file per paper plus a module with the paper comparison.

A case holds no physics: its module only lists the paper's published values and
compares them with what the library computes from the case's design file. The papers
are cited in :mod:`wingbeat.cases.references`; the comparison rows and their verdict
rule are in :mod:`wingbeat.cases.rows` (docs/verdicts.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import import_module, resources
from pathlib import Path

from wingbeat.cases.references import REFERENCES, Reference


@dataclass(frozen=True)
class Case:
    """A bundled case: name, one-line description, design file and comparison module."""

    name: str
    description: str
    module: str

    @property
    def design_path(self) -> Path:
        """Path of the bundled TOML design file."""
        return Path(str(resources.files("wingbeat.cases") / f"{self.name.replace('-', '_')}.toml"))

    @property
    def optimize_path(self) -> Path | None:
        """Path of the bundled optimisation problem (``wingbeat optimize NAME``), or None."""
        path = Path(str(resources.files("wingbeat.cases") /
                        f"{self.name.replace('-', '_')}_optimize.toml"))  # fmt: skip
        return path if path.exists() else None

    @property
    def reference(self) -> Reference:
        """The paper the case reproduces."""
        return REFERENCES[self.name]

    def load_module(self):
        """Import the case's comparison module."""
        return import_module(self.module)


CASES: dict[str, Case] = {
    "apparatus": Case(
        "apparatus",
        "Rayman, Jawad & Vejdani (ASME Open J. Eng.): DC motor + gears + crank-slider flapper, 1 DOF",
        "wingbeat.cases.apparatus",
    ),
    "drag-parity": Case(
        "drag-parity",
        "Sreetharan & Wood: Drag PARITy differential, passive wing rotation, wing-cut trials",
        "wingbeat.cases.drag_parity",
    ),
    "hybrid-actuator": Case(
        "hybrid-actuator",
        "Finio, Eum, Oland & Wood (IROS 2009): hybrid power-control actuator, stroke asymmetry, yaw",
        "wingbeat.cases.hybrid_actuator",
    ),
    "tec-free-play": Case(
        "tec-free-play",
        "Choi (SNU M.S. thesis, 2021): tailless FWMAV, TEC linkage, servo free play, control moments",
        "wingbeat.cases.tec_free_play",
    ),
    "mfi-thorax": Case(
        "mfi-thorax",
        "Yan, Wood, Avadhanula, Sitti & Fearing (ICRA 2001): MFI thorax, two-stage transmission, "
        "wing differential, flexures, 2-DOF modes, force sensing and control",
        "wingbeat.cases.mfi_thorax",
    ),
}
DEFAULT_CASE = "apparatus"
