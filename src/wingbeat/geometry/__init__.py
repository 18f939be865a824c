"""Wing geometry: planforms, blade-element integrals and mass properties."""

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
from wingbeat.geometry.planform import BetaChord, MassProperties, Planform, Polygon, Rectangular

__all__ = ["BetaChord", "MassProperties", "Planform", "Polygon", "Rectangular"]
