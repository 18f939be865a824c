"""Rigid-wing kinematics: stroke/rotation angles, angular velocity, frames, mirroring.

References are derived here by hand from the frame definitions in
``wingbeat.dynamics.wing_kinematics`` (``R_SW = R_z(φ) R_x(ψ − π/2)``):

- ω_S = φ̇ z_S + ψ̇ x_W, so in wing axes ω_W = φ̇ R_SWᵀ z_S + ψ̇ e_x
  = (ψ̇, −φ̇ cos ψ, φ̇ sin ψ) (R_x(π/2 − ψ) applied to (0, 0, 1));
- a span point (r, 0, 0) moves with ω × (r, 0, 0) = r (0, φ̇ sin ψ, φ̇ cos ψ), whose
  angle to the wing plane is π/2 − |ψ|;
- a reflection M = diag(1, −1, 1) maps a cross product a × b to det(M) M (a × b).

Rotation matrices are built independently in numpy from their textbook forms.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
from wingbeat.dynamics.wing_kinematics import (
    MIRROR_Y,
    R_BS_RIGHT,
    angular_velocity_jacobian,
    angular_velocity_W,
    mirror_pseudovector,
    mirror_vector,
    stroke_rotation,
)

angles = st.floats(-np.pi, np.pi, allow_subnormal=False)
# subnormal rates are excluded: XLA flushes denormals to zero on CPU
rates = st.floats(-2000.0, 2000.0, allow_subnormal=False)

_omega = jax.jit(angular_velocity_W)
_rot = jax.jit(stroke_rotation)
_omega_jac = jax.jit(angular_velocity_jacobian)


def np_rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def np_rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def omega_closed_form(psi, phi_dot, psi_dot):
    return np.array([psi_dot, -phi_dot * np.cos(psi), phi_dot * np.sin(psi)])


# ---- angular velocity ------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(phi=angles, psi=angles, phi_dot=rates, psi_dot=rates)
def test_angular_velocity_matches_closed_form(phi, psi, phi_dot, psi_dot):
    w = np.asarray(_omega(phi, psi, phi_dot, psi_dot))
    ref = omega_closed_form(psi, phi_dot, psi_dot)
    # every component is a product of O(1) trig values and the rates: rounding only
    scale = abs(phi_dot) + abs(psi_dot) + 1e-300
    np.testing.assert_allclose(w, ref, rtol=0, atol=1e-13 * scale)


def test_angular_velocity_from_independent_rotation_derivative():
    # ω_W = vee(R_SWᵀ Ṙ_SW) with Ṙ from a central difference of the numpy R.
    rng = np.random.default_rng(3)
    for phi, psi, phi_dot, psi_dot in rng.uniform(-2, 2, (8, 4)):

        def R(t, phi=phi, psi=psi, a=phi_dot, b=psi_dot):
            return np_rot_z(phi + a * t) @ np_rot_x(psi + b * t - np.pi / 2)

        h = 1e-6
        Rdot = (R(h) - R(-h)) / (2 * h)  # truncation ~h²|R'''|/6 ≈ 1e-12
        W = R(0.0).T @ Rdot
        np.testing.assert_allclose(W, -W.T, atol=1e-8)
        vee = np.array([W[2, 1], W[0, 2], W[1, 0]])
        w = np.asarray(_omega(phi, psi, phi_dot, psi_dot))
        np.testing.assert_allclose(w, vee, rtol=0, atol=1e-8 * (abs(phi_dot) + abs(psi_dot)))


def test_angular_velocity_jacobian_closed_form():
    for psi in np.linspace(-3.0, 3.0, 7):
        J = np.asarray(_omega_jac(0.4, psi))
        ref = np.array([[0.0, 1.0], [-np.cos(psi), 0.0], [np.sin(psi), 0.0]])
        np.testing.assert_allclose(J, ref, rtol=0, atol=1e-15)


# ---- orientation -----------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(phi=angles, psi=angles)
def test_stroke_rotation_is_proper_orthonormal(phi, psi):
    R = np.asarray(_rot(phi, psi))
    np.testing.assert_allclose(R.T @ R, np.eye(3), rtol=0, atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    # and it is the documented composition, built here in numpy
    ref = np_rot_z(phi) @ np_rot_x(-np.pi / 2) @ np_rot_x(psi)
    np.testing.assert_allclose(R, ref, rtol=0, atol=1e-14)


def test_stroke_rotation_batched_shapes():
    phi = jnp.linspace(-1.0, 1.0, 5)
    psi = jnp.linspace(0.5, -0.7, 5)
    R = np.asarray(stroke_rotation(phi, psi))
    assert R.shape == (5, 3, 3)
    for k in range(5):
        np.testing.assert_allclose(R[k], np.asarray(_rot(phi[k], psi[k])), atol=1e-15)


def test_wing_axes_at_zero_angles():
    R = np.asarray(_rot(0.0, 0.0))
    x_W, y_W, z_W = R[:, 0], R[:, 1], R[:, 2]  # wing axes expressed in S
    np.testing.assert_allclose(x_W, [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(y_W, [0.0, 0.0, -1.0], atol=1e-15)  # trailing edge down
    np.testing.assert_allclose(z_W, [0.0, 1.0, 0.0], atol=1e-15)  # normal along the motion


def test_body_axes_of_right_stroke_frame():
    # docstring: x_S = −y_B, y_S = x_B, z_S = z_B (columns of R_BS are the S axes in B)
    R = np.asarray(R_BS_RIGHT)
    np.testing.assert_allclose(R[:, 0], [0.0, -1.0, 0.0])
    np.testing.assert_allclose(R[:, 1], [1.0, 0.0, 0.0])
    np.testing.assert_allclose(R[:, 2], [0.0, 0.0, 1.0])
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(np.asarray(MIRROR_Y), np.diag([1.0, -1.0, 1.0]))


# ---- angle of attack -----------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(
    phi=angles,
    psi=st.floats(-1.5, 1.5),
    phi_dot=st.floats(1e-2, 2000.0),
    psi_dot=rates,
    r=st.floats(1e-4, 0.05),
)
def test_angle_of_attack_is_complement_of_rotation(phi, psi, phi_dot, psi_dot, r):
    w = np.asarray(_omega(phi, psi, phi_dot, psi_dot))
    v_W = np.cross(w, [r, 0.0, 0.0])  # velocity of the span point (r, 0, 0)
    assert abs(v_W[0]) <= 1e-15 * np.linalg.norm(v_W)  # no spanwise velocity
    alpha = np.arctan2(abs(v_W[2]), abs(v_W[1]))  # angle to the wing (x_W–y_W) plane
    # rounding of ψ̇ leaks ~1e-16 |ψ̇| into ω_y, ω_z: relative to φ̇ that is the error in α
    tol = 1e-13 + 1e-14 * abs(psi_dot) / phi_dot
    assert alpha == pytest.approx(np.pi / 2 - abs(psi), abs=tol)
    # in the stroke frame the point moves along the stroke circle, toward +y_S at φ = 0
    v_S = np.asarray(_rot(phi, psi)) @ v_W
    np.testing.assert_allclose(
        v_S,
        r * phi_dot * np.array([-np.sin(phi), np.cos(phi), 0.0]),
        rtol=0,
        atol=1e-13 * r * (phi_dot + abs(psi_dot)),
    )


# ---- mirroring -------------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(
    r=st.lists(st.floats(-1.0, 1.0, allow_subnormal=False), min_size=3, max_size=3),
    f=st.lists(st.floats(-1.0, 1.0, allow_subnormal=False), min_size=3, max_size=3),
)
def test_mirror_pseudovector_of_cross_product(r, f):
    r, f = np.array(r), np.array(f)
    lhs = np.asarray(mirror_pseudovector(jnp.asarray(np.cross(r, f))))
    rhs = np.cross(
        np.asarray(mirror_vector(jnp.asarray(r))), np.asarray(mirror_vector(jnp.asarray(f)))
    )
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-15)
    # polar vectors are reflected by M = diag(1, −1, 1); pseudovectors by det(M) M = −M
    np.testing.assert_allclose(np.asarray(mirror_vector(jnp.asarray(r))), np.diag([1, -1, 1]) @ r)
    np.testing.assert_allclose(
        np.asarray(mirror_pseudovector(jnp.asarray(r))), -np.diag([1, -1, 1]) @ r
    )
