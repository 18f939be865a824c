"""Design sensitivities of a forced design's periodic steady state (``wingbeat sensitivity``).

For dotted design keys p (``wings.rotation.hinge_stiffness``, ``transmission.crank_length``,
``drive.frequency`` …, written in the design file in any unit) and the cycle metrics M of
``wingbeat sweep`` (stroke, rotation and its lag, lift per wing, airframe torques, mean
actuator power), :func:`design_sensitivities` returns M, the exact Jacobian dM/dp and the
normalised sensitivities ∂ log M / ∂ log p at the design. Both stages are autodiff:

1. **The build.** The system is built from the validated design by plain Python (tables,
   assembly checks). For each key that build runs once more, eagerly, under
   ``jax.jvp`` with the key's SI value as its input, giving the exact derivative of every
   array of the system with respect to it (checks in the build see the value itself:
   :mod:`wingbeat.concrete`). A key whose build is not differentiable yet (it goes
   through scipy or a float conversion) is refused, naming the keys that are.
2. **The steady state.** The system as a function of p is its first-order expansion
   about the design, ``S(p) = S₀ + Σ_k (p_k − p₀_k) ∂S/∂p_k``: value and first derivative
   equal the true build's at p₀, which is all a derivative at p₀ needs.
   :func:`wingbeat.analysis.sensitivity.metric_sensitivities` then differentiates the
   periodic steady state by the implicit function theorem (docs/models.md section 31).

Metrics that are sampled extremes (``stroke_pp_*``, ``rotation_amp_*``) use the sampled
extreme refined by the parabola through it and its two neighbours: the bare sampled
maximum has a kink wherever two samples tie (its derivative jumps, section 31), the
refined one follows the orbit's true extreme to the interpolation's accuracy. Their
values therefore differ from the sweep's by that refinement (below 1e-4 relative at 201
samples).

``check=True`` adds central differences of the full solve: each key written into the
design file's table at p₀ (1 ± h), validated and solved again exactly as
``wingbeat run`` solves it — an independent check of both stages.
"""

from __future__ import annotations

import functools
import math
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from wingbeat.analysis.results import CONVERGED, Status
from wingbeat.design.values import apply_values
from wingbeat.errors import DesignError, WingbeatError

__all__ = [
    "FLOQUET",
    "PRESCRIBED_STROKE_METRICS",
    "DesignSensitivities",
    "SensitivityProblem",
    "design_sensitivities",
    "differentiable_keys",
    "prepare_sensitivities",
    "sensitivity_metrics",
]

FLOQUET = "max_floquet_multiplier"
"""The largest Floquet multiplier modulus: differentiated by a second-order program of its
own (:func:`wingbeat.analysis.sensitivity.floquet_modulus_derivative`), so only when
asked for by name."""

_EXTREMES = ("stroke_pp_", "rotation_amp_")
"""Metric names built from sampled extremes (refined by a parabola here)."""


@dataclass(frozen=True)
class DesignSensitivities(Status):
    """Sensitivities of cycle metrics to design keys (:func:`design_sensitivities`).

    Attributes
    ----------
    source : the design file (or case) they were computed for
    keys : dotted design keys, in the order of the Jacobian's columns
    key_units : the unit each key is written in, in the design file ("" for a bare number)
    key_values : (n_p,) the keys' values in those units
    si_units : SI unit of each key (the Jacobian's columns are per SI unit)
    metrics : metric names (the Jacobian's rows); metric_units : their SI units
    value : (n_k,) metric values at the design [SI]
    jacobian : (n_k, n_p) dM/dp [metric SI unit / key SI unit]
    log_sensitivity : (n_k, n_p) ∂ log M / ∂ log p [-]; NaN where M or p is 0
    difference_jacobian : (n_k, n_p) central differences of the full solve [as
        ``jacobian``], or None (not asked for)
    difference_step : relative step h of the differences (p₀ (1 ± h)) [-]
    max_floquet_multiplier : largest Floquet multiplier modulus of the steady orbit [-]
    period : drive period [s]
    elapsed : wall time of the computation [s]
    success, message : the steady state or its derivative failed: success False, NaN
        values and the reason
    """

    source: str
    keys: tuple[str, ...]
    key_units: tuple[str, ...]
    key_values: np.ndarray
    si_units: tuple[str, ...]
    metrics: tuple[str, ...]
    metric_units: tuple[str, ...]
    value: np.ndarray
    jacobian: np.ndarray
    log_sensitivity: np.ndarray
    difference_jacobian: np.ndarray | None
    difference_step: float
    max_floquet_multiplier: float
    period: float
    elapsed: float
    success: bool
    message: str

    @property
    def difference_log_sensitivity(self) -> np.ndarray | None:
        """The central differences as ∂ log M / ∂ log p [-] (None without a check)."""
        if self.difference_jacobian is None:
            return None
        return _log(self.difference_jacobian, self.value, self._si_values())

    def _si_values(self) -> np.ndarray:
        from wingbeat.units import to_si

        return np.array([to_si(v, u)[0] for v, u in zip(self.key_values, self.key_units,
                                                        strict=True)])  # fmt: skip

    def to_xarray(self) -> xr.Dataset:
        """Dataset over ``metric`` × ``key``: values, Jacobian, log-sensitivities (and the
        differences), units as attributes and coordinates; reload with
        :func:`wingbeat.reports.io.load_dataset`."""
        coords = {
            "metric": list(self.metrics),
            "key": list(self.keys),
            "metric_unit": ("metric", list(self.metric_units)),
            "key_unit": ("key", list(self.key_units)),
            "key_si_unit": ("key", list(self.si_units)),
        }
        data = {
            "key_value": xr.Variable(("key",), self.key_values,
                                     {"long_name": "design value of the key",
                                      "units": "see key_unit"}),
            "value": xr.Variable(("metric",), self.value,
                                 {"long_name": "metric value at the design",
                                  "units": "SI (see metric_unit)"}),
            "jacobian": xr.Variable(("metric", "key"), self.jacobian,
                                    {"long_name": "d metric / d key (implicit function theorem)",
                                     "units": "metric_unit / key_si_unit"}),
            "log_sensitivity": xr.Variable(("metric", "key"), self.log_sensitivity,
                                           {"long_name": "d log metric / d log key",
                                            "units": "1"}),
        }  # fmt: skip
        if self.difference_jacobian is not None:
            data["difference_jacobian"] = xr.Variable(
                ("metric", "key"), self.difference_jacobian,
                {"long_name": "d metric / d key by central differences of the full solve",
                 "units": "metric_unit / key_si_unit"},
            )  # fmt: skip
            data["difference_log_sensitivity"] = xr.Variable(
                ("metric", "key"), self.difference_log_sensitivity,
                {"long_name": "d log metric / d log key by central differences", "units": "1"},
            )  # fmt: skip
        attrs = {
            **self.status_attrs(),
            "source": self.source,
            "difference_step": self.difference_step,
            "max_floquet_multiplier": self.max_floquet_multiplier,
            "period_s": self.period,
            "elapsed_s": self.elapsed,
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)


