"""Gradient-based design optimisation over a forced design's periodic steady state
(``wingbeat optimize``).

A problem file (TOML, checked by pydantic: unknown keys are errors) names a design, an
objective over cycle metrics, the design keys to vary with their bounds in design units,
and constraints on cycle metrics::

    [optimize]
    design = "drag-parity"            # a bundled case, or a design file (relative path:
                                      # relative to the problem file)
    method = "SLSQP"                  # or "trust-constr"
    max_iterations = 40
    tolerance = 1e-6                  # on the normalised objective
    require_stable = true             # the optimum's largest Floquet modulus must be < 1

    [objective]
    maximize = ["mean_lift_left", "mean_lift_right"]   # a sum of metrics (or minimize)
    per = ["mean_actuator_power"]                       # optional: divided by this sum

    [variables]
    "wings.rotation.hinge_stiffness" = { min = "2 uN*m/rad", max = "8 uN*m/rad" }

    [[constraints]]
    metric = "stroke_pp_left"         # or a list: their sum
    max = "120 deg"                   # or min; "start" = the value at the starting design

Every evaluation is the steady state of the design file with the variables written at
their keys (validated and built as ``wingbeat run`` builds it) and the exact Jacobian of
the metrics from :func:`wingbeat.studies.sensitivity.design_sensitivities` (implicit
function theorem, docs/models.md §31–32). The first evaluation compiles (minutes); every
later one reuses that program (seconds). scipy's SLSQP or trust-constr then works on the
variables scaled to [0, 1] by their bounds, the objective divided by its starting
magnitude and each constraint divided by its bound.

Stability is not a differentiable constraint: the derivative of the largest Floquet
modulus needs second derivatives of the flow, which are not implemented. The modulus is
computed at every evaluation (a by-product of the Newton solve), recorded in the path,
and with ``require_stable`` an optimum whose orbit is unstable is reported as a failure.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import xarray as xr
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from wingbeat.analysis.results import CONVERGED, Status
from wingbeat.errors import DesignError, WingbeatError
from wingbeat.problem_file import load_problem

__all__ = [
    "Optimization",
    "OptimizationProblem",
    "kkt_residual",
    "load_problem",
    "optimize",
    "prepare_optimization",
]


# ----------------------------------------------------------------------------------------
# the problem file
# ----------------------------------------------------------------------------------------
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _Options(_Strict):
    design: str = Field(min_length=1)
    method: Literal["SLSQP", "trust-constr"] = "SLSQP"
    max_iterations: int = Field(40, ge=1, le=1000)
    tolerance: float = Field(1e-6, gt=0.0, lt=1.0)
    require_stable: bool = True


def _names(v):
    return [v] if isinstance(v, str) else v


class _Objective(_Strict):
    maximize: list[str] | str | None = None
    minimize: list[str] | str | None = None
    per: list[str] | str = []

    @model_validator(mode="after")
    def _one_sense(self):
        if (self.maximize is None) == (self.minimize is None):
            raise ValueError("give exactly one of maximize or minimize (a metric or a list)")
        if not _names(self.maximize or self.minimize):
            raise ValueError("name at least one metric")
        return self


class _Bounds(_Strict):
    min: str | float
    max: str | float


class _Constraint(_Strict):
    metric: list[str] | str
    max: str | float | None = None
    min: str | float | None = None

    @model_validator(mode="after")
    def _one_side(self):
        if (self.max is None) == (self.min is None):
            raise ValueError("give exactly one of max or min")
        if not _names(self.metric):
            raise ValueError("name at least one metric")
        return self


class _ProblemFile(_Strict):
    optimize: _Options
    objective: _Objective
    variables: dict[str, _Bounds] = Field(min_length=1)
    constraints: list[_Constraint] = []


@dataclass(frozen=True)
class Constraint:
    """A checked constraint: the sum of ``metrics`` ≤ (``side`` "max") or ≥ ("min")
    ``bound`` [SI, ``unit``]; ``written`` is the bound as the problem file writes it and
    ``key`` where (``constraints[i].max``)."""

    key: str
    metrics: tuple[str, ...]
    side: str
    bound: float
    unit: str
    written: str


@dataclass(frozen=True)
class OptimizationProblem:
    """A checked optimisation problem (:func:`prepare_optimization`). Bounds and the start
    are in the design file's units of each key (``key_units``), the bounds also in SI
    (``*_si``)."""

    source: str
    design_source: str
    design_text: str
    design_data: dict
    keys: tuple[str, ...]
    key_units: tuple[str, ...]
    si_units: tuple[str, ...]
    start: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    lower_si: np.ndarray
    upper_si: np.ndarray
    sense: str
    numerator: tuple[str, ...]
    denominator: tuple[str, ...]
    numerator_unit: str
    denominator_unit: str
    constraints: tuple[Constraint, ...]
    metrics: tuple[str, ...]
    metric_units: tuple[str, ...]
    method: str
    max_iterations: int
    tolerance: float
    require_stable: bool

    @property
    def objective_label(self) -> str:
        """``maximize (mean_lift_left + mean_lift_right) / mean_actuator_power``."""
        num = " + ".join(self.numerator)
        if self.denominator:
            num = f"({num})" if len(self.numerator) > 1 else num
            den = " + ".join(self.denominator)
            num += f" / ({den})" if len(self.denominator) > 1 else f" / {den}"
        return f"{self.sense} {num}"

    @property
    def objective_unit(self) -> str:
        """SI unit of the objective (``N / (W)`` for a lift per power)."""
        return _ratio_unit(self.numerator_unit, self.denominator_unit)


def _ratio_unit(numerator_unit: str, denominator_unit: str) -> str:
    return numerator_unit + (f" / ({denominator_unit})" if denominator_unit else "")


def _check_schema(problem: dict) -> _ProblemFile:
    from wingbeat.design.load import _first_error

    try:
        return _ProblemFile.model_validate(problem)
    except ValidationError as exc:
        raise _first_error(exc, problem, _ProblemFile) from None


def prepare_optimization(
    problem: dict, design_data: dict, *, source: str = "<problem>",
    design_source: str = "<design>", design_text: str = "",
) -> OptimizationProblem:  # fmt: skip
    """Check a problem table against its design (seconds, no steady state solved).

    Raises
    ------
    DesignError
        Naming the problem-file key: an unknown key; a variable not written in the design,
        not a number or not differentiable; bounds in units of another dimension, not
        ordered, or not containing the design's value (an infeasible start); a metric the
        design does not have; a constraint bound in the wrong units.
    """
    from wingbeat.studies.sensitivity import prepare_sensitivities, sensitivity_metrics
    from wingbeat.units import convert, split_quantity, to_si

    spec = _check_schema(problem)
    keys = tuple(spec.variables)
    from wingbeat.design.load import validate

    resolved = validate(design_data, design_source)
    try:
        available = sensitivity_metrics(resolved)
        available.pop("max_floquet_multiplier", None)  # checked, not optimised (below)
    except DesignError as err:
        raise DesignError("optimize.design", spec.optimize.design, err.problem,
                          err.allowed) from None  # fmt: skip
    from wingbeat.studies.sensitivity import _metric_list

    def metric_names(where: str, names) -> tuple[str, ...]:
        out = tuple(_names(names))
        for i, m in enumerate(out):
            if m == "max_floquet_multiplier":
                raise DesignError(where, m, "is checked, not optimised (its derivative "
                                  "is a second-order program of its own: `wingbeat "
                                  "sensitivity --metric max_floquet_multiplier`)",
                                  "use optimize.require_stable = true to require a stable "
                                  "optimum")  # fmt: skip
            if m not in available:
                at = where if len(out) == 1 else f"{where}[{i}]"
                raise DesignError(at, m, "is not a cycle metric of this design",
                                  "one of " + _metric_list(tuple(available)))  # fmt: skip
        return out

    sense = "maximize" if spec.objective.maximize is not None else "minimize"
    numerator = metric_names(f"objective.{sense}", spec.objective.maximize or
                             spec.objective.minimize)  # fmt: skip
    denominator = metric_names("objective.per", spec.objective.per)
    for where, names in (("objective." + sense, numerator), ("objective.per", denominator)):
        units = {available[m] for m in names}
        if len(units) > 1:
            raise DesignError(where, list(names), "adds metrics of different units",
                              "metrics of one unit (e.g. the two wings' lifts)")  # fmt: skip

    constraints = []
    for i, c in enumerate(spec.constraints):
        names = metric_names(f"constraints[{i}].metric", c.metric)
        side = "max" if c.max is not None else "min"
        where = f"constraints[{i}].{side}"
        raw = c.max if c.max is not None else c.min
        m_unit = available[names[0]]
        if len({available[m] for m in names}) > 1:
            raise DesignError(f"constraints[{i}].metric", list(names), "adds metrics of "
                              "different units", "metrics of one unit")  # fmt: skip
        if raw == "start":
            bound = math.nan  # the starting design's value, set by the first evaluation
        else:
            v, u = split_quantity(raw, where)
            if m_unit and not u:
                raise DesignError(where, raw, f"needs a unit (the metric is in {m_unit})",
                                  f'e.g. "{v:g} {_display_unit(names[0], m_unit)}", or '
                                  '"start"')  # fmt: skip
            bound = convert(v, u, m_unit, where)
        constraints.append(Constraint(where, names, side, float(bound), m_unit, str(raw)))

    # the variables: written in the design, differentiable, bounds in the key's dimension
    try:
        sens = prepare_sensitivities(design_data, keys, numerator, source=design_source)
    except DesignError as err:
        key = f"variables.{err.value}" if err.key == "--wrt" else err.key
        raise DesignError(key, err.value, err.problem, err.allowed) from None
    lower, upper = [], []
    for k, unit_k, v0 in zip(keys, sens.key_units, sens.key_values, strict=True):
        b = spec.variables[k]
        pair = []
        for side, raw in (("min", b.min), ("max", b.max)):
            where = f"variables.{k}.{side}"
            v, u = split_quantity(raw, where)
            if unit_k and not u:
                raise DesignError(where, raw, f"needs a unit (the key is written in {unit_k})",
                                  f'e.g. "{v:g} {unit_k}"')  # fmt: skip
            pair.append(convert(v, u, unit_k, where))
        lo, hi = pair
        if not lo < hi:
            raise DesignError(f"variables.{k}", {"min": b.min, "max": b.max},
                              "min is not below max", "min < max")  # fmt: skip
        if not lo <= v0 <= hi:
            raise DesignError(f"variables.{k}", {"min": b.min, "max": b.max},
                              f"does not contain the design's value {v0:g} {unit_k} "
                              "(an infeasible start)",
                              "bounds around the starting design")  # fmt: skip
        lower.append(lo)
        upper.append(hi)
    lower, upper = np.array(lower), np.array(upper)
    si = np.array([to_si(1.0, u)[0] for u in sens.key_units])
    metrics = tuple(dict.fromkeys(numerator + denominator +
                                  tuple(m for c in constraints for m in c.metrics)))  # fmt: skip
    return OptimizationProblem(
        source=source, design_source=design_source, design_text=design_text,
        design_data=design_data, keys=keys, key_units=sens.key_units, si_units=sens.si_units,
        start=np.asarray(sens.key_values, dtype=float), lower=lower, upper=upper,
        lower_si=lower * si, upper_si=upper * si,
        sense=sense, numerator=numerator, denominator=denominator,
        numerator_unit=available[numerator[0]],
        denominator_unit=available[denominator[0]] if denominator else "",
        constraints=tuple(constraints), metrics=metrics,
        metric_units=tuple(available[m] for m in metrics), method=spec.optimize.method,
        max_iterations=spec.optimize.max_iterations, tolerance=spec.optimize.tolerance,
        require_stable=spec.optimize.require_stable,
    )  # fmt: skip


def _display_unit(metric: str, si_unit: str) -> str:
    """The registry's display unit of ``metric`` (its SI unit if it has none)."""
    from wingbeat.quantities import variable

    q = variable(metric)
    return q.unit if q is not None and q.si_unit == si_unit else si_unit


