"""Hybrid power-control transmission (Finio, Eum, Oland & Wood) against closed forms.

Independent references, all written here:

- the paper's eq. (1) as printed (``atan``), transcribed with numpy, to show where the
  quadrant-correct ``atan2`` of :func:`finio_eq1` matters;
- the geometry of Fig. 2c: ``P = (L3 ± δ2, L1 + L2 − L4 − δ1)``, ``|Q − O| = a``,
  ``|Q − P| = L1`` and the neutral position ``Q = (L3, L2 − L4)`` (coupler vertical);
- the transmission ratio at neutral by implicit differentiation of ``|Q − P|² = L1²``:
  with ``dP/dδ1 = (0, −1)`` and ``dQ/dφ = (Q_y, −Q_x)`` (clockwise rotation),
  ``φ' = (P_y − Q_y) / (P_y Q_x − P_x Q_y)``, which at neutral is
  ``L1 / (L3 (L1 + L2 − L4) − L3 (L2 − L4)) = 1 / L3`` for any link lengths;
- the stretched-toggle limit of assembly, ``|P| = a + L1``;
- central finite differences of :func:`finio_eq1` (a different formula from the loop
  closure of :meth:`HybridTransmission.stroke_angle`).
"""

from __future__ import annotations

import equinox as eqx
import jax
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
from wingbeat.errors import AssemblyError, DesignError
from wingbeat.mechanisms.hybrid_transmission import HybridTransmission, dyad_joint, finio_eq1

UM = 1e-6
PAPER = dict(L1=400 * UM, L2=300 * UM, L3=300 * UM, L4=450 * UM)
# a second set with L2 > L4 (output arm on the other side), to keep closed forms general
OTHER = dict(L1=520 * UM, L2=420 * UM, L3=260 * UM, L4=180 * UM)
TR = HybridTransmission(**PAPER)
D1, D2 = 300 * UM, 75 * UM  # the paper's actuator ranges ±D1, ±D2
SIDES = ("left", "right")

# dense grid over the paper's whole input box (δ1 = 250 µm, where L_y − δ1 changes sign,
# is a grid point: 121 points over 600 µm are 5 µm apart)
G1, G2 = np.meshgrid(np.linspace(-D1, D1, 121), np.linspace(-D2, D2, 31), indexing="ij")


def _lx(delta2, side, L3):
    return L3 + delta2 if side == "left" else L3 - delta2


def _eq1(delta1, delta2, side, L1, L2, L3, L4):
    return np.asarray(finio_eq1(delta1, delta2, side, L1, L2, L3, L4))


def _fd_ratio(delta1, delta2, side, lengths=PAPER, h=1e-9):
    """Central difference of eq. (1) in δ1 [rad/m].

    Step 1e-9 m: round-off ε φ / h ≈ 3e-7 rad/m dominates the truncation h² φ'''/6,
    ≈ 1e-10 of φ' ≈ 3e3 rad/m.
    """
    return (
        _eq1(delta1 + h, delta2, side, **lengths) - _eq1(delta1 - h, delta2, side, **lengths)
    ) / (2 * h)


# the library's autodiff ratios, vectorised and jitted (eager dispatch is slow)
_ratios = eqx.filter_jit(lambda tr, d1, d2: jax.vmap(tr.transmission_ratios)(d1, d2))


# ---- (a) eq. (1) = loop closure --------------------------------------------------------
@pytest.mark.parametrize("side", SIDES)
def test_eq1_equals_loop_closure_over_the_paper_range(side):
    loop = np.asarray(TR.stroke_angle(G1, G2, side))
    paper = _eq1(G1, G2, side, **PAPER)
    assert np.all(np.isfinite(loop)) and np.all(np.isfinite(paper))
    # acceptance criterion: 1e-9 rad; both are O(1) rad closed forms in float64
    np.testing.assert_allclose(loop, paper, rtol=0, atol=1e-9)


@pytest.mark.parametrize("side", SIDES)
def test_eq1_angle_puts_q_on_the_coupler_circle(side):
    """φ from eq. (1) alone rebuilds a Q with |Q − P| = L1 on the clockwise branch."""
    L1, L2, L3, L4 = (PAPER[k] for k in ("L1", "L2", "L3", "L4"))
    phi = _eq1(G1, G2, side, **PAPER)
    a = np.hypot(L3, L2 - L4)
    theta = np.arctan2(L2 - L4, L3) - phi  # Q's polar angle (φ turns Q clockwise)
    q = np.stack([a * np.cos(theta), a * np.sin(theta)], -1)
    p = np.stack([_lx(G2, side, L3), L1 + L2 - L4 - G1], -1)
    # round-off of φ (~1e-15 rad) times lengths ~7e-4 m: ~1e-18 m; 1e-16 m is 100x that
    np.testing.assert_allclose(np.linalg.norm(q - p, axis=-1), L1, rtol=0, atol=1e-16)
    cross = p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0]
    assert np.all(cross < 0)  # Q to the right of O→P: the assembled branch of Fig. 2c


