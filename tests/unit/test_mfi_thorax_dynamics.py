"""The MFI thorax as a Lagrangian system (wingbeat.dynamics.mfi_thorax, docs/models.md §29).

One small design (DESIGN below: four PZN-PT/steel unimorphs, the Fig. 3(a) two-stage
transmissions, 4 mm / 1 mm spars, the paper's wing inertias) is validated once per
session; its system's autodiff linearisation is compared with the paper's closed-form
linear thorax, energy is conserved in free vibration, the power balance closes on a
forced integration, and bad designs are one-line errors naming their key.
"""

from __future__ import annotations

import copy
import tomllib

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from conftest import run_cli
from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
from wingbeat.analysis.periodic import simulate
from wingbeat.cases import CASES
from wingbeat.design.load import validate
from wingbeat.dynamics.flapping import SinusoidalVoltage
from wingbeat.dynamics.mfi_thorax import INPUTS, ThoraxKinematics, linear_thorax, linearise
from wingbeat.errors import AssemblyError, DesignError

DESIGN = """
[meta]
name = "mfi-thorax-dynamics"
description = "Berkeley MFI thorax (Yan et al. 2001) as a Lagrangian system"

[actuator]
type = "unimorph"
# PZN-PT on steel, 5 mm x 1 mm, as the MFI's unimorphs (Yan et al. 2001: 150 um PZN-PT
# on 50 um steel). The paper gives no PZN-PT constants: E_p = 12 GPa and d31 = -1.4 nm/V
# are assumed (the order of [001]-poled PZN-8%PT crystals), as in docs/models.md section 27.
piezo_thickness = "150 um"
piezo_modulus = "12 GPa"
d31 = "-1.4 nm/V"
substrate_thickness = "50 um"
substrate_modulus = "193 GPa"
length = "5 mm"
width = "1 mm"

[drive]
type = "spar-sinusoids"
amplitude = "60 V"
frequency = "150 Hz"
spar_phase = "90 deg"

[transmission]
type = "mfi-thorax"
# wingbeat's reading of Fig. 3(a) (yan2001_fig3, docs/models.md section 25)
crank_radius = "0.5 mm"
coupler_length = "2 mm"
four_bar_ground = "6 mm"
four_bar_input = "6 mm"
four_bar_coupler = "6 mm"
four_bar_output = "0.5 mm"
spar_length = "4 mm"
spar_separation = "1 mm"
spar_stiffness = "2e-5 N*m/rad"
differential_stiffness = "5e-5 N*m/rad"
stroke = "5 um"

[wings]
type = "inertia-table"
# the paper's J_f = 1.6e-10 kg m^2 (about the stroke axis: inertia_yy) and
# J_r = 1.0e-10 kg m^2 (about the pitch axis x_W: inertia_xx); no product of inertia
inertia_xx = "1.0e-10 kg*m**2"
inertia_yy = "1.6e-10 kg*m**2"
inertia_zz = "2.6e-10 kg*m**2"
q_span = "0.5 mg*mm**2"
q_hinge = "0.05 mg*mm**2"
q_rotation = "0.01 mg*mm**2"

[wings.rotation]
type = "driven"

[aerodynamics]
type = "passive-rotation"
"""


def _data():
    return tomllib.loads(DESIGN)


@pytest.fixture(scope="module")
def system():
    return validate(_data()).system


# ----------------------------------------------------------------------------------------
# the linearisation against the paper's closed forms
# ----------------------------------------------------------------------------------------
def test_autodiff_linearisation_equals_the_closed_form_linear_thorax(system):
    assert system.coordinate_names == INPUTS
    M, K = (np.asarray(a) for a in linearise(system))
    lin = linear_thorax(system)
    Ml, Kl = np.asarray(lin.mass_matrix()), np.asarray(lin.stiffness_matrix())
    for wing in (0, 1):
        b = slice(2 * wing, 2 * wing + 2)
        np.testing.assert_allclose(M[b, b], Ml, rtol=1e-8, atol=0)
        np.testing.assert_allclose(K[b, b], Kl, rtol=1e-8, atol=0)
    assert np.all(M[:2, 2:] == 0) and np.all(K[:2, 2:] == 0)  # the wings are uncoupled
    # the other wing's closed form is the same
    np.testing.assert_allclose(np.asarray(linear_thorax(system, 1).mass_matrix()), Ml, rtol=1e-14)
    w2 = np.linalg.eigvals(np.linalg.solve(M[:2, :2], K[:2, :2])).real
    f = np.sort(np.sqrt(w2) / (2 * np.pi))
    np.testing.assert_allclose(f, np.sort(np.asarray(lin.natural_frequencies())), rtol=1e-8)
    # the example design: flapping 81.63 Hz, rotation 30.95 Hz (the report's numbers)
    np.testing.assert_allclose(np.asarray(lin.natural_frequencies()), [81.633, 30.954], rtol=1e-4)