# ----------------------------------------------------------------------------------------
# evaluations
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Point:
    """One evaluation: the keys' values (design units), the metric values [SI] and
    Jacobian [SI per SI], the objective J and its gradient [per SI], the constraints'
    values (sums of metrics, SI) and gradients, the largest Floquet modulus."""

    values: np.ndarray
    metric: np.ndarray
    jacobian: np.ndarray
    objective: float
    objective_grad: np.ndarray
    constraint: np.ndarray
    constraint_grad: np.ndarray
    floquet: float


class _Failed(WingbeatError):
    """An evaluation's steady state or its derivative failed (ends the search)."""


class _Evaluator:
    """Evaluations by the keys' design values, cached (SLSQP asks for the objective, its
    gradient and the constraints at one point separately)."""

    def __init__(self, prob: OptimizationProblem, say: Callable[[str], None]):
        self.prob, self.say = prob, say
        self.cache: dict[tuple, _Point] = {}
        self.order: list[_Point] = []
        m = {n: i for i, n in enumerate(prob.metrics)}
        self._num = [m[n] for n in prob.numerator]
        self._den = [m[n] for n in prob.denominator]
        self._con = [[m[n] for n in c.metrics] for c in prob.constraints]

    def __call__(self, values: np.ndarray) -> _Point:
        from wingbeat.design.values import apply_values
        from wingbeat.studies.sensitivity import design_sensitivities, prepare_sensitivities

        key = tuple(float(v) for v in values)
        if key in self.cache:
            return self.cache[key]
        p = self.prob
        n = len(self.order) + 1
        self.say(f"evaluation {n}: steady state and its derivatives"
                 + (" (compiling: minutes)" if n == 1 else ""))  # fmt: skip
        data = apply_values(p.design_data, p.keys, list(key), list(p.key_units))
        try:
            request = prepare_sensitivities(data, p.keys, p.metrics, source=p.design_source)
        except DesignError as err:
            raise _Failed(f"the design at {self._where(key)} is refused: {err}") from None
        res = design_sensitivities(request)
        if not res.success or not np.all(np.isfinite(res.value)):
            raise _Failed(f"steady state failed at {self._where(key)}: {res.message}")
        jac = np.asarray(res.jacobian, dtype=float)
        val = np.asarray(res.value, dtype=float)
        num, dnum = val[self._num].sum(), jac[self._num].sum(axis=0)
        if self._den:
            den, dden = val[self._den].sum(), jac[self._den].sum(axis=0)
            if not den != 0:
                raise _Failed(f"the objective's denominator is 0 at {self._where(key)}")
            obj, grad = num / den, (dnum * den - num * dden) / den**2
        else:
            obj, grad = num, dnum
        con = np.array([val[i].sum() for i in self._con])
        dcon = np.array([jac[i].sum(axis=0) for i in self._con]).reshape(len(con), -1)
        if not (np.all(np.isfinite(grad)) and np.all(np.isfinite(dcon))):
            raise _Failed(f"a metric has no derivative at {self._where(key)} (an RMS of 0?)")
        point = _Point(np.array(key), val, jac, float(obj), grad, con, dcon,
                       float(res.max_floquet_multiplier))  # fmt: skip
        self.cache[key] = point
        self.order.append(point)
        return point

    def _where(self, key) -> str:
        return ", ".join(f"{k} = {v:.6g} {u}".rstrip()
                         for k, v, u in zip(self.prob.keys, key, self.prob.key_units, strict=True))  # fmt: skip


