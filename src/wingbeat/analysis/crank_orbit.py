"""Simulation and periodic steady state of a :class:`~wingbeat.dynamics.crank_drive.CrankDrive`.

Two solvers, both pure (the model is never modified) and both reporting failure
in the result instead of raising:

- :func:`simulate` — time-domain integration from an initial state (diffrax,
  Tsit5, the paper's tolerance 1e-9 by default).
- :func:`crank_steady_state` — the steady flapping cycle at constant voltage. The
  system is autonomous with unknown period and the crank advances 2π per cycle.
  A few crank turns of transient in the crank-angle domain (``dt/dθ = 1/θ̇``, the
  return map ``θ̇(θ0) → θ̇(θ0 + 2π)``) give the warm start and the period guess;
  the cycle itself is solved by wingbeat's general autonomous shooting,
  :func:`wingbeat.analysis.periodic.periodic_orbit` (Newton on (θ0, θ̇0, T) with the
  section θ = θ0 as phase condition and shift (2π, 0)). The non-trivial Floquet
  multiplier is det M = exp ∮ ∂θ̈/∂θ̇ dt (Liouville), which stays accurate when the
  cycle is much longer than the decay time. The cycle is sampled uniformly in crank
  angle.
- :func:`orbit_metrics` — the same steady state, traceable and ``vmap``-batchable
  (the gear-ratio study).
"""

from __future__ import annotations

from dataclasses import dataclass

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
import xarray as xr

from wingbeat.analysis.periodic import periodic_orbit_arrays
from wingbeat.analysis.results import COMPLETED, CONVERGED, Status
from wingbeat.dynamics.crank_drive import CrankDrive
from wingbeat.errors import WingbeatError
from wingbeat.programs import stored_jit

DEFAULT_TOL = 1e-9


# ----------------------------------------------------------------------------------------
# results
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Trajectory(Status):
    """Time history of a crank-drive simulation (SI units; arrays of shape (n,)).

    Attributes
    ----------
    time : [s]; theta : crank angle [rad]; theta_dot : [rad/s]; phi : flapping angle [rad];
    phi_dot : [rad/s]; phi_ddot : [rad/s²]; current : [A]; motor_torque : electromagnetic [N m];
    motor_speed : [rad/s]; success : bool; message : str; voltage : the motor voltage it was
    computed at [V]; gear_ratio : N_g it was computed with [-].
    """

    time: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    phi: np.ndarray
    phi_dot: np.ndarray
    phi_ddot: np.ndarray
    current: np.ndarray
    motor_torque: np.ndarray
    motor_speed: np.ndarray
    success: bool
    message: str
    voltage: float = float("nan")
    gear_ratio: float = float("nan")

    def to_xarray(self) -> xr.Dataset:
        """Dataset over ``time`` with SI variables and their units as attributes."""
        return _to_dataset(
            self,
            "time",
            _TRAJ_UNITS,
            {**self.status_attrs(), "voltage_V": self.voltage, "gear_ratio": self.gear_ratio},
        )


