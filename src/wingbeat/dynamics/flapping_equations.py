"""A :class:`~wingbeat.dynamics.flapping.FlappingSystem`'s equations of motion in CasADi SX.

The same model as the system's own methods (docs/models.md), assembled from its
components' equations (written with :mod:`wingbeat.xp`) with every number of the
system a parameter (:mod:`wingbeat.engine.tree`):

- wing angles ``a = (φ_i, ψ_i)(q)`` from the transmission's kinematics; their rates
  ``ȧ = (∂a/∂q) q̇``;
- each wing's angular velocity ``ω_W = vee(R_SWᵀ Ṙ_SW)``, ``Ṙ_SW = (∂R_SW/∂q) q̇`` by AD
  of its orientation map (:func:`~wingbeat.dynamics.wing_kinematics.stroke_rotation`);
- ``T = Σ ½ ω_Wᵀ I_W ω_W`` (+ the actuators' and the transmission's own inertia),
  ``V = ½ Σ κ_j θ_j² + ½ Σ κ_h (ψ − ψ₀)² + Σ V_act(x_k)``;
- ``Q = Σ F_k (∂x_k/∂q) + Σ (∂ω_W/∂q̇)ᵀ M_aero,W`` (virtual work of the actuator
  forces and of the aerodynamic moments about the W origins);
- ``M = ∂²T/∂q̇²`` and ``bias = (∂²T/∂q̇∂q) q̇ − ∂T/∂q + ∂V/∂q`` by CasADi's AD of ``T``
  and ``V``; ``M q̈ = Q − bias`` solved by a symbolic Cholesky factorisation; holonomic
  constraints ``g(q) = 0`` with Baumgarte stabilisation by the Schur complement
  (:func:`~wingbeat.engine.linalg.constrained_solve`).

:func:`flapping_equations` builds them once per structure
(:func:`~wingbeat.engine.tree.structure_key`); a system of the same structure with other
numbers reuses them with its own parameter vector (:func:`flapping_parameters`).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from wingbeat import xp
from wingbeat.aero.motion import WingMotion
from wingbeat.dynamics.wing_kinematics import MIRROR_Y, R_BS_RIGHT, stroke_rotation
from wingbeat.engine.linalg import constrained_solve, spd_solve
from wingbeat.engine.ode import OdeEquations
from wingbeat.engine.tree import parameters, structure_key, symbolic_model

__all__ = ["NotPorted", "flapping_equations", "flapping_parameters"]


class NotPorted(NotImplementedError):
    """The system has a part whose equations the CasADi engine does not build yet."""


_CACHE: dict = {}


def _matrix(a) -> ca.SX:
    """A 2-D object (or float) array as an SX matrix of the same shape."""
    a = np.asarray(a, dtype=object)
    rows = [ca.horzcat(*[xp.to_sx(v) for v in row]) for row in a]
    return ca.vertcat(*rows)


def _vee(S: ca.SX) -> ca.SX:
    return ca.vertcat(S[2, 1], S[0, 2], S[1, 0])


def _ported_classes() -> set:
    """The component classes whose equations are written with :mod:`wingbeat.xp` and
    checked against the JAX systems (tests/unit/test_engine*.py). A port adds its
    classes here when its test passes."""
    from wingbeat.actuators.piezo import LinearPiezoActuator
    from wingbeat.aero.correlated import CorrelatedStrokeAero
    from wingbeat.aero.passive import LumpedPassiveAero
    from wingbeat.dynamics.flapping import (
        ConstantVoltage,
        DragParityKinematics,
        FlappingSystem,
        SinusoidalVoltage,
        StrokeLock,
    )
    from wingbeat.dynamics.hybrid import HybridKinematics
    from wingbeat.dynamics.mfi_thorax import ThoraxKinematics

    return {FlappingSystem, DragParityKinematics, StrokeLock, LumpedPassiveAero,
            HybridKinematics, CorrelatedStrokeAero,  # hybrid-actuator: test_engine_hybrid
            ThoraxKinematics,  # mfi-thorax: test_engine_mfi
            LinearPiezoActuator, SinusoidalVoltage, ConstantVoltage}  # fmt: skip


def _check_ported(system) -> None:
    ported = _ported_classes()
    parts = [system, system.kinematics, system.constraint, *system.actuators, *system.drives,
             *(w.aero for w in system.wings)]  # fmt: skip
    for part in parts:
        if part is not None and type(part) not in ported:
            raise NotPorted(f"{type(part).__name__} (its equations are not written for the "
                            "CasADi engine yet)")  # fmt: skip
    if system.n_aero_states:
        raise NotPorted("aerodynamic models with internal states (Peters inflow)")
    if system.has_added_mass:
        raise NotPorted("added mass")


def flapping_parameters(system) -> np.ndarray:
    """The system's parameter vector [SI], in the order its equations take it."""
    return parameters(system).values


