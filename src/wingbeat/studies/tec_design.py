"""Design of the trailing-edge-control linkage (Choi's thesis, section 2.4, Fig. 2.8).

- :func:`optimise_tec` — minimise the mean linkage length ``(r1 + r2)/2`` over the
  actuator angles ``(θ1, θ2)`` with SLSQP, the gradients and Jacobians by JAX.
- :func:`tec_grid` — the objective, ``r1``, ``r2`` and every constraint's feasibility
  over a grid of ``(θ1, θ2)`` (the data of Fig. 2.8) and the best feasible grid point.
- :func:`free_play_map` — the amplified free play (larger arm × backlash band) and the
  wing-root twist play over the same grid.

The length constraint
---------------------
The thesis prints eq. (9) as ``r1 − r2 < 0.1 mm`` and motivates it as "a similar
intensified free play in each actuator", which is ``|r1 − r2| < 0.1 mm``. The one-sided
reading is inactive at its optimum (θ1 ≈ 35.3°, θ2 = 60°, r1 = 7.52 mm, r2 = 8.90 mm,
r1 − r2 = −1.4 mm) and does not reproduce Table 2.1; the two-sided one does (θ1 ≈ 31.9°,
θ2 = 60°: r1 = 8.21, r2 = 8.31, h1 = 17.65, h2 = 33.35, h3 = 5.40 mm against the
printed 8.2, 8.3, 17.6, 33.3, 5.4 mm), so the two-sided reading is the default
(``two_sided=True``). SLSQP gets it as two smooth inequalities,
``d − (r1 − r2) >= 0`` and ``d + (r1 − r2) >= 0``.

All inputs and results are SI (m, rad); the thesis values are the module constants.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr
from scipy.optimize import minimize

from wingbeat.errors import ParameterError
from wingbeat.mechanisms.tec_linkage import TECLinkage

__all__ = [
    "BACKLASH",
    "CONSTRAINTS",
    "DESIGN_TWIST",
    "MAX_LENGTH_DIFFERENCE",
    "SHAFT_LENGTH",
    "SHAFT_SPACING",
    "THETA_GRID",
    "TURNING_LIMIT",
    "FreePlayMap",
    "TECGrid",
    "TECOptimum",
    "free_play_map",
    "optimise_tec",
    "tec_grid",
]

#: main wing shaft length r3 [m] (thesis: 25 mm)
SHAFT_LENGTH = 25e-3
#: design wing twist θ3 [rad] (thesis: 10°, after Phan et al.)
DESIGN_TWIST = np.radians(10.0)
#: actuator turning limit [rad] (thesis: ±60°)
TURNING_LIMIT = np.radians(60.0)
#: largest |r1 − r2| [m] (thesis eq. (9): 0.1 mm)
MAX_LENGTH_DIFFERENCE = 0.1e-3
#: distance between the main shafts [m] (thesis: 15 mm)
SHAFT_SPACING = 15e-3
#: half-width of the servo gearbox backlash [rad] (thesis: ±3°)
BACKLASH = np.radians(3.0)
#: default grid axis of :func:`tec_grid` [rad]: 1° to 80° in steps of 0.25°
THETA_GRID = np.radians(np.linspace(1.0, 80.0, 317))
THETA_GRID.setflags(write=False)
#: the inequalities of :attr:`TECOptimum.constraints` (each >= 0 when met)
CONSTRAINTS = {
    "upper_length_margin": "d - (r1 - r2)",
    "lower_length_margin": "d + (r1 - r2)",
    "theta1_margin": "turning limit - theta1",
    "theta2_margin": "turning limit - theta2",
}


def _check(key, value, problem, allowed, ok) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = np.nan
    if not (np.isfinite(v) and ok(v)):
        raise ParameterError(key, value, problem, allowed)
    return v


def _check_design(shaft_length, design_twist, turning_limit, max_length_difference):
    r3 = _check("shaft_length", shaft_length, "must be a finite length > 0", "a length > 0 m",
                lambda v: v > 0)  # fmt: skip
    t3 = _check("design_twist", design_twist, "must be a finite twist between 0 and 90 deg",
                "0 < design_twist < pi/2 rad", lambda v: 0 < v < np.pi / 2)  # fmt: skip
    lim = _check("turning_limit", turning_limit, "must be a finite angle",
                 "0 < turning_limit <= pi/2 rad", lambda v: 0 < v <= np.pi / 2)  # fmt: skip
    d = _check("max_length_difference", max_length_difference, "must be a finite length > 0",
               "a length > 0 m", lambda v: v > 0)  # fmt: skip
    return r3, t3, lim, d


def _grid_axis(key, values, limit_hi=np.pi / 2) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    if a.ndim != 1 or a.size < 2 or not np.all(np.isfinite(a)) or np.any(np.diff(a) <= 0):
        raise ParameterError(key, values, "must be an increasing 1-D array of >= 2 angles",
                             "finite angles in (0, pi/2) rad, increasing")  # fmt: skip
    if a[0] <= 0 or a[-1] >= limit_hi:
        raise ParameterError(key, values, "has angles outside eqs. (1)-(8)'s range",
                             "angles in (0, pi/2) rad")  # fmt: skip
    return a


# ----------------------------------------------------------------------------------------
# SLSQP with JAX derivatives
# ----------------------------------------------------------------------------------------
def _linkage(x, r3, t3):
    return TECLinkage(r3, t3, x[0], x[1])


@jax.jit
def _mean_length(x, r3, t3):
    return _linkage(x, r3, t3).mean_length


@jax.jit
def _difference(x, r3, t3):
    return _linkage(x, r3, t3).length_difference


_mean_length_grad = jax.jit(jax.grad(_mean_length))
_difference_grad = jax.jit(jax.grad(_difference))


@dataclass(frozen=True)
class TECOptimum:
    """The linkage of least mean length (result of :func:`optimise_tec`).

    Attributes
    ----------
    theta1, theta2 : float
        Optimal rolling and pitching-yawing actuator angles [rad].
    linkage : TECLinkage
        The linkage at the optimum.
    objective : float
        Mean linkage length ``(r1 + r2)/2`` [m].
    length_difference : float
        ``r1 − r2`` [m].
    constraints : dict[str, float]
        Inequality values, each >= 0 when met (:data:`CONSTRAINTS` gives the formulas):
        ``upper_length_margin = d − (r1 − r2)`` and ``lower_length_margin =
        d + (r1 − r2)`` [m] (the second constrains only when ``two_sided``),
        ``theta1_margin = limit − θ1`` and ``theta2_margin = limit − θ2`` [rad].
    success : bool
        SLSQP converged, every constraint is met (to 1e-9 of the shaft length) and the
        linkage assembles (:meth:`TECLinkage.check_assembly`).
    message : str
        SLSQP's message, and the reason if ``success`` is False for another cause.
    iterations : int
        SLSQP iterations.
    two_sided : bool
        Whether the length constraint was ``|r1 − r2| < d`` (True) or the thesis's
        printed ``r1 − r2 < d``.
    max_length_difference, turning_limit : float
        The constraint bounds ``d`` [m] and the turning limit [rad].
    """

    theta1: float
    theta2: float
    linkage: TECLinkage
    objective: float
    length_difference: float
    constraints: dict[str, float]
    success: bool
    message: str
    iterations: int
    two_sided: bool
    max_length_difference: float
    turning_limit: float

    def to_xarray(self) -> xr.Dataset:
        """The optimum's dimensions as scalar variables (SI, ``units`` attributes)."""
        d = self.linkage.dimensions()
        units = {k: "rad" for k in ("design_twist", "theta1", "theta2", "theta4")}
        data = {k: ((), v, {"units": units.get(k, "m")}) for k, v in d.items()}
        for name, v in self.constraints.items():
            unit = "rad" if name.startswith("theta") else "m"
            data[name] = ((), v, {"units": unit, "long_name": CONSTRAINTS[name]})
        attrs = {
            "success": int(self.success),
            "message": self.message,
            "iterations": self.iterations,
            "length_constraint": "|r1 - r2| < d" if self.two_sided else "r1 - r2 < d",
            "max_length_difference_m": self.max_length_difference,
            "turning_limit_rad": self.turning_limit,
            "objective": "mean linkage length (r1 + r2)/2",
        }
        return xr.Dataset(data, attrs=attrs)