# ---- (b) why atan2 -----------------------------------------------------------------------
@pytest.mark.parametrize("side", SIDES)
def test_printed_atan_form_jumps_by_pi_where_ly_minus_delta1_is_negative(side):
    L1, L2, L3, L4 = (PAPER[k] for k in ("L1", "L2", "L3", "L4"))
    lx, ly = _lx(G2, side, L3), L1 + L2 - L4
    assert ly == pytest.approx(250 * UM, rel=1e-15)
    h = ly - G1
    c1 = L3**2 + (L2 - L4) ** 2 - L1**2 + lx**2
    c2 = 2 * np.sqrt(L3**2 + (L2 - L4) ** 2)
    printed = (
        np.arccos((h**2 + c1) / (c2 * np.sqrt(lx**2 + h**2)))
        + np.arctan(lx / h)
        + np.arctan((L2 - L4) / L3)
        - np.pi / 2
    )
    correct = _eq1(G1, G2, side, **PAPER)
    neg, pos = h < 0, h > 0
    assert neg.sum() > 100 and pos.sum() > 100  # both regions really are in the range
    # atan(x/h) = atan2(x, h) − π for h < 0, x > 0; equal for h > 0 (round-off ~1e-15)
    np.testing.assert_allclose(printed[neg] - correct[neg], -np.pi, rtol=0, atol=1e-12)
    np.testing.assert_allclose(printed[pos], correct[pos], rtol=0, atol=1e-12)


# ---- (c) joints --------------------------------------------------------------------------
@pytest.mark.parametrize("side", SIDES)
def test_joints_satisfy_link_lengths(side):
    L1, L2, L3, L4 = (PAPER[k] for k in ("L1", "L2", "L3", "L4"))
    o, p, q = (np.asarray(x) for x in TR.joints(G1, G2, side))
    np.testing.assert_array_equal(o, 0.0)
    np.testing.assert_allclose(p[..., 0], _lx(G2, side, L3), rtol=0, atol=1e-20)
    np.testing.assert_allclose(p[..., 1], L1 + L2 - L4 - G1, rtol=0, atol=1e-20)
    # float64 round-off of sub-mm coordinates: ε·1e-3 m ≈ 2e-19 m, times the 1/sin γ
    # amplification near the range's ends (< 10): 1e-16 m leaves a 50x margin
    np.testing.assert_allclose(
        np.linalg.norm(q - o, axis=-1), np.hypot(L3, L2 - L4), rtol=0, atol=1e-16
    )
    np.testing.assert_allclose(np.linalg.norm(q - p, axis=-1), L1, rtol=0, atol=1e-16)


# ---- (d) neutral position ----------------------------------------------------------------
@pytest.mark.parametrize("lengths", [PAPER, OTHER], ids=["paper", "other"])
def test_neutral_position_is_zero_stroke_with_vertical_coupler(lengths):
    tr = HybridTransmission(**lengths)
    for side in SIDES:
        assert float(tr.stroke_angle(0.0, 0.0, side)) == pytest.approx(0.0, abs=1e-14)
        assert float(_eq1(0.0, 0.0, side, **lengths)) == pytest.approx(0.0, abs=1e-14)
        _, p, q = (np.asarray(x) for x in tr.joints(0.0, 0.0, side))
        expected_q = [lengths["L3"], lengths["L2"] - lengths["L4"]]
        np.testing.assert_allclose(q, expected_q, rtol=0, atol=1e-18)
        assert p[0] == pytest.approx(q[0], abs=1e-18)  # coupler vertical
    np.testing.assert_allclose(np.asarray(tr.stroke_angles(0.0, 0.0)), 0.0, atol=1e-14)


# ---- (e) symmetry ------------------------------------------------------------------------
def test_left_right_mirror_symmetry_and_stacking_order():
    left = np.asarray(TR.stroke_angle(G1, G2, "left"))
    right_mirrored = np.asarray(TR.stroke_angle(G1, -G2, "right"))
    np.testing.assert_allclose(left, right_mirrored, rtol=0, atol=1e-15)
    both = np.asarray(TR.stroke_angles(G1, G2))
    assert both.shape == G1.shape + (2,)
    np.testing.assert_array_equal(both[..., 0], left)
    np.testing.assert_array_equal(both[..., 1], np.asarray(TR.stroke_angle(G1, G2, "right")))
    # the two sides really differ off δ2 = 0 (else the check above would be vacuous)
    assert np.max(np.abs(both[..., 0] - both[..., 1])) > 0.1


