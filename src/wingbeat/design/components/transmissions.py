"""``[transmission]`` tables. Each builds the kinematics of its linkage (coordinates →
wing angles, actuator deflections, flexure deflections), says what its input is
(``rotary`` or ``linear``, matched against the actuator's output) and checks that it
assembles over the range it will be driven through."""

from __future__ import annotations

from typing import ClassVar, Literal

import jax.numpy as jnp
import numpy as np
from pydantic import Field, model_validator

from wingbeat.concrete import concrete, passing
from wingbeat.design.fields import Quantity, Strict
from wingbeat.dynamics.flapping import CrankSliderKinematics, DragParityKinematics, StrokeLock
from wingbeat.dynamics.hybrid import HybridKinematics
from wingbeat.dynamics.mfi_thorax import INPUTS, ThoraxKinematics
from wingbeat.errors import AssemblyError, DesignError, ParameterError, under
from wingbeat.mechanisms.crank_slider import CrankSlider
from wingbeat.mechanisms.differential import FLEXURE_NAMES, BalanceBarDifferential
from wingbeat.mechanisms.fourbar import FourBar
from wingbeat.mechanisms.hybrid_transmission import HybridTransmission
from wingbeat.mechanisms.two_stage import SliderCrank, TwoStageTransmission, rocker_toggle_angles
from wingbeat.mechanisms.wing_differential import WingDifferential
from wingbeat.structures import Flexure, material


class CrankSliderTable(Strict):
    """``type = "crank-slider"``: a crank of radius R turning a rod of length l0 whose
    slider pin drives the wing levers at distance a (Rayman et al. Fig. 5); ``h0``
    (default l0) sets the mid-stroke. Rotary input: the crank angle."""

    type: Literal["crank-slider"]
    a: Quantity("length", gt=0)
    crank_radius: Quantity("length", gt=0)
    rod_length: Quantity("length", gt=0)
    h0: Quantity("length") | None = None
    crank_inertia: Quantity("moment_of_inertia", ge=0) = "0 kg*m**2"

    input: ClassVar[str] = "rotary"
    rotation_coordinates_optional: ClassVar[bool] = True

    def mechanism(self, key: str = "transmission") -> CrankSlider:
        """The linkage (AssemblyError naming ``key.rod_length`` if it cannot turn)."""
        try:
            return CrankSlider(a=self.a, crank_radius=self.crank_radius,
                               rod_length=self.rod_length, h0=self.h0)  # fmt: skip
        except AssemblyError as err:
            raise AssemblyError(f"{key}.rod_length: {err}") from None

    def kinematics(self, passive_rotation: bool, key: str = "transmission"):
        """Coordinates ``θ`` (and ψ of each wing when they rotate passively)."""
        return CrankSliderKinematics(self.mechanism(key), self.crank_inertia, 2, passive_rotation)

    def flexure_stiffness(self, key: str = "transmission"):
        """No flexures: an empty array."""
        return jnp.zeros(0)

    def constraint(self, kinematics):
        """No constraint."""
        return None

    def neutral_half_stroke(self) -> float:
        """Half the kinematic stroke [rad] (for ``reference_amplitude = "kinematic"``)."""
        return float(self.mechanism().stroke_amplitude)


class FlexureTable(Strict):
    """``[transmission.flexure]``: one polymer flexure geometry used for every joint.

    Either ``stiffness`` directly, or ``material`` + ``thickness`` + ``width`` +
    ``length`` (κ = E w t³ / (12 l), pseudo-rigid-body model).
    """

    stiffness: Quantity("rotational_stiffness", gt=0) | None = None
    material: str | None = None
    thickness: Quantity("length", gt=0) | None = None
    width: Quantity("length", gt=0) | None = None
    length: Quantity("length", gt=0) | None = None
    poissons_ratio: float = Field(default=0.34, ge=0, lt=0.5)

    @model_validator(mode="after")
    def _one_way(self):
        geo = [self.material, self.thickness, self.width, self.length]
        if self.stiffness is None and any(v is None for v in geo):
            raise ValueError("give either stiffness, or material, thickness, width and length")
        if self.stiffness is not None and any(v is not None for v in geo):
            raise ValueError("give either stiffness or the flexure geometry, not both")
        return self

    def resolve(self, key: str) -> float:
        """Rotational stiffness of one flexure [N m/rad] (DesignError naming ``key.material``)."""
        if self.stiffness is not None:
            return float(self.stiffness)
        try:
            mat = material(self.material)
        except DesignError as err:
            raise DesignError(f"{key}.material", err.value, err.problem, err.allowed) from None
        with under(key):
            flexure = Flexure.from_material(mat, length=self.length, width=self.width,
                                            thickness=self.thickness,
                                            poissons_ratio=self.poissons_ratio)  # fmt: skip
        return passing(flexure.stiffness, float(concrete(flexure.stiffness)))


