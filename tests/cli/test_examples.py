"""The composable examples of ``docs/examples/`` through the command line (its ``main()``
in this process, ``case_run`` in tests/conftest.py).

Neither vehicle exists in a paper, and no code was written for either: each is a design
file of existing components. Each run is checked against what must hold whatever the
numbers: the power balance over the steady cycle (the actuator's work equals the
aerodynamic dissipation, the stored energy returning to its start), the kinematics of its
linkage (computed here independently of the solve), and the written files. Bad
component tables give one line naming the key, exit 2 and nothing written.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from conftest import run_cli
from quantity_checks import summary_problems

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "docs" / "examples"
MOTOR = EXAMPLES / "motor_crank_passive_wings.toml"
BIMORPH = EXAMPLES / "bimorph_hybrid_passive_wings.toml"


@pytest.fixture(scope="module")
def motor(case_run):
    r = case_run(str(MOTOR))
    assert not summary_problems(r.summary)  # one unit per quantity (wingbeat.quantities)
    return r.summary, r.out


@pytest.fixture(scope="module")
def bimorph(case_run):
    r = case_run(str(BIMORPH))
    assert not summary_problems(r.summary)
    return r.summary, r.out


def test_motor_driven_passive_wings(motor):
    s, out = motor
    assert s["converged"] and s["autonomous"] and s["stable"]
    assert s["components"] == {
        "actuator": "dc-motor", "drive": "dc-supply", "transmission": "crank-slider",
        "wings": "rectangular-plate", "rotation": "passive", "aerodynamics": "passive-rotation",
    }  # fmt: skip
    # the motor's work goes into the air: mean powers cancel over the cycle
    assert s["mean_actuator_power_mW"] > 0
    assert s["power_balance_residual"] < 1e-5
    assert s["mean_aero_power_mW"] == pytest.approx(-s["mean_actuator_power_mW"], rel=1e-5)
    # the crank-slider with l0/a = 2, R/a = 1/sqrt(3) strokes +-30 deg whatever the load
    # (sampled: 201 points per cycle put the extremes within 0.01 deg)
    assert s["stroke_pp_deg_left"] == pytest.approx(60.0, abs=0.01)
    assert s["stroke_pp_deg_right"] == s["stroke_pp_deg_left"]  # mirror-symmetric
    # the wings rotate passively, and the motor turns below its no-load speed (12,000 rpm
    # class at 24 V: k V / (k^2 + B R) = 11,980 rpm)
    assert 5 < s["rotation_amp_deg_left"] < 90
    no_load_rpm = 19.1e-3 * 24 / (19.1e-3**2 + 1e-6 * 8) * 60 / (2 * np.pi)
    mean_crank_rpm = s["flap_frequency_hz"] * 60 * 18
    assert mean_crank_rpm < no_load_rpm
    ds = xr.open_dataset(out / "steady_state.nc", engine="h5netcdf")
    assert ds.attrs["status"] == "success"
    np.testing.assert_allclose(1 / ds.attrs["period_s"], s["flap_frequency_hz"], rtol=1e-4)
    assert {"current", "motor_torque", "motor_speed", "power_actuator"} <= set(ds.data_vars)
    ds.close()
    assert (out / "steady_cycle.png").stat().st_size > 10_000


def test_bimorph_driven_hybrid_four_bar(bimorph):
    from wingbeat.mechanisms.hybrid_transmission import HybridTransmission

    s, out = bimorph
    assert s["converged"] and not s["autonomous"] and s["stable"]
    assert s["flap_frequency_hz"] == 60.0  # forced: the drive's frequency
    assert s["power_balance_residual"] < 1e-5
    assert s["mean_aero_power_mW"] == pytest.approx(-s["mean_actuator_power_mW"], rel=1e-5)
    # the drive force is the bimorph's 120 mN per 100 V, here at 40 V
    assert s["max_drive_force_mN"] == pytest.approx(48.0, rel=1e-9)
    # the stroke is the four-bar's map of the actuator's travel (independent evaluation)
    ds = xr.open_dataset(out / "steady_state.nc", engine="h5netcdf")
    delta1 = ds["state"].sel(component="delta1").values
    ds.close()
    tr = HybridTransmission(400e-6, 300e-6, 300e-6, 450e-6)
    phi = np.asarray(tr.stroke_angles(delta1, 0.0))  # (n, 2)
    pp = np.degrees(phi.max(0) - phi.min(0))
    assert s["stroke_pp_deg_left"] == pytest.approx(pp[0], abs=1e-3)
    assert s["stroke_pp_deg_right"] == pytest.approx(pp[1], abs=1e-3)
    assert s["max_actuator_deflection_um"] == pytest.approx(np.max(np.abs(delta1)) * 1e6, rel=1e-6)


BAD = {
    "unknown_type": (
        MOTOR,
        'type = "dc-motor"',
        'type = "stepper"',
        r"^wingbeat: error: actuator\.type: unknown component type \(got 'stepper'; one of .*dc-motor",
    ),
    "cannot_assemble": (
        BIMORPH,
        'delta1_range = "300 um"',
        'delta1_range = "900 um"',
        r"^wingbeat: error: transmission: the hybrid four-bar .* cannot assemble",
    ),
    "wrong_units": (
        BIMORPH,
        'stiffness = "467 mN/mm"',
        'stiffness = "467 mV"',
        r"^wingbeat: error: actuator\.stiffness: wrong units",
    ),
    "unknown_key_in_component": (
        MOTOR,
        'resistance = "8 ohm"',
        'resistanse = "8 ohm"',
        r"^wingbeat: error: actuator\.resistanse: unknown key .*allowed keys: .*resistance",
    ),
    "aero_needs_other_rotation": (
        MOTOR,
        'type = "passive-rotation"\ncoefficients = "whitney-wood2010"\nrotational_damping = 5.0',
        'type = "stroke-plane"\ncoefficients = "whitney-wood2010"',
        r"^wingbeat: error: aerodynamics\.type: prescribes the angle of attack; passively rotating",
    ),
    "constant_supply_on_a_linkage": (
        BIMORPH,
        'type = "sinusoid"\namplitude = "40 V"\nfrequency = "60 Hz"',
        'type = "dc-supply"\nvoltage = "40 V"',
        r"^wingbeat: error: drive\.type: a constant supply makes the vehicle autonomous",
    ),
    "study_on_a_forced_vehicle": (
        BIMORPH,
        "[solver]",
        '[studies.transient]\nduration = "0.1 s"\n\n[solver]',
        r"^wingbeat: error: studies\.transient: the studies run on a crank drive",
    ),
    "correlated_wings_with_passive_aero": (
        BIMORPH,
        'type = "passive"\nhinge_stiffness = "0.5 uN*m/rad"',
        'type = "correlated"\nreference_amplitude = "30 deg"',
        r"^wingbeat: error: aerodynamics\.type: reads the angle of attack from the wing's own rotation",
    ),
    "non_finite_coefficient": (
        BIMORPH,
        "rotational_damping = 5.0",
        "rotational_damping = 5.0\ncop_slope = nan",
        r"^wingbeat: error: aerodynamics\.cop_slope: must be finite",
    ),
    "missing_type": (
        BIMORPH,
        'type = "linear-piezo"\n',
        "",
        r"^wingbeat: error: actuator\.type: needs a type \(got None; one of 'dc-motor', "
        r"'linear-piezo', 'servo', 'unimorph'\)",
    ),
    "crank_cannot_turn": (
        MOTOR,
        'rod_length = "3.4641016151 cm"',
        'rod_length = "0.9 cm"',
        r"^wingbeat: error: transmission\.rod_length: crank-slider cannot assemble",
    ),
}


def test_linear_actuator_on_a_crank_is_refused(tmp_path):
    text = MOTOR.read_text()
    start = text.index("[actuator]")
    end = text.index("[drive]")
    piezo = '[actuator]\ntype = "linear-piezo"\nstiffness = "1 N/mm"\nforce_amplitude = "1 N"\n\n'
    bad = tmp_path / "bad.toml"
    bad.write_text(text[:start] + piezo + text[end:])
    _refused(
        tmp_path, bad, r"^wingbeat: error: actuator\.type: has a linear output; a crank-slider"
    )


def _refused(tmp_path, path, pattern):
    import re

    proc = run_cli(["run", str(path), "--out", str(tmp_path / "out")], tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert re.search(pattern, lines[0]), lines[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_component_table_exits_2_with_one_line(tmp_path, name):
    path, old, new, pattern = BAD[name]
    text = path.read_text()
    assert old in text, old
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new, 1))
    _refused(tmp_path, bad, pattern)