@dataclass(frozen=True)
class PeriodicOrbit(Status):
    """Steady flapping cycle of a crank drive, sampled uniformly in crank angle.

    Attributes
    ----------
    success : bool
        Newton converged to a forward-turning cycle.
    message : str
        Reason for failure, or "converged".
    period : float
        Flapping period [s] (one crank turn).
    residual : float
        Largest periodicity residual at the solution, scaled by (2π, θ̇0) [-].
    iterations : int
        Newton iterations.
    floquet_multiplier : float
        Non-trivial Floquet multiplier of the cycle [-] (|μ| < 1: stable).
    crank_angle, time, theta_dot, phi, phi_dot, phi_ddot, current, motor_torque, motor_speed,
    aero_torque : np.ndarray, shape (n,)
        Samples over one cycle [rad, s, rad/s, rad, rad/s, rad/s², A, N m, rad/s, N m].
    voltage : float
        The motor voltage the orbit was computed at [V] (the model's, not the design's).
    gear_ratio : float
        The gear ratio N_g it was computed with [-].
    """

    success: bool
    message: str
    period: float
    residual: float
    iterations: int
    floquet_multiplier: float
    crank_angle: np.ndarray
    time: np.ndarray
    theta_dot: np.ndarray
    phi: np.ndarray
    phi_dot: np.ndarray
    phi_ddot: np.ndarray
    current: np.ndarray
    motor_torque: np.ndarray
    motor_speed: np.ndarray
    aero_torque: np.ndarray
    voltage: float = float("nan")
    gear_ratio: float = float("nan")

    @property
    def stable(self) -> bool:
        """Whether the cycle is asymptotically stable (|μ| < 1)."""
        return bool(abs(self.floquet_multiplier) < 1.0)

    @property
    def frequency(self) -> float:
        """Flapping frequency 1/period [Hz]."""
        return 1.0 / self.period if self.success else float("nan")

    @property
    def stroke_amplitude(self) -> float:
        """Half of the peak-to-peak flapping angle [rad]."""
        return 0.5 * float(np.max(self.phi) - np.min(self.phi))

    @property
    def max_motor_torque(self) -> float:
        """Largest electromagnetic motor torque over the cycle [N m]."""
        return float(np.max(np.abs(self.motor_torque)))

    @property
    def max_motor_speed(self) -> float:
        """Largest motor speed over the cycle [rad/s]."""
        return float(np.max(np.abs(self.motor_speed)))

    @property
    def max_aero_torque(self) -> float:
        """Largest aerodynamic torque on one wing about its stroke axis [N m]."""
        return float(np.max(np.abs(self.aero_torque)))

    def max_root_moment(self, wing_inertia: float) -> float:
        """Largest root bending moment of one wing, aerodynamic plus inertial [N m].

        The distributed aerodynamic and inertial loads of a wing rotating about
        its root give the root moment ``τ_aero + I_w φ̈`` (``wing_inertia`` I_w
        about the stroke axis [kg m²]).
        """
        return float(np.max(np.abs(self.aero_torque + wing_inertia * self.phi_ddot)))

    def to_xarray(self) -> xr.Dataset:
        """Dataset over ``crank_angle`` with the orbit, period and solver report as attributes."""
        attrs = {
            **self.status_attrs(),
            "message": self.message,
            "period_s": self.period,
            "residual": self.residual,
            "iterations": self.iterations,
            "floquet_multiplier": self.floquet_multiplier,
            "voltage_V": self.voltage,
            "gear_ratio": self.gear_ratio,
        }
        return _to_dataset(self, "crank_angle", _ORBIT_UNITS, attrs)


_TRAJ_UNITS = {
    "theta": "rad",
    "theta_dot": "rad/s",
    "phi": "rad",
    "phi_dot": "rad/s",
    "phi_ddot": "rad/s^2",
    "current": "A",
    "motor_torque": "N m",
    "motor_speed": "rad/s",
}
_ORBIT_UNITS = {"time": "s", "aero_torque": "N m"} | {
    k: u for k, u in _TRAJ_UNITS.items() if k != "theta"
}


def _to_dataset(result, dim: str, units: dict, attrs: dict) -> xr.Dataset:
    coord = getattr(result, dim)
    data = {
        name: xr.Variable((dim,), np.asarray(getattr(result, name)), {"units": u})
        for name, u in units.items()
        if name != dim
    }
    ds = xr.Dataset(
        data, coords={dim: xr.Variable((dim,), coord, {"units": "s" if dim == "time" else "rad"})}
    )
    ds.attrs.update(attrs)
    return ds


def _inputs(model) -> dict:
    """The operating point a result was computed at (carried by the result)."""
    if isinstance(model, CrankDrive):
        return {"voltage": float(model.voltage), "gear_ratio": float(model.gear_ratio)}
    gear = getattr(model.actuators[0], "gear_ratio", float("nan"))
    return {"voltage": float(model.drives[0](0.0)), "gear_ratio": float(gear)}


def operating_point(model):
    """``where`` for :func:`equinox.tree_at`: the (gear ratio, voltage) leaves of a crank
    system — a :class:`CrankDrive`, or a :class:`~wingbeat.dynamics.flapping.FlappingSystem`
    whose first actuator is a geared motor and whose first drive a constant voltage."""
    if isinstance(model, CrankDrive):
        return lambda m: (m.gear_ratio, m.voltage)
    return lambda m: (m.actuators[0].gear_ratio, m.drives[0].voltage)


def _first(x):
    """The first wing's value of a per-wing output (scalars pass through)."""
    x = jnp.asarray(x)
    return x if x.ndim == 0 else x[0]


def _acc(model, theta, w):
    """Crank acceleration θ̈ [rad/s²] of a 1-DOF crank system (any with the system protocol)."""
    return model.vector_field(0.0, jnp.stack([theta, w]))[1]


def _angle_field(model):
    """Right-hand side in the crank angle: ``z = (t, θ̇)``, ``dz/dθ = (1/θ̇, θ̈/θ̇)``
    (valid while the crank turns forward)."""

    def field(theta, z, args=None):
        w = z[1]
        return jnp.stack([1.0 / w, _acc(model, theta, w) / w])

    return field


