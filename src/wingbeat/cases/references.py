"""The papers wingbeat's cases reproduce, cited in one place.

Each case's design-file header, its docs/cases page, its table title and its figures
carry :attr:`Reference.citation` (tests/validation/test_verdicts.py checks the header
and the page). How each field was confirmed, and what could not be, is in
docs/references.md. Nothing here is guessed: a venue, year or DOI that could not be
confirmed is left out and the citation says so.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Reference:
    """A paper: ``authors`` as printed, ``title``, ``venue`` (or what is known of it),
    ``year`` and ``doi`` where confirmed; ``short`` names it in titles."""

    short: str
    authors: str
    title: str
    venue: str
    year: str = ""
    doi: str = ""

    @property
    def citation(self) -> str:
        """The full citation, one line."""
        parts = [self.authors, f'"{self.title}"', self.venue]
        if self.year:
            parts.append(self.year)
        if self.doi:
            parts.append(f"doi:{self.doi}")
        return ", ".join(parts)


REFERENCES: dict[str, Reference] = {
    "apparatus": Reference(
        short="Rayman, Jawad & Vejdani",
        authors="Bradley Rayman, Badih Jawad and Hamid Vejdani",
        title="Design and Integration of a Flapping Wing Apparatus",
        venue="ASME Open Journal of Engineering",
        doi="10.1115/1.4066720",
    ),
    "drag-parity": Reference(
        short="Sreetharan & Wood",
        authors="P. S. Sreetharan and R. J. Wood",
        title="Passive Torque Regulation in an Underactuated Flapping Wing Robotic Insect",
        venue="conference paper (venue and year not printed in the text available to wingbeat)",
    ),
    "hybrid-actuator": Reference(
        short="Finio, Eum, Oland & Wood",
        authors="Benjamin M. Finio, Brandon Eum, Christopher Oland and Robert J. Wood",
        title="Asymmetric flapping for a robotic fly using a hybrid power-control actuator",
        venue="IEEE/RSJ International Conference on Intelligent Robots and Systems (IROS)",
        year="2009",
    ),
    "tec-free-play": Reference(
        short="Choi",
        authors="Jae-Won Choi",
        title="Integrated Design of Tailless FWMAV with free play: Approach via Geometry and "
        "Numerical Analysis",
        venue="M.S. thesis, Space Systems major, Graduate School of Seoul National University",
        year="February 2021",
    ),
    "mfi-thorax": Reference(
        short="Yan, Wood, Avadhanula, Sitti & Fearing",
        authors="J. Yan, R. J. Wood, S. Avadhanula, M. Sitti and R. S. Fearing",
        title="Towards Flapping Wing Control for a Micromechanical Flying Insect",
        venue="IEEE International Conference on Robotics and Automation (ICRA)",
        year="2001",
    ),
}
"""Every paper wingbeat reproduces, by case name."""


def cite_figures(figures: dict, reference: Reference) -> None:
    """Add the full citation under each figure (constrained layout keeps room for it)."""
    for fig in figures.values():
        fig.supxlabel(f"After {reference.citation}", fontsize=6, color="0.35", wrap=True)