def optimise_tec(
    shaft_length: float = SHAFT_LENGTH,
    design_twist: float = DESIGN_TWIST,
    turning_limit: float = TURNING_LIMIT,
    max_length_difference: float = MAX_LENGTH_DIFFERENCE,
    theta_start: tuple[float, float] = (np.radians(45.0), np.radians(45.0)),
    *,
    two_sided: bool = True,
    theta_min: float = np.radians(1.0),
    shaft_spacing: float = SHAFT_SPACING,
    ftol: float = 1e-14,
    maxiter: int = 200,
) -> TECOptimum:
    """Minimise the mean linkage length ``(r1 + r2)/2`` over ``(θ1, θ2)`` (SLSQP).

    Subject to ``|r1 − r2| <= d`` (``two_sided``; else the thesis's printed
    ``r1 − r2 <= d``, see the module docstring) and ``θ_min <= θ1, θ2 <= limit``
    (bounds). The objective's gradient and the constraints' Jacobians come from
    ``jax.grad``; lengths are divided by ``shaft_length`` inside SLSQP so that its
    tolerance is relative.

    Parameters
    ----------
    shaft_length : float
        Main shaft length ``r3`` [m].
    design_twist : float
        Design wing twist ``θ3`` [rad].
    turning_limit : float
        Actuator turning limit [rad], in (0, π/2].
    max_length_difference : float
        ``d`` [m], > 0.
    theta_start : (float, float)
        Starting ``(θ1, θ2)`` [rad].
    two_sided : bool
        ``|r1 − r2| <= d`` (True) or ``r1 − r2 <= d``.
    theta_min : float
        Lower bound on both angles [rad], in (0, turning_limit).
    shaft_spacing : float
        Main-shaft spacing recorded on the linkage [m].
    ftol, maxiter : float, int
        SLSQP's tolerance on the scaled objective [-] and iteration limit.

    Returns
    -------
    TECOptimum
    """
    r3, t3, lim, d = _check_design(shaft_length, design_twist, turning_limit, max_length_difference)
    lo = _check("theta_min", theta_min, "must be a finite angle below the turning limit",
                f"0 < theta_min < {lim:.6g} rad", lambda v: 0 < v < lim)  # fmt: skip
    try:
        x0 = np.asarray(theta_start, dtype=float)
    except (TypeError, ValueError):
        x0 = np.full(2, np.nan)
    if x0.shape != (2,) or not np.all(np.isfinite(x0)):
        raise ParameterError("theta_start", theta_start, "must be two finite angles",
                             "(theta1, theta2) in rad")  # fmt: skip
    x0 = np.clip(x0, lo, lim)
    args = (r3, t3)

    def fun(x):
        return float(_mean_length(x, *args)) / r3

    def jac(x):
        return np.asarray(_mean_length_grad(x, *args)) / r3

    def diff(x):
        return float(_difference(x, *args)) / r3

    def diff_jac(x):
        return np.asarray(_difference_grad(x, *args)) / r3

    cons = [{"type": "ineq", "fun": lambda x: d / r3 - diff(x), "jac": lambda x: -diff_jac(x)}]
    if two_sided:
        cons.append({"type": "ineq", "fun": lambda x: d / r3 + diff(x), "jac": diff_jac})
    res = minimize(fun, x0, jac=jac, method="SLSQP", bounds=[(lo, lim)] * 2, constraints=cons,
                   options={"ftol": ftol, "maxiter": int(maxiter)})  # fmt: skip
    x = np.clip(res.x, lo, lim)
    link = TECLinkage(r3, t3, float(x[0]), float(x[1]), shaft_spacing)
    delta = float(link.length_difference)
    constraints = {
        "upper_length_margin": d - delta,
        "lower_length_margin": d + delta,
        "theta1_margin": lim - float(x[0]),
        "theta2_margin": lim - float(x[1]),
    }
    active = [v for k, v in constraints.items() if two_sided or k != "lower_length_margin"]
    success, message = bool(res.success), str(res.message)
    if success and min(active) < -1e-9 * r3:
        success, message = False, f"{message}; a constraint is violated: {constraints}"
    if success:
        try:
            link.check_assembly(lim, key="optimum")
        except ValueError as err:
            success, message = False, f"{message}; {err}"
    return TECOptimum(
        theta1=float(x[0]),
        theta2=float(x[1]),
        linkage=link,
        objective=float(link.mean_length),
        length_difference=delta,
        constraints=constraints,
        success=success,
        message=message,
        iterations=int(res.nit),
        two_sided=bool(two_sided),
        max_length_difference=d,
        turning_limit=lim,
    )


