"""Feedback control: a PD controller component, references, the force loop of eq. (11),
the stroke-by-stroke amplitude loop, and wing trajectories with their inverse kinematics
to the actuators.

The names below are imported from their modules on first use (PEP 562), so that checking
a design's trajectory (``wing_trajectory``) does not import the stroke loop's integrator
and xarray (0.9 s of ``wingbeat check mfi-thorax``).
"""

from importlib import import_module

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)

_WHERE = {
    "ForceTrackingLoop": "force_loop",
    "SparForcePlant": "force_loop",
    "PDController": "pd",
    "pole_placement_gains": "pd",
    "Sawtooth": "reference",
    "Sinusoid": "reference",
    "StrokeAmplitudeLoop": "stroke_loop",
    "StrokeLoopRun": "stroke_loop",
    "simulate_stroke_loop": "stroke_loop",
    "stroke_half_amplitude": "stroke_loop",
    "stroke_loop_gains": "stroke_loop",
    "ActuatorTrajectory": "wing_trajectory",
    "SplitCycleTrajectory": "wing_trajectory",
    "forward_kinematics": "wing_trajectory",
    "inverse_kinematics": "wing_trajectory",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name in _WHERE:
        return getattr(import_module(f"wingbeat.control.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'wingbeat.control' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))
