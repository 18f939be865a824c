"""``[aerodynamics]`` tables. Each builds the wings' aerodynamic model — one
``loads(motion) -> (force_W, moment_W)`` interface (:mod:`wingbeat.aero.motion`) — from
the wing table, and checks that the wings' rotation is one it can work with.

- ``stroke-torque`` — the resisting torque about the stroke axis of a wing held at 90°
  (closed form ``C_N = a_N sin α`` with an in-plane free stream, Rayman et al., or strips
  with any coefficient set); needs ``rotation = fixed``.
- ``passive-rotation`` — the quasi-steady blade element of passively rotating wings
  (Whitney & Wood 2010): translational lift and drag at the angle of attack the wing's
  own rotation gives, centre of pressure moving with α, rotational damping (it reads ψ
  and ψ̇ from the wing's motion, so it also serves wings whose rotation is ``driven``).
- ``stroke-plane`` — lift and drag at an angle of attack set by the rotation
  (``correlated``: α(φ); ``fixed``: 90°), moments from ∫c r³ dr (Finio et al.).
"""

from __future__ import annotations

from typing import Literal

import jax.numpy as jnp
import numpy as np
from pydantic import Field, model_validator

from wingbeat.aero.coefficients import COEFFICIENT_MODELS
from wingbeat.aero.correlated import CorrelatedStrokeAero, RotationCorrelation, StrokePlaneAero
from wingbeat.aero.passive import LinearCenterOfPressure, LumpedPassiveAero
from wingbeat.aero.quasi_steady import RectangularWingAero, StripWingAero
from wingbeat.design.fields import FiniteFloat, NonNegativeFloat, PositiveFloat, Quantity, Strict
from wingbeat.errors import DesignError

CoefficientSet = Literal["normal-sine", "dickinson1999", "wang2004", "whitney-wood2010"]
FlowCoefficientSet = Literal["dickinson1999", "wang2004", "whitney-wood2010"]


def _needs_plate(wings, key: str, what: str):
    if wings.type != "rectangular-plate":
        raise DesignError(f"{key}.type", what, f"needs the wing outline ({what})",
                          'wings.type = "rectangular-plate"')  # fmt: skip
    return wings.planform()


class StrokeTorqueTable(Strict):
    """``type = "stroke-torque"``: resisting torque about the stroke axis only (no force)."""

    type: Literal["stroke-torque"]
    method: Literal["closed-form", "strip"] = "closed-form"
    coefficients: CoefficientSet = "normal-sine"
    a_N: PositiveFloat = 3.4
    air_density: Quantity("density", gt=0) = "1.225 kg/m**3"
    free_stream: Quantity("velocity", ge=0) = "0 m/s"
    strips: int = Field(default=64, ge=4, le=4096)

    @model_validator(mode="after")
    def _closed_form_needs_normal_sine(self):
        if self.method == "closed-form" and self.coefficients != "normal-sine":
            raise ValueError(
                "the closed-form torque exists only for coefficients = 'normal-sine'; "
                "use method = 'strip' for other coefficient models"
            )
        return self

    def build(self, wings, key: str = "aerodynamics"):
        """The model of one wing (DesignError if the wings rotate or have no outline)."""
        if wings.rotation.type != "fixed":
            raise DesignError(f"{key}.type", self.type,
                              f"gives the stroke torque of a wing held at 90°, not of "
                              f"{wings.rotation.type} rotation",
                              'wings.rotation.type = "fixed", or passive-rotation / stroke-plane '
                              "aerodynamics")  # fmt: skip
        plan = _needs_plate(wings, key, self.type)
        if self.method == "closed-form":
            if wings.root_offset != 0:
                raise DesignError(f"{key}.method", self.method,
                                  "the closed form is for a root on the stroke axis",
                                  'wings.root_offset = "0 m", or method = "strip"')  # fmt: skip
            return RectangularWingAero(span=wings.span, chord=wings.chord, a_N=self.a_N,
                                       v_inf=self.free_stream, rho=self.air_density)  # fmt: skip
        r, c, w = plan.span_nodes(self.strips)
        coeffs = COEFFICIENT_MODELS[self.coefficients]
        coeffs = coeffs(a_N=self.a_N) if self.coefficients == "normal-sine" else coeffs()
        return StripWingAero(r=jnp.asarray(r), c=jnp.asarray(c), w=jnp.asarray(w),
                             coefficients=coeffs, v_inf=self.free_stream, rho=self.air_density)  # fmt: skip


class PassiveRotationTable(Strict):
    """``type = "passive-rotation"``: Whitney & Wood's quasi-steady model."""

    type: Literal["passive-rotation"]
    coefficients: FlowCoefficientSet = "whitney-wood2010"
    rotational_damping: NonNegativeFloat = 5.0
    cop_slope: FiniteFloat = 0.82 / np.pi
    cop_offset: FiniteFloat = 0.05
    air_density: Quantity("density", gt=0) = "1.225 kg/m**3"

    def build(self, wings, key: str = "aerodynamics"):
        """The model of one wing (DesignError if the wings' rotation is correlated: this
        model computes the angle of attack from the wing's own motion)."""
        if wings.rotation.type == "correlated":
            raise DesignError(f"{key}.type", self.type,
                              "reads the angle of attack from the wing's own rotation; "
                              "correlated wings prescribe it",
                              'type = "stroke-plane", or wings.rotation.type = "passive" / "fixed"')  # fmt: skip
        if wings.type == "rectangular-plate":
            integrals = wings.aero_integrals()
        else:
            integrals = wings.aero_integrals(self.air_density)
        return LumpedPassiveAero(
            integrals, COEFFICIENT_MODELS[self.coefficients](),
            LinearCenterOfPressure(self.cop_slope, self.cop_offset), self.rotational_damping,
            self.air_density,
        )  # fmt: skip


class StrokePlaneTable(Strict):
    """``type = "stroke-plane"``: lift and drag at the rotation's angle of attack."""

    type: Literal["stroke-plane"]
    coefficients: FlowCoefficientSet = "whitney-wood2010"
    air_density: Quantity("density", gt=0) = "1.225 kg/m**3"

    def build(self, wings, key: str = "aerodynamics"):
        """The model of one wing (DesignError if the wings rotate passively or are turned
        by the transmission)."""
        rot = wings.rotation
        if rot.coordinates or getattr(rot, "driven", False):
            raise DesignError(f"{key}.type", self.type,
                              "prescribes the angle of attack; passively rotating or driven "
                              "wings need an aerodynamic model of their own rotation",
                              'type = "passive-rotation", or wings.rotation.type = '
                              '"correlated" / "fixed"')  # fmt: skip
        plan = _needs_plate(wings, key, self.type)
        plane = StrokePlaneAero.from_planform(plan, COEFFICIENT_MODELS[self.coefficients](),
                                              self.air_density)  # fmt: skip
        if rot.type == "correlated":
            corr = rot.correlation()
        else:  # fixed: 90° everywhere
            corr = RotationCorrelation(1.0, float(np.pi / 2), float(np.pi / 2))
        return CorrelatedStrokeAero(plane, corr)