@stored_jit  # one compiled program, not a few hundred eager operations (3.4 s a run)
def _signals(model, theta, theta_dot):
    """Wing-0 and motor signals at crank angles ``theta`` and rates ``theta_dot`` (arrays)."""

    def one(th, w):
        y = jnp.stack([th, w])
        out = model.outputs(0.0, y)
        flow = model.vector_field(0.0, y)
        phi_ddot = jax.jvp(lambda yy: _first(model.outputs(0.0, yy)["phi_dot"]), (y,), (flow,))[1]
        sig = {
            k: _first(out[k]) for k in ("phi", "phi_dot", "current", "motor_torque", "motor_speed")
        }
        return sig | {"phi_ddot": phi_ddot, "aero_torque": _first(out["aero_stroke_torque"])}

    return jax.vmap(one)(jnp.asarray(theta, dtype=float), jnp.asarray(theta_dot, dtype=float))


# ----------------------------------------------------------------------------------------
# time domain
# ----------------------------------------------------------------------------------------
@stored_jit
def _simulate_arrays(model, y0, ts, rtol, atol):
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(model.vector_field),
        diffrax.Tsit5(),
        t0=ts[0],
        t1=ts[-1],
        dt0=None,
        y0=y0,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        max_steps=2_000_000,
        throw=False,
    )
    return sol.ys, sol.result == diffrax.RESULTS.successful


def simulate(
    model: CrankDrive,
    t_end: float,
    theta0: float = 0.0,
    theta_dot0: float = 0.0,
    n_samples: int = 2001,
    rtol: float = DEFAULT_TOL,
    atol: float = DEFAULT_TOL,
) -> Trajectory:
    """Integrate the crank drive from ``(theta0, theta_dot0)`` over ``[0, t_end]``.

    Parameters
    ----------
    model : CrankDrive
    t_end : float
        Final time [s], > 0.
    theta0, theta_dot0 : float
        Initial crank angle [rad] and rate [rad/s] (default: at rest).
    n_samples : int
        Number of output samples, uniform in time.
    rtol, atol : float
        Integrator tolerances (the paper used 1e-9 for both).

    Returns
    -------
    Trajectory
        With ``success=False`` and a message if the integrator failed.
    """
    if not (np.isfinite(t_end) and t_end > 0):
        raise WingbeatError(f"t_end must be a positive finite time in s, got {t_end!r}")
    ts = jnp.linspace(0.0, float(t_end), int(n_samples))
    ys, ok = _simulate_arrays(model, jnp.array([theta0, theta_dot0], dtype=float), ts, rtol, atol)
    ys = np.asarray(ys)
    theta, theta_dot = ys[:, 0], ys[:, 1]
    sig = {
        k: np.asarray(v) for k, v in _signals(model, theta, theta_dot).items() if k != "aero_torque"
    }
    ok = bool(ok)
    return Trajectory(
        time=np.asarray(ts),
        theta=theta,
        theta_dot=theta_dot,
        success=ok,
        message=COMPLETED if ok else "integration failed (step size or step count limit)",
        **sig,
        **_inputs(model),
    )


# ----------------------------------------------------------------------------------------
# periodic steady state in the crank-angle domain
# ----------------------------------------------------------------------------------------
def _turn(model, omega0, theta0, rtol, atol, saveat):
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(_angle_field(model)),
        diffrax.Tsit5(),
        t0=theta0,
        t1=theta0 + 2.0 * jnp.pi,
        dt0=None,
        y0=jnp.stack([jnp.zeros_like(omega0), omega0]),
        saveat=saveat,
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        max_steps=100_000,
        throw=False,
        adjoint=diffrax.DirectAdjoint(),
    )
    return sol


def _return_map(model, omega0, theta0, rtol, atol):
    """θ̇ after one crank turn and the time it took, from θ̇ = omega0 at θ0."""
    sol = _turn(model, omega0, theta0, rtol, atol, diffrax.SaveAt(t1=True))
    ok = sol.result == diffrax.RESULTS.successful
    return sol.ys[-1, 1], sol.ys[-1, 0], ok


def _warm_start(model, theta0, rtol, atol, warm_turns):
    """θ̇ at θ0 after ``warm_turns`` crank turns from no-load speed, and that turn's time."""
    omega_guess = model.initial_state()[1]

    def warm(_, w):
        w_next, _, _ = _return_map(model, w, theta0, rtol, atol)
        return jnp.where(jnp.isfinite(w_next) & (w_next > 0), w_next, w)

    omega = jax.lax.fori_loop(0, warm_turns, warm, omega_guess)
    _, turn_time, _ = _return_map(model, omega, theta0, rtol, atol)
    return omega, turn_time


