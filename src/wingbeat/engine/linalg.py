"""Symbolic linear algebra for equations of motion (CasADi SX).

``casadi.solve`` on SX factorises by QR without pivoting, which loses digits on a
mass matrix whose entries span many decades (5e-5 relative on drag-parity). A mass
matrix is symmetric positive definite, so it is factorised here by Cholesky (no
pivoting needed), and a constrained system ``[M −Gᵀ; G 0]`` is solved by the Schur
complement ``G M⁻¹ Gᵀ`` (also positive definite for independent constraints).
"""

from __future__ import annotations

import casadi as ca

__all__ = ["cholesky", "constrained_solve", "spd_solve"]


def cholesky(M: ca.SX) -> ca.SX:
    """Lower-triangular ``L`` with ``L Lᵀ = M`` for a symmetric positive definite ``M``
    (n × n SX, n small: the expression grows as n³)."""
    n = M.shape[0]
    L = ca.SX.zeros(n, n)
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s = s - L[j, k] ** 2
        L[j, j] = ca.sqrt(s)
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s = s - L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    return L


def _forward(L, b):
    n = L.shape[0]
    y = ca.SX.zeros(n, b.shape[1])
    for i in range(n):
        s = b[i, :]
        for k in range(i):
            s = s - L[i, k] * y[k, :]
        y[i, :] = s / L[i, i]
    return y


def _backward(L, y):
    n = L.shape[0]
    x = ca.SX.zeros(n, y.shape[1])
    for i in reversed(range(n)):
        s = y[i, :]
        for k in range(i + 1, n):
            s = s - L[k, i] * x[k, :]
        x[i, :] = s / L[i, i]
    return x


def spd_solve(M: ca.SX, b: ca.SX) -> ca.SX:
    """``M⁻¹ b`` for symmetric positive definite ``M`` (Cholesky), ``b`` (n × k)."""
    L = cholesky(M)
    return _backward(L, _forward(L, b))


def constrained_solve(M: ca.SX, G: ca.SX, rhs: ca.SX, gamma: ca.SX):
    """``(q̈, λ)`` of ``M q̈ − Gᵀ λ = rhs``, ``G q̈ = γ`` (index-1 constrained dynamics).

    ``λ = (G M⁻¹ Gᵀ)⁻¹ (γ − G M⁻¹ rhs)``, ``q̈ = M⁻¹ (rhs + Gᵀ λ)``; both by Cholesky.
    """
    L = cholesky(M)
    minv_rhs = _backward(L, _forward(L, rhs))
    minv_gt = _backward(L, _forward(L, G.T))
    S = G @ minv_gt
    lam = spd_solve(S, gamma - G @ minv_rhs)
    return minv_rhs + minv_gt @ lam, lam