# ----------------------------------------------------------------------------------------
# the result
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Optimization(Status):
    """Result of :func:`optimize`.

    Attributes
    ----------
    source, design_source : the problem file and the design it optimises
    keys, key_units : the variables and the design-file unit of each
    lower, upper, start, optimum : (n_p,) bounds, starting and final values [key_units]
    objective_label : what is optimised (``objective_unit``: its SI unit)
    numerator, denominator : the metrics summed above and below the objective's line
    numerator_unit, denominator_unit : their SI units ("" without a denominator)
    objective_start, objective_optimum : its values [SI]
    gain : objective_optimum / objective_start [-]
    constraint_keys, constraint_labels : where each constraint is written and what it says
    constraint_metrics : the metrics each constraint sums
    constraint_units : SI unit of each constrained sum
    constraint_bounds : (n_c,) bounds [SI]; constraint_start, constraint_optimum : values
    constraint_active : (n_c,) the optimum is on the bound (within the tolerance)
    multipliers : (n_c,) KKT multipliers of the constraints at the optimum (normalised
        problem: objective / |J₀|, constraint / |bound|, variables in [0, 1]) [-]
    bound_active : (n_p,) -1 at the lower bound, +1 at the upper, 0 inside
    kkt_residual : |∇f − Σλ∇g − μ| / |∇f| at the optimum [-] (:func:`kkt_residual`)
    floquet_start, floquet_optimum : largest Floquet modulus [-]
    path_values : (n_it+1, n_p) the iterates [key_units]; path_objective : (n_it+1,) [SI];
    path_constraints : (n_it+1, n_c) [SI]; path_floquet : (n_it+1,) [-]
    iterations, evaluations : optimiser iterations and steady-state evaluations
    method : "SLSQP" or "trust-constr"
    optimized_design : the design file's text with the optimum written at the keys
    compile_seconds : the first evaluation's wall time (compilation) [s]
    elapsed : total wall time [s]
    success, message : converged, stable (if required) and feasible; or why not
    """

    source: str
    design_source: str
    keys: tuple[str, ...]
    key_units: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    start: np.ndarray
    optimum: np.ndarray
    objective_label: str
    numerator: tuple[str, ...]
    denominator: tuple[str, ...]
    numerator_unit: str
    denominator_unit: str
    objective_start: float
    objective_optimum: float
    gain: float
    constraint_keys: tuple[str, ...]
    constraint_labels: tuple[str, ...]
    constraint_metrics: tuple[tuple[str, ...], ...]
    constraint_units: tuple[str, ...]
    constraint_bounds: np.ndarray
    constraint_start: np.ndarray
    constraint_optimum: np.ndarray
    constraint_active: np.ndarray
    multipliers: np.ndarray
    bound_active: np.ndarray
    kkt_residual: float
    floquet_start: float
    floquet_optimum: float
    path_values: np.ndarray
    path_objective: np.ndarray
    path_constraints: np.ndarray
    path_floquet: np.ndarray
    iterations: int
    evaluations: int
    method: str
    optimized_design: str
    compile_seconds: float
    elapsed: float
    success: bool
    message: str

    @property
    def objective_unit(self) -> str:
        """SI unit of the objective."""
        return _ratio_unit(self.numerator_unit, self.denominator_unit)

    def to_xarray(self) -> xr.Dataset:
        """Dataset over ``iteration`` × ``key`` × ``constraint``: the path (values, objective,
        constraints, Floquet modulus), bounds, start and optimum; units as attributes.
        Reload with :func:`wingbeat.reports.io.load_dataset`."""
        it = np.arange(self.path_values.shape[0])
        coords = {"iteration": it, "key": list(self.keys),
                  "constraint": list(self.constraint_keys)}  # fmt: skip
        ku = "per key: key_unit"
        cu = "per constraint: constraint_unit"

        def a(long_name, units):
            return {"long_name": long_name, "units": units}

        n = len(it)
        data = {
            "value": (("iteration", "key"), self.path_values, a("design key value", ku)),
            "objective": (("iteration",), self.path_objective,
                          a(self.objective_label, self.objective_unit)),
            "constraint_value": (("iteration", "constraint"),
                                 self.path_constraints.reshape(n, -1),
                                 a("constrained sum of metrics", cu)),
            "max_floquet_multiplier": (("iteration",), self.path_floquet,
                                       a("largest Floquet multiplier modulus", "1")),
            "lower": (("key",), self.lower, a("lower bound", ku)),
            "upper": (("key",), self.upper, a("upper bound", ku)),
            "start": (("key",), self.start, a("starting value", ku)),
            "optimum": (("key",), self.optimum, a("optimum", ku)),
            "key_unit": (("key",), np.array(self.key_units, dtype=str),
                         a("unit of the key in the design file", "")),
            "bound_active": (("key",), self.bound_active,
                             a("at a bound (-1 lower, +1 upper, 0 inside)", "1")),
            "constraint_bound": (("constraint",), self.constraint_bounds, a("bound", cu)),
            "constraint_unit": (("constraint",), np.array(self.constraint_units, dtype=str),
                                a("SI unit of the constrained sum", "")),
            "constraint_label": (("constraint",), np.array(self.constraint_labels, dtype=str),
                                 a("the constraint as written", "")),
            "constraint_active": (("constraint",), self.constraint_active.astype(int),
                                  a("active at the optimum (1) or not (0)", "1")),
            "multiplier": (("constraint",), self.multipliers,
                           a("KKT multiplier of the normalised constraint", "1")),
        }  # fmt: skip
        attrs = {
            "source": self.source, "design_source": self.design_source,
            "objective_label": self.objective_label, "objective_unit": self.objective_unit,
            "objective_start": self.objective_start, "objective_optimum": self.objective_optimum,
            "gain": self.gain, "kkt_residual": self.kkt_residual, "method": self.method,
            "iterations": self.iterations, "evaluations": self.evaluations,
            "floquet_start": self.floquet_start, "floquet_optimum": self.floquet_optimum,
            "compile_seconds": self.compile_seconds, "elapsed": self.elapsed,
            **self.status_attrs(),
        }  # fmt: skip
        return xr.Dataset(data, coords=coords, attrs=attrs)


