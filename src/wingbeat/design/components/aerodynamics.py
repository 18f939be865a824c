"""``[aerodynamics]`` tables. Each builds the wings' aerodynamic model — one
``loads(motion) -> (force_W, moment_W)`` interface (:mod:`wingbeat.aero.motion`) — from
the wing table, and checks that the wings' rotation is one it can work with.

- ``stroke-torque`` — the resisting torque about the stroke axis of a wing held at 90°
  (closed form ``C_N = a_N sin α`` with an in-plane free stream, Rayman et al., strips
  with any coefficient set, or those strips with Peters' unsteady inflow in a free
  stream); needs ``rotation = fixed``.
- ``passive-rotation`` — the quasi-steady blade element of passively rotating wings
  (Whitney & Wood 2010): translational lift and drag at the angle of attack the wing's
  own rotation gives, centre of pressure moving with α, rotational damping (it reads ψ
  and ψ̇ from the wing's motion, so it also serves wings whose rotation is ``driven``);
  ``inflow = "peters"`` puts Peters' finite-state inflow on each strip (hover too).
- ``stroke-plane`` — lift and drag at an angle of attack set by the rotation
  (``correlated``: α(φ); ``fixed``: 90°), moments from ∫c r³ dr (Finio et al.).

Each takes ``added_mass = true`` (default false, as in the papers' models) to add the air
the wing carries (:mod:`wingbeat.aero.added_mass`): its kinetic energy joins the wing's, so
the mass matrix has it and the reported aerodynamic loads include its inertial load.
"""

from __future__ import annotations

from typing import Literal

import jax.numpy as jnp
import numpy as np
from pydantic import Field, field_validator, model_validator

from wingbeat.aero.coefficients import COEFFICIENT_MODELS
from wingbeat.aero.correlated import CorrelatedStrokeAero, RotationCorrelation, StrokePlaneAero
from wingbeat.aero.passive import LinearCenterOfPressure, LumpedPassiveAero, StripPassiveAero
from wingbeat.aero.peters import DEFAULT_INFLOW_STATES
from wingbeat.aero.quasi_steady import RectangularWingAero, StripWingAero
from wingbeat.aero.unsteady import PetersPassiveAero, PetersStripWingAero
from wingbeat.design.fields import (
    FiniteFloat,
    InflowStates,
    NonNegativeFloat,
    PositiveFloat,
    Quantity,
    Strict,
)
from wingbeat.errors import DesignError

CoefficientSet = Literal["normal-sine", "dickinson1999", "wang2004", "whitney-wood2010"]
FlowCoefficientSet = Literal["dickinson1999", "wang2004", "whitney-wood2010"]


def _needs_plate(wings, key: str, what: str):
    if wings.type != "rectangular-plate":
        raise DesignError(f"{key}.type", what, f"needs the wing outline ({what})",
                          'wings.type = "rectangular-plate"')  # fmt: skip
    return wings.planform()


def _air(table, wings):
    """The wing's :class:`~wingbeat.aero.added_mass.AddedMass` if the table asks for it."""
    return wings.added_mass(table.air_density) if table.added_mass else None


class StrokeTorqueTable(Strict):
    """``type = "stroke-torque"``: resisting torque about the stroke axis only (no force).

    ``method = "peters"``: the strips of ``"strip"`` with Peters' finite-state inflow on
    each (:mod:`wingbeat.aero.unsteady`; ``inflow_states`` per strip, a free stream > 0).
    ``strips`` defaults to 64, or 8 for ``"peters"`` (each strip adds ``inflow_states``
    states to the system).
    """

    type: Literal["stroke-torque"]
    method: Literal["closed-form", "strip", "peters"] = "closed-form"
    coefficients: CoefficientSet = "normal-sine"
    a_N: PositiveFloat = 3.4
    air_density: Quantity("density", gt=0) = "1.225 kg/m**3"
    free_stream: Quantity("velocity", ge=0) = "0 m/s"
    strips: int | None = Field(default=None, ge=4, le=4096)
    inflow_states: InflowStates = None
    added_mass: bool = False

    @property
    def has_states(self) -> bool:
        """True if the model carries internal (inflow) states."""
        return self.method == "peters"

    @field_validator("inflow_states")
    @classmethod
    def _peters_only(cls, value, info):
        if value is not None and info.data.get("method") != "peters":
            raise ValueError("is a key of method = 'peters' only: remove it, or set "
                             "method = 'peters'")  # fmt: skip
        return value

    @model_validator(mode="after")
    def _peters_keys(self):
        if self.method != "peters":
            return self
        if not self.free_stream > 0:
            raise ValueError(
                "method = 'peters' needs free_stream > 0 m/s: Peters' thin-airfoil inflow "
                "describes a chordwise stream, not a 90-degree plate in hover"
            )
        return self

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
                                       v_inf=self.free_stream, rho=self.air_density,
                                       added_mass=_air(self, wings))  # fmt: skip
        strips = self.strips if self.strips is not None else (8 if self.has_states else 64)
        r, c, w = plan.span_nodes(strips)
        coeffs = COEFFICIENT_MODELS[self.coefficients]
        coeffs = coeffs(a_N=self.a_N) if self.coefficients == "normal-sine" else coeffs()
        if self.has_states:
            n = self.inflow_states if self.inflow_states is not None else DEFAULT_INFLOW_STATES
            return PetersStripWingAero(r, c, w, coeffs, self.free_stream, self.air_density,
                                       inflow_states=n, added_mass=_air(self, wings))  # fmt: skip
        return StripWingAero(r=jnp.asarray(r), c=jnp.asarray(c), w=jnp.asarray(w),
                             coefficients=coeffs, v_inf=self.free_stream, rho=self.air_density,
                             added_mass=_air(self, wings))  # fmt: skip