def _log(jac, value, p):
    with np.errstate(divide="ignore", invalid="ignore"):
        out = jac * p[None, :] / value[:, None]
    return np.where((value[:, None] != 0) & (p[None, :] != 0), out, np.nan)


# ----------------------------------------------------------------------------------------
# keys
# ----------------------------------------------------------------------------------------
def _raw(data: dict, key: str):
    cur = data
    for part in key.split("."):
        if not isinstance(cur, dict) or part not in cur:
            return None
        cur = cur[part]
    return cur


def _model_value(design, key: str):
    cur = design
    for part in key.split("."):
        if not hasattr(cur, part):
            return None
        cur = getattr(cur, part)
    return cur


def _set_path(model, parts: Sequence[str], value):
    """A copy of the pydantic model with ``value`` at the attribute path (not validated)."""
    head, *rest = parts
    if not rest:
        return model.model_copy(update={head: value})
    return model.model_copy(update={head: _set_path(getattr(model, head), rest, value)})


def _float_keys(model, prefix: str = ""):
    import pydantic

    for name in type(model).model_fields:
        v = getattr(model, name)
        if isinstance(v, pydantic.BaseModel):
            yield from _float_keys(v, f"{prefix}{name}.")
        elif isinstance(v, float):
            yield f"{prefix}{name}"


_NOT_DESIGN = ("meta.", "solver.", "studies.", "variants.", "body.")


def differentiable_keys(resolved, data: dict) -> list[str]:
    """The keys written in ``data`` (a design file's table) that
    :func:`design_sensitivities` can differentiate: numeric values of the components
    whose system build is differentiable (``jax.jvp`` through it succeeds)."""
    design = resolved.design
    return [k for k in _float_keys(design) if not k.startswith(_NOT_DESIGN)
            and _raw(data, k) is not None and _tangent(design, k)[1] is None]  # fmt: skip


def _some_keys(resolved, data: dict) -> str:
    """An allowed-values text for a refused key: how many keys of the file can be
    differentiated, and a few of them (an error message stays one readable line)."""
    keys = differentiable_keys(resolved, data)
    shown = ", ".join(keys[:6]) + (", …" if len(keys) > 6 else "")
    return f"{len(keys)} keys of this file can be differentiated, e.g. {shown}"


def _metric_list(names) -> str:
    """``stroke_pp_left, stroke_pp_right, …`` as ``stroke_pp_left/right, …``."""
    out, seen = [], set()
    for n in names:
        if n.endswith("_left") and n[:-5] + "_right" in names:
            out.append(n + "/right")
            seen.add(n[:-5] + "_right")
        elif n not in seen:
            out.append(n)
    return ", ".join(out)


def _tangent(design, key: str):
    """(∂(system arrays)/∂key at the design, None) or (None, reason)."""
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    from wingbeat.analysis.periodic import arrays_as_leaves
    from wingbeat.design.vehicle import build_system

    parts = key.split(".")
    x0 = float(_model_value(design, key))

    def arrays(x):
        system = arrays_as_leaves(build_system(_set_path(design, parts, x)))
        return eqx.partition(system, eqx.is_inexact_array)

    try:
        base_dyn, base_static = arrays(x0)
        (dyn, static), (tangent, _) = jax.jvp(arrays, (jnp.asarray(x0),), (jnp.asarray(1.0),))
    except WingbeatError as err:
        return None, f"its value is refused while differentiating the build ({err})"
    except Exception as err:  # a float conversion, numpy or scipy inside the build
        return None, f"building the system from it is not differentiable yet ({type(err).__name__})"
    same = jax.tree_util.tree_structure(dyn) == jax.tree_util.tree_structure(base_dyn)
    if not same or not eqx.tree_equal(static, base_static):
        return None, "the system's structure changes with it (not a continuous value)"
    return tangent, None


