"""Passive-rotation quasi-steady aerodynamics: lumped vs strip, closed forms, power, symmetry.

References derived here (ρ and the coefficient formulas written out independently):

- rectangle of span s, chord c, root offset r0 (tip R = r0 + s), leading edge at
  y = le, trailing edge te = le + c, hinge at y = 0 inside or ahead of the chord:
  ``cr2 = c (R³ − r0³)/3``, ``cr3 = c (R⁴ − r0⁴)/4``, ``c2r2 = c² (R³ − r0³)/3``,
  ``c_le_r2 = c le (R³ − r0³)/3`` and, for le ≤ 0 ≤ te (∫ y|y| dy = (te³ − |le|³)/3,
  ∫ y²|y| dy = (te⁴ + le⁴)/4), ``rd_force = s (te³ − |le|³)/3``,
  ``rd_hinge = s (te⁴ + le⁴)/4``, ``rd_span = (R² − r0²)/2 · (te³ − |le|³)/3``;
- translation only (ω_x = 0): strip force · strip velocity integrated over the span is
  ``P = ½ρ Ω³ cr3 (C_T cos α − C_N sin α) = −½ρ Ω³ cr3 C_D(α)`` since
  ``C_N = C_L cos α + C_D sin α`` and ``C_T = C_L sin α − C_D cos α``: dissipative
  whenever C_D ≥ 0;
- at ψ = 0 (α = 90°) the normal force is ``½ρ C_N(90°) φ̇² cr2`` opposite to the
  motion, its chordwise centre of pressure at d̂_cp(90°) c = (0.41 + 0.05) c behind the
  leading edge and its spanwise one at cr3/cr2 (3R/4 for a rectangle from the axis);
- pure hinge rotation: pressure −½ρ C_rd (ω_x y)|ω_x y| on the chord point y.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
from wingbeat.aero.coefficients import (
    Dickinson1999,
    NormalForceSine,
    wang2004,
    whitney_wood2010,
)
from wingbeat.aero.passive import LumpedPassiveAero, PassiveAeroIntegrals, StripPassiveAero
from wingbeat.aero.quasi_steady import RHO_AIR
from wingbeat.geometry.planform import BetaChord, Polygon, Rectangular

SPAN, CHORD = 16e-3, 4.5e-3

PLANFORMS = {
    "rect_le_hinge": Rectangular(span=SPAN, chord=CHORD),
    # hinge 1.2 mm behind the leading edge, root 1 mm off the stroke axis
    "rect_inner_hinge": Rectangular(
        span=SPAN, chord=CHORD, root_offset=1e-3, leading_edge_offset=-1.2e-3
    ),
    # leading edge crosses the hinge line along the span
    "polygon": Polygon(
        [(1e-3, -0.8e-3), (15e-3, -0.3e-3), (17e-3, 1.5e-3), (12e-3, 4.2e-3), (1e-3, 3.0e-3)]
    ),
    "beta": BetaChord(span=SPAN, mean_chord=3.5e-3, r1_hat=0.5),
}


@pytest.fixture(scope="module")
def models():
    """(lumped loads, strip loads) per planform, each jitted once."""
    out = {}
    for name, p in PLANFORMS.items():
        lumped = LumpedPassiveAero(PassiveAeroIntegrals.from_planform(p))
        strip = StripPassiveAero(p)
        out[name] = (
            eqx.filter_jit(lumped.loads_from_omega),
            eqx.filter_jit(strip.loads_from_omega),
            lumped,
        )
    return out


rate = st.one_of(st.just(0.0), st.floats(-2000.0, 2000.0, allow_subnormal=False))


def assert_loads_close(a, b, rtol):
    for va, vb in zip(a, b, strict=True):
        va, vb = np.asarray(va), np.asarray(vb)
        scale = np.max(np.abs(vb)) + 1e-300
        np.testing.assert_allclose(va, vb, rtol=rtol, atol=1e-12 * scale)


# ---- lumped vs strip -------------------------------------------------------------------
@pytest.mark.parametrize("name", list(PLANFORMS))
def test_lumped_equals_strip(models, name):
    lumped, strip, _ = models[name]

    @settings(max_examples=30, deadline=None, derandomize=True)
    @given(wx=rate, wy=rate, wz=rate)
    def check(wx, wy, wz):
        w = jnp.array([wx, wy, wz])
        assert_loads_close(lumped(w), strip(w), rtol=1e-9)

    check()


def test_strip_converges_to_lumped_with_different_nodes():
    # polynomial planform: both quadratures are exact, so different node counts agree
    p = PLANFORMS["rect_inner_hinge"]
    lumped = LumpedPassiveAero(PassiveAeroIntegrals.from_planform(p, n=8))
    strip = StripPassiveAero(p, n_span=5, n_chord=4)
    for w in ([120.0, -800.0, 300.0], [-50.0, 10.0, -900.0], [700.0, 0.0, 0.0]):
        assert_loads_close(
            lumped.loads_from_omega(jnp.array(w)), strip.loads_from_omega(jnp.array(w)), rtol=1e-12
        )


# ---- planform integrals ----------------------------------------------------------------
def test_rectangle_integrals_hinge_at_leading_edge():
    R, c = SPAN, CHORD
    g = PassiveAeroIntegrals.from_planform(PLANFORMS["rect_le_hinge"])
    assert g.cr2 == pytest.approx(c * R**3 / 3, rel=1e-13)
    assert g.cr3 == pytest.approx(c * R**4 / 4, rel=1e-13)
    assert g.c2r2 == pytest.approx(c**2 * R**3 / 3, rel=1e-13)
    assert g.c_le_r2 == pytest.approx(0.0, abs=1e-25)
    assert g.rd_force == pytest.approx(R * c**3 / 3, rel=1e-13)
    assert g.rd_hinge == pytest.approx(c**4 * R / 4, rel=1e-13)
    assert g.rd_span == pytest.approx(R**2 / 2 * c**3 / 3, rel=1e-13)


def test_rectangle_integrals_hinge_inside_chord():
    p = PLANFORMS["rect_inner_hinge"]
    r0, s, c = p.root_offset, SPAN, CHORD
    R = r0 + s
    le, te = -1.2e-3, -1.2e-3 + CHORD
    g = PassiveAeroIntegrals.from_planform(p)
    assert g.cr2 == pytest.approx(c * (R**3 - r0**3) / 3, rel=1e-13)
    assert g.cr3 == pytest.approx(c * (R**4 - r0**4) / 4, rel=1e-13)
    assert g.c2r2 == pytest.approx(c**2 * (R**3 - r0**3) / 3, rel=1e-13)
    assert g.c_le_r2 == pytest.approx(c * le * (R**3 - r0**3) / 3, rel=1e-13)
    # ∫_le^te y|y| dy = (te³ − |le|³)/3 and ∫ y²|y| dy = (te⁴ + le⁴)/4 for le < 0 < te
    assert g.rd_force == pytest.approx(s * (te**3 - abs(le) ** 3) / 3, rel=1e-12)
    assert g.rd_hinge == pytest.approx(s * (te**4 + le**4) / 4, rel=1e-13)
    assert g.rd_span == pytest.approx((R**2 - r0**2) / 2 * (te**3 - abs(le) ** 3) / 3, rel=1e-12)


@pytest.mark.parametrize("name", ["polygon", "beta"])
def test_integrals_match_chord_moments(name):
    # the chord-only integrals against the planform's own (exact / Gauss–Jacobi) moments
    p = PLANFORMS[name]
    g = PassiveAeroIntegrals.from_planform(p)
    rtol = 1e-12 if name == "polygon" else 1e-6  # beta: algebraic convergence of span_nodes
    assert g.cr2 == pytest.approx(p.chord_moment(1, 2), rel=rtol)
    assert g.cr3 == pytest.approx(p.chord_moment(1, 3), rel=rtol)
    assert g.c2r2 == pytest.approx(p.chord_moment(2, 2), rel=rtol)
    if name == "beta":  # leading edge on the hinge: rd_hinge = ∫c⁴/4 dr, rd_force = ∫c³/3 dr
        assert g.rd_hinge == pytest.approx(p.chord_moment(4, 0) / 4, rel=rtol)
        assert g.rd_force == pytest.approx(p.chord_moment(3, 0) / 3, rel=rtol)
        assert g.rd_span == pytest.approx(p.chord_moment(3, 1) / 3, rel=rtol)


# ---- power -----------------------------------------------------------------------------
COEFFS = {
    "whitney_wood2010": (whitney_wood2010(), lambda a: 1.9 - 1.5 * np.cos(2 * a)),
    "wang2004": (wang2004(), lambda a: 1.4 - 1.0 * np.cos(2 * a)),
    "dickinson1999": (
        Dickinson1999(),
        lambda a: 1.92 - 1.55 * np.cos(np.deg2rad(2.04 * np.rad2deg(a) - 9.82)),
    ),
    "normal_sine": (NormalForceSine(3.4), lambda a: 3.4 * np.sin(a) ** 2),
}


@pytest.mark.parametrize("coeff", list(COEFFS))
def test_translational_aero_power_is_dissipative(coeff):
    model, drag = COEFFS[coeff]
    g = PassiveAeroIntegrals.from_planform(PLANFORMS["rect_inner_hinge"])
    aero = LumpedPassiveAero(g, coefficients=model)
    loads = jax.jit(aero.loads_from_omega)
    rng = np.random.default_rng(4)
    for phi_dot, psi in zip(rng.uniform(-1500, 1500, 24), rng.uniform(-1.5, 1.5, 24), strict=True):
        w = np.array([0.0, -phi_dot * np.cos(psi), phi_dot * np.sin(psi)])
        _, m = loads(jnp.asarray(w))
        power = float(np.asarray(m) @ w)
        alpha = np.pi / 2 - abs(psi)
        ref = -0.5 * RHO_AIR * abs(phi_dot) ** 3 * g.cr3 * drag(alpha)
        assert drag(alpha) > 0.0
        assert power <= 0.0
        assert power == pytest.approx(ref, rel=1e-11)


# ---- symmetry --------------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(wx=rate, wy=rate, wz=rate)
def test_loads_are_odd_in_omega(models, wx, wy, wz):
    lumped, strip, _ = models["rect_inner_hinge"]
    w = jnp.array([wx, wy, wz])
    for loads in (lumped, strip):
        f, m = (np.asarray(v) for v in loads(w))
        fn, mn = (np.asarray(v) for v in loads(-w))
        np.testing.assert_allclose(fn, -f, rtol=1e-14, atol=1e-300)
        np.testing.assert_allclose(mn, -m, rtol=1e-14, atol=1e-300)


# ---- closed-form special cases ---------------------------------------------------------
@pytest.mark.parametrize("name", ["rect_le_hinge", "rect_inner_hinge"])
def test_pure_rotation_damping(models, name):
    lumped, strip, aero = models[name]
    p = PLANFORMS[name]
    s, c, le = SPAN, CHORD, p.leading_edge_offset
    te = le + c
    R, r0 = p.tip_radius, p.root_offset
    c_rd = 5.0  # documented default
    for wx in (-900.0, -3.0, 40.0, 1200.0):
        k = -0.5 * RHO_AIR * c_rd * wx * abs(wx)
        # ∫ y²|y| dy and ∫ y|y| dy over a chord with le ≤ 0 ≤ te
        assert le <= 0.0 <= te
        y3 = (te**4 + le**4) / 4
        y2 = (te**3 - abs(le) ** 3) / 3
        m_hinge, f_n, m_span = k * s * y3, k * s * y2, -k * (R**2 - r0**2) / 2 * y2
        for loads in (lumped, strip):
            f, m = (np.asarray(v) for v in loads(jnp.array([wx, 0.0, 0.0])))
            assert m[0] == pytest.approx(m_hinge, rel=1e-12)
            assert m[0] * wx < 0.0  # damping opposes the rotation
            assert f[2] == pytest.approx(f_n, rel=1e-12)
            assert m[1] == pytest.approx(m_span, rel=1e-12)
            assert f[1] == 0.0 and m[2] == 0.0
    if name == "rect_le_hinge":
        assert aero.integrals.rd_hinge == pytest.approx(c**4 * R / 4, rel=1e-13)


def test_normal_force_at_90_degrees(models):
    lumped, strip, _ = models["rect_le_hinge"]
    R, c = SPAN, CHORD
    cn90 = 1.8 * np.sin(np.pi) * np.cos(np.pi / 2) + (1.9 + 1.5)  # C_L cos α + C_D sin α
    for phi_dot in (-700.0, 250.0, 1500.0):
        w = np.array([0.0, -phi_dot, 0.0])  # ψ = 0
        v_tip = np.cross(w, [R, 0.0, 0.0])  # the wing moves along z_W with φ̇
        fz = 0.5 * RHO_AIR * cn90 * phi_dot**2 * c * R**3 / 3
        for loads in (lumped, strip):
            f, m = (np.asarray(v) for v in loads(jnp.asarray(w)))
            assert abs(f[2]) == pytest.approx(fz, rel=1e-12)
            assert f[2] * v_tip[2] < 0.0  # opposite to the motion
            assert f[1] == pytest.approx(0.0, abs=1e-12 * fz)
            # centres of pressure: 46 % chord behind the LE (hinge), 3R/4 along the span
            assert m[0] / f[2] == pytest.approx((0.82 / 2 + 0.05) * c, rel=1e-12)
            assert -m[1] / f[2] == pytest.approx(3 * R / 4, rel=1e-12)