def test_stroke_is_monotonic_in_delta1():
    """Justifies stroke_totals = φ(+A) − φ(−A) as the peak to peak."""
    for side in SIDES:
        assert np.all(np.diff(np.asarray(TR.stroke_angle(G1, G2, side)), axis=0) > 0)


# ---- (f) control: δ2 shifts stroke between the wings ------------------------------------
@pytest.mark.parametrize("delta2_um", [5.0, 25.0, 50.0, 75.0])
def test_positive_delta2_enlarges_right_stroke_and_shrinks_left(delta2_um):
    d2 = delta2_um * UM
    tot = np.asarray(TR.stroke_totals(D1, d2))
    neutral = np.asarray(TR.stroke_totals(D1, 0.0))
    assert neutral[0] == pytest.approx(neutral[1], abs=1e-15)
    assert tot[1] > neutral[1] > tot[0]
    # independent: peak to peak of eq. (1) at δ1 = ±300 µm
    for i, side in enumerate(SIDES):
        ref = _eq1(D1, d2, side, **PAPER) - _eq1(-D1, d2, side, **PAPER)
        assert tot[i] == pytest.approx(float(ref), abs=1e-12)
    # and −δ2 swaps the wings
    np.testing.assert_allclose(np.asarray(TR.stroke_totals(D1, -d2)), tot[::-1], atol=1e-15)


def test_stroke_totals_strictly_monotonic_in_delta2():
    d2 = np.linspace(-D2, D2, 31)
    tot = np.stack([np.asarray(TR.stroke_totals(D1, v)) for v in d2])
    assert np.all(np.diff(tot[:, 1]) > 0) and np.all(np.diff(tot[:, 0]) < 0)


# ---- (g) transmission ratio --------------------------------------------------------------
@pytest.mark.parametrize("lengths", [PAPER, OTHER], ids=["paper", "other"])
def test_transmission_ratio_at_neutral_is_one_over_L3(lengths):
    tr = HybridTransmission(**lengths)
    r = np.asarray(_ratios(tr, np.zeros(1), np.zeros(1)))[0]
    # closed form (module docstring): 1/L3; autodiff of a closed form: ~1e-13 relative
    np.testing.assert_allclose(r, 1.0 / lengths["L3"], rtol=1e-12)
    for i, side in enumerate(SIDES):
        # finite difference of eq. (1): < 1e-10 relative error (see _fd_ratio)
        assert r[i] == pytest.approx(float(_fd_ratio(0.0, 0.0, side, lengths)), rel=1e-8)


def test_transmission_ratio_equals_finite_difference_off_neutral():
    g1, g2 = (g.ravel() for g in np.meshgrid(np.linspace(-D1, D1, 13), np.linspace(-D2, D2, 7)))
    r = np.asarray(_ratios(TR, g1, g2))  # (n, 2)
    for i, side in enumerate(SIDES):
        np.testing.assert_allclose(r[:, i], _fd_ratio(g1, g2, side), rtol=1e-8)
        assert np.ptp(r[:, i]) > 0.1 * np.mean(r[:, i])  # not constant: the check bites


# ---- (h) assembly check ------------------------------------------------------------------
def test_check_assembly_passes_over_the_paper_range():
    TR.check_assembly((-D1, D1), (-D2, D2))  # must not raise
    assert float(np.min(np.asarray(TR.assembly_margin(G1, G2)))) > 0


def test_check_assembly_names_delta1_when_the_range_is_too_large():
    with pytest.raises(
        AssemblyError, match=r"^transmission: .*cannot assemble at delta1 = -500 um"
    ):
        TR.check_assembly((-500 * UM, 500 * UM), (-D2, D2))
    with pytest.raises(AssemblyError, match=r"^linkage: "):
        TR.check_assembly((-500 * UM, 500 * UM), (-D2, D2), key="linkage")


def test_assembly_limit_is_the_stretched_toggle():
    """|P| = a + L1 on the wing whose L_x = L3 + |δ2| is largest: δ1* = L_y − √((a+L1)² − L_x²)."""
    L1, L2, L3, L4 = (PAPER[k] for k in ("L1", "L2", "L3", "L4"))
    a = np.hypot(L3, L2 - L4)
    d1_star = (L1 + L2 - L4) - np.sqrt((a + L1) ** 2 - (L3 + D2) ** 2)
    assert -450 * UM < d1_star < -D1  # ≈ −382.6 µm: outside the paper's range, but close
    assert float(TR.assembly_margin(d1_star, -D2)) == pytest.approx(0.0, abs=1e-12)
    assert float(TR.assembly_margin(d1_star, D2)) == pytest.approx(0.0, abs=1e-12)
    TR.check_assembly((d1_star + 1 * UM, D1), (-D2, D2))
    with pytest.raises(AssemblyError, match="cannot assemble at delta1 = "):
        TR.check_assembly((d1_star - 1 * UM, D1), (-D2, D2))
    # for δ1 > 0, L_x ≤ |P| < a + L1 up to δ1 ≈ 880 µm, and L_x ≥ 225 µm > L1 − a: no
    # toggle on that side of the paper's range
    TR.check_assembly((-D1, 2 * D1), (-D2, D2))


