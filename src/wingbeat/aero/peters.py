"""Peters finite-state induced inflow for a 2-D thin airfoil (docs/models.md, section 33).

Peters, Karunamoorthy & Cao (1995), *Finite state induced flow models, Part I:
two-dimensional thin airfoil*, J. Aircraft 32(2), 313–322, replace Theodorsen's
lift-deficiency function C(k) (frequency domain only) by N first-order ODEs for inflow
states λ₁…λ_N [m/s], so that unsteady circulatory lift can be integrated in time for
arbitrary motion:

```
A λ̇ + (U/b) λ = c ẇ_{3/4}             λ₀ = ½ Σₙ bₙ λₙ          (U constant or slow)
L = 2πρUb (w_{3/4} − λ₀) + πρb² (ḧ + U̇α + Uα̇ − b a α̈)          [N/m]
w_{3/4} = ḣ + Uα + b(½ − a) α̇         (normal velocity at the three-quarter chord)
```

Kinematics (Theodorsen's convention): semichord b [m]; plunge h [m] positive *down*;
pitch α [rad] positive nose-up about the axis at x = a b aft of mid-chord (a = −1 the
leading edge, a = +1 the trailing edge, a = −½ the quarter chord); free stream U [m/s];
lift per span L [N/m] positive *up*. In the paper's generalized form the airfoil's
normal velocity is a Glauert series w = Σ wₙ cos(nθ); for a rigid airfoil
w₀ + ½w₁ = w_{3/4}, which is what this module takes.

Coefficients for N states (n, m = 1…N):

```
bₙ = (−1)^{n−1} (N+n−1)! / ((N−n−1)! (n!)²)   (n < N),     b_N = (−1)^{N+1}
cₙ = 2/n,      dₙ = ½ for n = 1 else 0
D_nm = 1/(2n) for n = m+1,  −1/(2n) for n = m−1,  else 0
A = D + d bᵀ + c dᵀ + ½ c bᵀ
```

as printed in Peters et al. (1995) and restated in Hodges & Pierce, *Introduction to
Structural Dynamics and Aeroelasticity* (2nd ed., 2011, ch. 5; not checked here).
The same formulas, term for term (b_N written (−1)^{n−1} at n = N), and the same
lift are in the open-source byuflowlab/Aeroelasticity.jl (docs page
``docs/src/models/aerodynamics/peters.md`` and ``peters_constants`` in
``src/models/aerodynamics/peters.jl``), found with the literature search; no copy of
the paper itself was available. They are also checked here by what they must satisfy:
C_N(0) = 1, C_N(∞) → ½ like Theodorsen's, ≈1 % agreement with C(k) at N = 8, and A for
N = 1, 2 by hand (tests/unit/test_peters.py).

Harmonic motion ``w = ŵ e^{iωt}``, k = ωb/U gives ``(ik A + I) λ̂ = ik c ŵ`` and so the
finite-state lift deficiency

```
C_N(k) = 1 − λ̂₀/ŵ = 1 − (ik/2) bᵀ (ik A + I)⁻¹ c          → C(k) = H₁⁽²⁾/(H₁⁽²⁾ + iH₀⁽²⁾)
```

A step in w_{3/4} at s = Ut/b = 0 gives the indicial (Wagner) lift ratio
``φ_N(s) = 1 − ½ bᵀ exp(−A⁻¹ s) A⁻¹ c`` (the impulse ċ ŵ δ(t) puts λ(0⁺) = A⁻¹c ŵ).

The approximation is not monotone in N and the system is unstable for N ≥ 16 (an
eigenvalue of −A⁻¹ crosses into the right half-plane; confirmed in 60-digit arithmetic,
so it is a property of the coefficients, not of round-off). See
:func:`unstable_state_counts`, :func:`error_table` and :data:`DEFAULT_INFLOW_STATES`.
"""

from __future__ import annotations

import math
import numbers

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
from wingbeat.aero.quasi_steady import RHO_AIR
from wingbeat.concrete import real_scalar
from wingbeat.errors import DesignError, ParameterError

__all__ = [
    "DEFAULT_INFLOW_STATES",
    "FIRST_UNSTABLE_STATES",
    "INFLOW_STATES_KEY",
    "PetersCoefficients",
    "PetersInflow",
    "check_inflow_states",
    "error_table",
    "lift_deficiency",
    "max_relative_error",
    "peters_coefficients",
    "theodorsen",
    "unstable_state_counts",
    "wagner_exact",
    "wagner_finite_state",
]

