"""Validation of the ``tec-free-play`` case against Choi's thesis (Table 2.1, the free-play
figures, Table 3.5, the thrusts) through the CLI.

Runs ``wingbeat run tec-free-play --json`` once (in this process, through the CLI's
``main()``, so it shares the compiled steady-state solve with the unit tests) and checks
the summary, the comparison table and the written files. The linkage is checked against
the thesis within the issue's tolerances (0.1 mm, 0.15 mm) and against an independent
dense grid; the vehicle's numbers are checked for what the model must get right
(calibration held, symmetries, free play reduced by the optimised linkage) and the
thesis's values are checked to be reported beside them, misses included.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from wingbeat.cases.rows import VERDICTS
from wingbeat.cases.tec_free_play import PAPER, TARGET_AOA_DEG


@pytest.fixture(scope="module")
def run(case_run):
    r = case_run("tec-free-play")
    return r.summary, r.out


def _dop853_return(system, c) -> float:
    """Largest distance, over the state's components, between a steady cycle's start and
    where scipy's DOP853 (rtol 1e-10) takes it after one period, relative to each
    component's largest magnitude over the cycle."""
    import equinox as eqx
    import jax.numpy as jnp
    import scipy.integrate

    f = eqx.filter_jit(lambda t, y: system.vector_field(t, y))
    y0 = np.asarray(c.solution.state[0])
    end = scipy.integrate.solve_ivp(
        lambda t, y: np.asarray(f(jnp.asarray(t), jnp.asarray(y))), (0.0, c.solution.period),
        y0, method="DOP853", rtol=1e-10, atol=1e-12,
    ).y[:, -1]  # fmt: skip
    scale = np.maximum(np.abs(np.asarray(c.solution.state)).max(axis=0), 1e-9)
    return float(np.max(np.abs(end - y0) / scale))


def test_linkage_reproduces_table_2_1_and_the_grid(run):
    s, _ = run
    tec = s["tec"]
    for k in ("r1", "r2", "h1", "h2", "h3"):
        assert abs(tec[f"{k}_mm"] - PAPER[f"{k}_mm"]) <= 0.1, k
    # an independent check: the best feasible point of the dense grid (0.25 deg steps)
    step = (60.0 - 5.0) / 220
    assert abs(tec["theta1_deg"] - tec["grid_theta1_deg"]) <= step
    assert abs(tec["theta2_deg"] - tec["grid_theta2_deg"]) <= step
    assert tec["theta2_deg"] == pytest.approx(60.0, abs=1e-6)  # on the turning limit
    # the free play: arm x the full +-3 deg band, initial (arm = the 25 mm main shaft)
    assert tec["free_play_mm_initial"] == pytest.approx(25.0 * np.radians(6.0), abs=1e-3)
    assert abs(tec["free_play_mm_initial"] - PAPER["free_play_mm_initial"]) <= 0.15
    assert tec["free_play_mm_optimised"] == pytest.approx(tec["r2_mm"] * np.radians(6.0), abs=1e-3)
    assert abs(tec["free_play_mm_optimised"] - PAPER["free_play_mm_optimised"]) <= 0.15


def test_calibrated_root_stiffness_holds_45_deg_at_mid_stroke(run):
    s, _ = run
    assert s["converged"] is True
    for name in ("design", "test_wing"):
        t = s["trials"][name]
        assert t["converged"], t["message"]
        for side in ("left", "right"):
            assert t[f"mid_stroke_angle_of_attack_deg_{side}"] == pytest.approx(
                TARGET_AOA_DEG, abs=0.05
            )
        assert t["max_floquet_multiplier"] < 1.0  # a stable cycle
        assert t["thrust_gf"] > 0
    assert s["thrust_gf"]["24hz"] == s["trials"]["design"]["thrust_gf"]
    assert s["thrust_gf"]["11p4hz"] == s["trials"]["test_wing"]["thrust_gf"]
    assert "rigid" in s["thrust_gf"]["model"] and "not the thesis" in s["thrust_gf"]["model"]