def _key_table(resolved, data: dict, keys: Sequence[str]):
    """(SI values, design values, design units, SI units, tangents) of the keys."""
    from wingbeat.units import split_quantity, to_si

    if not keys:
        raise DesignError("--wrt", None, "give at least one design key",
                          "e.g. --wrt drive.frequency --wrt wings.rotation.hinge_stiffness")  # fmt: skip
    dup = next((k for i, k in enumerate(keys) if k in keys[:i]), None)
    if dup is not None:
        raise DesignError("--wrt", dup, "is given twice", "each key once")
    si, vals, units, si_units, tangents = [], [], [], [], []
    for key in keys:
        if key.startswith(_NOT_DESIGN):
            raise DesignError("--wrt", key, "is not a component value of the design",
                              "a key of [actuator], [drive], [transmission], [wings] or "
                              "[aerodynamics]")  # fmt: skip
        raw = _raw(data, key)
        value = _model_value(resolved.design, key)
        if raw is None or value is None:
            raise DesignError(
                "--wrt", key, "is not written in this design file", _some_keys(resolved, data)
            )
        if isinstance(raw, bool) or not isinstance(value, float):
            raise DesignError(
                "--wrt", key, f"is not a number ({raw!r})", _some_keys(resolved, data)
            )
        v, unit = split_quantity(raw, key)
        written = re.fullmatch(r"\s*[-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?\s*(\S.*?)\s*", str(raw))
        if unit and written:  # the unit as the file writes it ("uN*m/rad", not "m*µN/rad")
            unit = written.group(1)
        factor, si_unit = to_si(1.0, unit)
        if not math.isclose(v * factor, value, rel_tol=1e-9, abs_tol=1e-300):
            raise DesignError("--wrt", key, f"is not a plain quantity ({raw!r} is used as "
                              f"{value:g} SI, not {v * factor:g})", "a dimensional value")  # fmt: skip
        tangent, why = _tangent(resolved.design, key)
        if tangent is None:
            raise DesignError("--wrt", key, why, _some_keys(resolved, data))
        si.append(value)
        vals.append(v)
        units.append(unit)
        si_units.append(si_unit)
        tangents.append(tangent)
    return np.array(si), np.array(vals), tuple(units), tuple(si_units), tangents


# ----------------------------------------------------------------------------------------
# metrics
# ----------------------------------------------------------------------------------------
def sensitivity_metrics(resolved) -> dict[str, str]:
    """The cycle metrics :func:`design_sensitivities` differentiates for this design,
    name -> SI unit: for a forced design the sweep's metrics (the largest Floquet
    multiplier modulus :data:`FLOQUET` among them, computed only when asked for: it is
    not in the default set); for a crank drive (an autonomous orbit whose period is its own) the
    frequency, the motor torque and speed peaks and the stroke
    (:data:`wingbeat.analysis.crank_sensitivity.CRANK_METRICS`); for a prescribed stroke
    :data:`PRESCRIBED_STROKE_METRICS`. DesignError for any other autonomous design."""
    from wingbeat.studies.crank_drive import is_crank_drive
    from wingbeat.studies.vehicle import sweep_point

    drive = resolved.design.drive
    if is_crank_drive(resolved.system):
        from wingbeat.analysis.crank_sensitivity import CRANK_METRICS

        return dict(CRANK_METRICS)
    if getattr(drive, "prescribes_stroke", False):
        return {**PRESCRIBED_STROKE_METRICS, FLOQUET: "1"}
    if resolved.system.autonomous:
        raise DesignError(
            "drive.type", drive.type,
            "sensitivities need a periodically forced design or a crank drive; this one's "
            "autonomous orbit is not a crank's, and its derivatives are not implemented yet",
            'a "sinusoid", "spar-sinusoids" or "prescribed-stroke" drive, or a "dc-supply" '
            "crank drive",
        )  # fmt: skip
    return dict(sweep_point(resolved).units)


@functools.lru_cache(maxsize=16)
def _metric_vector(sweep_metrics: Callable, names: tuple[str, ...]) -> Callable:
    """``(system, ts, ys) -> (n_k,)`` of the named sweep metrics, the sampled extremes
    refined by a parabola (one function object per (metrics, names): one compilation)."""

    def metric(system, ts, ys):
        import jax
        import jax.numpy as jnp

        from wingbeat.analysis.sensitivity import refined_peak
        from wingbeat.studies.flapping_cycle import wing_motion_map

        out = dict(sweep_metrics(system, ts, ys))
        if any(n.startswith("rms_") for n in names):  # √ without its infinite slope at 0
            from wingbeat.studies.flapping_cycle import ROLL, YAW

            tq = jnp.sum(jax.vmap(system.body_loads)(ts, ys)["torque_B"][:-1], axis=1)
            ms = jnp.mean(tq**2, axis=0)
            rms = jnp.where(ms > 0, jnp.sqrt(jnp.where(ms > 0, ms, 1.0)), 0.0)
            out["rms_roll_torque"], out["rms_yaw_torque"] = rms[ROLL], rms[YAW]
        if any(n.startswith(_EXTREMES) for n in names):
            ang = jax.vmap(wing_motion_map(system))(ys[:-1])  # (n−1, wings, 2); last = first
            phi, psi = ang[..., 0], ang[..., 1]
            for i, side in enumerate(("left", "right")):
                out[f"stroke_pp_{side}"] = refined_peak(phi[:, i]) + refined_peak(-phi[:, i])
                out[f"rotation_amp_{side}"] = 0.5 * (refined_peak(psi[:, i])
                                                     + refined_peak(-psi[:, i]))  # fmt: skip
        return jnp.stack([jnp.asarray(out[n], dtype=float) for n in names])

    return metric


