"""A :class:`~wingbeat.dynamics.crank_drive.CrankDrive`'s equations of motion in CasADi SX.

The same model as :meth:`CrankDrive.vector_field` (docs/models.md), assembled from the
drive's own methods (written with :mod:`wingbeat.xp`) with every number of the drive a
parameter (:mod:`wingbeat.engine.tree`):

- ``T(θ, θ̇) = ½ (N_g² J_m + J_c) θ̇² + n_w ½ I_w (∂φ/∂θ θ̇)²``
  (:meth:`CrankDrive.kinetic_energy`, the crank-slider's ∂φ/∂θ written out);
- ``Q(θ, θ̇) = N_g (k_m i − B_m N_g θ̇) − n_w τ_aero(φ̇) ∂φ/∂θ``
  (:meth:`CrankDrive.generalized_force`, the stroke-torque aerodynamics);
- ``D = ∂²T/∂θ̇²``, ``bias = (∂²T/∂θ̇∂θ) θ̇ − ∂T/∂θ`` by CasADi's AD of ``T``, and
  ``θ̈ = (Q − bias) / D`` (the one-coordinate case of
  :func:`~wingbeat.dynamics.lagrange.accelerations`).

State ``y = (θ, θ̇)`` [rad, rad/s]; time does not appear (a constant supply: the system
is autonomous, its periodic orbit advances θ by 2π, :data:`SHIFT`). The outputs are
those of :meth:`CrankDrive.outputs` plus ``phi_ddot`` [rad/s²], ``electrical_power``
``v i`` [W], ``aero_power`` (both wings' ``n_w τ_aero φ̇``) [W] and ``kinetic_energy``
[J].

:func:`crank_equations` builds them once per structure
(:func:`~wingbeat.engine.tree.structure_key`); a drive of the same structure with other
numbers reuses them with its own parameter vector (:func:`crank_parameters`).
:func:`crank_angle_equations` gives the same equations with the crank angle as the
independent variable (``z = (t, θ̇)``, ``dz/dθ = (1/θ̇, θ̈/θ̇)``), to sample an orbit
uniformly in crank angle as :mod:`wingbeat.analysis.crank_orbit` does.
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from wingbeat import xp
from wingbeat.engine.ode import OdeEquations
from wingbeat.engine.tree import parameters, structure_key, symbolic_model

__all__ = [
    "SHIFT",
    "crank_angle_equations",
    "crank_equations",
    "crank_initial_state",
    "crank_parameters",
    "crank_period_guess",
]

SHIFT = np.array([2.0 * math.pi, 0.0])
"""``y(T) − y(0)`` of a crank drive's periodic orbit: one crank turn [rad, rad/s]."""

_CACHE: dict = {}


def crank_parameters(system) -> np.ndarray:
    """The drive's parameter vector [SI], in the order its equations take it."""
    return parameters(system).values


def crank_initial_state(system) -> np.ndarray:
    """``(θ, θ̇) = (0, no-load speed / N_g)`` [rad, rad/s], the start of
    :meth:`CrankDrive.initial_state`, as numbers."""
    speed = float(system.motor.no_load_speed(system.voltage)) / float(system.gear_ratio)
    return np.array([0.0, speed])


def crank_period_guess(system) -> float:
    """One crank turn at the no-load speed [s] (:meth:`CrankDrive.period_guess`)."""
    return 2.0 * math.pi / float(crank_initial_state(system)[1])


def crank_equations(system, jit: bool = False) -> OdeEquations:
    """The equations of ``system``'s structure (built on first use, then reused).

    Parameters
    ----------
    system : CrankDrive
    jit : compile the functions to C (:class:`~wingbeat.engine.ode.OdeEquations`)
    """
    key = ("time", structure_key(system), bool(jit))
    if key not in _CACHE:
        _CACHE[key] = _build(system, jit)
    return _CACHE[key]


def crank_angle_equations(system, jit: bool = False) -> OdeEquations:
    """The same equations with the crank angle θ [rad] as the independent variable.

    State ``z = (t, θ̇)`` [s, rad/s], ``dz/dθ = (1/θ̇, θ̈/θ̇)`` (valid while the crank turns
    forward, θ̇ > 0); the :class:`~wingbeat.engine.ode.OdeEquations` "time" is θ, so
    :func:`~wingbeat.engine.solve.simulate` over ``2π`` samples one turn uniformly in
    crank angle. Outputs: those of :func:`crank_equations` at ``(θ, θ̇)``.
    """
    key = ("angle", structure_key(system), bool(jit))
    if key not in _CACHE:
        eq = crank_equations(system, jit)
        t0 = time.perf_counter()
        th, z = ca.SX.sym("theta"), ca.SX.sym("z", 2)  # θ and (t, θ̇)
        old, new = ca.vertcat(eq.t, eq.y), ca.vertcat(z[0], th, z[1])
        acc = ca.substitute(eq.ydot[1], old, new)
        dz = ca.vertcat(1.0 / z[1], acc / z[1])
        outputs = {k: ca.substitute(v, old, new) for k, v in eq.outputs.items()}
        _CACHE[key] = OdeEquations(
            t=th, y=z, p=eq.p, ydot=dz, state_names=("time", "theta_dot"),
            parameter_names=eq.parameter_names, outputs=outputs, jit=jit,
            build_seconds=eq.build_seconds + time.perf_counter() - t0,
        )  # fmt: skip
    return _CACHE[key]


def _build(system, jit: bool) -> OdeEquations:
    t_start = time.perf_counter()
    params, p, twin = symbolic_model(system)
    t, theta, w = ca.SX.sym("t"), ca.SX.sym("theta"), ca.SX.sym("theta_dot")
    TH, W = xp.Sym(theta), xp.Sym(w)

    T = xp.to_sx(twin.kinetic_energy(TH, W))
    Q = xp.to_sx(twin.generalized_force(TH, W))
    D = ca.hessian(T, w)[0]
    bias = ca.jtimes(ca.gradient(T, w), theta, w) - ca.gradient(T, theta)
    acc = (Q - bias) / D

    y = ca.vertcat(theta, w)
    ydot = ca.vertcat(w, acc)
    out = {k: xp.to_sx(v) for k, v in twin.outputs(xp.Sym(t), xp.stack([TH, W])).items()}
    out["phi_ddot"] = ca.jtimes(out["phi_dot"], y, ydot)
    out["electrical_power"] = xp.to_sx(twin.voltage * twin.current(W))
    out["aero_power"] = xp.to_sx(twin.n_wings * twin.aero_torque(TH, W) * twin.wing_rate(TH, W))
    out["kinetic_energy"] = T
    return OdeEquations(t=t, y=y, p=p, ydot=ydot, state_names=tuple(system.state_names),
                        parameter_names=params.names, outputs=out, jit=jit,
                        build_seconds=time.perf_counter() - t_start)  # fmt: skip
