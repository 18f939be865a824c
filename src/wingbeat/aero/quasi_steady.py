"""Quasi-steady blade-element aerodynamics of a flapping wing.

Frames and signs (see ``docs/conventions.md``): the wing flaps about its stroke
axis with rate ``phi_dot`` [rad/s]; a strip at radius ``r`` [m] from the axis
moves normal to the wing plane at ``r·phi_dot``. An optional free stream
``v_inf`` [m/s] lies in the wing plane, perpendicular to the span (the
zero-pitch wind-tunnel arrangement of Rayman, Jawad & Vejdani). The strip's
angle of attack is ``α = atan2(r φ̇, V∞)`` and its normal force
``dN = ½ ρ C_N(α) (V∞² + (r φ̇)²) c dr``.

Every "resisting torque" here is the moment of the normal forces about the
stroke axis, **signed like φ̇**: it is the torque that must be applied to keep
the wing moving, and the aerodynamic moment on the wing is its negative.

The torques and loads are written with :mod:`wingbeat.xp`: one source for numbers
(numpy), CasADi symbols (the engine's equations) and JAX arrays.
"""

from __future__ import annotations

import equinox as eqx
import jax
import numpy as np

from wingbeat import xp
from wingbeat.aero.added_mass import AddedMass
from wingbeat.aero.coefficients import CoefficientModel, NormalForceSine

RHO_AIR = 1.225
"""Sea-level ISA air density [kg/m³]."""

# Binomial series of sqrt(1 + y): c_k = binom(1/2, k); used in _unit_integral.
_N_SERIES = 30
_BINOM_HALF = np.array(
    [float(np.prod([(0.5 - j) / (j + 1) for j in range(k)])) for k in range(_N_SERIES)]
)
_SERIES_COEFF = _BINOM_HALF / (2.0 * np.arange(_N_SERIES) + 3.0)
_ETA_SWITCH = 0.5
_X_TINY = 1e-100


def _unit_integral(v, w):
    """``∫₀¹ s² √(v² + w² s²) ds`` for v ≥ 0, w ≥ 0, accurate for every ratio w/v.

    For ``η = w/v ≤ 0.5`` a 30-term binomial series (truncation < 1e-19 relative);
    otherwise the closed form in ``x = v/w``:
    ``w [(2 + x²)√(1 + x²) − x⁴ asinh(1/x)] / 8``, which is finite at x = 0 (hover).
    Both branches are safe under autodiff (no NaN leaks through ``where``); the series
    is summed by Horner's rule (products only: its derivative is finite at η = 0).
    """
    v = xp.asarray(v, dtype=float)
    w = xp.asarray(w, dtype=float)
    small = xp.logical_and(xp.less_equal(w, _ETA_SWITCH * v), xp.greater(v, 0.0))
    # series branch, evaluated with a safe denominator
    v_s = xp.where(small, v, 1.0)
    eta2 = xp.where(small, (w / v_s) ** 2, 0.0)
    poly = float(_SERIES_COEFF[-1])
    for coeff in _SERIES_COEFF[-2::-1]:
        poly = poly * eta2 + float(coeff)
    series = v_s * poly
    # closed-form branch
    w_c = xp.where(small, 1.0, w)
    w_c = xp.where(xp.greater(w_c, 0.0), w_c, 1.0)
    x = xp.where(small, 1.0, v / w_c)
    # x⁴ asinh(1/x) < 1e-398 below x = 1e-100 (zero in double precision); the threshold
    # also keeps 1/x finite for subnormal x, where x⁴ would underflow and make 0 · ∞
    x_safe = xp.where(xp.greater(x, _X_TINY), x, 1.0)
    x4_asinh = xp.where(xp.greater(x, _X_TINY), x_safe**4 * xp.arcsinh(1.0 / x_safe), 0.0)
    closed = w_c * ((2.0 + x**2) * xp.sqrt(1.0 + x**2) - x4_asinh) / 8.0
    closed = xp.where(xp.greater(w, 0.0), closed, 0.0)
    return xp.where(small, series, closed)


