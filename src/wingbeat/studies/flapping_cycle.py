"""The flapping cycle of a :class:`~wingbeat.dynamics.flapping.FlappingSystem` at steady state.

:func:`flapping_cycle` evaluates wing motion and airframe loads over one period of
a :class:`~wingbeat.analysis.periodic.PeriodicSolution` and returns a
:class:`FlappingCycle` with the usual metrics. Body axes B: x_B fore, y_B left,
z_B up along the long axis. Torque names follow Sreetharan & Wood (2010):
**roll** about z_B (long, stroke-parallel axis; from drag asymmetry), **yaw** about
x_B (horizontal fore–aft axis; from lift asymmetry), **pitch** about y_B.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from wingbeat.analysis.periodic import PeriodicSolution
from wingbeat.analysis.results import Status
from wingbeat.programs import stored_jit
from wingbeat.studies.steady import engine_equations

__all__ = [
    "FlappingCycle",
    "cycle_metrics",
    "flapping_cycle",
    "wing_motion_map",
    "harmonic_phase",
    "rotation_lag",
]

ROLL, YAW, PITCH = 2, 0, 1


def harmonic_phase(time, signal, period):
    """Phase [rad] of the first harmonic of ``signal`` sampled on ``[0, period]`` (last = first).

    ``signal ≈ A sin(2π t/T + phase)``. Works along axis 0 (any trailing shape).
    """
    t = time[:-1]
    w = 2 * jnp.pi / period
    s = signal[:-1]
    a = jnp.tensordot(jnp.sin(w * t), s, axes=(0, 0))
    b = jnp.tensordot(jnp.cos(w * t), s, axes=(0, 0))
    return jnp.arctan2(b, a)


def rotation_lag(time, stroke, rotation, period):
    """First-harmonic phase of stroke minus rotation [rad], wrapped to (−π, π].

    Positive = rotation behind stroke. Arrays over samples along axis 0.
    """
    lag = harmonic_phase(time, stroke, period) - harmonic_phase(time, rotation, period)
    return jnp.angle(jnp.exp(1j * lag))


def wing_motion_map(system):
    """``y -> (n_wings, 2)`` angles (φ, ψ): the system's ``wing_motion`` if it has one
    (models whose rotation depends on the rates), else ``kinematics.wing_angles(q)``."""
    if hasattr(system, "wing_motion"):
        return system.wing_motion

    def motion(y):
        q = system._split(y)[0] if hasattr(system, "_split") else y[: y.shape[-1] // 2]
        return system.kinematics.wing_angles(q)

    return motion


def cycle_metrics(system, time, state, period):
    """Differentiable wing-motion metrics of one sampled period (jittable).

    Returns
    -------
    dict of arrays, each shape (n_wings,): ``stroke_pp`` [rad] (peak to peak),
    ``rotation_amplitude`` [rad] (half peak to peak), ``rotation_lag`` [rad]
    (first-harmonic phase of stroke minus rotation, wrapped to (−π, π]: positive
    = rotation behind stroke).
    """
    ang = jax.vmap(wing_motion_map(system))(state)
    phi, psi = ang[:, :, 0], ang[:, :, 1]
    return {
        "stroke_pp": jnp.max(phi, 0) - jnp.min(phi, 0),
        "rotation_amplitude": 0.5 * (jnp.max(psi, 0) - jnp.min(psi, 0)),
        "rotation_lag": rotation_lag(time, phi, psi, period),
    }


@dataclass(frozen=True)
class FlappingCycle(Status):
    """One steady flapping period (SI; arrays over samples n, wings w = (left, right)).

    Attributes
    ----------
    time : (n,) [s]; stroke, rotation : (n, w) [rad]; state : (n, 2·dof)
    force_B, torque_B : (n, w, 3) total load of each wing on the airframe [N], [N m]
    aero_force_B, aero_torque_B : (n, w, 3) their aerodynamic parts
    multiplier : (n, m) constraint loads [N m] (m = 0 without constraints)
    period : [s]; floquet_multipliers : (2·dof,) complex; success : bool; message : str
    coordinate_names : names of q
    """

    time: np.ndarray
    stroke: np.ndarray
    rotation: np.ndarray
    state: np.ndarray
    force_B: np.ndarray
    torque_B: np.ndarray
    aero_force_B: np.ndarray
    aero_torque_B: np.ndarray
    multiplier: np.ndarray
    period: float
    floquet_multipliers: np.ndarray
    success: bool
    message: str
    coordinate_names: tuple[str, ...]
    state_names: tuple[str, ...] = ()

    # -- wing motion -----------------------------------------------------------------------
    @property
    def stroke_pp(self) -> np.ndarray:
        """Stroke peak to peak per wing [rad]."""
        return np.ptp(self.stroke, axis=0)

    @property
    def rotation_amplitude(self) -> np.ndarray:
        """Rotation half peak to peak per wing [rad]."""
        return 0.5 * np.ptp(self.rotation, axis=0)

    @property
    def rotation_lag(self) -> np.ndarray:
        """First-harmonic phase by which rotation lags stroke, per wing [rad]."""
        return np.asarray(rotation_lag(self.time, self.stroke, self.rotation, self.period))

    @property
    def stable(self) -> bool:
        """All Floquet multipliers inside the unit circle."""
        return bool(self.success and np.max(np.abs(self.floquet_multipliers)) < 1.0)

    # -- loads -----------------------------------------------------------------------------
    def _mean(self, a):
        return np.mean(a[:-1], axis=0)  # samples cover [0, T] with the end repeated

    @property
    def mean_lift(self) -> np.ndarray:
        """Cycle-mean lift (force along z_B) of each wing [N]."""
        return self._mean(self.force_B[:, :, 2])

    @property
    def total_torque_B(self) -> np.ndarray:
        """Torque of both wings on the airframe, body axes [N m], shape (n, 3)."""
        return self.torque_B.sum(axis=1)

    @property
    def mean_torque_B(self) -> np.ndarray:
        """Cycle-mean total torque (x yaw, y pitch, z roll) [N m], shape (3,)."""
        return self._mean(self.total_torque_B)

    @property
    def rms_torque_B(self) -> np.ndarray:
        """Cycle RMS of the total torque [N m], shape (3,)."""
        return np.sqrt(self._mean(self.total_torque_B**2))

    def to_xarray(self) -> xr.Dataset:
        """Dataset with dims (time, wing, axis); SI units in attrs."""
        wing = ["left", "right"]
        axis = ["x", "y", "z"]
        ds = xr.Dataset(
            {
                "stroke": (("time", "wing"), self.stroke, {"units": "rad"}),
                "rotation": (("time", "wing"), self.rotation, {"units": "rad"}),
                "force_B": (("time", "wing", "axis"), self.force_B, {"units": "N"}),
                "torque_B": (("time", "wing", "axis"), self.torque_B, {"units": "N m"}),
                "aero_force_B": (("time", "wing", "axis"), self.aero_force_B, {"units": "N"}),
                "aero_torque_B": (
                    ("time", "wing", "axis"),
                    self.aero_torque_B,
                    {"units": "N m"},
                ),  # fmt: skip
                "state": (("time", "component"), self.state, {"units": "SI (q, q_dot)"}),
                "multiplier": (
                    ("time", "constraint"),
                    self.multiplier,
                    {"units": "N m"},
                ),  # fmt: skip
                "floquet_abs": (("mode",), np.abs(self.floquet_multipliers), {"units": "1"}),
            },
            coords={
                "time": ("time", self.time, {"units": "s"}),
                "wing": wing,
                "axis": axis,
                "component": list(self.state_names)
                or [f"{n}" for n in self.coordinate_names]
                + [f"{n}_dot" for n in self.coordinate_names],
            },
            attrs={
                "period_s": self.period,
                **self.status_attrs(),
                "frame": "B: x fore, y left, z up (long axis); roll = z, yaw = x, pitch = y",
            },
        )
        return ds


@stored_jit
def _cycle_arrays(system, ts, ys):
    # the system is an argument (not a closure) so models that differ only in array
    # leaves share one compilation
    return jax.vmap(wing_motion_map(system))(ys), jax.vmap(system.body_loads)(ts, ys)


def _engine_cycle_arrays(system, eq, p, solution):
    """The wing angles (n, w, 2) and body loads of :meth:`FlappingSystem.body_loads` over
    the samples, from the CasADi engine's outputs (one mapped call)."""
    names = ("wing_angles", "force_B", "torque_B", "aero_force_B", "aero_torque_B",
             "multiplier")  # fmt: skip
    ts, ys = np.asarray(solution.time, dtype=float), np.asarray(solution.state, dtype=float)
    n, w = ts.size, len(system.wings)
    out = eq.output_function(names).map(n)(ts, ys.T, p)
    arr = {k: np.asarray(v).T for k, v in zip(names, out, strict=True)}
    loads = {k: arr[k].reshape(n, w, 3) for k in names[1:5]}
    loads["multiplier"] = arr["multiplier"].reshape(n, -1)
    return arr["wing_angles"].reshape(n, w, 2), loads


