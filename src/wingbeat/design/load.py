"""Read, validate and resolve design files.

``load_design(path)`` → :class:`ResolvedCrankDrive` (validated tables in SI plus
the objects built from them: gear train, material, crank-slider). Every problem
raises :class:`~wingbeat.errors.DesignError` (key path, value, what is allowed),
:class:`~wingbeat.errors.AssemblyError` (geometry that cannot assemble) or
:class:`~wingbeat.errors.DesignFileError` (missing file, TOML syntax).
"""

from __future__ import annotations

import tomllib
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax.numpy as jnp
from pydantic import ValidationError

from wingbeat.actuators.dc_motor import DCMotor
from wingbeat.aero.coefficients import COEFFICIENT_MODELS
from wingbeat.aero.quasi_steady import RectangularWingAero, StripWingAero
from wingbeat.design.crank_drive import CrankDriveDesign
from wingbeat.design.drag_parity import DragParityDesign, ResolvedDragParity
from wingbeat.design.drag_parity import resolve as resolve_drag_parity
from wingbeat.design.hybrid_actuator import HybridActuatorDesign, ResolvedHybridActuator
from wingbeat.design.hybrid_actuator import resolve as resolve_hybrid_actuator
from wingbeat.dynamics.crank_drive import CrankDrive
from wingbeat.errors import AssemblyError, DesignError, DesignFileError
from wingbeat.geometry import Rectangular
from wingbeat.mechanisms.crank_slider import CrankSlider
from wingbeat.mechanisms.gears import GearTrain
from wingbeat.structures import Material, material

KINDS = {
    "crank-drive": CrankDriveDesign,
    "drag-parity": DragParityDesign,
    "hybrid-actuator": HybridActuatorDesign,
}