def flap_torque_closed_form(phi_dot, v_inf, span, chord, a_N=3.4, rho=RHO_AIR):
    """Closed-form resisting torque of a rectangular wing with ``C_N = a_N sin α`` [N m].

    Rayman, Jawad & Vejdani's result
    ``τ = ½ ρ c a_N (V∞⁴/φ̇²) f(η)``, ``η = R φ̇/V∞``,
    ``f(η) = √(1+η²)(η³/4 + η/8) − asinh(η)/8``, evaluated in the equivalent
    form ``τ = ½ ρ c a_N φ̇ R³ I(V∞, R|φ̇|)`` with ``I`` from :func:`_unit_integral`,
    so it is exact at hover (V∞ = 0, where it equals ``½ ρ c a_N φ̇|φ̇| R⁴/4``),
    accurate for every η and odd in φ̇. The wing root is on the stroke axis.

    Parameters
    ----------
    phi_dot : array_like
        Flapping rate [rad/s].
    v_inf : array_like
        Free-stream speed in the wing plane [m/s], ≥ 0.
    span : float
        Wing length from the stroke axis to the tip, R_w [m].
    chord : float
        Constant chord [m].
    a_N : float
        Normal-force slope [-].
    rho : float
        Air density [kg/m³].

    Returns
    -------
    jax.Array
        Resisting torque about the stroke axis, signed like ``phi_dot`` [N m].
    """
    phi_dot = xp.asarray(phi_dot, dtype=float)
    v = xp.abs(xp.asarray(v_inf, dtype=float))
    integral = _unit_integral(v, span * xp.abs(phi_dot))
    return 0.5 * rho * chord * a_N * phi_dot * span**3 * integral


def paper_f_eta(eta):
    """The paper's printed ``f(η) = √(1+η²)(η³/4 + η/8) − ln(η + √(1+η²))/8`` [-].

    Provided for comparison only: it loses all digits for small η (the two terms
    cancel); :func:`flap_torque_closed_form` does not use it.
    """
    eta = np.asarray(eta, dtype=float)
    return np.sqrt(1 + eta**2) * (eta**3 / 4 + eta / 8) - np.log(eta + np.sqrt(1 + eta**2)) / 8


def strip_loads(r, c, w, phi_dot, v_inf, coefficients: CoefficientModel | None = None, rho=RHO_AIR):
    """Blade-element normal force and resisting torque of one wing.

    Parameters
    ----------
    r, c, w : array_like, shape (n,)
        Strip radii from the stroke axis [m], chords [m] and quadrature weights
        [m] (e.g. from ``Planform.span_nodes``).
    phi_dot : array_like, shape (...)
        Flapping rate [rad/s]; leading batch axes are kept.
    v_inf : array_like, broadcastable to ``phi_dot``
        In-plane free stream [m/s].
    coefficients : CoefficientModel
        Force-coefficient model (default ``NormalForceSine(3.4)``).
    rho : float
        Air density [kg/m³].

    Returns
    -------
    normal_force : jax.Array, shape (...)
        Total normal force on the wing, signed like φ̇ [N].
    torque : jax.Array, shape (...)
        Resisting torque about the stroke axis, ``Σ r dN``, signed like φ̇ [N m].
    """
    coefficients = NormalForceSine() if coefficients is None else coefficients
    r = xp.asarray(r, dtype=float)
    c = xp.asarray(c, dtype=float)
    w = xp.asarray(w, dtype=float)
    phi_dot = xp.asarray(phi_dot, dtype=float)[..., None]
    v = xp.asarray(xp.abs(xp.asarray(v_inf, dtype=float)))[..., None]
    u_normal = r * phi_dot
    q2 = v**2 + u_normal**2
    # α = atan2(u, V∞), evaluated off the origin: at u = V∞ = 0 (hover, a stroke reversal)
    # its derivative is 0/0, which would make the load's (0 · NaN) too; the load there,
    # u√(u² + V∞²) C_N/sin α, has derivative 0, which the safe arguments give
    moving = xp.greater(q2, 0.0)
    alpha = xp.where(moving, xp.arctan2(xp.where(moving, u_normal, 0.0),
                                        xp.where(moving, v, 1.0)), 0.0)  # fmt: skip
    dn = 0.5 * rho * coefficients.normal(alpha) * q2 * c * w
    return xp.sum(dn, axis=-1), xp.sum(dn * r, axis=-1)