PRESCRIBED_STROKE_METRICS = {
    "pitch_amp_left": "rad", "pitch_amp_right": "rad",
    "mid_stroke_angle_of_attack_left": "rad",
    "mid_stroke_angle_of_attack_right": "rad",
    "thrust": "N", "roll_moment": "N m", "pitch_moment": "N m", "yaw_moment": "N m",
    "mean_stroke_power": "W",
}  # fmt: skip
"""Cycle metrics of a prescribed stroke (a TEC design), name -> SI unit: per wing the pitch
amplitude (half the peak to peak of ψ, its extremes refined by a parabola) and the angle of
attack at mid-stroke (π/2 − |ψ| at the two crossings of φ = 0, interpolated linearly
between samples, averaged); the cycle-mean vertical force of both wings (``thrust``, z_B),
their cycle-mean moments about the centre of mass (roll x_B, pitch y_B, yaw z_B; the
shoulders of :func:`wingbeat.studies.tec_vehicle.design_shoulders`) and the mean power of
the flapping mechanism. The same quantities as the TEC report's
(:class:`wingbeat.studies.tec_vehicle.SteadyCycle`), there from the bare samples."""


@functools.lru_cache(maxsize=16)
def _prescribed_stroke_vector(shoulders: tuple, names: tuple[str, ...]) -> Callable:
    """``(system, ts, ys) -> (n_k,)`` of the named :data:`PRESCRIBED_STROKE_METRICS` for
    shoulders ``((x, y, z), (x, y, z))`` [m] (one function object per (shoulders, names))."""

    def metric(system, ts, ys):
        import jax
        import jax.numpy as jnp

        from wingbeat.analysis.sensitivity import refined_peak

        outs = jax.vmap(system.outputs)(ts[:-1], ys[:-1])  # the last sample repeats the first
        loads = jax.vmap(system.body_loads)(ts[:-1], ys[:-1])
        f, tq = loads["force_B"], loads["torque_B"]  # (n, wings, 3)
        arm = jnp.asarray(shoulders, dtype=float)
        moment = jnp.mean(jnp.sum(tq + jnp.cross(arm[None], f), axis=1), axis=0)
        psi, aoa = outs["psi"], outs["angle_of_attack"]
        phi = outs["phi"][:, 0]  # the prescribed stroke, the same on both wings
        nxt = jnp.roll(phi, -1)
        cross = (phi == 0.0) | (phi * nxt < 0.0)
        w = jnp.where(cross & (phi != 0.0), phi / jnp.where(cross, phi - nxt, 1.0), 0.0)
        at_mid = aoa + w[:, None] * (jnp.roll(aoa, -1, axis=0) - aoa)
        mid = jnp.sum(jnp.where(cross[:, None], at_mid, 0.0), axis=0) / jnp.sum(cross)
        out = {"thrust": jnp.mean(jnp.sum(f[..., 2], axis=1)),
               "roll_moment": moment[0], "pitch_moment": moment[1], "yaw_moment": moment[2],
               "mean_stroke_power": jnp.mean(jnp.sum(outs["stroke_torque"] * outs["phi_dot"],
                                                     axis=1))}  # fmt: skip
        for i, side in enumerate(("left", "right")):
            out[f"pitch_amp_{side}"] = 0.5 * (refined_peak(psi[:, i]) + refined_peak(-psi[:, i]))
            out[f"mid_stroke_angle_of_attack_{side}"] = mid[i]
        return jnp.stack([jnp.asarray(out[n], dtype=float) for n in names])

    return metric


# ----------------------------------------------------------------------------------------
# the computation
# ----------------------------------------------------------------------------------------
class _Expansion:
    """``(p, data) -> S₀ + Σ_k (p_k − p₀_k) ∂S/∂p_k``: the system as a traceable function of
    the keys' SI values, exact to first order about the design. ``data`` =
    ``(S₀'s arrays, tangents, p₀)`` (:meth:`data`) is passed to the compiled program as
    arguments; the expansion itself holds only the system's static part and compares equal
    for equal structures, so one compilation serves every design of one structure."""

    def __init__(self, base, tangents, p0):
        import equinox as eqx
        import jax

        dyn, self.static = eqx.partition(base, eqx.is_inexact_array)
        self._data = (dyn, list(tangents), np.asarray(p0, dtype=float))
        leaves, treedef = jax.tree_util.tree_flatten(self.static)
        self._key = (treedef, tuple(_hashable(v) for v in leaves),
                     jax.tree_util.tree_structure(dyn), len(self._data[1]))  # fmt: skip

    def data(self):
        """The arrays of the expansion: (S₀'s inexact arrays, one tangent per key, p₀)."""
        return self._data

    def __call__(self, p, data):
        import equinox as eqx
        import jax

        from wingbeat.concrete import is_traced

        dyn, tangents, p0 = data
        if not is_traced(p) and not is_traced(p0) and np.array_equal(np.asarray(p), p0):
            # the design itself, leaves as built: its steady-state solve is the one
            # `wingbeat run` compiled (same array types), not a new compilation
            return eqx.combine(dyn, self.static)
        dp = p - p0
        for k, t in enumerate(tangents):
            dyn = jax.tree_util.tree_map(lambda a, b, k=k: a + dp[k] * b, dyn, t)
        return eqx.combine(dyn, self.static)

    def __hash__(self):
        return hash(self._key)

    def __eq__(self, other):
        return isinstance(other, _Expansion) and other._key == self._key