_SHIFT = (2 * np.pi, 0.0)


def _general_orbit(model, theta0, rtol, atol, warm_turns, max_newton):
    """Warm start (crank-angle domain) + general autonomous shooting; traceable.

    Returns ``(omega0 [rad/s], period [s], residual, iterations, mu, ok)``.
    """
    omega_w, t_w = _warm_start(model, theta0, rtol, atol, warm_turns)
    y_ref = jnp.stack([jnp.asarray(theta0, dtype=float), omega_w])
    scale = jnp.stack([jnp.asarray(2 * np.pi), omega_w])
    _, ys, _, period, res, ok, iters = periodic_orbit_arrays(
        model, y_ref, t_w, scale, jnp.asarray(_SHIFT), 0, 2, rtol, atol, 100_000, max_newton
    )
    omega0 = ys[0, 1]
    mu, mu_ok = _liouville_multiplier(model, omega0, theta0, rtol, atol)
    ok = ok & mu_ok & jnp.isfinite(period) & (period > 0) & (omega0 > 0)
    return omega0, period, res, iters, mu, ok


def _liouville_multiplier(model, omega0, theta0, rtol, atol):
    """Non-trivial Floquet multiplier μ = det M = exp ∮ ∂θ̈/∂θ̇ dt (Liouville's formula).

    With the trivial multiplier 1, μ is the determinant of the 2 × 2 monodromy matrix,
    i.e. the exponential of the divergence of (θ̇, θ̈) integrated over the cycle (here in
    crank angle, dt = dθ/θ̇). This stays accurate when perturbations decay far faster
    than a cycle, where propagating tangents through the stiff solve does not (at
    0.01 V the tangent route gives |μ| ≈ 2e4 for a true e^−19000).
    """
    dacc = jax.grad(lambda th, w: _acc(model, th, w), argnums=1)

    def field(theta, z, args):
        w = z[1]
        return jnp.stack([1.0 / w, _acc(model, theta, w) / w, dacc(theta, w) / w])

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field), diffrax.Tsit5(), theta0, theta0 + 2.0 * jnp.pi, None,
        jnp.stack([jnp.zeros_like(omega0), omega0, jnp.zeros_like(omega0)]),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol), max_steps=100_000,
        throw=False,
    )  # fmt: skip
    ok = (sol.result == diffrax.RESULTS.successful) & jnp.isfinite(sol.ys[-1, 2])
    return jnp.exp(sol.ys[-1, 2]), ok


def _angle_map_orbit(model, theta0, rtol, atol, warm_turns, max_newton):
    """Independent check: Newton on the 1-D crank-angle return map θ̇(θ0) → θ̇(θ0 + 2π).

    The periodicity condition of the angle-domain map doubles as the phase condition;
    its derivative at the fixed point is the non-trivial multiplier. Used by the tests
    to cross-check :func:`_general_orbit`. Returns the same tuple.
    """
    omega_start, _ = _warm_start(model, theta0, rtol, atol, warm_turns)

    def residual(log_w, _):
        w = jnp.exp(log_w)
        w_next, _, _ = _return_map(model, w, theta0, rtol, atol)
        return jnp.log(w_next) - log_w

    solver = optx.Newton(rtol=1e3 * rtol, atol=1e3 * rtol)
    sol = optx.root_find(residual, solver, jnp.log(omega_start), max_steps=max_newton, throw=False)
    omega = jnp.exp(sol.value)
    w_next, period, ok_int = _return_map(model, omega, theta0, rtol, atol)
    mu = jax.grad(lambda w: _return_map(model, w, theta0, rtol, atol)[0])(omega)
    rel_res = jnp.abs(w_next - omega) / omega
    ok = (sol.result == optx.RESULTS.successful) & ok_int & jnp.isfinite(period) & (omega > 0)
    return omega, period, rel_res, sol.stats["num_steps"], mu, ok


_solve_general = stored_jit(_general_orbit)
_solve_angle_map = stored_jit(_angle_map_orbit)


@stored_jit
def _sample_orbit(model, omega, theta0, thetas, rtol, atol):
    sol = _turn(model, omega, theta0, rtol, atol, diffrax.SaveAt(ts=thetas))
    return sol.ys


