"""Thrust of the thesis's vehicle: rigid and twisting wings, quasi-steady and Peters inflow (issue 16, part 6).

Runs the tec-free-play design (70 mm wing, ±82°, 24 Hz) and its 125 mm test wing (11.4 Hz)
at zero twist through the same steady-state solver with

- ``rigid + QS``: the bundled model (the lumped passive-rotation blade element);
- ``rigid + Peters``: ``aerodynamics.inflow = "peters"`` — the same blade element on
  strips with Peters' finite-state inflow on each (docs/models.md section 38);

both on the bundled (QS-calibrated) root stiffness, and — with ``--recalibrate`` — Peters
again with the root stiffness recalibrated to the same 45° mid-stroke angle of attack.
``--flexible`` adds the twisting wing (``[wings.twist]``, 4 elements, GJ = 0.43 mN·m², docs/
models.md section 39) with both aerodynamics; with ``--convergence`` also 2 and 8 elements
and GJ halved and doubled. ``--convergence`` adds the strip-count and inflow-state-count
series. Prints one table
(gf, deg) and optionally writes the numbers as JSON. Each new model structure compiles once
(≈ 45 s); a warm Peters steady state takes ≈ 12 s on 2 cores.

    python scripts/tec_unsteady_thrust.py [--recalibrate] [--flexible] [--convergence] [--json F]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from wingbeat.cases import CASES
from wingbeat.design.load import load_design
from wingbeat.reports.tec_vehicle import GF
from wingbeat.studies.tec_vehicle import (
    calibrate_root_stiffness,
    design_shoulders,
    steady_cycle,
    with_twists,
)

PATH = CASES["tec-free-play"].design_path
WINGS = {
    "70 mm, 24 Hz": {},
    "125 mm, 11.4 Hz": {"wings.span": "125 mm", "wings.chord": "57 mm",
                        "drive.frequency": "11.4 Hz",
                        "wings.rotation.hinge_stiffness": "16.36137 mN*m/rad"},
}  # fmt: skip
GJ = 0.43  # mN·m²: the 1 mm carbon rod, G = 4.4 GPa (tec_free_play.toml)
THESIS_GF = {"70 mm, 24 Hz": "6.0 (thesis), 6.4 (3-D FSI)",
             "125 mm, 11.4 Hz": "17.54 (thesis), 18.84 (measured)"}  # fmt: skip


def run(wing: str, aero: dict, stiffness=None) -> dict:
    """One zero-twist steady cycle of ``wing`` with ``aero`` overrides (design-file keys)."""
    over = {**WINGS[wing], **aero, "studies": {}}  # the trial alone
    if stiffness is not None:
        over["wings.rotation.hinge_stiffness"] = f"{stiffness * 1e3:.6f} mN*m/rad"
    r = load_design(PATH, over)
    t0 = time.perf_counter()
    c = steady_cycle(with_twists(r.system, 0.0, 0.0), r.design.solver, design_shoulders(r.design))
    return {"wing": wing, "aero": aero, "converged": bool(c.success),
            "root_stiffness_mNm_per_rad": float(r.design.wings.rotation.hinge_stiffness * 1e3),
            "thrust_gf": c.thrust * GF,
            "mid_stroke_aoa_deg": float(np.degrees(np.mean(c.mid_stroke_angle_of_attack))),
            "pitch_amplitude_deg": float(np.degrees(np.mean(c.pitch_amplitude))),
            "mean_stroke_power_mW": c.mean_stroke_power * 1e3,
            "tip_twist_deg": (float(np.degrees(np.mean(np.ptp(c.outputs["tip_twist"], axis=0)) / 2))
                              if "tip_twist" in c.outputs else 0.0),
            "seconds": time.perf_counter() - t0}  # fmt: skip


def recalibrated(wing: str, aero: dict) -> dict:
    """Peters with the root stiffness recalibrated to the bundled 45° target."""
    r = load_design(PATH, {**WINGS[wing], **aero, "studies": {}})
    k0 = r.design.wings.rotation.hinge_stiffness
    k, aoa, msg, ok = calibrate_root_stiffness(r, np.radians(45.0), k0)
    out = run(wing, aero, stiffness=k)
    out["calibration"] = msg
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recalibrate", action="store_true")
    ap.add_argument("--convergence", action="store_true")
    ap.add_argument("--flexible", action="store_true")
    ap.add_argument("--json", metavar="F")
    a = ap.parse_args(argv)
    rows = []
    for wing in WINGS:
        rows.append(("rigid + QS", run(wing, {})))
        rows.append(("rigid + Peters", run(wing, {"aerodynamics.inflow": "peters"})))
        if a.recalibrate:
            rows.append(("rigid + Peters, root recalibrated to 45°",
                         recalibrated(wing, {"aerodynamics.inflow": "peters"})))  # fmt: skip
        if a.flexible:
            cases = [(4, GJ)]
            if a.convergence:
                cases += [(2, GJ), (8, GJ), (4, GJ / 2), (4, 2 * GJ)]
            for n, gj in cases:
                twist = {"wings.twist": {"elements": n, "torsional_rigidity": f"{gj!r} mN*m**2"}}
                tag = f"{n} el., GJ {gj:g} mN·m²"
                rows.append((f"twisting + QS, {tag}", run(wing, twist)))
                rows.append((f"twisting + Peters, {tag}",
                             run(wing, {**twist, "aerodynamics.inflow": "peters"})))  # fmt: skip
        if a.convergence:
            for n in (4, 16):
                rows.append((f"rigid + Peters, {n} strips",
                             run(wing, {"aerodynamics.inflow": "peters", "aerodynamics.strips": n})))  # fmt: skip
            for n in (4, 12):
                rows.append((f"rigid + Peters, N = {n}", run(wing, {
                    "aerodynamics.inflow": "peters", "aerodynamics.inflow_states": n})))  # fmt: skip
    print(
        f"{'wing':<17}{'model':<44}{'thrust [gf]':>12}{'thesis [gf]':>34}"
        f"{'AoA [deg]':>10}{'pitch [deg]':>12}{'tip twist':>10}{'k [mN·m/rad]':>14}"
    )
    for model, r in rows:
        print(
            f"{r['wing']:<17}{model:<44}{r['thrust_gf']:>12.2f}{THESIS_GF[r['wing']]:>34}"
            f"{r['mid_stroke_aoa_deg']:>10.1f}{r['pitch_amplitude_deg']:>12.1f}"
            f"{r['tip_twist_deg']:>10.1f}"
            f"{r['root_stiffness_mNm_per_rad']:>14.4f}"
            + ("" if r["converged"] else "  NOT CONVERGED")
        )
    if a.json:
        with open(a.json, "w") as f:
            json.dump([{"model": m, **r} for m, r in rows], f, indent=1)


if __name__ == "__main__":
    main()