def _hashable(v):
    """A static leaf as a hashable value (a non-float array by its bytes)."""
    if isinstance(v, np.ndarray):
        return ("ndarray", v.dtype.str, v.shape, v.tobytes())
    try:
        hash(v)
    except TypeError:
        return ("id", id(v))  # unhashable and not an array: compare by identity
    return v


@dataclass(frozen=True)
class SensitivityProblem:
    """A checked sensitivity request (:func:`prepare_sensitivities`): the validated design,
    the keys with their values and the build's derivatives, and the metric names."""

    data: dict
    source: str
    resolved: object
    keys: tuple[str, ...]
    p0: np.ndarray
    key_values: np.ndarray
    key_units: tuple[str, ...]
    si_units: tuple[str, ...]
    tangents: list
    metrics: tuple[str, ...]
    metric_units: tuple[str, ...]


def prepare_sensitivities(
    data: dict, keys: Sequence[str], metrics: Sequence[str] = (), source: str = "<design>"
) -> SensitivityProblem:
    """Validate a sensitivity request and differentiate the design's build (seconds, no
    steady state solved): everything :func:`design_sensitivities` refuses is refused here.

    Raises
    ------
    DesignError
        An invalid design, a key that is not written in it, not a number or whose build
        is not differentiable, an unknown metric, or a design that is not forced.
    """
    from wingbeat.design.load import validate

    keys = tuple(keys)
    resolved = validate(data, source)
    if getattr(resolved.design.wings, "twist", None) is not None:
        raise DesignError(
            "wings.twist", "present",
            "the twisting wing is built from numbers, so its build cannot be differentiated "
            "with respect to design keys", "remove [wings.twist] to compute sensitivities",
        )  # fmt: skip
    available = sensitivity_metrics(resolved)
    names = tuple(metrics) or tuple(m for m in available if m != FLOQUET)
    for m in names:
        if m not in available:
            raise DesignError(
                "--metric",
                m,
                "is not a cycle metric of this design",
                "one of " + _metric_list(tuple(available)),
            )
    p0, values, units, si_units, tangents = _key_table(resolved, data, keys)
    return SensitivityProblem(
        data=data, source=source, resolved=resolved, keys=keys, p0=p0, key_values=values,
        key_units=units, si_units=si_units, tangents=tangents, metrics=names,
        metric_units=tuple(available[m] for m in names),
    )  # fmt: skip


def design_sensitivities(
    data: dict | SensitivityProblem,
    keys: Sequence[str] = (),
    metrics: Sequence[str] = (),
    *,
    source: str = "<design>",
    check: bool = False,
    difference_step: float = 1e-4,
    progress: Callable[[str], None] | None = None,
) -> DesignSensitivities:
    """Exact sensitivities of cycle metrics of a forced design's steady state.

    Parameters
    ----------
    data : dict or SensitivityProblem
        The design file's table (as read from TOML; not changed), or a request already
        checked by :func:`prepare_sensitivities` (then ``keys``, ``metrics`` and
        ``source`` are taken from it).
    keys : dotted design keys to differentiate with respect to (each written in the file)
    metrics : metric names (:func:`sensitivity_metrics`); default all of them
    source : the file's name, for the result
    check : also compute central differences of the full solve (2 solves per key)
    difference_step : their relative step h [-] (absolute h × 1 design unit at 0)
    progress : callable(str), told what is being computed

    Returns
    -------
    DesignSensitivities
        ``success`` False with the reason if the steady state or its derivative failed.

    Raises
    ------
    DesignError
        As :func:`prepare_sensitivities`.
    """
    say = progress or (lambda _msg: None)
    t0 = time.perf_counter()
    if isinstance(data, SensitivityProblem):
        prob = data
    else:
        say("differentiating the system's build")
        prob = prepare_sensitivities(data, keys, metrics, source)

    import jax.numpy as jnp

    from wingbeat.analysis.periodic import arrays_as_leaves
    from wingbeat.analysis.sensitivity import FixedPointOptions, metric_sensitivities
    from wingbeat.studies.vehicle import sweep_point

    resolved = prob.resolved
    solver = resolved.design.solver
    base = arrays_as_leaves(resolved.system)
    from wingbeat.studies.crank_drive import is_crank_drive

    if is_crank_drive(resolved.system):
        from wingbeat.design.vehicle import build_system

        # the general system, whose structure the build's tangents have (the written-out
        # CrankDrive of `wingbeat run` has the same equations, other leaves)
        general = arrays_as_leaves(build_system(resolved.design))
        return _crank_sensitivities(prob, general, check, difference_step, say, t0)
    # the metric vector's rows (one that is not reported if only the Floquet modulus is)
    core = tuple(m for m in prob.metrics if m != FLOQUET)
    core = core or (next(m for m in sensitivity_metrics(resolved) if m != FLOQUET),)
    floquet = FLOQUET in prob.metrics
    if getattr(resolved.design.drive, "prescribes_stroke", False):
        from wingbeat.studies.tec_vehicle import design_shoulders

        arms = tuple(tuple(float(x) for x in a) for a in design_shoulders(resolved.design))
        metric = _prescribed_stroke_vector(arms, core)
    else:
        metric = _metric_vector(sweep_point(resolved).metrics, core)
    options = FixedPointOptions(rtol=solver.rtol, atol=solver.absolute_tolerance)
    tight = FixedPointOptions(rtol=solver.rtol * FLOQUET_TOLERANCE_FACTOR,
                              atol=solver.absolute_tolerance * FLOQUET_TOLERANCE_FACTOR)  # fmt: skip
    expansion = _Expansion(base, prob.tangents, prob.p0)
    from wingbeat.studies.steady import engine_equations

    # on the engine where the structure is ported (the orbit's tangents under CVODES's
    # step control, the metrics by forward mode alone), else all of it through JAX
    on_engine = engine_equations(base) is not None
    if on_engine:
        say("steady state on the engine, then the metrics' derivative (compiled the first time)")
        res = _engine_metric_sensitivities(prob, expansion, metric, core, solver, options,
                                           floquet, tight, say)  # fmt: skip
    else:
        say("steady state and its derivatives (compiling: a few minutes the first time)")
        res = metric_sensitivities(
            expansion, jnp.asarray(prob.p0), metric,
            base.initial_state(), names=prob.keys, units=prob.si_units, metric_names=core,
            transient_periods=solver.transient_periods, n_samples=solver.samples_per_period,
            options=options, data=expansion.data(), floquet=floquet, floquet_options=tight,
        )  # fmt: skip
    diff = None
    if check and res.success:
        diff = _differences(prob.data, prob.keys, prob.key_values, prob.key_units,
                            len(prob.metrics), prob.source, difference_step, say,
                            _steady_evaluator(metric, core, prob.metrics, on_engine))  # fmt: skip
    mult = float(np.max(np.abs(res.floquet_multipliers))) if res.success else float("nan")
    value, jac = _in_order(prob.metrics, core, res, mult)
    kinked = [i for i, n in enumerate(prob.metrics) if n.startswith("rms_") and value[i] == 0]
    jac[kinked] = np.nan  # an RMS of zero (a symmetric design's torque) has a kink, no slope
    if diff is not None:
        diff = np.array(diff, dtype=float)
        diff[kinked] = np.nan
    return DesignSensitivities(
        source=prob.source, keys=prob.keys, key_units=prob.key_units,
        key_values=prob.key_values, si_units=prob.si_units, metrics=prob.metrics,
        metric_units=prob.metric_units, value=value, jacobian=jac,
        log_sensitivity=_log(jac, value, prob.p0), difference_jacobian=diff,
        difference_step=float(difference_step), max_floquet_multiplier=mult,
        period=res.period, elapsed=time.perf_counter() - t0, success=res.success,
        message=CONVERGED if res.success else res.message,
    )  # fmt: skip


