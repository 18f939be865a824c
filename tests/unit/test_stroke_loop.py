"""The stroke-by-stroke amplitude loop (`control/stroke_loop.py`) on a damped linear
oscillator of the system protocol, whose steady amplitude has a closed form:

    m ẍ + c ẋ + k x = f_V Σ_j u_j sin(ω t),   A = f_V Σ_j u_j / |k − m ω² + i c ω|.

m = 1, c = 300, k = 1e4 (SI), f = 1 Hz: both poles (−38 and −262 1/s) are real and fast,
so a change of drive amplitude settles within a fraction of a stroke and the loop sees
the quasi-steady plant A_k = G u_k of the gain rule.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.actuators.piezo import LinearPiezoActuator
from wingbeat.aero.passive import LumpedPassiveAero, PassiveAeroIntegrals
from wingbeat.analysis.periodic import simulate
from wingbeat.control import (
    PDController,
    StrokeAmplitudeLoop,
    simulate_stroke_loop,
    stroke_half_amplitude,
    stroke_loop,
    stroke_loop_gains,
)
from wingbeat.dynamics.flapping import (
    ConstantVoltage,
    FlappingSystem,
    Kinematics,
    SinusoidalVoltage,
    Wing,
)
from wingbeat.errors import ParameterError
from wingbeat.geometry.planform import Rectangular

M, C, K, F_V, FREQ = 1.0, 300.0, 1.0e4, 1.0e3, 1.0
OMEGA = 2.0 * math.pi * FREQ
IMPEDANCE = abs(K - M * OMEGA**2 + 1j * C * OMEGA)  # [N/rad]
GAIN = F_V / IMPEDANCE  # dA/du [rad/V], one drive of ratio 1
TARGET = 0.5  # [rad]
SAMPLES = 401


class _Kinematics(eqx.Module):
    def wing_angles(self, q):
        """One "wing" whose stroke angle is the oscillator's x (ψ = 0)."""
        return jnp.stack([jnp.stack([q[0], jnp.zeros_like(q[0])])])


class Oscillator(eqx.Module):
    """``m ẍ + c ẋ + k x − β x³ = f_V Σ drives(t)`` (β > 0 softens: escape past √(k/β))."""

    mass: float
    damping: float
    stiffness: float
    force_per_volt: float
    drives: tuple
    cubic: float = 0.0
    kinematics: _Kinematics = _Kinematics()
    coordinate_names = ("x",)

    @property
    def period(self):
        return self.drives[0].period

    def initial_state(self):
        return jnp.zeros(2)

    def vector_field(self, t, y, args=None):
        force = self.force_per_volt * sum(d(t) for d in self.drives)
        spring = self.stiffness * y[0] - self.cubic * y[0] ** 3
        return jnp.stack([y[1], (force - self.damping * y[1] - spring) / self.mass])


def oscillator(amplitudes=(1.0,), cubic=0.0, stiffness=K):
    drives = tuple(SinusoidalVoltage(a, FREQ) for a in amplitudes)
    return Oscillator(M, C, stiffness, F_V, drives, cubic)


def make_loop(system=None, fraction=0.5, target=TARGET, u0=1.0, u_min=0.0, u_max=20.0, **kw):
    system = oscillator() if system is None else system
    ratio_sum = sum(d.amplitude for d in system.drives) / system.drives[0].amplitude
    controller = kw.pop("controller", None) or stroke_loop_gains(GAIN * ratio_sum, fraction)
    kw.setdefault("samples_per_period", SAMPLES)
    return StrokeAmplitudeLoop(system, controller, target, u0, u_min, u_max, **kw)


@pytest.mark.parametrize("amplitudes", [(1.0,), (2.0, 1.0)])
def test_command_converges_to_the_closed_form_drive(amplitudes):
    """u* = target |k − mω² + icω| / (f_V Σ a_j/a_0): drive j gets u a_j / a_0."""
    run = simulate_stroke_loop(make_loop(oscillator(amplitudes)), 24)
    ratio_sum = sum(amplitudes) / amplitudes[0]
    u_star = TARGET * IMPEDANCE / (F_V * ratio_sum)
    assert run.success and not run.saturated, run.message
    assert run.message == "completed 24 strokes"
    assert run.command[-1] == pytest.approx(u_star, rel=1e-5)
    assert run.next_command == pytest.approx(u_star, rel=1e-5)
    assert run.amplitude[-1] == pytest.approx(TARGET, rel=1e-5)
    assert run.settled_stroke is not None and run.settled_stroke < 24
    np.testing.assert_array_equal(run.stroke, np.arange(24))
    np.testing.assert_allclose(run.error, TARGET - run.amplitude, rtol=0, atol=1e-15)


