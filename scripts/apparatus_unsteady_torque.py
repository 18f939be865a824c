"""Flapping-axis torque of the apparatus wing in a free stream: quasi-steady against
Peters-strip unsteady aerodynamics (issue 16, parts 3 and 5).

The wing of the apparatus case (100 mm × 40 mm plate, root on the stroke axis, held at
90°) flaps with the prescribed stroke φ(t) = 30° sin(2π·5 Hz·t) in an in-plane free stream
of 2, 5 and 10 m/s. For each speed the script prints the peak over the steady cycle of the
resisting torque about the stroke axis per wing [mN·m], from

- ``quasi-steady``: the closed form of Rayman, Jawad & Vejdani (C_N = a_N sin α);
- ``peters``: the same strips with Peters' finite-state inflow (``aero/unsteady.py``),
  the inflow states integrated along the prescribed motion from rest for 30 cycles;
- ``peters + added mass``: plus the air's inertia (section 36), ``I_a,yy φ̈``;

each with C_N = a_N sin α for a_N = 3.4 (the case's value) and a_N = 2π (attached-flow
thin-airfoil theory, the vortex-lattice method's physics). ``--json F`` writes the rows.

    python scripts/apparatus_unsteady_torque.py    # about 1 min on 2 cores
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from wingbeat.aero.added_mass import AddedMass
from wingbeat.aero.coefficients import NormalForceSine
from wingbeat.aero.quasi_steady import RHO_AIR, RectangularWingAero
from wingbeat.aero.unsteady import PetersStripWingAero
from wingbeat.analysis.prescribed_aero import prescribed_stroke_torque
from wingbeat.geometry.planform import Rectangular

SPAN, CHORD = 0.100, 0.040  # [m]
AMPLITUDE, FREQUENCY = np.radians(30.0), 5.0  # [rad], [Hz]
SPEEDS = (2.0, 5.0, 10.0)  # [m/s]
# cycles from rest, samples in the last one. The slowest inflow mode decays at 0.036 U/b
# for N = 8 (0.017 for N = 12): a time constant of 0.28 s (0.6 s) at 2 m/s, so 30 cycles
# (6 s) leave e^-21 (e^-10) of the start.
CYCLES, SAMPLES = 30, 400


def rows(strips: int = 32, inflow_states: int = 8, speeds=SPEEDS, a_ns=(3.4, 2 * np.pi)):
    """One row per (a_N, free stream): peak torques [N m] of the three models."""
    plan = Rectangular(span=SPAN, chord=CHORD)
    r, c, w = plan.span_nodes(strips)
    air = AddedMass.from_planform(plan, RHO_AIR)
    out = []
    for a_n in a_ns:
        for v in speeds:
            qs = RectangularWingAero(span=SPAN, chord=CHORD, a_N=a_n, v_inf=v)
            pet = PetersStripWingAero(r, c, w, NormalForceSine(a_n), v, RHO_AIR, inflow_states)
            pet_am = PetersStripWingAero(r, c, w, NormalForceSine(a_n), v, RHO_AIR,
                                         inflow_states, added_mass=air)  # fmt: skip
            res = [prescribed_stroke_torque(m, AMPLITUDE, FREQUENCY, CYCLES, SAMPLES)
                   for m in (qs, pet, pet_am)]  # fmt: skip
            assert all(x.success for x in res), [x.message for x in res]
            out.append({
                "a_N": a_n, "free_stream_m_s": v, "strips": strips, "inflow_states": inflow_states,
                "peak_quasi_steady_N_m": res[0].peak_torque,
                "peak_peters_N_m": res[1].peak_torque,
                "peak_peters_added_mass_N_m": res[2].peak_torque,
                "reduced_frequency": float(2 * np.pi * FREQUENCY * CHORD / 2 / v),
            })  # fmt: skip
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--strips", type=int, default=32)
    ap.add_argument("--inflow-states", type=int, default=8)
    args = ap.parse_args()
    table = rows(args.strips, args.inflow_states)
    print(
        f"{'a_N':>6} {'V [m/s]':>8} {'k':>6} {'QS [mN m]':>10} {'Peters':>10} {'+ added mass':>13}"
    )
    for r in table:
        print(f"{r['a_N']:6.3f} {r['free_stream_m_s']:8.1f} {r['reduced_frequency']:6.3f} "
              f"{1e3 * r['peak_quasi_steady_N_m']:10.4f} {1e3 * r['peak_peters_N_m']:10.4f} "
              f"{1e3 * r['peak_peters_added_mass_N_m']:13.4f}")  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps(table, indent=1))


if __name__ == "__main__":
    main()
