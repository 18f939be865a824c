"""Quasi-steady force-coefficient models C(α).

Each model is an equinox module with ``normal(alpha)``, ``lift(alpha)`` and
``drag(alpha)``; ``alpha`` is the angle of attack [rad], any shape (JAX
arrays). The normal coefficient is odd in α and the drag coefficient even, so
a wing moving backwards (negative α) gets the mirrored force. Lift and drag are
relative to the incoming flow; normal is perpendicular to the wing plane:
``C_N = C_L cos α + C_D sin α``.

Models
------
- :class:`NormalForceSine` — ``C_N = a_N sin α`` (Rayman, Jawad & Vejdani, a_N = 3.4).
- :class:`Dickinson1999` — the robotic-fly fits of Dickinson, Lehmann & Sane (1999),
  ``C_L = 0.225 + 1.58 sin(2.13 α° − 7.20°)``, ``C_D = 1.92 − 1.55 cos(2.04 α° − 9.82°)``.
- :class:`Sin2Alpha` — ``C_L = A sin 2α``, ``C_D = B − C cos 2α`` with presets
  :func:`wang2004` (A=1.2, B=1.4, C=1.0) and :func:`whitney_wood2010` (A=1.8, B=1.9, C=1.5).
"""

from __future__ import annotations

import math

import equinox as eqx

from wingbeat import xp
from wingbeat.errors import ParameterError


class CoefficientModel(eqx.Module):
    """Abstract coefficient model: subclasses define ``_lift_pos`` and ``_drag_pos`` on α ∈ [0, π/2]."""

    def lift(self, alpha):
        """Lift coefficient [-] at angle of attack ``alpha`` [rad] (odd in α)."""
        a = xp.abs(alpha)
        return xp.sign(alpha) * self._lift_pos(a)

    def drag(self, alpha):
        """Drag coefficient [-] at angle of attack ``alpha`` [rad] (even in α)."""
        return self._drag_pos(xp.abs(alpha))

    def normal(self, alpha):
        """Normal-force coefficient [-], perpendicular to the wing plane (odd in α)."""
        a = xp.abs(alpha)
        cn = self._lift_pos(a) * xp.cos(a) + self._drag_pos(a) * xp.sin(a)
        return xp.sign(alpha) * cn

    def tangential(self, alpha):
        """Tangential (chordwise) coefficient [-], positive toward the leading edge."""
        a = xp.abs(alpha)
        return self._lift_pos(a) * xp.sin(a) - self._drag_pos(a) * xp.cos(a)

    def _lift_pos(self, a):  # pragma: no cover - abstract
        raise NotImplementedError

    def _drag_pos(self, a):  # pragma: no cover - abstract
        raise NotImplementedError


class NormalForceSine(CoefficientModel):
    """``C_N = a_N sin α``, the flat-plate normal-force model; no tangential force.

    Parameters
    ----------
    a_N : float
        Normal-force slope [-]; 3.4 in Rayman, Jawad & Vejdani (after Mahjoubi & Byl).
    """

    a_N: float = 3.4

    def __check_init__(self):
        _check_coefficient("a_N", self.a_N, positive=True)

    def normal(self, alpha):
        return self.a_N * xp.sin(alpha)

    def _lift_pos(self, a):
        return self.a_N * xp.sin(a) * xp.cos(a)

    def _drag_pos(self, a):
        return self.a_N * xp.sin(a) ** 2

    def tangential(self, alpha):
        return xp.zeros_like(xp.asarray(alpha, dtype=float))


class Dickinson1999(CoefficientModel):
    """Dickinson, Lehmann & Sane (1999) fits, α in degrees inside the formula.

    ``C_L = 0.225 + 1.58 sin(2.13 α − 7.20)``, ``C_D = 1.92 − 1.55 cos(2.04 α − 9.82)``
    (arguments in degrees). Fitted for 0° ≤ α ≤ 90°; extended to negative α by
    symmetry (lift odd, drag even).
    """

    def _lift_pos(self, a):
        return 0.225 + 1.58 * xp.sin(xp.deg2rad(2.13 * xp.rad2deg(a) - 7.20))

    def _drag_pos(self, a):
        return 1.92 - 1.55 * xp.cos(xp.deg2rad(2.04 * xp.rad2deg(a) - 9.82))


class Sin2Alpha(CoefficientModel):
    """The ``sin 2α`` family: ``C_L = A sin 2α``, ``C_D = B − C cos 2α``.

    Parameters
    ----------
    A, B, C : float
        Fit constants [-]. Wang, Birch & Dickinson (2004): 1.2, 1.4, 1.0;
        Whitney & Wood (2010): 1.8, 1.9, 1.5.
    """

    A: float
    B: float
    C: float

    def __check_init__(self):
        for name in ("A", "B", "C"):
            _check_coefficient(name, getattr(self, name))

    def _lift_pos(self, a):
        return self.A * xp.sin(2.0 * a)

    def _drag_pos(self, a):
        return self.B - self.C * xp.cos(2.0 * a)


def wang2004() -> Sin2Alpha:
    """Wang, Birch & Dickinson (2004) 2-D fit: A = 1.2, B = 1.4, C = 1.0."""
    return Sin2Alpha(A=1.2, B=1.4, C=1.0)


def whitney_wood2010() -> Sin2Alpha:
    """Whitney & Wood (2010) passive-rotation model: A = 1.8, B = 1.9, C = 1.5."""
    return Sin2Alpha(A=1.8, B=1.9, C=1.5)


def _check_coefficient(name: str, value, positive: bool = False) -> None:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return  # traced value inside a transform: validated at the boundary instead
    if not math.isfinite(v) or (positive and v <= 0):
        raise ParameterError(
            name, value, "invalid coefficient", "a finite number" + (" > 0" if positive else "")
        )


COEFFICIENT_MODELS = {
    "normal-sine": NormalForceSine,
    "dickinson1999": Dickinson1999,
    "wang2004": wang2004,
    "whitney-wood2010": whitney_wood2010,
}
"""Named coefficient models for design files (``aero.coefficients = "normal-sine"``)."""