def flapping_equations(system, jit: bool = False) -> OdeEquations:
    """The equations of ``system``'s structure (built on first use, then reused).

    Parameters
    ----------
    system : FlappingSystem
    jit : compile the functions to C (:class:`~wingbeat.engine.ode.OdeEquations`)

    Raises
    ------
    NotPorted
        For a part the engine does not build yet (internal aerodynamic states, added mass).
    """
    _check_ported(system)
    key = (structure_key(system), bool(jit))
    if key not in _CACHE:
        _CACHE[key] = _build(system, jit)
    return _CACHE[key]


def _build(system, jit: bool) -> OdeEquations:
    t_start = time.perf_counter()
    params, p, twin = symbolic_model(system)
    n = len(system.coordinate_names)
    q, qd, t = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("t")
    Q = xp.symbols(q)
    K = twin.kinematics
    n_w = len(twin.wings)

    # wing angles and rates
    angles = np.asarray(K.wing_angles(Q), dtype=object).reshape(n_w, 2)
    a = xp.to_sx(angles)
    ad = ca.jtimes(a, q, qd)
    omegas, T = [], 0
    for i, wing in enumerate(twin.wings):
        R = _matrix(stroke_rotation(angles[i, 0], angles[i, 1]))
        Rdot = ca.reshape(ca.jtimes(ca.vec(R), q, qd), 3, 3)
        omega = _vee(R.T @ Rdot)
        omegas.append(omega)
        T = T + 0.5 * omega.T @ _matrix(wing.inertia_W) @ omega

    # actuators: deflections, their rates, inertia, forces
    x = xp.to_sx(K.actuator_deflections(Q))
    xd = ca.jtimes(x, q, qd)
    X, XD = xp.from_sx(x, (x.numel(),)), xp.from_sx(xd, (xd.numel(),))
    for k, act in enumerate(twin.actuators):
        if getattr(act, "has_inertia", False):
            T = T + xp.to_sx(act.kinetic_energy(X[k], XD[k]))
    J_in = K.input_inertia()
    if J_in is not None:
        T = T + 0.5 * ca.sum1(xp.to_sx(J_in) * xd**2)

    # potential
    theta = xp.to_sx(K.flexure_deflections(Q))
    V = 0.5 * ca.sum1(xp.to_sx(twin.flexure_stiffness) * theta**2) if theta.numel() else 0
    for i, wing in enumerate(twin.wings):
        V = (
            V
            + 0.5
            * xp.to_sx(wing.hinge_stiffness)
            * (a[2 * i + 1] - xp.to_sx(wing.hinge_rest_angle)) ** 2
        )
    for k, act in enumerate(twin.actuators):
        V = V + xp.to_sx(act.potential(X[k]))

    # generalised forces: actuators along their paths, aerodynamic moments through ω_W
    tt = xp.Sym(t)
    forces = ca.vertcat(*[
        xp.to_sx(act.generalized_force(drive(tt), X[k], XD[k]))
        for k, (act, drive) in enumerate(zip(twin.actuators, twin.drives, strict=True))
    ])  # fmt: skip
    Qgen = ca.jacobian(x, q).T @ forces
    aero_W = {}  # wing -> (force_W, moment_W) SX, for the outputs
    for i, wing in enumerate(twin.wings):
        if wing.aero is None:
            continue
        ai, adi = angles[i], xp.from_sx(ad[2 * i : 2 * i + 2], (2,))
        R = np.asarray(stroke_rotation(ai[0], ai[1]), dtype=object)
        motion = WingMotion(ai[0], ai[1], adi[0], adi[1], xp.from_sx(omegas[i], (3,)), R)
        force_W, moment_W = wing.aero.loads(motion)
        aero_W[i] = (xp.to_sx(force_W), xp.to_sx(moment_W))
        Qgen = Qgen + ca.jacobian(omegas[i], qd).T @ xp.to_sx(moment_W)

    # Lagrange's equations
    M = ca.hessian(T, qd)[0]
    dT_dqd = ca.gradient(T, qd)
    bias = ca.jtimes(dT_dqd, q, qd) - ca.gradient(T, q) + ca.gradient(V, q)
    rhs = Qgen - bias
    if twin.constraint is None:
        qdd = spd_solve(M, rhs)
        lam = ca.SX(0, 1)
    else:
        g = xp.to_sx(twin.constraint(Q))
        G = ca.jacobian(g, q)
        gd = G @ qd
        beta = xp.to_sx(twin.baumgarte)
        gamma = -ca.jtimes(gd, q, qd) - 2 * beta * gd - beta**2 * g
        qdd, lam = constrained_solve(M, G, rhs, gamma)

    y = ca.vertcat(q, qd)
    ydot = ca.vertcat(qd, qdd)
    names = system.state_names
    outputs = {"multiplier": lam, "kinetic_energy": T, "potential_energy": V,
               "wing_angles": a, "actuator_forces": forces}  # fmt: skip
    outputs.update(_body_loads(system, twin, angles, omegas, aero_W, q, qd, y, ydot))
    eq = OdeEquations(t=t, y=y, p=p, ydot=ydot, state_names=tuple(names),
                      parameter_names=params.names, outputs=outputs, jit=jit,
                      build_seconds=time.perf_counter() - t_start)  # fmt: skip
    return eq