class PassiveRotationTable(Strict):
    """``type = "passive-rotation"``: Whitney & Wood's quasi-steady model.

    ``inflow = "peters"``: the same blade element on ``strips`` strips (default 8) with
    Peters' finite-state inflow on each (:class:`~wingbeat.aero.unsteady.PetersPassiveAero`,
    ``inflow_states`` per strip); needs the wing outline (``rectangular-plate``).
    """

    type: Literal["passive-rotation"]
    coefficients: FlowCoefficientSet = "whitney-wood2010"
    rotational_damping: NonNegativeFloat = 5.0
    cop_slope: FiniteFloat = 0.82 / np.pi
    cop_offset: FiniteFloat = 0.05
    air_density: Quantity("density", gt=0) = "1.225 kg/m**3"
    added_mass: bool = False
    inflow: Literal["quasi-steady", "peters"] = "quasi-steady"
    strips: int | None = Field(default=None, ge=2, le=256)
    inflow_states: InflowStates = None

    @property
    def has_states(self) -> bool:
        """True if the model carries internal (inflow) states."""
        return self.inflow == "peters"

    @field_validator("strips", "inflow_states")
    @classmethod
    def _peters_only(cls, value, info):
        if value is not None and info.data.get("inflow") != "peters":
            raise ValueError("is a key of inflow = 'peters' only (the quasi-steady model "
                             "integrates the outline exactly): remove it, or set "
                             "inflow = 'peters'")  # fmt: skip
        return value

    def build(self, wings, key: str = "aerodynamics"):
        """The model of one wing (DesignError if the wings' rotation is correlated: this
        model computes the angle of attack from the wing's own motion)."""
        if wings.rotation.type == "correlated":
            raise DesignError(f"{key}.type", self.type,
                              "reads the angle of attack from the wing's own rotation; "
                              "correlated wings prescribe it",
                              'type = "stroke-plane", or wings.rotation.type = "passive" / "fixed"')  # fmt: skip
        if self.has_states:
            if wings.type != "rectangular-plate":
                raise DesignError(f"{key}.inflow", self.inflow,
                                  "puts its states on strips of the wing outline",
                                  'wings.type = "rectangular-plate", or inflow = "quasi-steady"')  # fmt: skip
            plan = wings.planform()
            return PetersPassiveAero.from_planform(
                plan, self.strips if self.strips is not None else 8,
                coefficients=COEFFICIENT_MODELS[self.coefficients](),
                center_of_pressure=LinearCenterOfPressure(self.cop_slope, self.cop_offset),
                rotational_damping=self.rotational_damping, rho=self.air_density,
                inflow_states=(self.inflow_states if self.inflow_states is not None
                               else DEFAULT_INFLOW_STATES),
                added_mass=_air(self, wings),
            )  # fmt: skip
        if getattr(wings, "twist", None) is not None:  # a twisting wing needs its strips
            return StripPassiveAero(  # ≥ 2 Gauss strips per twist element's length
                wings.planform(), n_span=max(8, 2 * wings.twist.elements),
                coefficients=COEFFICIENT_MODELS[self.coefficients](),
                center_of_pressure=LinearCenterOfPressure(self.cop_slope, self.cop_offset),
                rotational_damping=self.rotational_damping, rho=self.air_density,
            )  # fmt: skip
        if wings.type == "rectangular-plate":
            integrals = wings.aero_integrals()
        else:
            integrals = wings.aero_integrals(self.air_density)
        return LumpedPassiveAero(
            integrals, COEFFICIENT_MODELS[self.coefficients](),
            LinearCenterOfPressure(self.cop_slope, self.cop_offset), self.rotational_damping,
            self.air_density, _air(self, wings),
        )  # fmt: skip


class StrokePlaneTable(Strict):
    """``type = "stroke-plane"``: lift and drag at the rotation's angle of attack."""

    type: Literal["stroke-plane"]
    coefficients: FlowCoefficientSet = "whitney-wood2010"
    air_density: Quantity("density", gt=0) = "1.225 kg/m**3"
    added_mass: bool = False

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
        return CorrelatedStrokeAero(plane, corr, _air(self, wings))
