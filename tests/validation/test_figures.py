"""Every figure wingbeat writes reads as a paper figure (issue 14): each axes that shows
data has an x and a y label (a colour bar its label) with a unit in brackets or a declared
dimensionless label, nothing is drawn outside the figure, no legend covers the figure's
title or the citation under it, and each figure is written as
PNG and vector PDF. The case figures come from the session's case runs (``case_run``,
tests/conftest.py), the sweep plots from the session's 2-D hybrid sweep
(``hybrid_grid_sweep``) and small synthetic sweep files of the same format."""

from __future__ import annotations

import re

import matplotlib as mpl
import numpy as np
import pytest
import xarray as xr
from matplotlib.axes import Axes

from wingbeat.reports import style
from wingbeat.reports.sweep import plot_sweep, sweep_figures

CASES = ("apparatus", "drag-parity", "hybrid-actuator", "tec-free-play", "mfi-thorax")
_UNIT = re.compile(r"\[[^\]]+\]\s*$")
_DEFAULT_CYCLE = mpl.rcParamsDefault["axes.prop_cycle"]


def _text(label: str) -> str:
    return " ".join(label.split())


def _label_ok(label: str) -> bool:
    t = _text(label)
    return bool(_UNIT.search(t)) or any(t.startswith(d) for d in style.DIMENSIONLESS_LABELS)


def _shows_data(ax: Axes) -> bool:
    return ax.axison and bool(ax.lines or ax.collections or ax.patches or ax.images)


def _shared_label(ax: Axes, which: str) -> bool:
    """A label on an axes that shares this axis (the bottom row of a column, say)."""
    group = ax.get_shared_x_axes() if which == "x" else ax.get_shared_y_axes()
    get = "get_xlabel" if which == "x" else "get_ylabel"
    return any(getattr(o, get)() and o is not ax for o in group.get_siblings(ax))


def figure_problems(fig, where: str) -> list[str]:
    """What keeps ``fig`` from being a paper figure (empty if nothing)."""
    renderer = fig.canvas.get_renderer()
    fig.draw_without_rendering()
    out = []
    for i, ax in enumerate(fig.axes):
        cbar = getattr(ax, "_colorbar", None)
        if cbar is not None:
            label = ax.get_ylabel() if cbar.orientation == "vertical" else ax.get_xlabel()
            if not _label_ok(label):
                out.append(f"{where}: colour bar label {label!r}")
            continue
        if not _shows_data(ax):
            continue
        for which, label in (("x", ax.get_xlabel()), ("y", ax.get_ylabel())):
            if not label and _shared_label(ax, which):
                continue
            if not _label_ok(label):
                out.append(f"{where}: axes {i} ({ax.get_title(loc='left') or ax.get_title()!r})"
                           f" {which} label {label!r}")  # fmt: skip
        for child in ax.child_axes:  # secondary axes
            label = child.get_ylabel() or child.get_xlabel()
            if not _label_ok(label):
                out.append(f"{where}: secondary axis label {label!r}")
    for legend in _legends(fig):  # a legend over the figure's title or citation line
        box = legend.get_window_extent(renderer)
        for text in (fig._suptitle, fig._supxlabel):
            if (
                text is not None
                and text.get_text()
                and box.overlaps(text.get_window_extent(renderer))
            ):
                out.append(f"{where}: a legend covers {text.get_text()[:40]!r}")
    tight = fig.get_tightbbox(renderer)
    box = fig.bbox_inches
    px = 1.5 / fig.dpi  # inches
    if (tight.x0 < box.x0 - px or tight.y0 < box.y0 - px or tight.x1 > box.x1 + px
            or tight.y1 > box.y1 + px):  # fmt: skip
        out.append(f"{where}: drawn outside the figure: {tight.bounds} vs {box.bounds} in")
    return out


def _written(folder, stem) -> list[str]:
    out = []
    for ext, magic in (("png", b"\x89PNG"), ("pdf", b"%PDF")):
        f = folder / f"{stem}.{ext}"
        if not f.is_file() or not f.read_bytes().startswith(magic):
            out.append(f"{f.name}: not written")
    return out


@pytest.mark.parametrize("name", CASES)
def test_case_figures_are_labelled_inside_and_written_as_pdf(case_run, name):
    r = case_run(name)
    assert r.figures, "the run kept no figures"
    problems = []
    for stem, fig in r.figures.items():
        problems += figure_problems(fig, f"{name}/{stem}")
        problems += _written(r.out, stem)
    assert not problems, "\n".join(problems)


def test_figures_leave_the_users_matplotlib_alone(case_run):
    """The style lives in rc_context inside each figure function; nothing of it stays."""
    case_run("apparatus")
    assert mpl.rcParams["axes.prop_cycle"] == _DEFAULT_CYCLE
    assert mpl.rcParams["font.size"] == mpl.rcParamsDefault["font.size"]


def test_case_figure_details(case_run):
    """The defects a reviewer found stay fixed: legends say PARITy, the phase portraits
    write ℓ0/a and 1/√3 and show a verdict (no empty axes) where there is no portrait,
    the start-up figure shows the flapping frequency, the aero-torque title says whose
    frequency it is, and no label shows a literal underscore."""
    apparatus = case_run("apparatus").figures
    titles = [a.get_title() for a in apparatus["phase_portraits"].axes]
    assert any("$\\ell_0/a$" in t and "1/√3" in t for t in titles)
    verdicts = [a for a in apparatus["phase_portraits"].axes if not a.axison]
    assert verdicts and all(a.texts for a in verdicts)
    assert apparatus["transient_phi"].axes[0].get_ylabel().startswith("flapping frequency")
    aero = apparatus["aero_torque"].axes[0].get_title()
    assert "study's" in aero and "design flaps at" in " ".join(aero.split())
    parity = case_run("drag-parity").figures
    legend_texts = [t.get_text() for f in parity.values() for lg in _legends(f)
                    for t in lg.get_texts()]  # fmt: skip
    assert any("PARITy" in t for t in legend_texts) and not any("parity" == t for t in legend_texts)
    assert "Instantaneous" in parity["roll_torque"]._suptitle.get_text()
    for case in CASES:
        for stem, fig in case_run(case).figures.items():
            for ax in fig.axes:
                for label in (ax.get_xlabel(), ax.get_ylabel(), ax.get_title()):
                    plain = re.sub(r"\$[^$]*\$", "", label)
                    assert not re.search(r"[φψθ]_", plain), f"{case}/{stem}: {label!r}"


