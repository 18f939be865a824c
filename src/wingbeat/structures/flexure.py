"""Pseudo-rigid-body flexure hinges of polymer or metal sheet.

After Yan, Wood, Avadhanula, Sitti & Fearing, "Towards flapping wing control for a
micromechanical flying insect", ICRA 2001, Sec. on flexure joints, eqs. (1)–(3). A
flexure is a short, thin strip of length ``l``, width ``w`` and thickness ``t``
joining two rigid links. It is modelled as a pin joint with a torsional spring of
stiffness ``κ = E I / l``, ``I = w t³ / 12``, bent into a circular arc of radius
``ρ = l / α`` when the joint turns through the flexure angle ``α``.

Because ``w ≫ t`` the strip bends as a plate: the width-wise strain is suppressed,
so the peak bending stress along the length is (eq. 1)

    σ = E t / (2 (1 − ν²) ρ),

with a width-wise stress ``ν σ``. The von Mises stress of that biaxial state is
``σ √(1 − ν + ν²)``; setting it to the yield strength ``S_Y = E ε_Y`` gives the
smallest radius the flexure can be bent to without yielding (eq. 2)

    ρ_Y = t √(1 − ν + ν²) / (2 (1 − ν²) ε_Y),

and, for a joint whose links close to the angle ``θ`` between them (flexure angle
``α = π − θ``), the shortest flexure that does not yield (eq. 3)

    l_min = ρ_Y (π − θ) = t (π − θ) √(1 − ν + ν²) / (2 (1 − ν²) ε_Y).

The designer functions below evaluate these over arrays (the paper's Fig. 8b: ``κ``
over length and thickness), and say which Poisson's ratio a quoted ``l_min`` needs
(:func:`poissons_ratios_for_minimum_length`, :func:`smallest_minimum_length`). Fatigue
from a user-supplied S–N table is in :mod:`wingbeat.structures.fatigue`.

Large-deflection shortening, shear and creep are not modelled.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from functools import cache

import numpy as np

from wingbeat.concrete import passing, real_scalar
from wingbeat.errors import ParameterError
from wingbeat.structures.materials import Material
from wingbeat.structures.materials import material as _lookup_material

__all__ = [
    "Flexure",
    "flexure_max_stress",
    "flexure_stiffness",
    "flexure_yield_radius",
    "flexure_yield_radius_from_stress",
    "minimum_flexure_length",
    "poissons_ratios_for_minimum_length",
    "smallest_minimum_length",
]


def _positive(key: str, value: object, unit: str) -> float:
    v = real_scalar(value)
    if v is None or not (math.isfinite(v) and v > 0):
        raise ParameterError(key, value, "must be positive and finite", f"a float > 0 {unit}")
    return passing(value, v)


def _poisson(key: str, value: object) -> float:
    v = real_scalar(value)
    if v is None or not (math.isfinite(v) and 0.0 <= v < 0.5):
        raise ParameterError(key, value, "invalid Poisson's ratio", "0 <= nu < 0.5 [-]")
    return passing(value, v)


def _yield_strain(key: str, value: object) -> float:
    v = value if isinstance(value, numbers.Real) and not isinstance(value, bool) else None
    if v is None or not (math.isfinite(v) and 0.0 < v < 1.0):
        raise ParameterError(
            key, value, "invalid yield strain", "0 < eps_Y < 1 [-] (0.0014 = 0.14 %)"
        )
    return float(v)


def _joint_angle(key: str, value: object) -> float:
    v = value if isinstance(value, numbers.Real) and not isinstance(value, bool) else None
    if v is None or not (math.isfinite(v) and 0.0 < v <= math.pi):
        raise ParameterError(
            key, value, "invalid joint angle", "0 < theta <= pi [rad] (angle between the links)"
        )
    return float(v)


def _biaxial_factor(nu: float) -> float:
    """``√(1 − ν + ν²) / (1 − ν²)``: von Mises and plate factor of eqs. (2)–(3) [-]."""
    return math.sqrt(1.0 - nu + nu * nu) / (1.0 - nu * nu)


def flexure_yield_radius(thickness: float, poissons_ratio: float, yield_strain: float) -> float:
    """Smallest bend radius before yield, strain form of eq. (2) of Yan et al. (2001).

    ``ρ_Y = t √(1 − ν + ν²) / (2 (1 − ν²) ε_Y)``.

    Parameters
    ----------
    thickness : float
        Flexure thickness t [m], > 0.
    poissons_ratio : float
        ν [-], 0 ≤ ν < 0.5.
    yield_strain : float
        Uniaxial yield strain ε_Y = S_Y / E [-], 0 < ε_Y < 1.

    Returns
    -------
    float
        Yield radius ρ_Y [m].

    Raises
    ------
    DesignError
        If an argument is out of range (key = the argument name).
    """
    t = _positive("thickness", thickness, "[m]")
    nu = _poisson("poissons_ratio", poissons_ratio)
    eps = _yield_strain("yield_strain", yield_strain)
    return t * _biaxial_factor(nu) / (2.0 * eps)


def flexure_yield_radius_from_stress(
    thickness: float, youngs_modulus: float, yield_strength: float, poissons_ratio: float
) -> float:
    """Smallest bend radius before yield, stress form of eq. (2) of Yan et al. (2001).

    ``ρ_Y = E t √(1 − ν + ν²) / (2 (1 − ν²) S_Y)``; identical to
    :func:`flexure_yield_radius` with ``ε_Y = S_Y / E``.

    Parameters
    ----------
    thickness : float
        Flexure thickness t [m], > 0.
    youngs_modulus : float
        E [Pa], > 0.
    yield_strength : float
        Uniaxial yield strength S_Y [Pa], > 0 and < E.
    poissons_ratio : float
        ν [-], 0 ≤ ν < 0.5.

    Returns
    -------
    float
        Yield radius ρ_Y [m].

    Raises
    ------
    DesignError
        If an argument is out of range (key = the argument name).
    """
    t = _positive("thickness", thickness, "[m]")
    e = _positive("youngs_modulus", youngs_modulus, "[Pa]")
    s_y = _positive("yield_strength", yield_strength, "[Pa]")
    nu = _poisson("poissons_ratio", poissons_ratio)
    if s_y >= e:
        raise ParameterError(
            "yield_strength", yield_strength, "must be below youngs_modulus", f"< {e} [Pa]"
        )
    return e * t * _biaxial_factor(nu) / (2.0 * s_y)


def minimum_flexure_length(
    thickness: float, joint_angle: float, poissons_ratio: float, yield_strain: float
) -> float:
    """Shortest flexure that closes a joint to ``joint_angle`` without yielding, eq. (3).

    ``l_min = t (π − θ) √(1 − ν + ν²) / (2 (1 − ν²) ε_Y)`` (Yan et al. 2001), i.e.
    the yield radius times the flexure angle ``α = π − θ``.

    Parameters
    ----------
    thickness : float
        Flexure thickness t [m], > 0.
    joint_angle : float
        Angle θ between the two links at the joint's extreme position [rad],
        0 < θ ≤ π (θ = π: links straight, flexure unbent).
    poissons_ratio : float
        ν [-], 0 ≤ ν < 0.5.
    yield_strain : float
        Uniaxial yield strain ε_Y [-], 0 < ε_Y < 1.

    Returns
    -------
    float
        Minimum flexure length l_min [m].

    Raises
    ------
    DesignError
        If an argument is out of range (key = the argument name).

    Examples
    --------
    The paper's steel flexure (AISI 302, ε_Y = 0.14 %, t = 12.5 µm, θ = 40°), with
    ν = 0.3 (the paper does not state ν; it quotes 10.3 mm):

    >>> import math
    >>> round(minimum_flexure_length(12.5e-6, math.radians(40), 0.3, 0.0014) * 1e3, 2)
    10.65
    """
    theta = _joint_angle("joint_angle", joint_angle)
    return flexure_yield_radius(thickness, poissons_ratio, yield_strain) * (math.pi - theta)


def _positive_array(key: str, value: object, unit: str):
    """A positive finite float, or an array of them (NumPy or JAX, concrete) [SI]."""
    if isinstance(value, numbers.Real):
        return _positive(key, value, unit)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(key, value, "must be a number or an array", f"> 0 {unit}") from None
    if arr.size == 0 or not np.all(np.isfinite(arr) & (arr > 0)):
        raise ParameterError(key, value, "must be positive and finite", f"> 0 {unit}")
    return value


def flexure_max_stress(youngs_modulus, thickness, bend_radius, poissons_ratio: float):
    """Peak surface stress of a flexure bent to radius ρ, eq. (1) of Yan et al. (2001).

    ``σ_max = E t / (2 (1 − ν²) ρ)`` (plate bending: the width-wise strain is
    suppressed). Broadcasts over arrays of E, t and ρ.

    Parameters
    ----------
    youngs_modulus : float or array
        E [Pa], > 0.
    thickness : float or array
        t [m], > 0.
    bend_radius : float or array
        Radius ρ of the circular arc the flexure is bent into [m], > 0
        (``ρ = l / α`` for a flexure of length l turned through α).
    poissons_ratio : float
        ν [-], 0 ≤ ν < 0.5.

    Returns
    -------
    float or array
        σ_max [Pa].

    Raises
    ------
    DesignError
        If an argument is out of range (key = the argument name).
    """
    e = _positive_array("youngs_modulus", youngs_modulus, "[Pa]")
    t = _positive_array("thickness", thickness, "[m]")
    rho = _positive_array("bend_radius", bend_radius, "[m]")
    nu = _poisson("poissons_ratio", poissons_ratio)
    return e * t / (2.0 * (1.0 - nu * nu) * rho)


def flexure_stiffness(youngs_modulus, width, thickness, length):
    """Rotational stiffness of a rectangular flexure, ``κ = E I / l``, ``I = w t³ / 12``.

    The pseudo-rigid-body stiffness of Yan et al. (2001), Sec. 2.3 and Fig. 8b
    (``I ∝ t³``: halving t divides κ by 8). Broadcasts over arrays, e.g. a grid of
    lengths against thicknesses: ``flexure_stiffness(E, w, t[:, None], l[None, :])``.

    Parameters
    ----------
    youngs_modulus : float or array
        E [Pa], > 0.
    width : float or array
        w (along the hinge axis) [m], > 0.
    thickness : float or array
        t [m], > 0.
    length : float or array
        l (gap between the links) [m], > 0.

    Returns
    -------
    float or array
        κ [N m/rad].

    Raises
    ------
    DesignError
        If an argument is not positive and finite (key = the argument name).
    """
    e = _positive_array("youngs_modulus", youngs_modulus, "[Pa]")
    w = _positive_array("width", width, "[m]")
    t = _positive_array("thickness", thickness, "[m]")
    l = _positive_array("length", length, "[m]")
    return e * w * t**3 / (12.0 * l)


@cache
def _nu_min_factor() -> float:
    """ν at which the factor √(1 − ν + ν²) / (1 − ν²) of eqs. (2)–(3) is smallest [-]
    (found numerically, once; ≈ 0.1811). scipy is imported here, not with the module,
    which ``wingbeat check`` loads."""
    from scipy.optimize import minimize_scalar

    return float(
        minimize_scalar(
            _biaxial_factor, bounds=(0.0, 0.5), method="bounded", options={"xatol": 1e-12}
        ).x
    )


_NU_MAX = 0.5 - 1e-12  # the open end of the allowed range 0 <= nu < 0.5


def smallest_minimum_length(
    thickness: float, joint_angle: float, yield_strain: float
) -> tuple[float, float]:
    """The shortest ``l_min`` eq. (3) can give for any Poisson's ratio, and that ν.

    ``l_min(ν) = t (π − θ) / (2 ε_Y) · √(1 − ν + ν²) / (1 − ν²)``; the factor is 1 at
    ν = 0, falls to its minimum 0.9542 at ν ≈ 0.181 and rises to 1.155 at ν → 0.5. No
    ν in [0, 0.5) gives a shorter flexure than the value returned.

    Parameters
    ----------
    thickness : float
        t [m], > 0.
    joint_angle : float
        Angle θ between the links [rad], 0 < θ ≤ π.
    yield_strain : float
        ε_Y [-], 0 < ε_Y < 1.

    Returns
    -------
    (float, float)
        The smallest l_min [m] and the ν [-] at which it occurs.
    """
    nu = _nu_min_factor()
    return minimum_flexure_length(thickness, joint_angle, nu, yield_strain), nu


def poissons_ratios_for_minimum_length(
    length: float, thickness: float, joint_angle: float, yield_strain: float
) -> tuple[float, ...]:
    """Every Poisson's ratio in [0, 0.5) for which eq. (3) gives exactly ``length``.

    Used to read a quoted ``l_min`` that does not state ν (Yan et al. 2001 give
    10.3 mm for steel and 0.38 mm for polyester). ``l_min(ν)`` falls from ν = 0 to its
    minimum at ν ≈ 0.181 and rises after it, so there are zero, one or two roots.

    Parameters
    ----------
    length : float
        The quoted minimum length [m], > 0.
    thickness : float
        t [m], > 0.
    joint_angle : float
        Angle θ between the links [rad], 0 < θ < π.
    yield_strain : float
        ε_Y [-], 0 < ε_Y < 1.

    Returns
    -------
    tuple of float
        The ν values [-] in increasing order; empty if no ν in [0, 0.5) gives
        ``length`` (it is below :func:`smallest_minimum_length` or above the ν → 0.5
        limit).
    """
    target = _positive("length", length, "[m]")
    if _joint_angle("joint_angle", joint_angle) == math.pi:
        raise ParameterError(
            "joint_angle", joint_angle, "a straight joint has no minimum length", "0 < theta < pi"
        )

    def gap(nu: float) -> float:
        return minimum_flexure_length(thickness, joint_angle, nu, yield_strain) - target

    roots = []
    from scipy.optimize import brentq

    nu_min = _nu_min_factor()
    for lo, hi in ((0.0, nu_min), (nu_min, _NU_MAX)):
        g_lo, g_hi = gap(lo), gap(hi)
        if g_lo == 0.0:
            roots.append(lo)
        elif g_lo * g_hi < 0.0:
            roots.append(float(brentq(gap, lo, hi, xtol=1e-14, rtol=1e-14)))
    return tuple(roots)


@dataclass(frozen=True)
class Flexure:
    """A thin rectangular flexure hinge as a pin joint plus torsional spring.

    Pseudo-rigid-body model of Yan et al. (2001): stiffness ``κ = E I / l`` with
    ``I = w t³ / 12``, uniform curvature ``1/ρ = α / l`` at flexure angle ``α``.

    Parameters
    ----------
    length : float
        Flexure length l (gap between the links) [m], > 0.
    width : float
        Flexure width w (along the hinge axis) [m], > 0.
    thickness : float
        Flexure thickness t [m], > 0.
    youngs_modulus : float
        E [Pa], > 0.
    poissons_ratio : float
        ν [-], 0 ≤ ν < 0.5.
    yield_strain : float or None, optional
        Uniaxial yield strain ε_Y = S_Y / E [-], 0 < ε_Y < 1. Needed only by
        :attr:`yield_radius` and :attr:`max_angle`. Default None.
    plate : bool, optional
        If True, :attr:`stiffness` uses the plate modulus ``E / (1 − ν²)``
        (width-wise strain fully suppressed). Default False: ``κ = E I / l`` as in
        Yan et al. (2001), who use the plate factor only in the stress (eq. 1).

    Raises
    ------
    DesignError
        If a value is out of range (key ``flexure.<field>``).
    """

    length: float
    width: float
    thickness: float
    youngs_modulus: float
    poissons_ratio: float
    yield_strain: float | None = None
    plate: bool = False

    def __post_init__(self) -> None:
        for fld, unit in (
            ("length", "[m]"),
            ("width", "[m]"),
            ("thickness", "[m]"),
            ("youngs_modulus", "[Pa]"),
        ):
            object.__setattr__(self, fld, _positive(f"{fld}", getattr(self, fld), unit))
        object.__setattr__(self, "poissons_ratio", _poisson("poissons_ratio", self.poissons_ratio))
        if self.yield_strain is not None:
            object.__setattr__(
                self, "yield_strain", _yield_strain("yield_strain", self.yield_strain)
            )
        if not isinstance(self.plate, bool):
            raise ParameterError("plate", self.plate, "must be a bool", "True or False")

    @classmethod
    def from_material(
        cls,
        material: Material | str,
        length: float,
        width: float,
        thickness: float,
        poissons_ratio: float,
        yield_strain: float | None = None,
        plate: bool = False,
    ) -> Flexure:
        """Flexure of a material from the table (``structures/materials.toml``).

        The table holds E and a strength but no Poisson's ratio, so ``poissons_ratio``
        is required. If ``yield_strain`` is None and the material's strength is a
        yield strength, ``ε_Y = S_Y / E`` is used; for an ultimate-tensile strength
        it stays None (pass it explicitly).

        Parameters
        ----------
        material : Material or str
            The material, or its table key (e.g. ``"polyimide_kapton"``).
        length, width, thickness : float
            Flexure dimensions [m], > 0.
        poissons_ratio : float
            ν [-], 0 ≤ ν < 0.5.
        yield_strain : float or None, optional
            ε_Y [-]; see above. Default None.
        plate : bool, optional
            Use the plate modulus in :attr:`stiffness`. Default False.

        Returns
        -------
        Flexure
        """
        mat = _lookup_material(material) if isinstance(material, str) else material
        if not isinstance(mat, Material):
            raise ParameterError("material", material, "must be a Material or a table key")
        if yield_strain is None and mat.strength_kind == "yield":
            yield_strain = mat.strength / mat.youngs_modulus
        return cls(
            length=length,
            width=width,
            thickness=thickness,
            youngs_modulus=mat.youngs_modulus,
            poissons_ratio=poissons_ratio,
            yield_strain=yield_strain,
            plate=plate,
        )

    @property
    def second_moment(self) -> float:
        """Second moment of area about the bending axis, ``w t³ / 12`` [m^4]."""
        return self.width * self.thickness**3 / 12.0

    @property
    def bending_modulus(self) -> float:
        """Modulus used in :attr:`stiffness`: E, or ``E / (1 − ν²)`` if ``plate`` [Pa]."""
        if self.plate:
            return self.youngs_modulus / (1.0 - self.poissons_ratio**2)
        return self.youngs_modulus

    @property
    def stiffness(self) -> float:
        """Torsional stiffness of the pseudo-rigid-body joint, ``κ = E I / l`` [N m/rad]."""
        return self.bending_modulus * self.second_moment / self.length

    def torque(self, angle):
        """Restoring torque ``−κ α`` [N m] at flexure angle ``angle`` α [rad] (array-safe)."""
        return -self.stiffness * angle

    def potential(self, angle):
        """Elastic energy ``½ κ α²`` [J] at flexure angle ``angle`` α [rad] (array-safe)."""
        return 0.5 * self.stiffness * angle**2

    def max_stress(self, angle):
        """Peak bending stress along the length at flexure angle α, eq. (1) [Pa].

        ``σ = E t / (2 (1 − ν²) ρ)`` with ``ρ = l / |α|`` (plate form, whatever
        ``plate`` is). The width-wise stress is ``ν σ``; the von Mises stress is
        ``σ √(1 − ν + ν²)``.

        Parameters
        ----------
        angle : float or array
            Flexure angle α (how far the joint has turned from straight) [rad];
            sign ignored.

        Returns
        -------
        float or array
            σ [Pa].
        """
        if isinstance(angle, numbers.Real) and not math.isfinite(angle):
            raise ParameterError("angle", angle, "must be finite", "a float [rad]")
        nu = self.poissons_ratio
        return (
            self.youngs_modulus
            * self.thickness
            * abs(angle)
            / (2.0 * (1.0 - nu * nu) * self.length)
        )

    def _need_yield_strain(self) -> float:
        if self.yield_strain is None:
            raise ParameterError(
                "yield_strain", None, "needed for the yield limit", "0 < eps_Y < 1 [-]"
            )
        return self.yield_strain

    @property
    def yield_radius(self) -> float:
        """Smallest bend radius before yield ρ_Y, eq. (2) [m]; needs ``yield_strain``."""
        return flexure_yield_radius(self.thickness, self.poissons_ratio, self._need_yield_strain())

    @property
    def max_angle(self) -> float:
        """Largest flexure angle before yield, ``α_Y = l / ρ_Y`` [rad]; needs ``yield_strain``."""
        return self.length / self.yield_radius
