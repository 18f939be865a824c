"""The apparatus wing's flapping-axis torque against a recorded unsteady vortex-lattice
reference (issue 16, part 5).

Reference: ``benchmarks/vlm_apparatus/results.json`` — PteraSoftware 5.1.0's unsteady ring
vortex-lattice method, one 100 mm × 40 mm flat wing, root on the flapping axis, zero pitch,
φ = 30° sin(2π·5t), V∞ = 2, 5, 10 m/s, 16 × 6 panels, 100 steps per cycle, prescribed wake
kept whole, third cycle analysed (mesh and step convergence in that folder's README;
rerun with ``/tmp/ptera/bin/python benchmarks/vlm_apparatus/run_vlm.py``). The numbers are
recorded data; this test does not run the vortex-lattice code.

wingbeat's models, with the case's coefficient (C_N = 3.4 sin α), the same motion
(``analysis.prescribed_aero``): the quasi-steady closed form, and Peters' inflow on 16
strips (N = 8) with the added mass. The issue's criterion: the unsteady model closes at
least half of the quasi-steady model's gap to the reference, at every free stream.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from wingbeat.aero.added_mass import AddedMass
from wingbeat.aero.coefficients import NormalForceSine
from wingbeat.aero.quasi_steady import RHO_AIR, RectangularWingAero
from wingbeat.aero.unsteady import PetersStripWingAero
from wingbeat.analysis.prescribed_aero import prescribed_stroke_torque
from wingbeat.geometry.planform import Rectangular

RESULTS = Path(__file__).parents[2] / "benchmarks" / "vlm_apparatus" / "results.json"
SPAN, CHORD, AMPLITUDE, FREQUENCY, A_N = 0.1, 0.04, np.radians(30.0), 5.0, 3.4


@pytest.fixture(scope="module")
def reference():
    data = json.loads(RESULTS.read_text())
    assert data["provenance"]["version"] == "5.1.0"
    case = data["provenance"]["case"]
    assert (case["span_m"], case["chord_m"], case["rho_kg_m3"]) == (SPAN, CHORD, RHO_AIR)
    return {r["free_stream_m_s"]: r for r in data["reference"]}, data["convergence"]


@pytest.fixture(scope="module")
def wingbeat_peaks():
    plan = Rectangular(span=SPAN, chord=CHORD)
    r, c, w = plan.span_nodes(16)
    air = AddedMass.from_planform(plan, RHO_AIR)
    out = {}
    for v in (2.0, 5.0, 10.0):
        qs = RectangularWingAero(span=SPAN, chord=CHORD, a_N=A_N, v_inf=v)
        pet = PetersStripWingAero(r, c, w, NormalForceSine(A_N), v, RHO_AIR, 8, added_mass=air)
        res = [prescribed_stroke_torque(m, AMPLITUDE, FREQUENCY) for m in (qs, pet)]
        assert all(x.success for x in res)
        out[v] = tuple(x.peak_torque for x in res)
    return out


def test_reference_is_converged(reference):
    """The recorded mesh study (5 m/s) and step study (each speed) around the chosen
    16 × 6 panels, 100 steps per cycle, move the peak by ≤ 1 % (measured ≤ 0.92 %: halving
    the step at 2 m/s), and the reference is that chosen run."""
    refs, rows = reference

    def peak(v, mesh, steps):
        found = {r["peak_flap_axis_moment_N_m"] for r in rows
                 if r["free_stream_m_s"] == v and r["steps_per_cycle"] == steps
                 and [r["n_spanwise"], r["n_chordwise"]] == mesh}  # fmt: skip
        assert len(found) == 1, (v, mesh, steps, found)  # a setting run twice gives one value
        return found.pop()

    for v in (2.0, 5.0, 10.0):
        chosen = peak(v, [16, 6], 100)
        assert chosen == pytest.approx(refs[v]["peak_flap_axis_moment_N_m"], rel=1e-12)
        for steps in (50, 200):
            assert abs(peak(v, [16, 6], steps) / chosen - 1) <= 0.01, (v, steps)
    for mesh in ([10, 4], [24, 8]):
        assert abs(peak(5.0, mesh, 100) / peak(5.0, [16, 6], 100) - 1) <= 0.01, mesh


@pytest.mark.parametrize("v", [2.0, 5.0, 10.0])
def test_unsteady_model_closes_half_the_quasi_steady_gap(reference, wingbeat_peaks, v):
    refs, _ = reference
    vlm = refs[v]["peak_flap_axis_moment_N_m"]
    qs, unsteady = wingbeat_peaks[v]
    assert qs > vlm  # the quasi-steady model over-predicts (the premise)
    closed = 1 - abs(unsteady - vlm) / (qs - vlm)
    # measured 2026-12-24: 61 % (2 m/s), 91 % (5 m/s), 60 % (10 m/s)
    assert closed >= 0.5, (v, qs, unsteady, vlm, closed)
