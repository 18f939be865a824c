"""The vocabulary every solver result shares: ``success``, ``message`` and ``status``.

Every result (simulations, periodic steady states, orbits, cycles, calibrations) is a
frozen dataclass with

- ``success`` — bool: the solver reached what it was asked for;
- ``message`` — one line for a person: :data:`CONVERGED` or :data:`COMPLETED` on
  success, otherwise the reason (never empty);
- ``status`` — ``"success"`` or ``"failure"`` (:class:`Status`), for files and tables.

A failed solve is a result with ``success = False``, never an exception: bad *input*
raises (:mod:`wingbeat.errors`), a numerical failure is reported.
"""

from __future__ import annotations

CONVERGED = "converged"
"""Message of a steady-state, orbit or calibration solve that converged."""
COMPLETED = "completed"
"""Message of a simulation that reached its end time."""


class Status:
    """Mixin for result dataclasses with ``success`` and ``message`` fields."""

    @property
    def status(self) -> str:
        """``"success"`` or ``"failure"``."""
        return "success" if self.success else "failure"

    def status_attrs(self) -> dict:
        """``status``, ``success`` (0/1) and ``message``, for netCDF attributes."""
        return {"status": self.status, "success": int(self.success), "message": self.message}
