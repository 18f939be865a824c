"""``[wings]`` tables: the wings and how they rotate.

A ``rectangular-plate`` or ``inertia-table`` is one wing, the same on both sides
(mirrored); a ``left-right`` pair has a ``[wings.left]`` and a ``[wings.right]`` of either
type that differ. Every wings table says what it puts on each side with ``sides()``.

Geometry and mass come from a ``rectangular-plate`` (span, chord, thickness, material or
mass, where the hinge sits) or an ``inertia-table`` (the inertia tensor and the
aerodynamic moment coefficients measured or computed elsewhere, as in the Drag PARITy
paper's Table I). ``[wings.rotation]`` says what ψ is:

- ``passive`` — ψ is a coordinate: the wing turns on a compliant hinge of
  ``hinge_stiffness`` under its inertial and aerodynamic loads;
- ``fixed`` — ψ = 0: the wing stands at 90° angle of attack (no coordinate);
- ``correlated`` — no coordinate: the angle of attack follows the stroke angle
  (``mid_stroke_angle_of_attack`` at φ = 0 rising to ``end_stroke_angle_of_attack`` at
  ±``reference_amplitude``), and the wing has inertia about the stroke axis only
  (the 1-DOF model of Finio et al.);
- ``driven`` — no coordinate, no hinge spring: the transmission sets ψ (the MFI thorax's
  wing differential turns the wing by the phase of its two spars).
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal, Union

import jax.numpy as jnp
import numpy as np
from pydantic import BeforeValidator, Field, model_validator

from wingbeat.aero.added_mass import AddedMass
from wingbeat.aero.correlated import RotationCorrelation
from wingbeat.aero.passive import PassiveAeroIntegrals
from wingbeat.concrete import concrete, is_traced, passing
from wingbeat.design.fields import Quantity, Strict
from wingbeat.dynamics.flapping import Wing
from wingbeat.errors import DesignError
from wingbeat.geometry import Rectangular
from wingbeat.structures import material
from wingbeat.units import parse_quantity


class PassiveRotation(Strict):
    """``type = "passive"``: a compliant hinge on the wing's hinge line (y_W = 0)."""

    type: Literal["passive"]
    hinge_stiffness: Quantity("rotational_stiffness", gt=0)
    rest_angle: Quantity("angle") = "0 deg"

    coordinates: ClassVar[bool] = True


class FixedRotation(Strict):
    """``type = "fixed"``: the wing does not rotate (ψ = 0, 90° angle of attack)."""

    type: Literal["fixed"]

    coordinates: ClassVar[bool] = False


def kinematic_or_angle(value):
    """``"kinematic"`` -> None (resolved from the transmission); else an angle > 0 [rad]."""
    if value == "kinematic" or value is None:
        return None
    try:
        si = parse_quantity(value, "angle", key="")
    except DesignError as err:
        raise ValueError(f'{err.problem}; "kinematic" or {err.allowed}') from None
    if not si > 0:
        raise ValueError('must be "kinematic" or an angle greater than 0 rad')
    return si


class CorrelatedRotation(Strict):
    """``type = "correlated"``: the angle of attack is a function of the stroke angle.

    ``reference_amplitude = "kinematic"`` takes half the transmission's neutral kinematic
    stroke (the hybrid four-bar at δ1 = ±``delta1_range``, δ2 = 0; a crank-slider's
    amplitude).
    """

    type: Literal["correlated"]
    mid_stroke_angle_of_attack: Quantity("angle", gt=0) = "45 deg"
    end_stroke_angle_of_attack: Quantity("angle", gt=0) = "90 deg"
    reference_amplitude: Annotated[float | None, BeforeValidator(kinematic_or_angle)]

    coordinates: ClassVar[bool] = False

    @model_validator(mode="after")
    def _range(self):
        check_angles_of_attack(self)
        return self

    def correlation(self) -> RotationCorrelation:
        """α(φ) (``reference_amplitude`` must be resolved, see :func:`resolve_reference`)."""
        return RotationCorrelation(self.reference_amplitude, self.mid_stroke_angle_of_attack,
                                   self.end_stroke_angle_of_attack)  # fmt: skip


class DrivenRotation(Strict):
    """``type = "driven"``: the transmission sets ψ (no coordinate, no hinge spring); only
    on a transmission that drives the rotation (``mfi-thorax``)."""

    type: Literal["driven"]

    coordinates: ClassVar[bool] = False
    driven: ClassVar[bool] = True


ROTATIONS = {
    "passive": PassiveRotation,
    "fixed": FixedRotation,
    "correlated": CorrelatedRotation,
    "driven": DrivenRotation,
}
"""``[wings.rotation]`` types: the one place a rotation model is registered."""

Rotation = Annotated[Union[tuple(ROTATIONS.values())], Field(discriminator="type")]  # noqa: UP007


