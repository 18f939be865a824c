"""How a figure is laid out and written (wingbeat.reports.style): once for what it finally
holds, in the style wherever it is drawn, and without touching the user's matplotlib."""

import matplotlib as mpl
import numpy as np
import pytest

from wingbeat.reports import style


@style.styled
def _figure(label: str = "stroke angle [deg]"):
    fig, ax = style.figure()
    t = np.linspace(0.0, 1.0, 50)
    ax.plot(t, np.sin(2 * np.pi * t), label="left")
    ax.plot(t, np.cos(2 * np.pi * t), label="right")
    ax.set_xlabel("cycle phase")
    ax.set_ylabel(label)
    style.legend_below(ax, ncols=2)
    return fig


@pytest.fixture
def finishes(monkeypatch):
    """The figures :func:`style.finish` lays out, in order."""
    seen = []
    real = style.finish

    def counted(fig):
        seen.append(fig)
        real(fig)

    monkeypatch.setattr(style, "finish", counted)
    return seen


def test_deferred_figures_are_laid_out_once_with_what_is_added_after(tmp_path, finishes):
    with style.deferred_layout():
        fig = _figure()
        assert finishes == []  # not laid out by its function
        fig.supxlabel("After A. Author, a paper (2026)", fontsize=6)  # as a case's citation
        written = style.save(fig, tmp_path / "cycle")
    assert finishes == [fig]  # once, for the PNG and the PDF alike
    assert [p.name for p in written] == ["cycle.png", "cycle.pdf"]
    assert written[0].read_bytes().startswith(b"\x89PNG")
    assert written[1].read_bytes().startswith(b"%PDF")
    # laid out as saved: the legend below the x label, the citation below both, inside
    fig.draw_without_rendering()  # text positions of the last file's dpi, redrawn
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    legend = ax.get_legend().get_window_extent(renderer)
    xlabel = ax.xaxis.label.get_window_extent(renderer)
    citation = fig._supxlabel.get_window_extent(renderer)
    assert legend.y1 <= xlabel.y0 + 1.0
    assert citation.y1 <= legend.y0 + 1.0
    assert citation.y0 >= -1.0
    # tick labels made at the save's draw got the style
    assert {t.get_fontsize() for t in ax.get_xticklabels()} == {style.RC["xtick.labelsize"]}


def test_deferred_and_eager_figures_are_written_alike(tmp_path, finishes):
    """The same figure and citation give the same PNG whether the figure function laid
    it out (and save again, for the citation) or save alone did."""
    plain = _figure()
    style.save(plain, tmp_path / "plain")
    assert finishes == [plain]  # laid out by its function, unchanged since: not again
    finishes.clear()
    eager = _figure()
    assert finishes == [eager]  # outside deferred_layout: laid out by its function
    eager.supxlabel("After A. Author, a paper (2026)", fontsize=6)
    style.save(eager, tmp_path / "eager")
    assert finishes == [eager, eager]  # changed since: laid out again
    with style.deferred_layout():
        deferred = _figure()
    assert style._DEFERRED.get() is False  # scoped to the block
    deferred.supxlabel("After A. Author, a paper (2026)", fontsize=6)
    style.save(deferred, tmp_path / "deferred")
    a = mpl.image.imread(tmp_path / "eager.png")
    b = mpl.image.imread(tmp_path / "deferred.png")
    assert a.shape == b.shape
    # the legend's anchor is found by iteration from a different first layout: the two
    # may differ by a pixel's antialiasing at its edges, nowhere by more
    assert np.mean(np.any(np.abs(a - b) > 0.02, axis=-1)) < 0.01


def test_a_long_label_is_broken_to_fit_in_either_mode(tmp_path):
    long = "the stroke angle of the left wing relative to the body, in the stroke plane [deg]"
    with style.deferred_layout():
        deferred = _figure(long)
        style.save(deferred, tmp_path / "long")
    for fig in (_figure(long), deferred):
        label = fig.axes[0].yaxis.label
        assert "\n" in label.get_text()
        assert label.get_text().replace("\n", " ") == long
        renderer = fig.canvas.get_renderer()
        assert label.get_window_extent(renderer).height <= fig.axes[0].bbox.height + 1.0


def test_the_style_stays_inside(tmp_path):
    before = dict(mpl.rcParams)
    with style.deferred_layout():
        style.save(_figure(), tmp_path / "f")
    style.save(_figure(), tmp_path / "g")
    assert dict(mpl.rcParams) == before
    pdf = (tmp_path / "f.pdf").read_bytes()
    assert b"/Type3" not in pdf  # TrueType text (pdf.fonttype 42), editable
