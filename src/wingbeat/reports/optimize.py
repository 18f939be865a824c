"""Reports of :class:`~wingbeat.studies.optimize.Optimization`: the summary (JSON), the
table rows the CLI prints, the netCDF dataset of the path and its figure. Metric values
are shown in the registry's display unit (:mod:`wingbeat.quantities`), keys in the unit
the design file writes them in."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from wingbeat.quantities import annotate
from wingbeat.reports import style
from wingbeat.reports.sensitivity import _display

__all__ = ["datasets", "figures", "legend", "objective_display", "rows", "summary"]


def _unit_display(si_unit: str, names) -> tuple[float, str]:
    """(factor SI -> display, display unit) of a sum of metrics ``names`` in ``si_unit``."""
    factor, unit, _ = _display(names[0], si_unit)
    return factor, unit


def objective_display(result) -> tuple[float, str]:
    """(factor SI -> display, display unit) of the objective: a sum of metrics, or a ratio
    of two sums (e.g. mN/mW for lift per power)."""
    f_num, u_num = _unit_display(result.numerator_unit, result.numerator)
    if not result.denominator:
        return f_num, u_num
    f_den, u_den = _unit_display(result.denominator_unit, result.denominator)
    return f_num / f_den, f"{u_num}/{u_den}"


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _c_display(result, i) -> tuple[float, str]:
    return _unit_display(result.constraint_units[i], result.constraint_metrics[i])


def summary(result) -> dict:
    """JSON-ready summary: the objective at the start and the optimum (display unit) and
    the gain, each key's bounds, start and optimum (design units), each constraint's
    bound, values and activity, the KKT residual, the Floquet moduli and the path."""
    f, unit = objective_display(result)
    constraints = []
    for i, key in enumerate(result.constraint_keys):
        fc, uc = _c_display(result, i)
        constraints.append({
            "key": key, "constraint": result.constraint_labels[i], "unit": uc,
            "bound": _num(result.constraint_bounds[i] * fc),
            "start": _num(result.constraint_start[i] * fc),
            "optimum": _num(result.constraint_optimum[i] * fc),
            "active": bool(result.constraint_active[i]),
            "multiplier": _num(result.multipliers[i]),
        })  # fmt: skip
    return {
        "source": result.source,
        "design_source": result.design_source,
        "converged": bool(result.success),
        "message": result.message,
        "method": result.method,
        "objective": result.objective_label,
        "objective_unit": unit,
        "objective_start": _num(result.objective_start * f),
        "objective_optimum": _num(result.objective_optimum * f),
        "gain": _num(result.gain),
        "keys": [
            {
                "key": k,
                "unit": u,
                "min": _num(lo),
                "max": _num(hi),
                "start": _num(s),
                "optimum": _num(o),
                "at_bound": ("min", None, "max")[int(b) + 1],
            }
            for k, u, lo, hi, s, o, b in zip(
                result.keys,
                result.key_units,
                result.lower,
                result.upper,
                result.start,
                result.optimum,
                result.bound_active,
                strict=True,
            )
        ],  # fmt: skip
        "constraints": constraints,
        "kkt_residual": _num(result.kkt_residual),
        "max_floquet_multiplier_start": _num(result.floquet_start),
        "max_floquet_multiplier_optimum": _num(result.floquet_optimum),
        "iterations": result.iterations,
        "evaluations": result.evaluations,
        "path_objective": [_num(v * f) for v in result.path_objective],
        "compile_s": round(result.compile_seconds, 1),
        "elapsed_s": round(result.elapsed, 1),
    }


def rows(result) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of the table the CLI prints: each key (with its bounds; "at min" /
    "at max" when the optimum is on one), the objective (with the gain), each constraint
    (c1, c2, …: :func:`legend`; its KKT multiplier λ when active) and the Floquet modulus,
    at the start and at the optimum."""
    f, unit = objective_display(result)
    out = []
    for k, u, lo, hi, s, o, b in zip(result.keys, result.key_units, result.lower,
                                     result.upper, result.start, result.optimum,
                                     result.bound_active, strict=True):  # fmt: skip
        at = {-1: " (at min)", 1: " (at max)"}.get(int(b), "")
        out.append([k, f"{s:.5g} {u}".strip(), f"{o:.5g} {u}".strip() + at, f"{lo:.4g}–{hi:.4g}"])
    out.append(["objective", f"{result.objective_start * f:.5g} {unit}",
                f"{result.objective_optimum * f:.5g} {unit}", f"×{result.gain:.4f}"])  # fmt: skip
    for i in range(len(result.constraint_labels)):
        fc, uc = _c_display(result, i)
        state = f"λ = {result.multipliers[i]:.3g}" if result.constraint_active[i] else "inactive"
        out.append([f"c{i + 1}", f"{result.constraint_start[i] * fc:.5g} {uc}",
                    f"{result.constraint_optimum[i] * fc:.5g} {uc}", state])  # fmt: skip
    out.append(["largest Floquet modulus", f"{result.floquet_start:.4f}",
                f"{result.floquet_optimum:.4f}",
                "stable" if result.floquet_optimum < 1 else "UNSTABLE"])  # fmt: skip
    return ["", "start", "optimum", "bounds / λ"], out


