"""One look for every figure wingbeat draws: sizes, fonts, colours and how it is saved.

- Sizes: :data:`ONE_COLUMN` (3.5 in) and :data:`TWO_COLUMN` (7.2 in) wide, the widths of
  a journal's single and double column, so a figure is printed at 100 % and its 8 pt
  text stays 8 pt.
- Colours: lines cycle through the Okabe–Ito palette (:data:`CYCLE`; distinguishable
  with the common colour-vision deficiencies), the left wing is always :data:`LEFT`, the
  right :data:`RIGHT`; maps are :data:`SEQUENTIAL` (viridis), or :data:`DIVERGING`
  centred on zero for a signed quantity (:func:`colormap`).
- Labels come from :mod:`wingbeat.quantities` (``quantity(name).label``, "long name
  [unit]"); an axis without a unit carries one of :data:`DIMENSIONLESS_LABELS`.

Nothing here changes the user's matplotlib: figures are made as
:class:`matplotlib.figure.Figure` on an Agg canvas (no pyplot figure manager, no backend
switch), and every figure function runs inside ``matplotlib.rc_context(RC)``
(:func:`styled`), which is undone when it returns. :func:`save` writes the PNG and the
vector PDF of a figure.
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import textwrap
import warnings
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import CenteredNorm, Normalize
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import ScaledTranslation

from wingbeat.quantities import QUANTITIES, Quantity

__all__ = [
    "CYCLE",
    "DIMENSIONLESS_LABELS",
    "DIVERGING",
    "FORMATS",
    "LEFT",
    "ONE_COLUMN",
    "OKABE_ITO",
    "RC",
    "RIGHT",
    "SEQUENTIAL",
    "SIDE_COLORS",
    "SIDE_STYLES",
    "SMALL",
    "TWO_COLUMN",
    "colormap",
    "deferred_layout",
    "figure",
    "finish",
    "fit_text",
    "integer_ticks",
    "legend_below",
    "no_data",
    "save",
    "styled",
]

ONE_COLUMN = 3.5  # in
TWO_COLUMN = 7.2  # in

#: Okabe & Ito (2008), "Color universal design"
OKABE_ITO = {
    "black": "#000000", "orange": "#E69F00", "sky blue": "#56B4E9",
    "bluish green": "#009E73", "yellow": "#F0E442", "blue": "#0072B2",
    "vermillion": "#D55E00", "reddish purple": "#CC79A7",
}  # fmt: skip
#: the line cycle (yellow last: it is faint on white)
CYCLE = [OKABE_ITO[c] for c in ("blue", "vermillion", "bluish green", "orange",
                                "reddish purple", "sky blue", "black", "yellow")]  # fmt: skip
LEFT, RIGHT = OKABE_ITO["blue"], OKABE_ITO["vermillion"]
SIDE_COLORS = (LEFT, RIGHT)
#: line styles of the left and right wing where both share an axes: dashed over solid,
#: so two wings that move alike stay visible
SIDE_STYLES = ("-", "--")
SEQUENTIAL = "viridis"
DIVERGING = "RdBu_r"  # blue below zero, red above; white at zero

#: text size of in-plot labels (contour labels, curve-end labels, annotations) [pt]
SMALL = 6.5

#: the file formats :func:`save` writes, with their options
FORMATS = {"png": {"dpi": 200}, "pdf": {}}

#: axis labels that need no unit: the registry's dimensionless quantities and the
#: categorical axes of bar charts
DIMENSIONLESS_LABELS = frozenset(
    [q.label for q in QUANTITIES.values() if q.unit == "1"] + ["trial", "control input"]
)

RC = {
    "font.family": "sans-serif",
    "font.sans-serif": ["DejaVu Sans"],
    "mathtext.fontset": "dejavusans",
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "figure.titlesize": 9,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": 7,
    "legend.title_fontsize": 7,
    "legend.framealpha": 0.9,
    "legend.borderaxespad": 0.4,
    "axes.prop_cycle": mpl.cycler(color=CYCLE),
    "axes.linewidth": 0.6,
    "axes.grid": True,
    "axes.axisbelow": True,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.5,
    "lines.linewidth": 1.2,
    "lines.markersize": 4,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "xtick.major.size": 3,
    "ytick.major.size": 3,
    "image.cmap": SEQUENTIAL,
    "figure.constrained_layout.h_pad": 0.03,
    "figure.constrained_layout.w_pad": 0.03,
    "pdf.fonttype": 42,  # TrueType in the PDF: text stays text, editable and searchable
    "svg.fonttype": "none",
    "savefig.bbox": "standard",  # the figure is laid out at its size; nothing is cropped
}


def figure(width: float = ONE_COLUMN, height: float | None = None, nrows=1, ncols=1, **kw):
    """A new ``(Figure, axes)`` of ``width`` × ``height`` inches with constrained layout,
    on its own Agg canvas (not registered with pyplot). ``height`` defaults to
    0.75 × ``width`` per row (at most 9 in); ``kw`` go to ``Figure.subplots``. Call it
    inside a :func:`styled` function so the figure gets :data:`RC`."""
    if height is None:
        height = min(9.0, 0.75 * width * nrows if width <= ONE_COLUMN else 2.6 * nrows)
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **kw)


_DEFERRED = contextvars.ContextVar("wingbeat_deferred_layout", default=False)


@contextlib.contextmanager
def deferred_layout():
    """Inside this block, :func:`styled` figure functions return their figures not yet
    laid out, and :func:`save` lays each out once, for what it holds by then. For a
    caller that adds to the figures before it saves them (the command line adds a
    case's citation under each): the layout made in the figure function would be made
    again (apparatus: 22 layout passes -> 11). Scoped like ``rc_context``: it changes
    nothing outside the block, and a figure drawn outside it is laid out as usual."""
    token = _DEFERRED.set(True)
    try:
        yield
    finally:
        _DEFERRED.reset(token)


def styled(fn):
    """Run the figure function ``fn`` inside ``rc_context(RC)`` and draw what it returns
    (a Figure or a dict of them) once inside it, so ticks and layout made lazily at
    draw time get the style too, and nothing of it outlives the call. Inside
    :func:`deferred_layout` it is not drawn here: :func:`save` lays it out."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with mpl.rc_context(RC), warnings.catch_warnings():
            # a first layout may collapse under a long label that fit_text then breaks
            warnings.filterwarnings("ignore", "constrained_layout not applied")
            out = fn(*args, **kwargs)
            if not _DEFERRED.get():
                for fig in out.values() if isinstance(out, dict) else [out]:
                    if fig is not None:
                        finish(fig)
        return out

    return wrapper


def finish(fig: Figure) -> None:
    """Lay ``fig`` out as it will be saved: draw it, break the texts that do not fit
    (:func:`fit_text`) and put the legends of :func:`legend_below` under their axes'
    labels, drawing again until nothing changes (at most a few times)."""
    fig.draw_without_rendering()
    for _ in range(6):
        moved = _place_legends(fig)
        if not fit_text(fig) and not moved:
            break
        fig.draw_without_rendering()
    # drawn as it is: the tick updates of the extents read since mark it stale, but
    # change nothing (a later change marks it stale again, so save() lays it out again)
    fig.stale = False


def legend_below(ax, handles=None, labels=None, **kw):
    """A legend centred under ``ax``, below its tick labels and x label, as part of the
    axes' layout box: constrained layout makes room for it, and a figure-wide line under
    the figure (``supxlabel``, e.g. a citation) goes below it instead of over it, which a
    figure legend placed "outside lower center" does not do."""
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    legend = ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0), **kw)
    legend._wingbeat_below = True
    return legend


