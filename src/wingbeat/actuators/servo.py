"""Position-controlled servo with gearbox backlash (free play).

Choi's tailless FWMAV thesis (docs/references.md; thesis section 3.2, Fig. 3.2;
docs/models.md §19) drives the trailing-edge control linkage with a digital micro servo (±60° turning
range) whose gearbox has about ±3° of free play. The thesis models the free play
as a torsional spring with zero moment inside the free-play band and a steep
rise outside. This module gives that spring in a smooth (C∞, jittable,
differentiable) form, a contact damper that never pulls, and a PD position servo
with a smooth torque limit that drives a load through the free play.

Free-play spring
    The exact dead-zone spring is ``M = k (Δ − δ sgn Δ)`` for ``|Δ| > δ``, else 0,
    with ``Δ = θ_in − θ_out`` [rad] and ``δ`` the half-width of the band.
    :func:`dead_zone` regularises the two corners with the hyperbolic ramp
    ``ramp(u) = ½ (u + √(u² + ε²))``:
    ``dz(x) = ramp(x − δ) − ramp(−x − δ)``; ``k dz`` has the potential
    ``k`` × :func:`dead_zone_energy`.

Contact damper without pulling
    A damper ``c Δ̇`` added to the spring pulls the two sides together when the
    contact opens fast, and makes the torque jump to ``c Δ̇`` at first touch.
    Modelica's ``ElastoBacklash`` fixes both by limiting the damper torque by the
    spring torque, ``τ = τ_s + clip(τ_d, −|τ_s|, |τ_s|)``; :func:`backlash_torque`
    is a smooth form of that rule (see there).

Servo
    :class:`BacklashServo`: output-shaft inertia ``J``, PD position loop tuned to a
    closed-loop natural frequency ``f_b`` and damping ratio ``ζ`` on ``J``
    (``K_p = J (2π f_b)²``, ``K_d = 2 ζ J (2π f_b)``), smooth torque limit
    ``τ = τ_max tanh(u / τ_max)`` on the PD command ``u``. The backlash sits
    between the servo's output shaft and the load.
    :class:`ServoInertia` is the servo driving a rigid load inertia ``J_L`` (a
    diffrax vector field and the total energy, for tests and studies).

Not modelled: the servo's end stops at ±``angle_range`` (commands beyond it are
rejected by :meth:`BacklashServo.check_command`), its speed limit, sampling and
deadband of the digital controller, and friction in the gearbox.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp

from wingbeat import (
    _jaxconfig,  # noqa: F401  (64-bit JAX before any array is made)
    xp,
)
from wingbeat.errors import ParameterError

__all__ = [
    "DEFAULT_SMOOTHING_FRACTION",
    "BacklashServo",
    "ServoInertia",
    "backlash_torque",
    "dead_zone",
    "dead_zone_energy",
]

#: default regularisation width ε as a fraction of the free-play half-width δ
DEFAULT_SMOOTHING_FRACTION = 0.02
_SIXTY_DEG = math.radians(60.0)  # the thesis's ±60° turning range
_THREE_DEG = math.radians(3.0)  # the thesis's ±3° free play


def _smoothing(half_width, smoothing):
    return DEFAULT_SMOOTHING_FRACTION * half_width if smoothing is None else smoothing


def _ramp(u, eps):
    """``½ (u + √(u² + ε²))`` without cancellation for ``u ≪ −ε``.

    For ``u < 0`` the same value is ``ε² / (2 (√(u² + ε²) − u))``, evaluated at
    ``min(u, 0)`` so that it stays finite where it is not selected; values and
    derivatives of every order are those of the analytic function (the ``u ≥ 0``
    branch needs no guard: it divides by nothing)."""
    un = xp.minimum(u, 0.0)
    pos = 0.5 * (u + xp.hypot(u, eps))
    neg = 0.5 * eps**2 / (xp.hypot(un, eps) - un)
    return xp.where(xp.greater_equal(u, 0.0), pos, neg)


def _ramp_integral(u, eps):
    """Antiderivative of :func:`_ramp`, ``¼ [u (u + √(u² + ε²)) + ε² asinh(u/ε)]``.

    For ``u < 0``, ``u (u + r) = u ε² / (r − u)`` (no cancellation)."""
    un = jnp.minimum(u, 0.0)
    pos = u * (u + jnp.hypot(u, eps))
    neg = un * eps**2 / (jnp.hypot(un, eps) - un)
    return 0.25 * (jnp.where(u >= 0.0, pos, neg) + eps**2 * jnp.arcsinh(u / eps))


def _one_plus_saturate(s):
    """``1 + sat(s)`` with the smooth odd saturation ``sat(s) = s / (1 + s⁴)^¼``.

    ``sat`` has slope 1 at 0, is monotone (derivative ``(1 + s⁴)^(−5/4)``), within 1 %
    of ``s`` for ``|s| < 0.45`` and strictly inside (−1, 1). For ``s < 0`` the sum is
    evaluated as ``1 / (q (q + |s|) (q² + s²))``, ``q = (1 + s⁴)^¼`` (the same value:
    ``q⁴ − s⁴ = 1``), so it is positive in floating point too: the torque never pulls,
    not even by a rounding error. ``q`` is formed without overflow for huge ``|s|``."""

    def q_of(x):
        m = xp.maximum(1.0, xp.abs(x))  # q = m ((1/m)⁴ + (x/m)⁴)^¼, independent of m
        return m * xp.sqrt(xp.sqrt((1.0 / m) ** 4 + (x / m) ** 4))

    sn = xp.minimum(s, 0.0)
    qn = q_of(sn)
    neg = 1.0 / (qn * (qn - sn) * (qn**2 + sn**2))
    return xp.where(xp.greater_equal(s, 0.0), 1.0 + s / q_of(s), neg)


def dead_zone(x, half_width, smoothing=None):
    """Smooth dead zone ``dz(x) = ramp(x − δ) − ramp(−x − δ)`` [rad].

    ``ramp(u) = ½ (u + √(u² + ε²))`` is the hyperbolic (smooth) ramp. ``dz`` is C∞,
    odd, strictly increasing, exactly 0 at ``x = 0``, and tends to the exact dead
    zone ``x − δ sgn x`` outside the band:

    * inside, ``dz(x) ≈ ε² x / (2 (δ² − x²))`` (the leak): ``≤ ε²/(3δ)`` for
      ``|x| ≤ δ/2``, i.e. a relative leak ``ε²/(3δ²)`` of the moment ``k δ``, and a
      residual stiffness ``ε²/(2δ²) k`` at the centre;
    * at the band edge, ``dz(±δ) = ±(ε/2 − O(ε²/δ))``;
    * outside, ``dz(x) − (x − δ sgn x) ≈ ε² δ / (2 (x² − δ²)) sgn x`` (e.g. ``ε²/(6δ)``
      at ``x = 2δ``), so the error of the exact law falls like ``ε²``.

    ``ε → 0`` gives the exact dead zone (values only: at ``ε = 0`` the derivative
    is undefined at ``|x| = δ``).

    Parameters
    ----------
    x : float or array
        Relative angle [rad].
    half_width : float or array
        Half-width δ of the free-play band [rad], ≥ 0 (±3° in Choi's thesis).
    smoothing : float or array, optional
        Regularisation width ε [rad], > 0. Default ``0.02 δ``
        (:data:`DEFAULT_SMOOTHING_FRACTION`): the leak inside the band is then
        ``ε²/(3δ²) ≈ 1.3e-4`` of ``k δ`` at ``|x| ≤ δ/2``, the corner is rounded
        over ±0.02 δ (0.06° for the thesis's ±3°, far below what a servo
        position reading resolves), and an adaptive step-size controller still
        resolves a contact of width ε cheaply (the tests' 1 s run of a load
        rattling through 74 contacts takes about 5200 Dopri8 steps at
        rtol = 1e-10). A smaller ε sharpens the corner (errors ∝ ε²) at the cost of
        shorter steps through each contact. Give it explicitly when ``δ = 0``.

    Returns
    -------
    array (numpy, JAX or :mod:`wingbeat.xp` symbols, like the inputs)
        ``dz(x)`` [rad], broadcast over the inputs; the spring moment is ``k dz``.
    """
    eps = _smoothing(half_width, smoothing)
    return _ramp(x - half_width, eps) - _ramp(-x - half_width, eps)


def dead_zone_energy(x, half_width, smoothing=None):
    """Antiderivative of :func:`dead_zone`, zero at ``x = 0`` [rad²].

    ``E(x) = R(x − δ) + R(−x − δ) − 2 R(−δ)`` with
    ``R(u) = ¼ [u (u + √(u² + ε²)) + ε² asinh(u/ε)]`` (``R' = ramp``). Even in ``x``,
    ``≥ 0``, and ``→ ½ (|x| − δ)²`` outside the band as ``ε → 0``; the potential of the
    spring ``k dz`` is ``k E`` [J].

    Parameters
    ----------
    x : float or array
        Relative angle [rad].
    half_width : float or array
        Half-width δ of the free-play band [rad], ≥ 0.
    smoothing : float or array, optional
        Regularisation width ε [rad], > 0. Default ``0.02 δ`` (see :func:`dead_zone`).

    Returns
    -------
    jax.Array
        ``E(x)`` [rad²].
    """
    eps = _smoothing(half_width, smoothing)
    d = half_width
    return _ramp_integral(x - d, eps) + _ramp_integral(-x - d, eps) - 2.0 * _ramp_integral(-d, eps)


def backlash_torque(delta, delta_dot, half_width, stiffness, damping=0.0, smoothing=None):
    """Torque transmitted through the free play [N m]: smooth spring + damper that never pulls.

    With ``dz = dead_zone(Δ, δ, ε)`` the spring torque is ``τ_s = k dz``. The contact
    damper is ``τ_d = c Δ̇ w`` with the smooth contact indicator
    ``w = dz² / (dz² + ε²)`` (≈ 0 inside the band, ``½`` at a penetration of about ε,
    → 1 in contact; smooth and even, unlike ``|dz| / (|dz| + ε)``). The no-pull rule
    of Modelica's ``ElastoBacklash``, ``τ = τ_s + clip(τ_d, −|τ_s|, |τ_s|)``
    (= ``τ_s (1 + clip(τ_d/τ_s, −1, 1))``), is made smooth as

        ``τ = τ_s (1 + sat(r))``,  ``r = τ_d / τ_s = c Δ̇ dz / (k (dz² + ε²))``,
        ``sat(s) = s / (1 + s⁴)^¼``.

    ``r`` is a smooth function (its denominator is ≥ k ε²), so ``τ`` is C∞ in
    ``(Δ, Δ̇)``. Because ``|sat| < 1``:

    * the torque never has the opposite sign of the spring term (``0 ≤ τ/τ_s < 2``):
      it never pulls, whatever the opening speed;
    * ``|τ| < 2 |τ_s|``, so it is continuous at contact onset: at first touch the
      force is ``O(k ε)`` even with a closing speed (the naive ``τ_s + c Δ̇`` jumps to
      ``c Δ̇`` there), and inside the band it is at most twice the spring's leak;
    * while the damper torque is small against the spring's (``|r| < 0.45``) the
      contact is the linear spring–damper ``k dz + c Δ̇ w`` to within 1 % of
      ``τ_d``; at ``|τ_d| = |τ_s|`` the damper part is 2^-¼ = 0.84 of Modelica's
      clip, and for ``|τ_d| ≫ |τ_s|`` the torque tends to ``2 τ_s`` (closing) or 0
      (opening) like Modelica's rule.

    The damper only removes energy: with the spring's potential ``k E(Δ)``
    (:func:`dead_zone_energy`) the contact adds ``(τ_s − τ) Δ̇ = −τ_s sat(r) Δ̇ ≤ 0``
    to the rate of change of the total energy (``sat(r)`` has the sign of ``Δ̇ τ_s``).

    Parameters
    ----------
    delta : float or array
        Relative angle ``Δ = θ_in − θ_out`` [rad] (servo shaft minus load).
    delta_dot : float or array
        Its rate ``Δ̇`` [rad/s].
    half_width : float or array
        Half-width δ of the free-play band [rad], ≥ 0.
    stiffness : float or array
        Contact stiffness k [N m/rad], > 0.
    damping : float or array, optional
        Contact damping c [N m s/rad], ≥ 0. Default 0 (pure spring ``k dz``).
    smoothing : float or array, optional
        Regularisation width ε [rad], > 0. Default ``0.02 δ`` (see :func:`dead_zone`).

    Returns
    -------
    array (numpy, JAX or :mod:`wingbeat.xp` symbols, like the inputs)
        Torque on the output side (the load) [N m], positive when ``Δ > δ``; the
        input side (the servo shaft) receives its negative.
    """
    eps = _smoothing(half_width, smoothing)
    dz = dead_zone(delta, half_width, eps)
    ratio = damping * delta_dot * dz / (stiffness * (dz**2 + eps**2))
    return stiffness * dz * _one_plus_saturate(ratio)


# --- parameter checks -------------------------------------------------------------------


def _concrete(value):
    """``float(value)``, or None when the value is traced (checked at the boundary)."""
    try:
        return float(value)
    except (TypeError, jax.errors.ConcretizationTypeError):
        return None


def _check(name, value, allowed, ok):
    if isinstance(value, bool):
        raise ParameterError(name, value, "must be a number", allowed)
    v = _concrete(value)
    if v is not None and not (math.isfinite(v) and ok(v)):
        raise ParameterError(name, value, "invalid servo parameter", allowed)
    return v


class BacklashServo(eqx.Module):
    """Position servo whose output shaft drives its load through gearbox free play.

    Output shaft (rotor and gears reflected to the output, inertia ``J``)::

        J θ̈ = τ_m(θ_cmd, θ, θ̇) − τ_b,   τ_b = backlash_torque(θ − θ_L, θ̇ − θ̇_L, δ, k, c, ε)

    and the load receives ``+τ_b`` (:meth:`load_torque`). The motor torque is the PD
    command ``u = K_p (θ_cmd − θ) − K_d θ̇`` through the smooth limit
    ``τ_m = τ_max tanh(u/τ_max)``, with ``K_p = J ω_b²``, ``K_d = 2 ζ J ω_b``,
    ``ω_b = 2π f_b`` (so the bare shaft, no load, has natural frequency ``f_b`` and
    damping ratio ζ while unsaturated). With ``K_d = 0`` the motor torque is
    conservative, with potential :meth:`motor_potential`.

    Parameters
    ----------
    output_inertia : float
        J [kg m²], > 0: rotor and gear train reflected to the output shaft.
    bandwidth : float
        Closed-loop natural frequency f_b of the bare shaft [Hz], > 0.
    damping_ratio : float, optional
        ζ [-], ≥ 0. Default 0.7.
    torque_limit : float or None, optional
        τ_max [N m], > 0 (Choi's Table 3.1 servo: 0.15 N mm, as read); None for an
        unlimited linear PD servo. Default None.
    angle_range : float, optional
        Half range of commands [rad], in (0, π]. Default 60° (the thesis's ±60°
        turning limit).
    backlash : float, optional
        Half-width δ of the free play [rad], ≥ 0 and < ``angle_range``. Default 3°
        (the thesis's ±3°).
    contact_stiffness : float, optional
        k [N m/rad], > 0: gear-tooth contact stiffness outside the band. Default 1.
    contact_damping : float, optional
        c [N m s/rad], ≥ 0. Default 0.
    smoothing : float or None, optional
        Regularisation width ε of the band edges [rad], > 0. Default None:
        ``0.02 δ`` (see :func:`dead_zone`); needed explicitly when ``backlash`` is 0.

    Raises
    ------
    ParameterError
        For a non-finite, negative or out-of-range value (key = the argument), and
        for free play at least as wide as the servo range (key ``backlash``).
    """

    output_inertia: float
    bandwidth: float
    damping_ratio: float
    torque_limit: float | None
    angle_range: float
    backlash: float
    contact_stiffness: float
    contact_damping: float
    smoothing: float

    def __init__(
        self,
        output_inertia,
        bandwidth,
        damping_ratio=0.7,
        torque_limit=None,
        angle_range=_SIXTY_DEG,
        backlash=_THREE_DEG,
        contact_stiffness=1.0,
        contact_damping=0.0,
        smoothing=None,
    ):
        self.output_inertia = output_inertia
        self.bandwidth = bandwidth
        self.damping_ratio = damping_ratio
        self.torque_limit = torque_limit
        self.angle_range = angle_range
        self.backlash = backlash
        self.contact_stiffness = contact_stiffness
        self.contact_damping = contact_damping
        if smoothing is None:
            b = _concrete(backlash)
            if b is not None and b == 0.0:
                raise ParameterError(
                    "smoothing", None, "needed when backlash is 0", "a float > 0 [rad]"
                )
            smoothing = DEFAULT_SMOOTHING_FRACTION * backlash
        self.smoothing = smoothing

    def __check_init__(self):
        _check(
            "output_inertia", self.output_inertia, "a finite value > 0 [kg m^2]", lambda v: v > 0
        )
        _check("bandwidth", self.bandwidth, "a finite value > 0 [Hz]", lambda v: v > 0)
        _check("damping_ratio", self.damping_ratio, "a finite value >= 0 [-]", lambda v: v >= 0)
        if self.torque_limit is not None:
            _check(
                "torque_limit",
                self.torque_limit,
                "a finite value > 0 [N m], or None for no limit",
                lambda v: v > 0,
            )
        rng = _check(
            "angle_range", self.angle_range, "0 < value <= pi [rad]", lambda v: 0 < v <= math.pi
        )
        b = _check("backlash", self.backlash, "a finite value >= 0 [rad]", lambda v: v >= 0)
        if rng is not None and b is not None and b >= rng:
            raise ParameterError(
                "backlash",
                self.backlash,
                "free play wider than the servo range",
                f"0 <= backlash < angle_range = {rng:.6g} rad",
            )
        _check(
            "contact_stiffness",
            self.contact_stiffness,
            "a finite value > 0 [N m/rad]",
            lambda v: v > 0,
        )
        _check(
            "contact_damping",
            self.contact_damping,
            "a finite value >= 0 [N m s/rad]",
            lambda v: v >= 0,
        )
        _check("smoothing", self.smoothing, "a finite value > 0 [rad]", lambda v: v > 0)

    # --- gains --------------------------------------------------------------------------

    @property
    def proportional_gain(self):
        """K_p = J (2π f_b)² [N m/rad]."""
        return self.output_inertia * (2.0 * math.pi * self.bandwidth) ** 2

    @property
    def derivative_gain(self):
        """K_d = 2 ζ J (2π f_b) [N m s/rad]."""
        return 2.0 * self.damping_ratio * self.output_inertia * (2.0 * math.pi * self.bandwidth)

    # --- torques and energies -----------------------------------------------------------

    def check_command(self, command, key="command"):
        """Reject a position command beyond the servo's turning range.

        Parameters
        ----------
        command : float or array
            Commanded output angle θ_cmd [rad]. Traced values pass unchecked.
        key : str, optional
            Name of the argument, used as the error's key. Default ``"command"``.

        Returns
        -------
        float or array
            ``command``, unchanged.

        Raises
        ------
        ParameterError
            If a concrete command is not finite or ``|command| > angle_range``.
        """
        if isinstance(command, bool):
            raise ParameterError(key, command, "must be a number", "an angle [rad]")
        try:
            values = jnp.asarray(command)
            worst = float(jnp.max(jnp.abs(values))) if values.size else 0.0
            limit = float(self.angle_range)
        except (TypeError, jax.errors.ConcretizationTypeError):
            return command
        if not math.isfinite(worst) or worst > limit:
            raise ParameterError(
                key,
                command,
                "beyond the servo's turning range",
                f"|{key}| <= angle_range = {limit:.6g} rad ({math.degrees(limit):.4g} deg)",
            )
        return command

    def motor_torque(self, command, theta, theta_dot):
        """Servo motor torque on the output shaft [N m].

        ``τ_m = τ_max tanh(u/τ_max)`` with ``u = K_p (θ_cmd − θ) − K_d θ̇`` (``τ_m = u``
        without a torque limit).

        Parameters
        ----------
        command : float or array
            Commanded angle θ_cmd [rad].
        theta : float or array
            Output-shaft angle θ [rad] (servo side of the free play).
        theta_dot : float or array
            Output-shaft speed θ̇ [rad/s].

        Returns
        -------
        array (numpy, JAX or :mod:`wingbeat.xp` symbols, like the inputs)
            Torque [N m].
        """
        u = self.proportional_gain * (command - theta) - self.derivative_gain * theta_dot
        if self.torque_limit is None:
            return xp.asarray(u)
        return self.torque_limit * xp.tanh(u / self.torque_limit)

    def motor_potential(self, command, theta):
        """Potential of the motor torque at ``K_d = 0`` [J] (zero at θ = θ_cmd).

        ``V = τ_max²/K_p · log cosh(K_p (θ − θ_cmd)/τ_max)`` (``½ K_p (θ − θ_cmd)²``
        without a torque limit); ``−∂V/∂θ`` is the motor torque with ``K_d = 0``.

        Parameters
        ----------
        command : float or array
            Commanded angle θ_cmd [rad] (held constant).
        theta : float or array
            Output-shaft angle θ [rad].

        Returns
        -------
        jax.Array
            Energy [J].
        """
        kp = self.proportional_gain
        e = theta - command
        if self.torque_limit is None:
            return jnp.asarray(0.5 * kp * e**2)
        tau = self.torque_limit
        x = kp * e / tau
        log_cosh = x + jax.nn.softplus(-2.0 * x) - math.log(2.0)
        return tau**2 / kp * log_cosh

    def load_torque(self, theta, theta_dot, theta_load, theta_load_dot):
        """Torque through the free play on the load [N m] (the shaft receives its negative).

        ``backlash_torque(θ − θ_L, θ̇ − θ̇_L, δ, k, c, ε)``.

        Parameters
        ----------
        theta, theta_dot : float or array
            Output-shaft angle [rad] and speed [rad/s].
        theta_load, theta_load_dot : float or array
            Load angle [rad] and speed [rad/s].

        Returns
        -------
        jax.Array
            Torque [N m].
        """
        return backlash_torque(
            theta - theta_load,
            theta_dot - theta_load_dot,
            self.backlash,
            self.contact_stiffness,
            self.contact_damping,
            self.smoothing,
        )

    def backlash_energy(self, theta, theta_load):
        """Elastic energy stored in the contact, ``k E(θ − θ_L)`` [J].

        Parameters
        ----------
        theta, theta_load : float or array
            Output-shaft and load angles [rad].

        Returns
        -------
        jax.Array
            Energy [J].
        """
        return self.contact_stiffness * dead_zone_energy(
            theta - theta_load, self.backlash, self.smoothing
        )


class ServoInertia(eqx.Module):
    """A :class:`BacklashServo` turning a rigid load inertia through its free play.

    State ``y = (θ, θ̇, θ_L, θ̇_L)`` [rad, rad/s, rad, rad/s]::

        J   θ̈   = τ_m(θ_cmd, θ, θ̇) − τ_b
        J_L θ̈_L = τ_b + τ_ext(t, θ_L, θ̇_L)

    with ``τ_b`` = :meth:`BacklashServo.load_torque`.

    Parameters
    ----------
    servo : BacklashServo
    load_inertia : float
        J_L [kg m²], > 0 (e.g. the control linkage and wing root reflected to the
        servo output).
    command : float or callable, optional
        Commanded angle θ_cmd [rad], a constant or a function of time ``t`` [s]
        (jittable). Default 0. A constant is checked against the servo range.
    external_torque : callable or None, optional
        ``τ_ext(t, θ_L, θ̇_L)`` [N m] on the load (e.g. aerodynamic hinge moment);
        None for none. Default None.
    """

    servo: BacklashServo
    load_inertia: float
    command: float | Callable = 0.0
    external_torque: Callable | None = None

    def __check_init__(self):
        if not isinstance(self.servo, BacklashServo):
            raise ParameterError("servo", self.servo, "must be a BacklashServo")
        _check("load_inertia", self.load_inertia, "a finite value > 0 [kg m^2]", lambda v: v > 0)
        if not callable(self.command):
            self.servo.check_command(self.command, "command")

    def command_at(self, t):
        """Commanded angle θ_cmd [rad] at time ``t`` [s]."""
        return self.command(t) if callable(self.command) else self.command

    def vector_field(self, t, y, args=None):
        """``dy/dt`` for diffrax (``diffrax.ODETerm(system.vector_field)``).

        Parameters
        ----------
        t : float
            Time [s].
        y : array, shape (4,)
            ``(θ, θ̇, θ_L, θ̇_L)`` [rad, rad/s, rad, rad/s].
        args : object, optional
            Unused (diffrax passes it).

        Returns
        -------
        jax.Array, shape (4,)
            ``(θ̇, θ̈, θ̇_L, θ̈_L)`` [rad/s, rad/s², rad/s, rad/s²].
        """
        theta, theta_dot, theta_l, theta_l_dot = y[0], y[1], y[2], y[3]
        s = self.servo
        tau_b = s.load_torque(theta, theta_dot, theta_l, theta_l_dot)
        tau_m = s.motor_torque(self.command_at(t), theta, theta_dot)
        tau_load = tau_b
        if self.external_torque is not None:
            tau_load = tau_load + self.external_torque(t, theta_l, theta_l_dot)
        return jnp.stack(
            [
                theta_dot,
                (tau_m - tau_b) / s.output_inertia,
                theta_l_dot,
                tau_load / self.load_inertia,
            ]
        )

    def energy(self, y, t=0.0):
        """Total mechanical energy [J]:
        ``½ J θ̇² + ½ J_L θ̇_L² + V_m(θ_cmd, θ) + k E(θ − θ_L)``.

        Conserved when ``ζ = 0``, ``c = 0``, the command is constant and there is no
        external torque; it never increases with ``ζ, c ≥ 0`` (constant command, no
        external torque).

        Parameters
        ----------
        y : array, shape (..., 4)
            State(s) ``(θ, θ̇, θ_L, θ̇_L)`` [rad, rad/s, rad, rad/s].
        t : float, optional
            Time [s] at which the command is read (for a time-varying command). Default 0.

        Returns
        -------
        jax.Array
            Energy [J], shape ``y.shape[:-1]``.
        """
        y = jnp.asarray(y)
        theta, theta_dot, theta_l, theta_l_dot = y[..., 0], y[..., 1], y[..., 2], y[..., 3]
        s = self.servo
        kinetic = 0.5 * s.output_inertia * theta_dot**2 + 0.5 * self.load_inertia * theta_l_dot**2
        return (
            kinetic
            + s.motor_potential(self.command_at(t), theta)
            + s.backlash_energy(theta, theta_l)
        )