def test_control_moments_have_the_symmetries_of_their_inputs(run):
    s, _ = run
    v = s["control_moment_vectors_mN_mm"]
    scale = max(abs(x) for m in v.values() for x in m.values())
    # equal twists (pitch): mirror-symmetric flapping, so no roll (x_B) or yaw (z_B)
    assert abs(v["pitch"]["x_B"]) < 1e-9 * scale and abs(v["pitch"]["z_B"]) < 1e-9 * scale
    # opposite twists (yaw): no roll and no pitch
    assert abs(v["yaw"]["x_B"]) < 1e-9 * scale and abs(v["yaw"]["y_B"]) < 1e-9 * scale
    assert abs(v["yaw"]["z_B"]) > 0.1 * scale
    cm = s["control_moment_mN_mm"]
    assert cm["trial"] == "test_wing" and cm["twist_deg"] == pytest.approx(9.0)
    assert cm["pitch"] == v["pitch"]["y_B"] and cm["yaw"] == v["yaw"]["z_B"]
    assert cm["roll"] == v["roll"]["x_B"] and "model" in cm


def test_the_optimised_linkage_reduces_what_free_play_does_to_the_wing(run):
    s, _ = run
    for key, twist in (("twist_0deg", 0.0), ("twist_9deg", 9.0)):
        modes = s["free_play"][key]
        tec, ini, none = modes["free_play"], modes["initial_design"], modes["no_free_play"]
        assert none["root_band_deg"] == 0.0 and ini["root_band_deg"] == pytest.approx(3.0)
        assert 0 < tec["root_band_deg"] < ini["root_band_deg"] / 3
        assert 0 < tec["pitch_deviation_rms_deg"] < ini["pitch_deviation_rms_deg"] / 3
        assert tec["added_harmonics_gf_Fz"] < ini["added_harmonics_gf_Fz"]
        # the pitch wanders about as far as the ±3 deg band lets it (3.2 and 3.4 deg)
        assert 0.8 * 3.0 < ini["pitch_deviation_max_deg"] < 1.5 * 3.0
        for m in (tec, ini, none):
            if twist == 0.0:  # mirror-symmetric, half-wave-symmetric flapping
                assert m["half_wave_asymmetry_Fz"] < 1e-6 and m["half_wave_asymmetry_Fx"] < 1e-6
            else:  # a twist command shifts the pitch: the half strokes differ
                assert m["half_wave_asymmetry_Fz"] > 0.05
    # the band through the linkage at zero twist: the servo's 3 deg times dχ/dθ at 0,
    # i.e. the pitching-yawing lever r2 r1 / (r1 + h3) over the main shaft r3 = 25 mm
    t = s["tec"]
    lever = t["r2_mm"] * t["r1_mm"] / (t["r1_mm"] + t["h3_mm"])
    band = s["free_play"]["twist_0deg"]["free_play"]["root_band_deg"]
    assert band == pytest.approx(3.0 * lever / 25.0, rel=2e-3)


def test_comparison_table_reports_every_thesis_number(run):
    s, _ = run
    assert s["paper"] == {k: (float(v) if v is not None else None) for k, v in PAPER.items()}
    rows = {r["quantity"]: r for r in s["comparison"]}
    assert all(r["verdict"] in VERDICTS for r in rows.values()), {
        r["verdict"] for r in rows.values()
    }
    text = " ".join(rows)
    for needle in ("Table 2.1", "initial design", "optimised design", "thrust at 24 Hz",
                   "thrust at 11.4 Hz", "roll moment", "yaw moment", "pitch moment",
                   "rigid wing + Peters inflow", "twisting wing + quasi-steady",
                   "twisting wing + Peters inflow"):  # fmt: skip
        assert needle in text, needle
    for k in ("r1", "r2", "h1", "h2", "h3"):
        row = next(r for q, r in rows.items() if q.startswith("TEC") and f" {k} " in q)
        assert row["verdict"] == "met"
    # the thesis's printed values stand beside wingbeat's, with the model that made ours
    thrust = next(r for q, r in rows.items() if q.startswith("thrust at 24 Hz"))
    assert "6.0" in thrust["paper"] and "6.4" in thrust["paper"] and "rigid" in thrust["note"]
    pitch = next(r for q, r in rows.items() if q.startswith("pitch moment"))
    assert "3600" in pitch["paper"] and "2600" in pitch["paper"]  # 3.6, 2.6 N·mm


