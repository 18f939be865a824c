"""``[studies.*]`` tables: the trade studies a design asks for, each run only if present.

The crank-drive studies of Rayman, Jawad & Vejdani (gear ratio × voltage, phase
portraits, aerodynamic torque over a cycle, wing strength, start-up transient) and the
differential-lock comparison of Sreetharan & Wood. A study
table is one field of :class:`Studies` (the registry of study tables) and one runner in
:mod:`wingbeat.studies`; :func:`wingbeat.design.vehicle.resolve` checks that the design
can run it (e.g. a gear study needs a geared motor on a constant supply).
"""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field

from wingbeat.design.fields import PositiveFloat, Quantity, Strict


class GearStudy(Strict):
    """``[studies.gear_ratio]``: flapping frequency over gear ratio × voltage (paper Fig. 8)."""

    ratios: list[PositiveFloat] = Field(min_length=2)
    voltages: list[Quantity("voltage", gt=0)] = Field(min_length=1)
    target_frequency: Quantity("frequency", gt=0)
    target_voltage: Quantity("voltage", gt=0)


class PhasePortraitStudy(Strict):
    """``[studies.phase_portraits]``: kinematic phase portraits over l0/a × R/a (Fig. 6)."""

    rod_ratios: list[PositiveFloat] = Field(min_length=1)
    crank_ratios: list[PositiveFloat] = Field(min_length=1)
    smoothness_limit: PositiveFloat = 2.0


class AeroTorqueStudy(Strict):
    """``[studies.aero_torque]``: torque over one cycle at a fixed frequency (Fig. 11)."""

    flap_frequency: Quantity("frequency", gt=0)
    free_streams: list[Quantity("velocity", ge=0)] = Field(min_length=1)


class StrengthStudy(Strict):
    """``[studies.strength]``: wing-sheet root stress under the largest aerodynamic torque."""

    required_safety_factor: PositiveFloat = 1.0


class TransientStudy(Strict):
    """``[studies.transient]``: start-up from rest under constant voltage (Figs. 9, 17)."""

    duration: Quantity("time", gt=0)


class DifferentialLockStudy(Strict):
    """``[studies.differential_lock]``: each variant of the design (``[variants.*]``, or the
    design itself if it has none) solved twice, with the balance-bar differential free
    ("parity", Sreetharan & Wood's Drag PARITy) and locked ("baseline", φ_L = φ_R: a
    conventional transmission); the report compares airframe torques of the two. No keys."""


class Studies(Strict):
    """``[studies]``: optional trade studies run with the design."""

    gear_ratio: GearStudy | None = None
    phase_portraits: PhasePortraitStudy | None = None
    aero_torque: AeroTorqueStudy | None = None
    strength: StrengthStudy | None = None
    transient: TransientStudy | None = None
    differential_lock: DifferentialLockStudy | None = None

    CRANK: ClassVar[tuple[str, ...]] = (
        "gear_ratio", "phase_portraits", "aero_torque", "strength", "transient",
    )  # fmt: skip
    """The studies that run on a crank drive's crank-angle model."""