def _engine_directions(expansion, p0, theta0):
    """``(scale, D)``: each key's magnitude |p₀_k| (1 where 0) and the engine's parameter
    directions per log-key, D (n_θ + 1, n_keys), the period's row last.

    Exact: the expansion is affine in the keys, so ``θ(p₀ + s e_k) − θ(p₀)`` over ``s`` is
    ∂θ/∂p_k (to rounding); the period, not affine in a frequency, is differentiated by
    JAX's forward mode through the expansion."""
    import jax
    import jax.numpy as jnp

    from wingbeat.studies.steady import engine_equations

    data = expansion.data()
    scale = np.where(p0 != 0, np.abs(p0), 1.0)
    directions = np.empty((theta0.size + 1, p0.size))
    for k in range(p0.size):
        q = p0.copy()
        q[k] += scale[k]
        _, theta_k = engine_equations(expansion(q, data))
        directions[:-1, k] = theta_k - theta0
        e_k = jnp.zeros(p0.size).at[k].set(scale[k])
        directions[-1, k] = float(jax.jvp(lambda x: expansion(x, data).period,
                                          (jnp.asarray(p0),), (e_k,))[1])  # fmt: skip
    return scale, directions


def _metric_jvp(expansion, metric, p0, data, ys, d_ys, scale):
    """``(value (n_k,), d value/d log p (n_k, n_keys))`` of ``metric`` on the samples ``ys``
    (n, m) with their tangents ``d_ys`` (n, m, n_keys) at fixed τ, by JAX's forward mode
    through the metric alone (its explicit dependence on the keys and on the sample
    times t = τ T(p)). One compilation per (structure, metric)."""
    import jax
    import jax.numpy as jnp

    s = jnp.linspace(0.0, 1.0, ys.shape[0])

    def of(q, yy):
        system = expansion(q, data)
        return jnp.atleast_1d(jnp.asarray(metric(system, s * system.period, yy), dtype=float))

    def along(dq, dy):
        return jax.jvp(of, (p0, ys), (dq, dy))

    return jax.vmap(along, in_axes=(1, 2), out_axes=(None, 1))(jnp.diag(scale), d_ys)