# ----------------------------------------------------------------------------------------
# Fig. 2.8: the objective and constraints over (θ1, θ2)
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TECGrid:
    """Mean linkage length and constraints over a grid of ``(θ1, θ2)`` (Fig. 2.8).

    Attributes
    ----------
    theta1, theta2 : np.ndarray, shapes (n1,), (n2,)
        Grid axes [rad]; the 2-D arrays below are indexed ``[i1, i2]``.
    shaft_length, design_twist, turning_limit, max_length_difference : float
        ``r3`` [m], ``θ3`` [rad], the turning limit [rad] and ``d`` [m].
    mean_length, r1, r2, h1, h2, h3 : np.ndarray, shape (n1, n2)
        Objective ``(r1 + r2)/2`` and the linkage dimensions [m].
    upper_ok, lower_ok : np.ndarray of bool
        ``r1 − r2 < d`` (eq. (9) as printed) and ``r2 − r1 < d``.
    theta1_ok, theta2_ok : np.ndarray of bool
        ``θ1 <= limit`` and ``θ2 <= limit`` (eqs. (10), (11)).
    assembles : np.ndarray of bool
        Every length finite and > 0 (``h1 <= 0`` where ``θ1 <= θ3``).
    feasible : np.ndarray of bool
        All of the above (the two-sided reading ``|r1 − r2| < d``).
    best_index : tuple[int, int] or None
        Grid point of least mean length among the feasible ones.
    """

    theta1: np.ndarray
    theta2: np.ndarray
    shaft_length: float
    design_twist: float
    turning_limit: float
    max_length_difference: float
    mean_length: np.ndarray
    r1: np.ndarray
    r2: np.ndarray
    h1: np.ndarray
    h2: np.ndarray
    h3: np.ndarray
    upper_ok: np.ndarray
    lower_ok: np.ndarray
    theta1_ok: np.ndarray
    theta2_ok: np.ndarray
    assembles: np.ndarray
    feasible: np.ndarray
    best_index: tuple[int, int] | None = field(default=None)

    def best_point(self, mask=None) -> tuple[int, int] | None:
        """Index of the least mean length where ``mask`` (default :attr:`feasible`) holds,
        or None if it holds nowhere."""
        m = self.feasible if mask is None else np.asarray(mask, dtype=bool)
        if not m.any():
            return None
        i = np.unravel_index(np.argmin(np.where(m, self.mean_length, np.inf)), m.shape)
        return int(i[0]), int(i[1])

    @property
    def best_theta(self) -> tuple[float, float]:
        """``(θ1, θ2)`` of :attr:`best_index` [rad] (NaN if no point is feasible)."""
        if self.best_index is None:
            return (np.nan, np.nan)
        i, j = self.best_index
        return float(self.theta1[i]), float(self.theta2[j])

    @property
    def best_mean_length(self) -> float:
        """Mean length at :attr:`best_index` [m] (NaN if no point is feasible)."""
        if self.best_index is None:
            return np.nan
        return float(self.mean_length[self.best_index])

    def to_xarray(self) -> xr.Dataset:
        dims = ("theta1", "theta2")
        m = {"units": "m"}
        data = {
            "mean_length": (dims, self.mean_length, {**m, "long_name": "(r1 + r2)/2"}),
            "r1": (dims, self.r1, m),
            "r2": (dims, self.r2, m),
            "h1": (dims, self.h1, m),
            "h2": (dims, self.h2, m),
            "h3": (dims, self.h3, m),
            "upper_ok": (dims, self.upper_ok, {"long_name": "r1 - r2 < d"}),
            "lower_ok": (dims, self.lower_ok, {"long_name": "r2 - r1 < d"}),
            "theta1_ok": (dims, self.theta1_ok, {"long_name": "theta1 <= turning limit"}),
            "theta2_ok": (dims, self.theta2_ok, {"long_name": "theta2 <= turning limit"}),
            "assembles": (dims, self.assembles, {"long_name": "all lengths finite and > 0"}),
            "feasible": (dims, self.feasible, {"long_name": "all constraints met"}),
        }
        t1, t2 = self.best_theta
        attrs = {
            "shaft_length_m": self.shaft_length,
            "design_twist_rad": self.design_twist,
            "turning_limit_rad": self.turning_limit,
            "max_length_difference_m": self.max_length_difference,
            "best_theta1_rad": t1,
            "best_theta2_rad": t2,
            "best_mean_length_m": self.best_mean_length,
        }
        coords = {
            "theta1": ("theta1", self.theta1, {"units": "rad"}),
            "theta2": ("theta2", self.theta2, {"units": "rad"}),
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)


