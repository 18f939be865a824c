"""The studies of a prescribed-stroke vehicle on a TEC linkage (Choi's tailless vehicle).

:func:`run_tec_vehicle` runs, for a design whose drive is a ``prescribed-stroke`` and
whose transmission is a ``tec-linkage``:

- the steady cycle of the design and of each ``[variants.*]`` (thrust, wing pitch);
- ``[studies.tec_linkage]``: the linkage optimisation (:func:`~wingbeat.studies.tec_design.optimise_tec`),
  its grid check and the free-play map;
- ``[studies.free_play]``: the cycle with and without the servo's free play at each twist;
- ``[studies.control_moments]``: cycle-mean moments about the centre of mass per input;
- ``[studies.unsteady_inflow]``: each trial's steady cycle again with Peters' inflow on
  its blade-element strips (:func:`~wingbeat.design.vehicle.unsteady_inflow_design`).
- ``[studies.flexible_wing]``: each trial's steady cycle with the wing twisting along its
  span (:mod:`wingbeat.dynamics.twisting_wing`), quasi-steady and with Peters' inflow
  (:func:`~wingbeat.design.vehicle.flexible_wing_design`).

Every quasi-steady steady state shares one compiled solve (the systems differ only in
numbers); the Peters systems share a second one.
:mod:`wingbeat.reports.tec_vehicle` turns the frozen :class:`TECRun` into files.
"""

from __future__ import annotations

from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat.analysis.periodic import PeriodicSolution, arrays_as_leaves
from wingbeat.design.vehicle import (
    ResolvedVehicle,
    flexible_wing_design,
    resolve,
    unsteady_inflow_design,
)
from wingbeat.programs import stored_jit
from wingbeat.studies.steady import solve

__all__ = [
    "ControlMoments",
    "FreePlayComparison",
    "SteadyCycle",
    "TECRun",
    "run_tec_vehicle",
    "initial_design",
    "design_shoulders",
    "steady_cycle",
    "with_twists",
    "without_free_play",
]

G0 = 9.80665
"""Standard gravity [m/s²]: 1 gf = G0 × 1e-3 N."""

ROLL_B, PITCH_B, YAW_B = 0, 1, 2
"""Axes of the control moments on the upright hovering body: roll about x_B, pitch about
y_B, yaw about z_B (not the Sreetharan & Wood names of the drag-parity case)."""