def strip_flap_torque(r, c, w, phi_dot, v_inf, coefficients=None, rho=RHO_AIR):
    """Blade-element resisting torque about the stroke axis [N m]; see :func:`strip_loads`."""
    return strip_loads(r, c, w, phi_dot, v_inf, coefficients, rho)[1]


def stroke_torque_loads(tau, motion):
    """A resisting torque ``tau`` about the stroke axis ``z_S`` (signed like φ̇) as wing-axis
    loads: the moment ``−tau z_S`` in W and no force (the stroke-torque models give none,
    so airframe forces from them are incomplete)."""
    moment_S = xp.stack([0.0 * tau, 0.0 * tau, -tau])
    return xp.zeros(3, like=moment_S), motion.R_SW.T @ moment_S


class RectangularWingAero(eqx.Module):
    """Flap-axis aerodynamics of a rectangular wing, ``C_N = a_N sin α``, by the closed form.

    Parameters
    ----------
    span : float
        Wing length from the stroke axis to the tip [m].
    chord : float
        Chord [m].
    a_N : float
        Normal-force slope [-].
    v_inf : float
        In-plane free stream [m/s].
    rho : float
        Air density [kg/m³].
    added_mass : AddedMass or None
        The air the (broadside) wing carries, or None (no added mass).
    """

    span: float
    chord: float
    a_N: float = 3.4
    v_inf: float = 0.0
    rho: float = RHO_AIR
    added_mass: AddedMass | None = None

    def resisting_torque(self, phi_dot):
        """Resisting torque about the stroke axis, signed like ``phi_dot`` [N m]."""
        return flap_torque_closed_form(
            phi_dot, self.v_inf, self.span, self.chord, self.a_N, self.rho
        )

    def loads(self, motion):
        """``(force_W, moment_W)`` in wing axes (:mod:`wingbeat.aero.motion`); see
        :func:`stroke_torque_loads`."""
        return stroke_torque_loads(self.resisting_torque(motion.phi_dot), motion)


class StripWingAero(eqx.Module):
    """Flap-axis aerodynamics of any planform by blade-element strips.

    Parameters
    ----------
    r, c, w : jax.Array, shape (n,)
        Strip radii [m], chords [m] and quadrature weights [m].
    coefficients : CoefficientModel
        Force-coefficient model.
    v_inf : float
        In-plane free stream [m/s].
    rho : float
        Air density [kg/m³].
    added_mass : AddedMass or None
        The air the (broadside) wing carries, or None (no added mass).
    """

    r: jax.Array
    c: jax.Array
    w: jax.Array
    coefficients: CoefficientModel
    v_inf: float = 0.0
    rho: float = RHO_AIR
    added_mass: AddedMass | None = None

    def resisting_torque(self, phi_dot):
        """Resisting torque about the stroke axis, signed like ``phi_dot`` [N m]."""
        return strip_flap_torque(
            self.r, self.c, self.w, phi_dot, self.v_inf, self.coefficients, self.rho
        )

    def loads(self, motion):
        """``(force_W, moment_W)`` in wing axes (:mod:`wingbeat.aero.motion`); see
        :func:`stroke_torque_loads`."""
        return stroke_torque_loads(self.resisting_torque(motion.phi_dot), motion)
