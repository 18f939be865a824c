"""The differential-lock study (``[studies.differential_lock]``): every variant of a
balance-bar-differential design solved with the differential free ("parity", the Drag
PARITy of Sreetharan & Wood) and locked ("baseline", φ_L = φ_R by a Lagrange multiplier:
a conventional transmission), and the cycle-level comparisons of the two.

:func:`run_differential_lock` calls the solvers and returns a frozen
:class:`DifferentialLockRun`; :mod:`wingbeat.reports.differential_lock` turns it into
tables, figures and files.
"""

from __future__ import annotations

from dataclasses import dataclass

from wingbeat.analysis.periodic import arrays_as_leaves
from wingbeat.design.vehicle import ResolvedVehicle, build_system
from wingbeat.studies.flapping_cycle import YAW, FlappingCycle, flapping_cycle
from wingbeat.studies.steady import solve

MODES = ("parity", "baseline")
"""The differential free (``parity``) and locked (``baseline``)."""

__all__ = ["MODES", "DifferentialLockRun", "locked", "run_differential_lock", "yaw_reduction_pct"]


@dataclass(frozen=True)
class DifferentialLockRun:
    """All results of a differential-lock study (SI).

    Attributes
    ----------
    resolved : ResolvedVehicle
        The design the results were computed for.
    cycles : dict trial -> dict mode -> FlappingCycle
        ``mode`` is ``"parity"`` (differential free) or ``"baseline"`` (locked).
    """

    resolved: ResolvedVehicle
    cycles: dict[str, dict[str, FlappingCycle]]

    @property
    def labels(self) -> dict[str, str]:
        """Trial -> its variant's label (``resolved.trials()``)."""
        return {t.name: t.label for t in self.resolved.trials()}

    @property
    def success(self) -> bool:
        """Every steady state converged."""
        return all(c.success for modes in self.cycles.values() for c in modes.values())


def locked(resolved: ResolvedVehicle):
    """The system of a design with its differential locked (``transmission.lock = true``)."""
    d = resolved.design
    return build_system(d.model_copy(update={"transmission": d.transmission.model_copy(
        update={"lock": True})}))  # fmt: skip


def run_differential_lock(resolved: ResolvedVehicle, progress=None) -> DifferentialLockRun:
    """Periodic steady state of every variant, differential free and locked.

    Parameters
    ----------
    resolved : ResolvedVehicle
        A design with ``[studies.differential_lock]`` (its variants, or itself).
    progress : callable(str) or None
        Called before each solve (for a CLI status line).
    """
    say = progress or (lambda _msg: None)
    cycles: dict[str, dict[str, FlappingCycle]] = {}
    for trial in resolved.trials():
        r = trial.resolved
        cycles[trial.name] = {}
        for mode, system in (("parity", r.system), ("baseline", locked(r))):
            say(f"{trial.name} {mode}")
            model = arrays_as_leaves(system)
            cycles[trial.name][mode] = flapping_cycle(model, solve(model, r.design.solver))
    return DifferentialLockRun(resolved, cycles)


def yaw_reduction_pct(parity: FlappingCycle, baseline: FlappingCycle) -> float:
    """``1 − |PARITy mean yaw| / |baseline mean yaw|`` [%]."""
    b = abs(baseline.mean_torque_B[YAW])
    return float(100.0 * (1.0 - abs(parity.mean_torque_B[YAW]) / b)) if b > 0 else float("nan")