class BalanceBarTable(Strict):
    """``type = "balance-bar-differential"``: wingbeat's construction of the Drag PARITy
    differential (docs/models.md): an output crank of ``crank_length`` per wing, couplers
    and a balance bar of half-length ``bar_half_length`` whose rotation q2 lets the two
    strokes differ. ``lock = true`` imposes φ_L = φ_R (a conventional transmission) by a
    Lagrange multiplier. Linear input: the actuator tip. The wings must rotate passively."""

    type: Literal["balance-bar-differential"]
    crank_length: Quantity("length", gt=0)
    coupler_length: Quantity("length", gt=0)
    bar_half_length: Quantity("length", gt=0)
    flexure: FlexureTable
    lock: bool = False

    input: ClassVar[str] = "linear"
    rotation_coordinates_optional: ClassVar[bool] = False

    def linkage(self) -> BalanceBarDifferential:
        """The linkage."""
        return BalanceBarDifferential(self.crank_length, self.coupler_length, self.bar_half_length)

    def kinematics(self, passive_rotation: bool, key: str = "transmission"):
        """Coordinates ``(x, q2, ψ_L, ψ_R)``; the linkage must assemble over ±0.75 ℓ of
        actuator travel with a small bar rotation (AssemblyError naming ``key.crank_length``)."""
        tr = self.linkage()
        reach = 0.75 * self.crank_length
        tr.check_assembly((-reach, reach), (-0.05, 0.05), key=f"{key}.crank_length")
        return DragParityKinematics(tr)

    def flexure_stiffness(self, key: str = "transmission"):
        """Stiffness of each of the seven joints [N m/rad]."""
        return jnp.full(len(FLEXURE_NAMES), 1.0) * self.flexure.resolve(f"{key}.flexure")

    def constraint(self, kinematics):
        """``φ_L − φ_R = 0`` if ``lock``."""
        return StrokeLock(kinematics) if self.lock else None


class HybridFourBarTable(Strict):
    """``type = "hybrid-four-bar"``: the hybrid power-control transmission (Finio et al.
    Fig. 2c): link lengths L1–L4, the control input δ2 held at ``delta2``, and the range
    of the power input δ1 it must assemble over. Linear input: δ1."""

    type: Literal["hybrid-four-bar"]
    L1: Quantity("length", gt=0)
    L2: Quantity("length", gt=0)
    L3: Quantity("length", gt=0)
    L4: Quantity("length", gt=0)
    delta2: Quantity("length") = "0 m"
    delta1_range: Quantity("length", gt=0) = "300 um"

    input: ClassVar[str] = "linear"
    rotation_coordinates_optional: ClassVar[bool] = True

    def kinematics(self, passive_rotation: bool, key: str = "transmission"):
        """Coordinates ``δ1`` (and ψ_L, ψ_R when the wings rotate passively); the linkage
        must assemble for |δ1| ≤ ``delta1_range`` at ``delta2`` (AssemblyError naming it)."""
        tr = HybridTransmission(self.L1, self.L2, self.L3, self.L4)
        r = self.delta1_range
        tr.check_assembly((-r, r), (self.delta2, self.delta2), key=key)
        return HybridKinematics(tr, self.delta2, passive_rotation=passive_rotation)

    def neutral_half_stroke(self) -> float:
        """Half the neutral kinematic stroke at δ1 = ±``delta1_range``, δ2 = 0 [rad]
        (for ``reference_amplitude = "kinematic"``, as the hybrid-actuator case)."""
        tr = HybridTransmission(self.L1, self.L2, self.L3, self.L4)
        r = self.delta1_range  # it must assemble there (AssemblyError naming the table)
        tr.check_assembly((-r, r), (0.0, 0.0), key="transmission")
        total = tr.stroke_totals(r, 0.0)[0]
        return 0.5 * passing(total, float(concrete(total)))

    def flexure_stiffness(self, key: str = "transmission"):
        """No flexures (ideal pins, as in the paper's kinematics)."""
        return jnp.zeros(0)

    def constraint(self, kinematics):
        """No constraint."""
        return None


