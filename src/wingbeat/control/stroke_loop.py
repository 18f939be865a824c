"""Stroke-by-stroke control of the stroke amplitude through the drive amplitude.

Yan, Wood, Avadhanula, Sitti & Fearing (2001): a thorax driven at resonance lags its
actuation by 90°, so control acts stroke by stroke rather than within a stroke. The loop
here measures one number per stroke (period) — by default the half stroke amplitude
``A_k = ½ (max φ − min φ)`` of wing 0 over period k — and changes the amplitude ``u`` [V]
of the sinusoidal drives once per period to hold ``A_k`` at a target.

**Command.** Every drive of the system must be a
:class:`~wingbeat.dynamics.flapping.SinusoidalVoltage`. The one command ``u`` is drive 0's
amplitude; drive ``j`` gets ``u · a_j / a_0`` (``a_j`` its amplitude in the system as
given), so the ratios and signs of the drives' amplitudes are kept, and their offsets,
frequencies and phases are left as they are. ``u`` is held constant over a period and
clipped to the actuator's range ``[u_min, u_max]``.

**Law (velocity form of a PD).** With ``e_k = target − A_k`` and the drive frequency
``f = 1/T`` [Hz],

    u_{k+1} = clip(u_k + K_p e_k + K_d (e_k − e_{k−1}) f,  u_min, u_max),   e_{−1} = 0,

i.e. :meth:`PDController.command(e_k, (e_k − e_{k−1}) f) <wingbeat.control.pd.PDController.command>`
is the *change* of the command per stroke (K_p [V/rad], K_d [V·s/rad]). Summed over the
strokes (while unclipped) this is ``u_{k+1} = u_0 + K_p Σ_{j≤k} e_j + K_d f e_k``: a PI on
the amplitude error, K_p being the integral gain per stroke and ``K_d f`` the proportional
one. The integral action is what holds the target exactly: at a fixed point ``Δu = 0``,
which with ``e_k = e_{k−1}`` needs ``e = 0``. A per-stroke P on u itself,
``u_{k+1} = K_p e_k``, would settle where ``A = G K_p (target − A)``, an error
``target / (1 + G K_p)`` that never vanishes. Clipping each step is also the loop's
anti-windup: the command never runs past a limit it is held at.

**Gain rule** (:func:`stroke_loop_gains`). In the quasi-steady limit — the plant's
transient dies within a stroke, so the amplitude over period k is set by ``u_k`` alone,
``A_k = G u_k (+ const)`` with ``G = dA/du`` [rad/V] — the error obeys

    e_{k+1} = (1 − a − b) e_k + b e_{k−1},    a = G K_p,  b = G K_d f.

With ``b = 0`` it falls by ``1 − a`` per stroke: ``K_p = fraction / G`` removes
``fraction`` of the error each stroke, monotonically for ``0 < fraction ≤ 1``, alternating
in sign for ``1 < fraction < 2``, and the loop is unstable outside ``|1 − fraction| < 1``.
With ``b ≠ 0`` the roots of ``z² − (1 − a − b) z − b`` must lie in the unit circle
(Jury): ``a > 0``, ``|b| < 1``, ``a + 2b < 2``. A lightly damped (resonant) thorax does not
settle within a stroke: its amplitude envelope decays by about ``exp(−π/Q)`` per period at
resonance, so the measured amplitude lags the command by several strokes, and the rule
then only gives a starting point (take a smaller ``fraction``; check by simulation).

:func:`simulate_stroke_loop` integrates one period at a time with diffrax (Tsit5,
adaptive). The drive amplitude enters the compiled period program as a traced argument,
so it compiles once for a loop and every further stroke reuses it. The system is never
modified: each period's system is a copy made with :func:`equinox.tree_at`. A failed
period (step limit, non-finite state or measurement) ends the run with ``success = False``
and a message naming the stroke.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
from wingbeat.control.pd import PDController
from wingbeat.dynamics.flapping import SinusoidalVoltage
from wingbeat.errors import ParameterError
from wingbeat.programs import stored_jit

__all__ = [
    "StrokeAmplitudeLoop",
    "StrokeLoopRun",
    "simulate_stroke_loop",
    "stroke_half_amplitude",
    "stroke_loop_gains",
]


def _number(key: str, value, unit: str) -> float:
    if isinstance(value, bool):
        raise ParameterError(key, value, "must be a number", f"a float {unit}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(key, value, "must be a number", f"a float {unit}") from None
    if not math.isfinite(v):
        raise ParameterError(key, value, "must be finite", f"a float {unit}")
    return v


def stroke_half_amplitude(system, time, state):
    """Half the peak-to-peak of wing 0's stroke angle φ over the samples [rad].

    The default measurement of :class:`StrokeAmplitudeLoop`: ``½ (max φ − min φ)`` of the
    sampled ``φ = system.kinematics.wing_angles(q)[0, 0]``, ``q`` being the first
    ``len(system.coordinate_names)`` state components. Sampled extremes: for a sinusoid over
    n evenly spaced samples the value is low by at most ``1 − cos(π/(n − 1))`` of the
    amplitude (1.2e-4 at n = 201).

    Parameters
    ----------
    system : the forced system (``kinematics.wing_angles``, ``coordinate_names``)
    time : array (n,)
        Sample times [s] (unused; part of the measurement signature).
    state : array (n, m)
        States at ``time`` [SI].

    Returns
    -------
    scalar array [rad]
    """
    del time
    phi = _wing0_stroke(system, state)
    return 0.5 * (jnp.max(phi) - jnp.min(phi))


def _wing0_stroke(system, state):
    n = len(system.coordinate_names)
    return jax.vmap(lambda y: system.kinematics.wing_angles(y[:n])[0, 0])(state)


class StrokeAmplitudeLoop(eqx.Module):
    """A drive-amplitude loop closed once per stroke (see the module docstring).

    Parameters
    ----------
    system : forced system
        The protocol of :class:`~wingbeat.dynamics.flapping.FlappingSystem`:
        ``vector_field(t, y, args)``, ``initial_state()``, ``period`` [s],
        ``coordinate_names`` and ``kinematics.wing_angles(q)`` (→ (n_wings, 2) of (φ, ψ)
        [rad]); ``drives`` a tuple of :class:`SinusoidalVoltage`, drive 0's amplitude
        non-zero. All drive amplitudes are scaled by the command u (drive j gets
        ``u · a_j / a_0``).
    controller : PDController
        K_p [V/rad], K_d [V·s/rad]; its command is the change of u per stroke.
    target : float
        The target of the measured quantity (by default the half stroke amplitude) [rad],
        > 0.
    u0 : float
        The drive amplitude of the first stroke [V], in ``[u_min, u_max]``.
    u_min, u_max : float
        The actuator's allowed drive amplitude [V], ``u_min < u_max``; the command is
        clipped to it.
    measure : callable ``(system, time (n,), state (n, m)) -> scalar`` or None
        The per-stroke quantity [rad] from the period's samples (jittable); None is
        :func:`stroke_half_amplitude`.
    samples_per_period : int
        Samples over each period, both ends included (≥ 3).

    Raises
    ------
    ParameterError
        Named by the field: ``system`` (no period, a drive that is not sinusoidal, drive
        0's amplitude zero), ``controller``, ``target``, ``u0``, ``u_min``, ``u_max``,
        ``measure``, ``samples_per_period``.
    """

    system: eqx.Module
    controller: PDController
    target: float
    u0: float
    u_min: float
    u_max: float
    measure: Callable | None = None
    samples_per_period: int = 201

    def __check_init__(self):
        period = getattr(self.system, "period", None)
        if period is None or not (float(period) > 0 and math.isfinite(float(period))):
            raise ParameterError(
                "system", type(self.system).__name__, "has no forcing period",
                "a system driven by SinusoidalVoltage drives (period > 0 s)",
            )  # fmt: skip
        drives = tuple(getattr(self.system, "drives", ()))
        if not drives or not all(isinstance(d, SinusoidalVoltage) for d in drives):
            raise ParameterError(
                "system", [type(d).__name__ for d in drives],
                "the loop scales sinusoidal drive amplitudes", "drives all SinusoidalVoltage",
            )  # fmt: skip
        if float(drives[0].amplitude) == 0.0:
            raise ParameterError(
                "system", float(drives[0].amplitude), "drive 0's amplitude is zero",
                "a non-zero drive 0 amplitude (it sets the ratios a_j / a_0) [V]",
            )  # fmt: skip
        if not isinstance(self.controller, PDController):
            raise ParameterError("controller", self.controller, "must be a PDController")
        target = _number("target", self.target, "[rad]")
        if target <= 0:
            raise ParameterError("target", self.target, "must be positive", "a float > 0 [rad]")
        lo = _number("u_min", self.u_min, "[V]")
        hi = _number("u_max", self.u_max, "[V]")
        if not hi > lo:
            raise ParameterError("u_max", self.u_max, "must exceed u_min", f"a float > {lo} [V]")
        u0 = _number("u0", self.u0, "[V]")
        if not lo <= u0 <= hi:
            raise ParameterError("u0", self.u0, "outside the actuator's range", f"[{lo}, {hi}] V")
        if self.measure is not None and not callable(self.measure):
            raise ParameterError("measure", self.measure, "must be callable", "(system, t, y)")
        n = self.samples_per_period
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
            raise ParameterError("samples_per_period", n, "must be an integer >= 3")

    @property
    def period(self) -> float:
        """The stroke period T [s] (the system's forcing period)."""
        return float(self.system.period)

    def drive_ratios(self) -> np.ndarray:
        """``a_j / a_0`` of the system's drives [-], shape (n_drives,)."""
        a = np.array([float(d.amplitude) for d in self.system.drives])
        return a / a[0]

    def system_at(self, u):
        """The system with drive j's amplitude set to ``u · a_j / a_0`` (u [V]; a copy)."""
        return _with_amplitude(self.system, u, self.drive_ratios())


def _with_amplitude(system, u, ratios):
    """A copy of ``system`` whose drive j has amplitude ``u · ratios[j]`` (u may be traced)."""
    drives = tuple(
        eqx.tree_at(lambda d: d.amplitude, d, u * ratios[j]) for j, d in enumerate(system.drives)
    )
    return eqx.tree_at(lambda s: s.drives, system, drives)


def stroke_loop_gains(
    gain: float, fraction: float = 0.5, derivative: float = 0.0, frequency: float | None = None
) -> PDController:
    """PD gains of the stroke loop from the plant's amplitude gain (quasi-steady rule).

    ``K_p = fraction / G`` removes ``fraction`` of the amplitude error per stroke when the
    plant settles within a stroke (``A_k = G u_k``; module docstring);
    ``K_d = derivative / (G f)`` feeds back ``derivative`` of the error's change per
    stroke. The quasi-steady error recursion ``e_{k+1} = (1 − a − b) e_k + b e_{k−1}``
    (``a = fraction``, ``b = derivative``) is stable iff ``a > 0``, ``|b| < 1`` and
    ``a + 2b < 2``; with ``b = 0``, iff ``0 < fraction < 2``.

    Parameters
    ----------
    gain : float
        G = dA/du [rad/V], > 0 (e.g. from two steady states or a linear model).
    fraction : float
        a [-], in (0, 2).
    derivative : float
        b [-], with ``|b| < 1`` and ``fraction + 2 b < 2``.
    frequency : float or None
        The drive frequency f [Hz], > 0; needed when ``derivative`` is not 0.

    Returns
    -------
    PDController
        K_p [V/rad], K_d [V·s/rad].

    Raises
    ------
    ParameterError
        Named by the argument out of range.
    """
    g = _number("gain", gain, "[rad/V]")
    if g <= 0:
        raise ParameterError("gain", gain, "must be positive", "G = dA/du > 0 [rad/V]")
    a = _number("fraction", fraction, "[-]")
    if not 0.0 < a < 2.0:
        raise ParameterError(
            "fraction", fraction, "quasi-steady loop unstable (|1 - fraction| >= 1)", "(0, 2)"
        )
    b = _number("derivative", derivative, "[-]")
    if not (abs(b) < 1.0 and a + 2.0 * b < 2.0):
        raise ParameterError(
            "derivative", derivative, "quasi-steady loop unstable",
            f"|derivative| < 1 and derivative < (2 - fraction)/2 = {(2.0 - a) / 2.0:g}",
        )  # fmt: skip
    kd = 0.0
    if b != 0.0:
        if frequency is None:
            raise ParameterError("frequency", frequency, "needed with a derivative", "f > 0 [Hz]")
        f = _number("frequency", frequency, "[Hz]")
        if f <= 0:
            raise ParameterError("frequency", frequency, "must be positive", "f > 0 [Hz]")
        kd = b / (g * f)
    return PDController(proportional_gain=a / g, derivative_gain=kd)


# ----------------------------------------------------------------------------------------
# the run
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StrokeLoopRun:
    """A stroke-loop run: per-stroke arrays (N,) and the sampled history (M,), SI.

    Attributes
    ----------
    stroke : int array (N,)
        Stroke index k (period k is ``[k T, (k + 1) T]``).
    command : (N,)
        u_k, the drive amplitude held over stroke k [V].
    amplitude : (N,)
        A_k, the measured quantity over stroke k [rad].
    error : (N,)
        e_k = target − A_k [rad].
    saturation : int array (N,)
        +1 if the update after stroke k was clipped at u_max, −1 at u_min, else 0.
    next_command : float
        u_N, the command the loop would apply next [V].
    time : (M,)
        Sample times [s] (each period's samples, shared ends once).
    phi : (M,)
        Wing 0's stroke angle φ at ``time`` [rad].
    drive_amplitude : (M,)
        u(t), piecewise constant (u_k over stroke k) [V].
    final_state : (m,)
        The state at the end of the last completed stroke [SI].
    target, period, u_min, u_max : float
        [rad], [s], [V], [V].
    saturated : bool
        True if any update was clipped.
    settled_stroke : int or None
        The first stroke k from which every |e_j| ≤ ``settle_tolerance · target``
        (j ≥ k), or None.
    success : bool
        Every requested stroke integrated (saturation does not make a run fail).
    message : str
        ``completed …`` with what saturated and when, or the failing stroke and why.
    """

    stroke: np.ndarray
    command: np.ndarray
    amplitude: np.ndarray
    error: np.ndarray
    saturation: np.ndarray
    next_command: float
    time: np.ndarray
    phi: np.ndarray
    drive_amplitude: np.ndarray
    final_state: np.ndarray
    target: float
    period: float
    u_min: float
    u_max: float
    saturated: bool
    settled_stroke: int | None
    success: bool
    message: str

    @property
    def status(self) -> str:
        """``"success"`` or ``"failure"``."""
        return "success" if self.success else "failure"

    def to_xarray(self) -> xr.Dataset:
        """Dataset over ``stroke`` and ``time``; ``units`` and ``long_name`` on each variable."""
        s, t = ("stroke",), ("time",)
        data = {
            "command": (s, self.command, {"units": "V", "long_name": "drive amplitude u_k"}),
            "amplitude": (s, self.amplitude, {"units": "rad", "long_name": "measured A_k"}),
            "error": (s, self.error, {"units": "rad", "long_name": "error target - A_k"}),
            "saturation": (s, self.saturation, {
                "units": "1", "long_name": "update clipped: +1 at u_max, -1 at u_min"}),
            "phi": (t, self.phi, {"units": "rad", "long_name": "wing 0 stroke angle"}),
            "drive_amplitude": (t, self.drive_amplitude, {
                "units": "V", "long_name": "drive amplitude u(t)"}),
        }  # fmt: skip
        coords = {
            "stroke": (s, self.stroke, {"units": "1", "long_name": "stroke index"}),
            "time": (t, self.time, {"units": "s", "long_name": "time"}),
        }
        attrs = {
            "status": self.status, "success": int(self.success), "message": self.message,
            "target_rad": self.target, "period_s": self.period, "u_min_V": self.u_min,
            "u_max_V": self.u_max, "next_command_V": self.next_command,
            "saturated": int(self.saturated),
            "settled_stroke": -1 if self.settled_stroke is None else self.settled_stroke,
        }  # fmt: skip
        return xr.Dataset(data, coords=coords, attrs=attrs)


def _arrays(tree):
    """Python/NumPy float leaves as JAX arrays: loops that differ only in numbers then
    share one compiled period program."""
    return jax.tree_util.tree_map(
        lambda x: jnp.asarray(float(x)) if isinstance(x, float | np.floating) else x, tree
    )


@stored_jit
def _period(system, ratios, y0, t0, u, measure, samples, rtol, atol, max_steps):
    """One stroke at drive amplitude ``u`` (traced) from state ``y0`` at ``t0`` [s]."""
    sys_k = _with_amplitude(system, u, ratios)
    period = sys_k.period
    t1 = t0 + period
    ts = t0 + period * jnp.linspace(0.0, 1.0, samples)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(sys_k.vector_field),
        diffrax.Tsit5(),
        t0,
        t1,
        period / 200,
        y0,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(
            rtol=rtol, atol=atol, dtmin=period * 1e-10, force_dtmin=False
        ),
        max_steps=max_steps,
        throw=False,
    )
    ys = sol.ys
    value = (stroke_half_amplitude if measure is None else measure)(sys_k, ts, ys)
    solved = sol.result == diffrax.RESULTS.successful
    steps = sol.result == diffrax.RESULTS.max_steps_reached
    finite = jnp.all(jnp.isfinite(ys))
    return ts, ys, _wing0_stroke(sys_k, ys), value, solved, steps, finite


def _strokes_text(ks) -> str:
    ks = [int(k) for k in ks]
    if len(ks) == 1:
        return f"after stroke {ks[0]}"
    return f"after {len(ks)} strokes (first {ks[0]}, last {ks[-1]})"


def simulate_stroke_loop(
    loop: StrokeAmplitudeLoop,
    strokes: int,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    max_steps: int = 100_000,
    settle_tolerance: float = 1e-3,
    y0=None,
) -> StrokeLoopRun:
    """Run the stroke loop for ``strokes`` periods (module docstring for the law).

    Stroke k integrates ``[k T, (k + 1) T]`` at drive amplitude u_k, measures A_k, and
    sets ``u_{k+1} = clip(u_k + controller.command(e_k, (e_k − e_{k−1}) / T))``.

    Parameters
    ----------
    loop : StrokeAmplitudeLoop
    strokes : int
        Number of periods N, ≥ 1.
    rtol, atol : float
        diffrax step-size tolerances (relative [-], absolute [SI of the state]).
    max_steps : int
        Step limit per period.
    settle_tolerance : float
        |e| ≤ ``settle_tolerance · target`` counts as settled [-], > 0.
    y0 : array (m,) or None
        The state at t = 0 [SI]; None is ``loop.system.initial_state()``.

    Returns
    -------
    StrokeLoopRun
        ``success = False`` with the stroke named in ``message`` if a period fails (step
        limit, non-finite state or measurement); the arrays then hold the strokes before.

    Raises
    ------
    ParameterError
        ``strokes`` not an integer ≥ 1, ``settle_tolerance`` not > 0, ``y0`` of the wrong
        shape.
    """
    if isinstance(strokes, bool) or not isinstance(strokes, int | np.integer) or strokes < 1:
        raise ParameterError("strokes", strokes, "must be an integer >= 1")
    tol = _number("settle_tolerance", settle_tolerance, "[-]")
    if tol <= 0:
        raise ParameterError("settle_tolerance", settle_tolerance, "must be positive", "> 0")
    system = loop.system
    y = jnp.asarray(system.initial_state() if y0 is None else y0, dtype=float)
    m = len(system.initial_state())
    if y.shape != (m,):
        raise ParameterError("y0", y.shape, "wrong shape", f"({m},)")

    period, target = loop.period, float(loop.target)
    lo, hi = float(loop.u_min), float(loop.u_max)
    model = _arrays(system)
    ratios = jnp.asarray(loop.drive_ratios())
    n = loop.samples_per_period
    u, e_prev = float(loop.u0), 0.0
    rows, times, phis, drive, end, failure = [], [], [], [], None, None
    for k in range(int(strokes)):
        ts, ys, phi, value, solved, steps, finite = _period(
            model, ratios, y, jnp.asarray(k * period), jnp.asarray(u), loop.measure, n,
            rtol, atol, max_steps,
        )  # fmt: skip
        a = float(value)
        if bool(steps):  # (the samples past the stop are inf: check the step limit first)
            failure = f"stroke {k}: step limit ({max_steps} steps per period) reached"
        elif not bool(finite):
            failure = f"stroke {k}: non-finite state"
        elif not bool(solved):
            failure = f"stroke {k}: integration failed (step size below dtmin)"
        elif not math.isfinite(a):
            failure = f"stroke {k}: the measured amplitude is not finite"
        if failure:
            break
        e = target - a
        raw = u + float(loop.controller.command(e, (e - e_prev) / period))
        rows.append((k, u, a, e, 1 if raw > hi else (-1 if raw < lo else 0)))
        ts, phi = np.asarray(ts), np.asarray(phi)
        times.append(ts[:-1])  # a period's end is the next one's start: kept once
        phis.append(phi[:-1])
        drive.append(np.full(n - 1, u))
        end = (ts[-1], phi[-1], u)
        y, u, e_prev = ys[-1], min(max(raw, lo), hi), e
    if end is not None:
        times.append(np.array([end[0]]))
        phis.append(np.array([end[1]]))
        drive.append(np.array([end[2]]))
    return _run(loop, rows, times, phis, drive, np.asarray(y), u, failure, tol, strokes)


def _run(loop, rows, times, phis, drive, y, u_next, failure, tol, strokes) -> StrokeLoopRun:
    target, lo, hi = float(loop.target), float(loop.u_min), float(loop.u_max)
    k, u, a, e, sat = (np.array(c) for c in zip(*rows, strict=True)) if rows else (
        np.zeros(0, int), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, int))  # fmt: skip
    outside = np.nonzero(np.abs(e) > tol * target)[0]
    settled = None
    if e.size and (outside.size == 0 or outside[-1] < e.size - 1):
        settled = 0 if outside.size == 0 else int(outside[-1]) + 1
    notes = []
    for side, bound, name in ((1, hi, "u_max"), (-1, lo, "u_min")):
        ks = k[sat == side]
        if ks.size:
            notes.append(f"the command saturated at {name} = {bound:g} V {_strokes_text(ks)}")
    if sat.size and sat[-1] == 1 and e[-1] > tol * target:
        notes.append(f"the target {target:g} rad is above what u_max gives ({a[-1]:.6g} rad)")
    if sat.size and sat[-1] == -1 and e[-1] < -tol * target:
        notes.append(f"the target {target:g} rad is below what u_min gives ({a[-1]:.6g} rad)")
    message = failure or f"completed {strokes} strokes"
    if notes:
        message += "; " + "; ".join(notes)
    return StrokeLoopRun(
        stroke=k.astype(int), command=u.astype(float), amplitude=a.astype(float),
        error=e.astype(float), saturation=sat.astype(int), next_command=float(u_next),
        time=np.concatenate(times) if times else np.zeros(0),
        phi=np.concatenate(phis) if phis else np.zeros(0),
        drive_amplitude=np.concatenate(drive) if drive else np.zeros(0),
        final_state=y, target=target, period=loop.period, u_min=lo, u_max=hi,
        saturated=bool(np.any(sat != 0)), settled_stroke=settled,
        success=failure is None, message=message,
    )  # fmt: skip