def test_written_files_reload_with_units(run):
    _, out = run
    names = {p.name for p in out.iterdir()}
    for fig in ("tec_contour", "free_play_map", "thrust_history", "twist_free_play",
                "force_spectrum", "control_moments"):  # fmt: skip
        assert f"{fig}.png" in names and (out / f"{fig}.png").stat().st_size > 10_000
    un = xr.load_dataset(out / "unsteady_cycle_design.nc", engine="h5netcdf")
    assert "Peters" in un.attrs["model"] and un.attrs["strips"] == 8 and un.attrs["thrust_N"] > 0
    ds = xr.load_dataset(out / "cycle_design.nc", engine="h5netcdf")
    assert ds["force_B"].attrs["units"] == "N" and ds["psi"].attrs["units"] == "rad"
    assert ds.attrs["thrust_N"] > 0 and ds.sizes["wing"] == 2
    tec = xr.load_dataset(out / "tec_linkage.nc", engine="h5netcdf")
    assert len(tec.data_vars) > 0
    cm = xr.load_dataset(out / "control_moments.nc", engine="h5netcdf")
    assert set(cm["input"].values) == {"roll", "pitch", "yaw"}
    assert cm["moment_cm_B"].attrs["units"] == "N m"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["case"] == "tec-free-play"


def test_peters_inflow_brings_the_rigid_wing_to_the_thesis_model(run):
    """[studies.unsteady_inflow]: the same rigid wing with Peters' inflow on its strips.
    The thesis's model (flexible wing + Peters) gives 6.0 gf at 24 Hz and 17.54 gf for the
    test wing; with the inflow (and the quasi-steady-calibrated spring) the rigid wing comes
    within 25 % of both (computed 6.55 and 16.26 gf on 2026-12-24), where quasi-steady loads
    over-predict 2.3-3 fold."""
    s, _ = run
    un = s["unsteady_inflow"]
    assert "Peters" in un["model"]
    for name, paper in (("design", PAPER["thrust_gf_24hz_thesis"]),
                        ("test_wing", PAPER["thrust_gf_11p4hz_computed"])):  # fmt: skip
        t, qs = un["trials"][name], s["trials"][name]
        assert t["converged"], t["message"]
        assert t["max_floquet_multiplier"] < 1.0
        assert abs(t["thrust_gf"] - paper) <= 0.25 * paper, (name, t["thrust_gf"])
        assert qs["thrust_gf"] > 2.0 * t["thrust_gf"]  # the quasi-steady over-prediction
        # the inflow lowers the pitching moment, so the same root spring lets the wing
        # pitch less: it meets the air steeper than the calibrated 45 deg
        assert t["mid_stroke_angle_of_attack_deg_left"] > TARGET_AOA_DEG + 5
        assert t["mid_stroke_angle_of_attack_deg_left"] == pytest.approx(
            t["mid_stroke_angle_of_attack_deg_right"], abs=1e-6
        )


