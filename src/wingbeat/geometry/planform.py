"""Wing planforms: chord distributions, blade-element integrals and thin-plate mass properties.

Wing frame W
------------
Origin on the flapping (stroke) axis at the wing's root line. ``x_W`` runs along the
span, from the axis toward the tip; ``y_W`` is chordwise, from the leading-edge/hinge
line toward the trailing edge; ``z_W = x_W × y_W`` is normal to the wing plane. The
radial coordinate ``r = x_W`` is measured from the flapping axis. A wing occupies
``r`` in ``[root_offset, root_offset + span]``; ``R = root_offset + span`` is the tip
radius. Leading and trailing edges are the ``y_W`` coordinates of the outline at ``r``,
so ``chord(r) = trailing_edge(r) - leading_edge(r)``.

All lengths are in [m], areas in [m²], masses in [kg].
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from wingbeat.errors import ParameterError, WingbeatError

__all__ = ["BetaChord", "MassProperties", "Planform", "Polygon", "Rectangular"]


def _positive(key: str, value: float, allow_zero: bool = False) -> float:
    """Return ``value`` as a float, or raise :class:`DesignError` unless finite and > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ParameterError(key, value, f"must be finite and {bound}", f"a value {bound}")
    return v


def _is_whole(x: float) -> bool:
    return float(x).is_integer()


def _leggauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on [-1, 1], validating ``n``."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ParameterError("n", n, "must be an integer >= 1")
    return np.polynomial.legendre.leggauss(int(n))


