"""UVLM reference for the "apparatus" wing: flapping-axis moment (issue 16, part 5).

What it computes
----------------
A flat rectangular wing (span b = 100 mm root to tip, chord c = 40 mm, zero thickness,
zero pitch, no camber) with its root on the flapping axis, rolling ("flapping") about an
axis through the root leading-edge point that is parallel to the free stream, with stroke
angle

    phi(t) = 30 deg * sin(2 pi * 5 Hz * t)        (t = 0 .. n_cycles / 5 Hz),

in a free stream V_inf = 2, 5 and 10 m/s of air (rho = 1.225 kg/m^3), solved with the
unsteady ring vortex lattice method (UVLM) of PteraSoftware 5.1.0
(``UnsteadyRingVortexLatticeMethodSolver``, prescribed wake). One wing only: type 1
symmetry in PteraSoftware (``symmetric=False, mirror_only=False``), so there is no mirror
image and the root edge is a free edge (it sheds its own edge vortex, like a single wing
on a rig in open air). For each run the script records the time history of the
aerodynamic moment about the flapping axis, M_flap(t), and its peak |M_flap| over the
last simulated flap period (the first periods carry the impulsive-start transient).

It also runs a mesh-convergence study and a time-step-convergence study at
V_inf = 5 m/s, a time-step check at 2 and 10 m/s, and (optionally) a free-wake check, and
writes everything to ``results.json`` next to this file. A hand quasi-steady strip
estimate (thin-airfoil theory, no wingbeat code) is computed for comparison.

Run (from /work/main):

    /tmp/ptera/bin/python benchmarks/vlm_apparatus/run_vlm.py            # full study
    /tmp/ptera/bin/python benchmarks/vlm_apparatus/run_vlm.py --quick    # final runs only
    /tmp/ptera/bin/python benchmarks/vlm_apparatus/run_vlm.py --quick --no-reference \
        --free-wake-check --v2-coupled-check \
        --out benchmarks/vlm_apparatus/results_supplementary.json

Frames and sign conventions
---------------------------
PteraSoftware "geometry axes" G of the (only) airplane: +x_G aft (downstream), +y_G to
starboard, +z_G up; origin = the airplane's CG point Cg, which is set at (0, 0, 0). The
wing's leading-edge root point is placed at Cg (``Ler_Gs_Cgs = 0``) and its wing axes
coincide with G at phi = 0 (``angles_Gs_to_Wn_ixyz = 0``): chord along +x_G, span along
+y_G (root at y = 0, tip at y = 0.1 m). The operating point has alpha = beta = 0, so the
free-stream velocity (air relative to the wing) is ``vInf_GP1__E = (V, 0, 0)`` in G:
along +x_G, parallel to the chord and perpendicular to the span.

Flapping: ``WingMovement(ampAngles_Gs_to_Wn_ixyz=(30, 0, 0), periodAngles=(0.2, 0, 0),
spacing "sine", phase 0)`` -> the wing-axes angle about x_G is 30 sin(2 pi t / 0.2) deg,
rotating about the leading-edge root point (``rotationPointOffset_Gs_Ler = 0``). The
script checks that phi > 0 lifts the tip (+z_G): phi is a right-handed rotation about
+x_G (the downstream direction).

Moment sign: M_flap is the x_G component of the aerodynamic moment, i.e. positive in the
sense of increasing phi (right-hand rule about +x_G, tip-up). An aerodynamic moment that
opposes the stroke (damping) therefore has the sign opposite to dphi/dt; the script
reports the correlation so this can be checked. The quantity of interest is |M_flap|.

How the flapping-axis moment is extracted
-----------------------------------------
PteraSoftware's ``_calculate_loads`` computes, for every panel, Kutta-Joukowski forces on
the four legs of its ring vortex plus the unsteady (d Gamma/dt) term, and the moments of
those forces as r x F with r the leg centres / collocation points "in the first
Airplane's geometry axes, relative to the first Airplane's CG" (``..._GP1_CgP1``).
``_functions.process_solver_loads`` stores them per panel as
``panel.moments_GP1_CgP1`` and, rotated to wind axes, as ``airplane.moments_W_CgP1``
(per time step, on ``solver.steady_problems[step].airplanes[0]``). The reference point is
Cg, which is the root leading-edge point, which lies on the flapping axis; the moment
about the axis is the component along the axis direction +x_G, and it does not depend on
which point of the axis is taken as reference (shifting the reference point along x_G
changes only the y and z components). So

    M_flap(step) = sum over panels of panel.moments_GP1_CgP1[0]          (primary)

and, as a cross-check, the script also rotates ``airplane.moments_W_CgP1`` back to G with
``operating_point.T_pas_W_CgP1_to_GP1_CgP1`` (here W = (-x_G, +y_G, -z_G), so
M_W[0] = -M_flap) and asserts both agree. Loads are computed at every step
(``only_final_results=False``).

Wake: prescribed wake (``run(prescribed_wake=True)``): shed ring vortices convect with
the free stream only; the whole wake is kept (no truncation, ``max_wake_rows=None``).
The script's ``--free-wake-check`` reruns one coarse case with a free wake for comparison.

Time step: ``delta_time = T / steps_per_cycle`` with T = 0.2 s; ``num_steps =
n_cycles * steps_per_cycle + 1``, so the last period is steps (n_cycles - 1) *
steps_per_cycle .. n_cycles * steps_per_cycle inclusive (both ends, phi = 0).

Software: PteraSoftware 5.1.0 (``pip install pterasoftware==5.1.0`` in its own venv,
/tmp/ptera; Python 3.11). Runtime: on the 2-core reference machine (shared with another
heavy job), one 16x6-panel, 100-steps-per-cycle, 3-cycle run takes ~23 s; 200 steps per
cycle ~80 s (cost grows ~ steps^2 because the wake grows). The full study took 435 s
(7.3 min); ``--quick`` (the three final runs) ~75 s. Numba kernels are cached on disk,
so the JIT warm-up was 0.4 s here (it can be tens of seconds on a fresh install). The
measured wall time of every run is written to results.json.

Quasi-steady estimate (independent of wingbeat)
-----------------------------------------------
Strip theory with 2-D attached-flow thin-airfoil lift, at the instant of peak
dphi/dt (phi = 0, dphi/dt = phi0 * 2 pi f): strip at radius r sees
U^2 = V^2 + (r dphi/dt)^2 and alpha = atan(r dphi/dt / V); normal force per span
dN/dr = 1/2 rho 2 pi sin(alpha) U^2 c; M_qs = int_0^b r dN/dr dr (Gauss-Legendre). No
finite-span, no tip loss, no unsteady (wake) lift deficiency, no added mass (zero at
this instant anyway since d2phi/dt2 = 0).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import logging
import math
import os
import platform
import sys
import time
from importlib.metadata import version as _pkg_version

import numpy as np
import pterasoftware as ps

HERE = os.path.dirname(os.path.abspath(__file__))

# --- the case (issue 16, part 5) ---
SPAN_M = 0.100
CHORD_M = 0.040
FLAP_AMP_DEG = 30.0
FLAP_FREQ_HZ = 5.0
PERIOD_S = 1.0 / FLAP_FREQ_HZ
RHO = 1.225
SPEEDS = (2.0, 5.0, 10.0)

# --- numerical settings ---
N_CYCLES = 3
# chosen (converged) setting, see README / results.json "convergence"
CHOSEN_MESH = (16, 6)  # (spanwise, chordwise) panels
CHOSEN_STEPS_PER_CYCLE = 100
SPANWISE_SPACING = "cosine"  # clusters panels at both free edges (root and tip)
CHORDWISE_SPACING = "uniform"  # PteraSoftware recommends uniform for unsteady runs

MESH_STUDY = [(6, 2), (10, 4), (16, 6), (24, 8)]
MESH_STUDY_STEPS = 100
DT_STUDY = [50, 100, 200]
FREE_WAKE_CHECK = (5.0, 10, 4, 50)  # (V, spanwise, chordwise, steps per cycle)
# V = 2 m/s: refine chordwise mesh and time step together (wake/bound panel length ~1)
V2_COUPLED_CHECK = [(2.0, 16, 12, 120)]


def build_problem(v_inf, n_span, n_chord, steps_per_cycle, n_cycles=N_CYCLES):
    """Build the PteraSoftware UnsteadyProblem for one run."""
    # Symmetric NACA 4-digit section: the VLM only uses its mean camber line, which is
    # flat, so the wing is a zero-thickness flat plate.
    airfoil = ps.geometry.airfoil.Airfoil(name="naca0012")
    root = ps.geometry.wing_cross_section.WingCrossSection(
        airfoil=airfoil,
        num_spanwise_panels=n_span,
        chord=CHORD_M,
        Lp_Wcsp_Lpp=(0.0, 0.0, 0.0),
        angles_Wcsp_to_Wcs_ixyz=(0.0, 0.0, 0.0),
        spanwise_spacing=SPANWISE_SPACING,
    )
    tip = ps.geometry.wing_cross_section.WingCrossSection(
        airfoil=airfoil,
        num_spanwise_panels=None,
        chord=CHORD_M,
        Lp_Wcsp_Lpp=(0.0, SPAN_M, 0.0),
        angles_Wcsp_to_Wcs_ixyz=(0.0, 0.0, 0.0),
    )
    wing = ps.geometry.wing.Wing(
        wing_cross_sections=[root, tip],
        name="apparatus wing",
        Ler_Gs_Cgs=(0.0, 0.0, 0.0),  # root leading edge at the reference point Cg
        angles_Gs_to_Wn_ixyz=(0.0, 0.0, 0.0),
        symmetric=False,  # one wing, no mirror (type 1 symmetry)
        mirror_only=False,
        num_chordwise_panels=n_chord,
        chordwise_spacing=CHORDWISE_SPACING,
    )
    airplane = ps.geometry.airplane.Airplane(
        wings=[wing], name="apparatus", Cg_GP1_CgP1=(0.0, 0.0, 0.0)
    )
    op = ps.operating_point.OperatingPoint(rho=RHO, vCg__E=float(v_inf), alpha=0.0, beta=0.0)
    wcs_movements = [
        ps.movements.wing_cross_section_movement.WingCrossSectionMovement(
            base_wing_cross_section=wcs
        )
        for wcs in wing.wing_cross_sections
    ]
    wing_movement = ps.movements.wing_movement.WingMovement(
        base_wing=wing,
        wing_cross_section_movements=wcs_movements,
        ampAngles_Gs_to_Wn_ixyz=(FLAP_AMP_DEG, 0.0, 0.0),
        periodAngles_Gs_to_Wn_ixyz=(PERIOD_S, 0.0, 0.0),
        spacingAngles_Gs_to_Wn_ixyz=("sine", "sine", "sine"),
        phaseAngles_Gs_to_Wn_ixyz=(0.0, 0.0, 0.0),
        rotationPointOffset_Gs_Ler=(0.0, 0.0, 0.0),
    )
    airplane_movement = ps.movements.airplane_movement.AirplaneMovement(
        base_airplane=airplane, wing_movements=[wing_movement]
    )
    op_movement = ps.movements.operating_point_movement.OperatingPointMovement(
        base_operating_point=op
    )
    movement = ps.movements.movement.Movement(
        airplane_movements=[airplane_movement],
        operating_point_movement=op_movement,
        delta_time=PERIOD_S / steps_per_cycle,
        num_steps=n_cycles * steps_per_cycle + 1,
        max_wake_rows=None,  # keep the whole wake
    )
    return ps.problems.UnsteadyProblem(movement=movement, only_final_results=False)


def run_case(
    v_inf,
    n_span,
    n_chord,
    steps_per_cycle,
    n_cycles=N_CYCLES,
    prescribed_wake=True,
    keep_history=True,
):
    """Run one UVLM case; return a dict with the flap-axis moment history and peaks."""
    t_build = time.perf_counter()
    problem = build_problem(v_inf, n_span, n_chord, steps_per_cycle, n_cycles)
    solver = ps.unsteady_ring_vortex_lattice_method.UnsteadyRingVortexLatticeMethodSolver(problem)
    t0 = time.perf_counter()
    solver.run(prescribed_wake=prescribed_wake, calculate_streamlines=False, show_progress=False)
    t1 = time.perf_counter()

    dt = problem.delta_time
    n_steps = problem.num_steps
    times = np.arange(n_steps) * dt
    m_flap = np.zeros(n_steps)
    m_flap_from_w = np.zeros(n_steps)
    f_z = np.zeros(n_steps)
    tip_z = np.zeros(n_steps)
    phi_model = np.zeros(n_steps)
    for step in range(n_steps):
        sp = problem.steady_problems[step]
        airplane = sp.airplanes[0]
        wing = airplane.wings[0]
        panels = np.ravel(wing.panels)
        m_g = np.sum([p.moments_GP1_CgP1 for p in panels], axis=0)
        f_g = np.sum([p.forces_GP1 for p in panels], axis=0)
        r_w_to_g = sp.operating_point.T_pas_W_CgP1_to_GP1_CgP1[:3, :3]
        m_g_from_w = r_w_to_g @ np.asarray(airplane.moments_W_CgP1)
        m_flap[step] = m_g[0]
        m_flap_from_w[step] = m_g_from_w[0]
        f_z[step] = f_g[2]
        # tip trailing corner of the outermost leading-edge-row panel (geometry check)
        tip_z[step] = wing.panels[0, -1].Frpp_GP1_CgP1[2]
        phi_model[step] = wing.angles_Gs_to_Wn_ixyz[0]

    scale = max(1e-30, float(np.max(np.abs(m_flap))))
    assert np.max(np.abs(m_flap - m_flap_from_w)) <= 1e-9 * scale, "W->G moment mismatch"
    phi_expected = FLAP_AMP_DEG * np.sin(2 * np.pi * FLAP_FREQ_HZ * times)
    assert np.allclose(phi_model, phi_expected, atol=1e-9), "stroke angle mismatch"
    assert np.all(
        np.sign(tip_z[np.abs(phi_expected) > 1]) == np.sign(phi_expected[np.abs(phi_expected) > 1])
    ), "phi>0 must lift tip"

    spc = steps_per_cycle
    last = slice((n_cycles - 1) * spc, n_cycles * spc + 1)
    prev = slice((n_cycles - 2) * spc, (n_cycles - 1) * spc + 1)
    phidot = (
        np.deg2rad(FLAP_AMP_DEG)
        * 2
        * np.pi
        * FLAP_FREQ_HZ
        * np.cos(2 * np.pi * FLAP_FREQ_HZ * times)
    )
    i_pk = last.start + int(np.argmax(np.abs(m_flap[last])))
    out = {
        "free_stream_m_s": float(v_inf),
        "n_spanwise": int(n_span),
        "n_chordwise": int(n_chord),
        "steps_per_cycle": int(spc),
        "n_cycles": int(n_cycles),
        "delta_time_s": float(dt),
        "wake_panel_length_over_bound_panel_chord": float(v_inf * dt / (CHORD_M / n_chord)),
        "prescribed_wake": bool(prescribed_wake),
        "peak_flap_axis_moment_N_m": float(np.max(np.abs(m_flap[last]))),
        "peak_time_in_period_s": float(times[i_pk] - (n_cycles - 1) * PERIOD_S),
        "peak_phi_deg": float(phi_expected[i_pk]),
        "peak_prev_period_N_m": float(np.max(np.abs(m_flap[prev]))),
        "mean_flap_axis_moment_last_period_N_m": float(
            np.trapezoid(m_flap[last], dx=dt) / PERIOD_S
        ),
        "corr_moment_vs_phidot_last_period": float(np.corrcoef(m_flap[last], phidot[last])[0, 1]),
        "peak_normal_force_last_period_N": float(np.max(np.abs(f_z[last]))),
        "runtime_solve_s": round(t1 - t0, 2),
        "runtime_total_s": round(t1 - t_build, 2),
    }
    if keep_history:
        out["time_s"] = [float(x) for x in (times[last] - (n_cycles - 1) * PERIOD_S)]
        out["phi_deg"] = [float(x) for x in phi_expected[last]]
        out["moment_N_m"] = [float(x) for x in m_flap[last]]
    return out


def quasi_steady_peak_moment(v_inf, n_gauss=200):
    """Hand strip-theory estimate at peak dphi/dt (see module docstring)."""
    phidot = math.radians(FLAP_AMP_DEG) * 2 * math.pi * FLAP_FREQ_HZ
    x, w = np.polynomial.legendre.leggauss(n_gauss)
    r = 0.5 * SPAN_M * (x + 1.0)
    w = 0.5 * SPAN_M * w
    u_n = r * phidot
    alpha = np.arctan2(u_n, v_inf)
    dn_dr = 0.5 * RHO * 2 * math.pi * np.sin(alpha) * (v_inf**2 + u_n**2) * CHORD_M
    return {
        "free_stream_m_s": float(v_inf),
        "peak_phidot_rad_s": phidot,
        "tip_speed_m_s": SPAN_M * phidot,
        "tip_alpha_eff_deg": math.degrees(math.atan2(SPAN_M * phidot, v_inf)),
        "qs_peak_flap_axis_moment_N_m": float(np.sum(w * r * dn_dr)),
    }


# what a run reports about its last period, besides its settings and its peak
_PEAK_KEYS = (
    "peak_prev_period_N_m",
    "peak_time_in_period_s",
    "peak_phi_deg",
    "mean_flap_axis_moment_last_period_N_m",
    "corr_moment_vs_phidot_last_period",
    "peak_normal_force_last_period_N",
    "runtime_solve_s",
    "runtime_total_s",
)


def _row(r):
    keys = (
        "free_stream_m_s",
        "n_spanwise",
        "n_chordwise",
        "steps_per_cycle",
        "n_cycles",
        "delta_time_s",
        "wake_panel_length_over_bound_panel_chord",
        "prescribed_wake",
        "peak_flap_axis_moment_N_m",
        *_PEAK_KEYS,
    )
    return {k: r[k] for k in keys}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="only the final runs at 2, 5, 10 m/s (no convergence study)",
    )
    ap.add_argument(
        "--free-wake-check",
        action="store_true",
        help="also run a coarse free-wake vs prescribed-wake comparison",
    )
    ap.add_argument(
        "--v2-coupled-check",
        action="store_true",
        help="also run the V = 2 m/s chordwise-and-time refinement check",
    )
    ap.add_argument(
        "--no-reference",
        action="store_true",
        help="skip the final 2/5/10 m/s runs (use with --quick --free-wake-check --out other.json)",
    )
    ap.add_argument("--out", default=os.path.join(HERE, "results.json"))
    args = ap.parse_args(argv)

    logging.getLogger("pterasoftware").setLevel(logging.WARNING)
    t_start = time.perf_counter()

    def log(msg):
        print(msg, flush=True)

    # Warm-up (Numba JIT compilation) so that per-run timings exclude compilation.
    tw = time.perf_counter()
    run_case(5.0, 2, 1, 10, n_cycles=2, keep_history=False)
    jit_s = time.perf_counter() - tw
    log(f"warm-up (JIT) {jit_s:.1f} s")

    convergence = []
    cache = {}

    def go(study, v, ns, nc, spc, prescribed=True):
        key = (v, ns, nc, spc, prescribed)
        if key not in cache:
            cache[key] = run_case(v, ns, nc, spc, prescribed_wake=prescribed)
        r = cache[key]
        row = {"study": study, **_row(r)}
        convergence.append(row)
        log(
            f"{study:>10s} V={v:4.1f} mesh {ns}x{nc} spc {spc} wake "
            f"{'prescribed' if prescribed else 'free'}: peak {r['peak_flap_axis_moment_N_m']:.6e} N m "
            f"(prev period {r['peak_prev_period_N_m']:.6e}), solve {r['runtime_solve_s']} s"
        )
        return r

    if not args.quick:
        for ns, nc in MESH_STUDY:
            go("mesh", 5.0, ns, nc, MESH_STUDY_STEPS)
        for v in SPEEDS:
            for spc in DT_STUDY:
                go("time_step", v, *CHOSEN_MESH, spc)
    if args.free_wake_check:
        for prescribed in (True, False):
            go("wake_model", *FREE_WAKE_CHECK, prescribed)
    if args.v2_coupled_check:
        for case in V2_COUPLED_CHECK:
            go("coupled_2ms", *case)

    reference = []
    for v in () if args.no_reference else SPEEDS:
        key = (v, *CHOSEN_MESH, CHOSEN_STEPS_PER_CYCLE, True)
        if key not in cache:
            cache[key] = run_case(v, *CHOSEN_MESH, CHOSEN_STEPS_PER_CYCLE)
        r = cache[key]
        qs = quasi_steady_peak_moment(v)
        reference.append(
            {
                "free_stream_m_s": v,
                "peak_flap_axis_moment_N_m": r["peak_flap_axis_moment_N_m"],
                "quasi_steady_estimate_N_m": qs["qs_peak_flap_axis_moment_N_m"],
                "uvlm_over_quasi_steady": r["peak_flap_axis_moment_N_m"]
                / qs["qs_peak_flap_axis_moment_N_m"],
                "tip_alpha_eff_deg_at_peak_phidot": qs["tip_alpha_eff_deg"],
                **{k: r[k] for k in _PEAK_KEYS},
                "time_s": r["time_s"],
                "phi_deg": r["phi_deg"],
                "moment_N_m": r["moment_N_m"],
            }
        )
        log(
            f" reference V={v:4.1f}: UVLM peak {r['peak_flap_axis_moment_N_m']:.6e} N m, "
            f"QS {qs['qs_peak_flap_axis_moment_N_m']:.6e} N m"
        )

    total_s = time.perf_counter() - t_start
    results = {
        "provenance": {
            "software": "PteraSoftware (UnsteadyRingVortexLatticeMethodSolver)",
            "version": _pkg_version("pterasoftware"),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "command": "/tmp/ptera/bin/python benchmarks/vlm_apparatus/run_vlm.py"
            + (
                ""
                if not argv and len(sys.argv) < 2
                else " " + " ".join(argv if argv is not None else sys.argv[1:])
            ),
            "machine": f"{platform.machine()}, {os.cpu_count()} cores (shared)",
            "case": {
                "span_m": SPAN_M,
                "chord_m": CHORD_M,
                "thickness": 0.0,
                "pitch_deg": 0.0,
                "stroke": "phi(t) = 30 deg * sin(2 pi 5 Hz t)",
                "flap_axis": "x_G through the root leading edge, parallel to the free stream",
                "rho_kg_m3": RHO,
                "free_streams_m_s": list(SPEEDS),
                "wings": "one (PteraSoftware type 1 symmetry: no mirror; root edge free)",
            },
            "settings": {
                "chosen_mesh_spanwise_x_chordwise": list(CHOSEN_MESH),
                "chosen_steps_per_cycle": CHOSEN_STEPS_PER_CYCLE,
                "n_cycles": N_CYCLES,
                "analysed_period": "last (3rd) period, both end points",
                "spanwise_spacing": SPANWISE_SPACING,
                "chordwise_spacing": CHORDWISE_SPACING,
                "airfoil": "NACA0012 (only its flat mean camber line is used)",
                "wake": "prescribed (convects with the free stream), whole wake kept, "
                "no truncation",
                "moment": "x_G component of sum(panel.moments_GP1_CgP1); Cg = root "
                "leading edge (on the flap axis); positive = right-handed "
                "about +x_G (downstream) = the sense of increasing phi "
                "(tip up); cross-checked against airplane.moments_W_CgP1 "
                "rotated to G",
            },
            "jit_warmup_s": round(jit_s, 1),
            "total_runtime_s": round(total_s, 1),
        },
        "quasi_steady": [quasi_steady_peak_moment(v) for v in SPEEDS],
        "convergence": convergence,
        "reference": reference,
    }
    with open(args.out, "w") as fh:
        json.dump(results, fh, indent=1)
        fh.write("\n")
    log(f"wrote {args.out} (total {total_s:.1f} s)")


if __name__ == "__main__":
    main()