def _place_legends(fig: Figure) -> bool:
    """Anchor each :func:`legend_below` legend a fixed distance (in inches, so a later
    change of the axes' height keeps it clear) under its axes' lowest label; True if one
    moved."""
    renderer = fig.canvas.get_renderer()
    moved = False
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None or not getattr(legend, "_wingbeat_below", False):
            continue
        legend.set_in_layout(False)
        depth = (ax.bbox.y0 - ax.get_tightbbox(renderer).y0) / fig.dpi + 0.04  # in
        legend.set_in_layout(True)
        if abs(depth - getattr(legend, "_wingbeat_depth", -1.0)) > 1e-3:
            offset = ScaledTranslation(0.0, -depth, fig.dpi_scale_trans)
            legend.set_bbox_to_anchor((0.5, 0.0), transform=ax.transAxes + offset)
            legend._wingbeat_depth = depth
            moved = True
    return moved


def _wrap(text: str, frac: float) -> str:
    """``text`` broken at spaces into lines of about ``frac`` of its length (never
    inside a ``$…$`` mathtext span)."""
    parts = text.split("$")
    for i in range(1, len(parts), 2):
        parts[i] = parts[i].replace(" ", "\N{NO-BREAK SPACE}")
    flat = "$".join(parts)
    width = max(12, int(len(flat) * frac))
    lines = textwrap.wrap(flat, width, break_long_words=False, break_on_hyphens=False)
    return "\n".join(lines).replace("\N{NO-BREAK SPACE}", " ")


