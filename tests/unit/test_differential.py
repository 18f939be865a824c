"""Balance-bar differential: geometry, loop closure, inverse map, flexures, virtual work.

Every reference is built here from the module docstring's geometry in the real
transmission plane (X along the actuator, Y lateral, right positive):

- bar ends ``E_R = (x + b sin q2, b cos q2)``, ``E_L = (x − b sin q2, −b cos q2)``;
- crank pivots ``G_R = (d, b − ℓ)``, ``G_L = (d, −(b − ℓ))``;
- crank tips ``C_R = G_R + ℓ (sin φ_R, cos φ_R)``, ``C_L = G_L + ℓ (sin φ_L, −cos φ_L)``
  (the left side is the mirror image, so equal angles mean mirror-symmetric strokes);
- loop closure ``|C − E| = d``.

Derivatives come from implicit differentiation of ``F(φ, u) = |C(φ) − E(u)|² − d²``:
``∂φ/∂u = (C − E)·∂E/∂u / ((C − E)·∂C/∂φ)``. At rest C − E = (d, 0) and
∂C/∂φ = ℓ(1, 0), ∂E/∂x = (1, 0), ∂E_R/∂q2 = (b, 0), ∂E_L/∂q2 = (−b, 0), hence
``∂φ/∂x = 1/ℓ`` and ``∂φ_{L,R}/∂q2 = ∓b/ℓ``.

Flexure deflections are relative link angles minus their rest values, taken from
absolute link directions (atan2 of the point differences).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
from wingbeat.errors import AssemblyError
from wingbeat.mechanisms.differential import FLEXURE_NAMES, BalanceBarDifferential

ELL, D, B = 0.3e-3, 2e-3, 0.5e-3  # crank ℓ, coupler d, bar half-length b [m]


@pytest.fixture(scope="module")
def tr():
    return BalanceBarDifferential(crank_length=ELL, coupler_length=D, bar_half_length=B)


@pytest.fixture(scope="module")
def fns(tr):
    return {
        "angles": jax.jit(tr.stroke_angles),
        "jac": jax.jit(tr.jacobian),
        "flex": jax.jit(tr.flexure_deflections),
    }


def random_inputs(n=12, seed=11):
    """Inputs well inside the assembly range (|x| ≤ 0.12 mm, |q2| ≤ 0.15 rad)."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-1.2e-4, 1.2e-4, n), rng.uniform(-0.15, 0.15, n)])


# ---- independent geometry ----------------------------------------------------------------
def points(x, q2, phi_l, phi_r):
    """Joint positions in the transmission plane (numpy), from the docstring geometry."""
    s, c = np.sin(q2), np.cos(q2)
    A = np.array([x, 0.0])
    E_R, E_L = np.array([x + B * s, B * c]), np.array([x - B * s, -B * c])
    G_R, G_L = np.array([D, B - ELL]), np.array([D, -(B - ELL)])
    C_R = G_R + ELL * np.array([np.sin(phi_r), np.cos(phi_r)])
    C_L = G_L + ELL * np.array([np.sin(phi_l), -np.cos(phi_l)])
    return dict(A=A, E_R=E_R, E_L=E_L, G_R=G_R, G_L=G_L, C_R=C_R, C_L=C_L)


def direction(p, q):
    d = q - p
    return np.arctan2(d[1], d[0])


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def implicit_dphi(x, q2, phi_l, phi_r):
    """∂(φ_L, φ_R)/∂(x, q2) by implicit differentiation of the loop closure."""
    p = points(x, q2, phi_l, phi_r)
    s, c = np.sin(q2), np.cos(q2)
    out = np.zeros((2, 2))
    for row, side, phi, sgn in ((0, "L", phi_l, -1.0), (1, "R", phi_r, 1.0)):
        ce = p["C_" + side] - p["E_" + side]
        dC = ELL * np.array([np.cos(phi), sgn * -np.sin(phi)])  # ∂C/∂φ
        dE_dx = np.array([1.0, 0.0])
        dE_dq2 = sgn * B * np.array([c, -s])
        out[row] = [ce @ dE_dx / (ce @ dC), ce @ dE_dq2 / (ce @ dC)]
    return out


def closed_form_phi_right(x, q2):
    """φ_R from P_x sin φ + P_y cos φ = K, P = G − E, K = (d² − ℓ² − |P|²)/(2ℓ) (numpy)."""
    E = np.array([x + B * np.sin(q2), B * np.cos(q2)])
    P = np.array([D, B - ELL]) - E
    K = (D**2 - ELL**2 - P @ P) / (2 * ELL)
    return np.arctan2(P[0], P[1]) - np.arccos(K / np.hypot(*P))