def _stroke_inertia_only(inertia: np.ndarray) -> np.ndarray:
    """A slender-rod tensor with the wing's stroke inertia: ``T = ½ I φ̇²`` for any ψ."""
    i = inertia[1, 1]
    return jnp.diag(jnp.array([0.0, i, i])) if is_traced(i) else np.diag([0.0, float(i), float(i)])


def _wing(inertia, mass, center, rotation, aero) -> Wing:
    if rotation.type == "correlated":
        inertia, mass = _stroke_inertia_only(inertia), 0.0
    passive = rotation.type == "passive"
    return Wing(
        inertia_W=jnp.asarray(inertia),
        mass=passing(mass, float(concrete(mass))),
        center_W=jnp.asarray(center),
        hinge_stiffness=rotation.hinge_stiffness if passive else 0.0,
        aero=aero,
        hinge_rest_angle=rotation.rest_angle if passive else 0.0,
    )


class RectangularPlateGeometry(Strict):
    """``type = "rectangular-plate"``: a flat rectangular sheet.

    ``root_offset`` is the root's distance from the stroke axis; the hinge line (the
    rotation axis x_W) lies ``hinge_offset`` behind the leading edge (0: on the leading
    edge). Mass: ``mass``, or ``material`` (density from the material table) ×
    ``thickness`` × area; ``thickness`` (default 0, the thin-plate limit) also adds
    ``m t²/12`` to the in-plane inertias. ``extra_inertia`` adds to the inertia about the
    stroke axis (a gripper). ``marker_mass`` at each of ``marker_radii``: point masses on
    the hinge line (tracking markers, Finio et al.).
    """

    type: Literal["rectangular-plate"]
    span: Quantity("length", gt=0)
    chord: Quantity("length", gt=0)
    thickness: Quantity("length", ge=0) = "0 m"
    material: str | None = None
    mass: Quantity("mass", gt=0) | None = None
    root_offset: Quantity("length", ge=0) = "0 m"
    hinge_offset: Quantity("length", ge=0) = "0 m"
    extra_inertia: Quantity("moment_of_inertia", ge=0) = "0 kg*m**2"
    marker_mass: Quantity("mass", ge=0) = "0 kg"
    marker_radii: list[Quantity("length", gt=0)] = Field(default_factory=list)

    @model_validator(mode="after")
    def _mass_or_material(self):
        if (self.mass is None) == (self.material is None):
            raise ValueError("give mass or material (one of them)")
        if self.material is not None and not self.thickness > 0:
            raise ValueError("a sheet of a material needs a thickness > 0")
        if self.hinge_offset > self.chord:
            raise ValueError("hinge_offset must lie on the chord (at most the chord)")
        for r in self.marker_radii:
            if not self.root_offset <= r <= self.root_offset + self.span:
                raise ValueError(f"marker radius {r * 1e3:g} mm lies off the span")
        if self.marker_mass > 0 and not self.marker_radii:
            raise ValueError('marker_mass is set but no marker_radii (e.g. ["7 mm", "13 mm"])')
        return self

    def planform(self) -> Rectangular:
        """The outline in wing axes (leading edge at y_W = −hinge_offset)."""
        return Rectangular(span=self.span, chord=self.chord, root_offset=self.root_offset,
                           leading_edge_offset=-self.hinge_offset)  # fmt: skip

    def density(self, key: str = "wings") -> float:
        """Areal density [kg/m²] (DesignError naming ``key.material`` if unknown)."""
        if self.mass is not None:
            return self.mass / (self.span * self.chord)
        try:
            return material(self.material).density * self.thickness
        except DesignError as err:
            raise DesignError(f"{key}.material", err.value, err.problem, err.allowed) from None

    def aero_integrals(self) -> PassiveAeroIntegrals:
        """Blade-element integrals of the outline (passive-rotation aerodynamics)."""
        return PassiveAeroIntegrals.from_planform(self.planform())

    def added_mass(self, rho: float) -> AddedMass:
        """The air the outline carries at density ``rho`` [kg/m³] (strip theory)."""
        return AddedMass.from_planform(self.planform(), rho)

    def build(self, aero, key: str = "wings") -> Wing:
        """The numerical wing, with ``aero`` as its aerodynamic model."""
        plan = self.planform()
        if self.mass is not None:
            props = plan.mass_properties(mass=self.mass, thickness=self.thickness)
        else:
            props = plan.mass_properties(areal_density=self.density(key), thickness=self.thickness)
        # numpy, or jax.numpy while a value is traced (differentiating the build)
        xp = jnp if any(map(is_traced, (self.extra_inertia, self.marker_mass))) else np
        inertia = np.array(props.inertia_W, dtype=float) + xp.diag(
            xp.array([0.0, self.extra_inertia, 0.0])
        )
        mass, center = float(props.mass), np.asarray(props.center_W, dtype=float)
        if self.marker_radii:  # point masses at (r, 0, 0): about y_W and z_W, not the hinge
            m = self.marker_mass
            extra = m * sum(r**2 for r in self.marker_radii)
            inertia = inertia + xp.diag(xp.array([0.0, extra, extra]))
            total = mass + m * len(self.marker_radii)
            center = (mass * center + m * np.array([sum(self.marker_radii), 0.0, 0.0])) / total
            mass = total
        return _wing(inertia, mass, center, self.rotation, aero)