def test_check_assembly_margin_reports_near_toggle():
    m_min = float(np.min(np.asarray(TR.assembly_margin(G1, G2))))
    with pytest.raises(AssemblyError, match="is at or near toggle"):
        TR.check_assembly((-D1, D1), (-D2, D2), margin=m_min + 0.01)
    TR.check_assembly((-D1, D1), (-D2, D2), margin=m_min - 0.01)


@pytest.mark.parametrize("key", ["L1", "L2", "L3", "L4"])
@pytest.mark.parametrize("value", [0.0, -1e-4, float("nan"), float("inf")])
def test_bad_link_length_is_a_design_error(key, value):
    with pytest.raises(DesignError) as info:
        HybridTransmission(**{**PAPER, key: value})
    assert info.value.key == key  # the argument's name (the design layer adds the table)


# ---- (i) the RRR dyad --------------------------------------------------------------------
@pytest.mark.parametrize(
    "p_b, len_a, len_b",
    [((10.0, 0.0), 3.0, 4.0), ((1.0, 0.0), 5.0, 2.0), ((0.0, 1.0), 2.0, 5.0)],
    ids=["apart", "b_inside_a", "a_inside_b"],
)
def test_dyad_circles_that_do_not_meet(p_b, len_a, len_b):
    joint, margin = dyad_joint(np.zeros(2), np.array(p_b), len_a, len_b)
    assert np.all(np.isnan(np.asarray(joint)))
    d = np.hypot(*p_b)
    cos_g = (len_a**2 + d**2 - len_b**2) / (2 * len_a * d)  # law of cosines, |cos γ| > 1
    assert float(margin) == pytest.approx(1 - abs(cos_g), rel=1e-14)
    assert float(margin) < 0


def test_dyad_at_toggle_is_on_the_line_with_zero_margin():
    joint, margin = dyad_joint(np.zeros(2), np.array([7.0, 0.0]), 3.0, 4.0)
    np.testing.assert_allclose(np.asarray(joint), [3.0, 0.0], atol=1e-15)
    assert float(margin) == pytest.approx(0.0, abs=1e-15)


coord = st.floats(-1e-3, 1e-3, allow_nan=False, allow_subnormal=False)


@settings(max_examples=60, deadline=None)
@given(
    xa=coord,
    ya=coord,
    heading=st.floats(-np.pi, np.pi),
    d=st.floats(1e-4, 1e-3),
    gamma=st.floats(0.05, np.pi - 0.05),
    ratio=st.floats(0.2, 5.0),
    branch=st.sampled_from([1, -1]),
)
def test_dyad_joint_satisfies_both_distances(xa, ya, heading, d, gamma, ratio, branch):
    """Build a triangle (p_a, p_b, J) with angle γ at p_a; the dyad must return J."""
    p_a = np.array([xa, ya])
    p_b = p_a + d * np.array([np.cos(heading), np.sin(heading)])
    len_a = ratio * d
    j = p_a + len_a * np.array([np.cos(heading + branch * gamma), np.sin(heading + branch * gamma)])
    len_b = float(np.linalg.norm(j - p_b))
    joint, margin = dyad_joint(p_a, p_b, len_a, len_b, branch=branch)
    joint = np.asarray(joint)
    # round-off: ε times lengths ≤ 6 mm, amplified by 1/sin γ ≤ 20 and by the ratio of
    # the law-of-cosines terms (≤ 30): ≲ 1e-13 of the scale; 1e-12 keeps a margin
    scale = max(len_a, d, len_b)
    assert np.linalg.norm(joint - p_a) == pytest.approx(len_a, abs=1e-12 * scale)
    assert np.linalg.norm(joint - p_b) == pytest.approx(len_b, abs=1e-12 * scale)
    np.testing.assert_allclose(joint, j, rtol=0, atol=1e-12 * scale)
    assert float(margin) == pytest.approx(1 - abs(np.cos(gamma)), abs=1e-11)
    u, v = p_b - p_a, joint - p_a
    assert np.sign(u[0] * v[1] - u[1] * v[0]) == branch  # +1: left of p_a → p_b