def crank_steady_state(
    model: CrankDrive,
    n_samples: int = 721,
    theta0: float = 0.0,
    rtol: float = DEFAULT_TOL,
    atol: float = DEFAULT_TOL,
    warm_turns: int = 3,
    max_newton: int = 40,
) -> PeriodicOrbit:
    """Periodic steady state of a crank drive at constant voltage.

    Parameters
    ----------
    model : CrankDrive
    n_samples : int
        Samples of the returned cycle, uniform in crank angle.
    theta0 : float
        Crank angle of the Poincaré section [rad].
    rtol, atol : float
        Integrator tolerances; Newton stops at 100× ``rtol`` on the scaled residual.
    warm_turns : int
        Crank turns of transient (fixed-point iteration) before Newton, from the
        motor's no-load speed.
    max_newton : int
        Newton iteration limit.

    Returns
    -------
    PeriodicOrbit
        ``success=False`` with a reason if the crank stalls, the integrator fails or
        Newton does not converge (no exception is raised for numerical failure).
    """
    thetas = jnp.linspace(theta0, theta0 + 2 * np.pi, int(n_samples))
    early = not float(model.initial_state()[1]) > 0
    if early:
        # no forward-turning cycle can exist: fail at once instead of integrating 1/θ̇ = ∞
        omega = period = rel_res = mu = float("nan")
        iters, ok = 0, False
    else:
        omega, period, rel_res, iters, mu, ok = _solve_general(
            model, float(theta0), rtol, atol, int(warm_turns), int(max_newton)
        )
        omega, period, rel_res, mu = (float(x) for x in (omega, period, rel_res, mu))
    success = bool(ok) and np.isfinite(period) and omega > 0
    if not success:
        if early:
            msg = "no forward-turning cycle: the motor's no-load speed at this voltage is not positive"
        elif not np.isfinite(omega) or not np.isfinite(rel_res):
            msg = "crank stalls or integration fails within one turn (motor cannot drive the load)"
        elif not (omega > 0 and period > 0):
            msg = (
                f"shooting converged to a cycle that is not forward-turning "
                f"(crank speed {omega:.3g} rad/s, period {period:.3g} s)"
            )
        elif not np.isfinite(mu):
            msg = "the Floquet-multiplier integration over the cycle failed"
        else:
            msg = f"Newton did not converge (scaled residual {rel_res:.3g})"
        nan = np.full(int(n_samples), np.nan)
        return PeriodicOrbit(
            success=False, message=msg, period=float("nan"), residual=rel_res,
            iterations=int(iters), floquet_multiplier=mu, crank_angle=np.asarray(thetas),
            time=nan, theta_dot=nan, phi=nan, phi_dot=nan, phi_ddot=nan, current=nan, motor_torque=nan,
            motor_speed=nan, aero_torque=nan, **_inputs(model),
        )  # fmt: skip
    zs = np.asarray(_sample_orbit(model, jnp.asarray(omega), float(theta0), thetas, rtol, atol))
    time, theta_dot = zs[:, 0], zs[:, 1]
    sig = {k: np.asarray(v) for k, v in _signals(model, thetas, theta_dot).items()}
    return PeriodicOrbit(
        success=True,
        message=CONVERGED,
        period=period,
        residual=rel_res,
        iterations=int(iters),
        floquet_multiplier=mu,
        crank_angle=np.asarray(thetas),
        time=time,
        theta_dot=theta_dot,
        **sig,
        **_inputs(model),
    )


@stored_jit
def orbit_metrics(model: CrankDrive, n_samples: int = 361, rtol=DEFAULT_TOL, atol=DEFAULT_TOL):
    """Scalar steady-state metrics, batchable with ``jax.vmap`` over model leaves.

    Returns a tuple of arrays ``(frequency [Hz], max_motor_torque [N m],
    max_motor_speed [rad/s], floquet_multiplier [-], ok [bool])``; failed points
    have NaN metrics and ``ok = False``.
    """
    omega, period, _, _, mu, ok = _general_orbit(model, 0.0, rtol, atol, 3, 40)
    thetas = jnp.linspace(0.0, 2 * jnp.pi, n_samples)
    zs = _turn(model, omega, 0.0, rtol, atol, diffrax.SaveAt(ts=thetas)).ys
    wd = zs[:, 1]
    ok = ok & jnp.isfinite(period) & (omega > 0) & jnp.all(jnp.isfinite(wd))
    nan = jnp.nan
    freq = jnp.where(ok, 1.0 / period, nan)
    mu = jnp.where(ok, mu, nan)
    sig = _signals(model, thetas, wd)
    tmax = jnp.where(ok, jnp.max(jnp.abs(sig["motor_torque"])), nan)
    smax = jnp.where(ok, jnp.max(jnp.abs(sig["motor_speed"])), nan)
    return freq, tmax, smax, mu, ok
