"""Two-stage amplification of the Berkeley MFI thorax: a slider-crank into a four-bar.

Yan, Wood, Avadhanula, Sitti & Fearing, "Towards flapping wing control for a
micromechanical flying insect" (2001), Sec. 2.1, Figs. 2–4. The actuator tip A moves on
a (nearly) straight line; the coupler AB turns the crank BC about the ground pivot C
(first stage, the slider-crank). BC is rigid with the input link CD of the four-bar
CDEF, whose link CF is fixed; the spar is fixed to the output link EF, which turns about
F (second stage). Lengths [m], angles [rad].

**Slider-crank frame** (:class:`SliderCrank`): C at the origin, the crank along +y at
rest (``B0 = (0, r)``), the actuator's line ``y = r`` along +x, ``A = (δ − ℓ, r)``.
The crank's rotation ψ from rest is positive clockwise (δ > 0 pushes B toward +x) and
solves ``(δ − ℓ − r sin ψ)² + r² (1 − cos ψ)² = ℓ²``; ``ψ ≈ δ/r`` for ``|δ| ≪ r``.
B is found by the RRR dyad (:func:`~wingbeat.mechanisms.hybrid_transmission.dyad_joint`).

**Four-bar** (:class:`~wingbeat.mechanisms.fourbar.FourBar`, its frame): ground
``d = CF``, input ``a = CD`` at angle θ from CF, coupler ``b = DE``, output ``c = EF`` at
angle β. The input angle is ``θ = θ_0 + ψ(δ)`` (the bell crank BCD is mounted so that a
positive δ opens θ) and the spar angle is ``β(θ) − β(θ_0)``, zero at rest.

**Singular positions.** The input link CD can be driven only between the two rocker
positions where the coupler DE and the output EF are collinear, ``|DF| = b + c`` and
``|DF| = |b − c|``, found in closed form from the triangle CDF:
``cos θ = (a² + d² − s²)/(2 a d)``. There ``dβ/dδ → ∞`` (Fig. 4: "the four-bar near both
singularities") and the four-bar's ``assembly_margin`` is 0; between them it is the
distance to the singular positions that :meth:`TwoStageTransmission.check_stroke` holds.

**Inverse** (:meth:`TwoStageTransmission.deflection`): closed form. From the spar
angle the joint E is known; D is the dyad joint at ``a`` from C and ``b`` from E (on the
side fixed at rest: C, D, E are never collinear between the singular positions of a
chain with ``|CE| < a + b``), which gives θ, ψ and δ.

Geometry choices (:func:`yan2001_fig3`, :func:`mfi_beta`): the 2001 paper's Fig. 3(a)
dimensions are garbled; see docs/models.md §25 for each number's reading and source.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from wingbeat import (
    _jaxconfig,  # noqa: F401  (64-bit JAX before any array is made)
    xp,
)
from wingbeat.errors import AssemblyError, ParameterError
from wingbeat.mechanisms.fourbar import FourBar
from wingbeat.mechanisms.hybrid_transmission import dyad_joint

__all__ = [
    "CableFourBar",
    "SliderCrank",
    "TwoStageTransmission",
    "cable_radius_for",
    "mfi_beta",
    "rocker_toggle_angles",
    "yan2001_cable",
    "yan2001_fig3",
]

MM = 1e-3


def _length(key: str, value) -> None:
    if isinstance(value, jax.core.Tracer):
        return
    v = float(value) if not isinstance(value, bool) else math.nan
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(key, value, "must be a finite length > 0", "a length > 0 [m]")


def _wrap(x):
    return xp.arctan2(xp.sin(x), xp.cos(x))


class SliderCrank(eqx.Module):
    """First stage: actuator tip A on a straight line, coupler AB, crank BC about C.

    Parameters
    ----------
    crank_radius : float
        r = |BC| [m], > 0.
    coupler_length : float
        ℓ = |AB| [m], > 0.
    """

    crank_radius: float
    coupler_length: float

    def __check_init__(self):
        _length("crank_radius", self.crank_radius)
        _length("coupler_length", self.coupler_length)

    def joints(self, delta):
        """Joints A and B [m], each shape (..., 2), at actuator deflection δ [m]."""
        r, ell = self.crank_radius, self.coupler_length
        delta = xp.asarray(delta)
        a = xp.stack([delta - ell, xp.zeros_like(delta) + r], axis=-1)
        b, _ = dyad_joint(xp.zeros_like(a), a, r, ell, branch=-1)  # B right of C→A at rest
        return a, b

    def crank_angle(self, delta):
        """Crank rotation ψ from rest [rad] (clockwise positive) at deflection δ [m]."""
        _, b = self.joints(delta)
        return xp.arctan2(b[..., 0], b[..., 1])

    def assembly_margin(self, delta):
        """``1 − |cos γ|`` of the dyad CBA [-]: > 0 assembles, 0 when AB and BC are
        collinear (the slider-crank's dead centre), < 0 cannot assemble."""
        r, ell = self.crank_radius, self.coupler_length
        delta = jnp.asarray(delta, dtype=float)
        a = jnp.stack([delta - ell, jnp.full_like(delta, r)], axis=-1)
        return dyad_joint(jnp.zeros_like(a), a, r, ell, branch=-1)[1]

    def deflection(self, psi):
        """Inverse: the deflection δ [m] that turns the crank by ψ [rad] (closed form,
        ``δ = ℓ + r sin ψ − √(ℓ² − r² (1 − cos ψ)²)``; NaN where AB cannot reach)."""
        r, ell = self.crank_radius, self.coupler_length
        rise = r * (1.0 - jnp.cos(psi))
        reach = ell**2 - rise**2
        return jnp.where(reach >= 0, ell + r * jnp.sin(psi) - jnp.sqrt(jnp.abs(reach)), jnp.nan)


def rocker_toggle_angles(four_bar: FourBar) -> tuple[float, float]:
    """The input angles θ [rad] of the four-bar's two singular positions, in (0, π).

    Where the coupler and output are collinear, ``|DF| = b + c`` or ``|b − c|``; the
    triangle CDF gives ``cos θ = (a² + d² − s²)/(2 a d)``. Returns ``(θ_low, θ_high)``;
    an end the input can pass without a singular position (``|cos θ| > 1``) is 0 or π.
    """
    a, b, c, d = (
        float(v) for v in (four_bar.input, four_bar.coupler, four_bar.output, four_bar.ground)
    )
    out = []
    for s in (abs(b - c), b + c):
        cos_t = (a * a + d * d - s * s) / (2 * a * d)
        out.append(float(np.arccos(np.clip(cos_t, -1.0, 1.0))))
    return min(out), max(out)


class TwoStageTransmission(eqx.Module):
    """Slider-crank into a four-bar with CF fixed and CD driven (see module docstring).

    Parameters
    ----------
    slider_crank : SliderCrank
        First stage.
    four_bar : FourBar
        Second stage: ``ground`` CF, ``input`` CD, ``coupler`` DE, ``output`` EF, and the
        assembly ``branch``.
    nominal_input_angle : float
        θ_0, the angle of CD from CF at δ = 0 [rad]; must lie strictly between the two
        singular positions (:func:`rocker_toggle_angles`).
    """

    slider_crank: SliderCrank
    four_bar: FourBar
    nominal_input_angle: float
    inverse_branch: int = eqx.field(static=True)

    def __init__(self, slider_crank, four_bar, nominal_input_angle):
        if not isinstance(slider_crank, SliderCrank):
            raise ParameterError("slider_crank", slider_crank, "must be a SliderCrank")
        if not isinstance(four_bar, FourBar):
            raise ParameterError("four_bar", four_bar, "must be a FourBar")
        self.slider_crank = slider_crank
        self.four_bar = four_bar
        self.nominal_input_angle = nominal_input_angle
        t0 = float(nominal_input_angle)
        lo, hi = rocker_toggle_angles(four_bar)
        if not (lo < t0 < hi) or float(four_bar.assembly_margin(t0)) <= 0:
            raise ParameterError(
                "nominal_input_angle",
                nominal_input_angle,
                "the four-bar does not assemble there",
                f"an angle between the singular positions {np.degrees(lo):.4g} and "
                f"{np.degrees(hi):.4g} deg",
            )
        # side of D relative to C→E at rest (fixed between the singular positions)
        d_pt, e_pt = self._d_and_e(t0)
        cross = e_pt[0] * d_pt[1] - e_pt[1] * d_pt[0]
        self.inverse_branch = 1 if cross > 0 else -1

    def _d_and_e(self, theta):
        fb = self.four_bar
        beta = float(fb.output_angle(theta))
        d_pt = np.array([fb.input * np.cos(theta), fb.input * np.sin(theta)], dtype=float)
        e_pt = np.array([fb.ground + fb.output * np.cos(beta), fb.output * np.sin(beta)])
        return d_pt, e_pt

    # -- forward ---------------------------------------------------------------------
    def input_angle(self, delta):
        """Four-bar input angle θ = θ_0 + ψ(δ) [rad] at actuator deflection δ [m]."""
        return self.nominal_input_angle + self.slider_crank.crank_angle(delta)

    def spar_angle(self, delta):
        """Spar angle ``β(θ(δ)) − β(θ_0)`` [rad], zero at rest, for deflection δ [m]
        (NaN beyond a singular position)."""
        beta = self.four_bar.output_angle(self.input_angle(delta))
        return _wrap(beta - self.four_bar.output_angle(self.nominal_input_angle))

    def transmission_ratio(self, delta):
        """dθ_spar/dδ [rad/m] at deflection δ [m] (autodiff)."""
        return jax.grad(lambda x: self.spar_angle(x))(jnp.asarray(delta, dtype=float))

    def assembly_margin(self, delta):
        """Distance to the four-bar's singular positions, ``1 − |K/|P||`` [-], at δ [m]:
        1 far from them, 0 at one, < 0 beyond (cannot assemble)."""
        return self.four_bar.assembly_margin(self.input_angle(delta))

    def transmission_angle(self, delta):
        """Angle between coupler DE and output EF [rad] at δ [m]: 0 or π at a singular
        position."""
        return self.four_bar.transmission_angle(self.input_angle(delta))

    # -- reach and inverse -----------------------------------------------------------
    def toggle_deflections(self) -> tuple[float, float]:
        """The actuator deflections [m] of the two singular positions (closed form), in
        increasing order; the transmission assembles strictly between them."""
        lo, hi = rocker_toggle_angles(self.four_bar)
        t0 = float(self.nominal_input_angle)
        ends = [float(self.slider_crank.deflection(t - t0)) for t in (lo, hi)]
        return min(ends), max(ends)

    def spar_range(self) -> tuple[float, float]:
        """Spar angles [rad] at the two singular positions, in increasing order: the
        transmission's reach (closed form: there E lies on the line DF, at ``c`` from F)."""
        fb = self.four_bar
        a, b, c, d = (float(v) for v in (fb.input, fb.coupler, fb.output, fb.ground))
        beta0 = float(fb.output_angle(self.nominal_input_angle))
        ends = []
        for theta, collinear_sum in zip(rocker_toggle_angles(fb), (b < c, True), strict=True):
            u = np.array([a * np.cos(theta) - d, a * np.sin(theta)])  # F → D
            u = u if collinear_sum else -u  # |DF| = b + c: E between D and F
            ends.append(
                float(
                    np.arctan2(
                        np.sin(np.arctan2(u[1], u[0]) - beta0),
                        np.cos(np.arctan2(u[1], u[0]) - beta0),
                    )
                )
            )
        return min(ends), max(ends)

    def deflection(self, spar_angle):
        """Inverse: the deflection δ [m] giving ``spar_angle`` [rad] (closed form, see the
        module docstring; NaN outside :meth:`spar_range`)."""
        fb = self.four_bar
        beta = spar_angle + fb.output_angle(self.nominal_input_angle)
        e_pt = jnp.stack([fb.ground + fb.output * jnp.cos(beta), fb.output * jnp.sin(beta)], -1)
        d_pt, margin = dyad_joint(
            jnp.zeros_like(e_pt), e_pt, fb.input, fb.coupler, self.inverse_branch
        )
        theta = jnp.arctan2(d_pt[..., 1], d_pt[..., 0])
        # the dyad also closes beyond a singular position (on the other four-bar branch)
        ok = (margin >= 0) & (jnp.abs(_wrap(fb.output_angle(theta) - beta)) < 1e-6)
        return jnp.where(
            ok, self.slider_crank.deflection(theta - self.nominal_input_angle), jnp.nan
        )

    def check_stroke(
        self, delta_range, key: str = "transmission", margin: float = 0.0, n: int = 401
    ) -> None:
        """Raise :class:`AssemblyError` at ``key`` unless the transmission assembles, with
        at least ``margin`` [-] of :meth:`assembly_margin`, over ``delta_range`` [m].

        Parameters
        ----------
        delta_range : (float, float)
            Commanded actuator deflections [m].
        key : str
            The design key the message names.
        margin : float
            Required distance from the singular positions [-], ≥ 0.
        n : int
            Points checked between the ends (the ends are checked too).
        """
        xs = np.linspace(float(delta_range[0]), float(delta_range[1]), n)
        m4 = np.asarray(self.assembly_margin(jnp.asarray(xs)))
        m1 = np.asarray(self.slider_crank.assembly_margin(jnp.asarray(xs)))
        lo, hi = self.toggle_deflections()
        for m, what in ((m1, "slider-crank AB-BC"), (m4, "four-bar")):
            bad = np.flatnonzero(~(m > margin) if margin > 0 else ~(m >= 0))
            if bad.size:
                x = xs[bad[0]]
                state = "cannot assemble" if not m[bad[0]] >= 0 else "is within the margin"
                raise AssemblyError(
                    f"{key}: the {what} {state} at actuator deflection {x * 1e3:.4g} mm "
                    f"(margin {m[bad[0]]:.3g}, required {margin:g}); the four-bar's "
                    f"singular positions are at {lo * 1e3:.4g} and {hi * 1e3:.4g} mm: "
                    "command a smaller stroke or change the link lengths"
                )


def _transmission(crank, coupler, fourbar_lengths, branch=1) -> TwoStageTransmission:
    cf, cd, de, ef = fourbar_lengths
    fb = FourBar(ground=cf, input=cd, coupler=de, output=ef, branch=branch)
    lo, hi = rocker_toggle_angles(fb)
    return TwoStageTransmission(SliderCrank(crank, coupler), fb, 0.5 * (lo + hi))


def yan2001_fig3(coupler_length: float = 2.0 * MM) -> TwoStageTransmission:
    """wingbeat's reading of Fig. 3(a) of Yan et al. (2001) (docs/models.md §25).

    Four-bar CF = CD = DE = 6 mm and EF = 0.5 mm (the figure's three 6 mm and one of its
    two 0.5 mm labels; the MFI group's 2001 prototype has the same four-bar), crank
    BC = 0.5 mm (the other 0.5 mm label), branch +1 (the branch whose swing between the
    singular positions exceeds 180°, as Fig. 3(b) says), rest at the middle of the input
    link's range. The coupler AB [m] is not given anywhere; 2 mm is assumed.
    """
    return _transmission(0.5 * MM, coupler_length, (6 * MM, 6 * MM, 6 * MM, 0.5 * MM))


def mfi_beta(coupler_length: float = 2.0 * MM) -> TwoStageTransmission:
    """The MFI group's published 2001 prototype geometry (docs/models.md §25): four-bar
    6, 6, 6, 0.5 mm and a 1.5 mm slider-crank attachment, read as the crank radius BC;
    coupler AB [m] assumed 2 mm. Its nominal ratio is compared with the published
    ≈ 0.007 rad/µm."""
    return _transmission(1.5 * MM, coupler_length, (6 * MM, 6 * MM, 6 * MM, 0.5 * MM))


class CableFourBar(eqx.Module):
    """The earlier cable-driven design (Fig. 2a): the same chain CDEF with CD fixed.

    The cable turns the side link CF about C by ``δ / r_c`` (a cable of lever arm r_c);
    DE follows about D; the spar is on the coupler FE, whose angle from rest is the
    output. :class:`FourBar` frame: ground CD, input CF, coupler FE, output DE.

    Parameters
    ----------
    four_bar : FourBar
        ``ground`` CD, ``input`` CF, ``coupler`` FE, ``output`` DE, ``branch``.
    cable_radius : float
        r_c [m], > 0 (not published: :func:`cable_radius_for` gives the one a stated
        input → output pair needs).
    nominal_input_angle : float
        Angle of CF from CD at rest [rad].
    """

    four_bar: FourBar
    cable_radius: float
    nominal_input_angle: float

    def __check_init__(self):
        _length("cable_radius", self.cable_radius)

    def spar_angle(self, delta):
        """Coupler (spar) angle from rest [rad] for cable displacement δ [m]."""
        fb = self.four_bar
        return _wrap(
            fb.coupler_angle(self.nominal_input_angle + delta / self.cable_radius)
            - fb.coupler_angle(self.nominal_input_angle)
        )

    def assembly_margin(self, delta):
        """The four-bar's ``assembly_margin`` [-] at cable displacement δ [m]."""
        return self.four_bar.assembly_margin(self.nominal_input_angle + delta / self.cable_radius)


def yan2001_cable(
    transmission: TwoStageTransmission | None = None, cable_radius: float = 1.0 * MM
) -> CableFourBar:
    """The chain of ``transmission`` (default :func:`yan2001_fig3`) inverted as in Fig. 2a:
    CD fixed, CF driven by a cable of lever arm ``cable_radius`` [m], assembled as the
    CF-fixed four-bar is at rest (same joint positions, so the same branch of the chain)."""
    t = yan2001_fig3() if transmission is None else transmission
    fb = t.four_bar
    theta0 = float(t.nominal_input_angle)
    # joint positions at rest in the CF-fixed frame (C origin, F on +x)
    _, e_pt = t._d_and_e(theta0)
    # CD-fixed frame: C origin, D on +x (a rotation by −θ0); CF then points at −θ0
    rot = np.array([[np.cos(-theta0), -np.sin(-theta0)], [np.sin(-theta0), np.cos(-theta0)]])
    e_local = rot @ e_pt
    for branch in (1, -1):
        inv = FourBar(
            ground=fb.input, input=fb.ground, coupler=fb.output, output=fb.coupler, branch=branch
        )
        beta = float(inv.output_angle(-theta0))
        e_try = np.array(
            [float(fb.input) + float(fb.coupler) * np.cos(beta), float(fb.coupler) * np.sin(beta)]
        )
        if np.linalg.norm(e_try - e_local) < 1e-9 * float(fb.ground):
            return CableFourBar(inv, cable_radius, -theta0)
    raise AssertionError("no branch of the inverted chain reproduces the rest position")


def cable_radius_for(
    cable: CableFourBar, deflection_amplitude: float, spar_amplitude: float
) -> float:
    """The cable lever arm r_c [m] for which ±``deflection_amplitude`` [m] gives a spar
    half-range ``|θ(+δ) − θ(−δ)|/2`` of ``spar_amplitude`` [rad] (optimistix bisection on
    log r_c, between the lever arm that just reaches a singular position and 1000 × it).

    Raises
    ------
    AssemblyError
        If no lever arm reaches it (the chain's coupler swing is too small).
    """
    fb, t0 = cable.four_bar, float(cable.nominal_input_angle)
    lo, hi = rocker_toggle_angles(fb)
    if t0 < 0:  # the chain assembled below its ground line: the mirror image
        lo, hi = -hi, -lo
    reach = min(t0 - lo, hi - t0)  # input rotation to the nearer singular position [rad]
    r_min = deflection_amplitude / reach

    def half_range(log_r, _):
        c = eqx.tree_at(lambda m: m.cable_radius, cable, jnp.exp(log_r))
        swing = c.spar_angle(deflection_amplitude) - c.spar_angle(-deflection_amplitude)
        return 0.5 * jnp.abs(swing) - spar_amplitude

    # the half-range falls monotonically with r_c, from its value at the singular position
    lower, upper = math.log(r_min) + 1e-12, math.log(r_min) + math.log(1e3)
    import optimistix as optx  # imported where used: `wingbeat check` loads this module

    sol = optx.root_find(
        half_range,
        optx.Bisection(rtol=1e-13, atol=1e-13),
        0.5 * (lower + upper),
        options={"lower": lower, "upper": upper},
        max_steps=256,
        throw=False,
    )
    r = float(jnp.exp(sol.value))
    ok = sol.result == optx.RESULTS.successful and abs(float(half_range(sol.value, None))) < 1e-9
    if not ok:
        raise AssemblyError(
            f"cable_radius: no cable lever arm gives ±{np.degrees(spar_amplitude):.4g} deg "
            f"for ±{deflection_amplitude * 1e3:.4g} mm with this chain"
        )
    return r
