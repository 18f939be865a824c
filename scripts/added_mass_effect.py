"""The effect of added mass on the drag-parity and hybrid-actuator cases (issue 16, part 2).

Runs each case's design point twice — as bundled (no added mass, the papers' models) and
with ``aerodynamics.added_mass = true`` — through the same steady-state solver, and prints
one table (the units of ``wingbeat run``: deg, mN, µN·m, Hz), with the small-motion
natural frequencies at rest (eigenvalues of M⁻¹K at q = 0). Nothing else in either design
changes, so the calibrated values (fitted without added mass) are kept: the table shows
what the air's inertia does to the fitted design, not a refit.

    python scripts/added_mass_effect.py            # both cases, about 5 min warm on 2 cores
    python scripts/added_mass_effect.py --json F   # also write the numbers to F
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from wingbeat.cases import __file__ as _cases_file
from wingbeat.design.load import load_design
from wingbeat.studies import steady
from wingbeat.studies.flapping_cycle import flapping_cycle

CASES = Path(_cases_file).parent


def run(case: str, added_mass: bool) -> dict:
    """One steady cycle of ``case`` (a bundled TOML stem) with added mass on or off."""
    d = load_design(CASES / f"{case}.toml", {"aerodynamics.added_mass": added_mass})
    t0 = time.perf_counter()
    system = d.system
    q0 = jnp.zeros(len(system.coordinate_names))
    M = np.asarray(system.mass_matrix(q0))
    K = np.asarray(jax.hessian(system.potential_energy)(q0))
    natural_hz = np.sort(np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(M, K))))) / (2 * np.pi)
    sol = steady.solve(d.system, d.design.solver)
    cyc = flapping_cycle(d.system, sol)
    torque = cyc.aero_torque_B  # (n, wings, 3) [N m]
    return {
        "case": case,
        "added_mass": added_mass,
        "success": bool(sol.success),
        "stroke_pp_deg": np.degrees(cyc.stroke_pp).tolist(),
        "rotation_amplitude_deg": np.degrees(cyc.rotation_amplitude).tolist(),
        "rotation_lag_deg": np.degrees(cyc.rotation_lag).tolist(),
        "mean_lift_mN": (1e3 * cyc.mean_lift).tolist(),
        "peak_aero_torque_uNm": (1e6 * np.max(np.linalg.norm(torque, axis=-1), axis=0)).tolist(),
        "mean_torque_B_uNm": (1e6 * cyc.mean_torque_B).tolist(),  # yaw x, pitch y, roll z
        "natural_frequencies_at_rest_Hz": natural_hz.real.tolist(),
        "max_floquet_modulus": float(np.max(np.abs(cyc.floquet_multipliers))),
        "seconds": time.perf_counter() - t0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=None, help="write the rows to this file")
    ap.add_argument("--cases", nargs="*", default=["drag_parity", "hybrid_actuator"])
    args = ap.parse_args()
    rows = []
    for case in args.cases:
        for am in (False, True):
            print(f"{case}: added mass {'on' if am else 'off'} ...", flush=True)
            rows.append(run(case, am))
    keys = ["stroke_pp_deg", "rotation_amplitude_deg", "rotation_lag_deg", "mean_lift_mN",
            "peak_aero_torque_uNm"]  # fmt: skip
    for r in rows:
        cells = "  ".join(f"{k}=" + "/".join(f"{v:.4g}" for v in r[k]) for k in keys)
        mean = "/".join(f"{v:.4g}" for v in r["mean_torque_B_uNm"])
        nat = "/".join(f"{v:.4g}" for v in r["natural_frequencies_at_rest_Hz"])
        print(f"{r['case']:16s} added_mass={str(r['added_mass']):5s} ok={r['success']} {cells} "
              f"mean_torque_B(yaw/pitch/roll)={mean} natural_Hz={nat} "
              f"|mu|max={r['max_floquet_modulus']:.4f} ({r['seconds']:.0f} s)")  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