def _grid_linkage(r3, t3, theta1, theta2) -> TECLinkage:
    return TECLinkage(r3, t3, jnp.asarray(theta1)[:, None], jnp.asarray(theta2)[None, :])


def tec_grid(
    shaft_length: float = SHAFT_LENGTH,
    design_twist: float = DESIGN_TWIST,
    theta1_grid=THETA_GRID,
    theta2_grid=THETA_GRID,
    turning_limit: float = TURNING_LIMIT,
    max_length_difference: float = MAX_LENGTH_DIFFERENCE,
) -> TECGrid:
    """Objective, dimensions and constraint masks over ``θ1 × θ2`` (Fig. 2.8's data).

    Parameters
    ----------
    shaft_length : float
        ``r3`` [m].
    design_twist : float
        ``θ3`` [rad].
    theta1_grid, theta2_grid : array_like
        Increasing grid axes [rad], inside (0, π/2).
    turning_limit : float
        Actuator turning limit [rad].
    max_length_difference : float
        ``d`` [m].

    Returns
    -------
    TECGrid
    """
    r3, t3, lim, d = _check_design(shaft_length, design_twist, turning_limit, max_length_difference)
    t1 = _grid_axis("theta1_grid", theta1_grid)
    t2 = _grid_axis("theta2_grid", theta2_grid)
    link = _grid_linkage(r3, t3, t1, t2)
    arr = {k: np.asarray(getattr(link, k)) for k in ("r1", "r2", "l1", "l2", "h1", "h2", "h3")}
    shape = (t1.size, t2.size)
    arr = {k: np.broadcast_to(v, shape).copy() for k, v in arr.items()}
    delta = arr["r1"] - arr["r2"]
    upper, lower = delta < d, -delta < d
    ok1 = np.broadcast_to((t1 <= lim)[:, None], shape).copy()
    ok2 = np.broadcast_to((t2 <= lim)[None, :], shape).copy()
    assembles = np.all([np.isfinite(v) & (v > 0) for v in arr.values()], axis=0)
    feasible = upper & lower & ok1 & ok2 & assembles
    grid = TECGrid(
        theta1=t1,
        theta2=t2,
        shaft_length=r3,
        design_twist=t3,
        turning_limit=lim,
        max_length_difference=d,
        mean_length=0.5 * (arr["r1"] + arr["r2"]),
        r1=arr["r1"],
        r2=arr["r2"],
        h1=arr["h1"],
        h2=arr["h2"],
        h3=arr["h3"],
        upper_ok=upper,
        lower_ok=lower,
        theta1_ok=ok1,
        theta2_ok=ok2,
        assembles=assembles,
        feasible=feasible,
    )
    return replace(grid, best_index=grid.best_point())