# ---- rest position and transmission ratio ------------------------------------------------
def test_rest_position_and_jacobian(tr, fns):
    np.testing.assert_allclose(np.asarray(fns["angles"](0.0, 0.0)), [0.0, 0.0], atol=1e-14)
    J = np.asarray(fns["jac"](0.0, 0.0))
    ref = np.array([[1 / ELL, -B / ELL], [1 / ELL, B / ELL]])
    np.testing.assert_allclose(J, ref, rtol=1e-12)
    assert tr.transmission_ratio == pytest.approx(1 / ELL, rel=1e-15)


def test_jacobian_matches_implicit_differentiation(fns):
    for x, q2 in random_inputs():
        phi_l, phi_r = np.asarray(fns["angles"](x, q2))
        J = np.asarray(fns["jac"](x, q2))
        ref = implicit_dphi(x, q2, phi_l, phi_r)
        # both are exact derivative formulas: rounding only (entries differ by ~ℓ/b·1e3)
        np.testing.assert_allclose(J, ref, rtol=1e-9)


def test_right_angle_matches_closed_form(fns):
    for x, q2 in random_inputs(seed=5):
        phi = np.asarray(fns["angles"](x, q2))
        assert phi[1] == pytest.approx(closed_form_phi_right(x, q2), abs=1e-12)
        # the left side is the same construction mirrored: q2 → −q2
        assert phi[0] == pytest.approx(closed_form_phi_right(x, -q2), abs=1e-12)


# ---- symmetry and loop closure -----------------------------------------------------------
def test_mirror_symmetry(fns):
    for x, q2 in random_inputs(seed=2):
        a = np.asarray(fns["angles"](x, q2))
        b = np.asarray(fns["angles"](x, -q2))
        np.testing.assert_allclose(b, a[::-1], rtol=0, atol=1e-14)
    # with the bar frozen (q2 = 0) both wings follow the actuator identically
    a = np.asarray(fns["angles"](1e-4, 0.0))
    assert a[0] == a[1] and a[0] > 0.0


def test_loop_closure(fns):
    for x, q2 in random_inputs(seed=8):
        phi_l, phi_r = (float(v) for v in fns["angles"](x, q2))
        p = points(x, q2, phi_l, phi_r)
        for side in ("L", "R"):
            dist = np.linalg.norm(p["C_" + side] - p["E_" + side])
            assert dist == pytest.approx(D, rel=1e-12), side
        # the bar is rigid and centred on the actuator tip
        assert np.linalg.norm(p["E_R"] - p["E_L"]) == pytest.approx(2 * B, rel=1e-14)
        np.testing.assert_allclose((p["E_R"] + p["E_L"]) / 2, p["A"], atol=1e-18)
        # assembly branch: the one continuous with the rest pose (crank near its rest angle)
        assert abs(phi_l) < np.pi / 2 and abs(phi_r) < np.pi / 2


# ---- inverse map and assembly check -------------------------------------------------------
def test_inverse_map_round_trips(tr, fns):
    # (each call runs an un-jitted optimistix Newton solve, ~0.8 s: three samples)
    for x, q2 in random_inputs(n=3, seed=21):
        phi_l, phi_r = (float(v) for v in fns["angles"](x, q2))
        x_back, q2_back = tr.inputs(phi_l, phi_r)
        assert x_back == pytest.approx(x, rel=1e-9, abs=1e-15)
        assert q2_back == pytest.approx(q2, rel=1e-9, abs=1e-12)


def test_check_assembly(tr):
    tr.check_assembly((-1e-4, 1e-4), (-0.1, 0.1), n=11)  # must not raise
    # a stroke larger than the crank cannot be followed: |x| = 1 mm ≫ ℓ = 0.3 mm
    with pytest.raises(AssemblyError):
        tr.check_assembly((-1e-3, 1e-3), (-0.1, 0.1), n=11)
    # a single input just out of reach: with q2 = 0, E_R = (x, b) and G_R = (d, b − ℓ), so
    # |G − E| = hypot(d − x, ℓ) exceeds d + ℓ (coupler + crank) once x < −ℓ
    x_far = -(ELL + 1e-5)
    assert np.hypot(D - x_far, ELL) > D + ELL
    with pytest.raises(AssemblyError):
        tr.check_assembly((x_far, x_far), (0.0, 0.0), n=2)


# ---- flexures ----------------------------------------------------------------------------
def link_angles(x, q2, phi_l, phi_r):
    """Absolute link directions in the plane: bar (A→E), coupler (E→C), crank (G→C)."""
    p = points(x, q2, phi_l, phi_r)
    return {
        "bar_R": direction(p["A"], p["E_R"]),
        "bar_L": direction(p["A"], p["E_L"]),
        "cpl_R": direction(p["E_R"], p["C_R"]),
        "cpl_L": direction(p["E_L"], p["C_L"]),
        "crk_R": direction(p["G_R"], p["C_R"]),
        "crk_L": direction(p["G_L"], p["C_L"]),
    }


