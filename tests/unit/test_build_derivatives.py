"""The first stage of ``wingbeat sensitivity``: the system build differentiated by an
eager ``jax.jvp`` (``studies/sensitivity.py: _tangent``), and the helpers that let the
build's checks see traced values (``wingbeat/concrete.py``).

Each derivative of the system's arrays with respect to a design key is checked against
central differences of the build itself, by the file route: the key written into the
design table at p (1 ± h) in its own unit, validated and built again. The build has no
integration in it, so differences resolve its derivative to about 1e-8.
"""

from __future__ import annotations

import tomllib

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat.analysis.periodic import arrays_as_leaves
from wingbeat.cases import CASES
from wingbeat.concrete import concrete, is_traced, passing, real_scalar
from wingbeat.design.load import validate
from wingbeat.design.values import apply_values
from wingbeat.studies.sensitivity import _key_table, _raw, _tangent, differentiable_keys
from wingbeat.units import split_quantity

KEYS = {
    "drag-parity": [
        "drive.frequency", "drive.amplitude", "actuator.stiffness", "actuator.force_amplitude",
        "transmission.crank_length", "transmission.flexure.thickness",
        "wings.rotation.hinge_stiffness", "wings.left.inertia_zz", "wings.right.inertia_xy",
    ],
    "hybrid-actuator": [
        "transmission.L1", "transmission.L4", "transmission.delta1_range", "wings.marker_mass",
        "actuator.stiffness", "wings.rotation.mid_stroke_angle_of_attack",
    ],
}  # fmt: skip


def _data(case):
    return tomllib.loads(CASES[case].design_path.read_text())


def _arrays(resolved):
    return eqx.filter(arrays_as_leaves(resolved.system), eqx.is_inexact_array)


@pytest.mark.parametrize(
    ("case", "key"), [(c, k) for c, keys in KEYS.items() for k in keys], ids=lambda x: x
)
def test_build_derivative_equals_differences_of_the_build(case, key):
    data = _data(case)
    resolved = validate(data)
    tangent, why = _tangent(resolved.design, key)
    assert why is None, why
    value, unit = split_quantity(_raw(data, key), key)
    h = 1e-5 * abs(value)
    up, down = (_arrays(validate(apply_values(data, [key], [value + s * h], [unit])))
                for s in (1.0, -1.0))  # fmt: skip
    si_h = h * _key_table(resolved, data, [key])[0][0] / value
    diff = jax.tree_util.tree_map(lambda a, b: (np.asarray(a) - np.asarray(b)) / (2 * si_h),
                                  up, down)  # fmt: skip
    moved = 0
    for t, d in zip(jax.tree_util.tree_leaves(tangent), jax.tree_util.tree_leaves(diff),
                    strict=True):  # fmt: skip
        t, d = np.asarray(t), np.asarray(d)
        if t.size == 0:
            continue
        scale = max(np.max(np.abs(d)), np.max(np.abs(t)), 1e-300)
        assert np.max(np.abs(t - d)) <= 1e-6 * scale, (key, t, d)
        moved += bool(np.any(t != 0))
    assert moved >= 1  # the key reaches the system


def test_differentiable_keys_of_drag_parity_name_what_the_tests_check():
    data = _data("drag-parity")
    keys = differentiable_keys(validate(data), data)
    assert set(KEYS["drag-parity"]) <= set(keys)
    # refused: the Q-coefficients' equivalent rectangle (its checks convert to float)
    assert "wings.left.q_span" not in keys
    assert not any(k.startswith(("solver.", "studies.", "meta.")) for k in keys)


def test_concrete_helpers_on_numbers_and_jvp_tracers():
    assert real_scalar(2) == 2.0 and real_scalar(2.5) == 2.5
    assert real_scalar(True) is None and real_scalar("2") is None
    assert real_scalar(np.ones(2)) is None
    assert passing(3, 3.0) == 3.0 and not is_traced(3.0)
    seen = {}

    def f(x):
        seen["real"] = real_scalar(x)
        seen["concrete"] = concrete(x * 2.0)
        seen["traced"] = is_traced(x)
        y = passing(x, seen["real"])
        return y * y

    primal, tangent = jax.jvp(f, (jnp.asarray(3.0),), (jnp.asarray(1.0),))
    assert seen == {"real": 3.0, "concrete": np.asarray(6.0), "traced": True}
    assert float(primal) == 9.0 and float(tangent) == 6.0  # the value went on traced


def test_refined_peak_follows_a_sampled_sinusoid_smoothly():
    """The extremes of the sensitivity metrics (``refined_peak``): on x = sin(2π s + θ) sampled
    at 200 points per period, the parabola-refined maximum is within 2.3e-8 of 1 for
    every phase (asserted: 1e-6), where the bare sampled maximum is off by up to
    1 − cos(π/200) = 1.2e-4 and jumps when the largest sample moves on; its derivative in
    θ stays within 2.1e-6 of the true 0 (asserted: 2e-5)."""
    from wingbeat.analysis.sensitivity import refined_peak as _peak

    s = jnp.arange(200) / 200.0

    def refined(theta):
        return _peak(jnp.sin(2 * jnp.pi * s + theta))

    thetas = jnp.linspace(0.0, 2 * jnp.pi / 200 * 3, 61)  # across three sample spacings
    peaks = np.array([float(refined(t)) for t in thetas])
    bare = np.array([float(jnp.max(jnp.sin(2 * jnp.pi * s + t))) for t in thetas])
    assert np.max(np.abs(peaks - 1.0)) < 1e-6
    assert np.max(np.abs(bare - 1.0)) > 1e-4  # what the refinement removes
    slopes = np.array([float(jax.grad(refined)(t)) for t in thetas])
    assert np.max(np.abs(slopes)) < 2e-5  # the true peak does not move with the phase
