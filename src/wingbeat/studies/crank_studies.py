"""Trade studies of crank-drive flappers (Rayman, Jawad & Vejdani Figs. 6, 8, 11).

- :func:`phase_portrait_grid` — kinematic phase portraits over l0/a × R/a with a
  verdict per cell (smooth, non-smooth, singular, cannot assemble).
- :func:`gear_study` — periodic steady state over gear ratio × voltage: flapping
  frequency, maximum motor torque and speed. A :class:`CrankDrive` is solved on the
  CasADi engine, one orbit per grid point, each warm-started from its converged
  neighbour (:func:`wingbeat.analysis.crank_engine.engine_steady_state`); any other
  crank system by the JAX orbit batched with ``jax.vmap``.
- :func:`aero_torque_cycle` — aerodynamic torque over one cycle at a fixed crank
  speed for several free streams.

The phase portraits and the torque cycle are kinematics and the components' closed
forms, evaluated with numpy through :mod:`wingbeat.xp`. All return frozen result
objects with ``to_xarray()``; failed points carry NaN and a reason instead of raising.
"""

from __future__ import annotations

from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from wingbeat.analysis.crank_engine import engine_steady_state, is_engine_crank_drive
from wingbeat.analysis.crank_orbit import operating_point, orbit_metrics
from wingbeat.dynamics.crank_drive import CrankDrive
from wingbeat.mechanisms.crank_slider import CrankSlider
from wingbeat.programs import stored_jit

# ----------------------------------------------------------------------------------------
# Fig. 6: phase portraits
# ----------------------------------------------------------------------------------------
SMOOTH, NON_SMOOTH, SINGULAR, CANNOT_ASSEMBLE = (
    "smooth",
    "non-smooth",
    "singular",
    "cannot assemble",
)


@dataclass(frozen=True)
class PhasePortraitGrid:
    """Phase portraits φ̇/θ̇ versus φ over a grid of l0/a × R/a.

    Attributes
    ----------
    rod_ratios, crank_ratios : np.ndarray
        Grid axes l0/a and R/a [-].
    crank_angle : np.ndarray, shape (n,)
        θ samples over one turn [rad].
    phi, dphi_dtheta : np.ndarray, shape (n_rod, n_crank, n)
        Flapping angle [rad] and kinematic ratio ∂φ/∂θ [-] (= φ̇ at unit crank
        speed); NaN where the linkage cannot assemble.
    amplitude : np.ndarray, shape (n_rod, n_crank)
        Half the peak-to-peak φ [rad].
    peak_ratio : np.ndarray, shape (n_rod, n_crank)
        max|∂φ/∂θ| / amplitude [-]: 1 for sinusoidal flapping, large when the
        velocity spikes near θ = 90° (l0 close to R).
    verdict : np.ndarray of str, shape (n_rod, n_crank)
        smooth | non-smooth (peak_ratio above the limit) | singular (l0 = R: the
        velocity is unbounded) | cannot assemble (l0 < R).
    """

    rod_ratios: np.ndarray
    crank_ratios: np.ndarray
    crank_angle: np.ndarray
    phi: np.ndarray
    dphi_dtheta: np.ndarray
    amplitude: np.ndarray
    peak_ratio: np.ndarray
    verdict: np.ndarray

    def to_xarray(self) -> xr.Dataset:
        dims2 = ("rod_ratio", "crank_ratio")
        dims3 = (*dims2, "crank_angle")
        return xr.Dataset(
            {
                "phi": (dims3, self.phi, {"units": "rad"}),
                "dphi_dtheta": (dims3, self.dphi_dtheta, {"units": "1"}),
                "amplitude": (dims2, self.amplitude, {"units": "rad"}),
                "peak_ratio": (dims2, self.peak_ratio, {"units": "1"}),
                "verdict": (dims2, self.verdict.astype(str)),
            },
            coords={
                "rod_ratio": self.rod_ratios,
                "crank_ratio": self.crank_ratios,
                "crank_angle": ("crank_angle", self.crank_angle, {"units": "rad"}),
            },
        )


