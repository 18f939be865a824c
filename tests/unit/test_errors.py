"""Component code raises :class:`ParameterError` with its argument names; the design layer
builds components ``under`` their table's key, so a user sees the key path of the file."""

from __future__ import annotations

import math

import pytest

from wingbeat.actuators.dc_motor import DCMotor
from wingbeat.errors import DesignError, ParameterError, under
from wingbeat.geometry import Rectangular
from wingbeat.mechanisms.hybrid_transmission import HybridTransmission
from wingbeat.structures import Flexure, material


@pytest.mark.parametrize(
    ("build", "argument"),
    [
        (lambda: DCMotor(-0.0191, 8.0, 1e-7, 0.0), "torque_constant"),
        (lambda: HybridTransmission(400e-6, math.nan, 300e-6, 450e-6), "L2"),
        (lambda: Rectangular(span=0.015, chord=-0.004), "chord"),
        (
            lambda: Flexure.from_material(
                material("polyimide_kapton"),
                length=2e-4,
                width=2e-3,
                thickness=0.0,
                poissons_ratio=0.34,
            ),
            "thickness",
        ),  # fmt: skip
    ],
)
def test_components_name_their_argument_and_the_design_layer_adds_the_table(build, argument):
    with pytest.raises(ParameterError) as plain:
        build()
    assert plain.value.key == argument  # the Python API's name, no invented path
    with pytest.raises(DesignError) as keyed:
        with under("table.sub"):
            build()
    err = keyed.value
    assert not isinstance(err, ParameterError)  # already placed: an outer under() keeps it
    assert err.key == f"table.sub.{argument}"
    assert (err.problem, err.allowed) == (plain.value.problem, plain.value.allowed)
    assert str(err).startswith(f"table.sub.{argument}: ")


def test_under_passes_other_errors_and_keeps_inner_keys():
    with pytest.raises(ZeroDivisionError), under("x"):
        _ = 1 / 0
    with pytest.raises(DesignError) as info, under("outer"), under("inner"):
        DCMotor(0.0191, 0.0, 1e-7, 0.0)
    assert info.value.key == "inner.resistance"


@pytest.mark.parametrize(
    "text, problem",
    [
        ("80", "a number without units is not a length"),
        ("80 mN", "wrong units: mN is not a length"),
    ],
)
def test_a_quantity_without_its_unit_says_so(text, problem):
    """A number in a string has no unit to name: the message says what is missing
    (it used to read "wrong units:  is not a length")."""
    from wingbeat.units import parse_quantity

    with pytest.raises(DesignError) as err:
        parse_quantity(text, "length", key="wings.span")
    assert err.value.key == "wings.span" and err.value.problem == problem
    assert "e.g." in err.value.allowed