@pytest.mark.parametrize("fraction", [0.5, 1.5])
def test_error_falls_by_one_minus_fraction_per_stroke(fraction):
    """Quasi-steady plant A_k = G u_k, K_p = a/G: e_{k+1} = (1 − a) e_k, so
    stroke by stroke; with a = 1.5 it alternates in sign and still converges. (The sampled
    peaks read A 3e-6 low, so the measured factor is 1 − a (1 − 3e-6).)"""
    run = simulate_stroke_loop(make_loop(fraction=fraction), 14)
    e = run.error
    np.testing.assert_allclose(e[1:], (1.0 - fraction) * e[:-1], rtol=3e-5, atol=1e-12)
    if fraction > 1:
        assert np.all(np.sign(e[1:]) == -np.sign(e[:-1]))
    assert abs(e[-1]) < 1e-3 * abs(e[0])
    # settled: the first stroke from which |e| <= 1e-3 target, from e_k = e_0 |1 − a|^k
    k_settle = math.ceil(math.log(1e-3 * TARGET / abs(e[0])) / math.log(abs(1.0 - fraction)))
    assert run.settled_stroke == k_settle


def test_derivative_term_follows_the_second_order_recursion():
    """b = G K_d f: e_{k+1} = (1 − a − b) e_k + b e_{k−1}, e_{−1} = 0."""
    a, b = 0.6, 0.2
    controller = stroke_loop_gains(GAIN, a, derivative=b, frequency=FREQ)
    assert controller.derivative_gain == pytest.approx(b / (GAIN * FREQ))
    run = simulate_stroke_loop(make_loop(controller=controller), 16)
    e = run.error
    previous = np.concatenate([[0.0], e[:-2]])  # e_{k-1}, with e_{-1} = 0
    expected = (1 - a - b) * e[:-1] + b * previous
    np.testing.assert_allclose(e[1:], expected, rtol=3e-5, atol=1e-12)
    assert abs(e[-1]) < 1e-3 * abs(e[0])


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"fraction": 0.0}, "fraction"),
        ({"fraction": 2.0}, "fraction"),
        ({"fraction": -0.5}, "fraction"),
        ({"fraction": float("nan")}, "fraction"),
        ({"gain": 0.0}, "gain"),
        ({"gain": -0.1}, "gain"),
        ({"derivative": 0.5, "fraction": 1.2, "frequency": 1.0}, "derivative"),
        ({"derivative": -1.0, "frequency": 1.0}, "derivative"),
        ({"derivative": 0.1}, "frequency"),
        ({"derivative": 0.1, "frequency": 0.0}, "frequency"),
    ],
)
def test_gain_rule_refuses_unstable_or_bad_arguments(kwargs, key):
    args = {"gain": GAIN, **kwargs}
    with pytest.raises(ParameterError) as err:
        stroke_loop_gains(**args)
    assert err.value.key == key


def test_gain_rule_is_fraction_over_gain():
    c = stroke_loop_gains(0.25, 0.8)
    assert (c.proportional_gain, c.derivative_gain) == (pytest.approx(3.2), 0.0)


@pytest.mark.parametrize(
    ("target", "u0", "u_min", "u_max", "name", "bound"),
    [(TARGET, 1.0, 0.0, 3.0, "u_max", 3.0), (0.05, 4.0, 2.0, 20.0, "u_min", 2.0)],
)
def test_saturation_is_reported(target, u0, u_min, u_max, name, bound):
    """A target beyond the actuator's range: the command ends at the limit, the run says so."""
    run = simulate_stroke_loop(make_loop(target=target, u0=u0, u_min=u_min, u_max=u_max), 8)
    assert run.success and run.saturated
    assert run.command[-1] == bound and run.next_command == bound
    assert run.amplitude[-1] == pytest.approx(GAIN * bound, rel=1e-4)
    assert f"saturated at {name} = {bound:g} V" in run.message
    assert ("above" if name == "u_max" else "below") + f" what {name} gives" in run.message
    assert run.settled_stroke is None
    assert np.all(run.saturation[1:] == (1 if name == "u_max" else -1))


