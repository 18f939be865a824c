"""A :class:`~wingbeat.dynamics.prescribed_stroke.PrescribedStrokeSystem`'s equations in CasADi SX.

The same model as :meth:`PrescribedStrokeSystem.vector_field` (the prescribed-stroke
vehicle of ``tec-free-play``), assembled from the system's own methods and its
components' equations (written with :mod:`wingbeat.xp`), with every number of the
system a parameter (:mod:`wingbeat.engine.tree`). Rigid wings, state
``y = (ψ_1 … ψ_n, θ_1 … θ_n, ψ̇_1 … ψ̇_n, θ̇_1 … θ̇_n, z)`` [rad, rad/s; z m/s]:

- the stroke ``φ(t), φ̇, φ̈`` of :class:`~wingbeat.dynamics.prescribed_stroke.SinusoidalStroke`
  (a kinematic drive, no equation of its own);
- per wing ``ω_W = vee(R_SWᵀ Ṙ_SW)``, ``Ṙ_SW = (∂R_SW/∂(φ, ψ)) (φ̇, ψ̇)`` by CasADi's AD of
  :func:`~wingbeat.dynamics.wing_kinematics.stroke_rotation`, ``T = ½ ω_Wᵀ I_W ω_W``;
- the pitch equation ``d/dt ∂T/∂ψ̇ − ∂T/∂ψ = M_aero·∂ω_W/∂ψ̇ + M_root`` with φ̈ prescribed,
  ``ψ̈ = (Q_ψ + ∂T/∂ψ − (∂p_ψ/∂(φ, ψ))·(φ̇, ψ̇) − (∂p_ψ/∂φ̇) φ̈) / (∂p_ψ/∂ψ̇)``,
  ``p_ψ = ∂T/∂ψ̇`` (AD of ``T``, the JAX system's formula);
- the root moment ``M_root`` (the smooth backlash law through the TEC linkage,
  :meth:`PrescribedStrokeSystem.root_moments`, unchanged: its ``where`` branches are
  CasADi ``if_else``) and the servo ``J θ̈ = τ_motor − g M_root``
  (:meth:`PrescribedStrokeSystem.servo_accelerations`), the system's own code on
  symbols; the linkage gain ``g = dχ/dθ`` in closed form
  (:meth:`~wingbeat.mechanisms.tec_linkage.TECLinkage.twist_derivative`);
- ``z``: the Peters inflow states of each wing's aerodynamic model, if it has them
  (:class:`~wingbeat.aero.unsteady.PetersPassiveAero`, ``[studies.unsteady_inflow]``),
  and their rates ``ż`` from the model's ``state_rate``.

Wings twisting along the span (:class:`~wingbeat.dynamics.twisting_wing.TwistingStrokeSystem`,
``[studies.flexible_wing]``; the twists after the servo angles, their rates after the
servo rates) are the system's
:meth:`~wingbeat.dynamics.twisting_wing.TwistingStrokeSystem.wing_equations`
``M q̈ = F`` per wing, solved by Cholesky (:func:`~wingbeat.engine.linalg.spd_solve`).

:func:`prescribed_equations` builds them once per structure
(:func:`~wingbeat.engine.tree.structure_key`); a system of the same structure with other
numbers (the ``test_wing`` variant, other commands, no free play, the servo on the
shaft) reuses them with its own parameter vector (:func:`prescribed_parameters`).
Outputs (SI, each (n_wings,)): ``root_moment`` [N m], ``shaft_twist`` [rad],
``servo_torque`` [N m].

Stiffness (measured on the bundled design's orbit; tests/unit/test_engine_tec.py checks
the orbit): the servo does not make the rigid structure stiff — the Jacobian's
eigenvalues along the orbit are the lightly damped pitch mode on the root spring
(−4 ± 510i s⁻¹) and the servo loop's (−22 ± 23i s⁻¹), max ``|λ| T`` = 21 — and the
default Adams integrator takes 488 steps a period at rtol 1e-9 against BDF's 808
(``IntegratorSettings(stiff=True)``; 5.1 ms against 9.1 ms a period, both within 1.3e-8
of the orbit). With Peters' inflow: Adams 0.16 s, BDF 0.30 s a period. The twisting
wing's torsion modes reach ``|λ| T`` = 255, oscillatory (min ``Re λ T`` = −24): Adams
2189 steps, BDF 3974, both 0.23 s a period.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from wingbeat import xp
from wingbeat.aero.motion import WingMotion
from wingbeat.dynamics.wing_kinematics import stroke_rotation
from wingbeat.engine.linalg import spd_solve
from wingbeat.engine.ode import OdeEquations
from wingbeat.engine.tree import parameters, structure_key, symbolic_model

__all__ = ["prescribed_equations", "prescribed_parameters"]

_CACHE: dict = {}


def _matrix(a) -> ca.SX:
    """A 2-D object (or float) array as an SX matrix of the same shape."""
    a = np.asarray(a, dtype=object)
    return ca.vertcat(*[ca.horzcat(*[xp.to_sx(v) for v in row]) for row in a])


def _vee(S: ca.SX) -> ca.SX:
    return ca.vertcat(S[2, 1], S[0, 2], S[1, 0])


def prescribed_parameters(system) -> np.ndarray:
    """The system's parameter vector [SI], in the order its equations take it."""
    return parameters(system).values