def _body_loads(system, twin, angles, omegas, aero_W, q, qd, y, ydot) -> dict:
    """The loads of the wings on the airframe as outputs (body axes B), each (n_wings · 3,)
    row-major: ``force_B``, ``torque_B`` (aerodynamic + inertial reaction ``−m a_cm`` and
    ``−dH/dt``, ``H = R_SW I_W ω_W`` about the wing-frame origin), ``aero_force_B`` and
    ``aero_torque_B`` — as :meth:`FlappingSystem.body_loads`, left wings mirrored."""
    right, mirror = ca.DM(R_BS_RIGHT), ca.DM(MIRROR_Y)
    out = {k: [] for k in ("force_B", "torque_B", "aero_force_B", "aero_torque_B")}
    for i, wing in enumerate(twin.wings):
        R = _matrix(stroke_rotation(angles[i, 0], angles[i, 1]))
        h = R @ (_matrix(wing.inertia_W) @ omegas[i])
        h_dot = ca.jtimes(h, y, ydot)
        v_cm = ca.jtimes(R @ xp.to_sx(wing.center_W), q, qd)
        a_cm = ca.jtimes(v_cm, y, ydot)
        f_W, m_W = aero_W.get(i, (ca.SX.zeros(3), ca.SX.zeros(3)))
        aero_f, aero_m = R @ f_W, R @ m_W
        loads_S = {"force_B": (aero_f - xp.to_sx(wing.mass) * a_cm, False),
                   "torque_B": (aero_m - h_dot, True), "aero_force_B": (aero_f, False),
                   "aero_torque_B": (aero_m, True)}  # fmt: skip
        for key, (v, pseudo) in loads_S.items():
            vb = right @ v
            if system.sides[i] < 0:
                vb = mirror @ vb * (-1.0 if pseudo else 1.0)
            out[key].append(vb)
    return {k: ca.vertcat(*v) for k, v in out.items()}
