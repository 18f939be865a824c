"""Left-right wing pairs, ``[variants.*]`` and the differential-lock study's systems, on
the drag-parity case file (no solves: structure and values only)."""

from __future__ import annotations

import tomllib

import jax
import numpy as np
import pytest

from wingbeat.cases import CASES
from wingbeat.design.load import validate
from wingbeat.dynamics.flapping import StrokeLock
from wingbeat.errors import DesignError
from wingbeat.studies.differential_lock import locked
from wingbeat.studies.sweep import swept_design

DATA = tomllib.loads(CASES["drag-parity"].design_path.read_text())
MG_MM2 = 1e-12  # mg·mm² -> kg·m²


@pytest.fixture(scope="module")
def resolved():
    return validate(DATA, "drag_parity.toml")


def _leaves(system):
    return [np.asarray(x) for x in jax.tree_util.tree_leaves(system)]


def test_variants_change_only_the_keys_they_set(resolved):
    names = [v.name for v in resolved.variants]
    assert names == ["uncut", "one_cut", "two_cut"]
    assert [v.label for v in resolved.variants] == ["Uncut", "1-Cut", "2-Cut"]
    nominal = resolved.system
    uncut = resolved.variants[0].resolved.system
    for a, b in zip(_leaves(nominal), _leaves(uncut), strict=True):
        np.testing.assert_array_equal(a, b)  # an empty set is the design itself
    one = resolved.variants[1].resolved.system
    # the right wing takes Table I's 1-Cut row; the left wing and the linkage do not change
    w = one.wings[1].inertia_W
    assert float(w[2, 2]) == pytest.approx(42.0 * MG_MM2, rel=1e-12)
    assert float(w[0, 0]) == pytest.approx(3.38 * MG_MM2, rel=1e-12)
    assert float(w[0, 1]) == pytest.approx(-1.43 * MG_MM2, rel=1e-12)
    assert float(w[1, 1]) == pytest.approx((42.0 - 3.38) * MG_MM2, rel=1e-12)  # flat plate
    for a, b in zip(_leaves(nominal.wings[0]), _leaves(one.wings[0]), strict=True):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(_leaves(nominal.kinematics), _leaves(one.kinematics), strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.allclose(np.asarray(nominal.wings[1].inertia_W), np.asarray(w), atol=0.0)


def test_left_right_pair_gives_each_side_its_wing(resolved):
    left, right = resolved.system.wings
    assert float(left.inertia_W[2, 2]) == pytest.approx(50.5 * MG_MM2, rel=1e-12)
    assert float(right.inertia_W[2, 2]) == pytest.approx(48.6 * MG_MM2, rel=1e-12)
    k = resolved.design.wings.rotation.hinge_stiffness
    assert float(left.hinge_stiffness) == float(right.hinge_stiffness) == k
    assert k == pytest.approx(4.2290e-6, rel=1e-12)


def test_locked_system_adds_only_the_stroke_lock(resolved):
    free, lock = resolved.system, locked(resolved)
    assert free.constraint is None
    assert isinstance(lock.constraint, StrokeLock)
    assert resolved.design.transmission.lock is False  # the input is not changed
    for a, b in zip(_leaves(free.wings), _leaves(lock.wings), strict=True):
        np.testing.assert_array_equal(a, b)


def test_sweeps_vary_the_design_not_its_variants():
    d = swept_design(DATA)
    assert "variants" not in d and "variants" in DATA
    assert validate(d).variants == ()


def _with(**tables):
    data = {k: v for k, v in DATA.items()}
    data.update(tables)
    return data


@pytest.mark.parametrize(
    ("edit", "key", "problem"),
    [
        ({"wings": {**DATA["wings"], "left": {"type": "rectangular-plate", "span": "16 mm",
                                                "chord": "4.5 mm", "mass": "0.6 mg"}}},
         "wings", "give both sides the same wing type"),
        ({"variants": {"x": {"set": {"meta.name": "y"}}}}, "variants.x.set",
         "a variant cannot change this"),
        ({"variants": {"x": {"set": {"transmission.crank_length": "0.05 mm"}}}},
         None, "variants.x.set: transmission.crank_length"),
        ({"variants": {"x": {"label": "X", "sett": {}}}}, "variants.x.sett", "unknown key"),
    ],
)  # fmt: skip
def test_bad_pairs_and_variants_name_their_key(edit, key, problem):
    with pytest.raises(Exception) as info:
        validate(_with(**edit))
    err = info.value
    if key is None:  # an assembly error inside a variant names the variant
        assert problem in str(err)
    else:
        assert isinstance(err, DesignError)
        assert err.key == key
        assert problem in str(err)
