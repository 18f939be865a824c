"""Unit parsing at the boundary: design-file strings such as ``"467 mN/mm"`` to SI floats.

This is the only module that touches pint. Everything past it is a plain SI
float (or array) in radians.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache

import pint

from wingbeat.errors import DesignError

# Dimension name -> a pint unit whose dimensionality defines it, and the SI unit
# the value is converted to.
DIMENSIONS: dict[str, str] = {
    "length": "m",
    "area": "m**2",
    "mass": "kg",
    "time": "s",
    "frequency": "Hz",
    "angle": "rad",
    "angular_velocity": "rad/s",
    "voltage": "V",
    "current": "A",
    "resistance": "ohm",
    "torque": "N*m",
    "force": "N",
    "stiffness": "N/m",
    "rotational_stiffness": "N*m/rad",
    "torsional_rigidity": "N*m**2",
    "torque_constant": "N*m/A",
    "moment_of_inertia": "kg*m**2",
    "rotational_damping": "N*m*s/rad",
    "density": "kg/m**3",
    "areal_density": "kg/m**2",
    "pressure": "Pa",
    "velocity": "m/s",
    "power": "W",
    "piezoelectric_coefficient": "m/V",
    "dimensionless": "",
}


MAX_LENGTH = 200
"""Longest quantity string accepted (characters); checked before pint sees it."""
MAX_EXPONENT = 12
"""Largest power (``m**3``, ``10**-6``) accepted: exponents are plain numbers up to this."""

_TOKEN = re.compile(
    r"\s+|(?P<number>(?:\d[\d_]*(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)|(?P<power>\*\*|\^)"
    r"|(?P<name>[^\W\d]\w*)|(?P<op>[*/()+\-%°])"
)


def _check_expression(text: str) -> str | None:
    """Why ``text`` is refused before pint evaluates it (None if it may be parsed).

    Bounds the work pint does: at most :data:`MAX_LENGTH` characters, only numbers, unit
    names, ``* / ( ) + - %`` and powers whose exponent is a plain number of magnitude at
    most :data:`MAX_EXPONENT` (so ``"2**1024 V"`` and ``"10**10**10 m/s"`` are errors,
    not an overflow or a hang).
    """
    if len(text) > MAX_LENGTH:
        return f"longer than {MAX_LENGTH} characters"
    tokens = []
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            return f"unexpected character {text[pos]!r} at position {pos}"
        pos = m.end()
        if m.lastgroup is not None:
            tokens.append((m.lastgroup, m.group()))
    for i, (group, _) in enumerate(tokens):
        if group != "power":
            continue
        j = i + 1
        if j < len(tokens) and tokens[j][1] in "+-":
            j += 1
        if j >= len(tokens) or tokens[j][0] != "number":
            return "an exponent must be a plain number (write m**2, not m**(2))"
        if float(tokens[j][1].replace("_", "")) > MAX_EXPONENT:
            return f"exponent {tokens[j][1]} is larger than {MAX_EXPONENT}"
        if j + 1 < len(tokens) and tokens[j + 1][0] == "power":
            return "chained powers (a**b**c) are not allowed"
    return None


def _pint_quantity(text: str, key: str, allowed: str):
    """``text`` as a pint quantity (or a plain number), bounded by :func:`_check_expression`;
    every failure is a :class:`DesignError` naming ``key``."""
    why = _check_expression(text)
    if why is not None:
        raise DesignError(key, _shown(text), f"cannot parse as a quantity: {why}", allowed)
    try:
        return registry().Quantity(text.strip())
    except Exception as exc:  # pint raises several unrelated types
        raise DesignError(
            key, text, f"cannot parse as a quantity ({type(exc).__name__})", allowed
        ) from None


def _shown(text: str) -> str:
    return text if len(text) <= 60 else text[:57] + "..."


def _magnitude(q, unit: str | None, key: str, text: str) -> float:
    """``q`` in ``unit`` (its own if None) as a float; too large to be a float is an error."""
    try:
        return float(q.magnitude if unit is None else q.to(unit).magnitude)
    except OverflowError:
        raise DesignError(
            key, _shown(text), "value is too large", "expected a finite number"
        ) from None


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """The process-wide pint registry (created lazily, never mutated after creation)."""
    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    return ureg


def parse_quantity(text: object, dimension: str, key: str) -> float:
    """Parse a quantity string and return its value in SI units.

    Parameters
    ----------
    text : str
        A number with units, e.g. ``"1.0 cm"``, ``"24 V"``, ``"467 mN/mm"``,
        ``"30 deg"``. Plain numbers are accepted only for ``dimension="dimensionless"``.
    dimension : str
        One of :data:`DIMENSIONS`.
    key : str
        Dotted design-file path, used in error messages.

    Returns
    -------
    float
        The value in SI units (radians for angles, Hz for frequencies).

    Raises
    ------
    DesignError
        If the text is not a quantity, has the wrong dimension, or is not finite.
    """
    if dimension not in DIMENSIONS:
        raise ValueError(f"unknown dimension {dimension!r}")
    target = DIMENSIONS[dimension]
    ureg = registry()
    if isinstance(text, bool):
        raise DesignError(key, text, "expected a quantity with units", _allowed(dimension))
    if isinstance(text, int | float):
        if dimension != "dimensionless":
            raise DesignError(key, text, "a bare number has no units", _allowed(dimension))
        value = float(text)
    elif isinstance(text, str):
        q = _pint_quantity(text, key, _allowed(dimension))
        if not isinstance(q, pint.Quantity):
            q = ureg.Quantity(_magnitude(ureg.Quantity(q), None, key, text), "")
        if dimension == "dimensionless" and q.dimensionless:
            value = _magnitude(q, "", key, text)
        else:
            try:
                value = _magnitude(q, target, key, text)
            except pint.DimensionalityError:
                if q.dimensionless and not f"{q.units:~}":  # "80": a number in a string
                    problem = f"a number without units is not a {dimension}"
                else:
                    problem = f"wrong units: {q.units:~} is not a {dimension}"
                raise DesignError(key, text, problem, _allowed(dimension)) from None
    else:
        raise DesignError(key, text, "expected a quantity string", _allowed(dimension))
    if not math.isfinite(value):
        raise DesignError(key, text, "value is not finite", "expected a finite number")
    return value


def _allowed(dimension: str) -> str:
    examples = {
        "length": '"1.0 cm", "35 mm"',
        "mass": '"2.4 g", "120 mg"',
        "voltage": '"24 V"',
        "angle": '"30 deg", "0.5 rad"',
        "frequency": '"110 Hz"',
        "stiffness": '"467 mN/mm"',
        "torque_constant": '"13.4 mN*m/A"',
        "moment_of_inertia": '"0.4 g*cm**2"',
        "torsional_rigidity": '"0.49 mN*m**2"',
        "resistance": '"10 ohm"',
        "density": '"1.2 kg/m**3"',
        "velocity": '"2 m/s"',
        "rotational_damping": '"1e-6 N*m*s/rad"',
        "pressure": '"69 MPa"',
        "piezoelectric_coefficient": '"-950 pm/V"',
    }
    ex = examples.get(dimension)
    base = f"expected a {dimension} with units"
    return f"{base}, e.g. {ex}" if ex else base


def split_quantity(text: object, key: str) -> tuple[float, str]:
    """``"20 Hz"`` -> ``(20.0, "Hz")``, ``"30 deg"`` -> ``(30.0, "deg")``; a bare number
    -> ``(x, "")`` (for sweep ranges).

    Raises DesignError naming ``key`` if the text is not a finite quantity.
    """
    if isinstance(text, bool):
        raise DesignError(key, text, "expected a number or a quantity with units")
    if isinstance(text, int | float):
        value, unit = float(text), ""
    else:
        q = _pint_quantity(str(text), key, 'a number with units, e.g. "20 Hz"')
        if not isinstance(q, pint.Quantity):
            q = registry().Quantity(q)
        value = _magnitude(q, None, key, str(text))
        # an angle is dimensionless to pint but keeps its unit ("30 deg" is not 30)
        unit = "" if q.unitless else f"{q.units:~C}"
    if not math.isfinite(value):
        raise DesignError(key, text, "value is not finite", "expected a finite number")
    return value, unit


def convert(value: float, unit: str, to_unit: str, key: str) -> float:
    """Convert ``value unit`` to ``to_unit`` (DesignError if the dimensions differ)."""
    if unit == to_unit:
        return float(value)
    ureg = registry()
    try:
        return float(ureg.Quantity(value, unit or "").to(to_unit or "").magnitude)
    except pint.DimensionalityError:
        raise DesignError(
            key, f"{value:g} {unit}".strip(), f"units do not match {to_unit or 'a bare number'}"
        ) from None


def to_si(value: float, unit: str) -> tuple[float, str]:
    """``(value, unit)`` in SI base units: ``(20, "Hz") -> (20.0, "1 / s")``."""
    if not unit:
        return float(value), ""
    q = registry().Quantity(value, unit).to_base_units()
    if q.dimensionless:  # angles: pint's radian is dimensionless
        return float(q.magnitude), "rad"
    return float(q.magnitude), f"{q.units:~C}"
