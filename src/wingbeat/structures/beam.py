"""A geometrically nonlinear wing beam: planar co-rotational bending plus St-Venant twist.

A flexible wing's leading edge as a 1-D beam of length ``L`` [m], clamped at the root
(x = 0) and straight along x in its unloaded state, cut into ``n`` equal elements of
length ``h = L/n`` [m]. Each node carries

- the in-plane displacements ``u`` (along the span, x) and ``w`` (normal to it, z) [m]
  and the section rotation ``θ`` [rad], positive from x towards z (small θ = dw/dx);
- the twist ``φ`` [rad] about the beam axis.

**Bending (large rotations).** Crisfield's co-rotational element (Crisfield, *Non-linear
Finite Element Analysis of Solids and Structures*, vol. 1, 1991, ch. 7) with the
"shallow-arch" local strain. For an element with current chord ``d = p_b − p_a``
(``p = X + (u, w)``), chord length ``l = |d|`` and nodal directors
``t = (cos θ, sin θ)``, the local end rotations are the angles from the chord to the
directors, ``θ_a,b = atan2(d × t_a,b, d · t_a,b)`` (so a rigid rotation or translation
of the element leaves them and the strain energy exactly unchanged). The element is a
cubic Euler–Bernoulli beam in the frame of its chord:

    ε   = (l − h)/h + (2θ_a² − θ_a θ_b + 2θ_b²)/30        (mean axial strain)
    U_e = ½ EA h ε² + (2 EI/h)(θ_a² + θ_a θ_b + θ_b²)       [J]

The second term of ε is the mean of ½ w'² of the local cubic; with it a uniformly bent
element's chord is that of its arc to O((h/R)⁴), so a pure end moment bends the mesh
onto the exact circle of radius EI/M. The internal force is ``jax.grad`` of the strain
energy and the tangent stiffness its ``jax.hessian``: everything stays differentiable.

**Twist (St-Venant, uncoupled).** Linear two-node elements, ``U_e = GJ (φ_b − φ_a)²/(2h)``,
consistent mass ``ρJ h/6 [[2, 1], [1, 2]]``. In this first version the twist is
*independent of the bending*: no bending–torsion coupling, no large-rotation kinematics
of the twist (a 3-D geometrically exact beam is the later step), no warping.

**Mass.** The consistent mass matrix of the undeformed elements (linear axial, cubic
Hermite transverse, with rotary inertia ρI), constant in time. It is exact for the
small-amplitude vibration (the modal analysis); for large-rotation dynamics the
co-rotational inertia would depend on the configuration, which is not modelled (the
free-vibration integration conserves ``½ v·M v + U`` exactly all the same).

**Loads.** End loads at the tip: a *dead* force (fixed direction in space) and a moment.
In the plane a moment does the work ``M θ_tip`` whichever way the section turns, so it
is both dead and follower. The static solve is optimistix Newton with load stepping;
the modal analysis is ``K v = ω² M v`` about the undeformed state (scipy ``eigh``);
free vibration is integrated with diffrax.

**Sections.** :func:`tube_section`, :func:`rod_section`, :func:`strip_section` give the
closed-form stiffnesses and inertias of a carbon tube or rod, a vein or a membrane
strip; :func:`composite_section` sums several members (parallel-axis theorem).

All quantities SI: EA [N], EI [N m²], GJ [N m²], ρA [kg/m], ρI [kg m], ρJ [kg m].
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from dataclasses import dataclass

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
import scipy.linalg

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
from wingbeat.concrete import real_scalar
from wingbeat.errors import ParameterError
from wingbeat.programs import stored_jit

__all__ = [
    "BeamModes",
    "FreeVibration",
    "Section",
    "StaticSolution",
    "WingBeam",
    "composite_section",
    "free_vibration",
    "modes",
    "rod_section",
    "solve_static",
    "strip_section",
    "tube_section",
]


def _check_real(key: str, value: object, unit: str, allow_zero: bool = False) -> float:
    v = real_scalar(value)
    if v is None:
        raise ParameterError(key, value, "must be a real number", f"a float {unit}")
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        allowed = f"a finite float >= 0 {unit}" if allow_zero else f"a finite float > 0 {unit}"
        raise ParameterError(key, value, "invalid beam parameter", allowed)
    return v


# ---------------------------------------------------------------------------------------
# cross sections
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Section:
    """Stiffness and inertia of a beam section, per unit length, about its own centroid.

    EA [N], EI [N m²] (bending in the beam's x–z plane, about the section's y axis),
    GJ [N m²] (St-Venant torsion), rho_A [kg/m], rho_I [kg m] (rotary inertia of the
    bending), rho_J [kg m] (polar inertia about the beam axis).
    """

    EA: float
    EI: float
    GJ: float
    rho_A: float
    rho_I: float
    rho_J: float

    def beam(self, length_m: float, n_elements: int) -> WingBeam:
        """A :class:`WingBeam` of this section, ``length_m`` [m] long, ``n_elements`` elements."""
        return WingBeam(length_m, n_elements, self.EA, self.EI, self.GJ, self.rho_A,
                        self.rho_I, self.rho_J)  # fmt: skip


def tube_section(outer_diameter_m, wall_m, E_Pa, G_Pa, rho) -> Section:
    """Thin- or thick-walled circular tube (a carbon rod's pultruded tube).

    ``D`` = ``outer_diameter_m`` [m], ``t`` = ``wall_m`` [m] (0 < t ≤ D/2; t = D/2 is a
    solid rod), Young's modulus ``E_Pa`` [Pa], shear modulus ``G_Pa`` [Pa], density
    ``rho`` [kg/m³]. With ``d = D − 2t``:
    ``A = π(D² − d²)/4``, ``I = π(D⁴ − d⁴)/64``, ``J = 2I`` (exact St-Venant constant of a
    circular tube), so EA = E A, EI = E I, GJ = G J, ρA, ρI, ρJ = ρ J.
    """
    D = _check_real("outer_diameter_m", outer_diameter_m, "[m]")
    t = _check_real("wall_m", wall_m, "[m]")
    if t > D / 2:
        raise ParameterError("wall_m", wall_m, "wall thicker than the tube's radius",
                             f"0 < wall_m <= outer_diameter_m/2 = {D / 2:g} m")  # fmt: skip
    E = _check_real("E_Pa", E_Pa, "[Pa]")
    G = _check_real("G_Pa", G_Pa, "[Pa]")
    r = _check_real("rho", rho, "[kg/m^3]")
    d = D - 2 * t
    A = math.pi * (D**2 - d**2) / 4
    inertia = math.pi * (D**4 - d**4) / 64
    J = 2 * inertia
    return Section(E * A, E * inertia, G * J, r * A, r * inertia, r * J)


def rod_section(diameter_m, E_Pa, G_Pa, rho) -> Section:
    """Solid circular rod of ``diameter_m`` [m]: :func:`tube_section` with wall D/2
    (``A = πD²/4``, ``I = πD⁴/64``, ``J = πD⁴/32``)."""
    D = _check_real("diameter_m", diameter_m, "[m]")
    return tube_section(D, D / 2, E_Pa, G_Pa, rho)


def strip_section(width_m, thickness_m, E_Pa, G_Pa, rho) -> Section:
    """Thin rectangular strip (a membrane panel or a flat vein), width ``b`` = ``width_m``
    [m] in the section's y direction, thickness ``t`` = ``thickness_m`` [m] along z
    (bending through the thickness): ``A = b t``, ``I = b t³/12``, torsion constant
    ``J = b t³/3`` (thin strip, b ≫ t; overestimates by about 0.63 t/b), polar inertia
    ``ρ b t (b² + t²)/12``."""
    b = _check_real("width_m", width_m, "[m]")
    t = _check_real("thickness_m", thickness_m, "[m]")
    E = _check_real("E_Pa", E_Pa, "[Pa]")
    G = _check_real("G_Pa", G_Pa, "[Pa]")
    r = _check_real("rho", rho, "[kg/m^3]")
    A = b * t
    inertia = b * t**3 / 12
    return Section(E * A, E * inertia, G * b * t**3 / 3, r * A, r * inertia,
                   r * A * (b**2 + t**2) / 12)  # fmt: skip


def composite_section(members: Iterable[tuple[Section, float, float]]) -> Section:
    """Several members ``(section, y_m, z_m)`` at section coordinates (y chordwise, z
    normal to the wing) [m], bonded into one beam.

    The bending axis is the modulus-weighted centroid ``z̄ = Σ EA_i z_i / Σ EA_i``; the
    twist axis is ``(ȳ, z̄)`` likewise. Parallel-axis sums:
    ``EI = Σ (EI_i + EA_i (z_i − z̄)²)``, ``ρI = Σ (ρI_i + ρA_i (z_i − z̄)²)``,
    ``ρJ = Σ (ρJ_i + ρA_i ((y_i − ȳ)² + (z_i − z̄)²))``, EA and ρA simple sums.
    ``GJ = Σ GJ_i``: each member twists about its own axis (open, unconnected members;
    no closed-cell torsion and no bending of offset members by the twist), a lower bound
    for a bonded section.
    """
    rows = list(members)
    if not rows:
        raise ParameterError("members", rows, "no members", "one or more (Section, y_m, z_m)")
    for i, row in enumerate(rows):
        if not (isinstance(row, tuple) and len(row) == 3 and isinstance(row[0], Section)):
            raise ParameterError(f"members[{i}]", row, "not a member", "(Section, y_m, z_m)")
        for k, c in ((1, "y_m"), (2, "z_m")):
            v = real_scalar(row[k])
            if v is None or not math.isfinite(v):
                raise ParameterError(f"members[{i}].{c}", row[k], "must be finite", "a float [m]")
    EA = sum(s.EA for s, _, _ in rows)
    ybar = sum(s.EA * y for s, y, _ in rows) / EA
    zbar = sum(s.EA * z for s, _, z in rows) / EA
    return Section(
        EA=EA,
        EI=sum(s.EI + s.EA * (z - zbar) ** 2 for s, _, z in rows),
        GJ=sum(s.GJ for s, _, _ in rows),
        rho_A=sum(s.rho_A for s, _, _ in rows),
        rho_I=sum(s.rho_I + s.rho_A * (z - zbar) ** 2 for s, _, z in rows),
        rho_J=sum(s.rho_J + s.rho_A * ((y - ybar) ** 2 + (z - zbar) ** 2) for s, y, z in rows),
    )


# ---------------------------------------------------------------------------------------
# the beam
# ---------------------------------------------------------------------------------------


class WingBeam(eqx.Module):
    """Clamped-free wing beam along x, ``n_elements`` equal elements (see the module text).

    Parameters
    ----------
    length_m : float
        L [m], > 0.
    n_elements : int
        n ≥ 1 (n + 1 nodes; node 0 is the clamped root).
    EA : float
        Axial stiffness [N], > 0.
    EI : float
        Bending stiffness in the x–z plane [N m²], > 0.
    GJ : float
        St-Venant torsional stiffness [N m²], > 0.
    rho_A : float
        Mass per unit length [kg/m], > 0.
    rho_I : float
        Rotary inertia of the bending per unit length [kg m], ≥ 0 (0: Euler–Bernoulli).
    rho_J : float
        Polar mass moment of inertia per unit length [kg m], > 0.

    Bending state ``q``: an array (n + 1, 3) of nodal (u [m], w [m], θ [rad]), or its
    flattening, node-major. The clamped root's three DOFs are dropped from the "free"
    vectors (length 3n) that the solvers use. Twist state ``φ``: (n + 1,) [rad].
    """

    length_m: float
    n_elements: int = eqx.field(static=True)
    EA: float
    EI: float
    GJ: float
    rho_A: float
    rho_I: float
    rho_J: float

    def __check_init__(self):
        n = self.n_elements
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
            raise ParameterError("n_elements", n, "invalid element count", "an int >= 1")
        units = {"length_m": "[m]", "EA": "[N]", "EI": "[N m^2]", "GJ": "[N m^2]",
                 "rho_A": "[kg/m]", "rho_I": "[kg m]", "rho_J": "[kg m]"}  # fmt: skip
        for name, unit in units.items():
            value = getattr(self, name)
            if isinstance(value, jax.core.Tracer):  # traced: validated where it was made
                continue
            _check_real(name, value, unit, allow_zero=name == "rho_I")

    # ----- geometry -----
    @property
    def n_nodes(self) -> int:
        return self.n_elements + 1

    @property
    def element_length(self):
        """h = L/n [m]."""
        return self.length_m / self.n_elements

    def node_x(self):
        """Undeformed node positions along the span, (n + 1,) [m]."""
        return jnp.linspace(0.0, 1.0, self.n_nodes) * self.length_m

    def positions(self, q):
        """Deformed node positions (x, z), (n + 1, 2) [m], of the bending state ``q``."""
        q = jnp.reshape(q, (self.n_nodes, 3))
        return jnp.stack([self.node_x() + q[:, 0], q[:, 1]], axis=1)

    def full(self, q_free):
        """The (n + 1, 3) bending state with the clamped root's zeros put back."""
        q_free = jnp.reshape(q_free, (self.n_elements, 3))
        return jnp.concatenate([jnp.zeros((1, 3), q_free.dtype), q_free], axis=0)

    # ----- bending -----
    def _element_energy(self, qe):
        """Strain energy [J] of one element from its six DOFs (u_a, w_a, θ_a, u_b, w_b, θ_b)
        (the straight reference: the element's chord is x-directed, of length h)."""
        h = self.element_length
        d = jnp.array([h + qe[3] - qe[0], qe[4] - qe[1]])
        ln = jnp.sqrt(d[0] ** 2 + d[1] ** 2)

        def local_rotation(theta):
            tx, tz = jnp.cos(theta), jnp.sin(theta)
            return jnp.arctan2(d[0] * tz - d[1] * tx, d[0] * tx + d[1] * tz)

        ta, tb = local_rotation(qe[2]), local_rotation(qe[5])
        eps = (ln - h) / h + (2 * ta**2 - ta * tb + 2 * tb**2) / 30
        return 0.5 * self.EA * h * eps**2 + (2 * self.EI / h) * (ta**2 + ta * tb + tb**2)

    def _element_dofs(self, q):
        q = jnp.reshape(q, (self.n_nodes, 3))
        return jnp.concatenate([q[:-1], q[1:]], axis=1)  # (n, 6)

    def _assemble(self, blocks):
        """Sum element (n, 6, 6) blocks into the (3(n + 1), 3(n + 1)) matrix."""
        dofs = 3 * np.arange(self.n_elements)[:, None] + np.arange(6)[None, :]
        rows = np.broadcast_to(dofs[:, :, None], blocks.shape)
        cols = np.broadcast_to(dofs[:, None, :], blocks.shape)
        size = 3 * self.n_nodes
        return jnp.zeros((size, size), blocks.dtype).at[rows, cols].add(blocks)

    @eqx.filter_jit
    def strain_energy(self, q):
        """Bending strain energy U(q) [J] of the full (unclamped) state ``q`` (n + 1, 3)."""
        return jnp.sum(jax.vmap(self._element_energy)(self._element_dofs(q)))

    @eqx.filter_jit
    def internal_force(self, q):
        """f_int = ∂U/∂q, (n + 1, 3) [N, N, N m] (``jax.grad`` of :meth:`strain_energy`);
        static equilibrium is ``f_int = f_ext``."""
        return jax.grad(self.strain_energy)(jnp.reshape(q, (self.n_nodes, 3)))

    @eqx.filter_jit
    def tangent_stiffness(self, q):
        """K_T = ∂²U/∂q², (3(n + 1), 3(n + 1)), node-major: ``jax.hessian`` of each
        element's energy, assembled."""
        blocks = jax.vmap(jax.hessian(self._element_energy))(self._element_dofs(q))
        return self._assemble(blocks)

    def external_force(self, tip_force=(0.0, 0.0), tip_moment=0.0):
        """Nodal load vector (n + 1, 3) of a dead tip force (F_x, F_z) [N] and tip moment
        M [N m] (positive from x towards z)."""
        f = jnp.zeros((self.n_nodes, 3))
        fx, fz = tip_force
        return f.at[-1].set(jnp.array([fx, fz, tip_moment], dtype=f.dtype))

    def potential_energy(self, q, tip_force=(0.0, 0.0), tip_moment=0.0):
        """Total potential Π = U(q) − f_ext · q [J] of the conservative tip loads."""
        f = self.external_force(tip_force, tip_moment)
        return self.strain_energy(q) - jnp.sum(f * jnp.reshape(q, (self.n_nodes, 3)))

    @eqx.filter_jit
    def mass_matrix(self):
        """Consistent mass matrix (3(n + 1), 3(n + 1)) [kg, kg m, kg m²] of the undeformed
        elements: ρA h/6 [[2, 1], [1, 2]] on u; ρA h/420 × the cubic Hermite matrix plus
        ρI/(30 h) × the rotary-inertia matrix on (w, θ)."""
        h, mA, mI = self.element_length, self.rho_A, self.rho_I
        mu = mA * h / 6 * jnp.array([[2.0, 1.0], [1.0, 2.0]])
        mw = mA * h / 420 * jnp.array([[156, 22 * h, 54, -13 * h],
                                       [22 * h, 4 * h**2, 13 * h, -3 * h**2],
                                       [54, 13 * h, 156, -22 * h],
                                       [-13 * h, -3 * h**2, -22 * h, 4 * h**2]])  # fmt: skip
        mr = mI / (30 * h) * jnp.array([[36, 3 * h, -36, 3 * h],
                                        [3 * h, 4 * h**2, -3 * h, -(h**2)],
                                        [-36, -3 * h, 36, -3 * h],
                                        [3 * h, -(h**2), -3 * h, 4 * h**2]])  # fmt: skip
        me = jnp.zeros((6, 6))
        me = me.at[jnp.ix_(jnp.array([0, 3]), jnp.array([0, 3]))].set(mu)
        iw = jnp.array([1, 2, 4, 5])
        me = me.at[jnp.ix_(iw, iw)].set(mw + mr)
        return self._assemble(jnp.broadcast_to(me, (self.n_elements, 6, 6)))

    # ----- clamped root -----
    def free_strain_energy(self, q_free):
        """U of the clamped beam as a function of the 3n free DOFs [J]."""
        return self.strain_energy(self.full(q_free))

    @eqx.filter_jit
    def free_internal_force(self, q_free):
        """∂U/∂q_free (3n,) of the clamped beam."""
        return jnp.ravel(jax.grad(self.free_strain_energy)(jnp.ravel(q_free)))

    @eqx.filter_jit
    def free_tangent_stiffness(self, q_free):
        """Clamped tangent stiffness (3n, 3n): :meth:`tangent_stiffness` without the root."""
        return self.tangent_stiffness(self.full(q_free))[3:, 3:]

    def free_mass_matrix(self):
        """Clamped mass matrix (3n, 3n)."""
        return self.mass_matrix()[3:, 3:]

    # ----- twist -----
    def torsion_energy(self, phi):
        """St-Venant twist energy Σ GJ (φ_b − φ_a)²/(2h) [J], ``phi`` (n + 1,) [rad]."""
        return jnp.sum(self.GJ * jnp.diff(phi) ** 2) / (2 * self.element_length)

    @eqx.filter_jit
    def torsion_stiffness(self):
        """Clamped twist stiffness (n, n) [N m/rad] (hessian of :meth:`torsion_energy`)."""
        zero = jnp.zeros(self.n_elements)
        k = jax.hessian(lambda p: self.torsion_energy(jnp.concatenate([jnp.zeros(1), p])))
        return k(zero)

    @eqx.filter_jit
    def torsion_mass(self):
        """Clamped consistent twist inertia matrix (n, n) [kg m²], ρJ h/6 [[2, 1], [1, 2]]
        per element."""
        n, h = self.n_elements, self.element_length
        main = jnp.full(n, 4.0).at[-1].set(2.0)
        off = jnp.ones(n - 1)
        return self.rho_J * h / 6 * (jnp.diag(main) + jnp.diag(off, 1) + jnp.diag(off, -1))


# ---------------------------------------------------------------------------------------
# static solve
# ---------------------------------------------------------------------------------------


class StaticSolution(eqx.Module):
    """Equilibria along the load path of :func:`solve_static`.

    ``load_factors`` (k,) [-]; ``q`` (k, n + 1, 3) full bending states; ``positions``
    (k, n + 1, 2) deformed node positions (x, z) [m]; ``tip`` (k, 3) tip (u, w, θ).
    """

    load_factors: jax.Array
    q: jax.Array
    positions: jax.Array
    tip: jax.Array


def _scales(beam):
    """DOF scale (L on u, w; 1 on θ) and force scale (EI/L² on forces, EI/L on moments)
    of the free vector: Newton works on the dimensionless state."""
    L, EI = beam.length_m, beam.EI
    y = jnp.tile(jnp.array([L, L, 1.0]), beam.n_elements)
    f = jnp.tile(jnp.array([EI / L**2, EI / L**2, EI / L]), beam.n_elements)
    return y, f


@stored_jit
def _load_path(beam, f_ext_free, factors, rtol, atol, max_steps):
    # optimistix stops when both the Newton step (on z = q/scale) is below
    # atol + rtol |z| and the residual below atol. The residual's round-off grows with
    # EA L²/EI (the axial strain is a difference of nearly equal lengths, ~ eps EA L²/EI in
    # units of EI/L²), so the residual is divided by c = max(1, 1000 eps (EA L²/EI)/atol);
    # Newton's iterates are unchanged by the constant, and the step test still holds.
    solver = optx.Newton(rtol=rtol, atol=atol)
    y_scale, f_scale = _scales(beam)
    ratio = beam.EA * beam.length_m**2 / beam.EI
    c = jnp.maximum(1.0, 1e3 * jnp.finfo(jnp.float64).eps * ratio / atol)

    def residual(z, lam):
        return (beam.free_internal_force(z * y_scale) - lam * f_ext_free) / (f_scale * c)

    def step(z, lam):
        sol = optx.root_find(residual, solver, z, args=lam, max_steps=max_steps)
        return sol.value, sol.value * y_scale

    _, ys = jax.lax.scan(step, jnp.zeros_like(f_ext_free), factors)
    return ys


def solve_static(beam: WingBeam, tip_force=(0.0, 0.0), tip_moment=0.0, n_steps: int = 10,
                 rtol: float = 1e-10, atol: float = 1e-12, max_steps: int = 50) -> StaticSolution:  # fmt: skip
    """Equilibrium of the clamped beam under a dead tip force ``(F_x, F_z)`` [N] and a tip
    moment ``M`` [N m], reached by ``n_steps`` equal load increments (λ = k/n_steps),
    each solved by optimistix Newton (tangent by autodiff) from the previous equilibrium.
    Newton's tolerances ``rtol``/``atol`` are on the dimensionless DOFs (u/L, w/L, θ);
    a step that does not converge in ``max_steps`` iterations raises (optimistix)."""
    if isinstance(n_steps, bool) or not isinstance(n_steps, numbers.Integral) or n_steps < 1:
        raise ParameterError("n_steps", n_steps, "invalid load-step count", "an int >= 1")
    for i, c in enumerate(tip_force):
        if real_scalar(c) is None or not math.isfinite(real_scalar(c)):
            raise ParameterError(f"tip_force[{i}]", c, "must be finite", "a float [N]")
    if real_scalar(tip_moment) is None or not math.isfinite(real_scalar(tip_moment)):
        raise ParameterError("tip_moment", tip_moment, "must be finite", "a float [N m]")
    f = jnp.ravel(beam.external_force(tip_force, tip_moment))[3:]
    factors = jnp.arange(1, n_steps + 1) / n_steps
    ys = _load_path(beam, f, factors, rtol, atol, max_steps)
    q = jax.vmap(beam.full)(ys)
    return StaticSolution(factors, q, jax.vmap(beam.positions)(q), q[:, -1, :])


# ---------------------------------------------------------------------------------------
# modes and free vibration
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BeamModes:
    """Small-amplitude modes about the undeformed state.

    ``bending_omega`` (3n,) [rad/s] ascending and ``bending_shapes`` (3n, 3n) (columns,
    M-normalised, free DOFs); ``torsion_omega`` (n,) [rad/s] and ``torsion_shapes`` (n, n).
    In-plane bending modes include the axial ones (u), whose frequencies are high.
    """

    bending_omega: np.ndarray
    bending_shapes: np.ndarray
    torsion_omega: np.ndarray
    torsion_shapes: np.ndarray


@stored_jit
def _linear_matrices(beam):
    k = beam.free_tangent_stiffness(jnp.zeros(3 * beam.n_elements))
    return k, beam.free_mass_matrix(), beam.torsion_stiffness(), beam.torsion_mass()


def modes(beam: WingBeam) -> BeamModes:
    """Solve ``K v = ω² M v`` (scipy.linalg.eigh) for the clamped bending (K = tangent
    stiffness at q = 0) and twist."""
    k, m, kt, mt = (np.asarray(a) for a in _linear_matrices(beam))
    lam, v = scipy.linalg.eigh(k, m)
    lt, vt = scipy.linalg.eigh(kt, mt)
    return BeamModes(np.sqrt(np.clip(lam, 0, None)), v, np.sqrt(np.clip(lt, 0, None)), vt)


class FreeVibration(eqx.Module):
    """Unforced motion: ``ts`` (k,) [s], ``q`` (k, n + 1, 3), ``v`` (k, 3n) free
    velocities, ``energy`` (k,) [J] = ½ v·M v + U(q)."""

    ts: jax.Array
    q: jax.Array
    v: jax.Array
    energy: jax.Array


@stored_jit
def _integrate(beam, q0, v0, ts, rtol, atol, max_steps):
    m = beam.free_mass_matrix()
    m_inv = jnp.linalg.inv(m)

    def field(t, y, args):
        q, v = y
        return v, -m_inv @ beam.free_internal_force(q)

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        diffrax.Dopri8(),
        t0=ts[0],
        t1=ts[-1],
        dt0=None,
        y0=(q0, v0),
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        max_steps=max_steps,
    )
    qs, vs = sol.ys
    energy = jax.vmap(lambda q, v: 0.5 * v @ m @ v + beam.free_strain_energy(q))(qs, vs)
    return qs, vs, energy


def free_vibration(beam: WingBeam, q0_free, v0_free, ts, rtol: float = 1e-10,
                   atol: float = 1e-13, max_steps: int = 1_000_000) -> FreeVibration:  # fmt: skip
    """Integrate ``M q̈ + f_int(q) = 0`` of the clamped, unloaded, undamped beam from the
    free state ``q0_free`` (3n,) and velocity ``v0_free`` (3n,), saving at ``ts`` [s]
    (diffrax Dopri8, adaptive steps at ``rtol``/``atol``). The constant mass matrix makes
    ``½ v·M v + U`` the exact invariant of the model."""
    ts = jnp.asarray(ts, dtype=float)
    q0 = jnp.ravel(jnp.asarray(q0_free, dtype=float))
    v0 = jnp.ravel(jnp.asarray(v0_free, dtype=float))
    qs, vs, energy = _integrate(beam, q0, v0, ts, rtol, atol, max_steps)
    return FreeVibration(ts, jax.vmap(beam.full)(qs), vs, energy)
