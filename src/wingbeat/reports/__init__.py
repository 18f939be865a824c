"""Reports: tables, figures and files made from study results only (no solver is called here).

:mod:`~wingbeat.reports.vehicle` has ``summary(run) -> dict`` (JSON-able, display units),
``figures(run) -> dict[str, Figure]`` and ``datasets(run) -> dict[str, xarray.Dataset]``
for every study result (handing crank-drive, differential-lock and control-sweep results
to their modules); :mod:`~wingbeat.reports.io` writes them, :mod:`~wingbeat.reports.sweep`
plots sweeps and :mod:`~wingbeat.reports.tec_design` the trailing-edge-control linkage design.
"""

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
