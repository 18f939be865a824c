"""Feedback control: a PD controller component, references, the force loop of eq. (11),
the stroke-by-stroke amplitude loop, and wing trajectories with their inverse kinematics
to the actuators."""

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
from wingbeat.control.force_loop import ForceTrackingLoop, SparForcePlant
from wingbeat.control.pd import PDController, pole_placement_gains
from wingbeat.control.reference import Sawtooth, Sinusoid
from wingbeat.control.stroke_loop import (
    StrokeAmplitudeLoop,
    StrokeLoopRun,
    simulate_stroke_loop,
    stroke_half_amplitude,
    stroke_loop_gains,
)
from wingbeat.control.wing_trajectory import (
    ActuatorTrajectory,
    SplitCycleTrajectory,
    forward_kinematics,
    inverse_kinematics,
)

__all__ = [
    "ActuatorTrajectory",
    "ForceTrackingLoop",
    "PDController",
    "Sawtooth",
    "Sinusoid",
    "SparForcePlant",
    "SplitCycleTrajectory",
    "StrokeAmplitudeLoop",
    "StrokeLoopRun",
    "forward_kinematics",
    "inverse_kinematics",
    "pole_placement_gains",
    "simulate_stroke_loop",
    "stroke_half_amplitude",
    "stroke_loop_gains",
]