__all__ = [
    "BalanceBarTable",
    "CrankSliderTable",
    "FlexureTable",
    "HybridFourBarTable",
    "MFIThoraxTable",
    "TECLinkageTable",
]


class TECLinkageTable(Strict):
    """``type = "tec-linkage"``: Choi's trailing-edge-control linkage (thesis eqs. 1–8,
    :class:`~wingbeat.mechanisms.tec_linkage.TECLinkage`). A servo arm of length r1 (roll)
    or r2 (pitch-yaw) turns the main shaft of length ``shaft_length`` (r3), twisting the
    wing root: ``r_arm sin(arm angle) = r3 sin(twist)``; the arm angles ``theta1`` and
    ``theta2`` give the ``design_twist`` (θ3). ``arm`` is the arm each wing's servo turns.
    Position input (``rotary-position``): a servo holds it; the stroke comes from the
    drive (``prescribed-stroke``)."""

    type: Literal["tec-linkage"]
    shaft_length: Quantity("length", gt=0)
    design_twist: Quantity("angle", gt=0)
    theta1: Quantity("angle", gt=0)
    theta2: Quantity("angle", gt=0)
    shaft_spacing: Quantity("length", gt=0) = "15 mm"
    arm: Literal["pitch-yaw", "roll"] = "pitch-yaw"

    input: ClassVar[str] = "rotary-position"
    rotation_coordinates_optional: ClassVar[bool] = False

    @property
    def arm_name(self) -> str:
        """The arm in :class:`TECLinkage` spelling (``"pitch_yaw"`` or ``"roll"``)."""
        return self.arm.replace("-", "_")

    def linkage(self, turning_limit: float, key: str = "transmission"):
        """The linkage, checked to assemble with arm angles within ``turning_limit`` [rad]
        (AssemblyError naming the key)."""
        from wingbeat.mechanisms.tec_linkage import TECLinkage

        with under(key):
            tec = TECLinkage(shaft_length=self.shaft_length, design_twist=self.design_twist,
                             theta1=self.theta1, theta2=self.theta2,
                             shaft_spacing=self.shaft_spacing)  # fmt: skip
        try:
            tec.check_assembly(turning_limit=turning_limit, key=key)
        except ParameterError as err:  # the limit is the servo's range
            if err.key != "turning_limit":
                raise
            raise DesignError("actuator.angle_range", f"{np.degrees(turning_limit):g} deg",
                              "is more than a TEC arm can turn (the linkage's turning limit)",
                              "at most 90 deg") from None  # fmt: skip
        return tec