def test_linear_thorax_refuses_a_flap_rotation_product_of_inertia(system):
    wing = system.wings[0]
    i = wing.inertia_W.at[0, 1].set(1e-12).at[1, 0].set(1e-12)
    coupled = eqx.tree_at(lambda s: s.wings, system, (eqx.tree_at(lambda w: w.inertia_W, wing, i),
                                                      system.wings[1]))  # fmt: skip
    with pytest.raises(DesignError, match="inertia_W: has a flap-rotation product of inertia"):
        linear_thorax(coupled)


def test_wing_angles_are_the_exact_differential_at_large_spar_phase(system):
    kin = system.kinematics
    assert isinstance(kin, ThoraxKinematics)
    q = jnp.array([-4.5e-6, 4.5e-6, 1e-6, -2e-6])
    a = np.asarray(kin.wing_angles(q))
    for wing in (0, 1):
        a1 = kin.leading.spar_angle(q[2 * wing])
        a2 = kin.lagging.spar_angle(q[2 * wing + 1])
        phi, psi = kin.differential.wing_angles(a1, a2)
        assert a[wing, 0] == float(phi) and a[wing, 1] == float(psi)
    # the left wing is far from the small-angle map ψ ≈ λ T (x_lag − x_lead)
    t = float(kin.leading.transmission_ratio(0.0))
    linear = kin.differential.ratio * t * float(q[1] - q[0])
    assert abs(a[0, 1] - linear) > 0.01 * abs(linear)
    assert a[0, 1] > 0  # lagging spar ahead: positive rotation, as the differential's β
    theta = np.asarray(kin.flexure_deflections(q)).reshape(2, 3)
    np.testing.assert_array_equal(theta[:, 2], theta[:, 1] - theta[:, 0])
    np.testing.assert_array_equal(np.asarray(kin.actuator_deflections(q)), np.asarray(q))


# ----------------------------------------------------------------------------------------
# energy and power
# ----------------------------------------------------------------------------------------
def test_energy_is_conserved_in_free_vibration_without_aerodynamics(system):
    wings = tuple(eqx.tree_at(lambda w: w.aero, w, None, is_leaf=lambda x: x is None)
                  for w in system.wings)  # fmt: skip
    still = tuple(SinusoidalVoltage(0.0, d.frequency) for d in system.drives)
    free = eqx.tree_at(lambda s: (s.wings, s.drives), system, (wings, still))
    y0 = jnp.concatenate([jnp.array([2e-6, -1.5e-6, 1e-6, 2.5e-6]), jnp.zeros(4)])
    sim = simulate(free, y0, 5 / 31.0, n_samples=101, rtol=1e-11, atol=1e-16)  # ~5 periods
    assert sim.success
    e = np.asarray(jax.vmap(free.energy)(jnp.asarray(sim.state)))
    assert np.ptp(e) < 1e-7 * e[0]
    assert np.ptp(sim.state[:, 0]) > 3e-6  # it did vibrate


def test_power_balance_closes_over_a_forced_integration(system):
    t_end, n = 2 / 150.0, 2001
    sim = simulate(system, system.initial_state(), t_end, n_samples=n, rtol=1e-10, atol=1e-16)
    assert sim.success
    ts, ys = jnp.asarray(sim.time), jnp.asarray(sim.state)
    p = jax.jit(jax.vmap(system.power_balance))(ts, ys)
    supplied = np.asarray(p["actuator"] + p["aero"])
    h = float(ts[1] - ts[0])  # Simpson's rule on the evenly spaced samples
    work = h / 3 * (supplied[0] + supplied[-1] + 4 * supplied[1:-1:2].sum()
                    + 2 * supplied[2:-1:2].sum())  # fmt: skip
    e = np.asarray(jax.vmap(system.energy)(ys))
    assert np.all(np.asarray(p["aero"]) <= 1e-18)  # quasi-steady aerodynamics dissipate
    scale = h * np.abs(np.asarray(p["actuator"])).sum()
    assert abs(work - (e[-1] - e[0])) < 1e-6 * scale
    psi = np.asarray(jax.vmap(system.kinematics.wing_angles)(ys[:, :4]))[:, 0, 1]
    assert np.ptp(psi) > 1e-3  # the spars' phase turns the wing