def fit_text(fig: Figure) -> bool:
    """Break every axis label, colour-bar label and title that is longer than its axes
    (the figure, for the figure's title) into lines that fit; True if any was broken.
    Needs a drawn figure (the text extents). The room of an axes is its size as laid
    out, or, where constrained layout collapsed it, its grid cell's."""
    renderer = fig.canvas.get_renderer()
    changed = False

    def fit(t, room: float, vertical: bool = False) -> None:
        nonlocal changed
        original, frac = getattr(t, "_wingbeat_wrap", (t.get_text(), 1.0))
        if not original or not t.get_visible() or room <= 0:
            return
        if frac == 1.0 and "\n" in original:  # broken by its author: left as it is
            return
        box = t.get_window_extent(renderer)
        size = box.height if vertical else box.width
        if size > room:  # (again, if the layout has since given it less room)
            frac *= 0.94 * room / size
            t.set_text(_wrap(original, frac))
            t._wingbeat_wrap = (original, frac)
            changed = True

    W, H = fig.bbox.width, fig.bbox.height
    for ax in fig.axes:
        bb = ax.get_window_extent(renderer)
        w, h, x0, x1 = bb.width, bb.height, bb.x0, bb.x1
        spec = ax.get_subplotspec()
        if spec is not None:
            cell = spec.get_position(fig)
            if w < 0.25 * cell.width * W or h < 0.25 * cell.height * H:  # collapsed
                w, h = cell.width * W, cell.height * H
                x0, x1 = cell.x0 * W, cell.x1 * W
        fit(ax.xaxis.label, w)
        fit(ax.yaxis.label, h, vertical=True)
        fit(ax._left_title, W - x0 - 6)
        fit(ax.title, w + 2 * min(x0, W - x1) - 12)
        fit(ax._right_title, x1 - 6)
    if fig._suptitle is not None:
        fit(fig._suptitle, 0.96 * W)
    if fig._supxlabel is not None:  # broken here: matplotlib's wrap=True misjudges it at
        fig._supxlabel.set_wrap(False)  # another dpi and runs it past the edges
        fit(fig._supxlabel, 0.96 * W)
    return changed


def colormap(q: Quantity, values) -> tuple[str, Normalize]:
    """The map and normalisation of a colour scale showing ``values`` of quantity ``q``:
    diverging and centred on zero for a signed quantity whose values take both signs,
    sequential otherwise."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if q.signed and v.size and v.min() < 0 < v.max():
        return DIVERGING, CenteredNorm(vcenter=0.0)
    if v.size:
        return SEQUENTIAL, Normalize(float(v.min()), float(v.max()))
    return SEQUENTIAL, Normalize()


def integer_ticks(axis) -> None:
    """Integer-only ticks on ``axis`` (e.g. ``ax.yaxis`` of a histogram's counts)."""
    axis.set_major_locator(MaxNLocator(integer=True))


def no_data(ax, text: str) -> None:
    """An axes that shows no data but a verdict: no ticks, no frame, ``text`` centred
    (its axes are switched off, not emptied, so axes shared with it keep their ticks)."""
    ax.set_axis_off()
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes,
            color="0.3", style="italic", wrap=True)  # fmt: skip


def save(fig: Figure, base: str | Path) -> list[Path]:
    """Write ``fig`` as ``base.png`` and ``base.pdf`` (vector), laid out first
    (:func:`finish`) if it changed since it was last drawn; returns the paths."""
    base = Path(base)
    written = []
    with mpl.rc_context(RC), warnings.catch_warnings():
        warnings.filterwarnings("ignore", "constrained_layout not applied")
        if fig.stale:  # not laid out since its last change (e.g. a citation added)
            finish(fig)
        engine = fig.get_layout_engine()
        # laid out by finish: each file would otherwise run constrained layout again
        # (apparatus, profiled: 32 layout passes, 6.0 s -> 22 passes, 3.9 s)
        fig.set_layout_engine("none")
        try:
            for ext, kw in FORMATS.items():
                target = base.with_name(f"{base.name}.{ext}")
                fig.savefig(target, **kw)
                written.append(target)
        finally:
            fig.set_layout_engine(engine)
    return written
