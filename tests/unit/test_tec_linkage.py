"""The trailing-edge-control linkage of Choi's thesis (section 2.4): eqs. (1)–(8) against
an independent numpy evaluation and the loop closure they come from, the SLSQP optimum
against Table 2.1 and a dense grid, the two readings of the length constraint, free play,
the arm-to-twist map, assembly and parameter errors, and the figures."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from wingbeat.errors import AssemblyError, DesignError, ParameterError
from wingbeat.mechanisms.tec_linkage import TECLinkage
from wingbeat.reports.tec_design import plot_free_play_map, plot_tec_contour
from wingbeat.studies.tec_design import (
    BACKLASH,
    DESIGN_TWIST,
    MAX_LENGTH_DIFFERENCE,
    SHAFT_LENGTH,
    TURNING_LIMIT,
    free_play_map,
    optimise_tec,
    tec_grid,
)

DEG = np.pi / 180
MM = 1e-3
R3, T3 = SHAFT_LENGTH, DESIGN_TWIST
#: Table 2.1 of the thesis [mm]
TABLE_2_1 = {"r1": 8.2, "r2": 8.3, "h1": 17.6, "h2": 33.3, "h3": 5.4}
#: designs inside the range of the equations: (θ1, θ2) [rad], θ1 > θ3
DESIGNS = [(31.9 * DEG, 60 * DEG), (15 * DEG, 20 * DEG), (45 * DEG, 35 * DEG), (75 * DEG, 5 * DEG)]


def numpy_tec(r3, t3, t1, t2):
    """Eqs. (1)–(8) typed in again from the thesis, in numpy."""
    r1 = r3 * np.sin(t3) / np.sin(t1)
    l1 = r1 * (1 - np.cos(t1))
    h1 = r3 * np.cos(t3) - np.sqrt(r1**2 - r3**2 * np.sin(t3) ** 2)
    t4 = np.arcsin(r3 * np.sin(t3) / r1)
    r2 = np.sin(t4) * r1 * (2 - np.cos(t1)) / (np.sin(t2) + np.sin(t4) * (np.cos(t2) - 1))
    l2 = r2 * (1 - np.cos(t2))
    h3 = l1 + l2
    h2 = h1 + (r1 + h3) * np.cos(t4) + r2 * np.cos(t2)
    return dict(r1=r1, l1=l1, h1=h1, theta4=t4, r2=r2, l2=l2, h3=h3, h2=h2)


@pytest.fixture(scope="module")
def optimum():
    return optimise_tec()


@pytest.fixture(scope="module")
def coarse_grid():
    axis = np.radians(np.linspace(2.0, 80.0, 40))
    return tec_grid(R3, T3, axis, axis)


# -- eqs. (1)-(8) ----------------------------------------------------------------------------
@pytest.mark.parametrize("t1, t2", DESIGNS)
def test_equations_match_numpy(t1, t2):
    link = TECLinkage(R3, T3, t1, t2)
    for key, expected in numpy_tec(R3, T3, t1, t2).items():
        assert float(getattr(link, key)) == pytest.approx(expected, rel=1e-13, abs=1e-16), key
    assert float(link.mean_length) == pytest.approx(float(link.r1 + link.r2) / 2, rel=1e-15)


@pytest.mark.parametrize("t1, t2", DESIGNS)
def test_equations_close_the_planar_loop(t1, t2):
    """The frame of the module docstring: U + r1 e(θ4) = S (eqs. 4, 5) and
    L + r2 (−cos θ2, sin θ2) = U + (r1 + h3) e(θ4) (eqs. 7, 8); θ4 = θ1 and
    h1 = r3 sin(θ1 − θ3)/sin θ1."""
    d = TECLinkage(R3, T3, t1, t2).dimensions()
    e4 = np.array([np.cos(d["theta4"]), np.sin(d["theta4"])])
    shaft_tip = R3 * np.array([np.cos(T3), np.sin(T3)])
    upper, lower = np.array([d["h1"], 0.0]), np.array([d["h2"], 0.0])
    np.testing.assert_allclose(upper + d["r1"] * e4, shaft_tip, rtol=0, atol=1e-15)
    p = upper + (d["r1"] + d["h3"]) * e4
    np.testing.assert_allclose(lower + d["r2"] * np.array([-np.cos(t2), np.sin(t2)]), p, atol=1e-15)
    assert d["theta4"] == pytest.approx(t1, rel=1e-12)
    assert d["h1"] == pytest.approx(R3 * np.sin(t1 - T3) / np.sin(t1), rel=1e-12)


def test_grid_linkage_broadcasts_like_scalars(coarse_grid):
    i, j = 17, 23
    link = TECLinkage(R3, T3, coarse_grid.theta1[i], coarse_grid.theta2[j])
    assert coarse_grid.r1[i, j] == pytest.approx(float(link.r1), rel=1e-14)
    assert coarse_grid.h2[i, j] == pytest.approx(float(link.h2), rel=1e-14)
    assert coarse_grid.mean_length[i, j] == pytest.approx(float(link.mean_length), rel=1e-14)


def test_jax_gradients_match_central_differences():
    """jax.grad of the objective and of r1 − r2 (what SLSQP is given) against a central
    difference, used here as a test reference only."""

    def mean(x):
        return TECLinkage(R3, T3, x[0], x[1]).mean_length

    def diff(x):
        return TECLinkage(R3, T3, x[0], x[1]).length_difference

    h = 1e-6
    for x in (np.array([0.557, 1.047]), np.array([0.4, 0.7]), np.array([1.2, 0.3])):
        for f in (mean, diff):
            g = np.asarray(jax.grad(f)(x))
            fd = [(float(f(x + h * e)) - float(f(x - h * e))) / (2 * h) for e in np.eye(2)]
            np.testing.assert_allclose(g, fd, rtol=1e-7, atol=1e-12)


# -- the optimum -------------------------------------------------------------------------------
def test_optimum_reproduces_table_2_1(optimum):
    assert optimum.success, optimum.message
    assert optimum.two_sided
    d = optimum.linkage.dimensions()
    for key, printed in TABLE_2_1.items():
        assert d[key] / MM == pytest.approx(printed, abs=0.1), key
    # the dense-grid reading of the brief: θ1 ≈ 31.9°, θ2 on the 60° limit
    assert np.degrees(optimum.theta1) == pytest.approx(31.93, abs=0.01)
    assert optimum.theta2 == pytest.approx(TURNING_LIMIT, abs=1e-12)
    assert d["r1"] / MM == pytest.approx(8.209, abs=2e-3)
    assert d["r2"] / MM == pytest.approx(8.307, abs=2e-3)
    assert d["h1"] / MM == pytest.approx(17.65, abs=5e-3)
    assert d["h2"] / MM == pytest.approx(33.35, abs=5e-3)
    assert d["h3"] / MM == pytest.approx(5.395, abs=2e-3)
    # the active constraint is r2 − r1 = d (the side eq. (9) as printed leaves out)
    assert optimum.length_difference == pytest.approx(-MAX_LENGTH_DIFFERENCE, abs=1e-12)
    assert optimum.constraints["lower_length_margin"] == pytest.approx(0.0, abs=1e-12)
    assert min(optimum.constraints.values()) > -1e-12
    optimum.linkage.check_assembly(TURNING_LIMIT)  # the optimum can be built


def test_optimum_agrees_with_dense_grid(optimum):
    step = 0.005 * DEG
    t1 = np.arange(28.0 * DEG, 36.0 * DEG, step)
    t2 = np.radians(np.linspace(55.0, 60.0, 1001))  # ends exactly on the limit
    grid = tec_grid(R3, T3, t1, t2, TURNING_LIMIT, MAX_LENGTH_DIFFERENCE)
    assert grid.best_index is not None
    b1, b2 = grid.best_theta
    assert abs(b1 - optimum.theta1) <= step
    assert abs(b2 - optimum.theta2) <= 1e-12
    assert optimum.objective <= grid.best_mean_length + 1e-12
    assert grid.best_mean_length - optimum.objective < 1e-5 * MM  # tiny: one grid step
    # the coarse default-sized grid agrees to its spacing too
    coarse = tec_grid()
    spacing = np.diff(coarse.theta1)[0]
    assert abs(coarse.best_theta[0] - optimum.theta1) <= 2 * spacing
    assert optimum.objective <= coarse.best_mean_length + 1e-12


def test_one_sided_reading_misses_table_2_1(optimum):
    """Eq. (9) as printed (r1 − r2 < 0.1 mm) is inactive at its optimum and gives
    r1 = 7.52, r2 = 8.90 mm, not Table 2.1's 8.2 and 8.3 mm."""
    one = optimise_tec(two_sided=False)
    assert one.success, one.message
    d = one.linkage.dimensions()
    assert np.degrees(one.theta1) == pytest.approx(35.3, abs=0.05)
    assert d["r1"] / MM == pytest.approx(7.52, abs=0.01)
    assert d["r2"] / MM == pytest.approx(8.90, abs=0.01)
    assert abs(d["r1"] / MM - TABLE_2_1["r1"]) > 0.5
    assert abs(d["r2"] / MM - TABLE_2_1["r2"]) > 0.5
    assert one.constraints["upper_length_margin"] > 1.0 * MM  # the constraint does nothing
    assert one.objective < optimum.objective  # a looser problem, a smaller mean
    # the grid's one-sided best agrees
    grid = tec_grid(R3, T3, np.radians(np.linspace(30, 40, 401)), np.radians([58.0, 59.0, 60.0]))
    i, j = grid.best_point(grid.upper_ok & grid.theta1_ok & grid.theta2_ok & grid.assembles)
    assert grid.theta1[i] == pytest.approx(one.theta1, abs=0.025 * DEG)


