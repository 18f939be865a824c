"""Trailing-edge-control (TEC) linkage of Choi's thesis (section 2.4, eqs. (1)–(8)).

Two actuators twist the main wing shaft, which carries the wing root, to deform the
trailing edge: the *rolling* actuator through the rolling linkage (arm ``r1``) and the
*pitching-yawing* actuator through the multi-degree-of-freedom (multi-DOF) link and the
pitching-yawing linkage (arm ``r2``). The design equations size both arms so that each
actuator, turned by its design angle, twists the shaft by the design twist ``θ3``.

Symbols (lengths [m], angles [rad]; the thesis prints mm and degrees)
----------------------------------------------------------------------
``r3``
    main wing shaft length (``shaft_length``).
``θ3``
    design wing twist: shaft rotation the actuators must produce (``design_twist``).
``θ1``, ``θ2``
    rolling and pitching-yawing actuator (arm) turning angles (``theta1``, ``theta2``).
``r1``, ``r2``
    rolling and pitching-yawing linkage (arm) lengths.
``θ4``
    rolling linkage rotation angle.
``l1``, ``l2``
    rolling and pitching linkage margin lengths (their axial shortening when turned).
``h1``, ``h2``
    distance from the upper (rolling) and lower (pitching-yawing) actuator pivot to the
    main wing axis.
``h3``
    multi-DOF link length.

Equations::

    r1 = r3 sin θ3 / sin θ1                                          (1)
    l1 = r1 (1 − cos θ1)                                             (2)
    l2 = r2 (1 − cos θ2)                                             (3)
    h1 = r3 cos θ3 − √(r1² − r3² sin² θ3)                            (4)
    θ4 = asin(r3 sin θ3 / r1)                                        (5)
    h3 = l1 + l2                                                     (6)
    r2 = sin θ4 · r1 (2 − cos θ1) / (sin θ2 + sin θ4 (cos θ2 − 1))   (7)
    h2 = h1 + (r1 + h3) cos θ4 + r2 cos θ2                           (8)

By (1) ``r3 sin θ3 / r1 = sin θ1``, so (5) gives ``θ4 = θ1`` for ``θ1`` in (0, 90°)
(the rolling linkage turns with its actuator), and (4) reads
``h1 = r3 sin(θ1 − θ3) / sin θ1``: ``h1 > 0`` needs ``θ1 > θ3``.

Frame and sign conventions
--------------------------
The thesis's Fig. 2.7 is not reproduced in its text; the planar frame below is the one
in which eqs. (4), (5), (7) and (8) are exactly the loop-closure equations. Origin O on
the main wing axis (the shaft's pivot); ``x`` from O toward the actuators; ``y``
lateral, positive toward the side the shaft is twisted; angles counter-clockwise
positive. The shaft tip is ``S = r3 (cos θ3, sin θ3)``. The upper actuator pivot is
``U = (h1, 0)`` and its arm reaches the shaft tip, ``U + r1 (cos θ4, sin θ4) = S``
(the ``x`` and ``y`` parts are (4) and (5)). The multi-DOF link continues that line by
``h3`` to ``P = U + (r1 + h3)(cos θ4, sin θ4)``. The lower actuator pivot is
``L = (h2, 0)`` and its arm, turned by ``θ2`` from the ``−x`` direction, reaches P:
``L + r2 (−cos θ2, sin θ2) = P``; the ``x`` part is (8) and the ``y`` part,
``r2 sin θ2 = (r1 + h3) sin θ4`` with (2), (3), (6), is (7).

Arm angle to shaft twist
------------------------
Only lateral offsets are mapped (axial mismatches away from the design point are taken
up by the multi-DOF link's sliding joints, thesis Fig. 2.6): an arm of effective length
``r_arm`` at angle ``a`` twists the shaft by ``t`` with ``r_arm sin a = r3 sin t``,
``t = asin(r_arm sin a / r3)`` (odd in ``a``). For the rolling arm ``r_arm = r1`` and
``t(θ1) = θ3`` is eq. (1). The pitching-yawing arm acts through the lever ``U → S → P``:
its tip offset ``r2 sin a`` is the offset of P, and the shaft tip, at ``r1`` of the
lever's ``r1 + h3``, moves ``r1 / (r1 + h3)`` of it, so
``r_arm = r2 r1 / (r1 + h3)``; ``t(θ2) = θ3`` is then eq. (7).

Free play
---------
A gearbox backlash ``±δ`` at the actuator lets the arm tip move along an arc of
``r_arm_tip · 2δ`` (the thesis's "intensified free play": 25 mm · 6° = 2.6 mm when the
actuator turns the 25 mm main shaft directly, 0.9 mm with the optimised linkage). At
the wing root the band of twist is ``t(a + δ) − t(a − δ)``, about
``2δ r_arm cos a / (r3 cos t)``.

Properties and methods broadcast over array-valued fields (a grid of designs is one
``TECLinkage``); eqs. (1)–(8) and the twist map are written with :mod:`wingbeat.xp`, so
they are numpy for numbers, ``jax.numpy`` (jittable, differentiable) for JAX arrays and
CasADi expressions for symbols.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import xp
from wingbeat.errors import AssemblyError, ParameterError

__all__ = ["ARMS", "TECLinkage"]

#: arm names accepted by the twist methods
ARMS = ("pitch_yaw", "roll")

_DEG = np.pi / 180.0
_LIMIT_TOL = 1e-12  # [rad] an arm angle this far beyond the turning limit still counts as on it


def _concrete(value):
    """``value`` as a float ndarray, or ``None`` for a JAX tracer (checked at the boundary)."""
    if isinstance(value, jax.core.Tracer):
        return None
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return np.asarray(np.nan)


def _mm(x) -> str:
    return f"{float(x) * 1e3:.4g} mm"


def _deg(x) -> str:
    return f"{np.degrees(float(x)):.4g} deg"


class TECLinkage(eqx.Module):
    """Trailing-edge-control linkage (see module docstring for the equations and frame).

    Parameters
    ----------
    shaft_length : float or array
        Main wing shaft length ``r3`` [m], > 0.
    design_twist : float or array
        Design wing twist ``θ3`` [rad], in (0, π/2).
    theta1 : float or array
        Rolling actuator turning angle ``θ1`` [rad], >= 0 (a linkage needs (0, π/2):
        see :meth:`check_assembly`).
    theta2 : float or array
        Pitching-yawing actuator turning angle ``θ2`` [rad], >= 0 (likewise).
    shaft_spacing : float
        Distance between the two main wing shafts [m], > 0 (0.015 in the thesis). Not
        used by eqs. (1)–(8); carried for the record of the design.

    Raises
    ------
    ParameterError
        A concrete argument is non-finite or out of range (traced values are not
        checked).
    """

    shaft_length: float
    design_twist: float
    theta1: float
    theta2: float
    shaft_spacing: float = 0.015

    def __check_init__(self):
        rules = {
            "shaft_length": (lambda v: v > 0, "must be a finite length > 0", "a length > 0 m"),
            "design_twist": (
                lambda v: (v > 0) & (v < np.pi / 2),
                "must be a finite twist between 0 and 90 deg",
                "0 < design_twist < pi/2 rad",
            ),
            "theta1": (lambda v: v >= 0, "must be a finite angle >= 0", "an angle >= 0 rad"),
            "theta2": (lambda v: v >= 0, "must be a finite angle >= 0", "an angle >= 0 rad"),
            "shaft_spacing": (lambda v: v > 0, "must be a finite length > 0", "a length > 0 m"),
        }
        for key, (ok, problem, allowed) in rules.items():
            raw = getattr(self, key)
            v = _concrete(raw)
            if v is None:
                continue
            bad = ~(np.isfinite(v) & ok(v))
            if np.any(bad):
                shown = raw if v.ndim == 0 else v[bad].flat[0]
                raise ParameterError(key, shown, problem, allowed)

    # -- eqs. (1)-(8) --------------------------------------------------------------------
    @property
    def r1(self):
        """Rolling linkage (arm) length ``r1 = r3 sin θ3 / sin θ1`` [m], eq. (1)."""
        return self.shaft_length * xp.sin(self.design_twist) / xp.sin(self.theta1)

    @property
    def theta4(self):
        """Rolling linkage rotation angle ``θ4 = asin(r3 sin θ3 / r1)`` [rad], eq. (5)."""
        return xp.arcsin(self.shaft_length * xp.sin(self.design_twist) / self.r1)

    @property
    def l1(self):
        """Rolling linkage margin length ``l1 = r1 (1 − cos θ1)`` [m], eq. (2)."""
        return self.r1 * (1.0 - xp.cos(self.theta1))

    @property
    def h1(self):
        """Upper (rolling) actuator to main wing axis, eq. (4) [m]:
        ``h1 = r3 cos θ3 − √(r1² − r3² sin² θ3)`` (NaN where the root is not real)."""
        r3, t3 = self.shaft_length, self.design_twist
        return r3 * xp.cos(t3) - xp.sqrt(self.r1**2 - (r3 * xp.sin(t3)) ** 2)

    @property
    def _r2_denominator(self):
        """``sin θ2 + sin θ4 (cos θ2 − 1)`` [-], eq. (7)'s denominator."""
        return xp.sin(self.theta2) + xp.sin(self.theta4) * (xp.cos(self.theta2) - 1.0)

    @property
    def r2(self):
        """Pitching-yawing linkage (arm) length [m], eq. (7):
        ``r2 = sin θ4 · r1 (2 − cos θ1) / (sin θ2 + sin θ4 (cos θ2 − 1))``."""
        num = xp.sin(self.theta4) * self.r1 * (2.0 - xp.cos(self.theta1))
        return num / self._r2_denominator

    @property
    def l2(self):
        """Pitching linkage margin length ``l2 = r2 (1 − cos θ2)`` [m], eq. (3)."""
        return self.r2 * (1.0 - xp.cos(self.theta2))

    @property
    def h3(self):
        """Multi-DOF link length ``h3 = l1 + l2`` [m], eq. (6)."""
        return self.l1 + self.l2

    @property
    def h2(self):
        """Lower (pitching-yawing) actuator to main wing axis [m], eq. (8):
        ``h2 = h1 + (r1 + h3) cos θ4 + r2 cos θ2``."""
        return self.h1 + (self.r1 + self.h3) * xp.cos(self.theta4) + self.r2 * xp.cos(self.theta2)

    @property
    def mean_length(self):
        """Mean linkage length ``(r1 + r2) / 2`` [m]: the thesis's objective."""
        return 0.5 * (self.r1 + self.r2)

    @property
    def length_difference(self):
        """``r1 − r2`` [m] (the thesis constrains its magnitude, see
        :func:`wingbeat.studies.tec_design.optimise_tec`)."""
        return self.r1 - self.r2

    def dimensions(self) -> dict[str, float]:
        """Inputs and eqs. (1)–(8) of a scalar linkage as Python floats (SI: m, rad).

        Returns
        -------
        dict
            ``shaft_length, design_twist, theta1, theta2, shaft_spacing, r1, r2, l1, l2,
            h1, h2, h3, theta4, mean_length, length_difference`` [m or rad].
        """
        keys = ("shaft_length", "design_twist", "theta1", "theta2", "shaft_spacing")
        keys += ("r1", "r2", "l1", "l2", "h1", "h2", "h3", "theta4", "mean_length")
        with np.errstate(divide="ignore", invalid="ignore"):  # a degenerate design: inf, NaN
            return {k: float(getattr(self, k)) for k in (*keys, "length_difference")}

    # -- arm angle <-> shaft twist --------------------------------------------------------
    def arm_length(self, arm: str = "pitch_yaw"):
        """Length of an actuator arm, from its pivot to its tip [m]: ``r2`` or ``r1``.

        Parameters
        ----------
        arm : {"pitch_yaw", "roll"}
            Which actuator.
        """
        return self.r1 if _arm(arm) == "roll" else self.r2

    def effective_arm(self, arm: str = "pitch_yaw"):
        """Effective arm ``r_arm`` [m] of the twist map ``r_arm sin a = r3 sin t``.

        ``r1`` for the rolling arm (eq. (1)); ``r2 r1 / (r1 + h3)`` for the pitching-
        yawing arm, which acts on the shaft through the lever ``U → S → P`` (module
        docstring; with it eq. (7) is ``t(θ2) = θ3``).

        Parameters
        ----------
        arm : {"pitch_yaw", "roll"}
            Which actuator.
        """
        if _arm(arm) == "roll":
            return self.r1
        return self.r2 * self.r1 / (self.r1 + self.h3)

    def twist(self, arm_angle, arm: str = "pitch_yaw"):
        """Shaft (wing-root) twist ``t = asin(r_arm sin a / r3)`` [rad] for an arm angle.

        Exact map of the lateral offsets, odd in ``a``; NaN where ``|r_arm sin a| > r3``.

        Parameters
        ----------
        arm_angle : float or array
            Actuator arm angle ``a`` [rad] from its neutral position.
        arm : {"pitch_yaw", "roll"}
            Which actuator.
        """
        r = self.effective_arm(arm)
        return xp.arcsin(r * xp.sin(arm_angle) / self.shaft_length)

    def twist_derivative(self, arm_angle, arm: str = "pitch_yaw"):
        """``dt/da = r_arm cos a / √(r3² − r_arm² sin² a)`` [-]: the closed form of
        :meth:`twist_ratio` (no autodiff, so it also builds CasADi expressions from
        :mod:`wingbeat.xp` symbols); NaN where ``|r_arm sin a| > r3``.

        Parameters
        ----------
        arm_angle : float or array
            Actuator arm angle ``a`` [rad].
        arm : {"pitch_yaw", "roll"}
            Which actuator.
        """
        r = self.effective_arm(arm)
        return r * xp.cos(arm_angle) / xp.sqrt(self.shaft_length**2 - (r * xp.sin(arm_angle)) ** 2)

    def arm_angle(self, twist, arm: str = "pitch_yaw"):
        """Arm angle ``a = asin(r3 sin t / r_arm)`` [rad] that gives a shaft twist
        (inverse of :meth:`twist` on ``|a| <= π/2``); NaN where the arm cannot reach.

        Parameters
        ----------
        twist : float or array
            Shaft twist ``t`` [rad].
        arm : {"pitch_yaw", "roll"}
            Which actuator.
        """
        r = self.effective_arm(arm)
        return jnp.arcsin(self.shaft_length * jnp.sin(twist) / r)

    def twist_ratio(self, arm_angle, arm: str = "pitch_yaw"):
        """``dt/da`` [-]: shaft twist per arm angle, by ``jax.grad`` (broadcast over
        ``arm_angle``).

        Parameters
        ----------
        arm_angle : float or array
            Actuator arm angle [rad].
        arm : {"pitch_yaw", "roll"}
            Which actuator.
        """
        g = jax.grad(lambda a: self.twist(a, arm))
        return jnp.vectorize(g)(jnp.asarray(arm_angle, dtype=float))

    # -- free play -------------------------------------------------------------------------
    @staticmethod
    def free_play_arc(backlash, arm_length):
        """Free-play arc at an arm's tip [m]: ``arm_length · 2 · backlash``.

        Parameters
        ----------
        backlash : float or array
            Half-width ``δ`` of the actuator's backlash band [rad] (±3° in the thesis).
        arm_length : float or array
            Arm length from the actuator pivot to where the play is seen [m].

        Returns
        -------
        float or array
            Arc length of the full band ``[−δ, δ]`` [m].
        """
        return 2.0 * backlash * arm_length

    def free_play_at_root(self, backlash):
        """Amplified free play [m]: the arc of the larger arm's tip, ``max(r1, r2) · 2δ``
        (the thesis's "intensified free play of the modified configuration"; despite the
        name it is measured at the arm tip — the twist band the wing root feels is
        :meth:`twist_free_play`).

        Parameters
        ----------
        backlash : float or array
            Half-width ``δ`` of the actuator backlash [rad].
        """
        return self.free_play_arc(backlash, jnp.maximum(self.r1, self.r2))

    def twist_free_play(self, backlash, twist=None, arm: str = "pitch_yaw"):
        """Half-width of the wing-root twist band [rad] for actuator backlash ``±δ``.

        The arm sits at ``a = arm_angle(twist)``; the band is
        ``[t(a − δ), t(a + δ)]`` from the exact map, and its half-width is
        ``(t(a + δ) − t(a − δ)) / 2 ≈ δ r_arm cos a / (r3 cos t)``.

        Parameters
        ----------
        backlash : float or array
            Half-width ``δ`` of the actuator backlash [rad].
        twist : float or array or None
            Shaft twist at which the play is taken [rad]; ``None``: the design twist.
        arm : {"pitch_yaw", "roll"}
            Which actuator.
        """
        t = self.design_twist if twist is None else twist
        a = self.arm_angle(t, arm)
        return 0.5 * (self.twist(a + backlash, arm) - self.twist(a - backlash, arm))

    # -- checks ------------------------------------------------------------------------------
    def check_assembly(self, turning_limit: float = 60 * _DEG, key: str = "transmission"):
        """Raise :class:`AssemblyError` unless the linkage can be built (scalar linkage).

        Checked in this order (the first failure is raised):

        1. eq. (4): ``r1 >= r3 sin θ3`` (the rolling arm reaches the shaft tip's offset;
           fails for ``sin θ1 <= 0``);
        2. eq. (7): ``sin θ2 + sin θ4 (cos θ2 − 1) > 0`` (else ``r2`` is negative or
           infinite);
        3. ``θ1``, ``θ2`` in (0, 90°) (eq. (5) returns ``θ4 = θ1`` only there);
        4. ``θ1``, ``θ2 <= turning_limit`` (the actuator turns that far);
        5. ``r1, r2, l1, l2, h1, h2, h3`` finite and > 0 (``h1 <= 0`` for ``θ1 <= θ3``:
           the rolling actuator would sit on or beyond the main wing axis).

        Parameters
        ----------
        turning_limit : float
            Actuator turning limit [rad], in (0, π/2] (±60° in the thesis).
        key : str
            Name of the linkage in the messages (e.g. a design-file key).

        Raises
        ------
        AssemblyError
            Message ``<key>.<quantity>: <problem> (got <value>; allowed <range>)``.
        ParameterError
            ``turning_limit`` is not a finite angle in (0, π/2].
        """
        lim = _concrete(turning_limit)
        if lim is None or lim.ndim or not (np.isfinite(lim) and 0 < lim <= np.pi / 2):
            raise ParameterError(
                "turning_limit", turning_limit, "must be a finite angle", "0 < limit <= pi/2 rad"
            )
        lim = float(lim)
        d = {k: float(v) for k, v in self.dimensions().items()}
        t1, t2, r1 = d["theta1"], d["theta2"], d["r1"]
        offset = d["shaft_length"] * np.sin(d["design_twist"])

        def fail(name, problem, got, allowed):
            raise AssemblyError(f"{key}.{name}: {problem} (got {got}; allowed {allowed})")

        if not r1 >= offset:
            fail("r1", "the rolling arm r1 = r3 sin(theta3)/sin(theta1) cannot reach the main "
                 "shaft tip's lateral offset r3 sin(theta3) (eq. 4: h1 is not real)",
                 f"r1 = {_mm(r1)} at theta1 = {_deg(t1)}",
                 f"r1 >= {_mm(offset)}: 0 < theta1 < 90 deg")  # fmt: skip
        with np.errstate(divide="ignore", invalid="ignore"):
            den = float(self._r2_denominator)
        if not den > 0:
            fail("r2", "eq. 7's denominator sin(theta2) + sin(theta4)(cos(theta2) - 1) is not "
                 "positive: r2 would be negative or infinite",
                 f"{den:.4g} at theta1 = {_deg(t1)}, theta2 = {_deg(t2)}",
                 "a denominator > 0: 0 < theta2 < 90 deg")  # fmt: skip
        for name, v, what in (("theta1", t1, "rolling"), ("theta2", t2, "pitching-yawing")):
            if not 0 < v < np.pi / 2:
                fail(name, f"the {what} arm angle is outside the range of eqs. (1)-(8)",
                     _deg(v), f"0 < {name} < 90 deg")  # fmt: skip
        for name, v, what in (("theta1", t1, "rolling"), ("theta2", t2, "pitching-yawing")):
            if v > lim + _LIMIT_TOL:
                fail(name, f"the {what} actuator would turn beyond its turning limit",
                     _deg(v), f"0 < {name} <= {_deg(lim)}")  # fmt: skip
        for name in ("r1", "r2", "l1", "l2", "h1", "h2", "h3"):
            v = d[name]
            if not (np.isfinite(v) and v > 0):
                why = (
                    f"; h1 = r3 sin(theta1 - theta3)/sin(theta1) needs theta1 > theta3 = "
                    f"{_deg(d['design_twist'])}: the rolling actuator would sit on or beyond "
                    "the main wing axis"
                    if name == "h1"
                    else ""
                )
                fail(name, f"the length {name} is not a finite length > 0{why}", _mm(v),
                     "a finite length > 0")  # fmt: skip


def _arm(arm: str) -> str:
    if arm not in ARMS:
        raise ParameterError("arm", arm, "unknown actuator arm", "'pitch_yaw' or 'roll'")
    return arm
