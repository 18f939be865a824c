"""Validation of the ``mfi-thorax`` case against Yan, Wood, Avadhanula, Sitti & Fearing
(2001), through ``wingbeat run mfi-thorax --json`` (``case_run``: once per session).

What each number is checked against:

- f1, f2 of eqs. (4)–(7) with the printed parameters: the paper's 81.9 and 55.3 Hz to
  0.1 Hz, and eq. (7) written out here;
- l_min (eq. 3) written out here at the case's ν, the paper's 10.3 / 0.38 mm within 5 %,
  and the steel row saying that no ν in [0, 0.5) gives 10.3 mm;
- β at +12° of spar phase from the exact geometry, sin β = (L/h) sin Δ, written out
  here (not tuned to the paper's 45°, which the table reports as a miss);
- the force resolution E I ε / (z (x_F − x_1)) written out here, below the paper's 10 µN;
- the Fig. 3(b) swing over 180° for about 0.1 mm; the inverse kinematics exact to 1e-6°;
- the PD loop's RMS error within the closed-loop bound of docs/models.md §24's table;
- the written files: a netCDF per study that reloads with its units.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from wingbeat.cases import CASES
from wingbeat.cases.rows import MET, MISS, NOT_COMPARABLE
from wingbeat.toml_file import read_toml


@pytest.fixture(scope="module")
def run(case_run):
    return case_run("mfi-thorax")


@pytest.fixture(scope="module")
def design():
    return read_toml(CASES["mfi-thorax"].design_path)


def _rows(summary) -> dict:
    return {r["quantity"]: r for r in summary["comparison"]}


def _row(summary, start: str) -> dict:
    hits = [r for q, r in _rows(summary).items() if q.startswith(start)]
    assert len(hits) == 1, (start, list(_rows(summary)))
    return hits[0]


def test_cli_contract(run):
    s = run.summary
    assert s["converged"] is True
    assert set(s["resonance_hz"]) == {"flap", "rotation"}
    assert set(s["l_min_mm"]) == {"steel", "polyester"}
    for key in ("rotation_deg_at_12deg_phase", "force_resolution_uN", "tracking_rms_error_pct"):
        assert isinstance(s[key], float), key
    p = s["paper"]
    assert p["resonance_hz_flap"] == 81.9 and p["resonance_hz_rotation"] == 55.3
    assert p["l_min_mm_steel"] == 10.3 and p["l_min_mm_polyester"] == 0.38
    assert p["rotation_deg_at_12deg_phase"] == 45.0
    assert "Yan" in s["reference"] and "2001" in s["reference"]
    assert all(r["verdict"] in (MET, MISS, NOT_COMPARABLE) for r in s["comparison"])


def test_linear_thorax_resonances(run):
    f = run.summary["resonance_hz"]
    assert f["flap"] == pytest.approx(81.9, abs=0.1)
    assert f["rotation"] == pytest.approx(55.3, abs=0.1)
    # eq. (7) written out with the printed parameters
    t2, lam2, k1, kd = 50.0**2, 1.25**2, 5.30e-2, 2.07e-2
    f1 = math.sqrt(2 * k1 / (t2 * 1.6e-10)) / (2 * math.pi)
    f2 = math.sqrt((k1 + 2 * kd) / (2 * lam2 * t2 * 1.0e-10)) / (2 * math.pi)
    assert f["flap"] == pytest.approx(f1, rel=1e-5)
    assert f["rotation"] == pytest.approx(f2, rel=1e-5)
    modes = run.summary["thorax_modes"]
    # the damped response peaks sit just below the undamped frequencies (ζ 0.13 and 0.05)
    peak = modes["response_peak_hz"]
    assert f1 - 3.0 < peak["flap"] < f1 and f2 - 1.0 < peak["rotation"] < f2
    assert _row(run.summary, "f1, f2 against the measured")["verdict"] == MISS


def test_flexure_minimum_lengths(run, design):
    fl = run.summary["flexures"]["materials"]
    table = design["studies"]["flexures"]["materials"]
    t, theta = 12.5e-6, math.radians(40)
    for name, eps in (("steel", 0.0014), ("polyester", 0.04)):
        nu = table[name]["poissons_ratio"]
        rho = t * math.sqrt(1 - nu + nu**2) / (2 * (1 - nu**2) * eps)  # eq. (2)
        assert fl[name]["l_min_mm"] == pytest.approx(rho * (math.pi - theta) * 1e3, rel=1e-4)
    assert run.summary["l_min_mm"]["steel"] == pytest.approx(10.3, rel=0.05)
    assert run.summary["l_min_mm"]["polyester"] == pytest.approx(0.38, rel=0.05)
    # eq. (3) cannot give 10.3 mm for any ν: the table says so, the floor is above it
    assert fl["steel"]["poissons_ratio_for_reference"] == []
    assert fl["steel"]["l_min_floor_mm"] > 10.3
    assert (
        "none in [0, 0.5)"
        in _row(run.summary, "ν for which eq. 3 gives the paper's 10.3")["wingbeat"]
    )
    nus = fl["polyester"]["poissons_ratio_for_reference"]
    assert len(nus) == 2 and all(0 <= n < 0.5 for n in nus)
    # κ ∝ t³ at equal length (Fig. 8b's thickness halving)
    k = run.summary["flexures"]["flexure_stiffness_mN_mm_per_rad_shortest"]
    assert k["12.5_um"] / k["6.25_um"] == pytest.approx(8.0, rel=1e-3)
    # E w t³ / (12 l) for the 6.25 µm, 1 mm, 0.0625 mm PET flexure (E = 4.8 GPa)
    assert k["6.25_um"] == pytest.approx(4.8e9 * 1e-3 * 6.25e-6**3 / (12 * 0.0625e-3) * 1e6,
                                         rel=1e-3)  # fmt: skip
    fat = run.summary["flexures"]["fatigue"]
    # the fatigue check's stress is eq. (1) at the flexure angle π − θ over its length
    sigma = 193e9 * t * (math.pi - theta) / (2 * (1 - 0.3**2) * 12e-3)
    assert fat["flexure_surface_stress_MPa"] == pytest.approx(sigma * 1e-6, rel=1e-3)


def test_rotation_from_the_exact_differential(run):
    w = run.summary["wing_differential"]
    lam = 4.0  # 4 mm spars 1 mm apart
    d = math.radians(12)
    assert w["rotation_deg_exact"] == pytest.approx(math.degrees(math.asin(lam * math.sin(d))),
                                                    abs=1e-3)  # fmt: skip
    assert run.summary["rotation_deg_at_12deg_phase"] == pytest.approx(w["rotation_deg_exact"])
    assert w["rotation_deg_linear"] == pytest.approx(48.0, abs=1e-6)
    assert w["rotation_deg_tangent_reading"] == pytest.approx(
        math.degrees(math.atan(lam * math.sin(d))), abs=1e-3
    )
    row = _row(run.summary, "rotation β at +12°")
    assert row["paper"] == "45" and row["verdict"] == MISS and "sin β" in row["note"]


def test_two_stage_and_trajectory(run):
    t = run.summary["two_stage"]
    assert t["spar_swing_deg"] > 180.0
    assert t["input_swing_um"] == pytest.approx(100.0, rel=0.1)
    # the minimum ratio is near rest and below the ratio at rest (the paper's "local minima")
    assert t["transmission_ratio_rad_per_m_min"] <= t["transmission_ratio_rad_per_m_at_rest"]
    assert abs(t["deflection_um_at_min_ratio"]) < 0.1 * t["input_swing_um"]
    lo, hi = t["cable_spar_angle_deg_at_stroke"]
    assert (abs(lo) + abs(hi)) / 2 == pytest.approx(70.0, abs=1e-3)  # the solved lever arm
    tr = run.summary["trajectory"]
    assert tr["inverse_kinematics_error_deg"] < 1e-6
    assert 40.0 < tr["max_actuator_deflection_um_leading"] < t["input_swing_um"] / 2


def test_force_sensing_and_control(run):
    fs = run.summary["force_sensing"]
    e, side, eps = 3e9, 0.5e-3, 1e-7
    inertia, z = side**4 / 12, side / 2
    one = e * inertia * eps / z / (10e-3 - 0.5e-3)  # tip load, inboard gauge
    two = 2 * e * inertia * eps / z / (2.5e-3 - 0.5e-3)
    assert fs["force_resolution_uN_single_gauge"] == pytest.approx(one * 1e6, rel=1e-4)
    assert fs["force_resolution_uN_two_gauge"] == pytest.approx(two * 1e6, rel=1e-4)
    assert run.summary["force_resolution_uN"] < 10.0
    fc = run.summary["force_control"]
    # pole placement at 200 Hz, ζ 0.7 on 1 g, 40 N/m: K_p = m ω² / k − 1
    w = 2 * math.pi * 200
    assert fc["proportional_gain"] == pytest.approx(1e-3 * w**2 / 40 - 1, rel=1e-4)
    assert fc["control_bandwidth_hz"] == pytest.approx(200.0, rel=1e-6)
    # docs/models.md §24: 1.62 % RMS, 7.08 % peak at these gains (rise 0.9)
    assert fc["tracking_rms_error_pct"] == pytest.approx(1.62, abs=0.05)
    assert fc["tracking_peak_error_pct"] == pytest.approx(7.08, abs=0.1)


def test_written_results_reload(run):
    stems = {"two_stage", "cable_four_bar", "flexure_stiffness", "frequency_response",
             "wing_differential", "trajectory", "force_tracking"}  # fmt: skip
    for stem in stems:
        ds = xr.load_dataset(run.out / f"{stem}.nc")
        for name in [*ds.data_vars, *ds.coords]:
            assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, (stem, name)
    ds = xr.load_dataset(run.out / "trajectory.nc")
    assert np.nanmax(np.abs(ds["deflection_leading"].values)) * 1e6 == pytest.approx(
        run.summary["trajectory"]["max_actuator_deflection_um_leading"], rel=1e-4
    )
    assert set(run.figures) >= {"two_stage", "flexure_stiffness", "frequency_response",
                                "wing_differential", "trajectory", "force_tracking"}  # fmt: skip


def test_nonlinear_thorax_steady_state(run):
    """The design's own steady state (35 Hz): converged and stable, the power balance
    closes, and its linearisation's frequencies are eq. (7) for the components'
    parameters, written out here from the laminate and the linkage."""
    from wingbeat.actuators.piezo import BendingActuator
    from wingbeat.mechanisms.two_stage import yan2001_fig3

    ss = run.summary["thorax_steady_state"]
    assert ss["converged"] and ss["stable"], ss["message"]
    assert ss["power_balance_residual"] < 1e-6
    assert ss["drive_frequency_hz"] == pytest.approx(35.0)
    # eq. (7) in actuator tip coordinates: κ1 = k_a + k_s T², κ_d = k_d T², λ = L/h
    k_a = BendingActuator.unimorph(150e-6, 12e9, -1.4e-9, 50e-6, 193e9, 5e-3, 1e-3).stiffness
    t = float(yan2001_fig3().transmission_ratio(0.0))
    k1, kd, lam = k_a + 1.56e-6 * t**2, 1.25e-5 * t**2, 4.0
    f1 = math.sqrt(2 * k1 / (t**2 * 1.6e-10)) / (2 * math.pi)
    f2 = math.sqrt((k1 + 2 * kd) / (2 * lam**2 * t**2 * 1.0e-10)) / (2 * math.pi)
    f = ss["resonance_hz_components"]
    assert f["flap"] == pytest.approx(f1, rel=1e-4) and f["rotation"] == pytest.approx(f2, rel=1e-4)
    # the orbit stays inside the differential's range; the exact stroke is near the linear
    # maps' on the same deflections (small amplitude) but not equal to them
    assert ss["spar_phase_deg_max"] < ss["spar_phase_deg_limit"]
    assert ss["stroke_amp_deg"] == pytest.approx(ss["stroke_amp_deg_linear_map"], rel=0.1)
    assert ss["stroke_amp_deg"] != pytest.approx(ss["stroke_amp_deg_linear_map"], rel=1e-3)
    assert 5.0 < ss["stroke_amp_deg"] < 90.0 and ss["max_actuator_deflection_um"] < 46.0
    ds = xr.load_dataset(run.out / "thorax_steady_state.nc")
    assert {"stroke_linear_map", "rotation_linear_map", "spar_phase"} <= set(ds.data_vars)


def test_stroke_by_stroke_control_holds_the_target(run):
    """The loop on the nonlinear thorax settles at its target within the run, unsaturated,
    at a drive between the start (35 V) and the steady state's linear estimate; its gain
    is K_p = fraction / G."""
    sc = run.summary["stroke_control"]
    assert sc["success"] and not sc["saturated"], sc["message"]
    assert sc["settled_stroke"] is not None and sc["settled_stroke"] < 100
    assert sc["stroke_amp_deg_final"] == pytest.approx(25.0, rel=0.02)
    assert sc["stroke_amp_deg_rms_error_last_10"] < 0.02 * 25.0
    assert sc["voltage_V_initial"] == 35.0 and 35.0 < sc["voltage_V_final"] < 150.0
    g = math.radians(sc["stroke_gain_deg_per_V"])  # rad/V
    assert sc["proportional_gain_per_stroke"] == pytest.approx(0.2 / g, rel=1e-4)
    # the undamped linear model's half stroke at 35 V is the gain times 35 V
    ss = run.summary["thorax_steady_state"]
    assert ss["stroke_amp_deg_linear_model"] == pytest.approx(
        sc["stroke_gain_deg_per_V"] * 35.0, rel=1e-4
    )
    ds = xr.load_dataset(run.out / "stroke_control.nc")
    assert ds.sizes["stroke_number"] == 100


def test_unimorph_against_its_closed_forms(run):
    """Wang & Cross's unimorph closed forms (docs/models.md §27) for the case's
    PZN-PT/steel bender at the drive amplitude."""
    a = run.summary["actuator"]
    v, tp, ts, ep, es, d31, length, w = 35.0, 150e-6, 50e-6, 12e9, 193e9, 1.4e-9, 5e-3, 1e-3
    big_a, big_b = es / ep, ts / tp
    k = 1 + 4 * big_a * big_b + 6 * big_a * big_b**2 + 4 * big_a * big_b**3 + big_a**2 * big_b**4
    free = 3 * length**2 * d31 * v * big_a * big_b * (1 + big_b) / (tp**2 * k)
    blocked = (
        3 * ep * w * tp * d31 * v * big_a * big_b * (1 + big_b) / (4 * length * (1 + big_a * big_b))
    )
    assert abs(a["free_deflection_um_at_drive_amplitude"]) == pytest.approx(free * 1e6, rel=1e-4)
    assert abs(a["blocked_force_mN_at_drive_amplitude"]) == pytest.approx(blocked * 1e3, rel=1e-4)
    assert a["actuator_stiffness_mN_per_mm"] == pytest.approx(blocked / free, rel=1e-4)
