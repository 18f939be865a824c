"""One unit per quantity in everything a case run writes (issue 14): the summary's keys
and the comparison table, every netCDF variable's attributes and every figure's axis
labels agree with the quantity registry (wingbeat.quantities). Uses the session's case
runs (``case_run`` in tests/conftest.py), so nothing is computed again."""

from __future__ import annotations

import pytest
import xarray as xr

from quantity_checks import dataset_problems, label_problems, summary_problems

CASES = ("apparatus", "drag-parity", "hybrid-actuator", "tec-free-play", "mfi-thorax")


@pytest.mark.parametrize("name", CASES)
def test_summary_files_and_figures_follow_the_registry(case_run, name):
    r = case_run(name)
    problems = summary_problems(r.summary)
    files = sorted(r.out.glob("*.nc"))
    assert files, "the run wrote no netCDF"
    for f in files:
        with xr.open_dataset(f, engine="h5netcdf") as ds:
            problems += dataset_problems(ds, f.name)
    assert r.figures, "the run kept no figures"
    for stem, fig in r.figures.items():
        for ax in fig.axes:
            for text in (ax.get_xlabel(), ax.get_ylabel()):
                problems += label_problems(text, f"{stem}.png")
    assert not problems, f"{len(problems)} disagreements:\n" + "\n".join(problems[:60])