def independent_flexures(x, q2, phi_l, phi_r):
    """Relative link angles minus their rest values, in the order of FLEXURE_NAMES.

    Rest directions: right bar π/2, left bar −π/2, couplers 0, right crank π/2, left
    crank −π/2. Signs follow the plane's sense (the code may use the opposite sense for
    a flexure; only θ² enters the energy).
    """
    a = link_angles(x, q2, phi_l, phi_r)
    h = np.pi / 2
    return np.array(
        [
            wrap(a["bar_R"] - h),  # bar pivot (relative to the ground)
            wrap(a["cpl_R"] - a["bar_R"] + h),  # bar–coupler right
            wrap(a["crk_R"] - a["cpl_R"] - h),  # coupler–crank right
            wrap(a["crk_R"] - h),  # crank–ground right
            wrap(a["cpl_L"] - a["bar_L"] - h),  # bar–coupler left
            wrap(a["crk_L"] - a["cpl_L"] + h),  # coupler–crank left
            wrap(a["crk_L"] + h),  # crank–ground left
        ]
    )


def independent_flexure_jacobian(x, q2, phi_l, phi_r):
    """∂θ/∂(x, q2) of :func:`independent_flexures`, from the implicit-derivative geometry."""
    p = points(x, q2, phi_l, phi_r)
    dphi = implicit_dphi(x, q2, phi_l, phi_r)  # rows L, R; columns x, q2
    s, c = np.sin(q2), np.cos(q2)
    d_bar = np.array([0.0, -1.0])  # both bar directions are ∓π/2 − q2
    d = {}
    for side, row, sgn in (("R", 1, 1.0), ("L", 0, -1.0)):
        phi = phi_r if side == "R" else phi_l
        ce = p["C_" + side] - p["E_" + side]
        dC = ELL * np.array([np.cos(phi), -sgn * np.sin(phi)])[:, None] * dphi[row][None, :]
        dE = np.column_stack([[1.0, 0.0], sgn * B * np.array([c, -s])])
        d_ce = dC - dE  # ∂(C − E)/∂(x, q2), shape (2, 2)
        d["cpl_" + side] = (ce[0] * d_ce[1] - ce[1] * d_ce[0]) / (ce @ ce)  # ∂ atan2
        d["crk_" + side] = -sgn * dphi[row]  # right crank at π/2 − φ_R, left at φ_L − π/2
    return np.array(
        [
            d_bar,
            d["cpl_R"] - d_bar,
            d["crk_R"] - d["cpl_R"],
            d["crk_R"],
            d["cpl_L"] - d_bar,
            d["crk_L"] - d["cpl_L"],
            d["crk_L"],
        ]
    )


def test_flexures_vanish_at_rest(fns):
    np.testing.assert_allclose(np.asarray(fns["flex"](0.0, 0.0)), np.zeros(7), atol=1e-14)
    np.testing.assert_allclose(independent_flexures(0.0, 0.0, 0.0, 0.0), 0.0, atol=1e-15)
    assert len(FLEXURE_NAMES) == 7 and FLEXURE_NAMES[0] == "bar_pivot"


def test_flexure_deflections_match_link_angles(fns):
    for x, q2 in random_inputs(seed=13):
        theta = np.asarray(fns["flex"](x, q2))
        phi_l, phi_r = (float(v) for v in fns["angles"](x, q2))
        ref = independent_flexures(x, q2, phi_l, phi_r)
        assert theta[0] == pytest.approx(q2, abs=1e-15)  # bar pivot deflection is q2
        # a flexure's sign convention is irrelevant to its energy ½κθ²: compare |θ|
        np.testing.assert_allclose(np.abs(theta), np.abs(ref), rtol=1e-10, atol=1e-14)


def test_flexure_potential_gradient_is_virtual_work(tr):
    """∂V/∂u of V = ½Σκθ² (autodiff of the code) against Σ κ θ ∂θ/∂u from the geometry."""
    kappa = np.array([6.0, 7.0, 9.0, 8.0, 5.0, 10.0, 4.0]) * 1e-6  # distinct: catches ordering

    def V(u):
        th = tr.flexure_deflections(u[0], u[1])
        return 0.5 * jnp.sum(jnp.asarray(kappa) * th**2)

    grad_V = jax.jit(jax.grad(V))
    for x, q2 in random_inputs(n=6, seed=17):
        phi_l, phi_r = (float(v) for v in tr.stroke_angles(x, q2))
        theta = independent_flexures(x, q2, phi_l, phi_r)
        ref = (kappa * theta) @ independent_flexure_jacobian(x, q2, phi_l, phi_r)
        got = np.asarray(grad_V(jnp.array([x, q2])))
        np.testing.assert_allclose(got, ref, rtol=1e-9)
