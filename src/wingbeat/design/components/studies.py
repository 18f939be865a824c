"""``[studies.*]`` tables: the trade studies a design asks for, each run only if present.

The crank-drive studies of Rayman, Jawad & Vejdani (gear ratio × voltage, phase
portraits, aerodynamic torque over a cycle, wing strength, start-up transient), the
differential-lock comparison of Sreetharan & Wood and the control sweep, four-bar
kinematics and passive-rotation comparison of Finio et al. A study
table is one field of :class:`Studies` (the registry of study tables) and one runner in
:mod:`wingbeat.studies`; :func:`wingbeat.design.vehicle.resolve` checks that the design
can run it (e.g. a gear study needs a geared motor on a constant supply).
"""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import AfterValidator, Field, model_validator

from wingbeat.design.components import AERODYNAMICS, one_of
from wingbeat.design.components.wings import Rotation
from wingbeat.design.fields import FiniteFloat, PositiveFloat, Quantity, Strict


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


class ControlSweepStudy(Strict):
    """``[studies.control_sweep]``: periodic steady states over drive frequency
    (``frequency_points`` from ``frequency_min`` to ``frequency_max``) × the hybrid
    four-bar's control position δ2 (each of ``delta2``), in one batched solve, plus each
    δ2 at the design's drive frequency (Finio et al. Figs. 7–10)."""

    frequency_min: Quantity("frequency", gt=0)
    frequency_max: Quantity("frequency", gt=0)
    frequency_points: int = Field(default=21, ge=2, le=401)
    delta2: list[Quantity("length")] = Field(min_length=1)

    @model_validator(mode="after")
    def _ordered(self):
        if not self.frequency_max > self.frequency_min:
            raise ValueError("frequency_max must be greater than frequency_min")
        return self


class FourBarKinematicsStudy(Strict):
    """``[studies.four_bar_kinematics]``: the hybrid four-bar as a pure linkage (δ1 a
    displacement source of amplitude ``delta1_amplitude``): each wing's total stroke over
    δ2 from ``delta2_min`` to ``delta2_max`` (``points``, plus the control sweep's δ2),
    from Finio et al.'s eq. (1) and from the loop-closure solver (Fig. 5). Runs with
    ``[studies.control_sweep]``."""

    delta1_amplitude: Quantity("length", gt=0)
    delta2_min: Quantity("length")
    delta2_max: Quantity("length")
    points: int = Field(default=31, ge=2, le=2001)

    @model_validator(mode="after")
    def _ordered(self):
        if not self.delta2_max > self.delta2_min:
            raise ValueError("delta2_max must be greater than delta2_min")
        return self


class PassiveComparisonStudy(Strict):
    """``[studies.passive_comparison]``: the control sweep's design-frequency cycles again
    with the wings' ``rotation`` and the ``aerodynamics`` replaced by these tables (e.g.
    passively rotating wings on a compliant hinge with the passive-rotation model), to
    compare with the design's own models. Runs with ``[studies.control_sweep]``."""

    rotation: Rotation
    aerodynamics: one_of(AERODYNAMICS)


class TECLinkageStudy(Strict):
    """``[studies.tec_linkage]``: the TEC linkage optimisation of Choi's thesis (Fig. 2.8,
    Table 2.1): minimise the mean arm length (r1 + r2)/2 over the arm angles θ1, θ2 ≤ the
    servo's ``angle_range`` with |r1 − r2| < ``max_length_difference``, for the design's
    ``shaft_length`` and ``design_twist``; SLSQP on JAX gradients, checked on a
    ``grid_points`` × ``grid_points`` grid from ``theta_min``; the servo's free play
    amplified by the arm at the optimum, over the grid, and in the thesis's initial design
    (the servo on the main shaft, so the arm is ``shaft_length``)."""

    max_length_difference: Quantity("length", gt=0) = "0.1 mm"
    theta_min: Quantity("angle", gt=0) = "5 deg"
    grid_points: int = Field(default=221, ge=11, le=2001)


class FreePlayStudy(Strict):
    """``[studies.free_play]``: the steady cycle of the design with the servo's free play
    and without it (backlash 0), at each mirror-symmetric twist command of ``twists``:
    root twist histories, root moments and the airframe force spectrum up to
    ``harmonics``, with its half-wave asymmetry."""

    twists: list[Quantity("angle")] = Field(default_factory=lambda: [0.0], min_length=1)
    harmonics: int = Field(default=10, ge=1, le=100)


def _twist_pair(pair: list[float]) -> list[float]:
    if len(pair) != 2 or not all(-1.0 <= v <= 1.0 for v in pair):
        raise ValueError("must be [left, right]: two multipliers of twist, each in [-1, 1]")
    return pair


class ControlMomentStudy(Strict):
    """``[studies.control_moments]``: cycle-mean moments about the centre of mass for each
    control input of ``inputs`` (name -> the multipliers of ``twist`` for the left and
    right wing's twist command), minus those at zero twist, on the trial ``trial`` (the
    design, or one of its ``[variants.*]``). The wing roots sit ``shoulder_height`` above
    the centre of mass and ``shoulder_spacing`` apart (default: the transmission's
    ``shaft_spacing``). Roll is about x_B, pitch about y_B, yaw about z_B (the upright
    hovering body's axes)."""

    twist: Quantity("angle") = "9 deg"
    trial: str = "design"
    shoulder_height: Quantity("length")
    shoulder_spacing: Quantity("length", gt=0) | None = None
    inputs: dict[str, Annotated[list[FiniteFloat], AfterValidator(_twist_pair)]] = Field(
        default_factory=lambda: {"roll": [1.0, 0.0], "pitch": [1.0, 1.0], "yaw": [1.0, -1.0]},
        min_length=1,
    )


class Studies(Strict):
    """``[studies]``: optional trade studies run with the design."""

    gear_ratio: GearStudy | None = None
    phase_portraits: PhasePortraitStudy | None = None
    aero_torque: AeroTorqueStudy | None = None
    strength: StrengthStudy | None = None
    transient: TransientStudy | None = None
    differential_lock: DifferentialLockStudy | None = None
    control_sweep: ControlSweepStudy | None = None
    four_bar_kinematics: FourBarKinematicsStudy | None = None
    passive_comparison: PassiveComparisonStudy | None = None
    tec_linkage: TECLinkageStudy | None = None
    free_play: FreePlayStudy | None = None
    control_moments: ControlMomentStudy | None = None

    TEC: ClassVar[tuple[str, ...]] = ("tec_linkage", "free_play", "control_moments")
    """The studies of a prescribed-stroke vehicle on a TEC linkage."""

    CRANK: ClassVar[tuple[str, ...]] = (
        "gear_ratio", "phase_portraits", "aero_torque", "strength", "transient",
    )  # fmt: skip
    """The studies that run on a crank drive's crank-angle model."""