# -- free play -----------------------------------------------------------------------------------
def test_free_play_initial_and_optimised(optimum):
    initial = float(TECLinkage.free_play_arc(BACKLASH, R3))
    assert initial / MM == pytest.approx(25 * 6 * DEG, rel=1e-14)  # 2.618 mm
    assert initial / MM == pytest.approx(2.618, abs=1e-3)
    assert abs(initial / MM - 2.6) < 0.15
    link = optimum.linkage
    optimised = float(link.free_play_at_root(BACKLASH))
    assert optimised == pytest.approx(float(link.r2) * 6 * DEG, rel=1e-14)  # r2 is the larger
    assert optimised / MM == pytest.approx(0.870, abs=1e-3)
    assert abs(optimised / MM - 0.9) < 0.15


def test_free_play_map_matches_linkage(coarse_grid, optimum):
    fp = free_play_map(coarse_grid, BACKLASH, optimum)
    i, j = 12, 30
    link = TECLinkage(R3, T3, coarse_grid.theta1[i], coarse_grid.theta2[j])
    assert fp.free_play[i, j] == pytest.approx(
        2 * BACKLASH * max(float(link.r1), float(link.r2)), rel=1e-14
    )
    assert fp.twist_play_roll[i, j] == pytest.approx(
        float(link.twist_free_play(BACKLASH, arm="roll")), rel=1e-14
    )
    assert fp.initial_free_play / MM == pytest.approx(2.618, abs=1e-3)
    assert fp.initial_twist_play == BACKLASH
    assert fp.optimum_free_play / MM == pytest.approx(0.870, abs=1e-3)