@dataclass(frozen=True)
class SteadyCycle:
    """One steady cycle of a prescribed-stroke vehicle (SI; wing order left, right).

    Attributes
    ----------
    solution : PeriodicSolution
    time : (n,) [s]
    outputs : dict name -> (n, 2) array (the system's :meth:`outputs`)
    force_B, torque_B : (n, 2, 3)
        Load of each wing on the airframe [N], torque about its shoulder [N m].
    shoulders_B : (2, 3)
        Shoulder positions relative to the centre of mass [m].
    """

    solution: PeriodicSolution
    time: np.ndarray
    outputs: dict
    force_B: np.ndarray
    torque_B: np.ndarray
    shoulders_B: np.ndarray

    @property
    def success(self) -> bool:
        """The steady state converged."""
        return self.solution.success

    def _mean(self, a):
        return np.mean(a[:-1], axis=0)  # samples cover [0, T]: drop the repeated end

    @property
    def mean_force_B(self) -> np.ndarray:
        """Cycle-mean force of both wings on the airframe [N], (3,)."""
        return self._mean(self.force_B).sum(axis=0)

    @property
    def thrust(self) -> float:
        """Cycle-mean vertical force (``z_B``) of both wings [N]: the hovering thrust."""
        return float(self.mean_force_B[2])

    @property
    def moment_cm_B(self) -> np.ndarray:
        """Moment of the wings' loads about the centre of mass over time [N m], (n, 3)."""
        arm = np.cross(self.shoulders_B[None], self.force_B)
        return (self.torque_B + arm).sum(axis=1)

    @property
    def mean_moment_cm_B(self) -> np.ndarray:
        """Cycle-mean moment about the centre of mass [N m], (3,)."""
        return self._mean(self.moment_cm_B)

    @property
    def mid_stroke_angle_of_attack(self) -> np.ndarray:
        """Angle of attack at the two mid-strokes (φ = 0), averaged, per wing [rad]."""
        phi = self.outputs["phi"][:-1, 0]
        aoa = self.outputs["angle_of_attack"][:-1]
        idx = np.flatnonzero(np.diff(np.sign(phi)) != 0)
        return np.mean(aoa[idx], axis=0) if idx.size else np.full(2, np.nan)

    @property
    def root_band(self) -> np.ndarray:
        """Half-width of the servo's free play at each wing root, mean over the cycle [rad]."""
        return np.mean(self.outputs["root_band"][:-1], axis=0)

    @property
    def pitch_amplitude(self) -> np.ndarray:
        """Half peak-to-peak wing pitch ψ per wing [rad]."""
        psi = self.outputs["psi"]
        return (psi.max(axis=0) - psi.min(axis=0)) / 2

    @property
    def mean_stroke_power(self) -> float:
        """Cycle-mean power of the flapping mechanism on both wings [W]."""
        p = self.outputs["stroke_torque"] * self.outputs["phi_dot"]
        return float(self._mean(p).sum())

    def force_spectrum(self, harmonics: int) -> np.ndarray:
        """Amplitudes of the harmonics 0…``harmonics`` of the total airframe force [N],
        (harmonics + 1, 3): ``|F_k|`` of ``F(t) = Σ F_k e^{ikωt}`` folded to one side."""
        f = self.force_B[:-1].sum(axis=1)
        n = len(f)
        c = np.fft.rfft(f, axis=0) / n
        amp = np.abs(c)
        amp[1:] *= 2.0
        out = np.zeros((harmonics + 1, 3))
        k = min(harmonics + 1, amp.shape[0])
        out[:k] = amp[:k]
        return out

    @property
    def half_wave_asymmetry(self) -> np.ndarray:
        """How far the total force departs from the symmetry of mirror-symmetric flapping
        [-], (3,): ``F_x`` should reverse and ``F_y``, ``F_z`` repeat half a period later
        (the spanwise and vertical loads of a wing are even in its stroke direction); RMS
        of ``F(t) ± F(t + T/2)`` over RMS of ``F`` (NaN where that is 0, as ``F_y`` of
        two mirrored wings). NaN if the samples do not split into two halves."""
        f = self.force_B[:-1].sum(axis=1)
        n = len(f)
        if n % 2:
            return np.full(3, np.nan)
        shifted = np.roll(f, -n // 2, axis=0)
        sign = np.array([1.0, -1.0, -1.0])  # x reverses (sum); y, z repeat (difference)
        d = f + sign * shifted
        rms = np.sqrt(np.mean(f**2, axis=0))
        return np.sqrt(np.mean(d**2, axis=0)) / np.where(rms > 0, rms, np.nan)


@dataclass(frozen=True)
class FreePlayComparison:
    """``[studies.free_play]``: twist command [rad] -> ``{"no_free_play", "free_play",
    "initial_design"}`` -> SteadyCycle (no backlash; the servo's backlash through the
    optimised linkage; the same backlash with the servo on the main shaft), and the
    number of harmonics of the spectra."""

    cycles: dict
    harmonics: int

    MODES = ("no_free_play", "free_play", "initial_design")

    def pitch_deviation(self, twist: float, mode: str) -> tuple[float, float]:
        """RMS and largest ``|ψ_mode − ψ_no_free_play|`` over the cycle, both wings [rad]:
        how far the free play lets the wing's pitch wander from the rigidly held one."""
        modes = self.cycles[twist]
        d = modes[mode].outputs["psi"][:-1] - modes["no_free_play"].outputs["psi"][:-1]
        return float(np.sqrt(np.mean(d**2))), float(np.max(np.abs(d)))

    def added_harmonics(self, twist: float, mode: str) -> np.ndarray:
        """``|F_k(mode) − F_k(no free play)|`` summed over harmonics 2…N, per axis [N], (3,):
        the force content the free play adds above the fundamental (amplitudes, not
        phases)."""
        modes = self.cycles[twist]
        a = modes[mode].force_spectrum(self.harmonics)
        b = modes["no_free_play"].force_spectrum(self.harmonics)
        return np.abs(a - b)[2:].sum(axis=0)


@dataclass(frozen=True)
class ControlMoments:
    """``[studies.control_moments]``: input name -> cycle-mean moment about the centre of
    mass minus the neutral one [N m], (3,), and the cycles behind them.

    Attributes
    ----------
    trial : str
    twist : float [rad]
    multipliers : dict name -> (left, right)
    neutral : SteadyCycle
    cycles : dict name -> SteadyCycle
    """

    trial: str
    twist: float
    multipliers: dict
    neutral: SteadyCycle
    cycles: dict

    def moment(self, name: str) -> np.ndarray:
        """Cycle-mean moment of input ``name`` relative to the neutral cycle [N m], (3,)."""
        return self.cycles[name].mean_moment_cm_B - self.neutral.mean_moment_cm_B

    @property
    def success(self) -> bool:
        """Every steady state converged."""
        return self.neutral.success and all(c.success for c in self.cycles.values())


@dataclass(frozen=True)
class TECRun:
    """All results of a prescribed-stroke TEC vehicle run (SI).

    Attributes
    ----------
    resolved : ResolvedVehicle
    trials : dict name -> SteadyCycle
        The design (``"design"``) and each variant at their drives' twist commands.
    labels : dict name -> str
    designs : dict name -> ResolvedVehicle
        What each trial was computed for.
    optimum, grid, free_play_map : the linkage optimisation, its grid and the servo's
        free play amplified over the grid (None without ``[studies.tec_linkage]``)
    free_play : FreePlayComparison or None
    moments : ControlMoments or None
    unsteady : dict name -> SteadyCycle, or None
        ``[studies.unsteady_inflow]``: each trial with Peters' inflow (same twist commands).
    unsteady_designs : dict name -> ResolvedVehicle, or None
        What each of those was computed for.
    flexible : dict (trial, inflow) -> SteadyCycle, or None
        ``[studies.flexible_wing]``: each trial with twisting wings, ``inflow`` one of
        ``"quasi-steady"``, ``"peters"``.
    flexible_designs : dict (trial, inflow) -> ResolvedVehicle, or None
        What each of those was computed for.
    """

    resolved: ResolvedVehicle
    trials: dict
    labels: dict
    designs: dict
    optimum: object | None
    grid: object | None
    free_play_map: object | None
    free_play: FreePlayComparison | None
    moments: ControlMoments | None
    unsteady: dict | None = None
    unsteady_designs: dict | None = None
    flexible: dict | None = None
    flexible_designs: dict | None = None

    @property
    def success(self) -> bool:
        """Every steady state (and the optimisation) succeeded."""
        ok = all(c.success for c in self.trials.values())
        if self.optimum is not None:
            ok = ok and self.optimum.success
        if self.free_play is not None:
            ok = ok and all(c.success for m in self.free_play.cycles.values() for c in m.values())
        if self.moments is not None:
            ok = ok and self.moments.success
        if self.unsteady is not None:
            ok = ok and all(c.success for c in self.unsteady.values())
        if self.flexible is not None:
            ok = ok and all(c.success for c in self.flexible.values())
        return ok


@stored_jit
def _cycle_signals(system, ts, ys):
    outs = jax.vmap(system.outputs)(ts, ys)
    loads = jax.vmap(system.body_loads)(ts, ys)
    return outs, loads["force_B"], loads["torque_B"]


#: The aerodynamics of ``[studies.flexible_wing]``'s two cycles per trial.
FLEXIBLE_MODELS = ("quasi-steady", "peters")


def shoulders(spacing: float, height: float) -> np.ndarray:
    """Shoulder positions of the (left, right) wing relative to the centre of mass in body
    axes [m], (2, 3): ``(0, ±spacing/2, height)``."""
    return np.array([[0.0, spacing / 2, height], [0.0, -spacing / 2, height]])


def design_shoulders(design) -> np.ndarray:
    """The shoulders of a TEC design relative to the centre of mass [m], (2, 3):
    ``[studies.control_moments]``'s spacing and height, else the linkage's shaft spacing
    at the centre of mass's height."""
    cm = design.studies.control_moments
    spacing = (cm.shoulder_spacing if cm is not None else None) or design.transmission.shaft_spacing
    height = cm.shoulder_height if cm is not None else 0.0
    return shoulders(spacing, height)


def steady_cycle(system, solver, shoulders_B) -> SteadyCycle:
    """The periodic steady state of a prescribed-stroke system and its cycle signals.

    Parameters
    ----------
    system : PrescribedStrokeSystem
    solver : the design's ``[solver]`` table
    shoulders_B : (2, 3) shoulder positions relative to the centre of mass [m]
    """
    model = arrays_as_leaves(system)
    sol = solve(model, solver)
    ts, ys = jnp.asarray(sol.time), jnp.asarray(sol.state)
    outs, f, tq = _cycle_signals(model, ts, ys)
    return SteadyCycle(sol, np.asarray(sol.time), {k: np.asarray(v) for k, v in outs.items()},
                       np.asarray(f), np.asarray(tq), np.asarray(shoulders_B, dtype=float))  # fmt: skip


def with_twists(system, twist_left: float, twist_right: float):
    """The system with its servos commanded to hold these main-shaft twists [rad]."""
    p = system.pitch
    cmd = jnp.stack([p.command_for(jnp.asarray(twist_left, dtype=float)),
                     p.command_for(jnp.asarray(twist_right, dtype=float))])  # fmt: skip
    return eqx.tree_at(lambda s: s.pitch.command, system, cmd)


def initial_design(system):
    """The system with each servo on its main shaft (the thesis's initial design: the
    shaft is the arm, so the servo's free play reaches the root unreduced), holding the
    same twists."""
    chi, _ = system.pitch.twist(system.pitch.command)
    direct = eqx.tree_at(lambda s: s.pitch.direct, system, jnp.asarray(1.0))
    return eqx.tree_at(lambda s: s.pitch.command, direct, chi)


def without_free_play(system):
    """The system with the servos' backlash removed (same smoothing: the law is then the
    linear root spring exactly)."""
    return eqx.tree_at(lambda s: s.pitch.servo.backlash, system, jnp.asarray(0.0))


def trial_designs(resolved: ResolvedVehicle) -> list[tuple[str, str, ResolvedVehicle]]:
    """``(name, label, resolved)`` of the design itself (``"design"``) and each variant."""
    d = resolved.design
    out = [("design", d.meta.description or d.meta.name, resolved)]
    return out + [(v.name, v.label or v.name, v.resolved) for v in resolved.variants]


def run_tec_vehicle(resolved: ResolvedVehicle, progress=None) -> TECRun:
    """Every study of a prescribed-stroke TEC design (see the module docstring).

    Parameters
    ----------
    resolved : ResolvedVehicle
    progress : callable(str) or None
        Called with a short message before each step.
    """
    say = progress or (lambda _msg: None)
    d = resolved.design
    st = d.studies
    cm = st.control_moments
    arms = design_shoulders(d)

    trials, labels, designs = {}, {}, {}
    for name, label, r in trial_designs(resolved):
        say(f"steady cycle, {name}")
        trials[name] = steady_cycle(r.system, r.design.solver, arms)
        labels[name], designs[name] = label, r

    optimum = grid = fp_map = None
    if st.tec_linkage is not None:
        from wingbeat.studies.tec_design import free_play_map, optimise_tec, tec_grid

        say("linkage optimisation")
        t, lim = d.transmission, d.actuator.angle_range
        s = st.tec_linkage
        optimum = optimise_tec(t.shaft_length, t.design_twist, turning_limit=lim,
                               max_length_difference=s.max_length_difference)  # fmt: skip
        g = np.linspace(s.theta_min, lim, s.grid_points)
        grid = tec_grid(t.shaft_length, t.design_twist, g, g, turning_limit=lim,
                        max_length_difference=s.max_length_difference)  # fmt: skip
        fp_map = free_play_map(grid, d.actuator.backlash, optimum)

    free = None
    if st.free_play is not None:
        cycles = {}
        for twist in st.free_play.twists:
            base = with_twists(resolved.system, twist, twist)
            say(f"free play at {np.degrees(twist):g} deg twist")
            cycles[float(twist)] = {
                "no_free_play": steady_cycle(without_free_play(base), d.solver, arms),
                "free_play": steady_cycle(base, d.solver, arms),
                "initial_design": steady_cycle(initial_design(base), d.solver, arms),
            }
        free = FreePlayComparison(cycles, st.free_play.harmonics)

    moments = None
    if cm is not None:
        r = next(t for n, _, t in trial_designs(resolved) if n == cm.trial)
        say(f"control moments, {cm.trial}")
        neutral = steady_cycle(with_twists(r.system, 0.0, 0.0), r.design.solver, arms)
        cycles = {}
        for name, (ml, mr) in cm.inputs.items():
            say(f"control moments, {name} input")
            sysn = with_twists(r.system, cm.twist * ml, cm.twist * mr)
            cycles[name] = steady_cycle(sysn, r.design.solver, arms)
        moments = ControlMoments(cm.trial, cm.twist, {k: tuple(v) for k, v in cm.inputs.items()},
                                 neutral, cycles)  # fmt: skip
    unsteady = unsteady_designs = None
    if st.unsteady_inflow is not None:
        unsteady, unsteady_designs = {}, {}
        for name, _, r in trial_designs(resolved):
            say(f"steady cycle with Peters inflow, {name}")
            ru = resolve(unsteady_inflow_design(r.design), r.source)
            unsteady[name] = steady_cycle(ru.system, ru.design.solver, arms)
            unsteady_designs[name] = ru
    flexible = flexible_designs = None
    if st.flexible_wing is not None:
        flexible, flexible_designs = {}, {}
        for name, _, r in trial_designs(resolved):
            for inflow in FLEXIBLE_MODELS:
                say(f"steady cycle of the twisting wing, {inflow}, {name}")
                rf = resolve(flexible_wing_design(r.design, inflow), r.source)
                flexible[name, inflow] = steady_cycle(rf.system, rf.design.solver, arms)
                flexible_designs[name, inflow] = rf
    return TECRun(resolved, trials, labels, designs, optimum, grid, fp_map, free, moments,
                  unsteady, unsteady_designs, flexible, flexible_designs)  # fmt: skip


def calibrate_root_stiffness(resolved: ResolvedVehicle, target_aoa: float, k0: float,
                             rel_tol: float = 1e-4, max_evaluations: int = 40):  # fmt: skip
    """The root stiffness [N m/rad] at which the wings meet the air at ``target_aoa`` [rad]
    at mid-stroke (mean of both wings and both half-strokes), at zero twist.

    A rigid wing pitching on a root spring stands for a flexible wing whose stiffness the
    thesis does not print; the mid-stroke angle of attack is a kinematic target (about
    45° on insect-scale flapping wings), so the thrust stays a prediction. Brent's method
    (:func:`scipy.optimize.brentq`) on ``log k``, bracketed by doubling from ``k0``: a
    stiffer root pitches less, so the angle of attack rises monotonically with k.

    Returns
    -------
    (k, achieved angle of attack [rad], message, success)
    """
    from scipy.optimize import brentq

    base = with_twists(resolved.system, 0.0, 0.0)
    d = resolved.design
    arms = shoulders(d.transmission.shaft_spacing, 0.0)
    count = [0]

    def aoa(logk):
        count[0] += 1
        k = float(np.exp(logk))
        sysk = eqx.tree_at(lambda s: tuple(w.hinge_stiffness for w in s.wings), base,
                           tuple(jnp.asarray(k) for _ in base.wings))  # fmt: skip
        c = steady_cycle(sysk, d.solver, arms)
        if not c.success:
            return float("nan")
        return float(np.mean(c.mid_stroke_angle_of_attack)) - target_aoa

    lo = hi = float(np.log(k0))
    f_lo = f_hi = aoa(lo)
    for _ in range(12):  # bracket: the sign changes between lo and hi
        if not np.isfinite(f_lo):
            break
        if f_lo > 0:
            lo -= np.log(2.0)
            f_lo = aoa(lo)
        if f_hi < 0:
            hi += np.log(2.0)
            f_hi = aoa(hi)
        if f_lo <= 0 <= f_hi:
            break
    if not (np.isfinite(f_lo) and np.isfinite(f_hi) and f_lo <= 0 <= f_hi):
        return (
            float(np.exp(lo)),
            float("nan"),
            "could not bracket the target angle of attack",
            False,
        )
    logk, res = brentq(aoa, lo, hi, xtol=rel_tol, maxiter=max_evaluations, full_output=True)
    k = float(np.exp(logk))
    achieved = aoa(logk) + target_aoa
    msg = f"converged in {count[0]} steady states" if res.converged else res.flag
    return k, achieved, msg, bool(res.converged)