# ----------------------------------------------------------------------------------------
# free play over the design space
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FreePlayMap:
    """Actuator free play amplified by the linkage, over the ``(θ1, θ2)`` grid.

    Attributes
    ----------
    theta1, theta2 : np.ndarray
        Grid axes [rad] (those of the :class:`TECGrid`).
    backlash : float
        Half-width ``δ`` of the actuator backlash [rad].
    free_play : np.ndarray, shape (n1, n2)
        Arc at the larger arm's tip, ``max(r1, r2) · 2δ`` [m].
    free_play_roll, free_play_pitch_yaw : np.ndarray
        Arcs at the rolling (``r1 · 2δ``) and pitching-yawing (``r2 · 2δ``) arm tips [m].
    twist_play_roll, twist_play_pitch_yaw : np.ndarray
        Half-width of the wing-root twist band at the design twist for backlash on the
        rolling and pitching-yawing actuator [rad] (:meth:`TECLinkage.twist_free_play`).
    initial_free_play : float
        The initial design's arc, actuator directly on the main shaft: ``r3 · 2δ`` [m].
    initial_twist_play : float
        The initial design's twist half-width: ``δ`` [rad] (the shaft is the arm).
    feasible : np.ndarray of bool
        :attr:`TECGrid.feasible`.
    grid : TECGrid
        The designs the map is over (its constraints are drawn with the map).
    optimum_theta : tuple[float, float] or None
        ``(θ1, θ2)`` of the optimum passed to :func:`free_play_map` [rad], if any.
    optimum_free_play : float
        Its amplified free play ``max(r1, r2) · 2δ`` [m] (NaN without an optimum).
    optimum_twist_play_roll, optimum_twist_play_pitch_yaw : float
        Its twist half-widths [rad] (NaN without an optimum).
    """

    theta1: np.ndarray
    theta2: np.ndarray
    backlash: float
    free_play: np.ndarray
    free_play_roll: np.ndarray
    free_play_pitch_yaw: np.ndarray
    twist_play_roll: np.ndarray
    twist_play_pitch_yaw: np.ndarray
    initial_free_play: float
    initial_twist_play: float
    feasible: np.ndarray
    grid: TECGrid
    optimum_theta: tuple[float, float] | None = None
    optimum_free_play: float = np.nan
    optimum_twist_play_roll: float = np.nan
    optimum_twist_play_pitch_yaw: float = np.nan

    def to_xarray(self) -> xr.Dataset:
        dims = ("theta1", "theta2")
        data = {
            "free_play": (dims, self.free_play, {"units": "m", "long_name": "max(r1, r2) 2 delta"}),
            "free_play_roll": (dims, self.free_play_roll, {"units": "m"}),
            "free_play_pitch_yaw": (dims, self.free_play_pitch_yaw, {"units": "m"}),
            "twist_play_roll": (dims, self.twist_play_roll, {"units": "rad"}),
            "twist_play_pitch_yaw": (dims, self.twist_play_pitch_yaw, {"units": "rad"}),
            "feasible": (dims, self.feasible),
        }
        coords = {
            "theta1": ("theta1", self.theta1, {"units": "rad"}),
            "theta2": ("theta2", self.theta2, {"units": "rad"}),
        }
        attrs = {
            "backlash_rad": self.backlash,
            "initial_free_play_m": self.initial_free_play,
            "initial_twist_play_rad": self.initial_twist_play,
            "optimum_free_play_m": self.optimum_free_play,
            "optimum_twist_play_roll_rad": self.optimum_twist_play_roll,
            "optimum_twist_play_pitch_yaw_rad": self.optimum_twist_play_pitch_yaw,
        }
        if self.optimum_theta is not None:
            attrs["optimum_theta1_rad"], attrs["optimum_theta2_rad"] = self.optimum_theta
        return xr.Dataset(data, coords=coords, attrs=attrs)


