"""Quasi-steady aerodynamics of a rigid wing with passive rotation (Whitney & Wood family).

Input is the wing's angular velocity in its own axes ``ω_W = (ω_x, ω_y, ω_z)``
(x_W along the hinge/span, y_W chordwise toward the trailing edge, z_W normal; see
:mod:`wingbeat.dynamics.wing_kinematics`). Output is the aerodynamic force on the
wing ``force_W`` [N] and its moment about the W origin ``moment_W`` [N m].

Blade elements at span station r (chord c, leading edge at y = le(r), trailing edge
te(r) = le + c) are split into

1. **translation** of the hinge line: velocity ``(0, r ω_z, −r ω_y)``, speed
   ``U = r Ω`` with ``Ω = √(ω_y² + ω_z²)``, angle of attack
   ``α = atan2(|ω_y|, |ω_z|) ∈ [0, π/2]``. The normal force
   ``dF_z = sgn(ω_y) ½ρ C_N(α) U² c dr`` acts at the chordwise centre of pressure
   ``y_cp = le + d̂_cp(α) c``; the in-plane force ``dF_y = sgn(ω_z) ½ρ C_T(α) U² c dr``
   (``C_T`` positive toward the direction of motion, i.e. negative = drag) acts on the
   hinge line.
2. **rotation** about the hinge (tumbling-plate damping): a chord point at y has
   normal velocity ``ω_x y`` and feels ``−½ρ C_rd (ω_x y)|ω_x y|`` per unit area.

Moments about the W origin: ``M_x = ∫ y dF_z`` (about the hinge: passive-rotation
moment ``M_ψ`` and rotational damping ``M_rd``), ``M_y = −∫ r dF_z`` (from the
normal force, ``M_n``), ``M_z = ∫ r dF_y`` (from the in-plane force, ``M_t``).
Because every term is a product of a function of ω_W and a planform integral, the
same model has a lumped form (:class:`LumpedPassiveAero`, Q-style coefficients as
in Sreetharan & Wood 2010, Table I) and a strip form (:class:`StripPassiveAero`);
the tests check they agree.

Added mass is off by default: the Drag PARITy paper's four-moment model has none, and
the bundled case reproduces that model. ``added_mass`` (an
:class:`~wingbeat.aero.added_mass.AddedMass`) switches it on: the system adds the air's
kinetic energy to the wing's, so it enters the mass matrix (:mod:`wingbeat.aero.added_mass`).
"""

from __future__ import annotations

import equinox as eqx
import numpy as np

from wingbeat import xp
from wingbeat.aero.added_mass import AddedMass
from wingbeat.aero.coefficients import CoefficientModel, whitney_wood2010
from wingbeat.aero.quasi_steady import RHO_AIR
from wingbeat.concrete import concrete
from wingbeat.errors import ParameterError
from wingbeat.geometry.planform import Planform

__all__ = [
    "LinearCenterOfPressure",
    "LumpedPassiveAero",
    "PassiveAeroIntegrals",
    "StripPassiveAero",
    "chord_nodes",
    "equivalent_rectangle",
    "rotational_damping_strips",
    "strip_loads",
]


class LinearCenterOfPressure(eqx.Module):
    """Chordwise centre of pressure ``d̂_cp = slope·|α| + offset`` (fraction of chord from the LE).

    Defaults are Whitney & Wood (2010) after Dickinson's data: ``0.82|α|/π + 0.05``.
    """

    slope: float = 0.82 / np.pi
    offset: float = 0.05

    def __call__(self, alpha):
        """``d̂_cp`` [-] at angle of attack ``alpha`` [rad]."""
        return self.slope * xp.abs(alpha) + self.offset


def _flow(omega_W):
    """Ω², α and the signs, safe (finite gradients) at ω = 0."""
    wy, wz = omega_W[..., 1], omega_W[..., 2]
    big2 = wy**2 + wz**2
    safe = big2 > 1e-60
    wy_s = xp.where(safe, xp.abs(wy), 1.0)
    wz_s = xp.where(safe, xp.abs(wz), 0.0)
    alpha = xp.where(safe, xp.arctan2(wy_s, wz_s), 0.0)
    return big2, alpha, xp.sign(wy), xp.sign(wz)


