"""Studies: what a design is run for, built on the solvers of :mod:`wingbeat.analysis`.

:func:`wingbeat.studies.vehicle.run` runs what a design asks for: its periodic steady
state and cycle metrics (:mod:`~wingbeat.studies.flapping_cycle`), or, for a crank drive,
the crank-angle orbit and trade studies (:mod:`~wingbeat.studies.crank_drive`,
:mod:`~wingbeat.studies.crank_studies`), or the differential-lock study
(:mod:`~wingbeat.studies.differential_lock`) or the control studies
(:mod:`~wingbeat.studies.control_sweep`) when their ``[studies.*]`` table is present.
:func:`wingbeat.studies.vehicle.sweep_point` says how ``wingbeat sweep`` evaluates a point
(:mod:`~wingbeat.studies.sweep`); :mod:`~wingbeat.studies.calibration` fits values a paper
leaves out; :mod:`~wingbeat.studies.tec_design` sizes the trailing-edge-control linkage
(Choi's Fig. 2.8 and its free play). Studies return frozen result objects (SI);
:mod:`wingbeat.reports` turns them into tables, figures and files.
"""

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