# ----------------------------------------------------------------------------------------
# bad designs
# ----------------------------------------------------------------------------------------
def _with(**changes):
    data = _data()
    for path, value in changes.items():
        *tables, key = path.split("__")
        d = data
        for t in tables:
            d = d[t]
        d[key] = value
    return data


def test_a_stroke_past_the_singular_position_names_the_stroke_and_its_limit():
    with pytest.raises((DesignError, AssemblyError)) as err:
        validate(_with(transmission__stroke="60 um"))
    msg = str(err.value)
    assert msg.startswith("transmission.stroke: drives the two-stage transmission")
    assert "a stroke below 48.07 um" in msg and "\n" not in msg


def test_the_differential_does_not_assemble_past_its_phase_limit(system):
    """The table bounds each spar's stroke; the spars' phase is the motion's, and past
    asin(h/L) the wing angles are NaN (an integration that gets there fails), never a
    silently wrong rotation."""
    kin = system.kinematics
    diff = kin.differential
    x = 10e-6  # one spar at +10 µm, the other at -10 µm: a 25° phase, past 14.48°
    assert float(kin.leading.spar_angle(x) - kin.lagging.spar_angle(-x)) > diff.max_phase
    angles = np.asarray(kin.wing_angles(jnp.array([-x, x, 0.0, 0.0])))
    assert np.isnan(angles[0, 1]) and np.all(np.isfinite(angles[1]))
    validate(_with(transmission__stroke="46 um"))  # the stroke itself is allowed


def test_other_bad_thorax_designs_are_named_errors():
    with pytest.raises(DesignError, match=r"^transmission\.spar_lenght: unknown key"):
        validate(_with(transmission__spar_lenght="4 mm"))
    with pytest.raises(DesignError, match=r"^transmission\.spar_separation: must not exceed"):
        validate(_with(transmission__spar_separation="5 mm"))
    with pytest.raises(DesignError, match=r"^actuator\.d31: .*must be non-zero"):
        validate(_with(actuator__d31="0 pm/V"))
    passive = _with()
    passive["wings"]["rotation"] = {"type": "passive", "hinge_stiffness": "1e-6 N*m/rad"}
    with pytest.raises(DesignError, match=r'^wings\.rotation\.type: .*sets the wings.*"driven"'):
        validate(passive)


def test_driven_rotation_on_a_crank_slider_is_a_named_error():
    data = tomllib.loads(CASES["apparatus"].design_path.read_text())
    data["wings"]["rotation"] = {"type": "driven"}
    with pytest.raises(DesignError, match=r"^wings\.rotation\.type: the crank-slider .*does not"):
        validate(data)


def test_spar_sinusoids_need_spars():
    data = tomllib.loads(CASES["hybrid-actuator"].design_path.read_text())
    data["drive"] = {"type": "spar-sinusoids", "amplitude": "100 V", "frequency": "100 Hz"}
    with pytest.raises(DesignError, match=r"^drive\.type: drives leading and lagging spars"):
        validate(data)


def test_the_cli_check_of_a_bad_stroke_is_one_line_and_exit_2(tmp_path):
    path = tmp_path / "thorax.toml"
    path.write_text(DESIGN.replace('stroke = "5 um"', 'stroke = "60 um"'))
    proc = run_cli(["check", path], tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "transmission.stroke" in lines[0], proc.stderr
    good = tmp_path / "good.toml"
    good.write_text(copy.copy(DESIGN))
    ok = run_cli(["check", good], tmp_path)
    assert ok.returncode == 0, ok.stderr
    assert "mfi-thorax" in ok.stdout and "4 coordinates" in ok.stdout