class PassiveAeroIntegrals(eqx.Module):
    """Planform integrals of the passive-rotation model [SI, m^k]; ρ not included.

    Attributes
    ----------
    cr2 : ∫ c r² dr [m⁴]; cr3 : ∫ c r³ dr [m⁵]; c2r2 : ∫ c² r² dr [m⁵];
    c_le_r2 : ∫ c le r² dr [m⁵]; rd_force : ∫∫ y|y| dy dr [m⁴];
    rd_hinge : ∫∫ y²|y| dy dr [m⁵]; rd_span : ∫ r ∫ y|y| dy dr [m⁵].
    """

    cr2: float
    cr3: float
    c2r2: float
    c_le_r2: float
    rd_force: float
    rd_hinge: float
    rd_span: float

    @classmethod
    def from_planform(cls, planform: Planform, n: int = 64) -> PassiveAeroIntegrals:
        """Integrals of ``planform`` by Gauss quadrature on ``n`` nodes per smooth piece."""
        r, c, w = planform.span_nodes(n)
        le = np.asarray(planform.leading_edge(r), dtype=float)
        te = le + c
        return cls(
            cr2=float(np.sum(w * c * r**2)),
            cr3=float(np.sum(w * c * r**3)),
            c2r2=float(np.sum(w * c**2 * r**2)),
            c_le_r2=float(np.sum(w * c * le * r**2)),
            rd_force=float(np.sum(w * (np.abs(te) ** 3 - np.abs(le) ** 3) / 3)),
            rd_hinge=float(np.sum(w * (te**3 * np.abs(te) - le**3 * np.abs(le)) / 4)),
            rd_span=float(np.sum(w * r * (np.abs(te) ** 3 - np.abs(le) ** 3) / 3)),
        )

    @classmethod
    def from_moment_coefficients(
        cls, q_span, q_hinge, q_rotation, rho=RHO_AIR
    ) -> PassiveAeroIntegrals:
        """Integrals from Q-style moment coefficients [kg m²] (Sreetharan & Wood Table I).

        ``cr3 = q_span/(½ρ)``, ``c2r2 = q_hinge/(½ρ)``, ``rd_hinge = q_rotation/(½ρ)``,
        hinge on the leading edge (``c_le_r2 = 0``); the integrals the coefficients do
        not fix (``cr2``, ``rd_force``, ``rd_span``: lift force and the minor moments)
        come from :func:`equivalent_rectangle`.
        """
        if not (np.isfinite(concrete(q_rotation)) and concrete(q_rotation) > 0):
            raise ParameterError("q_rotation", q_rotation, "must be a finite number > 0")
        rect = equivalent_rectangle(q_span, q_hinge, rho)
        R, c = rect.span, rect.chord_length
        h = 0.5 * rho
        return cls(
            cr2=c * R**3 / 3,
            cr3=q_span / h,
            c2r2=q_hinge / h,
            c_le_r2=0.0,
            rd_force=c**3 * R / 3,
            rd_hinge=q_rotation / h,
            rd_span=c**3 * R**2 / 6,
        )


def equivalent_rectangle(q_span, q_hinge, rho=RHO_AIR):
    """The rectangle (root on the stroke axis, hinge on the leading edge) with given moment coefficients.

    Solves ``q_span = ½ρ c R⁴/4`` and ``q_hinge = ½ρ c² R³/3`` for span R and chord c.
    Used where a paper gives lumped coefficients but no planform (Sreetharan & Wood
    Table I) to supply the integrals the coefficients do not fix.

    Parameters
    ----------
    q_span : ½ρ∫c r³ dr [kg m²]; q_hinge : ½ρ∫c² r² dr [kg m²]; rho : air density [kg/m³].

    Returns
    -------
    Rectangular
    """
    from wingbeat.geometry.planform import Rectangular

    for key, v in (("q_span", q_span), ("q_hinge", q_hinge), ("rho", rho)):
        if not (np.isfinite(concrete(v)) and concrete(v) > 0):
            raise ParameterError(key, v, "must be a finite number > 0")
    aspect = 4.0 * q_span / (3.0 * q_hinge)
    chord = (3.0 * q_hinge / (0.5 * rho * aspect**3)) ** 0.2
    return Rectangular(span=aspect * chord, chord=chord)


def _check_coefficients(rotational_damping, rho):
    for key, v in (("rotational_damping", rotational_damping), ("rho", rho)):
        if not (np.isfinite(concrete(v)) and concrete(v) >= 0):
            raise ParameterError(key, v, "must be a finite number ≥ 0")


