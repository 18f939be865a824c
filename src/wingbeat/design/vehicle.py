"""Composable vehicle designs: component tables → one :class:`~wingbeat.dynamics.flapping.FlappingSystem`.

A design file is a set of component tables, each with a ``type`` (registries in :mod:`wingbeat.design.components`)::

    [meta]          name, description
    [actuator]      type = "dc-motor" | "linear-piezo" | "unimorph" | "servo"
    [drive]         type = "dc-supply" | "sinusoid" | "spar-sinusoids" | "prescribed-stroke"
    [transmission]  type = "crank-slider" | "balance-bar-differential" | "hybrid-four-bar" |
                    "tec-linkage" | "mfi-thorax" (four actuator inputs)
    [wings]         type = "rectangular-plate" | "inertia-table" (one wing, mirrored) |
                    "left-right" (with [wings.left], [wings.right]), with [wings.rotation]
                    type = "passive" | "fixed" | "correlated" | "driven"
    [aerodynamics]  type = "stroke-torque" | "passive-rotation" | "stroke-plane"
    [body]          yaw_inertia (optional: the airframe's inertia for yaw accelerations)
    [solver]        transient_periods, samples_per_period, rtol, atol
    [studies.*]     trade studies to run with the design (design/components/studies.py)
    [variants.*]    the design with values changed, run as more trials by a study
    [notes]         free text

:func:`resolve` validates the combination (the actuator's output must match the
transmission's input, the aerodynamics must suit the wings' rotation, the linkage must
assemble) and builds the system; every problem names its key. Whether the vehicle is
forced or autonomous follows from the drive. ``docs/examples/`` has two such designs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field

from wingbeat.aero.added_mass import added_mass_of
from wingbeat.design.components import ACTUATORS, AERODYNAMICS, DRIVES, TRANSMISSIONS, WINGS, one_of
from wingbeat.design.components.studies import Studies
from wingbeat.design.fields import PositiveFloat, Quantity, Slug, Strict
from wingbeat.dynamics.crank_drive import CrankDrive
from wingbeat.dynamics.flapping import FlappingSystem
from wingbeat.errors import DesignError, under

__all__ = [
    "ResolvedVehicle",
    "Variant",
    "passive_comparison_design",
    "unsteady_inflow_design",
    "flexible_wing_design",
    "VehicleDesign",
    "build_system",
    "crank_drive",
    "resolve",
]


class Meta(Strict):
    """``[meta]``: what the design is. ``name`` names the output folder, so it is a
    :data:`~wingbeat.design.fields.Slug`."""

    name: Slug = "design"
    description: str = ""


class SolverTable(Strict):
    """``[solver]``: periodic steady-state settings.

    ``transient_periods`` whole periods (of the drive, or of the first period estimate
    for an autonomous vehicle) are integrated before shooting; ``samples_per_period``
    samples of the steady cycle are kept; ``rtol`` is the integrator's relative tolerance.
    """

    transient_periods: int = Field(default=20, ge=1, le=2000)
    samples_per_period: int = Field(default=201, ge=21, le=5001)
    rtol: PositiveFloat = 1e-9
    atol: PositiveFloat | None = None

    @property
    def absolute_tolerance(self) -> float:
        """``atol`` [state units, SI], or ``rtol × 1e-3`` if not given."""
        return self.atol if self.atol is not None else self.rtol * 1e-3


class BodyTable(Strict):
    """``[body]``: the airframe (held fixed in the simulation; its inertia converts the
    cycle-mean torques of the wings into the angular accelerations they would give)."""

    yaw_inertia: Quantity("moment_of_inertia", gt=0) | None = None


class VariantTable(Strict):
    """``[variants.NAME]``: the design with some values changed, run as one more trial.

    ``set`` maps design keys to values written as in the file (``"wings.right.inertia_zz"
    = "42.0 mg*mm**2"``); each variant is validated like a design file of its own
    (:func:`wingbeat.design.load.validate`), so its errors name ``variants.NAME.set.KEY``.
    """

    label: str = ""
    set: dict[str, str | bool | int | float] = Field(default_factory=dict)


class VehicleDesign(Strict):
    """A complete composable design, units resolved to SI."""

    meta: Meta = Meta()
    actuator: one_of(ACTUATORS)
    drive: one_of(DRIVES)
    transmission: one_of(TRANSMISSIONS)
    wings: one_of(WINGS)
    aerodynamics: one_of(AERODYNAMICS)
    body: BodyTable = BodyTable()
    solver: SolverTable = SolverTable()
    studies: Studies = Studies()
    variants: dict[str, VariantTable] = Field(default_factory=dict)
    notes: dict[str, str] = Field(default_factory=dict)


@dataclass(frozen=True)
class Variant:
    """One ``[variants.NAME]`` of a design: its name, label and resolved design."""

    name: str
    label: str
    resolved: ResolvedVehicle


@dataclass(frozen=True)
class ResolvedVehicle:
    """A validated composable design and the system built from it.

    Attributes
    ----------
    design : VehicleDesign
    system : FlappingSystem or CrankDrive
        What the solvers run: :func:`build_system`'s general system, or — for a geared DC
        motor on a constant supply driving a crank-slider with fixed wings and the
        stroke-torque aerodynamics — the same equations written out as a
        :class:`~wingbeat.dynamics.crank_drive.CrankDrive` (:func:`crank_drive`), which
        compiles about 4× faster (tests check the two are equal at random states).
    source : str
    variants : tuple of Variant
        The design's ``[variants.*]``, each resolved (set by
        :func:`wingbeat.design.load.validate`, which has the file's text to apply them to).
    """

    design: VehicleDesign
    system: FlappingSystem | CrankDrive
    source: str
    variants: tuple[Variant, ...] = ()

    def trials(self) -> tuple[Variant, ...]:
        """The variants, or the design itself as the one trial ``"design"`` if it has none."""
        return self.variants or (Variant("design", self.design.meta.name, self),)

    @property
    def general_system(self) -> FlappingSystem:
        """The design as the general :class:`FlappingSystem` (whatever :attr:`system` is)."""
        return build_system(self.design)

    @property
    def gear_ratio(self) -> float:
        """Overall gear ratio N_g of a geared motor [-] (NaN for other actuators)."""
        a = self.design.actuator
        return a.ratio() if hasattr(a, "ratio") else float("nan")

    def describe(self) -> str:
        """One-line description for ``wingbeat check``."""
        d = self.design
        act = d.actuator.type
        if hasattr(d.actuator, "ratio"):
            act += f", gear ratio {self.gear_ratio:g}"
        if d.drive.type == "dc-supply":
            how = f"autonomous at {d.drive.voltage:g} V"
        elif getattr(d.drive, "prescribes_stroke", False):
            how = f"stroke prescribed, ±{np.degrees(d.drive.amplitude):g} deg at {d.drive.frequency:g} Hz"
        else:
            how = f"forced at {d.drive.frequency:g} Hz"
        n = len(self.system.coordinate_names)
        out = (
            f"{act} → {d.transmission.type} → {d.wings.type} "
            f"({d.wings.rotation.type} rotation, {d.aerodynamics.type}); {how}; "
            f"{n} coordinate{'s' if n != 1 else ''}"
        )
        if self.variants:
            out += f"; {len(self.variants)} variants"
        return out


def _build_wings(wings_t, aero_t) -> list:
    """The numerical wings (left, right), each with its aerodynamic model. Components
    raise ParameterError with their argument names; ``under()`` puts them at the key of
    their table."""
    wings = []
    for side, key in wings_t.sides("wings"):
        with under("aerodynamics"):
            aero = aero_t.build(side, key="aerodynamics")
        with under(key):
            if side.type == "inertia-table":
                wings.append(side.build(aero, aero_t.air_density, key=key))
            else:
                wings.append(side.build(aero, key=key))
    return wings


def build_system(design: VehicleDesign) -> FlappingSystem:
    """The numerical system of a validated design (DesignError / AssemblyError naming the key).

    The actuator drives the transmission's input; the transmission carries the left and
    the right wing (``wings.sides()``: one wing mirrored, or a ``left-right`` pair); each
    wing gets the aerodynamic model; the drive feeds the actuator. A transmission with
    several inputs (its ``inputs``, e.g. the ``mfi-thorax``'s four spar actuators) gets one
    actuator of the ``[actuator]`` table on each, and the drive gives one signal per input
    (its ``build_inputs(inputs)``, or its one signal repeated). A transmission that sets
    the wings' rotation (``drives_rotation``) needs ``driven`` rotation, and only it.
    """
    act_t, tr_t, wings_t, aero_t = (
        design.actuator,
        design.transmission,
        design.wings,
        design.aerodynamics,
    )
    if act_t.output != tr_t.input:
        raise DesignError(
            "actuator.type", act_t.type,
            f"has a {act_t.output} output; a {tr_t.type} transmission needs a {tr_t.input} input",
            "a rotary actuator (dc-motor) for a crank-slider, a linear one (linear-piezo) for "
            "the differential and four-bar linkages, a servo for the tec-linkage",
        )  # fmt: skip
    kinematic = getattr(design.drive, "prescribes_stroke", False)
    if kinematic != (tr_t.input == "rotary-position"):
        raise DesignError(
            "drive.type", design.drive.type,
            "a prescribed stroke needs a transmission that only holds the wings' pitch, and "
            f"such a transmission needs the stroke prescribed ({tr_t.type} on a "
            f"{design.drive.type} drive cannot work)",
            'a "prescribed-stroke" drive with a tec-linkage; a "sinusoid" or "dc-supply" '
            "drive with the other transmissions",
        )  # fmt: skip
    if kinematic:
        if getattr(aero_t, "added_mass", False):
            raise DesignError(
                "aerodynamics.added_mass", True,
                "is not modelled on a prescribed stroke (the pitch dynamics there carry no "
                "air inertia)", "false",
            )  # fmt: skip
        return prescribed_stroke_system(design)
    if getattr(wings_t, "twist", None) is not None:
        raise DesignError("wings.twist", "present",
                          "twisting wings are modelled on a prescribed stroke only",
                          'drive.type = "prescribed-stroke" with a tec-linkage, or remove '
                          "[wings.twist]")  # fmt: skip
    rot = wings_t.rotation
    if getattr(tr_t, "drives_rotation", False) != getattr(rot, "driven", False):
        if getattr(rot, "driven", False):
            why, allowed = (f"the {tr_t.type} transmission does not turn the wings about their "
                            "hinges", '"passive", "fixed" or "correlated"')  # fmt: skip
        else:
            why, allowed = (f"the {tr_t.type} transmission sets the wings' rotation (by the "
                            "phase of its spars)", '"driven"')  # fmt: skip
        raise DesignError("wings.rotation.type", rot.type, why, allowed)
    if rot.type == "correlated" and rot.reference_amplitude is None:  # "kinematic"
        if not hasattr(tr_t, "neutral_half_stroke"):
            raise DesignError("wings.rotation.reference_amplitude", "kinematic",
                              f"a {tr_t.type} has no neutral kinematic stroke to take it from",
                              "an angle, e.g. \"55 deg\"")  # fmt: skip
        with under("transmission"):
            half = tr_t.neutral_half_stroke()
        rot = rot.model_copy(update={"reference_amplitude": half})
        wings_t = wings_t.model_copy(update={"rotation": rot})
    passive = wings_t.rotation.coordinates
    if not passive and not tr_t.rotation_coordinates_optional:
        raise DesignError(
            "wings.rotation.type", wings_t.rotation.type,
            f"the {tr_t.type} model carries passively rotating wings", '"passive"',
        )  # fmt: skip
    wings = _build_wings(wings_t, aero_t)
    with under("transmission"):
        kin = tr_t.kinematics(passive, key="transmission")
        flexures = tr_t.flexure_stiffness(key="transmission")
    inputs = getattr(tr_t, "inputs", ("input",))  # one actuator and one signal per input
    with under("actuator"):
        actuators = tuple(act_t.build() for _ in inputs)  # a gear train's errors carry their key
    with under("drive"):
        build_inputs = getattr(design.drive, "build_inputs", None)
        if build_inputs is not None:
            drives = build_inputs(inputs)
        else:
            drives = tuple(design.drive.build() for _ in inputs)
    if design.drive.type == "dc-supply" and (
        kin.advancing is None or not hasattr(actuators[0], "speed_guess")
    ):
        raise DesignError(
            "drive.type", design.drive.type,
            f"a constant supply makes the vehicle autonomous, which needs a rotary actuator "
            f"turning a crank that advances every cycle ({act_t.type} on {tr_t.type} cannot)",
            'a "sinusoid" drive, or a dc-motor on a crank-slider',
        )  # fmt: skip
    return FlappingSystem(
        kinematics=kin,
        wings=tuple(wings),
        flexure_stiffness=flexures,
        actuators=actuators,
        drives=drives,
        constraint=tr_t.constraint(kin),
    )


def prescribed_stroke_system(design: VehicleDesign):
    """The design as a :class:`~wingbeat.dynamics.prescribed_stroke.PrescribedStrokeSystem`:
    a ``prescribed-stroke`` drive flaps the wings, a ``servo`` per wing holds its pitch
    through a ``tec-linkage``, the wings pitch passively on their roots (DesignError /
    AssemblyError naming the key)."""
    import jax.numpy as jnp

    from wingbeat.dynamics.prescribed_stroke import PitchServos, PrescribedStrokeSystem

    act_t, tr_t, wings_t, aero_t, drive_t = (design.actuator, design.transmission,
                                             design.wings, design.aerodynamics, design.drive)  # fmt: skip
    if not wings_t.rotation.coordinates or wings_t.rotation.type != "passive":
        raise DesignError("wings.rotation.type", wings_t.rotation.type,
                          "on a prescribed stroke the wings pitch on their roots, held by the "
                          "servos", '"passive" (its hinge_stiffness is the root\'s)')  # fmt: skip
    with under("actuator"):
        servo = act_t.build()
    linkage = tr_t.linkage(act_t.angle_range, key="transmission")
    commands = []
    for side in ("left", "right"):
        twist = getattr(drive_t, f"twist_{side}")
        arm = float(linkage.arm_angle(twist, tr_t.arm_name))  # NaN past the arm's reach
        if not abs(arm) <= act_t.angle_range * (1 + 1e-12):  # the reach itself is allowed
            most = float(linkage.twist(act_t.angle_range, tr_t.arm_name))
            raise DesignError(
                f"drive.twist_{side}", f"{np.degrees(twist):g} deg",
                f"needs a servo angle past the servo's ±{np.degrees(act_t.angle_range):g} deg "
                f"limit (actuator.angle_range) through the {tr_t.arm} arm",
                f"a twist within ±{np.degrees(most):.2f} deg",
            )  # fmt: skip
        commands.append(arm)
    wings = _build_wings(wings_t, aero_t)
    with under("drive"):
        stroke = drive_t.build()
    pitch = PitchServos(servo=servo, linkage=linkage, command=jnp.asarray(commands),
                        arm=tr_t.arm_name)  # fmt: skip
    if getattr(wings_t, "twist", None) is not None:
        from wingbeat.dynamics.twisting_wing import TwistingStrokeSystem

        with under("wings.twist"):
            twists = tuple(wings_t.twist_model(w, np.asarray(w.aero.r)) for w in wings)
        return TwistingStrokeSystem(stroke=stroke, wings=tuple(wings), pitch=pitch,
                                    twists=twists)  # fmt: skip
    return PrescribedStrokeSystem(stroke=stroke, wings=tuple(wings), pitch=pitch)


def crank_drive(design: VehicleDesign) -> CrankDrive | None:
    """The design as a 1-DOF :class:`CrankDrive` if it has exactly that structure — a
    ``dc-motor`` on a ``dc-supply`` turning a ``crank-slider`` that carries ``fixed``
    wings with quasi-steady ``stroke-torque`` aerodynamics (no inflow states) — else None.
    Same equations as
    :func:`build_system` (``tests/unit/test_composed_systems.py``), fewer operations."""
    d = design
    if not (d.actuator.type == "dc-motor" and d.drive.type == "dc-supply"
            and d.transmission.type == "crank-slider" and d.wings.rotation.type == "fixed"
            and d.aerodynamics.type == "stroke-torque" and d.wings.type == "rectangular-plate"
            and not d.aerodynamics.has_states):  # fmt: skip
        return None
    system = build_system(design)
    motor = system.actuators[0]
    air = added_mass_of(system.wings[0].aero, 0.0, 0.0)  # fixed wings: the broadside air
    wing_inertia = system.wings[0].inertia_W[1, 1] + (0.0 if air is None else air.inertia_W[1, 1])
    return CrankDrive(
        mechanism=system.kinematics.mechanism,
        motor=motor.motor,
        gear_ratio=motor.gear_ratio,
        wing_inertia=float(wing_inertia),
        aero=system.wings[0].aero,
        voltage=d.drive.voltage,
        crank_inertia=d.transmission.crank_inertia,
        n_wings=2,
    )


def _check_studies(
    design: VehicleDesign, trials: tuple[str, ...] | None = None, trial: str = "design"
) -> None:
    st, d = design.studies, design
    trials = trials if trials is not None else ("design", *d.variants)
    # the crank studies take one wing (mirrored): not a left-right pair, and quasi-steady
    # aerodynamics (no inflow states: the crank angle is the only coordinate)
    crank = (d.actuator.type == "dc-motor" and d.drive.type == "dc-supply"
             and d.transmission.type == "crank-slider" and not d.wings.rotation.coordinates
             and d.wings.type != "left-right"
             and not getattr(d.aerodynamics, "has_states", False))  # fmt: skip
    for name in st.CRANK:
        if getattr(st, name) is not None and not crank:
            raise DesignError(
                f"studies.{name}", "present",
                "the studies run on a crank drive whose only coordinate is the crank angle",
                "a dc-motor on a dc-supply turning a crank-slider with one (mirrored) fixed "
                "or correlated wing and quasi-steady aerodynamics, or remove the table",
            )  # fmt: skip
    needs = {  # beyond the crank drive every study needs
        "aero_torque": (d.aerodynamics.type == "stroke-torque" and d.transmission.type == "crank-slider",
                        "stroke-torque aerodynamics on a crank-slider"),
        "strength": (d.wings.type == "rectangular-plate" and d.wings.material is not None,
                     "a rectangular-plate wing of a named material"),
        "differential_lock": (d.transmission.type == "balance-bar-differential"
                              and not getattr(d.transmission, "lock", True),
                              "a balance-bar-differential transmission with lock = false"),
        "control_sweep": (d.transmission.type == "hybrid-four-bar" and d.drive.type == "sinusoid",
                          "a hybrid-four-bar transmission (its delta2 is the control) on a "
                          "sinusoid drive"),
        "four_bar_kinematics": (st.control_sweep is not None, "[studies.control_sweep] too"),
        "passive_comparison": (st.control_sweep is not None, "[studies.control_sweep] too"),
    }  # fmt: skip
    tec = d.transmission.type == "tec-linkage"
    for name in st.TEC:
        needs[name] = (tec, "a tec-linkage transmission on a prescribed-stroke drive")
    needs["unsteady_inflow"] = (
        tec
        and d.aerodynamics.type == "passive-rotation"
        and not getattr(d.aerodynamics, "has_states", False)
        and d.wings.type == "rectangular-plate",
        "a tec-linkage transmission with quasi-steady passive-rotation aerodynamics "
        '(inflow = "quasi-steady") on rectangular-plate wings',
    )
    needs["flexible_wing"] = (
        needs["unsteady_inflow"][0] and getattr(d.wings, "twist", None) is None,
        "a tec-linkage transmission with quasi-steady passive-rotation aerodynamics "
        "on rigid rectangular-plate wings (no [wings.twist])",
    )
    mfi = d.transmission.type == "mfi-thorax"
    for name in st.MFI:
        needs[name] = (mfi, "an mfi-thorax transmission (the MFI thorax's spars)")
    for name, (ok, what) in needs.items():
        if getattr(st, name) is not None and not ok:
            raise DesignError(f"studies.{name}", "present", f"this study needs {what}",
                              "remove the table or change the components")  # fmt: skip
    _check_control_studies(design)
    if mfi:
        present = [n for n in st.MFI if getattr(st, n) is not None]
        if present and getattr(d.aerodynamics, "added_mass", False):
            raise DesignError(
                "aerodynamics.added_mass", True,
                f"the MFI studies ({', '.join(present)}) use the linear thorax of eqs. "
                "(4)-(7), which has no added mass",
                "false, or remove the [studies.*] tables",
            )  # fmt: skip
        _check_mfi_studies(design)
    if d.variants and st.differential_lock is None and not tec:
        raise DesignError(
            "variants", sorted(d.variants),
            "variants are run by the differential-lock study and by prescribed-stroke TEC "
            "designs only, so far",
            "add [studies.differential_lock], or remove the variants",
        )  # fmt: skip
    cm = st.control_moments
    if cm is not None and cm.trial not in trials:
        raise DesignError("studies.control_moments.trial", cm.trial, "no such trial",
                          ", ".join(f'"{v}"' for v in trials))  # fmt: skip
    if tec:
        _check_twists(design, trial)
    for name, var in d.variants.items():
        for key in var.set:
            if key.split(".")[0] in ("variants", "meta", "studies"):
                raise DesignError(f"variants.{name}.set", key, "a variant cannot change this",
                                  "keys of the component and solver tables")  # fmt: skip


def _check_mfi_studies(design: VehicleDesign) -> None:
    """The MFI studies' own limits, so ``wingbeat check`` finds them: the wing must
    assemble at the differential study's spar phase, the trajectory must be reachable by
    the spars and within ±``transmission.stroke``, the force loop must be stable."""
    st, t = design.studies, design.transmission
    if st.wing_differential is not None:
        st.wing_differential.check(t.differential())
    if st.trajectory is not None:
        tr = t.spar_transmission()
        st.trajectory.actuators(t.differential(), tr, tr, t.stroke)
    if st.force_control is not None:
        st.force_control.loop()
    sc = st.stroke_control
    if sc is not None:
        u0 = getattr(design.drive, "amplitude", None)
        if u0 is None or not sc.voltage_min <= u0 <= sc.voltage_max:
            raise DesignError("studies.stroke_control.voltage_max", f"{sc.voltage_max:g} V",
                              f"the loop starts at the drive's amplitude ({u0} V), which must "
                              "lie within [voltage_min, voltage_max]",
                              "limits around drive.amplitude")  # fmt: skip


def _check_twists(design: VehicleDesign, trial: str = "design") -> None:
    """Every twist the TEC studies command on this trial (the free-play study runs on the
    design, the control moments on their trial) must be within the servo's reach."""
    st, act, tr = design.studies, design.actuator, design.transmission
    linkage = tr.linkage(act.angle_range)
    most = float(linkage.twist(act.angle_range, tr.arm_name))
    wanted = []
    if st.free_play is not None and trial == "design":
        wanted += [("studies.free_play.twists", t) for t in st.free_play.twists]
    if st.control_moments is not None and st.control_moments.trial == trial:
        cm = st.control_moments
        wanted += [(f"studies.control_moments.inputs.{n}", cm.twist * m)
                   for n, pair in cm.inputs.items() for m in pair]  # fmt: skip
    for key, twist in wanted:
        if not abs(twist) <= most * (1 + 1e-12):
            raise DesignError(key, f"{np.degrees(twist):g} deg",
                              f"is a twist command past the servo's ±{np.degrees(act.angle_range):g} "
                              f"deg limit through the {tr.arm} arm",
                              f"twists within ±{np.degrees(most):.2f} deg")  # fmt: skip


def _check_control_studies(design: VehicleDesign) -> None:
    """The four-bar must assemble over every control position and stroke the studies use;
    the passive comparison's tables must suit the wings."""
    from wingbeat.mechanisms.hybrid_transmission import HybridTransmission

    st, t = design.studies, design.transmission
    if st.control_sweep is None:
        return
    with under("transmission"):
        tr = HybridTransmission(t.L1, t.L2, t.L3, t.L4)
    d2 = list(st.control_sweep.delta2)
    r = t.delta1_range
    tr.check_assembly((-r, r), (min(d2), max(d2)), key="studies.control_sweep.delta2")
    k = st.four_bar_kinematics
    if k is not None:
        a = k.delta1_amplitude
        lo, hi = min(k.delta2_min, *d2), max(k.delta2_max, *d2)
        tr.check_assembly((-a, a), (lo, hi), key="studies.four_bar_kinematics")
    if st.passive_comparison is not None:  # its combination errors, early, at its keys
        try:
            build_system(passive_comparison_design(design))
        except DesignError as err:
            where = "studies.passive_comparison"
            for mine, theirs in (("aerodynamics", "aerodynamics"), ("wings.rotation", "rotation")):
                if err.key == mine or err.key.startswith(mine + "."):
                    key = f"{where}.{theirs}{err.key[len(mine) :]}"
                    break
            else:
                raise  # not from the replaced tables
            raise DesignError(key, err.value, err.problem, err.allowed) from None


def unsteady_inflow_design(design: VehicleDesign) -> VehicleDesign:
    """The design with Peters' inflow on its passive-rotation strips, as
    ``[studies.unsteady_inflow]`` asks (and no studies): what that study solves."""
    st = design.studies.unsteady_inflow
    aero = design.aerodynamics.model_copy(update={"inflow": "peters", "strips": st.strips,
                                                  "inflow_states": st.inflow_states})  # fmt: skip
    return design.model_copy(update={"aerodynamics": aero, "studies": Studies()})


def flexible_wing_design(design: VehicleDesign, inflow: str) -> VehicleDesign:
    """The design with its wings twisting as ``[studies.flexible_wing]`` asks, with
    ``inflow`` ``"quasi-steady"`` or ``"peters"`` (the strips and states of
    ``[studies.unsteady_inflow]``, or its defaults), and no studies."""
    from wingbeat.design.components.studies import UnsteadyInflowStudy
    from wingbeat.design.components.wings import WingTwistTable

    st = design.studies
    twist = WingTwistTable.model_construct(**st.flexible_wing.model_dump())  # validated there
    wings = design.wings.model_copy(update={"twist": twist})
    aero = design.aerodynamics
    if inflow == "peters":
        u = st.unsteady_inflow or UnsteadyInflowStudy()
        aero = aero.model_copy(update={"inflow": "peters", "strips": u.strips,
                                       "inflow_states": u.inflow_states})  # fmt: skip
    return design.model_copy(update={"wings": wings, "aerodynamics": aero, "studies": Studies()})


def passive_comparison_design(design: VehicleDesign) -> VehicleDesign:
    """The design with ``[studies.passive_comparison]``'s rotation and aerodynamics (and
    no studies): what the passive comparison solves."""
    pc = design.studies.passive_comparison
    wings = design.wings.model_copy(update={"rotation": pc.rotation})
    return design.model_copy(update={"wings": wings, "aerodynamics": pc.aerodynamics,
                                     "studies": Studies()})  # fmt: skip


def resolve(
    design: VehicleDesign,
    source: str,
    trials: tuple[str, ...] | None = None,
    trial: str = "design",
) -> ResolvedVehicle:
    """Check the combination and build the system, then check the studies against it
    (raises DesignError / AssemblyError; the design's own errors come first). ``trials``:
    the names a study may refer to (default ``"design"`` and the design's variants; a
    variant is checked with its parent's); ``trial``: which of them this design is."""
    system = crank_drive(design) or build_system(design)
    _check_studies(design, trials, trial)
    return ResolvedVehicle(design, system, source)