def prescribed_equations(system, jit: bool = False) -> OdeEquations:
    """The equations of ``system``'s structure (built on first use, then reused).

    Parameters
    ----------
    system : PrescribedStrokeSystem or TwistingStrokeSystem
        Quasi-steady aerodynamics or Peters' inflow (:class:`~wingbeat.aero.unsteady.PetersPassiveAero`).
    jit : compile the functions to C (:class:`~wingbeat.engine.ode.OdeEquations`)

    Returns
    -------
    OdeEquations
        ``ẏ = f(t, y, p)`` with ``t`` [s], ``y`` the system's state (``state_names``;
        angles [rad], rates [rad/s], inflow states [m/s]), ``p``
        :func:`prescribed_parameters` [SI].
    """
    key = (structure_key(system), bool(jit))
    if key not in _CACHE:
        _CACHE[key] = _build(system, jit)
    return _CACHE[key]


def _pitch_terms(inertia_W):
    """ω_W, ∂ω_W/∂ψ̇ and the pitch equation's terms of one wing as functions of the
    angles ``a = (φ, ψ)`` and rates ``r = (φ̇, ψ̇)``: ``(ω, J_ψ, ∂T/∂ψ, ∂p_ψ/∂a, ∂p_ψ/∂r)``."""
    a, r = ca.SX.sym("a", 2), ca.SX.sym("r", 2)
    A = xp.symbols(a)
    R = _matrix(stroke_rotation(A[0], A[1]))
    Rdot = ca.reshape(ca.jtimes(ca.vec(R), a, r), 3, 3)
    omega = _vee(R.T @ Rdot)
    T = 0.5 * omega.T @ _matrix(inertia_W) @ omega
    p_psi = ca.gradient(T, r)[1]
    out = [omega, ca.jacobian(omega, r)[:, 1], ca.gradient(T, a)[1],
           ca.gradient(p_psi, a), ca.gradient(p_psi, r)]  # fmt: skip
    return a, r, out


def _build(system, jit: bool) -> OdeEquations:
    t_start = time.perf_counter()
    params, p, twin = symbolic_model(system)
    if getattr(twin, "twists", ()):
        t, y, ydot, outputs = _twisting(twin, system.n_aero_states)
    else:
        t, y, ydot, outputs = _rigid(twin, system.n_aero_states)
    # one node per repeated subexpression (the root moment enters the wing and the servo)
    ydot = ca.cse(ydot)
    return OdeEquations(t=t, y=y, p=p, ydot=ydot, state_names=tuple(system.state_names),
                        parameter_names=params.names, outputs=outputs, jit=jit,
                        build_seconds=time.perf_counter() - t_start)  # fmt: skip