class LumpedPassiveAero(eqx.Module):
    """Passive-rotation quasi-steady loads from lumped planform integrals.

    Parameters
    ----------
    integrals : PassiveAeroIntegrals
        Planform integrals (see :meth:`PassiveAeroIntegrals.from_planform`).
    coefficients : CoefficientModel
        C_N(α), C_T(α); default Whitney & Wood (2010): C_L = 1.8 sin 2α, C_D = 1.9 − 1.5 cos 2α.
    center_of_pressure : LinearCenterOfPressure
        d̂_cp(α); default 0.82|α|/π + 0.05.
    rotational_damping : float
        C_rd [-], default 5.0 (Whitney & Wood 2010, after tumbling-plate data).
    rho : float
        Air density [kg/m³].
    added_mass : AddedMass or None
        The air the wing carries (None: no added mass, the paper's model).

    In the notation of Sreetharan & Wood (2010): ``Q1 = ½ρ cr3`` (M_t and M_n),
    ``½ρ c2r2`` multiplies d̂_cp C_N in M_ψ, ``½ρ rd_hinge`` multiplies C_rd in M_rd
    (= (ρ/8)∫c⁴dr for a hinge on the leading edge).
    """

    integrals: PassiveAeroIntegrals
    coefficients: CoefficientModel = eqx.field(default_factory=whitney_wood2010)
    center_of_pressure: LinearCenterOfPressure = eqx.field(default_factory=LinearCenterOfPressure)
    rotational_damping: float = 5.0
    rho: float = RHO_AIR
    added_mass: AddedMass | None = None

    def __check_init__(self):
        _check_coefficients(self.rotational_damping, self.rho)

    def loads(self, motion):
        """Aerodynamic ``(force_W [N], moment_W [N m])`` about the W origin (see
        :mod:`wingbeat.aero.motion`); reads ``motion.omega_W``."""
        return self.loads_from_omega(motion.omega_W)

    def loads_from_omega(self, omega_W):
        """Aerodynamic ``(force_W [N], moment_W [N m])`` about the W origin, each shape (3,)."""
        g = self.integrals
        big2, alpha, s_y, s_z = _flow(omega_W)
        q = 0.5 * self.rho * big2
        cn = s_y * self.coefficients.normal(alpha)
        ct = s_z * self.coefficients.tangential(alpha)
        dcp = self.center_of_pressure(alpha)
        wx = omega_W[..., 0]
        rd = -0.5 * self.rho * self.rotational_damping * wx * xp.abs(wx)
        f_y = q * ct * g.cr2
        f_z = q * cn * g.cr2 + rd * g.rd_force
        m_x = q * cn * (g.c_le_r2 + dcp * g.c2r2) + rd * g.rd_hinge
        m_y = -q * cn * g.cr3 - rd * g.rd_span
        m_z = q * ct * g.cr3
        zero = xp.zeros_like(f_y)
        return xp.stack([zero, f_y, f_z], -1), xp.stack([m_x, m_y, m_z], -1)


def chord_nodes(le, c, n_chord: int):
    """Gauss nodes ``y`` [m] and weights [m] over each strip's chord from ``le`` to
    ``le + c`` (arrays (n,)), ``n_chord`` per piece, the chord split at the hinge line
    y = 0 so ``|y|`` is smooth on each piece; each (n, 2 n_chord)."""
    le, c = np.asarray(le, dtype=float), np.asarray(c, dtype=float)
    te = le + c
    x, wx = np.polynomial.legendre.leggauss(n_chord)
    mid = np.clip(0.0, le, te)
    ys, ws = [], []
    for a, b in ((le, mid), (mid, te)):
        half = (b - a) / 2
        ys.append((a + b)[:, None] / 2 + half[:, None] * x[None, :])
        ws.append(half[:, None] * wx[None, :])
    return np.concatenate(ys, axis=1), np.concatenate(ws, axis=1)


def rotational_damping_strips(model, omega_x):
    """Each strip's rotational-damping normal force [N] and moment about the hinge
    [N m], (n,) each, at pitch rate ``omega_x`` [rad/s]: ``−½ρ C_rd (ω_x y)|ω_x y|`` per
    unit area over the chord (``model``: ``y_nodes``, ``y_weights``, ``w``, ``rho``,
    ``rotational_damping``)."""
    vn = omega_x * model.y_nodes
    p = -0.5 * model.rho * model.rotational_damping * vn * xp.abs(vn)
    dfz = xp.sum(p * model.y_weights, axis=1) * model.w
    mx = xp.sum(p * model.y_nodes * model.y_weights, axis=1) * model.w
    return dfz, mx