def legend(result) -> list[str]:
    """Lines under the table: the objective and each constraint written out."""
    lines = [f"objective: {result.objective_label}"]
    lines += [f"c{i + 1}: {label} ({key})" for i, (label, key) in
              enumerate(zip(result.constraint_labels, result.constraint_keys, strict=True))]  # fmt: skip
    return lines


def datasets(result) -> dict:
    """``{"optimization": Dataset}`` (:meth:`Optimization.to_xarray`)."""
    return {"optimization": annotate(result.to_xarray())}


@style.styled
def figures(result) -> dict:
    """``{"optimization": Figure}``: the path per iteration — the objective relative to
    the start, each constraint with its bound (display units), and each key's position
    within its bounds (0 = min, 1 = max)."""
    n_c = len(result.constraint_keys)
    fig, axes = style.figure(style.ONE_COLUMN, 2.0 + 1.6 * (2 + (n_c > 0)),
                             nrows=2 + (n_c > 0), sharex=True)  # fmt: skip
    it = np.arange(result.path_values.shape[0])
    ax = axes[0]
    ax.plot(it, result.path_objective / result.objective_start, "o-", color=style.CYCLE[0],
            ms=3)  # fmt: skip
    ax.set_ylabel("objective / start [-]")
    ax.set_title(f"{Path(result.source).name}: {result.objective_label}", loc="left")
    if n_c:  # each constraint relative to its bound: one scale for degrees and millinewtons
        ax = axes[1]
        for i, label in enumerate(result.constraint_labels):
            rel = result.path_constraints[:, i] / result.constraint_bounds[i]
            ax.plot(it, rel, "o-", ms=3, color=style.CYCLE[i % len(style.CYCLE)], label=label)
        ax.axhline(1.0, color="k", lw=0.8, ls="--")
        ax.set_ylabel("constraint / bound [-]")
        style.legend_below(ax, ncols=1)
    ax = axes[-1]
    span = result.upper - result.lower
    for j, key in enumerate(result.keys):
        ax.plot(it, (result.path_values[:, j] - result.lower[j]) / span[j], "o-", ms=3,
                color=style.CYCLE[j % len(style.CYCLE)],
                label=f"{key} ({result.lower[j]:.3g}–{result.upper[j]:.3g} "
                      f"{result.key_units[j]})")  # fmt: skip
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("position in bounds [-]")
    ax.set_xlabel("iteration")
    style.integer_ticks(ax.xaxis)
    style.legend_below(ax, ncols=1)
    return {"optimization": fig}
