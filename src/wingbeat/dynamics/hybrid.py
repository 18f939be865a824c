"""Dynamics of two wings driven through the hybrid power-control transmission.

One power-actuator coordinate δ1 drives both wings through each wing's stroke map
``φ_i(δ1, δ2)`` (:class:`~wingbeat.mechanisms.hybrid_transmission.HybridTransmission`);
the control displacement δ2 is held quasi-statically (the control bimorph is a
position source, stiff against the transmission's reaction). Two wing models:

- :class:`CorrelatedFlappingSystem` — the paper's 1-DOF model, ``q = (δ1,)``. The
  wing's angle of attack follows its stroke angle by an empirical correlation
  (:class:`~wingbeat.aero.correlated.RotationCorrelation`); the wing has inertia
  about the stroke axis only. With ``T = ½ Σ I_i φ̇_i²``, ``V = ½ k_a δ1²`` and the
  generalised force ``Q = F(t) + Σ_i M_i ∂φ_i/∂δ1`` (M_i the aerodynamic moment about
  the stroke axis), the Euler–Lagrange equation
  ``m(δ1) δ̈1 + ½ m'(δ1) δ̇1² + k_a δ1 = Q``, ``m = Σ I_i (∂φ_i/∂δ1)²``,
  comes from :mod:`wingbeat.dynamics.lagrange` by autodiff.
- Passive rotation (the comparison the paper did not have):
  :class:`HybridKinematics` with ``passive_rotation=True`` gives ``q = (δ1, ψ_L, ψ_R)``
  for a :class:`~wingbeat.dynamics.flapping.FlappingSystem` — full wing inertia
  tensors, compliant hinges and the Whitney–Wood passive aerodynamics of the
  drag-parity model.

Transmission links are rigid with ideal pin joints (as in the paper's kinematics).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from wingbeat import xp
from wingbeat.dynamics import lagrange
from wingbeat.dynamics.flapping import Kinematics
from wingbeat.dynamics.wing_kinematics import MIRROR_Y, R_BS_RIGHT
from wingbeat.mechanisms.hybrid_transmission import HybridTransmission

__all__ = ["CorrelatedFlappingSystem", "HybridKinematics"]


class HybridKinematics(Kinematics):
    """Coordinates of the hybrid-actuator wings; wing order (left, right).

    Parameters
    ----------
    transmission : HybridTransmission
    delta2 : float
        Control actuator displacement [m], held fixed.
    passive_rotation : bool
        False: ``q = (δ1,)`` (ψ reported as 0; the correlated model supplies it).
        True: ``q = (δ1, ψ_L, ψ_R)``.
    """

    transmission: HybridTransmission
    delta2: float
    passive_rotation: bool = eqx.field(static=True, default=False)

    def wing_angles(self, q):
        """``(2, 2)`` array of ``(φ_i, ψ_i)`` [rad] (left, right) at ``q`` [m, rad]; ψ = 0
        without passive rotation."""
        phi = self.transmission.stroke_angles(q[0], self.delta2)
        psi = q[1:3] if self.passive_rotation else xp.zeros(2, like=q)
        return xp.stack([phi, psi], axis=-1)

    def actuator_deflections(self, q):
        """``(δ1,)`` [m]: the power actuator's deflection."""
        return q[:1]

    def flexure_deflections(self, q):
        """None [rad], shape (0,): the links are rigid with ideal pin joints."""
        return xp.zeros(0, like=q)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Names of the coordinates, in order."""
        return ("delta1", "psi_L", "psi_R") if self.passive_rotation else ("delta1",)


class CorrelatedFlappingSystem(eqx.Module):
    """The paper's 1-DOF model (see module docstring).

    Parameters
    ----------
    kinematics : HybridKinematics
        With ``passive_rotation=False``.
    stroke_inertia : array (2,)
        Each wing's moment of inertia about its stroke axis [kg m²], > 0.
    aero : tuple of StrokePlaneAero or None
        Per wing (left, right); None turns aerodynamics off.
    correlations : tuple of RotationCorrelation
        Per wing: angle of attack as a function of stroke angle.
    actuator : object with ``force(V)`` [N] and ``potential(x)`` [J]
        The power actuator (e.g. :class:`~wingbeat.actuators.piezo.LinearPiezoActuator`).
    drive : callable ``V(t)`` with ``period``
        The power actuator's voltage (e.g. :class:`~wingbeat.dynamics.flapping.SinusoidalVoltage`).
    sides : tuple of int
        −1 (left) and +1 (right), per wing.
    """

    kinematics: HybridKinematics
    stroke_inertia: jax.Array
    aero: tuple | None
    correlations: tuple
    actuator: eqx.Module
    drive: eqx.Module
    sides: tuple = eqx.field(static=True, default=(-1, 1))

    # -- kinematics --------------------------------------------------------------------
    def stroke(self, q):
        """Stroke angles (φ_L, φ_R) [rad]."""
        return self.kinematics.wing_angles(q)[:, 0]

    def stroke_rates(self, q, qd):
        """``(φ, φ̇)`` of both wings [rad], [rad/s]."""
        return jax.jvp(self.stroke, (q,), (qd,))

    def angles_of_attack(self, q):
        """α of each wing from its correlation [rad]."""
        phi = self.stroke(q)
        return jnp.stack([c.angle_of_attack(phi[i]) for i, c in enumerate(self.correlations)])

    def wing_motion(self, y):
        """``(n_wings, 2)`` array of ``(φ_i, ψ_i)`` [rad] with ψ the equivalent rotation."""
        q, qd = self._split(y)
        phi, phid = self.stroke_rates(q, qd)
        psi = jnp.stack(
            [c.rotation_angle(phi[i], phid[i]) for i, c in enumerate(self.correlations)]
        )
        return jnp.stack([phi, psi], axis=-1)

    # -- energies ------------------------------------------------------------------------
    def kinetic_energy(self, q, qd):
        """``T = ½ Σ I_i φ̇_i²`` [J]."""
        _, phid = self.stroke_rates(q, qd)
        return 0.5 * jnp.sum(self.stroke_inertia * phid**2)

    def potential_energy(self, q):
        """``V`` [J]: the actuator spring."""
        return self.actuator.potential(self.kinematics.actuator_deflections(q)[0])

    def energy(self, y):
        """``T + V`` [J] of state ``y = (q, q̇)``."""
        q, qd = self._split(y)
        return self.kinetic_energy(q, qd) + self.potential_energy(q)

    # -- loads ---------------------------------------------------------------------------
    def aero_moments(self, q, qd):
        """Aerodynamic moment of each wing about its stroke axis [N m], shape (2,)."""
        if self.aero is None:
            return jnp.zeros(2)
        _, phid = self.stroke_rates(q, qd)
        alpha = self.angles_of_attack(q)
        return jnp.stack([a.stroke_damping(phid[i], alpha[i]) for i, a in enumerate(self.aero)])

    def generalized_forces(self, t, q, qd):
        """``Q = F(t) ∂x/∂q + Σ_i M_i ∂φ_i/∂q`` [N per m of δ1], shape (1,)."""
        _, pull_x = jax.vjp(self.kinematics.actuator_deflections, q)
        (Q,) = pull_x(jnp.atleast_1d(self.actuator.force(self.drive(t))))
        _, pull_phi = jax.vjp(self.stroke, q)
        (Qa,) = pull_phi(self.aero_moments(q, qd))
        return Q + Qa

    # -- equations of motion -------------------------------------------------------------
    def _split(self, y):
        n = y.shape[-1] // 2
        return y[..., :n], y[..., n:]

    def mass_matrix(self, q):
        """``M(q)`` [kg], shape (1, 1): the wings' inertia reflected to δ1."""
        return lagrange.mass_matrix(self.kinetic_energy, q, jnp.zeros_like(q))

    def vector_field(self, t, y, args=None):
        """``ẏ = (q̇, q̈)``; diffrax signature."""
        q, qd = self._split(y)
        qdd = lagrange.accelerations(
            self.kinetic_energy, self.potential_energy, q, qd, self.generalized_forces(t, q, qd)
        )
        return jnp.concatenate([qd, qdd])

    @property
    def period(self):
        """Drive period [s]."""
        return self.drive.period

    # -- loads on the airframe -----------------------------------------------------------
    def body_loads(self, t, y):
        """Loads of the wings on the airframe in body axes (x_B fore, y_B left, z_B up).

        Same keys as :meth:`FlappingSystem.body_loads`: ``aero_force_B``,
        ``aero_torque_B`` (quasi-steady lift and drag, torque about the common shoulder
        point), ``force_B``, ``torque_B`` (aerodynamic plus the stroke-inertia reaction
        ``−I_i φ̈_i z``; the wing's mass, not modelled here, adds no mean torque) and an
        empty ``multiplier``. Each (n_wings, 3) [N], [N m].
        """
        q, qd = self._split(y)
        qdd = self.vector_field(t, y)[q.shape[0] :]
        phi, phid = self.stroke_rates(q, qd)
        phidd = jax.jvp(lambda z, zd: self.stroke_rates(z, zd)[1], (q, qd), (qd, qdd))[1]
        alpha = self.angles_of_attack(q)
        out = {k: [] for k in ("force_B", "torque_B", "aero_force_B", "aero_torque_B")}
        e_z = jnp.array([0.0, 0.0, 1.0])
        right = jnp.asarray(R_BS_RIGHT)
        for i in range(2):
            if self.aero is None:
                f, m = jnp.zeros(3), jnp.zeros(3)
            else:
                f, m = self.aero[i].loads_S(phi[i], phid[i], alpha[i])
            inertial = -self.stroke_inertia[i] * phidd[i] * e_z
            for key, v, pseudo in (
                ("aero_force_B", f, False),
                ("aero_torque_B", m, True),
                ("force_B", f, False),
                ("torque_B", m + inertial, True),
            ):
                vb = right @ v
                if self.sides[i] < 0:
                    vb = jnp.asarray(MIRROR_Y) @ vb * (-1.0 if pseudo else 1.0)
                out[key].append(vb)
        res = {k: jnp.stack(v) for k, v in out.items()}
        res["multiplier"] = jnp.zeros(0)
        return res