class Planform(ABC):
    """Abstract wing planform in the wing frame W (see module docstring).

    Subclasses provide ``span`` [m], ``root_offset`` [m] (distance from the flapping
    axis to the wing root), the edges and the radii where the outline is not smooth.
    """

    span: float
    root_offset: float

    @property
    def tip_radius(self) -> float:
        """Tip radius ``R = root_offset + span`` measured from the flapping axis [m]."""
        return self.root_offset + self.span

    @abstractmethod
    def leading_edge(self, r):
        """``y_W`` of the leading edge at radius ``r`` [m]; 0 outside the wing.

        Parameters
        ----------
        r : array_like
            Radius from the flapping axis [m].
        """

    @abstractmethod
    def trailing_edge(self, r):
        """``y_W`` of the trailing edge at radius ``r`` [m]; 0 outside the wing.

        Parameters
        ----------
        r : array_like
            Radius from the flapping axis [m].
        """

    def _breaks(self) -> np.ndarray:
        """Radii bounding the smooth pieces of the outline [m]."""
        return np.array([self.root_offset, self.tip_radius])

    def _inside(self, r) -> tuple[np.ndarray, np.ndarray]:
        r = np.asarray(r, dtype=float)
        return r, (r >= self.root_offset) & (r <= self.tip_radius)

    def chord(self, r):
        """Local chord ``c(r) = trailing_edge(r) - leading_edge(r)`` [m]; 0 outside.

        Parameters
        ----------
        r : array_like
            Radius from the flapping axis [m].
        """
        return self.trailing_edge(r) - self.leading_edge(r)

    def span_nodes(self, n: int = 16) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gauss–Legendre quadrature over the span: ``∫ g(r) dr ≈ Σ w_i g(r_i)``.

        ``n`` nodes are placed on every smooth piece of the outline (for a polygon, on
        every interval between consecutive vertex x-coordinates), so piecewise
        polynomial integrands of degree <= 2n - 1 are integrated exactly.

        Parameters
        ----------
        n : int
            Nodes per smooth piece [-], >= 1.

        Returns
        -------
        r : ndarray
            Node radii from the flapping axis [m].
        c : ndarray
            Chord at each node [m].
        w : ndarray
            Quadrature weights [m]; they sum to ``span``.
        """
        x, wx = _leggauss(n)
        b = self._breaks()
        half, mid = 0.5 * np.diff(b)[:, None], 0.5 * (b[1:] + b[:-1])[:, None]
        r = (mid + half * x).ravel()
        w = (half * wx).ravel()
        return r, self.chord(r), w

    def chord_moment(self, p: float, q: float) -> float:
        """Blade-element integral ``∫ c(r)^p r^q dr`` over the wing [m^(p+q+1)].

        Exact (Gauss–Legendre per piece) for integer ``p, q``; adaptive quadrature
        (``scipy.integrate.quad`` per piece) otherwise.

        Parameters
        ----------
        p : float
            Chord exponent [-], >= 0.
        q : float
            Radius exponent [-], >= 0; ``r`` is measured from the flapping axis.
        """
        p, q = _positive("p", p, allow_zero=True), _positive("q", q, allow_zero=True)
        if _is_whole(p) and _is_whole(q):
            r, c, w = self.span_nodes(int(p + q) // 2 + 2)
            return float(np.sum(w * c**p * r**q))
        from scipy import integrate  # scipy is imported where it is used: 0.4 s at import

        b = self._breaks()
        f = lambda r: self.chord(r) ** p * r**q  # noqa: E731
        opts = dict(epsabs=0.0, epsrel=1e-13, limit=200)
        return float(sum(integrate.quad(f, lo, hi, **opts)[0] for lo, hi in pairwise(b)))

    def _area_moment(self, m: int, k: int) -> float:
        """``∫∫ x^m y^k dA`` over the planform [m^(m+k+2)] (analytic in y, nodes in x)."""
        r, _, w = self.span_nodes((m + k + 1) // 2 + 2)
        le, te = self.leading_edge(r), self.trailing_edge(r)
        return float(np.sum(w * r**m * (te ** (k + 1) - le ** (k + 1)) / (k + 1)))

    def area(self) -> float:
        """Planform area ``S`` of one wing [m²]."""
        return self.chord_moment(1, 0)

    def mean_chord(self) -> float:
        """Mean geometric chord ``S / span`` [m]."""
        return self.area() / self.span

    def aspect_ratio(self) -> float:
        """Aspect ratio of one wing, ``span² / S`` [-]."""
        return self.span**2 / self.area()

    def radius_of_moment(self, k: float) -> float:
        """Ellington's non-dimensional radius ``r̂_k = (∫ c r^k dr / (S R^k))^(1/k)`` [-].

        ``r`` is measured from the flapping axis and ``R`` is the tip radius, so this
        differs from moments about the wing root when ``root_offset > 0``.

        Parameters
        ----------
        k : float
            Order of the moment [-], > 0.
        """
        k = _positive("k", k)
        return (self.chord_moment(1, k) / (self.area() * self.tip_radius**k)) ** (1 / k)

    def mass_properties(
        self, areal_density: float | None = None, mass: float | None = None, thickness: float = 0.0
    ) -> MassProperties:
        """Mass properties of a uniform thin plate with this outline, in W about the origin.

        Parameters
        ----------
        areal_density : float, optional
            Mass per unit planform area [kg/m²]. Give exactly one of this and ``mass``.
        mass : float, optional
            Total mass, distributed uniformly over the area [kg].
        thickness : float
            Plate thickness [m], >= 0; adds ``m t²/12`` to ``I_xx`` and ``I_yy``.

        Returns
        -------
        MassProperties
        """
        if (areal_density is None) == (mass is None):
            raise ParameterError(
                "areal_density", areal_density, "give exactly one of areal_density and mass"
            )
        t = _positive("thickness", thickness, allow_zero=True)
        s = self.area()
        if mass is None:
            rho = _positive("areal_density", areal_density)
        else:
            rho = _positive("mass", mass) / s
        sx, sy = self._area_moment(1, 0), self._area_moment(0, 1)
        sxx, syy, sxy = self._area_moment(2, 0), self._area_moment(0, 2), self._area_moment(1, 1)
        m = rho * s
        tz = m * t**2 / 12.0
        inertia = np.array(
            [
                [rho * syy + tz, -rho * sxy, 0.0],
                [-rho * sxy, rho * sxx + tz, 0.0],
                [0.0, 0.0, rho * (sxx + syy)],
            ]
        )
        return MassProperties(m, np.array([sx / s, sy / s, 0.0]), inertia)


@dataclass(frozen=True, init=False)
class Rectangular(Planform):
    """Rectangular wing of constant chord.

    Parameters
    ----------
    span : float
        Wing length from root to tip [m].
    chord : float
        Chord [m]; stored as ``chord_length`` (``chord(r)`` is the chord function).
    root_offset : float
        Distance from the flapping axis to the wing root [m], >= 0.
    leading_edge_offset : float
        ``y_W`` of the leading edge [m]. The hinge line is ``y_W = 0``: a positive
        offset puts the hinge ahead of the leading edge, a negative one behind it.
    """

    span: float
    chord_length: float
    root_offset: float
    leading_edge_offset: float

    def __init__(self, span, chord, root_offset=0.0, leading_edge_offset=0.0):
        le = float(leading_edge_offset)
        if not math.isfinite(le):
            raise ParameterError("leading_edge_offset", leading_edge_offset, "must be finite")
        object.__setattr__(self, "span", _positive("span", span))
        object.__setattr__(self, "chord_length", _positive("chord", chord))
        object.__setattr__(self, "root_offset", _positive("root_offset", root_offset, True))
        object.__setattr__(self, "leading_edge_offset", le)

    def leading_edge(self, r):
        r, inside = self._inside(r)
        return np.where(inside, self.leading_edge_offset, 0.0)

    def trailing_edge(self, r):
        r, inside = self._inside(r)
        return np.where(inside, self.leading_edge_offset + self.chord_length, 0.0)


def _orient(a, b, c) -> float:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _on_segment(a, b, c) -> bool:
    """Whether collinear point ``c`` lies on the closed segment ``a b``."""
    return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])


def _segments_touch(a, b, c, d) -> bool:
    """Whether the closed segments ``a b`` and ``c d`` share at least one point."""
    o1, o2, o3, o4 = _orient(a, b, c), _orient(a, b, d), _orient(c, d, a), _orient(c, d, b)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True
    return any(
        o == 0 and _on_segment(s, e, pt)
        for o, s, e, pt in ((o1, a, b, c), (o2, a, b, d), (o3, c, d, a), (o4, c, d, b))
    )


@dataclass(frozen=True, eq=False)
class Polygon(Planform):
    """Polygonal wing outline.

    The outline must be simple and x-monotone: every line ``x_W = const`` crosses it at
    most twice (all convex outlines qualify). The chord at ``r`` is the length of the
    intersection of the line ``x_W = r`` with the polygon.

    Parameters
    ----------
    vertices : array_like, shape (N, 2)
        ``(x_W, y_W)`` outline points [m], either orientation, N >= 3; a repeated
        closing vertex is dropped. ``root_offset`` and ``span`` follow from min/max x.
    """

    vertices: np.ndarray
    span: float = field(init=False)
    root_offset: float = field(init=False)
    _chains: tuple = field(init=False, repr=False)

    def __post_init__(self):
        v = np.array(self.vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
            raise ParameterError("vertices", v.shape, "must be an (N, 2) array", "N >= 3 points")
        if not np.all(np.isfinite(v)):
            raise ParameterError("vertices", v.tolist(), "must all be finite")
        v = v[np.any(v != np.roll(v, -1, axis=0), axis=1)]  # drop repeated consecutive points
        n, x, y = len(v), v[:, 0], v[:, 1]
        if n < 3:
            raise ParameterError("vertices", n, "too few distinct points", "N >= 3 points")
        for i in range(n):
            a, b, c = v[i], v[(i + 1) % n], v[(i + 2) % n]
            if _orient(a, b, c) == 0 and np.dot(a - b, c - b) > 0:
                raise ParameterError(
                    "vertices", f"edges {i} and {(i + 1) % n}", "outline folds back"
                )
            for j in range(i + 2, n):
                if (j + 1) % n != i and _segments_touch(a, b, v[j], v[(j + 1) % n]):
                    raise ParameterError(
                        "vertices", f"edges {i} and {j}", "outline is self-intersecting"
                    )
        extent = max(np.ptp(x), np.ptp(y))
        if abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) <= 1e-12 * extent**2:
            raise ParameterError("vertices", v.tolist(), "outline has zero area")
        s = np.sign(np.diff(np.append(x, x[0])))
        s = s[s != 0]
        if np.count_nonzero(s != np.roll(s, 1)) > 2:
            raise ParameterError(
                "vertices",
                v.tolist(),
                "outline is not x-monotone (a line x = const crosses it more than twice)",
                "only x-monotone outlines are supported: each line x = const crosses the "
                "outline at most twice",
            )
        if x.min() < 0:
            raise ParameterError("vertices", float(x.min()), "min x (root_offset) must be >= 0")
        chains = []
        for step in (1, -1):  # walk from the root to the tip both ways round
            i = int(np.argmin(x))
            while x[(i + step) % n] == x[i]:
                i = (i + step) % n
            idx = [i]
            while x[idx[-1]] != x.max():
                idx.append((idx[-1] + step) % n)
            chains.append((x[idx], y[idx]))
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "root_offset", float(x.min()))
        object.__setattr__(self, "span", float(np.ptp(x)))
        object.__setattr__(self, "_chains", tuple(chains))

    def _breaks(self) -> np.ndarray:
        return np.unique(self.vertices[:, 0])

    def _edges(self, r):
        r, inside = self._inside(r)
        ya, yb = (np.interp(r, cx, cy) for cx, cy in self._chains)
        return np.where(inside, np.minimum(ya, yb), 0.0), np.where(inside, np.maximum(ya, yb), 0.0)

    def leading_edge(self, r):
        return self._edges(r)[0]

    def trailing_edge(self, r):
        return self._edges(r)[1]


@dataclass(frozen=True, init=False)
class BetaChord(Planform):
    """Ellington (1984) beta-distribution chord profile with a straight leading edge.

    ``c(r̂) = c̄ r̂^(p-1) (1-r̂)^(q-1) / B(p, q)`` with ``r̂ = (r - root_offset)/span``,
    ``ν = r̂1 (1 - r̂1)/(r̂2² - r̂1²) - 1``, ``p = r̂1 ν`` and ``q = (1 - r̂1) ν``. The
    leading edge is ``y_W = 0``.

    ``r1_hat`` and ``r2_hat`` are the radii of the first and second moments of area of
    the profile *about the wing root* (``r̂`` measured from the root, normalised by the
    span). :meth:`radius_of_moment` measures ``r`` from the flapping axis and normalises
    by the tip radius, so the two agree only when ``root_offset == 0``.

    Parameters
    ----------
    span : float
        Wing length from root to tip [m].
    mean_chord : float
        Mean chord ``c̄ = S/span`` [m]; stored as ``mean_chord_length``.
    r1_hat : float
        Non-dimensional radius of the first moment about the root [-], in (0, 1).
    r2_hat : float, optional
        Non-dimensional radius of the second moment about the root [-], with
        ``r1_hat < r2_hat < sqrt(r1_hat)``; default Ellington's ``0.929 r1_hat^0.732``.
    root_offset : float
        Distance from the flapping axis to the wing root [m], >= 0.

    Notes
    -----
    For ``p < 1`` (or ``q < 1``) the chord is infinite at the root (tip) and
    ``chord_moment(p_c, q_r)`` exists only while ``p_c (p - 1) > -1``; it is evaluated
    with a Gauss–Jacobi rule that absorbs the endpoint singularities. ``span_nodes``
    uses Gauss–Legendre on a variable that clusters nodes at both ends; its error still
    decays only algebraically with ``n`` (about 2e-8 relative for ``Σ w c`` at n = 16
    with Ellington's default ``r2_hat``, slower for ``p`` or ``q`` near or below 1).
    """

    span: float
    mean_chord_length: float
    r1_hat: float
    r2_hat: float
    root_offset: float
    beta_p: float
    beta_q: float

    def __init__(self, span, mean_chord, r1_hat, r2_hat=None, root_offset=0.0):
        r1 = float(r1_hat)
        if not 0.0 < r1 < 1.0:
            raise ParameterError(
                "r1_hat", r1_hat, "must lie strictly between 0 and 1", "0 < r1 < 1"
            )
        r2 = 0.929 * r1**0.732 if r2_hat is None else float(r2_hat)
        if not (r1 < r2 and r2**2 < r1):
            raise ParameterError(
                "r2_hat", r2_hat, "incompatible with r1_hat", f"r1_hat < r2_hat < {r1**0.5:g}"
            )
        nu = r1 * (1 - r1) / (r2**2 - r1**2) - 1
        object.__setattr__(self, "span", _positive("span", span))
        object.__setattr__(self, "mean_chord_length", _positive("mean_chord", mean_chord))
        object.__setattr__(self, "r1_hat", r1)
        object.__setattr__(self, "r2_hat", r2)
        object.__setattr__(self, "root_offset", _positive("root_offset", root_offset, True))
        object.__setattr__(self, "beta_p", r1 * nu)
        object.__setattr__(self, "beta_q", (1 - r1) * nu)

    def leading_edge(self, r):
        return np.zeros_like(np.asarray(r, dtype=float))

    def trailing_edge(self, r):
        r, inside = self._inside(r)
        s = np.clip((r - self.root_offset) / self.span, 0.0, 1.0)
        from scipy import special

        p, q = self.beta_p, self.beta_q
        with np.errstate(divide="ignore"):
            log_c = special.xlogy(p - 1, s) + special.xlogy(q - 1, 1 - s) - special.betaln(p, q)
        return np.where(inside, self.mean_chord_length * np.exp(log_c), 0.0)

    def mean_chord(self) -> float:
        """Mean geometric chord ``c̄`` as given [m]."""
        return self.mean_chord_length

    def span_nodes(self, n: int = 16) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gauss–Legendre in ``t`` with ``r̂ = t²(3 - 2t)``: ``∫ g(r) dr ≈ Σ w_i g(r_i)``.

        The map clusters the nodes at both ends, where the beta chord is not smooth,
        which roughly doubles the algebraic convergence rate of ``Σ w c f``. Weights
        sum to ``span`` for ``n >= 2``; a polynomial in ``r`` of degree ``d`` is exact
        when ``3d + 2 <= 2n - 1``; ``n = 1`` gives the plain midpoint rule.

        Parameters
        ----------
        n : int
            Number of nodes [-], >= 1.

        Returns
        -------
        r, c, w : ndarray
            Node radii from the flapping axis [m], chords [m] and weights [m].
        """
        x, wx = _leggauss(n)
        if n == 1:
            return super().span_nodes(1)
        t = 0.5 * (1 + x)
        r = self.root_offset + self.span * t**2 * (3 - 2 * t)
        w = self.span * 0.5 * wx * 6 * t * (1 - t)
        return r, self.chord(r), w

    def chord_moment(self, p: float, q: float) -> float:
        """``∫ c(r)^p r^q dr`` over the wing by Gauss–Jacobi quadrature [m^(p+q+1)].

        Exact for ``root_offset == 0`` and for integer ``q``; raises
        :class:`WingbeatError` when the integral diverges at a singular end.

        Parameters
        ----------
        p : float
            Chord exponent [-], >= 0.
        q : float
            Radius exponent [-], >= 0; ``r`` is measured from the flapping axis.
        """
        p, q = _positive("p", p, allow_zero=True), _positive("q", q, allow_zero=True)
        a, b = p * (self.beta_p - 1), p * (self.beta_q - 1)  # exponents of r̂ and 1 - r̂
        if a <= -1 or b <= -1:
            raise WingbeatError(
                f"∫ c^{p:g} r^{q:g} dr diverges for this beta profile "
                f"(p = {self.beta_p:.4g}, q = {self.beta_q:.4g}: chord singular at an end)"
            )
        r0, s = self.root_offset, self.span
        if r0 == 0.0:  # r^q = s^q r̂^q joins the weight: exact
            a, n, poly = a + q, 2, lambda x: s**q
        else:
            n = int(q) // 2 + 2 if _is_whole(q) else 48
            poly = lambda x: (r0 + s * (1 + x) / 2) ** q  # noqa: E731
        from scipy import special

        x, w = special.roots_jacobi(n, b, a)  # weight (1 - x)^b (1 + x)^a on [-1, 1]
        log_c = math.log(self.mean_chord_length) - special.betaln(self.beta_p, self.beta_q)
        scale = s * math.exp(p * log_c - (a + b + 1) * math.log(2.0))
        return float(scale * np.sum(w * poly(x)))

    def _area_moment(self, m: int, k: int) -> float:
        return self.chord_moment(k + 1, m) / (k + 1)  # leading edge at y = 0


@dataclass(frozen=True, eq=False)
class MassProperties:
    """Rigid-body mass properties in frame W.

    Parameters
    ----------
    mass : float
        Mass [kg], > 0.
    center_W : ndarray, shape (3,)
        Centre of mass in W [m].
    inertia_W : ndarray, shape (3, 3)
        Inertia tensor about the W origin in W axes [kg m²]; off-diagonal terms are
        products of inertia with the standard sign, e.g. ``I_xy = -∫ x y dm``.
    """

    mass: float
    center_W: np.ndarray
    inertia_W: np.ndarray

    def __post_init__(self):
        c = np.array(self.center_W, dtype=float)
        i = np.array(self.inertia_W, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ParameterError("center_W", c.tolist(), "must be 3 finite numbers")
        if i.shape != (3, 3) or not np.all(np.isfinite(i)):
            raise ParameterError("inertia_W", i.tolist(), "must be a finite 3 x 3 matrix")
        if not np.allclose(i, i.T, rtol=1e-10, atol=1e-14 * np.abs(i).max()):
            raise ParameterError("inertia_W", i.tolist(), "must be symmetric")
        c.setflags(write=False)
        i.setflags(write=False)
        object.__setattr__(self, "mass", _positive("mass", self.mass))
        object.__setattr__(self, "center_W", c)
        object.__setattr__(self, "inertia_W", i)

    def about_axis(self, axis_W) -> float:
        """Moment of inertia about an axis through the W origin [kg m²].

        Parameters
        ----------
        axis_W : array_like, shape (3,)
            Axis direction in W [-]; normalised here.
        """
        n = np.asarray(axis_W, dtype=float)
        norm = float(np.linalg.norm(n)) if n.shape == (3,) else 0.0
        if not (math.isfinite(norm) and norm > 0):
            raise ParameterError("axis_W", axis_W, "must be a finite non-zero 3-vector")
        n = n / norm
        return float(n @ self.inertia_W @ n)

    def shifted(self, point_W) -> MassProperties:
        """Mass properties about ``point_W`` (parallel-axis theorem), axes parallel to W.

        Parameters
        ----------
        point_W : array_like, shape (3,)
            New reference point in W [m]. The returned ``center_W`` is relative to it.
        """
        p = np.asarray(point_W, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ParameterError("point_W", point_W, "must be 3 finite numbers")
        c, d = self.center_W, self.center_W - p
        eye = np.eye(3)
        delta = (d @ d - c @ c) * eye - (np.outer(d, d) - np.outer(c, c))
        return MassProperties(self.mass, d, self.inertia_W + self.mass * delta)
