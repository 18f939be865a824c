"""Pseudo-rigid-body flexures (Yan, Wood, Avadhanula, Sitti & Fearing, ICRA 2001, eqs. 1-3)."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.errors import DesignError
from wingbeat.structures import (
    Flexure,
    flexure_yield_radius,
    flexure_yield_radius_from_stress,
    material,
    minimum_flexure_length,
)

T_PAPER = 12.5e-6  # flexure thickness of the paper's worked example [m]
THETA_PAPER = math.radians(40.0)  # angle between the links [rad]


def _vm(nu):
    return math.sqrt(1.0 - nu + nu * nu)


# --- the paper's worked numbers ------------------------------------------------------


def test_minimum_length_paper_values():
    # Yan et al. (2001): AISI 302 steel (eps_Y = 0.14 %) -> l_min = 10.3 mm; polyester
    # (eps_Y = 4 %) -> 0.38 mm, for t = 12.5 um and theta = 40 deg. The paper does not
    # state nu. With nu = 0.3 eq. 3 gives 10.65 mm (+3.4 %) and 0.373 mm (-1.9 %). No nu
    # in [0, 0.5) reproduces 10.3 mm: the smallest possible value is 10.41 mm, at
    # nu ~ 0.18 (checked below). So the paper's 10.3 mm is rounded or used slightly
    # different inputs, and the test cannot be tighter than ~1 %. rel = 4 % covers the
    # nu = 0.3 results, and nu = 0.3 is the usual value for steel and close to PET's.
    steel = minimum_flexure_length(T_PAPER, THETA_PAPER, 0.3, 0.0014)
    polyester = minimum_flexure_length(T_PAPER, THETA_PAPER, 0.3, 0.04)
    assert steel == pytest.approx(10.3e-3, rel=0.04)
    assert polyester == pytest.approx(0.38e-3, rel=0.04)
    assert steel == pytest.approx(10.654e-3, rel=1e-3)
    assert polyester == pytest.approx(0.3729e-3, rel=1e-3)
    # The claim above: over every allowed nu, eq. 3 stays above 10.3 mm by more than 1 %.
    nus = np.linspace(0.0, 0.499, 500)
    best = min(minimum_flexure_length(T_PAPER, THETA_PAPER, float(n), 0.0014) for n in nus)
    assert 10.40e-3 < best < 10.42e-3


def test_minimum_length_closed_form_and_scaling():
    nu, eps = 0.3, 0.0014
    expected = T_PAPER * (math.pi - THETA_PAPER) * _vm(nu) / (2.0 * (1.0 - nu * nu) * eps)
    assert minimum_flexure_length(T_PAPER, THETA_PAPER, nu, eps) == pytest.approx(
        expected, rel=1e-14
    )
    # Linear in t and in the flexure angle, inversely proportional to eps_Y, so the
    # steel/polyester ratio is exactly the yield-strain ratio 0.04 / 0.0014.
    s = minimum_flexure_length(T_PAPER, THETA_PAPER, nu, 0.0014)
    p = minimum_flexure_length(T_PAPER, THETA_PAPER, nu, 0.04)
    assert s / p == pytest.approx(0.04 / 0.0014, rel=1e-14)
    assert minimum_flexure_length(2 * T_PAPER, THETA_PAPER, nu, eps) == pytest.approx(
        2 * s, rel=1e-14
    )
    # Straight joint (theta = pi): the flexure is not bent, any length will do.
    assert minimum_flexure_length(T_PAPER, math.pi, nu, eps) == 0.0
    # nu = 0: no plate or biaxial correction, l_min = t alpha / (2 eps).
    assert minimum_flexure_length(T_PAPER, THETA_PAPER, 0.0, eps) == pytest.approx(
        T_PAPER * (math.pi - THETA_PAPER) / (2 * eps), rel=1e-14
    )


def test_minimum_length_is_where_the_flexure_yields():
    nu, eps, e = 0.3, 0.0014, 193e9
    lmin = minimum_flexure_length(T_PAPER, THETA_PAPER, nu, eps)
    f = Flexure(lmin, 1e-3, T_PAPER, e, nu, eps)
    assert f.max_angle == pytest.approx(math.pi - THETA_PAPER, rel=1e-14)
    assert f.yield_radius * (math.pi - THETA_PAPER) == pytest.approx(lmin, rel=1e-14)


# --- eqs. 1-2 consistency and stiffness -----------------------------------------------


@pytest.mark.parametrize("nu", [0.0, 0.2, 0.3, 0.34, 0.45])
def test_stress_at_yield_radius_is_von_mises_adjusted_yield_stress(nu):
    e, eps = 2.5e9, 69e6 / 2.5e9
    f = Flexure(0.2e-3, 1e-3, 25e-6, e, nu, eps)
    s_y = e * eps
    sigma = f.max_stress(f.max_angle)
    # Eq. 1 at rho = rho_Y (eq. 2): the length-wise stress is S_Y / sqrt(1 - nu + nu^2),
    # i.e. the von Mises stress of the (sigma, nu sigma) plate state equals S_Y.
    assert sigma == pytest.approx(s_y / _vm(nu), rel=1e-13)
    assert sigma * _vm(nu) == pytest.approx(s_y, rel=1e-13)
    # Stress form of eq. 2 agrees with the strain form for S_Y = E eps_Y.
    assert flexure_yield_radius_from_stress(25e-6, e, s_y, nu) == pytest.approx(
        f.yield_radius, rel=1e-14
    )
    assert flexure_yield_radius(25e-6, nu, eps) == pytest.approx(f.yield_radius, rel=1e-15)


def test_max_stress_closed_form_and_arrays():
    f = Flexure(0.1e-3, 2e-3, 10e-6, 4e9, 0.35)
    alpha = 0.5
    rho = f.length / alpha
    expected = f.youngs_modulus * f.thickness / (2 * (1 - 0.35**2) * rho)
    assert f.max_stress(alpha) == pytest.approx(expected, rel=1e-14)
    assert f.max_stress(-alpha) == pytest.approx(expected, rel=1e-14)
    a = np.array([0.0, 0.25, -0.5])
    np.testing.assert_allclose(f.max_stress(a), [0.0, expected / 2, expected], rtol=1e-14)
    np.testing.assert_allclose(
        np.asarray(f.max_stress(jnp.asarray(a))), f.max_stress(a), rtol=1e-14
    )
    np.testing.assert_allclose(f.torque(a), -f.stiffness * a, rtol=1e-15)
    np.testing.assert_allclose(f.potential(a), 0.5 * f.stiffness * a**2, rtol=1e-15)


def test_stiffness_closed_form_and_scaling():
    l, w, t, e, nu = 0.2e-3, 1.5e-3, 12.5e-6, 3.8e9, 0.3
    f = Flexure(l, w, t, e, nu)
    assert f.second_moment == pytest.approx(w * t**3 / 12, rel=1e-15)
    assert f.stiffness == pytest.approx(e * w * t**3 / (12 * l), rel=1e-14)
    # kappa ~ t^3, ~ 1/l, ~ w
    assert Flexure(l, w, 2 * t, e, nu).stiffness == pytest.approx(8 * f.stiffness, rel=1e-14)
    assert Flexure(3 * l, w, t, e, nu).stiffness == pytest.approx(f.stiffness / 3, rel=1e-14)
    assert Flexure(l, 2 * w, t, e, nu).stiffness == pytest.approx(2 * f.stiffness, rel=1e-14)
    # Plate modulus option: E / (1 - nu^2); the paper's kappa = EI/l is the default.
    fp = Flexure(l, w, t, e, nu, plate=True)
    assert fp.stiffness == pytest.approx(f.stiffness / (1 - nu**2), rel=1e-14)
    assert fp.max_stress(0.3) == f.max_stress(0.3)  # eq. 1 is always the plate form


def test_fig8b_polyester_stiffness_order_of_magnitude():
    # Fig. 8b of Yan et al. (2001): 1 mm wide, 6.25 um thick polyester flexures of
    # length 0.0625-0.25 mm have kappa from about 1e-7 to 1.4e-6 N m/rad. The paper
    # does not give E for its polyester and the values are read off a log plot, so only
    # the order of magnitude is checked, for PET's usual E = 3-5 GPa: every value lies
    # in [1e-7, 2e-6] N m/rad, and with E = 4.3 GPa the stiffest one is within 10 % of
    # 1.4e-6. kappa ~ 1/l gives exactly a factor 4 across the plotted range.
    lengths = (0.0625e-3, 0.125e-3, 0.25e-3)
    for e in (3e9, 4e9, 5e9):
        ks = [Flexure(l, 1e-3, 6.25e-6, e, 0.3).stiffness for l in lengths]
        for k in ks:
            assert 1e-7 <= k <= 2e-6
        assert ks[0] / ks[-1] == pytest.approx(4.0, rel=1e-14)
    assert Flexure(0.0625e-3, 1e-3, 6.25e-6, 4.3e9, 0.3).stiffness == pytest.approx(1.4e-6, rel=0.1)


# --- material constructor ---------------------------------------------------------------


def test_from_material_kapton():
    m = material("polyimide_kapton")
    assert (m.youngs_modulus, m.strength, m.strength_kind, m.density) == (
        2.5e9,
        69e6,
        "yield",
        1420.0,
    )
    assert "Kapton HN" in m.source
    f = Flexure.from_material("polyimide_kapton", 0.1e-3, 1e-3, 25e-6, poissons_ratio=0.34)
    assert f.youngs_modulus == 2.5e9
    assert f.yield_strain == pytest.approx(69e6 / 2.5e9, rel=1e-15)
    assert f.yield_radius == pytest.approx(
        flexure_yield_radius_from_stress(25e-6, 2.5e9, 69e6, 0.34), rel=1e-14
    )
    g = Flexure.from_material(m, 0.1e-3, 1e-3, 25e-6, 0.34, yield_strain=0.01)
    assert g.yield_strain == 0.01


def test_from_material_ultimate_strength_needs_explicit_yield_strain():
    f = Flexure.from_material("pet_mylar", 0.1e-3, 1e-3, 6.25e-6, 0.3)
    assert f.yield_strain is None
    assert f.stiffness > 0
    with pytest.raises(DesignError) as ei:
        _ = f.yield_radius
    assert ei.value.key == "yield_strain"
    with pytest.raises(DesignError) as ei:
        _ = f.max_angle
    assert ei.value.key == "yield_strain"
    with pytest.raises(DesignError) as ei:
        Flexure.from_material("balsa", 0.1e-3, 1e-3, 6.25e-6, 0.3)
    assert ei.value.key == "material"


# --- bad input -----------------------------------------------------------------------------

_GOOD = dict(length=0.1e-3, width=1e-3, thickness=12.5e-6, youngs_modulus=193e9, poissons_ratio=0.3)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("length", 0.0),
        ("length", -1e-3),
        ("width", math.inf),
        ("thickness", math.nan),
        ("thickness", "12.5 um"),
        ("youngs_modulus", 0.0),
        ("youngs_modulus", True),
        ("poissons_ratio", 0.5),
        ("poissons_ratio", -0.1),
        ("yield_strain", 0.0),
        ("yield_strain", 1.0),
        ("yield_strain", math.nan),
        ("plate", "yes"),
    ],
)
def test_flexure_bad_input_names_key(field, value):
    kw = dict(_GOOD, **{field: value})
    with pytest.raises(DesignError) as ei:
        Flexure(**kw)
    assert ei.value.key == field
    assert str(ei.value).startswith(f"{field}: ")


@pytest.mark.parametrize(
    ("key", "args"),
    [
        ("thickness", (0.0, THETA_PAPER, 0.3, 0.0014)),
        ("joint_angle", (T_PAPER, 0.0, 0.3, 0.0014)),
        ("joint_angle", (T_PAPER, 3.2, 0.3, 0.0014)),
        ("joint_angle", (T_PAPER, -0.5, 0.3, 0.0014)),
        ("poissons_ratio", (T_PAPER, THETA_PAPER, 0.6, 0.0014)),
        ("yield_strain", (T_PAPER, THETA_PAPER, 0.3, 1.4)),
        ("yield_strain", (T_PAPER, THETA_PAPER, 0.3, -0.01)),
    ],
)
def test_minimum_length_bad_input_names_key(key, args):
    with pytest.raises(DesignError) as ei:
        minimum_flexure_length(*args)
    assert ei.value.key == key


def test_yield_radius_from_stress_bad_input():
    with pytest.raises(DesignError) as ei:
        flexure_yield_radius_from_stress(10e-6, 2.5e9, 3e9, 0.3)
    assert ei.value.key == "yield_strength"
    with pytest.raises(DesignError) as ei:
        flexure_yield_radius_from_stress(10e-6, -2.5e9, 69e6, 0.3)
    assert ei.value.key == "youngs_modulus"
    f = Flexure(**_GOOD)
    with pytest.raises(DesignError) as ei:
        f.max_stress(math.inf)
    assert ei.value.key == "angle"
