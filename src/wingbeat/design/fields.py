"""Pydantic field types for design files: quantities with units, resolved to SI floats.

``Quantity("length", gt=0)`` is an annotated ``float`` that accepts a string
such as ``"1.0 cm"`` in a design file, checks its dimension with pint, checks
finiteness and range, and stores the SI value. Errors say what was wrong and
what is allowed; :func:`wingbeat.design.load.validate` adds the key path.
"""

from __future__ import annotations

import math
import re
from typing import Annotated

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict

from wingbeat.errors import DesignError
from wingbeat.units import DIMENSIONS, parse_quantity


class Strict(BaseModel):
    """Base of every design-file table: unknown keys are errors; instances are frozen.

    Types are strict (pydantic's strict mode): a boolean is not a number, a string is not
    a number and a number is not a boolean, so ``count = true`` or ``points = "2"`` is an
    error rather than 1 or 2; no float field accepts NaN or infinity.
    """

    model_config = ConfigDict(
        extra="forbid", frozen=True, validate_default=True, strict=True, allow_inf_nan=False
    )


MAGNITUDE_RANGE = (1e-30, 1e30)
"""Smallest and largest nonzero magnitude of a design value in SI units: far beyond any
flapping-wing device (a 1 mg*mm**2 inertia is 1e-12 kg*m**2), and far enough inside the
floating-point range that products and powers of a few values neither overflow nor fall
to zero."""


def _in_range(si: float, unit: str) -> float:
    low, high = MAGNITUDE_RANGE
    if si != 0 and not low <= abs(si) <= high:
        unit = f" {unit}" if unit else ""
        raise ValueError(
            f"{si:.3g}{unit} is outside the magnitudes wingbeat computes with "
            f"({low:g} to {high:g} in SI units, or 0)"
        )
    return si


def Quantity(dimension: str, gt: float | None = None, ge: float | None = None):
    """An annotated float parsed from a units string and checked against a range.

    Parameters
    ----------
    dimension : str
        A key of :data:`wingbeat.units.DIMENSIONS`.
    gt, ge : float, optional
        Exclusive / inclusive lower bound on the SI value.
    """
    if dimension not in DIMENSIONS:
        raise ValueError(dimension)

    def parse(value):
        try:
            si = parse_quantity(value, dimension, key="")
        except DesignError as err:
            raise ValueError(f"{err.problem}; {err.allowed}") from None
        _in_range(si, DIMENSIONS[dimension])
        if gt is not None and not si > gt:
            raise ValueError(f"must be greater than {gt:g} {DIMENSIONS[dimension]}".rstrip())
        if ge is not None and not si >= ge:
            raise ValueError(f"must be at least {ge:g} {DIMENSIONS[dimension]}".rstrip())
        return si

    return Annotated[float, BeforeValidator(parse)]


def _finite_number(value):
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError("expected a number")
    try:
        value = float(value)
    except OverflowError:  # an integer beyond the largest float
        raise ValueError("is too large (beyond the largest floating-point number)") from None
    if not math.isfinite(value):
        raise ValueError("must be finite")
    return _in_range(value, "")


def _positive_number(value):
    v = _finite_number(value)
    if v <= 0:
        raise ValueError("must be greater than 0")
    return v


PositiveFloat = Annotated[float, BeforeValidator(_positive_number)]
"""A plain (dimensionless) positive finite number."""


def _nonnegative_number(value):
    v = _finite_number(value)
    if v < 0:
        raise ValueError("must be at least 0")
    return v


NonNegativeFloat = Annotated[float, BeforeValidator(_nonnegative_number)]
"""A plain (dimensionless) finite number ≥ 0."""

FiniteFloat = Annotated[float, BeforeValidator(_finite_number)]
"""A plain (dimensionless) finite number (a number, not a string or a boolean)."""


def _inflow_states(value):
    if value is None:
        return value
    from wingbeat.aero.peters import check_inflow_states  # only when the key is given

    try:
        return check_inflow_states(value)
    except DesignError as err:
        raise ValueError(f"{err.problem} ({err.allowed})") from None


InflowStates = Annotated[int | None, AfterValidator(_inflow_states)]
"""Peters' number of inflow states per strip, or None for the default: 1 … 15 (from 16 the
model is unstable; :func:`wingbeat.aero.peters.check_inflow_states`)."""


_SLUG = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")


def _slug(value):
    if not isinstance(value, str):
        raise ValueError("expected a name (a string)")
    if not _SLUG.fullmatch(value) or ".." in value:
        raise ValueError(
            "a name is 1-64 letters, digits, '-', '_' or '.', starting with a letter or digit "
            "and without '..' (it names the output folder), e.g. \"my-wing_2\""
        )
    return value


Slug = Annotated[str, BeforeValidator(_slug)]
"""A file-system-safe name (``meta.name``, used for the output folder): 1-64 characters
of ``A-Z a-z 0-9 - _ .``, first a letter or digit, no ``..``."""
