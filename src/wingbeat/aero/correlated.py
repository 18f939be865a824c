"""Quasi-steady blade element for a wing whose rotation is tied to its stroke angle.

The 1-DOF wing models of Finio et al. (and Finio, Shang & Wood 2009) do not
integrate the wing's rotation: the angle of attack follows the stroke angle through
an empirical correlation ("ψ ≈ 45° at mid-stroke, ≈ 90° at the ends"), and the wing
is loaded by quasi-steady lift and drag at that angle.

- :class:`RotationCorrelation` — the correlation α(φ): ``α = α_mid + (α_end − α_mid)
  min(1, ((φ − φ_c)/Φ_ref)²)``: α_mid at the stroke centre φ_c, rising smoothly
  (zero slope at mid-stroke) to α_end at ``|φ − φ_c| = Φ_ref`` and held there beyond.
- :class:`StrokePlaneAero` — lift and drag of the whole wing in its stroke frame S
  (``z_S`` the stroke axis, ``x_S`` the span at φ = 0; see docs/conventions.md). Each
  strip at radius r moves at ``r φ̇`` in the stroke plane; the wing is at angle of
  attack α with its leading edge leading (hover, no inflow), so

  ``lift = ½ρ C_L(α) φ̇² ∫c r² dr`` along ``+z_S``,
  ``drag = ½ρ C_D(α) φ̇² ∫c r² dr`` against the motion,

  with moments about the stroke-frame origin from ``∫c r³ dr``: the drag moment about
  the stroke axis ``−½ρ C_D φ̇|φ̇| ∫c r³ dr`` (the aerodynamic damping applied at
  ``r_cp = ∫c r³ dr / ∫c r² dr``), and the lift moment ``½ρ C_L φ̇² ∫c r³ dr`` about
  the horizontal axis ``e_r × z_S`` (``e_r`` the span direction).

Rotational circulation is not modelled, nor, by default, added mass (as in the paper's
model); :class:`CorrelatedStrokeAero`'s ``added_mass`` switches the translational added
mass on (:mod:`wingbeat.aero.added_mass`).
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from wingbeat import xp
from wingbeat.aero.added_mass import AddedMass
from wingbeat.aero.coefficients import CoefficientModel
from wingbeat.aero.quasi_steady import RHO_AIR
from wingbeat.errors import ParameterError
from wingbeat.geometry.planform import Planform

__all__ = ["RotationCorrelation", "StrokePlaneAero"]


def _check(key, value, allowed, positive=True):
    if isinstance(value, (int, float, np.floating)):
        v = float(value)
        if not np.isfinite(v) or (positive and v <= 0):
            raise ParameterError(key, value, "invalid value", allowed)


class RotationCorrelation(eqx.Module):
    """Angle of attack as a function of stroke angle (see module docstring).

    Parameters
    ----------
    reference_amplitude : float
        Φ_ref, half stroke at which α reaches ``end_angle`` [rad], > 0.
    mid_angle, end_angle : float
        α at mid-stroke and at the stroke ends [rad] (paper: 45° and 90°).
    center : float
        Stroke angle of mid-stroke φ_c [rad].
    """

    reference_amplitude: float
    mid_angle: float = float(np.pi / 4)
    end_angle: float = float(np.pi / 2)
    center: float = 0.0

    def __check_init__(self):
        _check("reference_amplitude", self.reference_amplitude, "an angle > 0")
        for key in ("mid_angle", "end_angle"):
            v = getattr(self, key)
            if isinstance(v, (int, float, np.floating)) and not (0 < v <= np.pi / 2 + 1e-12):
                raise ParameterError(f"{key}", v, "out of range", "an angle in (0, 90] deg")

    def angle_of_attack(self, phi):
        """α(φ) [rad] for stroke angle ``phi`` [rad] (any shape)."""
        s = xp.minimum(((phi - self.center) / self.reference_amplitude) ** 2, 1.0)
        return self.mid_angle + (self.end_angle - self.mid_angle) * s

    def rotation_angle(self, phi, phi_dot):
        """The equivalent wing rotation ψ [rad]: ``−sign(φ̇) (π/2 − α)`` (trailing edge trails).

        Matches the sign convention of passively rotating wings (ψ < 0 while φ̇ > 0);
        for plots and comparisons only — the model itself uses α.
        """
        return -xp.sign(phi_dot) * (xp.pi / 2 - self.angle_of_attack(phi))


class StrokePlaneAero(eqx.Module):
    """Quasi-steady lift and drag of a wing at a prescribed angle of attack.

    Parameters
    ----------
    cr2 : float
        ``∫ c r² dr`` [m⁴] (force integral).
    cr3 : float
        ``∫ c r³ dr`` [m⁵] (moment integral).
    coefficients : CoefficientModel
        C_L(α), C_D(α).
    rho : float
        Air density [kg/m³].
    """

    cr2: float
    cr3: float
    coefficients: CoefficientModel
    rho: float = RHO_AIR

    def __check_init__(self):
        _check("cr2", self.cr2, "a value > 0 [m^4]")
        _check("cr3", self.cr3, "a value > 0 [m^5]")
        _check("rho", self.rho, "a density > 0 [kg/m^3]")

    @classmethod
    def from_planform(
        cls, planform: Planform, coefficients: CoefficientModel, rho=RHO_AIR
    ) -> StrokePlaneAero:
        """Integrals of ``planform`` (radius from the stroke axis)."""
        return cls(planform.chord_moment(1, 2), planform.chord_moment(1, 3), coefficients, rho)

    @property
    def center_of_pressure(self):
        """Spanwise centre of pressure ``r_cp = ∫c r³ dr / ∫c r² dr`` [m]."""
        return self.cr3 / self.cr2

    def stroke_damping(self, phi_dot, alpha):
        """Aerodynamic moment about the stroke axis [N m]: ``−½ρ C_D(α) φ̇|φ̇| ∫c r³ dr``."""
        return (
            -0.5 * self.rho * self.coefficients.drag(alpha) * phi_dot * xp.abs(phi_dot) * self.cr3
        )

    def loads_S(self, phi, phi_dot, alpha):
        """Aerodynamic force and moment on the wing in its stroke frame S.

        Parameters
        ----------
        phi, phi_dot : float
            Stroke angle [rad] and rate [rad/s].
        alpha : float
            Angle of attack [rad], ≥ 0 (leading edge leading).

        Returns
        -------
        force_S : (3,) [N]; moment_S : (3,) [N m] about the stroke-frame origin.
        """
        h = 0.5 * self.rho * phi_dot**2
        cl = self.coefficients.lift(alpha)
        cd = self.coefficients.drag(alpha)
        sgn = xp.sign(phi_dot)
        c, s, z = xp.cos(phi), xp.sin(phi), xp.zeros_like(phi)
        e_t = xp.stack([-s, c, z])
        e_z = xp.asarray([0.0, 0.0, 1.0])
        force = h * self.cr2 * (cl * e_z - sgn * cd * e_t)
        lift_axis = xp.stack([s, -c, z])  # e_r × z_S, e_r = (cos φ, sin φ, 0)
        moment = h * self.cr3 * (cl * lift_axis - sgn * cd * e_z)
        return force, moment


class CorrelatedStrokeAero(eqx.Module):
    """A :class:`StrokePlaneAero` whose angle of attack follows the stroke angle.

    The aerodynamic model of a wing with ``correlated`` rotation: ``α = correlation(φ)``
    (:class:`RotationCorrelation`), lift and drag from :meth:`StrokePlaneAero.loads_S`,
    returned in wing axes through ``motion.R_SW`` (the common interface of
    :mod:`wingbeat.aero.motion`). The moment has no component about the hinge.

    Parameters
    ----------
    plane : StrokePlaneAero
    correlation : RotationCorrelation
    added_mass : AddedMass or None
        The air the broadside (90°) wing carries, or None (the paper's model). At the
        correlated angle of attack the wing carries ``sin²α(φ)`` of it (the plate-normal
        velocity is ``r φ̇ sin α``); the wing's own pitching is not a coordinate here, so
        its added mass (the α̇ terms) is left out.
    """

    plane: StrokePlaneAero
    correlation: RotationCorrelation
    added_mass: AddedMass | None = None

    def added_mass_at(self, phi, psi):
        """``sin²α(φ)`` × the broadside :class:`~wingbeat.aero.added_mass.AddedMass` at
        stroke ``phi`` [rad] (``psi`` is 0 for these wings), or None."""
        if self.added_mass is None:
            return None
        return self.added_mass.scaled(jnp.sin(self.correlation.angle_of_attack(phi)) ** 2)

    def loads(self, motion):
        """``(force_W [N], moment_W [N m])`` about the W origin."""
        alpha = self.correlation.angle_of_attack(motion.phi)
        f_S, m_S = self.plane.loads_S(motion.phi, motion.phi_dot, alpha)
        return motion.R_SW.T @ f_S, motion.R_SW.T @ m_S
