"""General four-bar solver against closed forms: loop closure, Freudenstein's equation,
the parallelogram, velocity analysis, Grashof classification and assembly errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wingbeat.errors import AssemblyError, DesignError
from wingbeat.mechanisms.fourbar import FourBar

# a Grashof crank-rocker (shortest link is the input): assembles for every θ
CRANK_ROCKER = dict(ground=4.0e-3, input=1.0e-3, coupler=3.5e-3, output=3.0e-3)
angles = st.floats(-np.pi, np.pi, allow_nan=False, allow_subnormal=False)


@pytest.mark.parametrize("branch", [1, -1])
@settings(max_examples=40, deadline=None)
@given(theta=angles)
def test_loop_closure_and_freudenstein(branch, theta):
    fb = FourBar(**CRANK_ROCKER, branch=branch)
    a, b, c, d = fb.input, fb.coupler, fb.output, fb.ground
    beta = float(fb.output_angle(theta))
    A = np.array([a * np.cos(theta), a * np.sin(theta)])
    B = np.array([d + c * np.cos(beta), c * np.sin(beta)])
    assert np.linalg.norm(B - A) == pytest.approx(b, rel=1e-12)
    # Freudenstein: K1 cos β − K2 cos θ + K3 = cos(θ − β)
    k1, k2, k3 = d / a, d / c, (a**2 - b**2 + c**2 + d**2) / (2 * a * c)
    assert k1 * np.cos(beta) - k2 * np.cos(theta) + k3 == pytest.approx(
        np.cos(theta - beta), abs=1e-12
    )


def test_parallelogram_output_follows_input():
    fb = FourBar(ground=2e-3, input=1e-3, coupler=2e-3, output=1e-3, branch=1)
    for theta in np.linspace(0.2, np.pi - 0.2, 9):
        assert float(fb.output_angle(theta)) == pytest.approx(theta, abs=1e-12)
        assert float(fb.transmission_ratio(theta)) == pytest.approx(1.0, abs=1e-10)


@settings(max_examples=30, deadline=None)
@given(theta=angles)
def test_transmission_ratio_equals_velocity_analysis(theta):
    fb = FourBar(**CRANK_ROCKER)
    beta, gamma = float(fb.output_angle(theta)), float(fb.coupler_angle(theta))
    # ω4/ω2 = a sin(θ3 − θ2) / (c sin(θ3 − θ4)) (coupler angle θ3)
    expected = fb.input * np.sin(gamma - theta) / (fb.output * np.sin(gamma - beta))
    assert float(fb.transmission_ratio(theta)) == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_ratio_rate_is_derivative_of_ratio():
    fb = FourBar(**CRANK_ROCKER)
    h, theta = 1e-6, 0.7
    central = (
        float(fb.transmission_ratio(theta + h)) - float(fb.transmission_ratio(theta - h))
    ) / (2 * h)  # independent check of the autodiff second derivative
    assert float(fb.transmission_ratio_rate(theta)) == pytest.approx(central, rel=1e-6)


def test_grashof_and_full_rotation():
    fb = FourBar(**CRANK_ROCKER)
    assert fb.grashof
    fb.check_assembly((-np.pi, np.pi))  # a crank-rocker turns fully
    non = FourBar(ground=4e-3, input=3e-3, coupler=1.5e-3, output=2e-3)
    assert not non.grashof
    with pytest.raises(AssemblyError, match="cannot assemble"):
        non.check_assembly((-np.pi, np.pi))


def test_toggle_margin_and_nan_outside():
    fb = FourBar(ground=4e-3, input=3e-3, coupler=1.5e-3, output=2e-3)
    margins = np.array([float(fb.assembly_margin(t)) for t in np.linspace(-np.pi, np.pi, 361)])
    assert margins.min() < 0 < margins.max()
    worst = np.linspace(-np.pi, np.pi, 361)[np.argmin(margins)]
    assert np.isnan(float(fb.output_angle(worst)))


@settings(max_examples=30, deadline=None)
@given(theta=angles)
def test_transmission_angle_law_of_cosines(theta):
    """cos μ = (b² + c² − |A − O4|²)/(2bc): μ is the coupler–output angle at B."""
    fb = FourBar(**CRANK_ROCKER)
    a, b, c, d = fb.input, fb.coupler, fb.output, fb.ground
    diag2 = (d - a * np.cos(theta)) ** 2 + (a * np.sin(theta)) ** 2
    mu_expected = np.arccos((b**2 + c**2 - diag2) / (2 * b * c))
    # the angle between A→B and O4→B equals the angle between B→A and B→O4, i.e. μ
    assert float(fb.transmission_angle(theta)) == pytest.approx(mu_expected, abs=1e-9)


@pytest.mark.parametrize("bad", [{"input": -1e-3}, {"coupler": float("nan")}, {"branch": 0}])
def test_bad_lengths_raise(bad):
    kw = {**CRANK_ROCKER, "branch": 1, **bad}
    with pytest.raises(DesignError):
        FourBar(**kw)
