"""Wings with a prescribed stroke whose pitch is held by servos through a linkage with free play.

The system of Choi's tailless vehicle (``docs/cases/tec-free-play.md``): a string-based
flapping mechanism imposes the stroke ``φ(t)`` on both wings (a kinematic drive, not a
force), and each wing pitches about its leading edge (ψ, the hinge ``x_W``) under its
inertial and aerodynamic loads and the moment of its **pitch control**: a servo whose arm
turns the main shaft through the trailing-edge-control (TEC) linkage, with the servo
gearbox's free play between them.

State ``y = (ψ_1 … ψ_n, θ_1 … θ_n, ψ̇_1 … ψ̇_n, θ̇_1 … θ̇_n, z)``: wing pitch angles [rad],
servo output angles [rad], their rates, and the internal states ``z`` of aerodynamic
models that have them (Peters' inflow, :mod:`wingbeat.aero.unsteady`; wing by wing,
empty for quasi-steady models). Wing order is (left, right), each in its own
right-handed S and W frames (``docs/conventions.md``).

Per wing, with ``χ(θ)`` the main-shaft twist the linkage gives for servo angle θ
(:meth:`~wingbeat.mechanisms.tec_linkage.TECLinkage.twist`) and ``g = dχ/dθ``:

- **root moment** on the wing about ``x_W``: ``M = B(χ + ψ_0 − ψ, χ̇ − ψ̇)``, the
  backlash law of :func:`~wingbeat.actuators.servo.backlash_torque` with half-width
  ``δ_χ = |g_0|·δ`` (the servo's backlash δ carried to the shaft with the gain ``g_0``
  at the commanded servo angle, where the servo stays), stiffness
  ``k = (1/k_root + g_0²/k_c)⁻¹`` (the wing's ``hinge_stiffness`` k_root — the root's
  torsional stiffness — in series with the servo's gear contact k_c carried to the
  shaft; the linkage itself is rigid) and the servo's contact damping carried the same
  way (``c/g_0²``). With no backlash it is the linear
  spring ``k (χ + ψ_0 − ψ)``: a passive hinge whose rest angle the servo sets.
- **wing pitch**: ``d/dt ∂T/∂ψ̇ − ∂T/∂ψ = M_aero·∂ω_W/∂ψ̇ + M`` with
  ``T = ½ ω_Wᵀ I_W ω_W`` and ``φ, φ̇, φ̈`` prescribed (autodiff second derivatives, as in
  :class:`~wingbeat.dynamics.flapping.FlappingSystem`).
- **servo**: ``J θ̈ = τ_motor(θ_cmd, θ, θ̇) − g M`` (the position loop of
  :class:`~wingbeat.actuators.servo.BacklashServo` against the wing's reaction).

Loads on the airframe are those of :meth:`FlappingSystem.body_loads` (aerodynamic load
plus the inertial reaction of each wing, torque about its shoulder); the servo's own
angular momentum is neglected there (its rotor is geared down and nearly still).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from wingbeat import xp
from wingbeat.actuators.servo import BacklashServo, backlash_torque
from wingbeat.aero.motion import WingMotion
from wingbeat.aero.motion import n_states as aero_states
from wingbeat.dynamics.wing_kinematics import (
    MIRROR_Y,
    R_BS_RIGHT,
    angular_velocity_jacobian,
    angular_velocity_W,
    stroke_rotation,
)
from wingbeat.errors import ParameterError
from wingbeat.mechanisms.tec_linkage import TECLinkage

__all__ = ["PitchServos", "PrescribedStrokeSystem", "SinusoidalStroke"]


class SinusoidalStroke(eqx.Module):
    """Prescribed stroke ``φ(t) = offset + amplitude · sin(2π f t + phase)`` [rad] (a
    kinematic drive: the mechanism imposes the motion whatever the load).

    Parameters
    ----------
    amplitude : [rad], half of peak to peak; frequency : [Hz], > 0; offset, phase : [rad].
    """

    amplitude: float
    frequency: float
    offset: float = 0.0
    phase: float = 0.0

    def __check_init__(self):
        for name in ("amplitude", "frequency"):
            v = getattr(self, name)
            if isinstance(v, float | int) and not (v > 0 and v < float("inf")):
                raise ParameterError(name, v, "must be a finite number > 0")

    def angle(self, t):
        """``(φ, φ̇, φ̈)`` at time ``t`` [rad, rad/s, rad/s²]."""
        w = 2 * xp.pi * self.frequency
        s, c = xp.sin(w * t + self.phase), xp.cos(w * t + self.phase)
        return self.offset + self.amplitude * s, self.amplitude * w * c, -self.amplitude * w**2 * s

    @property
    def period(self):
        """Stroke period [s]."""
        return 1.0 / self.frequency


class PitchServos(eqx.Module):
    """One servo per wing turning its main shaft through a TEC linkage arm.

    Parameters
    ----------
    servo : BacklashServo
        The servo (same model on every wing), its backlash δ at the arm.
    linkage : TECLinkage
    arm : ``"pitch_yaw"`` or ``"roll"``
        Which arm of the linkage the servo turns (its length r2 or r1).
    command : array (n_wings,)
        Commanded servo angles [rad] (constant).
    direct : float
        0: the servo turns the shaft through the linkage; 1: the servo sits on the main
        shaft itself (χ = θ, the thesis's initial design, whose free play reaches the
        wing root unreduced). A number, not a flag, so both share one compilation.
    """

    servo: BacklashServo
    linkage: TECLinkage
    command: jax.Array
    arm: str = eqx.field(static=True, default="pitch_yaw")
    direct: float = 0.0

    def twist(self, theta):
        """Main-shaft twist χ [rad] and ``g = dχ/dθ`` [-] at servo angle θ [rad].

        ``g`` by forward-mode autodiff for numbers and JAX arrays; for :mod:`wingbeat.xp`
        symbols (the CasADi engine) by the closed form
        :meth:`~wingbeat.mechanisms.tec_linkage.TECLinkage.twist_derivative` (the same
        function: tests/unit/test_engine_tec.py compares the two)."""
        if xp.is_symbolic(theta) or xp.is_symbolic(self.direct):
            d = self.direct
            chi = (1.0 - d) * self.linkage.twist(theta, self.arm) + d * theta
            return chi, (1.0 - d) * self.linkage.twist_derivative(theta, self.arm) + d

        def chi(a):
            return (1.0 - self.direct) * self.linkage.twist(a, self.arm) + self.direct * a

        return jax.jvp(chi, (theta,), (jnp.ones_like(theta),))

    def command_for(self, twist):
        """The servo angle [rad] that holds main-shaft twist ``twist`` [rad] (NaN past the
        arm's reach)."""
        through = self.linkage.arm_angle(twist, self.arm)
        return jnp.where(self.direct > 0.5, twist, through)


class PrescribedStrokeSystem(eqx.Module):
    """Wings on a prescribed stroke with servo-held pitch; see the module docstring.

    Implements the system protocol of the solvers (:meth:`vector_field`, :attr:`period`,
    :attr:`autonomous`, :attr:`state_names`, :meth:`initial_state`) and the study
    interface (:meth:`wing_angles`, :meth:`outputs`, :meth:`body_loads`,
    :meth:`power_balance`).

    Parameters
    ----------
    stroke : SinusoidalStroke
    wings : tuple of Wing
        ``hinge_stiffness`` is the root's torsional stiffness [N m/rad] and
        ``hinge_rest_angle`` the pitch at which the root is unloaded for zero twist [rad].
    pitch : PitchServos
    sides : tuple of int
        −1 (left) or +1 (right) per wing.
    """

    stroke: SinusoidalStroke
    wings: tuple
    pitch: PitchServos
    sides: tuple = eqx.field(static=True, default=(-1, 1))

    # -- sizes and names ----------------------------------------------------------------
    @property
    def n_wings(self) -> int:
        """Number of wings."""
        return len(self.wings)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Names of the coordinates: wing pitch angles, then servo angles."""
        sides = ("L", "R") if self.n_wings == 2 else tuple(str(i) for i in range(self.n_wings))
        return tuple(f"psi_{s}" for s in sides) + tuple(f"servo_{s}" for s in sides)

    @property
    def n_aero_states(self) -> int:
        """Number of internal aerodynamic states, all wings."""
        return sum(aero_states(w.aero) for w in self.wings)

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components (coordinates, their rates, aerodynamic states)."""
        q = self.coordinate_names
        z = tuple(f"aero_{i}_{k}" for i, w in enumerate(self.wings)
                  for k in range(aero_states(w.aero)))  # fmt: skip
        return q + tuple(f"{n}_dot" for n in q) + z

    @property
    def autonomous(self) -> bool:
        """False: the stroke is a periodic forcing."""
        return False

    @property
    def period(self):
        """Forcing period [s]."""
        return self.stroke.period

    def initial_state(self):
        """At rest, each servo at its command and each wing at the pitch it sets [SI]."""
        cmd = jnp.asarray(self.pitch.command, dtype=float)
        chi, _ = self.pitch.twist(cmd)
        rest = jnp.stack([w.hinge_rest_angle for w in self.wings])
        n = self.n_wings
        return jnp.concatenate([chi + rest, cmd, jnp.zeros(2 * n + self.n_aero_states)])

    def _split(self, y):
        n = self.n_wings
        return y[:n], y[n : 2 * n], y[2 * n : 3 * n], y[3 * n : 4 * n]

    @property
    def _aero_start(self) -> int:
        """Index of the first aerodynamic state (after the coordinates and their rates)."""
        return 4 * self.n_wings

    def _aero_split(self, y):
        """Each wing's internal aerodynamic states (None for a model without)."""
        out, start = [], self._aero_start
        for w in self.wings:
            k = aero_states(w.aero)
            out.append(y[start : start + k] if k else None)
            start += k
        return out

    # -- wing motion ------------------------------------------------------------------------
    def wing_angles(self, t, y):
        """``(n_wings, 2)`` angles ``(φ_i, ψ_i)`` and their rates [rad], [rad/s]."""
        psi, _, psid, _ = self._split(y)
        phi, phid, _ = self.stroke.angle(t)
        ones = jnp.ones_like(psi)
        return jnp.stack([phi * ones, psi], -1), jnp.stack([phid * ones, psid], -1)

    def wing_motions(self, t, y) -> list[WingMotion]:
        """Each wing's :class:`~wingbeat.aero.motion.WingMotion`."""
        a, ad = self.wing_angles(t, y)
        out = []
        for i in range(self.n_wings):
            w = angular_velocity_W(a[i, 0], a[i, 1], ad[i, 0], ad[i, 1])
            out.append(WingMotion(a[i, 0], a[i, 1], ad[i, 0], ad[i, 1], w,
                                  stroke_rotation(a[i, 0], a[i, 1])))  # fmt: skip
        return out

    def aero_loads(self, t, y):
        """Per-wing aerodynamic ``(force_W, moment_W)`` [N], [N m], each (n_wings, 3)."""
        fs, ms = [], []
        for wing, m, z in zip(self.wings, self.wing_motions(t, y), self._aero_split(y),
                              strict=True):  # fmt: skip
            if wing.aero is None:
                f, mo = jnp.zeros(3), jnp.zeros(3)
            else:
                f, mo = wing.aero.loads(m) if z is None else wing.aero.loads(m, z)
            fs.append(f)
            ms.append(mo)
        return jnp.stack(fs), jnp.stack(ms)

    # -- the pitch control ----------------------------------------------------------------
    def root_moments(self, y):
        """Moment of each root on its wing about ``x_W`` [N m] (positive raises ψ), the
        shaft twist χ [rad] and the linkage gain ``g = dχ/dθ`` [-] at the servo's angle,
        each (n_wings,)."""
        psi, theta, psid, thetad = self._split(y)
        chi, g = self.pitch.twist(theta)
        s = self.pitch.servo
        rest = xp.stack([w.hinge_rest_angle for w in self.wings])
        k_root = xp.stack([w.hinge_stiffness for w in self.wings])
        # band, smoothing and gear contact are carried to the shaft with the linkage gain
        # at the commanded angle (the servo stays near it): constant parameters, so the
        # law is the gradient of k E_dz(χ(θ) + ψ0 − ψ) and does no work over a cycle
        _, g0 = self.pitch.twist(self.pitch.command)
        k = 1.0 / (1.0 / k_root + g0**2 / s.contact_stiffness)
        c = s.contact_damping / g0**2  # a damper at the arm, seen from the shaft
        half = xp.abs(g0) * s.backlash
        eps = xp.abs(g0) * s.smoothing
        m = backlash_torque(chi + rest - psi, g * thetad - psid, half, k, c, eps)
        return m, chi, g

    # -- equations of motion -----------------------------------------------------------------
    def _pitch_acceleration(self, wing, a, ad, phidd, q_psi):
        """ψ̈ of one wing from its pitch equation with the stroke prescribed."""

        def kinetic(ang, rates):
            w = angular_velocity_W(ang[0], ang[1], rates[0], rates[1])
            return 0.5 * w @ wing.inertia_W @ w

        dT_drate = jax.grad(kinetic, argnums=1)
        p_psi = lambda ang, rates: dT_drate(ang, rates)[1]  # noqa: E731
        dT_dpsi = jax.grad(kinetic, argnums=0)(a, ad)[1]
        # d/dt p_ψ = ∂p/∂a·ȧ + ∂p/∂φ̇·φ̈ + ∂p/∂ψ̇·ψ̈
        dp_da = jax.grad(p_psi, argnums=0)(a, ad)
        dp_drate = jax.grad(p_psi, argnums=1)(a, ad)
        return (q_psi + dT_dpsi - dp_da @ ad - dp_drate[0] * phidd) / dp_drate[1]

    def accelerations(self, t, y):
        """``(ψ̈, θ̈)`` [rad/s²], each (n_wings,)."""
        a, ad = self.wing_angles(t, y)
        _, _, phidd = self.stroke.angle(t)
        _, m_W = self.aero_loads(t, y)
        m_root, _, _ = self.root_moments(y)
        psidd = []
        for i, wing in enumerate(self.wings):
            J = angular_velocity_jacobian(a[i, 0], a[i, 1])
            q_psi = m_W[i] @ J[:, 1] + m_root[i]
            psidd.append(self._pitch_acceleration(wing, a[i], ad[i], phidd, q_psi))
        return jnp.stack(psidd), self.servo_accelerations(y)

    def servo_accelerations(self, y):
        """``θ̈`` [rad/s²], (n_wings,): each servo's motor torque less the wing's reaction
        through the linkage, over the servo's output inertia."""
        m_root, _, g = self.root_moments(y)
        return (self.servo_torques(y) - g * m_root) / self.pitch.servo.output_inertia

    def vector_field(self, t, y, args=None):
        """``ẏ`` for state ``y``; diffrax signature."""
        _, _, psid, thetad = self._split(y)
        psidd, thetadd = self.accelerations(t, y)
        if self.n_aero_states == 0:
            return jnp.concatenate([psid, thetad, psidd, thetadd])
        motions = self.wing_motions(t, y)
        zd = [w.aero.state_rate(m, z)
              for w, m, z in zip(self.wings, motions, self._aero_split(y), strict=True)
              if z is not None]  # fmt: skip
        return jnp.concatenate([psid, thetad, psidd, thetadd, *zd])

    # -- study outputs -------------------------------------------------------------------------
    def stroke_torques(self, t, y):
        """Torque the flapping mechanism applies to each wing about its stroke axis [N m],
        (n_wings,): what keeps φ on its prescribed path (inertial + aerodynamic)."""
        a, ad = self.wing_angles(t, y)
        _, _, phidd = self.stroke.angle(t)
        psidd, _ = self.accelerations(t, y)
        _, m_W = self.aero_loads(t, y)
        out = []
        for i, wing in enumerate(self.wings):

            def kinetic(ang, rates, wing=wing):
                w = angular_velocity_W(ang[0], ang[1], rates[0], rates[1])
                return 0.5 * w @ wing.inertia_W @ w

            p_phi = lambda ang, rates, kinetic=kinetic: jax.grad(kinetic, argnums=1)(ang, rates)[0]  # noqa: E731
            acc = jnp.stack([phidd, psidd[i]])
            dp = jax.jvp(p_phi, (a[i], ad[i]), (ad[i], acc))[1]
            dT_dphi = jax.grad(kinetic, argnums=0)(a[i], ad[i])[0]
            J = angular_velocity_jacobian(a[i, 0], a[i, 1])
            out.append(dp - dT_dphi - m_W[i] @ J[:, 0])
        return jnp.stack(out)

    def outputs(self, t, y):
        """Named quantities at ``(t, y)`` (SI), each (n_wings,): ``phi``, ``psi``,
        ``phi_dot``, ``psi_dot``, ``shaft_twist`` χ, ``servo_angle`` θ, ``root_moment``
        (on the wing), ``root_band`` (half-width of the free play at the root, ``|g|·δ``),
        ``servo_torque`` (the motor's), ``stroke_torque`` (the mechanism's),
        ``angle_of_attack`` (``π/2 − |ψ|``)."""
        a, ad = self.wing_angles(t, y)
        m_root, chi, _ = self.root_moments(y)
        theta = self._split(y)[1]
        s = self.pitch.servo
        tau = self.servo_torques(y)
        return {"phi": a[:, 0], "psi": a[:, 1], "phi_dot": ad[:, 0], "psi_dot": ad[:, 1],
                "shaft_twist": chi, "servo_angle": theta, "root_moment": m_root,
                "root_band": jnp.abs(self.pitch.twist(self.pitch.command)[1]) * s.backlash,
                "servo_torque": tau, "stroke_torque": self.stroke_torques(t, y),
                "angle_of_attack": jnp.pi / 2 - jnp.abs(a[:, 1])}  # fmt: skip

    def servo_torques(self, y):
        """Each servo motor's torque on its output shaft [N m], (n_wings,)."""
        _, theta, _, thetad = self._split(y)
        return self.pitch.servo.motor_torque(self.pitch.command, theta, thetad)  # elementwise

    def power_balance(self, t, y):
        """Instantaneous powers [W]: ``stroke`` (work of the flapping mechanism), ``servo``
        (of the servo motors), ``aero`` (of the air, ≤ 0 when it dissipates)."""
        _, ad = self.wing_angles(t, y)
        thetad = self._split(y)[3]
        tau = self.servo_torques(y)
        _, m_W = self.aero_loads(t, y)
        omega = jnp.stack([m.omega_W for m in self.wing_motions(t, y)])
        return {"stroke": jnp.sum(self.stroke_torques(t, y) * ad[:, 0]),
                "servo": jnp.sum(tau * thetad), "aero": jnp.sum(m_W * omega)}  # fmt: skip

    def body_loads(self, t, y):
        """Loads of the wings on the airframe in body axes: ``force_B``, ``torque_B``
        (n_wings, 3) — aerodynamic + inertial reaction, torque about each shoulder [N],
        [N m] — and their aerodynamic parts ``aero_force_B``, ``aero_torque_B`` (same
        conventions as :meth:`FlappingSystem.body_loads`)."""
        a, ad = self.wing_angles(t, y)
        _, _, phidd = self.stroke.angle(t)
        psidd, _ = self.accelerations(t, y)
        f_W, m_W = self.aero_loads(t, y)
        out = {k: [] for k in ("force_B", "torque_B", "aero_force_B", "aero_torque_B")}
        for i, wing in enumerate(self.wings):
            acc = jnp.stack([phidd, psidd[i]])

            def momentum(ang, rates, wing=wing):
                w = angular_velocity_W(ang[0], ang[1], rates[0], rates[1])
                return stroke_rotation(ang[0], ang[1]) @ (wing.inertia_W @ w)

            def com_velocity(ang, rates, wing=wing):
                rot = lambda u: stroke_rotation(u[0], u[1]) @ wing.center_W  # noqa: E731
                return jax.jvp(rot, (ang,), (rates,))[1]

            R = stroke_rotation(a[i, 0], a[i, 1])
            h_dot = jax.jvp(momentum, (a[i], ad[i]), (ad[i], acc))[1]
            a_cm = jax.jvp(com_velocity, (a[i], ad[i]), (ad[i], acc))[1]
            aero_f, aero_m = R @ f_W[i], R @ m_W[i]
            mirror = self.sides[i] < 0
            for key, v, pseudo in (("force_B", aero_f - wing.mass * a_cm, False),
                                   ("torque_B", aero_m - h_dot, True),
                                   ("aero_force_B", aero_f, False),
                                   ("aero_torque_B", aero_m, True)):  # fmt: skip
                vb = jnp.asarray(R_BS_RIGHT) @ v
                if mirror:
                    vb = jnp.asarray(MIRROR_Y) @ vb * (-1.0 if pseudo else 1.0)
                out[key].append(vb)
        return {k: jnp.stack(v) for k, v in out.items()}
