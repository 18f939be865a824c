"""The studies of a crank-drive vehicle: a geared motor on a constant supply turning a
crank-slider whose only coordinate is the crank angle. The steady state at the operating
point (sampled in crank angle, Floquet multiplier by Liouville's formula) plus every trade
study the design asks for, and the sweep point of ``wingbeat sweep``.

A :class:`~wingbeat.dynamics.crank_drive.CrankDrive` (every bundled crank case) runs on
the CasADi engine (:mod:`wingbeat.analysis.crank_engine`: the steady cycle, the start-up
transient and the gear-ratio study; the phase portraits and the aerodynamic torque cycle
are numpy), so a run compiles no JAX program; another crank system (a
:class:`~wingbeat.dynamics.flapping.FlappingSystem` with one crank coordinate) goes
through the JAX solvers of :mod:`wingbeat.analysis.crank_orbit`, as do the batched sweep
point below and the sensitivity studies.

:func:`run` calls the solvers and returns a frozen :class:`CrankDriveRun`;
:mod:`wingbeat.reports.crank_drive` turns it into tables, figures and files.
:func:`wingbeat.studies.vehicle.run` sends a design here when its system has that
structure (:func:`is_crank_drive`).
"""

from __future__ import annotations

from dataclasses import dataclass

import equinox as eqx
import jax
import numpy as np

from wingbeat.analysis.crank_engine import (
    engine_simulate,
    engine_steady_state,
    is_engine_crank_drive,
)
from wingbeat.analysis.crank_orbit import (
    PeriodicOrbit,
    Trajectory,
    crank_steady_state,
    orbit_metrics,
    simulate,
)
from wingbeat.design.vehicle import ResolvedVehicle
from wingbeat.dynamics.crank_drive import CrankDrive
from wingbeat.programs import stored_jit
from wingbeat.structures import WingStrength, material, wing_root_strength
from wingbeat.studies.crank_studies import (
    NO_STEADY_CYCLE,
    AeroTorqueCycle,
    GearStudyResult,
    PhasePortraitGrid,
    aero_torque_cycle,
    gear_study,
    phase_portrait_grid,
)


@dataclass(frozen=True)
class CrankDriveRun:
    """All results of one crank-drive run (SI inside each result)."""

    resolved: ResolvedVehicle
    orbit: PeriodicOrbit
    transient: Trajectory | None
    gears: GearStudyResult | None
    portraits: PhasePortraitGrid | None
    aero_cycle: AeroTorqueCycle | None
    strength: WingStrength | None


def is_crank_drive(system) -> bool:
    """True for an autonomous system whose one coordinate is an advancing crank angle."""
    if isinstance(system, CrankDrive):  # always (and its ``shift`` is a JAX array)
        return True
    return bool(
        system.autonomous and len(system.state_names) == 2 and np.asarray(system.shift)[0] != 0
    )


def wing_stroke_inertia(model) -> float:
    """One wing's inertia about its stroke axis [kg m²] (``CrankDrive`` or ``FlappingSystem``)."""
    if hasattr(model, "wing_inertia"):
        return float(model.wing_inertia)
    return float(model.wings[0].inertia_W[1, 1])


def run_crank_drive(resolved: ResolvedVehicle, progress=None) -> CrankDriveRun:
    """Steady state at the operating point plus every study the design asks for.

    Parameters
    ----------
    resolved : ResolvedVehicle
        A design whose system :func:`is_crank_drive`.
    progress : callable(str) or None
        Called with a short description before each step (for a CLI status line).
    """
    say = progress or (lambda _msg: None)
    d = resolved.design
    model = resolved.system
    engine = is_engine_crank_drive(model)  # else the JAX solvers
    say("periodic steady state")
    orbit = engine_steady_state(model) if engine else crank_steady_state(model)
    st = d.studies
    transient = portraits = gears = cycle = strength = None
    if st.transient is not None:
        say("start-up transient")
        solve = engine_simulate if engine else simulate
        transient = solve(model, st.transient.duration)
    if st.phase_portraits is not None:
        say("phase-portrait grid")
        pp = st.phase_portraits
        portraits = phase_portrait_grid(pp.rod_ratios, pp.crank_ratios, pp.smoothness_limit)
    if st.gear_ratio is not None:
        say("gear-ratio study")
        gears = gear_study(model, st.gear_ratio.ratios, st.gear_ratio.voltages)
    if st.aero_torque is not None:
        say("aerodynamic torque cycle")
        cycle = aero_torque_cycle(model, st.aero_torque.flap_frequency, st.aero_torque.free_streams)
    if st.strength is not None and orbit.success:
        w = d.wings
        strength = wing_root_strength(
            orbit.max_root_moment(wing_stroke_inertia(model)), w.chord, w.thickness,
            material(w.material), st.strength.required_safety_factor,
        )  # fmt: skip
    return CrankDriveRun(resolved, orbit, transient, gears, portraits, cycle, strength)


run = run_crank_drive  # the name the CLI dispatches to


# ----------------------------------------------------------------------------------------
# sweep point (wingbeat sweep)
# ----------------------------------------------------------------------------------------
def _sweep_model(resolved: ResolvedVehicle):
    from wingbeat.analysis.periodic import arrays_as_leaves

    return arrays_as_leaves(resolved.system)


@stored_jit
def _sweep_evaluate(dyn, static):
    """Batched steady orbits of stacked crank drives (autonomous: period solved for)."""

    def one(d):
        freq, tmax, smax, mu, ok = orbit_metrics(eqx.combine(d, static))
        return {"frequency": freq, "max_motor_torque": tmax, "max_motor_speed": smax,
                "max_floquet_multiplier": mu}, ok  # fmt: skip

    return jax.vmap(one)(dyn)


def _sweep_point():
    from wingbeat.studies.point import PointProtocol

    units = {"frequency": "Hz", "max_motor_torque": "N m", "max_motor_speed": "rad/s",
             "max_floquet_multiplier": "1"}  # fmt: skip
    return PointProtocol(
        build=_sweep_model, y_guess=None, metrics=None, units=units, evaluate=_sweep_evaluate,
        failure=NO_STEADY_CYCLE,
    )  # fmt: skip


SWEEP_POINT = _sweep_point()
"""How ``wingbeat sweep`` evaluates a crank-drive design: the steady orbit at the
operating voltage (flapping frequency, motor torque and speed peaks, Floquet multiplier)."""