def test_period_program_compiles_once():
    """Strokes 2..N reuse stroke 1's compilation; so does a loop with other numbers."""
    cache = stroke_loop._period._jit._cached._cache_size  # its filter_jit (store off)
    loop = make_loop(oscillator(stiffness=1.1e4), samples_per_period=301)
    before = cache()
    simulate_stroke_loop(loop, 1)
    after_one = cache()
    assert after_one - before <= 1
    simulate_stroke_loop(loop, 6)
    other = make_loop(oscillator(stiffness=0.9e4), target=0.3, u0=2.0, samples_per_period=301)
    simulate_stroke_loop(other, 3)
    assert cache() == after_one


def test_input_system_and_loop_are_not_modified():
    system = oscillator((2.0, 1.0))
    loop = make_loop(system)
    leaves = jax.tree_util.tree_leaves((system, loop))
    simulate_stroke_loop(loop, 3)
    after = jax.tree_util.tree_leaves((system, loop))
    assert [type(v) for v in after] == [type(v) for v in leaves]
    assert all(np.array_equal(a, b) for a, b in zip(after, leaves, strict=True))
    assert system.drives[0].amplitude == 2.0 and system.drives[1].amplitude == 1.0
    # the per-period system is a copy with the drive amplitudes scaled
    scaled = loop.system_at(3.0)
    assert [d.amplitude for d in scaled.drives] == [3.0, 1.5]
    assert system.drives[0].amplitude == 2.0


def test_history_and_xarray():
    strokes = 4
    run = simulate_stroke_loop(make_loop(), strokes)
    assert run.time.shape == (strokes * (SAMPLES - 1) + 1,)
    assert run.time[0] == 0.0 and run.time[-1] == pytest.approx(strokes / FREQ)
    assert np.all(np.diff(run.time) > 0)
    for k in range(strokes):
        inside = (run.time >= k / FREQ) & (run.time < (k + 1) / FREQ)
        assert np.all(run.drive_amplitude[inside] == run.command[k])
    # the history's φ is what the measurement read
    last = run.time >= (strokes - 1) / FREQ - 1e-12
    assert 0.5 * np.ptp(run.phi[last]) == pytest.approx(run.amplitude[-1], rel=1e-12)
    ds = run.to_xarray()
    for name in [*ds.data_vars, *ds.coords]:
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"], name
    assert ds["command"].attrs["units"] == "V" and ds["amplitude"].attrs["units"] == "rad"
    assert ds["time"].attrs["units"] == "s"
    assert ds.sizes == {"stroke": strokes, "time": run.time.size}
    assert ds.attrs["success"] == 1 and ds.attrs["target_rad"] == TARGET


def test_custom_measure():
    """A measure of the velocity amplitude, target ω A: the same drive as for A."""
    loop = make_loop(
        target=TARGET * OMEGA,
        controller=stroke_loop_gains(GAIN * OMEGA, 0.5),
        measure=lambda system, t, y: 0.5 * (jnp.max(y[:, 1]) - jnp.min(y[:, 1])),
    )
    run = simulate_stroke_loop(loop, 20)
    assert run.next_command == pytest.approx(TARGET * IMPEDANCE / F_V, rel=1e-5)


def test_default_measure_is_half_peak_to_peak_of_wing_0():
    t = jnp.linspace(0.0, 1.0, 101)
    y = jnp.stack([0.3 + 0.2 * jnp.sin(2 * jnp.pi * t), jnp.zeros_like(t)], axis=1)
    assert float(stroke_half_amplitude(oscillator(), t, y)) == pytest.approx(0.2, rel=1e-12)


def test_a_failed_stroke_ends_the_run_and_is_named():
    """A softening spring (escape past √(k/β) = 0.5 rad) and a target beyond it: the
    state escapes to infinity in the stroke the loop pushes past the barrier."""
    loop = make_loop(oscillator(cubic=4.0e4), target=1.0, u0=2.0, u_max=50.0)
    run = simulate_stroke_loop(loop, 12)
    assert not run.success
    k = run.stroke.size
    assert 0 < k < 12
    assert run.message == f"stroke {k}: non-finite state"
    assert np.all(np.isfinite(run.amplitude)) and np.all(np.isfinite(run.final_state))
    steps = simulate_stroke_loop(make_loop(), 3, max_steps=4)
    assert not steps.success and steps.message.startswith("stroke 0: step limit")
    assert steps.stroke.size == 0 and steps.time.size == 0


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"target": 0.0}, "target"),
        ({"target": -0.1}, "target"),
        ({"u0": 25.0}, "u0"),
        ({"u0": -1.0}, "u0"),
        ({"u_min": 5.0, "u_max": 5.0, "u0": 5.0}, "u_max"),
        ({"samples_per_period": 2}, "samples_per_period"),
        ({"measure": "amplitude"}, "measure"),
        ({"controller": object()}, "controller"),
    ],
)
def test_loop_refuses_bad_fields(kwargs, key):
    with pytest.raises(ParameterError) as err:
        make_loop(**kwargs)
    assert err.value.key == key


