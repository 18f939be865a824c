"""The sweep point protocol: how a design is evaluated at one point of ``wingbeat sweep``.

Its own module so that the study modules that define points (:mod:`.vehicle`,
:mod:`.crank_drive`) and the sweep engine that runs them (:mod:`.sweep`) import it from
below, not from each other.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = ["PointProtocol"]


@dataclass(frozen=True)
class PointProtocol:
    """How a design is evaluated at a sweep point (chosen by :func:`wingbeat.studies.vehicle.sweep_point`).

    Attributes
    ----------
    build : callable resolved -> model (periodically forced, with ``period``, unless
        ``evaluate`` is given)
    y_guess : callable model -> initial state
    metrics : callable (model, ts, ys) -> dict name -> scalar (jittable, SI)
    units : dict name -> unit string
    solver : callable resolved -> dict of periodic_steady_state_batch keyword arguments
    evaluate : callable (dynamic, static) -> (dict name -> (n,) array, ok (n,) bool), optional
        A batched evaluation of the stacked models (:func:`stack_models`) that replaces
        the forced-periodic solve, for models with their own orbit solver (autonomous
        crank drives). ``y_guess``, ``metrics`` and ``solver`` are then unused, and the
        sweep options ``transient_periods`` and ``warm_start`` do not apply.
    failure : str
        The reason recorded for a point whose ``ok`` is False (with ``evaluate``).
    """

    build: Callable
    y_guess: Callable | None
    metrics: Callable | None
    units: dict
    solver: Callable = field(default=lambda resolved: {})
    evaluate: Callable | None = None
    failure: str = "no steady state"
