"""Rigid-wing kinematics in 3-D: stroke angle φ, rotation angle ψ, angular velocity.

Frames (see ``docs/conventions.md``):

- **S** (stroke frame of one wing, fixed to the airframe): origin at the shoulder,
  ``z_S`` along the stroke axis, ``x_S`` along the wing span at φ = 0, ``y_S`` the
  direction the wing moves for φ̇ > 0.
- **W** (wing frame): origin on the hinge axis at the point nearest the stroke
  axis, ``x_W`` along the hinge (span), ``y_W`` chordwise toward the trailing edge,
  ``z_W`` normal to the wing plane. At φ = ψ = 0 the wing stands vertical with its
  trailing edge down (``y_W = −z_S``, ``z_W = y_S``): the angle of attack is 90°.

``R_SW(φ, ψ) = R_z(φ) · R_x(−π/2) · R_x(ψ)``: stroke about ``z_S``, then rotation
about the hinge ``x_W``. A wing moving with φ̇ > 0 sees the angle of attack
``α = π/2 − |ψ|`` (for |ψ| < π/2).

Every wing is described in its own right-handed S and W frames as if it were a
right wing; a left wing is the mirror image, so equal angles on the two sides
mean mirror-symmetric motion. Loads of a left wing are mirrored into body axes by
:func:`mirror_vector` / :func:`mirror_pseudovector`.

Body frame **B**: ``x_B`` forward, ``y_B`` to the left, ``z_B`` up along the body's
long axis (parallel to the stroke axes). The right wing's stroke frame is
``x_S = −y_B, y_S = x_B, z_S = z_B`` (:data:`R_BS_RIGHT`).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import xp

__all__ = [
    "MIRROR_Y",
    "R_BS_RIGHT",
    "angular_velocity_W",
    "angular_velocity_jacobian",
    "mirror_pseudovector",
    "mirror_vector",
    "rot_x",
    "rot_z",
    "stroke_rotation",
]


def rot_x(a):
    """Rotation matrix about x by angle ``a`` [rad], shape (..., 3, 3)."""
    c, s = xp.cos(a), xp.sin(a)
    o, z = xp.ones_like(c), xp.zeros_like(c)
    return xp.stack(
        [xp.stack([o, z, z], -1), xp.stack([z, c, -s], -1), xp.stack([z, s, c], -1)], -2
    )


def rot_z(a):
    """Rotation matrix about z by angle ``a`` [rad], shape (..., 3, 3)."""
    c, s = xp.cos(a), xp.sin(a)
    o, z = xp.ones_like(c), xp.zeros_like(c)
    return xp.stack(
        [xp.stack([c, -s, z], -1), xp.stack([s, c, z], -1), xp.stack([z, z, o], -1)], -2
    )


#: Rotation from the right wing's stroke frame S to body axes B.
R_BS_RIGHT = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
#: Reflection through the body's x–z plane (the plane of symmetry).
MIRROR_Y = np.diag([1.0, -1.0, 1.0])


def stroke_rotation(phi, psi):
    """Orientation ``R_SW`` of the wing frame in the stroke frame, shape (..., 3, 3).

    Parameters
    ----------
    phi : stroke angle [rad]; psi : rotation (hinge) angle [rad]; any matching shapes.
    """
    return rot_z(phi) @ rot_x(-xp.pi / 2 + psi)


def _vee(skew):
    return jnp.stack([skew[..., 2, 1], skew[..., 0, 2], skew[..., 1, 0]], -1)


def angular_velocity_W(phi, psi, phi_dot, psi_dot):
    """Wing angular velocity in wing axes ``ω_W`` [rad/s], shape (3,).

    Computed as ``vee(R_SWᵀ Ṙ_SW)`` with ``Ṙ`` from forward-mode autodiff, so the
    same code serves any orientation map; the closed form for this map is
    ``(ψ̇, −φ̇ cos ψ, φ̇ sin ψ)``.

    Parameters
    ----------
    phi, psi : scalars [rad]; phi_dot, psi_dot : scalars [rad/s].
    """
    R, Rdot = jax.jvp(stroke_rotation, (phi, psi), (phi_dot, psi_dot))
    return _vee(R.T @ Rdot)


def angular_velocity_jacobian(phi, psi):
    """``∂ω_W/∂(φ̇, ψ̇)`` [-], shape (3, 2); ω_W is linear in the rates."""
    f = lambda rates: angular_velocity_W(phi, psi, rates[0], rates[1])  # noqa: E731
    return jax.jacfwd(f)(jnp.zeros(2))


def mirror_vector(v_B):
    """Mirror a polar vector (force, position) of a right wing to the left wing, body axes."""
    return v_B * jnp.array([1.0, -1.0, 1.0])


def mirror_pseudovector(m_B):
    """Mirror a pseudovector (torque, angular velocity) to the other side, body axes."""
    return m_B * jnp.array([-1.0, 1.0, -1.0])