def phase_portrait_grid(
    rod_ratios, crank_ratios, smoothness_limit: float = 2.0, n_samples: int = 721, rel_tol=1e-9
) -> PhasePortraitGrid:
    """Kinematic phase portraits of the equal-amplitude crank-slider (h0 = l0).

    Parameters
    ----------
    rod_ratios : sequence of float
        l0/a values [-].
    crank_ratios : sequence of float
        R/a values [-].
    smoothness_limit : float
        Cells with max|∂φ/∂θ| / amplitude above this are "non-smooth" [-].
    n_samples : int
        Crank-angle samples per turn.
    rel_tol : float
        |l0 − R| / R below this counts as singular [-].
    """
    rods = np.asarray(rod_ratios, dtype=float)
    cranks = np.asarray(crank_ratios, dtype=float)
    theta = np.linspace(0.0, 2 * np.pi, n_samples)
    shape = (rods.size, cranks.size)
    phi = np.full((*shape, n_samples), np.nan)
    dphi = np.full((*shape, n_samples), np.nan)
    amp = np.full(shape, np.nan)
    peak = np.full(shape, np.nan)
    verdict = np.empty(shape, dtype=object)
    for i, lr in enumerate(rods):
        for j, rr in enumerate(cranks):
            if lr < rr * (1 - rel_tol):
                verdict[i, j] = CANNOT_ASSEMBLE
                continue
            if abs(lr - rr) <= rel_tol * rr:
                verdict[i, j] = SINGULAR
                continue
            mech = CrankSlider(a=1.0, crank_radius=float(rr), rod_length=float(lr))  # checks
            phi[i, j], dphi[i, j] = mech.phi(theta), mech.dphi_dtheta(theta)  # numpy (xp)
            amp[i, j] = float(mech.stroke_amplitude)
            peak[i, j] = np.max(np.abs(dphi[i, j])) / amp[i, j]
            verdict[i, j] = NON_SMOOTH if peak[i, j] > smoothness_limit else SMOOTH
    return PhasePortraitGrid(rods, cranks, theta, phi, dphi, amp, peak, verdict)


# ----------------------------------------------------------------------------------------
# Fig. 8: gear ratio × voltage
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GearStudyResult:
    """Periodic steady state over gear ratio × voltage.

    Attributes
    ----------
    gear_ratios : np.ndarray, shape (n_g,) [-]
    voltages : np.ndarray, shape (n_v,) [V]
    frequency : np.ndarray, shape (n_g, n_v)
        Flapping frequency [Hz] (NaN where no steady cycle was found).
    max_motor_torque : np.ndarray [N m]
    max_motor_speed : np.ndarray [rad/s]
    floquet_multiplier : np.ndarray [-]
    ok : np.ndarray of bool
    reason : np.ndarray of str
        "" where ok, else why the point failed.
    """

    gear_ratios: np.ndarray
    voltages: np.ndarray
    frequency: np.ndarray
    max_motor_torque: np.ndarray
    max_motor_speed: np.ndarray
    floquet_multiplier: np.ndarray
    ok: np.ndarray
    reason: np.ndarray

    def at_voltage(self, voltage: float) -> int:
        """Index of the study voltage nearest ``voltage`` [V]."""
        return int(np.argmin(np.abs(self.voltages - voltage)))

    def ratios_meeting(self, target_frequency: float, voltage: float) -> np.ndarray:
        """Gear ratios whose frequency at ``voltage`` [V] is ≥ ``target_frequency`` [Hz]."""
        f = self.frequency[:, self.at_voltage(voltage)]
        return self.gear_ratios[np.nan_to_num(f, nan=-1.0) >= target_frequency]

    def to_xarray(self) -> xr.Dataset:
        dims = ("gear_ratio", "voltage")
        return xr.Dataset(
            {
                "frequency": (dims, self.frequency, {"units": "Hz"}),
                "max_motor_torque": (dims, self.max_motor_torque, {"units": "N m"}),
                "max_motor_speed": (dims, self.max_motor_speed, {"units": "rad/s"}),
                "floquet_multiplier": (dims, self.floquet_multiplier, {"units": "1"}),
                "ok": (
                    dims,
                    self.ok.astype("int8"),
                    {"units": "1", "long_name": "steady cycle found (1) or not (0)"},
                ),
                "reason": (dims, self.reason.astype(str)),
            },
            coords={
                "gear_ratio": self.gear_ratios,
                "voltage": ("voltage", self.voltages, {"units": "V"}),
            },
        )