def flapping_cycle(system, solution: PeriodicSolution) -> FlappingCycle:
    """Evaluate wing motion and airframe loads over a periodic solution.

    Parameters
    ----------
    system : FlappingSystem or CorrelatedFlappingSystem
    solution : PeriodicSolution
        From :func:`~wingbeat.analysis.periodic.periodic_steady_state` on ``system``.
    """
    ts, ys = jnp.asarray(solution.time), jnp.asarray(solution.state)
    n = ys.shape[-1] // 2
    engine = engine_equations(system)
    if engine is not None:
        ang, loads = _engine_cycle_arrays(system, *engine, solution)
    else:
        ang, loads = _cycle_arrays(system, ts, ys)
    ang = np.asarray(ang)
    names = getattr(system.kinematics, "coordinate_names", tuple(f"q{i}" for i in range(n)))
    return FlappingCycle(
        time=np.asarray(ts),
        stroke=ang[:, :, 0],
        rotation=ang[:, :, 1],
        state=np.asarray(ys),
        force_B=np.asarray(loads["force_B"]),
        torque_B=np.asarray(loads["torque_B"]),
        aero_force_B=np.asarray(loads["aero_force_B"]),
        aero_torque_B=np.asarray(loads["aero_torque_B"]),
        multiplier=np.asarray(loads["multiplier"]),
        period=solution.period,
        floquet_multipliers=solution.floquet_multipliers,
        success=solution.success,
        message=solution.message,
        coordinate_names=tuple(names),
        state_names=tuple(getattr(system, "state_names", ())),
    )