def test_loop_refuses_a_system_without_a_period_or_sinusoidal_drives():
    for drives in ((ConstantVoltage(1.0),), (SinusoidalVoltage(0.0, FREQ),)):
        system = Oscillator(M, C, K, F_V, drives)
        with pytest.raises(ParameterError) as err:
            StrokeAmplitudeLoop(system, PDController(1.0, 0.0), TARGET, 1.0, 0.0, 2.0)
        assert err.value.key == "system"


@pytest.mark.parametrize(("strokes", "key"), [(0, "strokes"), (2.5, "strokes"), (True, "strokes")])
def test_run_refuses_bad_stroke_counts(strokes, key):
    with pytest.raises(ParameterError) as err:
        simulate_stroke_loop(make_loop(), strokes)
    assert err.value.key == key


# ---- a FlappingSystem: one wing on a lever, passive rotation, quasi-steady aero ------------
class _LeverWing(Kinematics):
    """q = (φ, ψ) of one wing; the actuator tip moves x = φ / lever [m]."""

    lever: float  # [rad/m]
    coordinate_names = ("phi", "psi")

    def wing_angles(self, q):
        return q[None, :2]

    def actuator_deflections(self, q):
        return q[:1] / self.lever

    def flexure_deflections(self, q):
        return jnp.zeros(0)


def lever_wing_system(amplitude=20.0, frequency=80.0):
    inertia = np.array([[4.2, 1.56, 0.0], [1.56, 46.3, 0.0], [0.0, 0.0, 50.5]]) * 1e-12
    planform = Rectangular(span=16e-3, chord=4.5e-3)
    aero = LumpedPassiveAero(PassiveAeroIntegrals.from_planform(planform), rho=1.225)
    wing = Wing(jnp.asarray(inertia), 6e-7, jnp.zeros(3), 5e-6, aero)
    actuator = LinearPiezoActuator(467.0, 1.2e-3)
    drive = SinusoidalVoltage(amplitude, frequency)
    return FlappingSystem(_LeverWing(5000.0), (wing,), jnp.zeros(0), (actuator,), (drive,), (1,))


def test_on_a_flapping_system():
    """At a constant command (zero gains) the loop's stroke-by-stroke history is one
    continuous simulation of the system with its drive amplitude set to u0; closed, the
    loop draws the stroke amplitude to the target; the system is left as it was."""
    system = lever_wing_system()
    leaves = jax.tree_util.tree_leaves(system)
    tol = {"rtol": 1e-9, "atol": 1e-12}
    held = StrokeAmplitudeLoop(system, PDController(0.0, 0.0), 0.5, 30.0, 0.0, 100.0,
                               samples_per_period=101)  # fmt: skip
    run = simulate_stroke_loop(held, 3, **tol)
    at_u0 = eqx.tree_at(lambda s: s.drives[0].amplitude, system, 30.0)
    ref = simulate(at_u0, at_u0.initial_state(), 3 * system.period, n_samples=301, **tol)
    assert run.success and ref.success
    np.testing.assert_allclose(run.time, ref.time, rtol=1e-12)
    np.testing.assert_allclose(run.phi, ref.state[:, 0], rtol=0, atol=1e-7)
    np.testing.assert_allclose(run.final_state, ref.state[-1], rtol=1e-6, atol=1e-6)
    assert np.all(run.command == 30.0)

    loop = eqx.tree_at(
        lambda lp: (lp.controller, lp.u0), held, (stroke_loop_gains(0.02, 0.5), 20.0)
    )
    closed = simulate_stroke_loop(loop, 12, **tol)
    assert closed.success, closed.message
    assert closed.error[0] > 0.1
    assert abs(closed.error[-1]) < 0.1 * abs(closed.error[0])
    assert all(np.array_equal(a, b) for a, b in zip(jax.tree_util.tree_leaves(system), leaves,
                                                   strict=True))  # fmt: skip
    assert system.drives[0].amplitude == 20.0