def _legends(fig):
    return [*fig.legends, *(a.get_legend() for a in fig.axes if a.get_legend())]


# ----------------------------------------------------------------------------------------
# sweep plots
# ----------------------------------------------------------------------------------------
def _synthetic(tmp_path, kind: str):
    """A small sweep file of the format of studies/sweep.py ``_assemble``: ``line`` (one
    swept key), ``slice`` (a second key with one value) or ``samples``."""
    rng = np.random.default_rng(0)
    metrics = {"amplitude_difference": "rad", "max_floquet_multiplier": "1",
               "mean_yaw_torque": "N m", "stroke_pp_left": "rad"}  # fmt: skip
    attrs = {"design_name": "hybrid-actuator", "sweep_spec_json": "{}", "failed_points": 0}
    if kind == "samples":
        n = 60
        inertia = rng.normal(48.6, 1.5, n)
        dv = {m: (("sample",), rng.normal(0.0, 1e-3, n), {"units": u}) for m, u in metrics.items()}
        dv["wings.right.inertia_zz"] = (("sample",), inertia * 1e-12,
                                        {"units": "kg m2", "design_unit": "mg*mm**2",
                                         "design_values": inertia.tolist(),
                                         "distribution": "normal(48.6, 1.5) mg*mm**2"})  # fmt: skip
        dv["success"] = (("sample",), np.ones(n, np.int8))
        dv["reason"] = (("sample",), np.full(n, "", dtype=str))
        ds = xr.Dataset(dv, coords={"sample": ("sample", np.arange(n))}, attrs=attrs)
    else:
        axes = [("drive.frequency", "Hz", [25.0, 30.0, 35.0], 1.0, "1 / s")]
        if kind == "slice":
            axes.append(("transmission.delta2", "um", [50.0], 1e-6, "m"))
        dims = tuple(a[0] for a in axes)
        shape = tuple(len(a[2]) for a in axes)
        coords = {k: (k, np.asarray(v) * f, {"units": su, "design_unit": u,
                                             "design_values": v}) for k, u, v, f, su in axes}  # fmt: skip
        dv = {m: (dims, rng.normal(0.0, 0.1, shape), {"units": u}) for m, u in metrics.items()}
        dv["success"] = (dims, np.ones(shape, np.int8))
        dv["reason"] = (dims, np.full(shape, "", dtype=str))
        ds = xr.Dataset(dv, coords=coords, attrs=attrs)
    path = tmp_path / f"{kind}.nc"
    ds.to_netcdf(path, engine="h5netcdf")
    return ds, path


def _sweep_problems(ds, path, out) -> list[str]:
    figs = sweep_figures(ds)
    problems = []
    for name, fig in figs.items():
        problems += figure_problems(fig, f"{path.stem}/{name}")
    written = plot_sweep(path, out_dir=out)
    for png in written:
        problems += _written(out, png.stem)
    return problems


def test_sweep_heatmap(hybrid_grid_sweep, tmp_path):
    ds, path = hybrid_grid_sweep
    assert not _sweep_problems(ds, path, tmp_path)
    figs = sweep_figures(ds)
    fig = figs["amplitude_difference"]
    ax = fig.axes[0]
    mesh = next(c for c in ax.collections if hasattr(c, "get_cmap") and c.get_array() is not None)
    assert mesh.get_cmap().name.startswith(style.DIVERGING)  # signed: centred on zero
    (x0, y0), (x1, y1) = mesh.get_datalim(ax.transData).get_points()
    fx = ds["drive.frequency"].attrs["design_values"]
    dy = ds["transmission.delta2"].attrs["design_values"]
    assert (x0, x1) == pytest.approx((min(fx), max(fx)))  # cells end at the sampled range
    assert (y0, y1) == pytest.approx((min(dy), max(dy)))
    assert "transmission.delta2" in ax.get_ylabel() and "[µm]" in ax.get_ylabel()
    mu = figs["max_floquet_multiplier"].axes[1].get_ylabel()  # the colour bar
    assert _text(mu).startswith("largest Floquet multiplier")


def test_sweep_line_and_slice(tmp_path):
    for kind in ("line", "slice"):
        ds, path = _synthetic(tmp_path, kind)
        assert not _sweep_problems(ds, path, tmp_path / kind)
    ds, _ = _synthetic(tmp_path, "slice")
    title = _text(sweep_figures(ds, ["stroke_pp_left"])["stroke_pp_left"].axes[0].get_title(
        loc="left"))  # fmt: skip
    assert "transmission.delta2 = 50 µm" in title  # where the other swept key is held


def test_sweep_histograms_count_in_integers(tmp_path):
    ds, path = _synthetic(tmp_path, "samples")
    assert not _sweep_problems(ds, path, tmp_path / "out")
    for fig in sweep_figures(ds).values():
        ticks = fig.axes[0].get_yticks()
        assert np.allclose(ticks, np.round(ticks))
