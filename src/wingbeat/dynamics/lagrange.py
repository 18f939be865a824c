"""Euler–Lagrange equations from energy functions, by automatic differentiation.

Given the kinetic energy ``T(q, q̇)`` and potential energy ``V(q)`` of a system
with generalised coordinates ``q`` (shape (n,)), and generalised forces
``Q(q, q̇, t)``, the equations of motion

``d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q = Q``

are written as ``M(q) q̈ = Q + ∂(T − V)/∂q − (∂²T/∂q̇∂q) q̇`` with the mass
matrix ``M = ∂²T/∂q̇²``. No term is expanded by hand: ``M`` and the velocity
terms come from JAX's Hessians and Jacobians of ``T``.
"""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp


def mass_matrix(kinetic: Callable, q, qd):
    """Mass matrix ``M(q) = ∂²T/∂q̇²`` [kg m² for angular coordinates], shape (n, n)."""
    return jax.hessian(kinetic, argnums=1)(q, qd)


def velocity_terms(kinetic: Callable, potential: Callable | None, q, qd):
    """The bias vector ``(∂²T/∂q̇∂q) q̇ − ∂T/∂q + ∂V/∂q``, shape (n,).

    For a one-coordinate system this is the paper's ``C(θ, θ̇) θ̇`` (plus ``G(θ)``).
    """
    # (∂²T/∂q̇∂q) q̇ as one directional derivative of ∂T/∂q̇ (one tangent, not n)
    mixed_qd = jax.jvp(lambda z: jax.grad(kinetic, argnums=1)(z, qd), (q,), (qd,))[1]
    bias = mixed_qd - jax.grad(kinetic, argnums=0)(q, qd)
    if potential is not None:
        bias = bias + jax.grad(potential)(q)
    return bias


def accelerations(kinetic: Callable, potential: Callable | None, q, qd, Q):
    """Generalised accelerations ``q̈ = M⁻¹ (Q − bias)``, shape (n,).

    Parameters
    ----------
    kinetic : callable ``T(q, qd) -> scalar`` [J]
    potential : callable ``V(q) -> scalar`` [J] or None
    q, qd : jax.Array, shape (n,)
        Coordinates and rates (units of the coordinates, e.g. [rad], [rad/s]).
    Q : jax.Array, shape (n,)
        Generalised forces conjugate to ``q`` [N m for angles].
    """
    M = mass_matrix(kinetic, q, qd)
    bias = velocity_terms(kinetic, potential, q, qd)
    return jnp.linalg.solve(M, Q - bias)


def mapped_terms(h: Callable, kinetic: Callable, q, qd, mass: Callable | None = None):
    """Mass matrix and velocity terms of ``T(q, q̇) = T̃(a, ȧ)`` through a map ``a = h(q)``.

    The Euler–Lagrange operator commutes with a holonomic map (the chain rule, exact):
    ``d/dt ∂T/∂q̇ − ∂T/∂q = Aᵀ (d/dt ∂T̃/∂ȧ − ∂T̃/∂a)`` with ``A = ∂h/∂q`` and
    ``ä = A q̈ + ∂²h[q̇, q̇]``, so

    ``M = Aᵀ M̃ A`` and ``bias = Aᵀ (M̃ ∂²h[q̇, q̇] + b̃(a, ȧ))``,

    where ``M̃ = ∂²T̃/∂ȧ²`` and ``b̃`` are the terms of :func:`velocity_terms` for ``T̃``
    (no potential). Same result as :func:`mass_matrix` and :func:`velocity_terms` on
    ``T`` itself, but the second derivatives are taken of ``T̃`` in the (few, cheap)
    intermediate coordinates, which is several times faster when ``h`` is a linkage.

    Parameters
    ----------
    h : callable ``q (n,) -> a (m,)``
        The map to the intermediate coordinates (e.g. wing angles [rad]).
    kinetic : callable ``T̃(a, ȧ) -> scalar`` [J]
    q, qd : jax.Array, shape (n,)
    mass : callable ``(a, ȧ) -> M̃ (m, m)`` or None
        A cheaper way to the mass matrix of ``T̃`` (default: its Hessian in ``ȧ``).

    Returns
    -------
    M : (n, n) mass matrix; bias : (n,) velocity terms (add ``∂V/∂q`` for the potential).
    """
    (a, ad), (_, a_bias) = jax.jvp(lambda z: jax.jvp(h, (z,), (qd,)), (q,), (qd,))
    A = jax.jacfwd(h)(q)
    Ma = mass(a, ad) if mass is not None else mass_matrix(kinetic, a, ad)
    ba = velocity_terms(kinetic, None, a, ad)
    return A.T @ Ma @ A, A.T @ (Ma @ a_bias + ba)