def free_play_map(
    grid: TECGrid, backlash: float = BACKLASH, optimum: TECOptimum | None = None
) -> FreePlayMap:
    """Amplified free play and wing-root twist play over a :class:`TECGrid`'s designs.

    Parameters
    ----------
    grid : TECGrid
        The designs (:func:`tec_grid`).
    backlash : float
        Half-width ``δ`` of the actuator backlash [rad], >= 0 (±3° in the thesis).
    optimum : TECOptimum or None
        If given, its free play is recorded too (for the figure's marker).

    Returns
    -------
    FreePlayMap
    """
    b = _check("backlash", backlash, "must be a finite angle >= 0", "0 <= backlash < pi/2 rad",
               lambda v: 0 <= v < np.pi / 2)  # fmt: skip
    link = _grid_linkage(grid.shaft_length, grid.design_twist, grid.theta1, grid.theta2)
    shape = grid.mean_length.shape

    def a(x):
        return np.broadcast_to(np.asarray(x), shape).copy()

    extra = {}
    if optimum is not None:
        opt = optimum.linkage
        extra = {
            "optimum_theta": (optimum.theta1, optimum.theta2),
            "optimum_free_play": float(opt.free_play_at_root(b)),
            "optimum_twist_play_roll": float(opt.twist_free_play(b, arm="roll")),
            "optimum_twist_play_pitch_yaw": float(opt.twist_free_play(b, arm="pitch_yaw")),
        }
    return FreePlayMap(
        theta1=grid.theta1,
        theta2=grid.theta2,
        backlash=b,
        free_play=a(link.free_play_at_root(b)),
        free_play_roll=a(link.free_play_arc(b, link.r1)),
        free_play_pitch_yaw=a(link.free_play_arc(b, link.r2)),
        twist_play_roll=a(link.twist_free_play(b, arm="roll")),
        twist_play_pitch_yaw=a(link.twist_free_play(b, arm="pitch_yaw")),
        initial_free_play=float(TECLinkage.free_play_arc(b, grid.shaft_length)),
        initial_twist_play=b,
        feasible=grid.feasible,
        grid=grid,
        **extra,
    )