def _engine_metric_sensitivities(prob, expansion, metric, core, solver, options, floquet,
                                 tight, say):  # fmt: skip
    """:class:`~wingbeat.analysis.sensitivity.MetricSensitivities` of a structure the
    CasADi engine has: its steady orbit at the design's tolerances, the orbit's and
    samples' derivatives per log-key by CVODES forward sensitivities under the orbit's
    step control and the implicit function rule
    (:func:`wingbeat.engine.sensitivity.orbit_derivatives`), the metric's Jacobian by
    forward mode through the metric on those samples; with ``floquet``, the largest
    multiplier modulus's derivative from the monodromy's, at ``tight``."""
    import equinox as eqx
    import jax.numpy as jnp

    from wingbeat.analysis.sensitivity import (
        MetricSensitivities,
        floquet_modulus_derivative,
        singular_message,
    )
    from wingbeat.engine import IntegratorSettings, orbit_derivatives, periodic_steady_state
    from wingbeat.studies.steady import engine_equations

    data = expansion.data()
    p0 = np.asarray(prob.p0, dtype=float)
    system0 = expansion(p0, data)
    eq, theta0 = engine_equations(system0)
    period = float(system0.period)
    m, n_k, n_p = eq.n_states, len(core), p0.size

    def failed(message, mults=None, res=np.nan, iters=0):
        return MetricSensitivities.failure(
            message, names=prob.keys, units=prob.si_units, params=p0, metric_names=core,
            metric_units=("",) * n_k, n_states=m, period=period, floquet_multipliers=mults,
            residual=res, iterations=iters,
        )  # fmt: skip

    scale, directions = _engine_directions(expansion, p0, theta0)
    settings = IntegratorSettings(rtol=options.rtol, atol=options.atol)
    orbit = periodic_steady_state(
        eq, period, theta0, y_guess=np.asarray(system0.initial_state(), dtype=float),
        transient_periods=max(int(solver.transient_periods), 1), n_samples=2,
        settings=settings,
    )  # fmt: skip
    if not orbit.success:
        return failed(f"no steady state: {orbit.message}")
    mults = orbit.floquet_multipliers
    if np.min(np.abs(mults - 1.0)) <= options.singular_tolerance:
        return failed(f"no steady state: {singular_message(mults)}", mults)
    say("derivatives of the steady orbit (CasADi engine)")
    der = orbit_derivatives(eq, orbit.state[0], period, theta0, directions, settings,
                            options.singular_tolerance, int(solver.samples_per_period))  # fmt: skip
    if not der.success:
        return failed(der.message, mults, orbit.residual, orbit.iterations)
    value, d_value = eqx.filter_jit(_metric_jvp)(
        expansion, metric, jnp.asarray(p0), data, jnp.asarray(der.samples),
        jnp.asarray(der.d_samples), jnp.asarray(scale),
    )  # fmt: skip
    value, jac = np.asarray(value, dtype=float), np.asarray(d_value, dtype=float) / scale
    if not (np.all(np.isfinite(value)) and np.all(np.isfinite(jac))):
        return failed("the metric or its derivative is not finite at the steady state",
                      mults, orbit.residual, orbit.iterations)  # fmt: skip
    d_rho = None
    if floquet:
        say("Floquet modulus derivative (CasADi engine)")
        fine = IntegratorSettings(rtol=tight.rtol, atol=tight.atol)
        refined = periodic_steady_state(eq, period, theta0, y_guess=orbit.state[0],
                                        transient_periods=0, n_samples=2, settings=fine)  # fmt: skip
        second = (orbit_derivatives(eq, refined.state[0], period, theta0, directions, fine)
                  if refined.success else None)  # fmt: skip
        if second is None or not second.success:
            d_rho = np.full(n_p, np.nan)
        else:
            d_rho = floquet_modulus_derivative(second.monodromy, second.d_monodromy)[1] / scale
    with np.errstate(divide="ignore", invalid="ignore"):
        log_s = np.where(value[:, None] != 0, jac * p0[None, :] / value[:, None], np.nan)
    return MetricSensitivities(
        names=prob.keys, units=prob.si_units, params=p0, metric_names=core,
        metric_units=("",) * n_k, value=value, jacobian=jac, log_sensitivity=log_s,
        state=orbit.state[0], state_jacobian=der.d_state / scale, period=period,
        floquet_multipliers=mults, residual=orbit.residual, iterations=orbit.iterations,
        success=True, message=CONVERGED, floquet_modulus_jacobian=d_rho,
    )  # fmt: skip


def _differences(data, keys, values, units, n_k, source, h, say, evaluate):
    """Central differences of the metrics: each key written into the file's table at
    p₀ (1 ± h), validated and solved again by ``evaluate(validated design)`` (the metric
    values, SI, or None if the solve failed) [SI per SI unit]; a column of NaN where
    either solve failed."""
    from wingbeat.design.load import validate
    from wingbeat.units import to_si

    cols = []
    for k, (key, v, unit) in enumerate(zip(keys, values, units, strict=True)):
        step = h * abs(v) if v != 0 else h
        out = []
        for j, sign in enumerate((1.0, -1.0)):
            say(f"central differences: {key} {'+' if sign > 0 else '−'} h "
                f"(solve {2 * k + j + 1} of {2 * len(keys)})")  # fmt: skip
            m = evaluate(validate(apply_values(data, [key], [v + sign * step], [unit]), source))
            if m is None:
                break
            out.append(np.asarray(m, dtype=float))
        cols.append((out[0] - out[1]) / (2.0 * to_si(step, unit)[0]) if len(out) == 2 else None)
    return np.stack([c if c is not None else np.full(n_k, np.nan) for c in cols], axis=1)


FLOQUET_TOLERANCE_FACTOR = 1e-2
"""The Floquet modulus's derivative is taken at the design's ``rtol`` and ``atol`` times
this factor: on the engine (ported structures) with its tangents under CVODES's step
control, else by JAX's second-order forward mode through the period map, whose steps are
the orbit's (their error not controlled). The first-order derivatives need no such factor:
their tangents are integrated under the orbit's own step control, at the design's
tolerances (docs/models.md section 32)."""

CHECK_TOLERANCE_FACTOR = 1e-2
"""The central differences solve at the design's ``rtol`` and ``atol`` times this factor:
at the design's own tolerance the solve's error, divided by the step, is of the order of
1e-5 of a log-sensitivity (docs/models.md section 31), as large as the agreement to be
shown; a hundred times tighter it is 1e-7."""