def _rigid(twin, n_aero: int):
    """``(t, y, ẏ, outputs)`` of rigid wings pitching at their roots."""
    n = twin.n_wings
    t, y = ca.SX.sym("t"), ca.SX.sym("y", 4 * n + n_aero)
    Y = xp.symbols(y)
    Z = twin._aero_split(Y)  # each wing's inflow states (None for a quasi-steady model)
    phi, phid, phidd = (xp.to_sx(v) for v in twin.stroke.angle(xp.Sym(t)))

    m_root, _, _ = twin.root_moments(Y)
    thetadd = xp.to_sx(twin.servo_accelerations(Y))
    psidd, zdot = [], []
    for i, wing in enumerate(twin.wings):
        psi, psid = y[i], y[2 * n + i]
        a, r, terms = _pitch_terms(wing.inertia_W)
        ang, rates = ca.vertcat(phi, psi), ca.vertcat(phid, psid)
        omega, j_psi, dT_dpsi, dp_da, dp_dr = ca.substitute(terms, [a, r], [ang, rates])
        q_psi = xp.to_sx(m_root[i])
        if wing.aero is not None:
            ai = xp.from_sx(ang, (2,))
            ri = xp.from_sx(rates, (2,))
            R = np.asarray(stroke_rotation(ai[0], ai[1]), dtype=object)
            motion = WingMotion(ai[0], ai[1], ri[0], ri[1], xp.from_sx(omega, (3,)), R)
            if Z[i] is None:
                _, moment_W = wing.aero.loads(motion)
            else:
                _, moment_W = wing.aero.loads(motion, Z[i])
                zdot.append(xp.to_sx(wing.aero.state_rate(motion, Z[i])))
            q_psi = q_psi + ca.dot(xp.to_sx(moment_W), j_psi)
        num = q_psi + dT_dpsi - ca.dot(dp_da, rates) - dp_dr[0] * phidd
        psidd.append(num / dp_dr[1])

    ydot = ca.vertcat(y[2 * n : 4 * n], *psidd, thetadd, *zdot)
    return t, y, ydot, _outputs(twin, Y)


def _outputs(twin, Y) -> dict:
    m_root, chi, _ = twin.root_moments(Y)
    return {
        "root_moment": xp.to_sx(m_root),
        "shaft_twist": xp.to_sx(chi),
        "servo_torque": xp.to_sx(twin.servo_torques(Y)),
    }


def _twisting(twin, n_aero: int):
    """``(t, y, ẏ, outputs)`` of wings twisting along their span
    (:class:`~wingbeat.dynamics.twisting_wing.TwistingStrokeSystem`): each wing's
    ``M q̈ = F`` from :meth:`~wingbeat.dynamics.twisting_wing.TwistingStrokeSystem.wing_equations`,
    solved by Cholesky (``M`` is symmetric positive definite)."""
    nq = twin._n_q
    t, y = ca.SX.sym("t"), ca.SX.sym("y", 2 * nq + n_aero)
    Y, tt = xp.symbols(y), xp.Sym(t)
    qdd = [spd_solve(_matrix(M), xp.to_sx(F)) for M, F in twin.wing_equations(tt, Y)]
    zdot = []
    _, phid, _ = twin.stroke.angle(tt)
    for wing, tw, (q, qd), z in zip(twin.wings, twin.twists, twin._wing_coordinates(Y),
                                    twin._aero_split(Y), strict=True):  # fmt: skip
        if z is not None:
            _, w_k = tw.strip_motion(q, qd, None, phid)
            zdot.append(xp.to_sx(wing.aero.state_rate_from_omega(w_k, z)))
    acc = [ca.vertcat(*[a[0] for a in qdd]), xp.to_sx(twin.servo_accelerations(Y))]
    acc += [a[1:] for a in qdd]
    ydot = ca.vertcat(y[nq : 2 * nq], *acc, *zdot)
    return t, y, ydot, _outputs(twin, Y)