# ----------------------------------------------------------------------------------------
# KKT conditions
# ----------------------------------------------------------------------------------------
def kkt_residual(
    objective_grad: np.ndarray, constraint_grads: np.ndarray, active: np.ndarray,
    bound_active: np.ndarray,
) -> tuple[float, np.ndarray]:  # fmt: skip
    """First-order (KKT) conditions of ``min f`` s.t. ``g_i ≥ 0`` and box bounds, at a
    point where the constraints ``active`` hold with equality and ``bound_active`` (−1
    lower, +1 upper, 0 free) names the variables at a bound.

    Solves ∇f = Σ_active λ_i ∇g_i + Σ_bounds μ_j s_j e_j for λ, μ ≥ 0 (non-negative least
    squares; s_j = +1 at a lower bound, −1 at an upper) and returns
    (|residual| / |∇f|, λ for every constraint, 0 for inactive ones). A residual near 0
    means the stationarity and sign conditions hold; complementarity holds by
    construction (inactive constraints get λ = 0).
    """
    from scipy.optimize import nnls

    grad = np.asarray(objective_grad, dtype=float)
    n = grad.size
    cols, which = [], []
    for i, on in enumerate(np.asarray(active, dtype=bool)):
        if on:
            cols.append(np.asarray(constraint_grads[i], dtype=float))
            which.append(i)
    for j, b in enumerate(np.asarray(bound_active)):
        if b != 0:
            e = np.zeros(n)
            e[j] = 1.0 if b < 0 else -1.0
            cols.append(e)
    lam = np.zeros(len(active))
    scale = float(np.linalg.norm(grad)) or 1.0
    if not cols:
        return float(np.linalg.norm(grad)) / scale, lam
    a = np.stack(cols, axis=1)
    coef, rnorm = nnls(a, grad)
    lam[which] = coef[: len(which)]
    return float(rnorm) / scale, lam