# -- arm angle -> shaft twist -----------------------------------------------------------------------
@pytest.mark.parametrize("t1, t2", DESIGNS)
def test_design_angles_give_design_twist(t1, t2):
    """Eq. (1): the rolling arm at θ1 twists the shaft by θ3; eq. (7) through the
    multi-DOF lever: the pitching-yawing arm at θ2 does too."""
    link = TECLinkage(R3, T3, t1, t2)
    assert float(link.twist(t1, "roll")) == pytest.approx(T3, rel=1e-14)
    assert float(link.twist(t2, "pitch_yaw")) == pytest.approx(T3, rel=1e-13)
    assert float(link.arm_angle(T3, "roll")) == pytest.approx(t1, rel=1e-12)


@pytest.mark.parametrize("arm", ["roll", "pitch_yaw"])
def test_twist_map_is_odd_and_inverted_by_arm_angle(optimum, arm):
    link = optimum.linkage
    a = np.linspace(-60, 60, 25) * DEG
    t = np.asarray(link.twist(a, arm))
    np.testing.assert_allclose(np.asarray(link.twist(-a, arm)), -t, rtol=0, atol=1e-16)
    np.testing.assert_allclose(np.asarray(link.arm_angle(t, arm)), a, rtol=1e-12, atol=1e-15)
    # dt/da by jax.grad against differentiating r sin a = r3 sin t by hand
    r = float(link.effective_arm(arm))
    np.testing.assert_allclose(
        np.asarray(link.twist_ratio(a, arm)), r * np.cos(a) / (R3 * np.cos(t)), rtol=1e-12
    )


@pytest.mark.parametrize("arm", ["roll", "pitch_yaw"])
def test_twist_free_play_against_linearised_form(optimum, arm):
    link = optimum.linkage
    a = float(link.arm_angle(T3, arm))
    linear = float(link.effective_arm(arm)) * np.cos(a) / (R3 * np.cos(T3))
    small = 1e-5
    assert float(link.twist_free_play(small, arm=arm)) == pytest.approx(small * linear, rel=1e-8)
    exact = float(link.twist_free_play(BACKLASH, arm=arm))
    assert exact == pytest.approx(BACKLASH * linear, rel=5e-3)  # ±3° is nearly linear
    assert exact != pytest.approx(BACKLASH * linear, rel=1e-9)  # ... but not exactly
    assert exact < BACKLASH  # less twist play than with the actuator on the shaft (±3°)