class MFIThoraxTable(Strict):
    """``type = "mfi-thorax"``: the Berkeley MFI thorax (Yan et al. 2001; docs/models.md
    §21–29). Per wing a leading and a lagging spar, each turned by its own actuator through
    a two-stage transmission — a slider-crank (``crank_radius`` BC, ``coupler_length``
    AB) into a four-bar (``four_bar_ground`` CF, ``four_bar_input`` CD,
    ``four_bar_coupler`` DE, ``four_bar_output`` EF, assembly ``branch``; rest at
    ``nominal_input_angle``, default the middle of the input link's range) — and a wing
    differential of two spars ``spar_length`` long, ``spar_separation`` apart, which turns
    the spar azimuths into stroke and rotation. Both spars have the same geometry.
    ``spar_stiffness`` acts on each spar angle, ``differential_stiffness`` on their phase
    α2 − α1. ``stroke`` is the actuator deflection amplitude the design is driven through:
    the transmission must assemble over ±stroke and the differential at the largest spar
    phase that gives. Four linear inputs (:attr:`inputs`); the transmission sets ψ, so the
    wings' rotation is ``driven``."""

    type: Literal["mfi-thorax"]
    crank_radius: Quantity("length", gt=0)
    coupler_length: Quantity("length", gt=0)
    four_bar_ground: Quantity("length", gt=0)
    four_bar_input: Quantity("length", gt=0)
    four_bar_coupler: Quantity("length", gt=0)
    four_bar_output: Quantity("length", gt=0)
    branch: Literal[1, -1] = 1
    nominal_input_angle: Quantity("angle") | None = None
    spar_length: Quantity("length", gt=0) = "4 mm"
    spar_separation: Quantity("length", gt=0) = "1 mm"
    spar_stiffness: Quantity("rotational_stiffness", ge=0)
    differential_stiffness: Quantity("rotational_stiffness", ge=0)
    stroke: Quantity("length", gt=0)

    input: ClassVar[str] = "linear"
    inputs: ClassVar[tuple[str, ...]] = INPUTS
    rotation_coordinates_optional: ClassVar[bool] = True
    drives_rotation: ClassVar[bool] = True

    _FOUR_BAR_KEYS: ClassVar[dict[str, str]] = {
        "ground": "four_bar_ground", "input": "four_bar_input",
        "coupler": "four_bar_coupler", "output": "four_bar_output",
    }  # fmt: skip

    def spar_transmission(self, key: str = "transmission") -> TwoStageTransmission:
        """One spar's two-stage transmission (DesignError naming ``key.<link>`` if a link or
        the rest angle is off)."""
        try:
            fb = FourBar(ground=self.four_bar_ground, input=self.four_bar_input,
                         coupler=self.four_bar_coupler, output=self.four_bar_output,
                         branch=self.branch)  # fmt: skip
        except ParameterError as err:
            raise DesignError(f"{key}.{self._FOUR_BAR_KEYS.get(err.key, err.key)}", err.value,
                              err.problem, err.allowed) from None  # fmt: skip
        lo, hi = rocker_toggle_angles(fb)
        theta0 = self.nominal_input_angle
        with under(key):
            return TwoStageTransmission(SliderCrank(self.crank_radius, self.coupler_length), fb,
                                        0.5 * (lo + hi) if theta0 is None else theta0)  # fmt: skip

    def differential(self, key: str = "transmission") -> WingDifferential:
        """The wing differential (DesignError naming ``key.spar_separation`` if h > L)."""
        with under(key):
            return WingDifferential(self.spar_length, self.spar_separation)

    def check(self, key: str = "transmission") -> tuple[TwoStageTransmission, WingDifferential]:
        """The spar transmission and the differential, checked over ±``stroke``: the
        transmission must assemble there (DesignError naming ``key.stroke`` with the
        largest stroke allowed). The differential's limit, |α2 − α1| < asin(h/L), is one on
        the spars' phase, which the motion sets (the two spars move together, each over
        ±stroke): the trajectory study checks it on its rotation, and a steady state that
        leaves it fails with a message saying so."""
        tr, diff = self.spar_transmission(key), self.differential(key)
        s = self.stroke
        lo, hi = tr.toggle_deflections()
        reach = min(-lo, hi)
        try:
            tr.check_stroke((-s, s), key=f"{key}.stroke")
        except AssemblyError:
            raise DesignError(f"{key}.stroke", f"{s * 1e6:.4g} um",
                              "drives the two-stage transmission to or past a singular position",
                              f"a stroke below {reach * 1e6:.4g} um (the four-bar's singular "
                              f"positions are at {lo * 1e6:.4g} and {hi * 1e6:.4g} um)") from None  # fmt: skip
        return tr, diff

    def kinematics(self, passive_rotation: bool, key: str = "transmission"):
        """Coordinates: the four actuator tips (:data:`~wingbeat.dynamics.mfi_thorax.INPUTS`)."""
        tr, diff = self.check(key)
        return ThoraxKinematics(leading=tr, lagging=tr, differential=diff)

    def flexure_stiffness(self, key: str = "transmission"):
        """``(k_s, k_s, k_d)`` per wing (left, right) [N m/rad]."""
        per_wing = [self.spar_stiffness, self.spar_stiffness, self.differential_stiffness]
        return jnp.asarray(per_wing * 2)

    def constraint(self, kinematics):
        """No constraint."""
        return None