#: The reason recorded for a point of a batched crank study with no steady orbit.
NO_STEADY_CYCLE = "no forward-turning steady cycle (stall or solver failure)"


@stored_jit
def _batched_metrics(model, gear_ratios, voltages):
    where = operating_point(model)

    def one(g, v):
        return orbit_metrics(eqx.tree_at(where, model, (g, v)))

    return jax.vmap(jax.vmap(one, in_axes=(None, 0)), in_axes=(0, None))(gear_ratios, voltages)


def gear_study(model, gear_ratios, voltages, n_samples: int = 361) -> GearStudyResult:
    """Steady flapping over a grid of gear ratio × voltage (the model is not modified).

    A :class:`CrankDrive` is solved on the CasADi engine, one orbit per grid point
    (:func:`~wingbeat.analysis.crank_engine.engine_steady_state` at its tolerances,
    ``n_samples`` a turn), the grid walked voltage by voltage along each gear ratio:
    a point starts from the converged cycle of the point before it (the lower voltage at
    the same gear ratio, else the same voltage at the gear ratio before), scaled by the
    two no-load speeds, and from a transient of crank turns if it has no converged
    neighbour or Newton fails from there. Any other crank system goes through the JAX
    orbit, batched with ``jax.vmap``. A point without a steady cycle has NaN metrics,
    ``ok = False`` and the reason (:data:`NO_STEADY_CYCLE`, and on the engine the
    solver's own reason after it).

    Parameters
    ----------
    model : CrankDrive or FlappingSystem
        Base model (a crank system: geared motor, constant voltage); its gear ratio and
        voltage are replaced point by point.
    gear_ratios : sequence of float
        N_g values [-].
    voltages : sequence of float
        Motor voltages [V].
    n_samples : int
        Samples of each cycle, uniform in crank angle (the peaks are the samples' largest).
    """
    if not is_engine_crank_drive(model):
        return _jax_gear_study(model, gear_ratios, voltages)
    g = np.asarray(gear_ratios, dtype=float).reshape(-1)
    v = np.asarray(voltages, dtype=float).reshape(-1)
    where = operating_point(model)
    shape = (g.size, v.size)
    freq, tmax, smax, mu = (np.full(shape, np.nan) for _ in range(4))
    ok = np.zeros(shape, dtype=bool)
    reason = np.full(shape, "", dtype=object)
    cycles: dict = {}  # (i, j) -> the converged PeriodicOrbit there
    for i, gi in enumerate(g):
        for j, vj in enumerate(v):
            warm = cycles.get((i, j - 1)) or cycles.get((i - 1, j))
            point = eqx.tree_at(where, model, (float(gi), float(vj)))
            o = engine_steady_state(point, n_samples=n_samples, warm_from=warm)
            if not o.success:
                reason[i, j] = f"{NO_STEADY_CYCLE}: {o.message}"
                continue
            cycles[(i, j)] = o
            ok[i, j] = True
            freq[i, j], mu[i, j] = o.frequency, o.floquet_multiplier
            tmax[i, j], smax[i, j] = o.max_motor_torque, o.max_motor_speed
    return GearStudyResult(g, v, freq, tmax, smax, mu, ok, reason.astype(str))