# ----------------------------------------------------------------------------------------
# the search
# ----------------------------------------------------------------------------------------
def optimize(
    prob: OptimizationProblem, progress: Callable[[str], None] | None = None
) -> Optimization:
    """Solve a checked problem (:func:`prepare_optimization`) with scipy on exact gradients.

    Variables are scaled to z = (p − lower) / (upper − lower) ∈ [0, 1]; the objective is
    f = ∓ J / |J(start)| (minimised); each constraint is g = (bound − C) / |bound| ≥ 0 for
    a ``max`` (C − bound for a ``min``). ``progress`` is told each evaluation.

    Returns an :class:`Optimization`; ``success`` False (with the reason and the path so
    far) if the optimiser did not converge, an evaluation failed, the optimum violates a
    constraint or (``require_stable``) its orbit is unstable.

    Raises
    ------
    DesignError
        The starting design violates a constraint or (``require_stable``) its orbit is
        unstable (an infeasible start): nothing is optimised.
    """
    from scipy.optimize import Bounds, minimize

    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    p = prob
    ev = _Evaluator(p, say)
    span = p.upper - p.lower
    span_si = p.upper_si - p.lower_si

    first = ev(p.start)
    compile_seconds = time.perf_counter() - t0
    bounds = np.array([c.bound if not math.isnan(c.bound) else first.constraint[i]
                       for i, c in enumerate(p.constraints)])  # fmt: skip
    sign = np.array([1.0 if c.side == "max" else -1.0 for c in p.constraints])
    scale_c = np.where(bounds != 0, np.abs(bounds), 1.0)
    j0 = abs(first.objective) or 1.0
    s_obj = -1.0 if p.sense == "maximize" else 1.0

    def g_of(pt: _Point) -> np.ndarray:
        return sign * (bounds - pt.constraint) / scale_c

    def dg_of(pt: _Point) -> np.ndarray:
        return (-(sign / scale_c)[:, None] * pt.constraint_grad) * span_si[None, :]

    g_start = g_of(first)
    tol = p.tolerance
    for i, c in enumerate(p.constraints):
        if g_start[i] < -max(tol, 1e-9) * 10:
            raise DesignError(c.key, c.written, f"is violated at the starting design (the "
                              f"sum is {first.constraint[i]:.6g} {c.unit}): an infeasible "
                              "start", "start from a design that meets every constraint, "
                              "or relax the bound")  # fmt: skip
    if p.require_stable and not first.floquet < 1.0:
        raise DesignError("optimize.require_stable", True, "the starting design's orbit is "
                          f"unstable (largest Floquet modulus {first.floquet:.4g})",
                          "start from a stable design, or set require_stable = false")  # fmt: skip

    def at(z):
        return ev(p.lower + np.clip(np.asarray(z, dtype=float), 0.0, 1.0) * span)

    def fun(z):
        pt = at(z)
        return s_obj * pt.objective / j0, s_obj * pt.objective_grad * span_si / j0

    cons = [{"type": "ineq", "fun": lambda z, i=i: g_of(at(z))[i],
             "jac": lambda z, i=i: dg_of(at(z))[i]} for i in range(len(p.constraints))]  # fmt: skip
    z0 = (p.start - p.lower) / span
    path = [first]

    def record(zk, *_):
        path.append(at(zk))

    message, ok, n_it = "", True, 0
    try:
        if p.method == "SLSQP":
            res = minimize(fun, z0, jac=True, method="SLSQP", bounds=Bounds(0.0, 1.0),
                           constraints=cons, callback=record,
                           options={"maxiter": p.max_iterations, "ftol": tol})  # fmt: skip
        else:
            from scipy.optimize import NonlinearConstraint

            nl = [NonlinearConstraint(c["fun"], 0.0, np.inf, jac=c["jac"]) for c in cons]
            res = minimize(fun, z0, jac=True, method="trust-constr", bounds=Bounds(0.0, 1.0),
                           constraints=nl, callback=lambda zk, *_: record(zk),
                           options={"maxiter": p.max_iterations, "gtol": tol, "xtol": tol})  # fmt: skip
        z_opt = np.clip(res.x, 0.0, 1.0)
        ok, message = bool(res.success), str(res.message)
        n_it = int(getattr(res, "nit", len(path) - 1))
    except _Failed as err:
        ok, message = False, str(err)
        z_opt = (path[-1].values - p.lower) / span
        n_it = len(path) - 1
    best = path[-1]
    if ok:
        try:  # the result is an evaluated point (cached); a clipped one may be new
            best = at(z_opt)
        except _Failed as err:
            ok, message = False, str(err)
    if not path or not np.array_equal(path[-1].values, best.values):
        path.append(best)
    g_best = g_of(best)
    active = np.abs(g_best) <= max(1e-4, 100 * tol)
    zb = (best.values - p.lower) / span
    bound_active = np.where(zb <= 1e-6, -1, np.where(zb >= 1 - 1e-6, 1, 0))
    grad_f = s_obj * best.objective_grad * span_si / j0
    resid, lam = kkt_residual(grad_f, dg_of(best), active, bound_active)
    if ok and np.any(g_best < -max(1e-4, 100 * tol)):
        ok, message = False, "the optimiser's result violates a constraint"
    if ok and p.require_stable and not best.floquet < 1.0:
        ok = False
        message = f"the optimum's orbit is unstable (largest Floquet modulus {best.floquet:.4g})"
    if ok:
        message = CONVERGED + f" ({message})" if message else CONVERGED
    labels = tuple(f"{' + '.join(c.metrics)} {'≤' if c.side == 'max' else '≥'} {c.written}"
                   for c in p.constraints)  # fmt: skip
    return Optimization(
        source=p.source, design_source=p.design_source, keys=p.keys, key_units=p.key_units,
        lower=p.lower, upper=p.upper, start=p.start, optimum=best.values,
        objective_label=p.objective_label, numerator=p.numerator, denominator=p.denominator,
        numerator_unit=p.numerator_unit, denominator_unit=p.denominator_unit,
        objective_start=first.objective,
        objective_optimum=best.objective,
        gain=best.objective / first.objective if first.objective else math.nan,
        constraint_keys=tuple(c.key for c in p.constraints), constraint_labels=labels,
        constraint_metrics=tuple(c.metrics for c in p.constraints),
        constraint_units=tuple(c.unit for c in p.constraints), constraint_bounds=bounds,
        constraint_start=first.constraint, constraint_optimum=best.constraint,
        constraint_active=active, multipliers=lam, bound_active=bound_active,
        kkt_residual=resid, floquet_start=first.floquet, floquet_optimum=best.floquet,
        path_values=np.stack([q.values for q in path]),
        path_objective=np.array([q.objective for q in path]),
        path_constraints=np.stack([q.constraint for q in path]).reshape(len(path), -1),
        path_floquet=np.array([q.floquet for q in path]), iterations=n_it,
        evaluations=len(ev.order), method=p.method,
        optimized_design=optimized_design(p, best.values, message if ok else ""),
        compile_seconds=compile_seconds, elapsed=time.perf_counter() - t0, success=ok,
        message=message,
    )  # fmt: skip


def optimized_design(prob: OptimizationProblem, values, note: str = "") -> str:
    """The design file's text with ``values`` (design units) written at the keys, comments
    and every other value kept, and a first comment line saying what was optimised."""
    from wingbeat.design.toml_edit import set_values

    literals = {k: f'"{v:.6g} {u}"' if u else f"{v:.6g}"
                for k, v, u in zip(prob.keys, values, prob.key_units, strict=True)}  # fmt: skip
    text = set_values(prob.design_text, literals) if prob.design_text else ""
    head = (f"# Optimised by `wingbeat optimize` ({Path(prob.source).name}): {prob.objective_label} over "
            f"{', '.join(prob.keys)}" + (f"; {note}" if note else "") + "\n")  # fmt: skip
    return head + text
