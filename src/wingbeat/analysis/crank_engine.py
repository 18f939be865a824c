"""A :class:`~wingbeat.dynamics.crank_drive.CrankDrive`'s transient and steady cycle on the
CasADi engine (CVODES), with the results of :mod:`wingbeat.analysis.crank_orbit`.

The same two solvers as :mod:`wingbeat.analysis.crank_orbit` (issue 37: the JAX ones stay
there for the sensitivity studies and the batched sweeps), on the drive's CasADi
equations (:mod:`wingbeat.dynamics.crank_equations`), returning the same result classes
with the same fields, so the reports read them unchanged:

- :func:`engine_simulate` — the time-domain integration from an initial state
  (:func:`wingbeat.engine.simulate` on ``(θ, θ̇)``), a
  :class:`~wingbeat.analysis.crank_orbit.Trajectory`;
- :func:`engine_steady_state` — the steady cycle at constant voltage, a
  :class:`~wingbeat.analysis.crank_orbit.PeriodicOrbit`. As the JAX solver does, a few
  crank turns of transient in the crank-angle domain (the return map
  ``θ̇(0) → θ̇(2π)`` of ``dz/dθ = (1/θ̇, θ̈/θ̇)``, ``z = (t, θ̇)``) from the motor's
  no-load speed give the start at the section θ = 0 and the period guess; the cycle is then
  solved by the engine's autonomous shooting
  (:func:`wingbeat.engine.orbit.periodic_orbit`: Newton on ``(θ₀, θ̇₀, T)``, the section
  θ = 0 as phase condition, shift ``(2π, 0)``), whose non-trivial Floquet multiplier is
  Liouville's ``exp ∮ ∂θ̈/∂θ̇ dt`` (accurate however small it is). One crank turn in
  the crank angle from ``(t, θ̇) = (0, θ̇₀)`` then samples the cycle uniformly in crank
  angle, and the drive's outputs at those samples are the signals. Given the cycle of a
  neighbouring operating point of the same drive (``warm_from``, same motor), the start
  is that cycle's, scaled by the ratio of the two no-load speeds, followed by one turn of
  the return map (instead of the cold start's few); if Newton fails from there, the cold
  start is tried.

Failures (a crank that cannot turn forward, CVODES stopping, Newton not converging, a
multiplier that cannot be integrated) are results with ``success = False`` and the
reason, never exceptions. Nothing here runs JAX: a drive whose numbers are JAX arrays
is read through :func:`wingbeat.engine.tree.parameters` (numbers only), and its own
methods are called on :func:`~wingbeat.engine.tree.symbolic_twin` of those numbers.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from wingbeat.analysis.crank_orbit import PeriodicOrbit, Trajectory
from wingbeat.analysis.results import COMPLETED, CONVERGED
from wingbeat.dynamics.crank_drive import CrankDrive
from wingbeat.dynamics.crank_equations import (
    SHIFT,
    crank_angle_equations,
    crank_equations,
)
from wingbeat.engine import IntegratorSettings, simulate
from wingbeat.engine.orbit import periodic_orbit
from wingbeat.engine.tree import parameters, symbolic_twin
from wingbeat.errors import WingbeatError

__all__ = ["ATOL", "RTOL", "engine_simulate", "engine_steady_state", "is_engine_crank_drive"]

RTOL = 1e-10
"""CVODES's relative tolerance here [-]. The JAX solvers integrate at the paper's 1e-9
with Tsit5; CVODES's Adams method at 1e-9 leaves a global error about ten times larger
(measured at six points of the apparatus's gear study against rtol 1e-12: period up to
1.1e-8 and Floquet multiplier 5.5e-8, where the JAX study's are 1.2e-9 and 1.1e-8 over
the whole grid), at 1e-10 about Tsit5's at 1e-9 or less (3.8e-10 and 5.6e-9), and a
cycle costs about the same (the orbit solver's fixed passes dominate)."""
ATOL = 1e-12
"""CVODES's absolute tolerance [s, rad, rad/s]: below ``RTOL`` times the smallest state that
matters (the time of a turn, ~0.1 s, in the crank-angle equations)."""

#: the drive's outputs that :class:`PeriodicOrbit` carries (its field names on the right)
_ORBIT_SIGNALS = {
    "phi": "phi", "phi_dot": "phi_dot", "phi_ddot": "phi_ddot", "current": "current",
    "motor_torque": "motor_torque", "motor_speed": "motor_speed",
    "aero_stroke_torque": "aero_torque",
}  # fmt: skip
_TRAJECTORY_SIGNALS = ("phi", "phi_dot", "phi_ddot", "current", "motor_torque", "motor_speed")
_STALLS = "crank stalls or integration fails within one turn (motor cannot drive the load)"
_NO_FORWARD = "no forward-turning cycle: the motor's no-load speed at this voltage is not positive"


def is_engine_crank_drive(model) -> bool:
    """True if the engine has ``model``'s equations: a :class:`CrankDrive` (a
    :class:`~wingbeat.dynamics.flapping.FlappingSystem` with a crank goes through JAX)."""
    return isinstance(model, CrankDrive)


@dataclasses.dataclass(frozen=True)
class _Point:
    """The numbers of one drive the solvers need: parameter vector [SI], voltage [V],
    gear ratio [-] and the crank's no-load speed [rad/s]."""

    p: np.ndarray
    voltage: float
    gear_ratio: float
    no_load_speed: float


def _point(model: CrankDrive) -> _Point:
    p = parameters(model).values
    drive = symbolic_twin(model, p)  # the same drive with numpy floats for its numbers
    v, g = float(drive.voltage), float(drive.gear_ratio)
    return _Point(p, v, g, float(drive.motor.no_load_speed(v)) / g)


def _outputs(eq, names, t, y, p) -> dict:
    """The named outputs of ``eq`` at the samples ``t`` (n,), ``y`` (n, m) [SI]."""
    n = len(t)
    values = eq.output_function(tuple(names)).map(n)(np.asarray(t), np.asarray(y).T, p)
    values = values if isinstance(values, tuple | list) else (values,)
    return {k: np.asarray(v, dtype=float).ravel() for k, v in zip(names, values, strict=True)}


# ----------------------------------------------------------------------------------------
# time domain
# ----------------------------------------------------------------------------------------
def engine_simulate(
    model: CrankDrive,
    t_end: float,
    theta0: float = 0.0,
    theta_dot0: float = 0.0,
    n_samples: int = 2001,
    rtol: float = RTOL,
    atol: float = ATOL,
) -> Trajectory:
    """Integrate the crank drive from ``(theta0, theta_dot0)`` over ``[0, t_end]`` on CVODES
    (the arguments and the result of :func:`wingbeat.analysis.crank_orbit.simulate`).

    Parameters
    ----------
    model : CrankDrive
    t_end : final time [s], > 0
    theta0, theta_dot0 : initial crank angle [rad] and rate [rad/s] (default: at rest)
    n_samples : output samples, uniform in time
    rtol, atol : CVODES tolerances [-, rad and rad/s] (:data:`RTOL`, :data:`ATOL`)

    Returns
    -------
    Trajectory
        With ``success=False`` and CVODES's reason if the integration failed.
    """
    if not (np.isfinite(t_end) and t_end > 0):
        raise WingbeatError(f"t_end must be a positive finite time in s, got {t_end!r}")
    pt = _point(model)
    eq = crank_equations(model)
    settings = IntegratorSettings(rtol=float(rtol), atol=float(atol))
    tr = simulate(eq, [float(theta0), float(theta_dot0)], float(t_end), pt.p,
                  n_samples=int(n_samples), settings=settings)  # fmt: skip
    if tr.success:
        sig = _outputs(eq, _TRAJECTORY_SIGNALS, tr.time, tr.state, pt.p)
    else:
        sig = {k: np.full(tr.time.shape, np.nan) for k in _TRAJECTORY_SIGNALS}
    return Trajectory(
        time=tr.time, theta=tr.state[:, 0], theta_dot=tr.state[:, 1], success=tr.success,
        message=COMPLETED if tr.success else tr.message, voltage=pt.voltage,
        gear_ratio=pt.gear_ratio, **sig,
    )  # fmt: skip


# ----------------------------------------------------------------------------------------
# the steady cycle
# ----------------------------------------------------------------------------------------
def _turns(ea, pt: _Point, w: float, turns: int, settings):
    """θ̇ at θ = 0 after ``turns`` (≥ 1) crank turns from θ̇ = ``w`` there (the return map),
    and the time of the last turn [rad/s, s]; None if a turn fails (the crank stalls)."""
    turn_time = float("nan")
    for _ in range(max(int(turns), 1)):
        tr = simulate(ea, [0.0, w], 2.0 * math.pi, pt.p, n_samples=2, settings=settings)
        if not tr.success or not tr.state[-1, 1] > 0 or not tr.state[-1, 0] > 0:
            return None
        w, turn_time = float(tr.state[-1, 1]), float(tr.state[-1, 0])
    return w, turn_time


def _shoot(eq, pt: _Point, w, period, n_newton, settings):
    """The engine's orbit through the section θ = 0 from ``(0, w)`` with ``period`` [s]."""
    return periodic_orbit(eq, period, pt.p, [0.0, w], shift=SHIFT, phase_index=0,
                          transient_periods=0, n_samples=2, settings=settings,
                          newton_steps=int(n_newton))  # fmt: skip


def _failed(pt: _Point, n: int, msg: str, residual=float("nan"), iterations=0,
            mu=float("nan")) -> PeriodicOrbit:  # fmt: skip
    nan = np.full(n, np.nan)
    return PeriodicOrbit(
        success=False, message=msg, period=float("nan"), residual=float(residual),
        iterations=int(iterations), floquet_multiplier=float(mu),
        crank_angle=np.linspace(0.0, 2.0 * math.pi, n), time=nan, theta_dot=nan,
        **{field: nan for field in _ORBIT_SIGNALS.values()},
        voltage=pt.voltage, gear_ratio=pt.gear_ratio,
    )  # fmt: skip


def engine_steady_state(
    model: CrankDrive,
    n_samples: int = 721,
    rtol: float = RTOL,
    atol: float = ATOL,
    warm_turns: int = 3,
    max_newton: int = 40,
    warm_from: PeriodicOrbit | None = None,
) -> PeriodicOrbit:
    """Periodic steady state of a crank drive at constant voltage, on CVODES (the result of
    :func:`wingbeat.analysis.crank_orbit.crank_steady_state`, with the section θ₀ = 0).

    Parameters
    ----------
    model : CrankDrive
    n_samples : samples of the returned cycle, uniform in crank angle over one turn
    rtol, atol : CVODES tolerances [-, SI of the state] (:data:`RTOL`, :data:`ATOL`); Newton
        stops at ``1000 rtol`` on the scaled residual and takes one more step
        (:func:`~wingbeat.engine.orbit.periodic_orbit`)
    warm_turns : crank turns of transient (the return map) before Newton, from the motor's
        no-load speed (a warm start takes one turn from its scaled start instead)
    max_newton : Newton step limit
    warm_from : the converged cycle of a neighbouring operating point of the same drive
        (another voltage or gear ratio, the same motor), or None (a cold start)

    Returns
    -------
    PeriodicOrbit
        ``floquet_multiplier`` is Liouville's (the product of the non-trivial multipliers,
        here the one); ``iterations`` counts the Newton steps of the successful solve;
        ``success=False`` with the reason if there is no forward-turning cycle or a solver
        fails (no exception is raised for numerical failure).
    """
    n = int(n_samples)
    if n < 2:
        raise WingbeatError(f"n_samples must be at least 2, got {n_samples!r}")
    pt = _point(model)
    if not pt.no_load_speed > 0:
        # no forward-turning cycle can exist: fail at once instead of integrating 1/θ̇ = ∞
        return _failed(pt, n, _NO_FORWARD)
    eq, ea = crank_equations(model), crank_angle_equations(model)
    settings = IntegratorSettings(rtol=float(rtol), atol=float(atol))

    o = None
    if warm_from is not None and warm_from.success:
        # the neighbour's rate at θ = 0 scaled by the ratio of the no-load speeds (a DC
        # motor's is proportional to its voltage), then one turn of the return map
        ratio = np.float64(pt.voltage * warm_from.gear_ratio)
        scale = ratio / np.float64(warm_from.voltage * pt.gear_ratio) if ratio > 0 else 0.0
        start = None
        if np.isfinite(scale) and scale > 0:
            start = _turns(ea, pt, float(warm_from.theta_dot[0]) * scale, 1, settings)
        if start is not None:
            o = _shoot(eq, pt, start[0], start[1], max_newton, settings)
    if o is None or not o.success:  # cold: crank turns from the no-load speed
        start = _turns(ea, pt, pt.no_load_speed, warm_turns, settings)
        if start is None:
            return _failed(pt, n, _STALLS)
        o = _shoot(eq, pt, start[0], start[1], max_newton, settings)
    if not o.success:
        return _failed(pt, n, o.message, o.residual, o.iterations)
    w0, period, mu = float(o.state[0, 1]), float(o.period), o.liouville_multiplier
    if not (w0 > 0 and period > 0):
        return _failed(pt, n, f"shooting converged to a cycle that is not forward-turning "
                       f"(crank speed {w0:.3g} rad/s, period {period:.3g} s)",
                       o.residual, o.iterations, mu)  # fmt: skip
    if not np.isfinite(mu):
        return _failed(pt, n, "the Floquet-multiplier integration over the cycle failed",
                       o.residual, o.iterations)  # fmt: skip

    # one crank turn in the crank angle from the section: the samples
    tr = simulate(ea, [0.0, w0], 2.0 * math.pi, pt.p, n_samples=n, settings=settings)
    if not tr.success or not np.all(tr.state[:, 1] > 0):
        return _failed(pt, n, f"sampling the cycle in crank angle failed ({tr.message})",
                       o.residual, o.iterations, mu)  # fmt: skip
    theta = tr.time  # the angle equations' independent variable [rad]
    sig = _outputs(ea, tuple(_ORBIT_SIGNALS), theta, tr.state, pt.p)
    return PeriodicOrbit(
        success=True, message=CONVERGED, period=period, residual=float(o.residual),
        iterations=int(o.iterations), floquet_multiplier=float(mu), crank_angle=theta,
        time=tr.state[:, 0], theta_dot=tr.state[:, 1],
        **{field: sig[name] for name, field in _ORBIT_SIGNALS.items()},
        voltage=pt.voltage, gear_ratio=pt.gear_ratio,
    )  # fmt: skip