def _jax_gear_study(model, gear_ratios, voltages) -> GearStudyResult:
    """:func:`gear_study` of a crank system the engine has no equations for: the JAX
    orbit of every point in one ``vmap``."""
    g = jnp.asarray(gear_ratios, dtype=float)
    v = jnp.asarray(voltages, dtype=float)
    model = eqx.tree_at(operating_point(model), model, (jnp.asarray(1.0), jnp.asarray(1.0)))
    freq, tmax, smax, mu, ok = (np.asarray(x) for x in _batched_metrics(model, g, v))
    reason = np.where(ok, "", NO_STEADY_CYCLE)
    return GearStudyResult(
        np.asarray(g), np.asarray(v), freq, tmax, smax, mu, ok.astype(bool), reason
    )


# ----------------------------------------------------------------------------------------
# Fig. 11: aerodynamic torque over a cycle
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AeroTorqueCycle:
    """Aerodynamic torque of one wing over a cycle at constant crank speed.

    Attributes
    ----------
    flap_frequency : float [Hz]
    free_streams : np.ndarray, shape (n_v,) [m/s]
    time : np.ndarray, shape (n,) [s]
    phi, phi_dot : np.ndarray, shape (n,) [rad, rad/s]
    torque : np.ndarray, shape (n_v, n)
        Resisting torque about the stroke axis, signed like φ̇ [N m].
    """

    flap_frequency: float
    free_streams: np.ndarray
    time: np.ndarray
    phi: np.ndarray
    phi_dot: np.ndarray
    torque: np.ndarray

    def to_xarray(self) -> xr.Dataset:
        return xr.Dataset(
            {
                "phi": ("time", self.phi, {"units": "rad"}),
                "phi_dot": ("time", self.phi_dot, {"units": "rad/s"}),
                "torque": (("free_stream", "time"), self.torque, {"units": "N m"}),
            },
            coords={
                "time": ("time", self.time, {"units": "s"}),
                "free_stream": ("free_stream", self.free_streams, {"units": "m/s"}),
            },
            attrs={"flap_frequency_hz": self.flap_frequency},
        )


def aero_torque_cycle(model, flap_frequency: float, free_streams, n_samples: int = 401):
    """Torque over one cycle with the crank turning steadily at ``flap_frequency`` [Hz]
    (the crank-slider's kinematics and the wing's closed-form torque, in numpy).

    Parameters
    ----------
    model : CrankDrive or FlappingSystem
        A crank system: supplies the mechanism and the (first) wing's stroke-torque
        aerodynamics, whose free stream is replaced.
    flap_frequency : float
        Crank (= flapping) frequency [Hz].
    free_streams : sequence of float
        In-plane free-stream speeds [m/s].
    n_samples : int
        Samples over the cycle, uniform in time.
    """
    omega = 2 * np.pi * flap_frequency
    t = np.linspace(0.0, 1.0 / flap_frequency, n_samples)
    theta = omega * t
    if isinstance(model, CrankDrive):
        mechanism, wing_aero = model.mechanism, model.aero
    else:
        mechanism, wing_aero = model.kinematics.mechanism, model.wings[0].aero
    mechanism, wing_aero = _numbers(mechanism), _numbers(wing_aero)
    speeds = np.asarray(free_streams, dtype=float)
    phi = np.asarray(mechanism.phi(theta), dtype=float)
    phi_dot = np.asarray(mechanism.dphi_dtheta(theta), dtype=float) * omega
    tau = np.array(
        [eqx.tree_at(lambda a: a.v_inf, wing_aero, float(v)).resisting_torque(phi_dot)
         for v in speeds], dtype=float,
    ).reshape(speeds.size, t.size)  # fmt: skip
    return AeroTorqueCycle(float(flap_frequency), speeds, t, phi, phi_dot, tau)


def _numbers(component):
    """``component`` with each JAX array among its numbers as a numpy array, so that its
    :mod:`wingbeat.xp` methods evaluate in numpy (no JAX program)."""
    return jax.tree_util.tree_map(
        lambda x: np.asarray(x) if isinstance(x, jax.Array) else x, component
    )