def _in_order(names, core, res, mult):
    """(values, Jacobian) of ``names`` from the metric vector's rows (``core``) and the
    Floquet modulus's (``res.floquet_modulus_jacobian``)."""
    n_p = res.jacobian.shape[1]
    value, jac = np.empty(len(names)), np.empty((len(names), n_p))
    for i, n in enumerate(names):
        if n == FLOQUET:
            value[i] = mult
            d = res.floquet_modulus_jacobian
            jac[i] = np.nan if d is None or not res.success else d
        else:
            value[i] = res.value[core.index(n)]
            jac[i] = res.jacobian[core.index(n)]
    return value, jac


def _steady_evaluator(metric, core, names, floquet_on_engine=False):
    """``evaluate`` for :func:`_differences` of a forced design: solved at the design's
    tolerances × :data:`CHECK_TOLERANCE_FACTOR`, then the metric vector (rows ``core``)
    and the Floquet modulus, as ``names``.

    The metrics' solve is JAX's (differencing the engine's missed mfi-thorax's 1e-5:
    docs/models.md section 40); the Floquet modulus is the engine's when its derivative
    was (``floquet_on_engine``): JAX's monodromy is forward mode through the integrator
    with its tangents' error not controlled, so its multipliers carry an error that
    central differences divide by the step (hybrid-actuator: d log ρ/d log f 7.0376 from
    JAX's, 7.03409 from the engine's multipliers, whose exact derivative is 7.03409)."""
    import equinox as eqx
    import jax.numpy as jnp

    from wingbeat.analysis.periodic import arrays_as_leaves
    from wingbeat.studies.steady import engine_equations, engine_solve, solve

    compiled = eqx.filter_jit(metric)

    def evaluate(point):
        system = arrays_as_leaves(point.system)
        solver = point.design.solver
        tight = solver.model_copy(update={
            "rtol": solver.rtol * CHECK_TOLERANCE_FACTOR,
            "atol": solver.absolute_tolerance * CHECK_TOLERANCE_FACTOR,
        })  # fmt: skip
        sol = solve(system, tight, engine=False)
        if not sol.success:
            return None
        m = np.asarray(compiled(system, jnp.asarray(sol.time), jnp.asarray(sol.state)))
        mults = sol.floquet_multipliers
        if floquet_on_engine and FLOQUET in names:
            eq, p = engine_equations(system)
            on = engine_solve(system, tight, eq, p)
            if not on.success:
                return None
            mults = on.floquet_multipliers
        rho = float(np.max(np.abs(mults)))
        return np.array([rho if n == FLOQUET else m[core.index(n)] for n in names])

    return evaluate


def _crank_sensitivities(prob, base, check, h, say, t0) -> DesignSensitivities:
    """:func:`design_sensitivities` of a crank drive: the crank-angle return map's fixed
    point differentiated by the implicit function theorem
    (:func:`wingbeat.analysis.crank_sensitivity.crank_orbit_sensitivities`)."""
    import jax.numpy as jnp

    from wingbeat.analysis.crank_sensitivity import CRANK_METRICS, crank_orbit_sensitivities

    say("steady orbit and its derivatives (compiling: a minute or two the first time)")
    expansion = _Expansion(base, prob.tangents, prob.p0)
    value, jac, mult, ok = crank_orbit_sensitivities(expansion, jnp.asarray(prob.p0),
                                                     expansion.data())  # fmt: skip
    ok = bool(ok)
    rows = [list(CRANK_METRICS).index(m) for m in prob.metrics]
    freq = float(value[0])  # CRANK_METRICS starts with the frequency
    value = np.asarray(value, dtype=float)[rows] if ok else np.full(len(rows), np.nan)
    jac = np.asarray(jac, dtype=float)[rows] if ok else np.full((len(rows), len(prob.keys)),
                                                               np.nan)  # fmt: skip
    diff = None
    if check and ok:
        diff = _differences(prob.data, prob.keys, prob.key_values, prob.key_units, len(rows),
                            prob.source, h, say, _crank_evaluator(rows))  # fmt: skip
    return DesignSensitivities(
        source=prob.source, keys=prob.keys, key_units=prob.key_units,
        key_values=prob.key_values, si_units=prob.si_units, metrics=prob.metrics,
        metric_units=prob.metric_units, value=value, jacobian=jac,
        log_sensitivity=_log(jac, value, prob.p0), difference_jacobian=diff,
        difference_step=float(h), max_floquet_multiplier=abs(float(mult)) if ok else np.nan,
        period=1.0 / freq if ok else float("nan"), elapsed=time.perf_counter() - t0,
        success=ok, message=CONVERGED if ok else "no steady crank orbit (Newton on the "
        "crank-angle return map failed, or the crank stalls)",
    )  # fmt: skip


def _crank_evaluator(rows):
    """``evaluate`` for :func:`_differences` of a crank drive: the general system built
    again and its orbit solved (the primal
    :func:`~wingbeat.analysis.crank_sensitivity.crank_orbit_metrics`), metrics ``rows``."""
    from wingbeat.analysis.crank_sensitivity import crank_orbit_metrics
    from wingbeat.analysis.periodic import arrays_as_leaves
    from wingbeat.design.vehicle import build_system

    def evaluate(point):
        value, _, ok = crank_orbit_metrics(arrays_as_leaves(build_system(point.design)))
        return np.asarray(value, dtype=float)[rows] if bool(ok) else None

    return evaluate