class WingTwistTable(Strict):
    """``[wings.twist]``: the sheet twists about its leading-edge hinge line along the span
    (St-Venant torsion of the leading-edge rod, ``elements`` equal linear elements,
    torsional rigidity GJ), on a prescribed stroke
    (:mod:`wingbeat.dynamics.twisting_wing`). Absent: a rigid wing."""

    elements: int = Field(default=4, ge=1, le=16)
    torsional_rigidity: Quantity("torsional_rigidity", gt=0)
    rationale: str | None = None


class RectangularPlateTable(RectangularPlateGeometry):
    """``[wings] type = "rectangular-plate"``: both wings this sheet (mirrored), rotating
    as ``[wings.rotation]`` says; ``[wings.twist]`` makes it twist along the span."""

    rotation: Rotation
    twist: WingTwistTable | None = None

    def twist_model(self, wing, aero_radii, key: str = "wings"):
        """The :class:`~wingbeat.dynamics.twisting_wing.WingTwist` of ``[wings.twist]``
        for the rigid ``wing`` whose aerodynamic strips lie at ``aero_radii`` [m]."""
        from wingbeat.dynamics.twisting_wing import WingTwist

        if self.rotation.type != "passive":
            raise DesignError(f"{key}.twist", "present",
                              "twists a wing that pitches on its root spring",
                              'wings.rotation.type = "passive", or remove [wings.twist]')  # fmt: skip
        density = self.mass / (self.span * self.chord) if self.mass is not None else None
        tw = WingTwist.from_plate(
            wing, self.planform(), density if density is not None else self.density(key),
            self.thickness, self.twist.elements, self.twist.torsional_rigidity, aero_radii,
        )  # fmt: skip
        # an element without a strip leaves its nodes without the air's load and damping
        nodes, radii = np.asarray(tw.nodes), np.asarray(aero_radii, dtype=float)
        empty = [j + 1 for j in range(self.twist.elements)
                 if not np.any((radii >= nodes[j]) & (radii <= nodes[j + 1]))]  # fmt: skip
        if empty:
            raise DesignError(
                "aerodynamics.strips", len(radii),
                f"leaves twist element(s) {empty} of {self.twist.elements} without a strip, so "
                "the air would neither load nor damp their nodes",
                f"at least {2 * self.twist.elements} strips, or fewer wings.twist.elements",
            )  # fmt: skip
        return tw

    def sides(self, key: str = "wings") -> tuple:
        """``((left table, its key), (right table, its key))``: this wing on both sides."""
        return ((self, key), (self, key))


def inertia_tensor(table, key: str) -> np.ndarray:
    """The flat wing's inertia tensor about the W origin [kg m²] from a table with
    ``inertia_xx``, ``inertia_yy`` (None: ``inertia_zz − inertia_xx``), ``inertia_zz`` and
    ``inertia_xy``; DesignError naming ``key.…`` if it is not a real body."""
    ixx, izz, ixy = table.inertia_xx, table.inertia_zz, table.inertia_xy
    iyy = table.inertia_yy if table.inertia_yy is not None else izz - ixx
    if iyy <= 0:
        raise DesignError(f"{key}.inertia_zz", izz, "must exceed inertia_xx for a flat wing")
    rows = [[ixx, ixy, 0.0], [ixy, iyy, 0.0], [0.0, 0.0, izz]]
    t = jnp.array(rows) if any(is_traced(v) for v in (ixx, iyy, izz, ixy)) else np.array(rows)
    if np.linalg.eigvalsh(concrete(t)).min() <= 0:
        raise DesignError(
            f"{key}.inertia_xy", ixy, "makes the inertia tensor indefinite (not a real body)",
            f"|inertia_xy| < sqrt(inertia_xx·inertia_yy) = {np.sqrt(ixx * iyy):.3g} kg*m**2",
        )  # fmt: skip
    return t


def check_angles_of_attack(table) -> None:
    """ValueError unless the mid- and end-stroke angles of attack are at most 90°."""
    for key in ("mid_stroke_angle_of_attack", "end_stroke_angle_of_attack"):
        if getattr(table, key) > np.pi / 2 + 1e-12:
            raise ValueError(f"{key} must be at most 90 deg")


