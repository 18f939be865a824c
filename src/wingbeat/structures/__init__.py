"""Structural checks: material table, wing root bending strength and flexure hinges."""

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
from wingbeat.structures.flexure import (
    Flexure,
    flexure_yield_radius,
    flexure_yield_radius_from_stress,
    minimum_flexure_length,
)
from wingbeat.structures.materials import Material, material, materials
from wingbeat.structures.strength import (
    WingStrength,
    minimum_thickness,
    sheet_bending_stress,
    wing_root_strength,
)

__all__ = [
    "Flexure",
    "Material",
    "WingStrength",
    "flexure_yield_radius",
    "flexure_yield_radius_from_stress",
    "material",
    "materials",
    "minimum_flexure_length",
    "minimum_thickness",
    "sheet_bending_stress",
    "wing_root_strength",
]
