"""Simulate a force-tracking loop and measure how well it tracks.

:func:`simulate_force_tracking` integrates a
:class:`~wingbeat.control.force_loop.ForceTrackingLoop` (diffrax Tsit5, adaptive, with the
steps clipped onto the reference's corners, where the command jumps: a sawtooth's rate
jumps twice a period and the PD's derivative term with it) from its initial state and
samples the reference, the sensed force, the command and the error; :func:`tracking_error` gives the
RMS and peak of the error in percent of the reference's peak-to-peak range.
A failed integration is a result with ``success = False``, never an exception.
"""

from __future__ import annotations

from dataclasses import dataclass

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat.analysis.results import COMPLETED, Status
from wingbeat.errors import ParameterError
from wingbeat.programs import stored_jit

__all__ = ["ForceTracking", "simulate_force_tracking", "tracking_error"]


def tracking_error(reference, measured, reference_range: float) -> tuple[float, float]:
    """RMS and peak of ``measured − reference`` in % of ``reference_range``.

    Parameters
    ----------
    reference, measured : array (n,)
        Samples of the reference and the tracked quantity [SI, same unit].
    reference_range : float
        The reference's peak-to-peak range [same unit], > 0.

    Returns
    -------
    (float, float)
        RMS error [%] and peak |error| [%] of the range.
    """
    r = np.asarray(reference, dtype=float)
    y = np.asarray(measured, dtype=float)
    if r.shape != y.shape or r.ndim != 1 or r.size == 0:
        raise ParameterError("measured", y.shape, "must match the reference", f"shape {r.shape}")
    if not (np.isfinite(reference_range) and reference_range > 0):
        raise ParameterError("reference_range", reference_range, "must be positive and finite")
    e = y - r
    return (
        float(100.0 * np.sqrt(np.mean(e * e)) / reference_range),
        float(100.0 * np.max(np.abs(e)) / reference_range),
    )


@dataclass(frozen=True)
class ForceTracking(Status):
    """A simulated force-tracking run (SI arrays, (n,) each).

    Attributes
    ----------
    time : [s]
    reference : r(t) [N]
    force : sensed force F_s(t) [N]
    command : actuator force u(t) [N]
    state : (n, 2) (x [m], ẋ [m/s])
    rms_error_pct, peak_error_pct : float
        RMS and peak of ``F_s − r`` over the run, in % of the reference range.
    success, message
    """

    time: np.ndarray
    reference: np.ndarray
    force: np.ndarray
    command: np.ndarray
    state: np.ndarray
    rms_error_pct: float
    peak_error_pct: float
    success: bool
    message: str

    @property
    def error(self) -> np.ndarray:
        """``F_s − r`` [N]."""
        return self.force - self.reference


@stored_jit
def _solve(loop, y0, ts, jump_ts, rtol, atol):
    pid = diffrax.PIDController(rtol=rtol, atol=atol)
    controller = pid if jump_ts is None else diffrax.ClipStepSizeController(pid, jump_ts=jump_ts)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(loop.vector_field),
        diffrax.Tsit5(),
        ts[0],
        ts[-1],
        (ts[-1] - ts[0]) / 1000,
        y0,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=controller,
        max_steps=1_000_000,
        throw=False,
    )
    ok = (sol.result == diffrax.RESULTS.successful) & jnp.all(jnp.isfinite(sol.ys))
    return sol.ys, ok


def simulate_force_tracking(
    loop, t_end: float, n_samples: int = 4001, rtol: float = 1e-9, atol: float = 1e-12
) -> ForceTracking:
    """Run ``loop`` from its initial state to ``t_end`` [s] and measure the tracking.

    Parameters
    ----------
    loop : ForceTrackingLoop
        Or any loop with ``vector_field``, ``initial_state()``, ``reference`` (with a
        ``range``), ``sensed_force(y)`` and ``command(t, y)``.
    t_end : float
        [s], > 0.
    n_samples : int
        Evenly spaced samples, both ends included (the error metrics use them).
    rtol, atol : float
        Step-size tolerances.

    Returns
    -------
    ForceTracking
    """
    if not (np.isfinite(t_end) and t_end > 0):
        raise ParameterError("t_end", t_end, "must be positive and finite", "> 0 [s]")
    ts = jnp.linspace(0.0, float(t_end), int(n_samples))
    corners = (
        loop.reference.corner_times(float(t_end)) if hasattr(loop.reference, "corner_times") else ()
    )
    jump_ts = jnp.asarray(corners) if len(corners) else None
    ys, ok = _solve(loop, loop.initial_state(), ts, jump_ts, rtol, atol)
    t, y, ok = np.asarray(ts), np.asarray(ys), bool(ok)
    ref = np.asarray(jax.vmap(loop.reference)(t))
    force = np.asarray(loop.sensed_force(y))
    command = np.asarray(jax.vmap(loop.command)(t, y))
    rms, peak = tracking_error(ref, force, float(loop.reference.range))
    return ForceTracking(
        time=t,
        reference=ref,
        force=force,
        command=command,
        state=y,
        rms_error_pct=rms if ok else float("nan"),
        peak_error_pct=peak if ok else float("nan"),
        success=ok,
        message=COMPLETED if ok else "integration failed (step limit or non-finite state)",
    )