# -- errors ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "t1, t2, quantity, words",
    [
        (200 * DEG, 30 * DEG, "r1", "cannot reach"),  # sin θ1 < 0: r1 < 0 < r3 sin θ3
        (40 * DEG, 120 * DEG, "r2", "denominator"),  # eq. (7)'s denominator < 0
        (30 * DEG, 0.0, "r2", "denominator"),  # ... = 0: r2 infinite
        (100 * DEG, 30 * DEG, "theta1", "outside"),  # θ4 = asin(sin θ1) ≠ θ1
        (0.0, 30 * DEG, "theta1", "outside"),  # r1 infinite
        (30 * DEG, 90 * DEG, "theta2", "outside"),
        (30 * DEG, 70 * DEG, "theta2", "turning limit"),
        (65 * DEG, 30 * DEG, "theta1", "turning limit"),
        (5 * DEG, 30 * DEG, "h1", "theta1 > theta3"),  # θ1 < θ3: h1 < 0
    ],
)
def test_check_assembly_names_key_value_and_allowed(t1, t2, quantity, words):
    link = TECLinkage(R3, T3, t1, t2)
    with pytest.raises(AssemblyError) as err:
        link.check_assembly(TURNING_LIMIT, key="wing.tec")
    msg = str(err.value)
    assert msg.startswith(f"wing.tec.{quantity}: "), msg
    assert words in msg and "got " in msg and "allowed " in msg, msg
    with pytest.raises(AssemblyError, match=r"^transmission\."):
        link.check_assembly()


def test_check_assembly_messages_carry_the_value():
    with pytest.raises(AssemblyError, match=r"got 70 deg; allowed 0 < theta2 <= 60 deg"):
        TECLinkage(R3, T3, 30 * DEG, 70 * DEG).check_assembly()
    TECLinkage(R3, T3, 30 * DEG, 70 * DEG).check_assembly(turning_limit=75 * DEG)
    with pytest.raises(ParameterError) as err:
        TECLinkage(R3, T3, 30 * DEG, 30 * DEG).check_assembly(turning_limit=2.0)
    assert err.value.key == "turning_limit"


@pytest.mark.parametrize(
    "kwargs, key",
    [
        (dict(shaft_length=np.nan), "shaft_length"),
        (dict(shaft_length=-0.025), "shaft_length"),
        (dict(design_twist=-0.1), "design_twist"),
        (dict(design_twist=0.0), "design_twist"),
        (dict(design_twist=np.pi / 2), "design_twist"),
        (dict(theta1=-0.3), "theta1"),
        (dict(theta2=np.inf), "theta2"),
        (dict(theta2=np.array([0.3, np.nan])), "theta2"),
        (dict(shaft_spacing=0.0), "shaft_spacing"),
    ],
)
def test_parameter_errors_name_the_argument(kwargs, key):
    args = dict(shaft_length=R3, design_twist=T3, theta1=0.5, theta2=1.0) | kwargs
    with pytest.raises(ParameterError) as err:
        TECLinkage(**args)
    assert err.value.key == key
    assert isinstance(err.value, DesignError) and err.value.allowed


def test_traced_values_are_not_checked_and_bad_arm_is():
    r1 = jax.jit(lambda t: TECLinkage(R3, T3, t, 1.0).r1)(-0.5)  # no error under jit
    assert float(r1) < 0
    with pytest.raises(ParameterError, match="arm"):
        TECLinkage(R3, T3, 0.5, 1.0).twist(0.1, arm="yaw")


def test_study_inputs_are_checked():
    with pytest.raises(ParameterError) as err:
        optimise_tec(turning_limit=100 * DEG)
    assert err.value.key == "turning_limit"
    with pytest.raises(ParameterError) as err:
        optimise_tec(max_length_difference=-1e-4)
    assert err.value.key == "max_length_difference"
    with pytest.raises(ParameterError) as err:
        tec_grid(theta1_grid=np.radians([10.0, 95.0]))
    assert err.value.key == "theta1_grid"


# -- results and figures ------------------------------------------------------------------------------
def test_datasets_carry_units(optimum, coarse_grid):
    ds = optimum.to_xarray()
    assert ds["r1"].attrs["units"] == "m" and ds["theta1"].attrs["units"] == "rad"
    assert float(ds["h2"]) == pytest.approx(float(optimum.linkage.h2))
    assert ds.attrs["length_constraint"] == "|r1 - r2| < d"
    g = coarse_grid.to_xarray()
    assert g["mean_length"].attrs["units"] == "m" and g["theta2"].attrs["units"] == "rad"
    assert g["feasible"].dtype == bool
    fp = free_play_map(coarse_grid).to_xarray()
    assert fp["free_play"].attrs["units"] == "m"
    assert fp.attrs["initial_free_play_m"] == pytest.approx(2.618e-3, abs=1e-6)


def test_figures_write_png(tmp_path, coarse_grid, optimum):
    paths = [
        plot_tec_contour(coarse_grid, optimum, tmp_path / "contour.png"),
        plot_tec_contour(coarse_grid, None, tmp_path / "contour_bare.png"),
        plot_free_play_map(free_play_map(coarse_grid, BACKLASH, optimum), tmp_path / "fp.png"),
    ]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
