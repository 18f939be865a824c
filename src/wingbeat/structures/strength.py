"""Root bending strength of a sheet wing.

Model: the wing is a thin rectangular sheet (chord ``c`` by thickness ``t``)
clamped at the root and linearly elastic. The loads about the flapping axis
(aerodynamic torque plus, for a flapping wing, the sheet's own inertial moment
``I_w φ̈``) are reacted at the root as a bending moment about the sheet's
chordwise (width) axis, so the peak root stress is ``6 M / (c t^2)`` with ``M``
the largest root bending moment over the stroke, supplied by the caller.
Stress concentrations, fatigue and buckling are not included.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from wingbeat.errors import ParameterError
from wingbeat.structures.materials import Material, material

__all__ = ["WingStrength", "minimum_thickness", "sheet_bending_stress", "wing_root_strength"]

# Relative slack so that a thickness from ``minimum_thickness`` passes its own check.
_PASS_RTOL = 1e-12


def _positive(name: str, value: object, unit: str) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not (math.isfinite(value) and value > 0)
    ):
        raise ParameterError(name, value, "must be positive and finite", f"a float > 0 {unit}")
    return float(value)


def _moment(value: object) -> float:
    """Magnitude of a root moment; its sign (stroke direction) is irrelevant to strength."""
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not (math.isfinite(value) and value != 0)
    ):
        raise ParameterError(
            "root_moment", value, "must be finite and non-zero", "a float [N m] (sign ignored)"
        )
    return abs(float(value))


def _material(m: Material | str) -> Material:
    return material(m) if isinstance(m, str) else m


def sheet_bending_stress(moment: float, width: float, thickness: float) -> float:
    """Peak bending stress of a rectangular sheet section, ``6 |M| / (b t^2)``.

    The section (width ``b``, thickness ``t``) is bent about its width axis, as a
    sheet wing root is under the aerodynamic root moment. Linear elastic.

    Parameters
    ----------
    moment : float
        Bending moment [N m]; its sign is ignored.
    width : float
        Section width (the wing root chord) [m], > 0.
    thickness : float
        Sheet thickness [m], > 0.

    Returns
    -------
    float
        Peak (outer-fibre) normal stress [Pa].

    Raises
    ------
    DesignError
        If ``moment`` is zero or non-finite, or ``width``/``thickness`` are not
        positive and finite.
    """
    m = _moment(moment)
    b = _positive("width", width, "[m]")
    t = _positive("thickness", thickness, "[m]")
    return 6.0 * m / (b * t * t)


@dataclass(frozen=True)
class WingStrength:
    """Result of a wing root strength check.

    Attributes
    ----------
    root_moment : float
        Magnitude of the largest root bending moment [N m].
    stress : float
        Peak root bending stress [Pa].
    allowable : float
        Material strength used as the allowable stress [Pa].
    safety_factor : float
        ``allowable / stress`` [-].
    required_safety_factor : float
        Safety factor the check was made against [-].
    passes : bool
        ``safety_factor >= required_safety_factor`` (to a relative 1e-12).
    """

    root_moment: float
    stress: float
    allowable: float
    safety_factor: float
    required_safety_factor: float
    passes: bool


def wing_root_strength(
    root_moment: float,
    chord: float,
    thickness: float,
    material: Material | str,
    required_safety_factor: float = 1.0,
) -> WingStrength:
    """Check a sheet wing, clamped at the root, against its material strength.

    Assumes a linear-elastic sheet of root chord ``chord`` and uniform ``thickness``
    clamped at the root; ``root_moment`` is the largest magnitude over the stroke of the
    moment about the flapping axis reacted at the root (aerodynamic + inertial).

    Parameters
    ----------
    root_moment : float
        Largest root bending moment [N m]; sign ignored.
    chord : float
        Root chord (section width) [m], > 0.
    thickness : float
        Sheet thickness [m], > 0.
    material : Material or str
        The sheet material, or its key in the material table.
    required_safety_factor : float, optional
        Required ``allowable / stress`` [-], > 0. Default 1.

    Returns
    -------
    WingStrength
    """
    mat = _material(material)
    sf_req = _positive("required_safety_factor", required_safety_factor, "[-]")
    stress = sheet_bending_stress(root_moment, chord, thickness)
    sf = mat.strength / stress
    return WingStrength(
        root_moment=_moment(root_moment),
        stress=stress,
        allowable=mat.strength,
        safety_factor=sf,
        required_safety_factor=sf_req,
        passes=sf >= sf_req * (1.0 - _PASS_RTOL),
    )


def minimum_thickness(
    root_moment: float, chord: float, material: Material | str, safety_factor: float = 1.0
) -> float:
    """Thinnest sheet whose root stress times ``safety_factor`` equals the strength.

    Closed-form inverse of :func:`sheet_bending_stress`:
    ``t = sqrt(6 |M| SF / (c sigma_allow))``. Same assumptions as
    :func:`wing_root_strength` (clamped root, linear elastic, largest root moment).

    Parameters
    ----------
    root_moment : float
        Largest root bending moment [N m]; sign ignored.
    chord : float
        Root chord (section width) [m], > 0.
    material : Material or str
        The sheet material, or its key in the material table.
    safety_factor : float, optional
        Required safety factor [-], > 0. Default 1.

    Returns
    -------
    float
        Minimum thickness [m].
    """
    mat = _material(material)
    m = _moment(root_moment)
    c = _positive("chord", chord, "[m]")
    sf = _positive("safety_factor", safety_factor, "[-]")
    return math.sqrt(6.0 * m * sf / (c * mat.strength))
