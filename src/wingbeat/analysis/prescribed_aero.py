"""A wing's stroke-axis aerodynamic torque along a prescribed sinusoidal stroke.

For comparisons with references that prescribe the motion (a vortex-lattice code, a
rig driven by a crank at constant speed): ``φ(t) = amplitude · sin(2π f t)``, the wing held
at 90° (ψ = 0). A stroke-torque model with internal states (Peters inflow,
:mod:`wingbeat.aero.unsteady`) has its states integrated from rest along the motion
(diffrax, Tsit5 under a PID controller) for ``cycles`` periods; a quasi-steady one is
evaluated directly. The result is the last cycle, sampled, with the air's inertial torque
``I_a,yy φ̈`` of the model's added mass (section 36) added when the model has it.
"""

from __future__ import annotations

from dataclasses import dataclass

import diffrax
import equinox as eqx
import jax.numpy as jnp
import numpy as np
import xarray as xr

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
from wingbeat.aero.added_mass import added_mass_of
from wingbeat.aero.motion import n_states
from wingbeat.analysis.results import COMPLETED, Status
from wingbeat.programs import stored_jit

__all__ = ["PrescribedStrokeTorque", "prescribed_stroke_torque"]


@dataclass(frozen=True)
class PrescribedStrokeTorque(Status):
    """The last cycle of a prescribed stroke (SI).

    Attributes
    ----------
    time : (n,) [s]; stroke : (n,) φ [rad]; stroke_rate : (n,) φ̇ [rad/s]
    torque : (n,) resisting torque about the stroke axis, signed like φ̇ [N m] (with the
        air's inertial torque if the model has added mass)
    amplitude : [rad]; frequency : [Hz]; cycles : periods integrated from rest
    success : bool; message : str
    """

    time: np.ndarray
    stroke: np.ndarray
    stroke_rate: np.ndarray
    torque: np.ndarray
    amplitude: float
    frequency: float
    cycles: int
    success: bool
    message: str

    @property
    def peak_torque(self) -> float:
        """Largest |torque| over the cycle [N m]."""
        return float(np.max(np.abs(self.torque)))

    def to_xarray(self) -> xr.Dataset:
        """The cycle as a Dataset over ``time`` [s], SI, with its inputs and status."""
        return xr.Dataset(
            {"stroke": ("time", self.stroke, {"units": "rad"}),
             "stroke_rate": ("time", self.stroke_rate, {"units": "rad/s"}),
             "torque": ("time", self.torque, {"units": "N m"})},
            coords={"time": ("time", self.time, {"units": "s"})},
            attrs={"amplitude_rad": self.amplitude, "frequency_Hz": self.frequency,
                   "cycles": self.cycles, **self.status_attrs()},
        )  # fmt: skip


@stored_jit
def _states_along(aero, amplitude, omega, ts):
    def rate(t, z, args):
        return aero.state_derivative(amplitude * omega * jnp.cos(omega * t), z)

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(rate), diffrax.Tsit5(), ts[0], ts[-1], 1e-5, jnp.zeros(aero.n_states),
        saveat=diffrax.SaveAt(ts=ts), max_steps=500_000, throw=False,
        stepsize_controller=diffrax.PIDController(rtol=1e-9, atol=1e-12),
    )  # fmt: skip
    phi_dot = amplitude * omega * jnp.cos(omega * ts)
    return eqx.filter_vmap(aero.resisting_torque)(phi_dot, sol.ys), sol.result


def prescribed_stroke_torque(
    aero, amplitude: float, frequency: float, cycles: int = 30, samples: int = 400
) -> PrescribedStrokeTorque:
    """The resisting torque of a stroke-torque model along ``φ = amplitude sin(2π f t)``.

    Parameters
    ----------
    aero : a stroke-torque model (``resisting_torque(φ̇)``, or ``resisting_torque(φ̇, z)``
        with ``state_derivative(φ̇, z)`` and ``n_states`` for a model with states)
    amplitude : stroke amplitude [rad], > 0
    frequency : [Hz], > 0
    cycles : periods from rest; the last is returned (enough for the inflow to forget the
        start: its slowest mode decays at 0.036 U/b for N = 8)
    samples : samples of the last cycle

    Returns
    -------
    PrescribedStrokeTorque (``success`` False, with the integrator's reason, if the states'
    integration failed).
    """
    if not (amplitude > 0 and frequency > 0 and cycles >= 1 and samples >= 8):
        raise ValueError("amplitude and frequency must be > 0, cycles ≥ 1, samples ≥ 8")
    omega = 2 * np.pi * frequency
    period = 1.0 / frequency
    t = (cycles - 1) * period + np.arange(samples) * period / samples
    phi, phi_dot = amplitude * np.sin(omega * t), amplitude * omega * np.cos(omega * t)
    ok, message = True, COMPLETED
    if n_states(aero):
        ts = jnp.asarray(np.concatenate([[0.0], t]))
        tau, result = _states_along(aero, amplitude, omega, ts)
        tau = np.asarray(tau)[1:]
        ok = bool(result == diffrax.RESULTS.successful)
        message = COMPLETED if ok else f"inflow integration failed: {result}"
    else:
        tau = np.asarray(aero.resisting_torque(jnp.asarray(phi_dot)))
    air = added_mass_of(aero, 0.0, 0.0)
    if air is not None:  # ψ = 0: ω_W = (0, −φ̇, 0), the air's moment about z_S is −I_yy φ̈
        tau = tau + float(air.inertia_W[1, 1]) * (-(omega**2) * phi)
    return PrescribedStrokeTorque(time=t, stroke=phi, stroke_rate=phi_dot, torque=tau,
                                  amplitude=float(amplitude), frequency=float(frequency),
                                  cycles=int(cycles), success=ok, message=message)  # fmt: skip
