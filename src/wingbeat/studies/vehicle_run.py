"""The result of a plain vehicle run (:class:`VehicleRun`) and the cycle's outputs.

Its own module, below :mod:`.vehicle` (which dispatches a design to its study) and the
studies that reuse a plain steady state (:mod:`.mfi_thorax`), so that they import it
from below instead of from each other.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from wingbeat.analysis.periodic import PeriodicSolution
from wingbeat.design.vehicle import ResolvedVehicle
from wingbeat.programs import stored_jit
from wingbeat.studies.flapping_cycle import FlappingCycle

__all__ = ["VehicleRun", "cycle_outputs"]


@dataclass(frozen=True)
class VehicleRun:
    """All results of one vehicle run (SI).

    Attributes
    ----------
    resolved : ResolvedVehicle
        The design and system the results were computed for.
    solution : PeriodicSolution
    cycle : FlappingCycle or None
        Wing motion and airframe loads over the steady period (None if it failed).
    outputs : dict name -> array (n,) or (n, k)
        The system's outputs (actuator current, torque, force …; aerodynamic stroke
        torque) at the cycle's samples.
    power : dict name -> array (n,)
        ``actuator``, ``aero`` and ``stored`` power over the cycle [W].
    """

    resolved: ResolvedVehicle
    solution: PeriodicSolution
    cycle: FlappingCycle | None
    outputs: dict
    power: dict

    @property
    def success(self) -> bool:
        """The steady state converged."""
        return self.solution.success

    @property
    def message(self) -> str:
        """The solver's message."""
        return self.solution.message

    @property
    def power_balance_residual(self) -> float:
        """``|∮(P_actuator + P_aero) dt| / |∮ P_aero dt|`` over the cycle [-]: the net work
        left over, relative to the energy the air dissipates. The stored energy returns
        to its start over a period, so this is 0 up to integration and quadrature error
        (trapezoid on the samples); NaN if the solve failed."""
        if self.cycle is None:
            return float("nan")
        t = np.asarray(self.cycle.time)
        pa, pq = np.asarray(self.power["actuator"]), np.asarray(self.power["aero"])
        return float(abs(np.trapezoid(pa + pq, t)) / abs(np.trapezoid(pq, t)))


@stored_jit
def _outputs(system, ts, ys):
    outs = jax.vmap(system.outputs)(ts, ys)
    power = jax.vmap(system.power_balance)(ts, ys)
    return outs, power


def cycle_outputs(system, solution: PeriodicSolution) -> tuple[dict, dict]:
    """The system's outputs and power balance at a solution's samples (numpy arrays)."""
    outs, power = _outputs(system, jnp.asarray(solution.time), jnp.asarray(solution.state))
    return ({k: np.asarray(v) for k, v in outs.items()},
            {k: np.asarray(v) for k, v in power.items()})  # fmt: skip
