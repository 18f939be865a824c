"""Wings that twist along their span on a prescribed stroke (a flexible wing in the TEC vehicle).

A wing of :class:`~wingbeat.dynamics.prescribed_stroke.PrescribedStrokeSystem` is one
rigid plate pitching at its root. Here the plate twists about its leading edge (the
hinge line x_W, the carbon rod of the thesis's wing), as St-Venant torsion of a beam
along it (the linear twist elements of :class:`~wingbeat.structures.beam.WingBeam`): the
pitch at radius r is

``ψ(r) = ψ + Σ_j N_j(r) φ_j``,

with ψ the root's pitch (held by the root spring and the servo, as for the rigid wing),
``φ_j`` the twist of node j relative to the root (nodes at ``r_j = r_0 + j L/m``, j = 1…m;
the root node is clamped to the root) and ``N_j`` the linear hat functions. Each chordwise
slice of the plate is rigid and turns at its own ``ω(r) = (ψ̇(r), −φ̇ cos ψ(r), φ̇ sin ψ(r))``.

- **kinetic energy** ``T = Σ_s ½ ω_sᵀ I_s ω_s``: the plate cut into slices on three
  Gauss points per element (exact for a rectangle's inertia, which is quadratic in r),
  plus any inertia the wing carries beyond its sheet (``extra_inertia``, markers on the
  hinge line) turning with the root;
- **strain energy** ``U = Σ_e GJ (φ_{e+1} − φ_e)²/(2h)`` (φ_0 = 0), GJ the torsional
  rigidity [N m²];
- **air**: each blade element k of the aerodynamic model (at its radius r_k) meets the
  air at its own pitch ``ψ(r_k)``, through the model's ``strip_loads(ω_S, z)``
  (:func:`~wingbeat.aero.passive.strip_loads`; quasi-steady or with Peters' inflow); its
  moment about x_W does the work ``M_x,k δψ(r_k)``.

The equations are Lagrange's for the coordinates ``q = (ψ, φ_1…φ_m)`` of each wing with
the stroke prescribed, ``M q̈ = Q + ∂T/∂q − (∂p/∂q q̇ + ∂p/∂φ φ̇ + ∂p/∂φ̇ φ̈)`` with
``p = ∂T/∂q̇``. The vector field evaluates their closed forms (:meth:`WingTwist.mass_matrix`,
constant, and :meth:`WingTwist.inertial_force`); the autodiff Lagrangian of
:meth:`WingTwist.kinetic` is their test reference. With the twist nodes at zero the wing's
loads and energy are the rigid wing's (tests).

Not modelled: bending (flap and lag of the rod), the chordwise camber of the membrane,
structural damping (the air damps the twist through the rotational damping of each
strip), warping and the rod's own inertia (``ρJ`` of a 1 mm rod is 3e-4 of the sheet's).

State ``y = (ψ_1…ψ_n, θ_1…θ_n, φ_{1,1}…φ_{n,m}, their rates, z)``: root pitches, servo
angles, twists wing by wing, their rates, then the aerodynamic states (wing by wing).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import xp
from wingbeat.dynamics.prescribed_stroke import PrescribedStrokeSystem
from wingbeat.dynamics.wing_kinematics import (
    MIRROR_Y,
    R_BS_RIGHT,
    angular_velocity_W,
    stroke_rotation,
)
from wingbeat.errors import ParameterError

__all__ = ["TwistingStrokeSystem", "WingTwist", "hat_functions"]

_omega_ad = jax.vmap(angular_velocity_W, in_axes=(None, 0, None, 0))
_rotation = jax.vmap(stroke_rotation, in_axes=(None, 0))


def strip_omega(phi_dot, psi, psi_dot):
    """Angular velocity in each slice's own wing axes, ``(ψ̇, −φ̇ cos ψ, φ̇ sin ψ)``
    [rad/s], (k, 3), for slice pitches ``psi`` (k,) [rad] and rates (k,) at stroke rate
    ``phi_dot`` (the closed form of
    :func:`~wingbeat.dynamics.wing_kinematics.angular_velocity_W`, tested against it)."""
    return xp.stack([psi_dot, -phi_dot * xp.cos(psi), phi_dot * xp.sin(psi)], -1)


def hat_functions(nodes, r) -> np.ndarray:
    """Linear hat functions of the nodes ``nodes[1:]`` [m] at radii ``r`` [m], (len(r), m):
    column j is 1 at node j + 1 and 0 at the others (the root node ``nodes[0]`` is clamped);
    constant past the ends."""
    nodes, r = np.asarray(nodes, dtype=float), np.asarray(r, dtype=float)
    eye = np.eye(len(nodes))
    return np.stack([np.interp(r, nodes, eye[j]) for j in range(1, len(nodes))], axis=1)


class WingTwist(eqx.Module):
    """The twist of one wing: its nodes, rigidity and the slices that carry its mass.

    Parameters (SI)
    ----------
    nodes : (m + 1,) node radii [m], the root first.
    torsional_rigidity : GJ [N m²], > 0.
    slice_shape : (k, m) twist shape at the mass slices; slice_inertia_W : (k, 3, 3) each
        slice's inertia about the W origin in its own wing axes [kg m²]; slice_mass : (k,)
        [kg]; slice_center_W : (k, 3) [m].
    root_inertia_W, root_mass, root_center_W : what turns with the root only (the wing's
        inertia beyond the sheet's slices).
    aero_shape : (n, m) twist shape at the aerodynamic model's strips.
    """

    nodes: jax.Array
    torsional_rigidity: float
    slice_shape: jax.Array
    slice_inertia_W: jax.Array
    slice_mass: jax.Array
    slice_center_W: jax.Array
    root_inertia_W: jax.Array
    root_mass: float
    root_center_W: jax.Array
    aero_shape: jax.Array

    @classmethod
    def from_plate(cls, wing, planform, areal_density, thickness, elements: int,
                   torsional_rigidity, aero_radii) -> WingTwist:  # fmt: skip
        """The twist of a uniform sheet with outline ``planform`` (areal density [kg/m²],
        thickness [m]) on ``elements`` equal elements over its span, GJ
        ``torsional_rigidity`` [N m²]; ``wing`` (the rigid
        :class:`~wingbeat.dynamics.flapping.Wing`) gives the inertia beyond the sheet;
        ``aero_radii`` (n,) the aerodynamic strips' radii [m]."""
        if not (isinstance(elements, int) and 1 <= elements <= 64):
            raise ParameterError("elements", elements, "an integer from 1 to 64")
        gj = float(torsional_rigidity)
        if not (np.isfinite(gj) and gj > 0):
            raise ParameterError("torsional_rigidity", gj, "must be a finite number > 0 [N m²]")
        r0, r1 = planform.root_offset, planform.tip_radius
        nodes = np.linspace(r0, r1, elements + 1)
        x, wx = np.polynomial.legendre.leggauss(3)
        h = (r1 - r0) / elements
        r = ((nodes[:-1, None] + nodes[1:, None]) / 2 + h / 2 * x[None, :]).ravel()
        w = np.tile(h / 2 * wx, elements)
        le = np.asarray(planform.leading_edge(r), dtype=float)
        te = np.asarray(planform.trailing_edge(r), dtype=float)
        c = te - le
        s = areal_density * w  # mass per chord length of each slice [kg/m]
        m = s * c
        sy = s * (te**2 - le**2) / 2
        syy = s * (te**3 - le**3) / 3
        tz = m * thickness**2 / 12
        inertia = np.zeros((r.size, 3, 3))
        inertia[:, 0, 0] = syy + tz
        inertia[:, 1, 1] = m * r**2 + tz
        inertia[:, 2, 2] = m * r**2 + syy
        inertia[:, 0, 1] = inertia[:, 1, 0] = -r * sy
        center = np.stack([r, sy / np.where(m > 0, m, 1.0), 0 * r], -1)
        total_m = float(wing.mass)
        root_m = total_m - float(m.sum())
        root_c = total_m * np.asarray(wing.center_W) - (m[:, None] * center).sum(0)
        root_c = root_c / root_m if root_m > 1e-12 * total_m else np.zeros(3)
        return cls(
            nodes=jnp.asarray(nodes), torsional_rigidity=gj,
            slice_shape=jnp.asarray(hat_functions(nodes, r)),
            slice_inertia_W=jnp.asarray(inertia), slice_mass=jnp.asarray(m),
            slice_center_W=jnp.asarray(center),
            root_inertia_W=jnp.asarray(np.asarray(wing.inertia_W) - inertia.sum(0)),
            root_mass=max(root_m, 0.0), root_center_W=jnp.asarray(root_c),
            aero_shape=jnp.asarray(hat_functions(nodes, aero_radii)),
        )  # fmt: skip

    @property
    def n_nodes(self) -> int:
        """m, the twist coordinates."""
        return self.slice_shape.shape[1]

    def stiffness(self):
        """The (m, m) stiffness of the twists [N m/rad] (GJ/h, the root node clamped)."""
        m = self.n_nodes
        k = self.torsional_rigidity / (self.nodes[1:] - self.nodes[:-1])
        zero = xp.zeros_like(k[0])

        def entry(i, j):
            if i == j:
                return k[i] + k[i + 1] if i + 1 < m else k[i]
            return -k[max(i, j)] if abs(i - j) == 1 else zero

        return xp.stack([xp.stack([entry(i, j) for j in range(m)]) for i in range(m)])

    def mass_matrix(self):
        """The (m + 1, m + 1) mass matrix of ``q = (ψ, φ_1…φ_m)`` [kg m²]: ``Σ_s I_xx,s
        b_s b_sᵀ`` with ``b_s = (1, N(r_s))`` (constant: each slice pitches about x_W)."""
        B = xp.concatenate([xp.ones_like(self.slice_shape[:, :1]), self.slice_shape], 1)
        M = xp.einsum("k,ki,kj->ij", self.slice_inertia_W[:, 0, 0], B, B)
        corner = np.zeros(M.shape)
        corner[0, 0] = 1.0
        return M + self.root_inertia_W[0, 0] * corner

    def inertial_force(self, q, phid, phidd):
        """``∂T/∂q − (d/dt ∂T/∂q̇ − M q̈)`` [N m], (m + 1,), the stroke's inertial load on
        the coordinates: ``Σ_s b_s g(I_s, ψ_s)`` with
        ``g = I_xy φ̈ cos ψ − I_xz φ̈ sin ψ + ½ (I_zz − I_yy) φ̇² sin 2ψ − I_yz φ̇² cos 2ψ``
        (from ``T = ½ ωᵀ I ω`` with ``ω = (ψ̇, −φ̇ cos ψ, φ̇ sin ψ)``; the ψ̇ terms cancel;
        tested against the autodiff Lagrangian of :meth:`kinetic`)."""

        def g(I, psi):
            return (I[..., 0, 1] * phidd * xp.cos(psi) - I[..., 0, 2] * phidd * xp.sin(psi)
                    + 0.5 * (I[..., 2, 2] - I[..., 1, 1]) * phid**2 * xp.sin(2 * psi)
                    - I[..., 1, 2] * phid**2 * xp.cos(2 * psi))  # fmt: skip

        gs = g(self.slice_inertia_W, q[0] + self.slice_shape @ q[1:])
        g0 = g(self.root_inertia_W, q[0])
        return xp.concatenate([xp.atleast_1d(xp.sum(gs) + g0), self.slice_shape.T @ gs])

    def kinetic(self, q, qd, phi, phid):
        """Kinetic energy [J] at coordinates ``q = (ψ, φ_1…φ_m)`` and rates, stroke
        ``phi`` [rad], ``phid`` [rad/s]."""
        psi_s = q[0] + self.slice_shape @ q[1:]
        w = _omega_ad(phi, psi_s, phid, qd[0] + self.slice_shape @ qd[1:])
        w0 = angular_velocity_W(phi, q[0], phid, qd[0])
        return 0.5 * jnp.einsum("ki,kij,kj->", w, self.slice_inertia_W, w) + 0.5 * (
            w0 @ self.root_inertia_W @ w0
        )

    def strip_motion(self, q, qd, phi, phid):
        """Pitch ψ(r_k) [rad] and angular velocity ω_k [rad/s] (n, 3) of the aero strips."""
        psi = q[0] + self.aero_shape @ q[1:]
        return psi, strip_omega(phid, psi, qd[0] + self.aero_shape @ qd[1:])

    def angular_momentum(self, q, qd, phi, phid):
        """Angular momentum about the shoulder in stroke axes [kg m²/s], (3,)."""
        psi_s = q[0] + self.slice_shape @ q[1:]
        w = strip_omega(phid, psi_s, qd[0] + self.slice_shape @ qd[1:])
        R = _rotation(phi, psi_s)
        w0 = angular_velocity_W(phi, q[0], phid, qd[0])
        h = jnp.einsum("kab,kbc,kc->a", R, self.slice_inertia_W, w)
        return h + stroke_rotation(phi, q[0]) @ (self.root_inertia_W @ w0)

    def linear_momentum(self, q, qd, phi, phid):
        """Linear momentum in stroke axes [kg m/s], (3,)."""

        def first_moment(qq, ph):
            psi_s = qq[0] + self.slice_shape @ qq[1:]
            c = jnp.einsum("kab,kb,k->a", _rotation(ph, psi_s), self.slice_center_W,
                           self.slice_mass)  # fmt: skip
            return c + self.root_mass * stroke_rotation(ph, qq[0]) @ self.root_center_W

        return jax.jvp(first_moment, (q, phi), (qd, phid))[1]


class TwistingStrokeSystem(PrescribedStrokeSystem):
    """:class:`PrescribedStrokeSystem` whose wings twist along the span (module docstring).

    Parameters
    ----------
    stroke, wings, pitch, sides : as :class:`PrescribedStrokeSystem`; each wing's ``aero``
        needs ``strip_loads(omega_S, z)`` (and, with states, ``state_rate_from_omega``).
    twists : tuple of WingTwist, one per wing.
    """

    twists: tuple = ()

    # -- sizes, names, layout -------------------------------------------------------------
    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Root pitches, servo angles, then each wing's twist nodes ``twist_<side>_<j>``."""
        base = super().coordinate_names
        sides = ("L", "R") if self.n_wings == 2 else tuple(str(i) for i in range(self.n_wings))
        return base + tuple(f"twist_{s}_{j + 1}" for s, t in zip(sides, self.twists, strict=True)
                            for j in range(t.n_nodes))  # fmt: skip

    @property
    def _n_q(self) -> int:
        return 2 * self.n_wings + sum(t.n_nodes for t in self.twists)

    def initial_state(self):
        """At rest, untwisted, each servo at its command and each root at its pitch [SI]."""
        y0 = super().initial_state()
        n, nq = self.n_wings, self._n_q
        extra = jnp.zeros(nq - 2 * n)
        return jnp.concatenate([y0[: 2 * n], extra, y0[2 * n : 4 * n], extra, y0[4 * n :]])

    def _split(self, y):
        n, nq = self.n_wings, self._n_q
        return y[:n], y[n : 2 * n], y[nq : nq + n], y[nq + n : nq + 2 * n]

    def _twist_split(self, y):
        """Each wing's (φ, φ̇) twist nodes [rad], [rad/s]."""
        n, nq = self.n_wings, self._n_q
        out, start = [], 2 * n
        for t in self.twists:
            m = t.n_nodes
            out.append((y[start : start + m], y[nq + start : nq + start + m]))
            start += m
        return out

    @property
    def _aero_start(self) -> int:
        return 2 * self._n_q

    def _wing_coordinates(self, y):
        """Each wing's ``(q, q̇)`` = ((ψ, φ_1…φ_m), rates)."""
        psi, _, psid, _ = self._split(y)
        return [(xp.concatenate([psi[i : i + 1], p]), xp.concatenate([psid[i : i + 1], pd]))
                for i, (p, pd) in enumerate(self._twist_split(y))]  # fmt: skip

    # -- loads ------------------------------------------------------------------------------
    def strip_loads(self, t, y):
        """Per wing: the strips' pitch ψ_k (n,), angular velocity ω_k (n, 3) and their
        ``(force, moment)`` [N], [N m] (n, 3) in their own wing axes."""
        phi, phid, _ = self.stroke.angle(t)
        out = []
        for wing, tw, (q, qd), z in zip(self.wings, self.twists, self._wing_coordinates(y),
                                        self._aero_split(y), strict=True):  # fmt: skip
            psi_k, w_k = tw.strip_motion(q, qd, phi, phid)
            f, m = wing.aero.strip_loads(w_k, z)
            out.append((psi_k, w_k, f, m))
        return out

    def aero_loads_S(self, t, y):
        """Per-wing aerodynamic force and moment about the shoulder summed over the strips,
        each (n_wings, 3), in stroke axes [N], [N m]."""
        phi, _, _ = self.stroke.angle(t)
        fs, ms = [], []
        for psi_k, _, f, m in self.strip_loads(t, y):
            R = _rotation(phi, psi_k)
            fs.append(jnp.einsum("kab,kb->a", R, f))
            ms.append(jnp.einsum("kab,kb->a", R, m))
        return jnp.stack(fs), jnp.stack(ms)

    def aero_loads(self, t, y):
        """Per-wing aerodynamic ``(force_W, moment_W)`` [N], [N m], each (n_wings, 3), in
        the root's wing axes (as :meth:`PrescribedStrokeSystem.aero_loads`; each strip's
        load turned from its own axes)."""
        phi, _, _ = self.stroke.angle(t)
        psi = self._split(y)[0]
        f_S, m_S = self.aero_loads_S(t, y)
        R = _rotation(phi, psi)  # (n_wings, 3, 3), root W -> S
        return jnp.einsum("iba,ib->ia", R, f_S), jnp.einsum("iba,ib->ia", R, m_S)

    def _generalized_aero(self, t, y):
        """Per wing: the air's generalized force on q (m + 1,) and on the stroke [N m]."""
        out = []
        for tw, (psi_k, _, _, m) in zip(self.twists, self.strip_loads(t, y), strict=True):
            # ∂ω_k/∂ψ̇_k = x_W and ∂ω_k/∂φ̇ = (0, −cos ψ_k, sin ψ_k)
            m_psi = m[:, 0]
            m_phi = -m[:, 1] * xp.cos(psi_k) + m[:, 2] * xp.sin(psi_k)
            out.append((xp.concatenate([xp.atleast_1d(xp.sum(m_psi)), tw.aero_shape.T @ m_psi]),
                        xp.sum(m_phi)))  # fmt: skip
        return out

    # -- equations of motion ------------------------------------------------------------------
    def wing_equations(self, t, y):
        """Each wing's ``(M, F)``: its mass matrix (m + 1, m + 1) [kg m²] and the forces
        on its coordinates (m + 1,) [N m] (air, twist stiffness, root moment and the
        stroke's inertial load), so that ``M q̈ = F``."""
        _, phid, phidd = self.stroke.angle(t)
        m_root, _, _ = self.root_moments(y)
        out = []
        for i, (tw, (q, _), (q_air, _)) in enumerate(
            zip(self.twists, self._wing_coordinates(y), self._generalized_aero(t, y), strict=True)
        ):
            elastic = xp.concatenate([xp.zeros(1, like=q), -tw.stiffness() @ q[1:]])
            root = xp.concatenate([xp.atleast_1d(m_root[i]), xp.zeros(tw.n_nodes, like=q)])
            out.append(
                (tw.mass_matrix(), q_air + elastic + root + tw.inertial_force(q, phid, phidd))
            )
        return out

    def _wing_accelerations(self, t, y):
        """Each wing's q̈ (m + 1,) [rad/s²]."""
        return [jnp.linalg.solve(M, F) for M, F in self.wing_equations(t, y)]

    def accelerations(self, t, y):
        """``(ψ̈, θ̈)`` [rad/s²], each (n_wings,) (the twists' in :meth:`vector_field`)."""
        qdd = self._wing_accelerations(t, y)
        return jnp.stack([a[0] for a in qdd]), self.servo_accelerations(y)

    def vector_field(self, t, y, args=None):
        """``ẏ`` for state ``y``; diffrax signature."""
        nq = self._n_q
        qdd = self._wing_accelerations(t, y)
        rates = y[nq : 2 * nq]
        acc = [jnp.stack([a[0] for a in qdd]), self.servo_accelerations(y)]
        acc += [a[1:] for a in qdd]
        zd = []
        if self.n_aero_states:
            for (_, w_k, _, _), wing, z in zip(self.strip_loads(t, y), self.wings,
                                               self._aero_split(y), strict=True):  # fmt: skip
                if z is not None:
                    zd.append(wing.aero.state_rate_from_omega(w_k, z))
        return jnp.concatenate([rates, *acc, *zd])

    # -- study outputs --------------------------------------------------------------------------
    def stroke_torques(self, t, y):
        """Torque the flapping mechanism applies to each wing about its stroke axis [N m]."""
        phi, phid, phidd = self.stroke.angle(t)
        out = []
        for tw, (q, qd), qdd, (_, m_phi) in zip(self.twists, self._wing_coordinates(y),
                                                self._wing_accelerations(t, y),
                                                self._generalized_aero(t, y), strict=True):  # fmt: skip
            p_phi = jax.grad(tw.kinetic, argnums=3)
            dp = jax.jvp(p_phi, (q, qd, phi, phid), (qd, qdd, phid, phidd))[1]
            dT = jax.grad(tw.kinetic, argnums=2)(q, qd, phi, phid)
            out.append(dp - dT - m_phi)
        return jnp.stack(out)

    def outputs(self, t, y):
        """As :meth:`PrescribedStrokeSystem.outputs` (``psi`` the root's pitch) plus
        ``tip_twist``, the outermost node's twist relative to the root [rad]."""
        out = super().outputs(t, y)
        out["tip_twist"] = jnp.stack([p[-1] for p, _ in self._twist_split(y)])
        return out

    def power_balance(self, t, y):
        """Instantaneous powers [W]: ``stroke``, ``servo`` and ``aero`` (Σ_k M_k·ω_k)."""
        _, ad = self.wing_angles(t, y)
        thetad = self._split(y)[3]
        aero = sum(jnp.sum(m * w) for _, w, _, m in self.strip_loads(t, y))
        return {"stroke": jnp.sum(self.stroke_torques(t, y) * ad[:, 0]),
                "servo": jnp.sum(self.servo_torques(y) * thetad), "aero": aero}  # fmt: skip

    def energy(self, t, y):
        """Kinetic energy of the wings plus the twists' strain energy [J] (the root spring
        and the servo not included)."""
        phi, phid, _ = self.stroke.angle(t)
        e = 0.0
        for tw, (q, qd) in zip(self.twists, self._wing_coordinates(y), strict=True):
            e = e + tw.kinetic(q, qd, phi, phid) + 0.5 * q[1:] @ tw.stiffness() @ q[1:]
        return e

    def body_loads(self, t, y):
        """Loads of the wings on the airframe in body axes, as
        :meth:`PrescribedStrokeSystem.body_loads`: ``force_B``, ``torque_B`` (about each
        shoulder) and their aerodynamic parts, (n_wings, 3) each [N], [N m]."""
        phi, phid, phidd = self.stroke.angle(t)
        f_S, m_S = self.aero_loads_S(t, y)
        out = {k: [] for k in ("force_B", "torque_B", "aero_force_B", "aero_torque_B")}
        for i, (tw, (q, qd), qdd) in enumerate(zip(self.twists, self._wing_coordinates(y),
                                                   self._wing_accelerations(t, y), strict=True)):  # fmt: skip
            tang = (qd, qdd, phid, phidd)
            h_dot = jax.jvp(tw.angular_momentum, (q, qd, phi, phid), tang)[1]
            p_dot = jax.jvp(tw.linear_momentum, (q, qd, phi, phid), tang)[1]
            mirror = self.sides[i] < 0
            for key, v, pseudo in (("force_B", f_S[i] - p_dot, False),
                                   ("torque_B", m_S[i] - h_dot, True),
                                   ("aero_force_B", f_S[i], False),
                                   ("aero_torque_B", m_S[i], True)):  # fmt: skip
                vb = jnp.asarray(R_BS_RIGHT) @ v
                if mirror:
                    vb = jnp.asarray(MIRROR_Y) @ vb * (-1.0 if pseudo else 1.0)
                out[key].append(vb)
        return {k: jnp.stack(v) for k, v in out.items()}