@dataclass(frozen=True)
class ResolvedCrankDrive:
    """A validated crank-drive design with its derived objects (all SI).

    Attributes
    ----------
    design : CrankDriveDesign
        The validated tables.
    gear_train : GearTrain
    material : Material
        Wing-sheet material.
    mechanism : CrankSlider
    source : str
        Where the design came from (path or case name).
    """

    design: CrankDriveDesign
    gear_train: GearTrain
    material: Material
    mechanism: CrankSlider
    source: str

    @property
    def gear_ratio(self) -> float:
        """Overall gear ratio N_g [-] from the gear topology."""
        return self.gear_train.ratio

    def describe(self) -> str:
        """One-line description for ``wingbeat check``."""
        return f"gear ratio {self.gear_ratio:g}, {self.design.operating.voltage:g} V"


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file; missing files and syntax errors raise DesignFileError."""
    p = Path(path)
    if not p.is_file():
        raise DesignFileError(f"{p}: design file not found")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise DesignFileError(f"{p}: not valid TOML ({exc})") from None
    except OSError as exc:
        raise DesignFileError(f"{p}: cannot read ({exc.strerror})") from None


def validate(
    data: dict[str, Any], source: str = "<design>"
) -> ResolvedCrankDrive | ResolvedDragParity | ResolvedHybridActuator:
    """Validate a parsed design table and build its derived objects.

    Raises
    ------
    DesignError, AssemblyError
    """
    meta = data.get("meta")
    kind = meta.get("kind") if isinstance(meta, dict) else None
    if kind not in KINDS:
        raise DesignError(
            "meta.kind", kind, "unknown or missing design kind", f"one of {sorted(KINDS)}"
        )
    try:
        design = KINDS[kind].model_validate(data)
    except ValidationError as exc:
        raise _first_error(exc, data, KINDS[kind]) from None
    if kind == "drag-parity":
        return resolve_drag_parity(design, source)
    if kind == "hybrid-actuator":
        return resolve_hybrid_actuator(design, source)
    gear_train = GearTrain.from_dict(design.gear_train, key="gear_train")
    try:
        mat = material(design.wing.material)
    except DesignError as err:
        raise DesignError("wing.material", err.value, err.problem, err.allowed) from None
    try:
        mech = CrankSlider(
            a=design.mechanism.a,
            crank_radius=design.mechanism.crank_radius,
            rod_length=design.mechanism.rod_length,
            h0=design.mechanism.h0,
        )
    except AssemblyError as err:
        raise AssemblyError(f"mechanism.rod_length: {err}") from None
    return ResolvedCrankDrive(design, gear_train, mat, mech, source)


def load_design(
    path: str | Path,
) -> ResolvedCrankDrive | ResolvedDragParity | ResolvedHybridActuator:
    """Read and validate a design file (see :func:`validate`)."""
    return validate(read_toml(path), source=str(path))


def _first_error(exc: ValidationError, data: dict, schema) -> DesignError:
    errors = exc.errors(include_url=False)
    # A misspelt key shows up twice (unknown + missing): report the unknown key, the typo.
    err = next((e for e in errors if e.get("type") == "extra_forbidden"), errors[0])
    loc = err.get("loc", ())
    key = ".".join(_loc_part(p) for p in loc).replace(".[", "[") or "<root>"
    value = _lookup(data, loc)
    kind = err.get("type", "")
    msg = err.get("msg", "invalid value")
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    if kind == "extra_forbidden":
        return DesignError(key, value, "unknown key", _allowed_keys(loc, schema))
    if kind == "missing":
        return DesignError(key, None, "required key is missing", "add it to the design file")
    return DesignError(key, value, msg)


def _loc_part(p) -> str:
    return f"[{p}]" if isinstance(p, int) else str(p)


def _lookup(data, loc):
    cur = data
    for p in loc:
        try:
            cur = cur[p]
        except (KeyError, IndexError, TypeError):
            return None
    return cur


def _allowed_keys(loc, schema) -> str:
    """List the keys the schema allows in the table that holds ``loc[-1]``."""
    skip = False
    for p in loc[:-1]:
        if isinstance(p, int) or skip:
            skip = False
            continue
        field = schema.model_fields.get(p)
        ann = field.annotation if field is not None else None
        if typing.get_origin(ann) is dict:  # [wings.NAME]: the next part is a user key
            ann, skip = typing.get_args(ann)[1], True
        sub = next(
            (a for a in getattr(ann, "__args__", (ann,)) if hasattr(a, "model_fields")), None
        )
        if sub is None:
            return "see docs/design-files.md"
        schema = sub
    return "allowed keys: " + ", ".join(schema.model_fields)


def wing_planform(resolved: ResolvedCrankDrive) -> Rectangular:
    """The wing planform of a crank-drive design (root on the stroke axis)."""
    w = resolved.design.wing
    return Rectangular(span=w.span, chord=w.chord)


def wing_inertia(resolved: ResolvedCrankDrive) -> float:
    """One wing's inertia about its stroke axis (y_W through the root) [kg m²].

    The sheet's own inertia (areal density = material density × thickness, or
    the given ``wing.mass`` spread uniformly) plus ``wing.extra_inertia``.
    """
    w = resolved.design.wing
    plan = wing_planform(resolved)
    if w.mass is not None:
        props = plan.mass_properties(mass=w.mass, thickness=w.thickness)
    else:
        props = plan.mass_properties(
            areal_density=resolved.material.density * w.thickness, thickness=w.thickness
        )
    return props.about_axis([0.0, 1.0, 0.0]) + w.extra_inertia


def build_crank_drive(
    resolved: ResolvedCrankDrive,
    gear_ratio: float | None = None,
    voltage: float | None = None,
    free_stream: float | None = None,
) -> CrankDrive:
    """Numerical model of a resolved design; optional overrides for trade studies.

    Parameters
    ----------
    resolved : ResolvedCrankDrive
    gear_ratio : float, optional
        N_g [-] instead of the gear train's.
    voltage : float, optional
        Motor voltage [V] instead of ``operating.voltage``.
    free_stream : float, optional
        In-plane free stream [m/s] instead of ``aero.free_stream``.
    """
    d = resolved.design
    v_inf = d.aero.free_stream if free_stream is None else free_stream
    if d.aero.method == "closed-form":
        aero = RectangularWingAero(
            span=d.wing.span,
            chord=d.wing.chord,
            a_N=d.aero.a_N,
            v_inf=v_inf,
            rho=d.aero.air_density,
        )
    else:
        r, c, w = wing_planform(resolved).span_nodes(d.aero.strips)
        coeffs = COEFFICIENT_MODELS[d.aero.coefficients]
        coeffs = coeffs(a_N=d.aero.a_N) if d.aero.coefficients == "normal-sine" else coeffs()
        aero = StripWingAero(
            r=jnp.asarray(r), c=jnp.asarray(c), w=jnp.asarray(w), coefficients=coeffs,
            v_inf=v_inf, rho=d.aero.air_density,
        )  # fmt: skip
    m = d.motor
    return CrankDrive(
        mechanism=resolved.mechanism,
        motor=DCMotor(m.torque_constant, m.resistance, m.rotor_inertia, m.viscous_friction),
        gear_ratio=resolved.gear_ratio if gear_ratio is None else gear_ratio,
        wing_inertia=wing_inertia(resolved),
        aero=aero,
        voltage=d.operating.voltage if voltage is None else voltage,
        crank_inertia=d.crank.inertia,
        n_wings=d.wing.count,
    )