class StripPassiveAero(eqx.Module):
    """The same model as :class:`LumpedPassiveAero`, summed over blade elements.

    Each span strip has its own hinge-line velocity and force; the rotational
    damping is integrated over the chord on ``n_chord`` Gauss points per strip.
    Slower than the lumped form; used to check it and as the starting point for
    models whose coefficients vary along the span.

    Parameters
    ----------
    planform : Planform
    n_span : int
        Gauss nodes per smooth span piece.
    n_chord : int
        Gauss nodes per chordwise segment (the segment is split at the hinge line).
    coefficients, center_of_pressure, rotational_damping, rho : as :class:`LumpedPassiveAero`.
    """

    r: np.ndarray
    c: np.ndarray
    le: np.ndarray
    w: np.ndarray
    y_nodes: np.ndarray
    y_weights: np.ndarray
    coefficients: CoefficientModel
    center_of_pressure: LinearCenterOfPressure
    rotational_damping: float
    rho: float

    def __init__(
        self,
        planform: Planform,
        n_span: int = 64,
        n_chord: int = 24,
        coefficients: CoefficientModel | None = None,
        center_of_pressure: LinearCenterOfPressure | None = None,
        rotational_damping: float = 5.0,
        rho: float = RHO_AIR,
    ):
        _check_coefficients(rotational_damping, rho)
        r, c, w = planform.span_nodes(n_span)
        le = np.asarray(planform.leading_edge(r), dtype=float)
        self.r, self.c, self.le, self.w = (xp.asarray(v) for v in (r, c, le, w))
        self.y_nodes, self.y_weights = (xp.asarray(v) for v in chord_nodes(le, c, n_chord))
        self.coefficients = coefficients if coefficients is not None else whitney_wood2010()
        self.center_of_pressure = center_of_pressure or LinearCenterOfPressure()
        self.rotational_damping = float(rotational_damping)
        self.rho = float(rho)

    def loads(self, motion):
        """Aerodynamic ``(force_W [N], moment_W [N m])`` about the W origin (see
        :mod:`wingbeat.aero.motion`); reads ``motion.omega_W``."""
        return self.loads_from_omega(motion.omega_W)

    def loads_from_omega(self, omega_W):
        """Aerodynamic ``(force_W [N], moment_W [N m])`` about the W origin, each shape (3,)."""
        f, m = self.strip_loads(xp.broadcast_to(omega_W, (self.r.shape[0], 3)))
        return xp.sum(f, axis=0), xp.sum(m, axis=0)

    def strip_loads(self, omega_S, z=None):
        """Each strip's ``(force, moment)`` [N], [N m], (n, 3) each, in its own wing axes
        about the W origin, when strip k turns at ``omega_S[k]`` [rad/s] (a twisting wing,
        :mod:`wingbeat.dynamics.twisting_wing`); ``z`` is unused (no states)."""
        return strip_loads(self, omega_S)


def strip_loads(model, omega_S, induced=None):
    """Each blade element's aerodynamic force and moment about the W origin [N], [N m],
    (n, 3) each, in the element's own wing axes, when element k turns at ``omega_S[k]``
    (n, 3) [rad/s] (its hinge line at radius ``model.r[k]`` moves at ``(0, r ω_z, −r ω_y)``).

    ``induced`` (n,) [m/s]: a normal velocity induced at each element (Peters' λ₀,
    :mod:`wingbeat.aero.unsteady`), subtracted from the hinge line's; None for the
    quasi-steady model. ``model`` has ``r, c, le, w, y_nodes, y_weights, coefficients,
    center_of_pressure, rotational_damping, rho`` (:class:`StripPassiveAero`).
    """
    r, c = model.r, model.c
    u_y, u_z = r * omega_S[:, 2], -r * omega_S[:, 1]
    if induced is not None:
        u_z = u_z - induced
    u2 = u_y**2 + u_z**2
    safe = xp.greater(u2, 1e-60)
    alpha = xp.where(safe, xp.arctan2(xp.where(safe, xp.abs(u_z), 1.0),
                                        xp.where(safe, xp.abs(u_y), 0.0)), 0.0)  # fmt: skip
    q = 0.5 * model.rho * u2 * c * model.w  # dynamic pressure × strip area
    dfz = -xp.sign(u_z) * q * model.coefficients.normal(alpha)
    dfy = xp.sign(u_y) * q * model.coefficients.tangential(alpha)
    y_cp = model.le + model.center_of_pressure(alpha) * c
    dfz_rd, mx_rd = rotational_damping_strips(model, omega_S[:, 0][:, None])
    fz = dfz + dfz_rd
    force = xp.stack([xp.zeros_like(dfy), dfy, fz], -1)
    moment = xp.stack([y_cp * dfz + mx_rd, -r * fz, r * dfy], -1)
    return force, moment