class InertiaTableGeometry(Strict):
    """``type = "inertia-table"``: a wing given by its inertia about the W origin and its
    aerodynamic moment coefficients (``q_span = ½ρ∫c r³ dr``, ``q_hinge = ½ρ∫c² r² dr``,
    ``q_rotation``), as in the Drag PARITy paper's Table I. ``inertia_yy`` defaults to
    ``inertia_zz − inertia_xx`` (a flat plate); mass and centre from the equivalent
    rectangle of q_span and q_hinge. Works with the ``passive-rotation`` aerodynamics."""

    type: Literal["inertia-table"]
    inertia_xx: Quantity("moment_of_inertia", gt=0)
    inertia_yy: Quantity("moment_of_inertia", gt=0) | None = None
    inertia_zz: Quantity("moment_of_inertia", gt=0)
    inertia_xy: Quantity("moment_of_inertia") = "0 kg*m**2"
    q_span: Quantity("moment_of_inertia", gt=0)
    q_hinge: Quantity("moment_of_inertia", gt=0)
    q_rotation: Quantity("moment_of_inertia", gt=0)
    mass: Quantity("mass", gt=0) | None = None

    def tensor(self, key: str = "wings") -> np.ndarray:
        """The inertia tensor [kg m²] (DesignError naming the key if it is not a real body)."""
        return inertia_tensor(self, key)

    def aero_integrals(self, rho: float) -> PassiveAeroIntegrals:
        """Integrals from the moment coefficients at air density ``rho``."""
        return PassiveAeroIntegrals.from_moment_coefficients(self.q_span, self.q_hinge,
                                                             self.q_rotation, rho)  # fmt: skip

    def added_mass(self, rho: float) -> AddedMass:
        """The air carried at density ``rho`` [kg/m³] by the equivalent rectangle of
        ``q_span`` and ``q_hinge`` (hinge on its leading edge, root on the stroke axis; the
        table gives no outline), so ``I_a,yy = (π/2) q_hinge`` exactly."""
        from wingbeat.aero.passive import equivalent_rectangle

        return AddedMass.from_planform(equivalent_rectangle(self.q_span, self.q_hinge, rho), rho)

    def build(self, aero, rho: float, key: str = "wings") -> Wing:
        """The numerical wing, with ``aero`` as its aerodynamic model."""
        from wingbeat.aero.passive import equivalent_rectangle

        t = self.tensor(key)
        rect = equivalent_rectangle(self.q_span, self.q_hinge, rho)
        chord = rect.chord_length
        mass = self.mass if self.mass is not None else 3.0 * self.inertia_xx / chord**2
        return _wing(t, mass, np.array([rect.span / 2, chord / 2, 0.0]), self.rotation, aero)


class InertiaTableWing(InertiaTableGeometry):
    """``[wings] type = "inertia-table"``: both wings this one (mirrored), rotating as
    ``[wings.rotation]`` says."""

    rotation: Rotation

    def sides(self, key: str = "wings") -> tuple:
        """``((left table, its key), (right table, its key))``: this wing on both sides."""
        return ((self, key), (self, key))


SINGLE_WINGS = {"rectangular-plate": RectangularPlateTable, "inertia-table": InertiaTableWing}
"""One wing's table type -> its table with a rotation (what a side of a pair becomes)."""

GEOMETRIES = {"rectangular-plate": RectangularPlateGeometry, "inertia-table": InertiaTableGeometry}
"""``[wings.left]`` / ``[wings.right]`` types of a ``left-right`` pair."""

Geometry = Annotated[Union[tuple(GEOMETRIES.values())], Field(discriminator="type")]  # noqa: UP007


class WingPairTable(Strict):
    """``type = "left-right"``: a left and a right wing that differ (a cut membrane, a
    fabrication asymmetry). ``[wings.left]`` and ``[wings.right]`` are each a
    ``rectangular-plate`` or an ``inertia-table`` (without a rotation table); both wings
    rotate as ``[wings.rotation]`` says (the same hinge on both sides)."""

    type: Literal["left-right"]
    left: Geometry
    right: Geometry
    rotation: Rotation

    @model_validator(mode="after")
    def _same_type(self):
        if self.left.type != self.right.type:
            raise ValueError(
                f"left is a {self.left.type} and right a {self.right.type}; give both sides "
                "the same wing type"
            )
        return self

    def sides(self, key: str = "wings") -> tuple:
        """``((left table, its key), (right table, its key))``, each a one-wing table with
        this pair's rotation."""
        out = []
        for side in ("left", "right"):
            g = getattr(self, side)
            fields = {k: getattr(g, k) for k in type(g).model_fields}
            table = SINGLE_WINGS[g.type].model_construct(**fields, rotation=self.rotation)
            out.append((table, f"{key}.{side}"))
        return tuple(out)
