"""The Berkeley MFI thorax as a Lagrangian system: four actuators, two two-stage
transmissions and a wing differential per wing (docs/models.md §29).

Yan, Wood, Avadhanula, Sitti & Fearing (2001). Each wing has a leading and a lagging spar,
each turned by its own actuator through a :class:`~wingbeat.mechanisms.two_stage.
TwoStageTransmission` (slider-crank into a four-bar); the
:class:`~wingbeat.mechanisms.wing_differential.WingDifferential` turns the two spar
azimuths α1 (leading) and α2 (lagging) into the wing's stroke and rotation.

**Coordinates** ``q`` = the four actuator tip deflections [m], in the order
``(leading_left, lagging_left, leading_right, lagging_right)`` (wings left then right, as
:class:`~wingbeat.dynamics.flapping.FlappingSystem`'s ``sides = (-1, 1)``).

**Wing angles** per wing: ``α1 = leading.spar_angle(x_lead)``, ``α2 = lagging.spar_angle(x_lag)``
and ``(φ, ψ) = differential.wing_angles(α1, α2) = ((α1 + α2)/2, asin((L/h) sin(α2 − α1)))``,
exact (no small-angle step). Sign: a positive spar phase α2 − α1 (the lagging spar's tip A
ahead of the leading spar's tip C in azimuth, i.e. toward +y_S for a wing at φ = 0) puts the
trailing edge toward +y_S, which is positive ψ of :mod:`~wingbeat.dynamics.wing_kinematics`
(``y_W = (0, sin ψ, −cos ψ)`` in S at φ = 0): ψ is the differential's β, same sign.
The wing's orientation is taken as ``R_SW(φ, ψ)``; the lagging spar's small out-of-plane
elevation θ(Δ) and the spanwise axis's azimuth offset Δ/2 from φ are not modelled (both
second order in the spar phase).

**Flexures** per wing: the two spar flexures on α1 and α2 and the differential's on
α2 − α1 [rad] (:meth:`ThoraxKinematics.flexure_deflections`).

:func:`linearise` gives the mass and stiffness matrices at rest by autodiff of the
system's energies; :func:`linear_thorax` builds the paper's
:class:`~wingbeat.dynamics.thorax_linear.LinearThorax` (eqs. 4–7) from the same
components in closed form, so the two can be compared (``tests/unit/test_mfi_thorax_dynamics.py``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import (
    _jaxconfig,  # noqa: F401  (64-bit JAX before any array is made)
    xp,
)
from wingbeat.dynamics.flapping import Kinematics
from wingbeat.dynamics.thorax_linear import LinearThorax
from wingbeat.errors import ParameterError
from wingbeat.mechanisms.two_stage import TwoStageTransmission
from wingbeat.mechanisms.wing_differential import WingDifferential
from wingbeat.programs import stored_jit

__all__ = ["INPUTS", "ThoraxKinematics", "linear_thorax", "linearise"]

INPUTS = ("leading_left", "lagging_left", "leading_right", "lagging_right")
"""The actuator inputs (and coordinates) of the thorax, in order."""


class ThoraxKinematics(Kinematics):
    """Coordinates → wing angles of the MFI thorax (module docstring); two wings.

    Written with :mod:`wingbeat.xp` (as are the transmissions' ``spar_angle`` and the
    differential's ``wing_angles``): numbers, CasADi symbols (the engine's equations,
    :func:`~wingbeat.dynamics.flapping_equations.flapping_equations`) or JAX arrays.

    Parameters
    ----------
    leading, lagging : TwoStageTransmission
        The leading and the lagging spar's transmission (actuator tip [m] → spar angle
        [rad], zero at rest); the same on both wings.
    differential : WingDifferential
        Spar azimuths → (stroke, rotation) [rad].
    """

    leading: TwoStageTransmission
    lagging: TwoStageTransmission
    differential: WingDifferential

    def spar_angles(self, q):
        """``(α1, α2)`` [rad], each shape (2,) (left, right), at tip deflections ``q`` [m] (4,)."""
        q = xp.asarray(q)
        return self.leading.spar_angle(q[0::2]), self.lagging.spar_angle(q[1::2])

    def wing_angles(self, q):
        """``(2, 2)`` array of ``(φ, ψ)`` [rad] per wing (left, right), the exact differential."""
        a1, a2 = self.spar_angles(q)
        phi, psi = self.differential.wing_angles(a1, a2)
        return xp.stack([phi, psi], axis=-1)

    def actuator_deflections(self, q):
        """The coordinates themselves: the four actuator tip deflections [m]."""
        return xp.asarray(q)

    def flexure_deflections(self, q):
        """``(6,)`` [rad]: per wing (left, right) the spar flexures α1, α2 and the
        differential's α2 − α1."""
        a1, a2 = self.spar_angles(q)
        return xp.stack([a1, a2, a2 - a1], axis=-1).reshape(-1)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Names of the coordinates, in order (:data:`INPUTS`)."""
        return INPUTS


def linearise(system, y0=None):
    """Mass and stiffness matrices of ``system`` at rest, by autodiff of its energies.

    Parameters
    ----------
    system : FlappingSystem
        Any system (here: on :class:`ThoraxKinematics`).
    y0 : array, optional
        State whose coordinates are the expansion point (default: ``q = 0``); its rates
        are ignored (the expansion is at rest).

    Returns
    -------
    (M, K) : arrays (n, n)
        ``M = ∂²T/∂q̇²`` and ``K = ∂²V/∂q²`` at the point [SI of the coordinates: kg and
        N/m for tip deflections in m].
    """
    n = len(system.coordinate_names)
    q0 = jnp.zeros(n) if y0 is None else jnp.asarray(y0)[:n]
    return _hessians(system, q0)


@stored_jit
def _hessians(system, q0):
    M = jax.hessian(lambda v: system.kinetic_energy(q0, v))(jnp.zeros_like(q0))
    return M, jax.hessian(system.potential_energy)(q0)


def linear_thorax(system, wing: int = 0) -> LinearThorax:
    """The paper's linear thorax (eqs. 4–7) of one wing of ``system``, in closed form.

    Built from the same components as the system, not by differentiating it:

    - ``T = dα/dx`` at rest [rad/m] (the two-stage ``transmission_ratio(0)``; the leading
      and lagging transmissions must have the same),
    - ``λ = L/h`` [-] (the differential's small-angle ratio),
    - ``κ1 = k_a + k_s T²`` [N/m] (actuator tip stiffness and spar flexure),
    - ``κ_d = k_d T²`` [N/m] (differential flexure),
    - ``J_f``, ``J_r`` [kg m²]: the wing's inertia about the stroke axis and about its
      rotation (hinge) axis at rest — ``inertia_W[1, 1]`` and ``inertia_W[0, 0]``, since
      ``ω_W = (ψ̇, −φ̇, 0)`` at ψ = 0 (:func:`~wingbeat.dynamics.wing_kinematics.angular_velocity_W`);
      an actuator mass m_a on each tip (none for ``LinearPiezoActuator``) is folded in as
      ``J_f + 2 m_a/T²`` and ``J_r + m_a/(2 λ² T²)``, which is exact for eqs. (6),
    - ``b_f = b_r = 0``: the quasi-steady aerodynamics are quadratic in the rates, with no
      linear damping at rest.

    Units: the returned :class:`LinearThorax` is in actuator **tip deflections** [m]
    rather than the paper's actuator angles, so its ``transmission_ratio`` is in rad/m and
    its "stiffnesses" in N/m (its docstring's units are per radian of actuator angle); its
    matrices and :meth:`~LinearThorax.natural_frequencies` [Hz] are those of the system's
    per-wing block in ``(x_leading, x_lagging)``. Its ``output_map`` has φ_r = λT(δ1 − δ2)
    while the differential's rotation is λ(α2 − α1): the sign of that row differs
    (the matrices and frequencies do not depend on it).

    Parameters
    ----------
    system : FlappingSystem
        On :class:`ThoraxKinematics`, with flexure stiffnesses ``(k_s, k_s, k_d)`` per wing
        [N m/rad] and linear-spring actuators (``stiffness`` [N/m]).
    wing : int
        0 (left) or 1 (right).

    Raises
    ------
    ParameterError
        If the system is not such a thorax, the two transmissions' ratios differ, the two
        spar flexures differ, or the wing's inertia tensor couples flap and rotation
        (``inertia_W[0, 1] ≠ 0``: eqs. (4)–(7) have no such term).
    """
    kin = system.kinematics
    if not isinstance(kin, ThoraxKinematics):
        raise ParameterError("system", type(kin).__name__, "is not an MFI thorax",
                             "a FlappingSystem on ThoraxKinematics")  # fmt: skip
    if wing not in (0, 1):
        raise ParameterError("wing", wing, "no such wing", "0 (left) or 1 (right)")
    t_lead = float(kin.leading.transmission_ratio(0.0))
    t_lag = float(kin.lagging.transmission_ratio(0.0))
    if not np.isclose(t_lead, t_lag, rtol=1e-12, atol=0.0):
        raise ParameterError("lagging", f"{t_lag:.6g} rad/m",
                             "the linear thorax needs equal leading and lagging ratios",
                             f"{t_lead:.6g} rad/m (the leading spar's)")  # fmt: skip
    k = np.asarray(system.flexure_stiffness, dtype=float)[3 * wing : 3 * wing + 3]
    if k[0] != k[1]:
        raise ParameterError("flexure_stiffness", k.tolist(),
                             "the linear thorax needs equal spar flexures", "k_s = k_s")  # fmt: skip
    acts = system.actuators[2 * wing : 2 * wing + 2]
    k_a = [float(a.stiffness) for a in acts]
    if k_a[0] != k_a[1]:
        raise ParameterError("actuators", k_a, "the linear thorax needs equal actuators")
    if system.has_added_mass:
        raise ParameterError("aerodynamics.added_mass", True,
                             "the linear thorax of eqs. (4)-(7) has no added mass", "false")  # fmt: skip
    inertia = np.asarray(system.wings[wing].inertia_W, dtype=float)
    if inertia[0, 1] != 0.0:
        raise ParameterError("inertia_W", inertia.tolist(),
                             "has a flap-rotation product of inertia, which eqs. (4)-(7) lack",
                             "inertia_W[0, 1] = 0")  # fmt: skip
    t, lam = t_lead, float(kin.differential.ratio)
    act = acts[0]  # its tip mass: ∂²T_a/∂ẋ² (the system counts it only if has_inertia)
    has_mass = getattr(act, "has_inertia", False)
    m_a = float(jax.grad(jax.grad(lambda v: act.kinetic_energy(0.0, v)))(0.0)) if has_mass else 0.0
    return LinearThorax(
        transmission_ratio=t,
        rotation_ratio=lam,
        spar_stiffness=k_a[0] + k[0] * t**2,
        differential_stiffness=k[2] * t**2,
        flap_damping=0.0,
        rotation_damping=0.0,
        flap_inertia=float(inertia[1, 1]) + 2.0 * m_a / t**2,
        rotation_inertia=float(inertia[0, 0]) + m_a / (2.0 * lam**2 * t**2),
    )