def test_peters_cycle_is_periodic_under_an_independent_integrator(run):
    """The Peters steady cycle of the design (its 128 inflow states included): scipy's DOP853
    from the cycle's start returns there after one period, and the cycle reproduces the
    run's thrust. Rebuilt from the bundled file, so its solve is the run's compiled one."""

    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.design.vehicle import resolve, unsteady_inflow_design
    from wingbeat.reports.tec_vehicle import GF
    from wingbeat.studies.tec_vehicle import design_shoulders, steady_cycle

    s, _ = run
    d = load_design(CASES["tec-free-play"].design_path)
    ru = resolve(unsteady_inflow_design(d.design), d.source)
    system = ru.system
    assert system.n_aero_states == 2 * 8 * 8
    c = steady_cycle(system, ru.design.solver, design_shoulders(d.design))
    assert c.success and c.thrust * GF == pytest.approx(
        s["unsteady_inflow"]["trials"]["design"]["thrust_gf"], abs=2e-3
    )
    assert _dop853_return(system, c) < 1e-5
    z = np.asarray(c.solution.state)[:, -system.n_aero_states :]
    assert np.abs(z).max() > 0.1  # the inflow is excited [m/s]


def test_twisting_wing_cycles(run):
    """[studies.flexible_wing]: both trials with the sheet twisting about its leading edge,
    quasi-steady and with Peters' inflow. Each cycle converges and is stable, the wing
    twists (the tip turns against the root), the inflow lowers the thrust and, with lower
    loads, twists the wing less; every combination's row reports the thesis's value beside
    ours."""
    s, out = run
    fw = s["flexible_wing"]
    rows = {r["quantity"]: r for r in s["comparison"]}
    for name, paper in (("design", PAPER["thrust_gf_24hz_thesis"]),
                        ("test_wing", PAPER["thrust_gf_11p4hz_computed"])):  # fmt: skip
        qs, pe = fw["quasi-steady"]["trials"][name], fw["peters"]["trials"][name]
        for t in (qs, pe):
            assert t["converged"], t["message"]
            assert t["max_floquet_multiplier"] < 1.0
            assert t["tip_twist_amplitude_deg"] > 1.0
            assert t["mid_stroke_angle_of_attack_deg_left"] == pytest.approx(
                t["mid_stroke_angle_of_attack_deg_right"], abs=1e-6
            )
        assert pe["thrust_gf"] < qs["thrust_gf"]
        assert pe["tip_twist_amplitude_deg"] < qs["tip_twist_amplitude_deg"]
        for combo, t in (("quasi-steady", qs), ("Peters inflow", pe)):
            row = next(r for q, r in rows.items() if f"twisting wing + {combo}" in q
                       and (("24 Hz" in q) == (name == "design")))  # fmt: skip
            assert row["wingbeat"] == f"{t['thrust_gf']:.2f}" and f"{paper:g}" in row["paper"]
    assert "twisting" in fw["peters"]["model"] and "Peters" in fw["peters"]["model"]
    ds = xr.load_dataset(out / "flexible_cycle_peters_design.nc", engine="h5netcdf")
    assert ds["tip_twist"].attrs["units"] == "rad" and ds.attrs["twist_elements"] == 4
    assert ds.attrs["thrust_N"] * 1e3 / 9.80665 == pytest.approx(
        fw["peters"]["trials"]["design"]["thrust_gf"], abs=1e-3
    )


def test_twisting_cycle_is_periodic_under_an_independent_integrator(run):
    """The twisting wing's quasi-steady cycle of the design: scipy's DOP853 from the cycle's
    start returns there after one period (twist nodes included)."""

    from wingbeat.cases import CASES
    from wingbeat.design.load import load_design
    from wingbeat.design.vehicle import flexible_wing_design, resolve
    from wingbeat.reports.tec_vehicle import GF
    from wingbeat.studies.tec_vehicle import design_shoulders, steady_cycle

    s, _ = run
    d = load_design(CASES["tec-free-play"].design_path)
    rf = resolve(flexible_wing_design(d.design, "quasi-steady"), d.source)
    system = rf.system
    assert len(system.state_names) == 2 * (4 + 2 * 4)
    c = steady_cycle(system, rf.design.solver, design_shoulders(d.design))
    assert c.success and c.thrust * GF == pytest.approx(
        s["flexible_wing"]["quasi-steady"]["trials"]["design"]["thrust_gf"], abs=2e-3
    )
    assert _dop853_return(system, c) < 1e-5