#: design-file key of the number of inflow states (for :func:`check_inflow_states`)
INFLOW_STATES_KEY = "aerodynamics.inflow_states"
#: smallest N whose system −(U/b)A⁻¹ has an eigenvalue with positive real part; every N
#: from here to 40 is unstable or (N > 28) numerically singular (:func:`unstable_state_counts`)
FIRST_UNSTABLE_STATES = 16
#: default N: the smallest error of the table in docs/models.md section 33, 1.09 % of
#: Theodorsen's C(k) over k ∈ [0.05, 1] (the issue asks for ≤ 1.5 %; N = 9, 10 also meet
#: it at 1.33 %, 1.46 %, N = 6 and below do not)
DEFAULT_INFLOW_STATES = 8
#: reduced-frequency band of the error table and its grid (k = ωb/U)
K_BAND = (0.05, 1.0)
K_POINTS = 1901


class PetersCoefficients(eqx.Module):
    """The coefficients of Peters' N-state model (module docstring), as float arrays.

    ``b``, ``c``, ``d``: shape (N,), dimensionless; ``A``: shape (N, N), dimensionless.
    """

    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    A: np.ndarray


def peters_coefficients(n_states: int) -> PetersCoefficients:
    """bₙ, cₙ, dₙ and A for ``n_states`` = N ≥ 1 states (dimensionless; module docstring).

    The factorial ratios are formed exactly in integers (math.factorial) and converted to
    float once; A is built from the float vectors. Any N ≥ 1 is accepted here, including
    the unstable ones (the check is :func:`check_inflow_states`).
    """
    N = _positive_int(n_states)
    b = np.array(
        [
            (-1) ** (n - 1)
            * (math.factorial(N + n - 1) // math.factorial(N - n - 1))
            / math.factorial(n) ** 2
            if n < N
            else float((-1) ** (N + 1))
            for n in range(1, N + 1)
        ]
    )
    n = np.arange(1, N + 1)
    c = 2.0 / n
    d = np.where(n == 1, 0.5, 0.0)
    D = np.zeros((N, N))
    D[n[1:] - 1, n[1:] - 2] = 1.0 / (2 * n[1:])  # n = m + 1
    D[n[:-1] - 1, n[:-1]] = -1.0 / (2 * n[:-1])  # n = m − 1
    A = D + np.outer(d, b) + np.outer(c, d) + 0.5 * np.outer(c, b)
    return PetersCoefficients(b=b, c=c, d=d, A=A)


def _positive_int(value) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ParameterError("inflow_states", value, "must be a whole number ≥ 1")
    return int(value)


def _problem(value) -> str | None:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        return "the number of inflow states must be a whole number"
    if value < 1:
        return "the number of inflow states must be at least 1"
    if value >= FIRST_UNSTABLE_STATES:
        return "Peters' finite-state model is unstable for this many states"
    return None


_ALLOWED = (
    f"allowed: a whole number from 1 to {FIRST_UNSTABLE_STATES - 1}; "
    f"N ≥ {FIRST_UNSTABLE_STATES} is unstable; default {DEFAULT_INFLOW_STATES}"
)


def check_inflow_states(value, key: str = INFLOW_STATES_KEY) -> int:
    """``value`` as a valid number of inflow states N (dimensionless count), else a
    :class:`~wingbeat.errors.DesignError` at ``key`` naming the value and the allowed
    range 1 … FIRST_UNSTABLE_STATES − 1 (non-integers, N < 1 and unstable N are refused)."""
    problem = _problem(value)
    if problem:
        raise DesignError(key, value, problem, _ALLOWED)
    return int(value)


def lift_deficiency(k, n_states: int = DEFAULT_INFLOW_STATES) -> np.ndarray:
    """Peters' finite-state approximation C_N(k) to Theodorsen's function (complex,
    dimensionless) at reduced frequencies ``k`` = ωb/U ≥ 0 (dimensionless, any shape):
    ``1 − (ik/2) bᵀ (ikA + I)⁻¹ c``, by numpy complex solves. Tends to 1 as k → 0."""
    co = peters_coefficients(n_states)
    k = np.asarray(k, dtype=float)
    flat = k.reshape(-1)
    N = co.b.size
    M = 1j * flat[:, None, None] * co.A[None] + np.eye(N)[None]
    rhs = np.broadcast_to(co.c.astype(complex), (flat.size, N))[..., None]
    lam = np.linalg.solve(M, rhs)[..., 0]
    return (1.0 - 0.5j * flat * (lam @ co.b)).reshape(k.shape)


def theodorsen(k) -> np.ndarray:
    """Theodorsen's lift-deficiency function C(k) = H₁⁽²⁾(k)/(H₁⁽²⁾(k) + iH₀⁽²⁾(k))
    (complex, dimensionless) at reduced frequencies ``k`` = ωb/U > 0 (dimensionless)."""
    from scipy.special import hankel2  # scipy is imported where it is used (not at import)

    k = np.asarray(k, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        h1, h0 = hankel2(1, k), hankel2(0, k)
        C = h1 / (h1 + 1j * h0)
    return np.where(k == 0.0, 1.0 + 0j, C)  # the limit k → 0 (steady flow)


def max_relative_error(n_states: int, band=K_BAND, points: int = K_POINTS) -> float:
    """max |C_N(k) − C(k)| / |C(k)| (dimensionless) on ``points`` evenly spaced reduced
    frequencies over ``band`` = (k_min, k_max), both ends included."""
    k = np.linspace(band[0], band[1], points)
    C = theodorsen(k)
    return float(np.max(np.abs(lift_deficiency(k, n_states) - C) / np.abs(C)))


def error_table(n_values=range(1, 21), band=K_BAND, points: int = K_POINTS) -> dict:
    """{N: max relative error of C_N against C over ``band``} (dimensionless), the table
    of docs/models.md section 33 (there N = 1 … 20 on the default grid)."""
    return {int(N): max_relative_error(N, band, points) for N in n_values}


def _spectral_abscissa(A: np.ndarray) -> float:
    """Largest real part of the eigenvalues of −A⁻¹ (those of −(U/b)A⁻¹ in units of U/b),
    from the pencil (−I, A) so that A is not inverted; +inf if A is singular."""
    import scipy.linalg

    ev = scipy.linalg.eigvals(-np.eye(A.shape[0]), A)
    return float(np.max(np.where(np.isfinite(ev), ev.real, np.inf)))


def unstable_state_counts(n_max: int = 40, cond_limit: float = 1e18) -> tuple[int, ...]:
    """The N ≤ ``n_max`` (dimensionless counts) for which the state equation is unstable
    or numerically meaningless: an eigenvalue of −(U/b)A⁻¹ [1/s] with real part ≥ 0, or a
    condition number of A above ``cond_limit`` (float64 cannot then resolve A⁻¹; from
    N = 29 A is singular to working precision). For this model the answer is every N from
    16 (see :data:`FIRST_UNSTABLE_STATES`)."""
    out = []
    for N in range(1, _positive_int(n_max) + 1):
        A = peters_coefficients(N).A
        if np.linalg.cond(A) > cond_limit or _spectral_abscissa(A) >= 0.0:
            out.append(N)
    return tuple(out)


def wagner_finite_state(s, n_states: int = DEFAULT_INFLOW_STATES) -> np.ndarray:
    """Indicial lift ratio φ_N(s) of the N-state model (dimensionless, 1 = steady lift)
    at distances ``s`` = Ut/b ≥ 0 travelled in semichords after a step in w_{3/4}:
    ``1 − ½ bᵀ exp(−A⁻¹ s) A⁻¹ c`` (matrix exponential, scipy.linalg.expm)."""
    co = peters_coefficients(n_states)
    Ainv = np.linalg.inv(co.A)
    lam0 = Ainv @ co.c
    s = np.asarray(s, dtype=float)
    import scipy.linalg

    E = scipy.linalg.expm(-Ainv[None] * s.reshape(-1)[:, None, None])
    return (1.0 - 0.5 * (E @ lam0) @ co.b).reshape(s.shape)


def _G_over_k(k: float) -> float:
    if k <= 0.0:  # QUADPACK never samples the end point; this only guards it
        return 0.0
    from scipy.special import hankel2

    h1, h0 = hankel2(1, k), hankel2(0, k)
    return (h1 / (h1 + 1j * h0)).imag / k


def wagner_exact(s) -> np.ndarray:
    """Wagner's indicial lift function φ(s) (dimensionless) at ``s`` = Ut/b ≥ 0 semichords,
    from Theodorsen's function by the cosine transform (Bisplinghoff, Ashley & Halfman
    1955, eq. 5-344, with C = F + iG):

    ``φ(s) = 1 + (2/π) ∫₀^∞ G(k)/k cos(ks) dk``   (G < 0; φ(0) = ½, φ(∞) = 1).

    Evaluated by scipy's QUADPACK: a weighted-cosine rule (QAWO) on (0, 1], where G/k has
    its integrable log singularity at k = 0, and the Fourier-integral rule (QAWF) on
    [1, ∞). Accurate to about 1e-8 absolute."""
    import scipy.integrate

    s = np.asarray(s, dtype=float)
    out = []
    for si in s.reshape(-1):
        if si == 0.0:
            head = scipy.integrate.quad(_G_over_k, 0.0, 1.0, limit=200)[0]
            tail = scipy.integrate.quad(_G_over_k, 1.0, np.inf, limit=200)[0]
        else:
            head = scipy.integrate.quad(_G_over_k, 0.0, 1.0, weight="cos", wvar=si, limit=200)[0]
            tail = scipy.integrate.quad(_G_over_k, 1.0, np.inf, weight="cos", wvar=si)[0]
        out.append(1.0 + 2.0 / np.pi * (head + tail))
    return np.array(out).reshape(s.shape)


class PetersInflow(eqx.Module):
    """Peters' N-state inflow and the lift per span of a rigid 2-D thin airfoil.

    State: λ = (λ₁…λ_N) [m/s], shape (N,). Kinematics as in the module docstring
    (Theodorsen's convention: plunge h [m] positive down, pitch α [rad] nose-up about the
    axis at x = a b aft of mid-chord, free stream U [m/s]).

    Parameters
    ----------
    semichord : float
        b, half the chord [m], > 0.
    axis_position : float
        a, pitch-axis position aft of mid-chord in semichords (dimensionless, −1 … 1).
    inflow_states : int
        N (1 … FIRST_UNSTABLE_STATES − 1), default :data:`DEFAULT_INFLOW_STATES`.
    air_density : float
        ρ [kg/m³], default ``RHO_AIR``.

    Every method is a pure JAX function of its arguments (jit/jvp/grad-able).
    """

    semichord: float
    axis_position: float
    air_density: float
    inflow_states: int = eqx.field(static=True)
    b_vec: jnp.ndarray
    c_vec: jnp.ndarray
    A_inv: jnp.ndarray

    def __init__(
        self,
        semichord,
        axis_position=0.0,
        inflow_states: int = DEFAULT_INFLOW_STATES,
        air_density=RHO_AIR,
    ):
        if _problem(inflow_states):
            raise ParameterError("inflow_states", inflow_states, _problem(inflow_states), _ALLOWED)
        for key, value, ok, allowed in (
            ("semichord", semichord, lambda v: v > 0, "a finite length > 0 [m]"),
            ("axis_position", axis_position, lambda v: -1 <= v <= 1, "−1 … 1 semichords"),
            ("air_density", air_density, lambda v: v > 0, "a finite density > 0 [kg/m³]"),
        ):
            v = real_scalar(value)
            if v is not None and not (np.isfinite(v) and ok(v)):
                raise ParameterError(key, value, "invalid value", allowed)
        co = peters_coefficients(inflow_states)
        self.semichord = semichord
        self.axis_position = axis_position
        self.air_density = air_density
        self.inflow_states = int(inflow_states)
        self.b_vec = jnp.asarray(co.b)
        self.c_vec = jnp.asarray(co.c)
        self.A_inv = jnp.asarray(np.linalg.inv(co.A))

    def normal_velocity(self, speed, plunge_rate, pitch, pitch_rate):
        """w_{3/4} = ḣ + Uα + b(½ − a)α̇ [m/s] from U [m/s], ḣ [m/s], α [rad], α̇ [rad/s]."""
        return (
            plunge_rate + speed * pitch + self.semichord * (0.5 - self.axis_position) * pitch_rate
        )

    def normal_velocity_rate(
        self, speed, plunge_accel, pitch, pitch_rate, pitch_accel, speed_rate=0.0
    ):
        """ẇ_{3/4} = ḧ + U̇α + Uα̇ + b(½ − a)α̈ [m/s²] from U [m/s], ḧ [m/s²], α [rad],
        α̇ [rad/s], α̈ [rad/s²] and U̇ [m/s²] (default 0)."""
        b, a = self.semichord, self.axis_position
        return plunge_accel + speed_rate * pitch + speed * pitch_rate + b * (0.5 - a) * pitch_accel

    def state_derivative(self, states, speed, normal_velocity_rate):
        """λ̇ = A⁻¹ (c ẇ_{3/4} − (U/b) λ) [m/s²] from λ [m/s] (shape (N,)), U [m/s] and
        ẇ_{3/4} [m/s²]."""
        return self.A_inv @ (self.c_vec * normal_velocity_rate - speed / self.semichord * states)

    def induced_inflow(self, states):
        """λ₀ = ½ Σ bₙ λₙ [m/s], the induced inflow (downwash) from λ [m/s]."""
        return 0.5 * self.b_vec @ states

    def lift(
        self,
        states,
        speed,
        plunge_rate,
        plunge_accel,
        pitch,
        pitch_rate,
        pitch_accel,
        speed_rate=0.0,
    ):
        """Lift per span [N/m], positive up: the circulatory part 2πρUb(w_{3/4} − λ₀) plus
        the non-circulatory (added-mass) part πρb²(ḧ + U̇α + Uα̇ − baα̈), from λ [m/s],
        U [m/s], ḣ [m/s], ḧ [m/s²], α [rad], α̇ [rad/s], α̈ [rad/s²], U̇ [m/s²]."""
        rho, b, a = self.air_density, self.semichord, self.axis_position
        w = self.normal_velocity(speed, plunge_rate, pitch, pitch_rate)
        circulatory = 2 * jnp.pi * rho * speed * b * (w - self.induced_inflow(states))
        added = (
            jnp.pi
            * rho
            * b**2
            * (plunge_accel + speed_rate * pitch + speed * pitch_rate - b * a * pitch_accel)
        )
        return circulatory + added
