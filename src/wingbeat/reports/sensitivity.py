"""Reports of :class:`~wingbeat.studies.sensitivity.DesignSensitivities`: the summary
(JSON), the table rows the CLI prints, the netCDF dataset and the bar chart of the
normalised sensitivities. Metric values are shown in the registry's display unit
(:mod:`wingbeat.quantities`), keys in the unit the design file writes them in."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.ticker import FormatStrFormatter

from wingbeat.quantities import annotate, quantity, variable
from wingbeat.reports import style

__all__ = ["datasets", "figures", "key_legend", "rows", "summary"]


def _display(name: str, si_unit: str):
    """(factor SI -> display, display unit, long name) of a metric."""
    q = variable(name)
    if q is None or q.si_unit != si_unit:
        return 1.0, si_unit, name
    side = name[len(q.name) + 1 :]
    return q.factor, q.unit, q.long_name + (f", {side}" if side else "")


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def summary(result) -> dict:
    """JSON-ready summary: the keys (value and unit as written), and per metric its value
    (display unit) and its normalised sensitivity to each key, in the keys' order (and
    the central differences' when they were computed)."""
    diff = result.difference_log_sensitivity
    metrics = []
    for i, name in enumerate(result.metrics):
        factor, unit, long_name = _display(name, result.metric_units[i])
        entry = {
            "metric": name, "long_name": long_name, "unit": unit,
            "value": _num(result.value[i] * factor),
            "log_sensitivity": [_num(v) for v in result.log_sensitivity[i]],
            "derivative_si": [_num(v) for v in result.jacobian[i]],
        }  # fmt: skip
        if diff is not None:
            entry["difference_log_sensitivity"] = [_num(v) for v in diff[i]]
        metrics.append(entry)
    return {
        "source": result.source,
        "converged": bool(result.success),
        "message": result.message,
        "keys": [
            {"key": k, "value": _num(v), "unit": u, "si_unit": s}
            for k, v, u, s in zip(
                result.keys, result.key_values, result.key_units, result.si_units, strict=True
            )
        ],  # fmt: skip
        "metrics": metrics,
        "difference_step": result.difference_step if diff is not None else None,
        "max_floquet_multiplier": _num(result.max_floquet_multiplier),
        "period_ms": _num(result.period * 1e3),
        "elapsed_s": round(result.elapsed, 2),
    }


def rows(result) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of the table the CLI prints: metric, value [unit], then per key
    p1, p2, … its ∂log M/∂log p (``exact / differences`` when the check ran); the keys
    are named under the table (:func:`key_legend`)."""
    diff = result.difference_log_sensitivity
    header = ["metric", "value"] + [f"p{j + 1}" for j in range(len(result.keys))]
    out = []
    for i, name in enumerate(result.metrics):
        factor, unit, _ = _display(name, result.metric_units[i])
        cells = [str(name), f"{result.value[i] * factor:.5g} {unit}".strip()]
        for j in range(len(result.keys)):
            cell = _fmt(result.log_sensitivity[i, j])
            if diff is not None:
                cell += f" / {_fmt(diff[i, j])}"
            cells.append(cell)
        out.append(cells)
    return header, out


def key_legend(result) -> list[str]:
    """One line per key under the table: ``p1 = transmission.crank_length = 0.35287 mm``."""
    return [f"p{j + 1} = {k} = {v:.6g} {u}".rstrip()
            for j, (k, v, u) in enumerate(zip(result.keys, result.key_values, result.key_units,
                                              strict=True))]  # fmt: skip


def _fmt(x) -> str:
    return "—" if not np.isfinite(x) else f"{x:+.4f}"


def datasets(result) -> dict:
    """``{"sensitivity": Dataset}`` (:meth:`DesignSensitivities.to_xarray`)."""
    return {"sensitivity": annotate(result.to_xarray())}


@style.styled
def figures(result) -> dict:
    """``{"sensitivity": Figure}``: horizontal bars of ∂ log M / ∂ log p on a symmetric-log
    axis (linear within ±1), one group per metric and one colour per key (with the
    central differences as open markers when they were computed); metrics whose value
    is 0 have no bar."""
    n_m, n_k = len(result.metrics), len(result.keys)
    height = min(9.0, 1.2 + 0.14 * n_m * max(n_k, 2))
    fig, ax = style.figure(style.ONE_COLUMN, height)
    bar = 0.8 / n_k
    y = np.arange(n_m)
    diff = result.difference_log_sensitivity
    for j, key in enumerate(result.keys):
        pos = y - 0.4 + bar * (j + 0.5)
        vals = np.nan_to_num(result.log_sensitivity[:, j], nan=0.0)
        ax.barh(pos, vals, height=bar * 0.9, color=style.CYCLE[j % len(style.CYCLE)],
                label=key)  # fmt: skip
        if diff is not None:
            ax.plot(diff[:, j], pos, "o", mfc="none", mec="k", ms=3, lw=0,
                    label="central differences" if j == 0 else None)  # fmt: skip
    for i in np.flatnonzero(~np.isfinite(result.log_sensitivity).any(axis=1)):
        ax.text(0.02, 1 - (i + 0.5) / n_m, "no derivative (value 0, or a kink)",
                transform=ax.transAxes, va="center", fontsize=7, color="0.35")  # fmt: skip
    ax.axvline(0.0, color="k", lw=0.6)
    # linear within ±1, logarithmic beyond: a near-zero mean (large log-sensitivity)
    # does not flatten every other bar
    ax.set_xscale("symlog", linthresh=1.0)
    ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
    ax.set_yticks(y, list(result.metrics))
    ax.invert_yaxis()
    ax.set_xlabel(quantity("log_sensitivity").label)
    ax.set_title(f"{Path(result.source).name}: sensitivities at the design "
                 "(axis linear within ±1, logarithmic beyond)", loc="left")  # fmt: skip
    style.legend_below(ax, ncols=1)
    return {"sensitivity": fig}
