"""The program store (wingbeat.programs): a stored program gives the traced program's
result to the bit, is found again only for the same function, static values, shapes and
environment, and every case it cannot handle falls back to plain ``filter_jit``."""

import functools
import json
import os
import subprocess
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat import programs

TRACES = []


class Spring(eqx.Module):
    stiffness: jax.Array
    shape: str = eqx.field(static=True)


def response(model, x, scale, mode="sin"):
    TRACES.append(mode)  # runs only while tracing
    f = jnp.sin if mode == "sin" else jnp.cos
    y = scale * f(model.stiffness * x) + x**2
    return {"y": y, "total": jnp.sum(y), "label": f"{model.shape}-{mode}", "none": None}


def with_callback(x):
    jax.debug.callback(lambda v: None, x)
    return 2.0 * x


@pytest.fixture
def store(tmp_path):
    programs.enable_store(tmp_path / "programs")
    TRACES.clear()
    yield tmp_path / "programs"
    programs.enable_store(None)


def _files(folder):
    return sorted(folder.glob("*.jaxprog")) if folder.exists() else []


def _same(a, b):
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    assert jax.tree.structure(a) == jax.tree.structure(b)
    for u, v in zip(la, lb, strict=True):
        if isinstance(u, str):
            assert u == v
        else:
            np.testing.assert_array_equal(np.asarray(u), np.asarray(v))
            assert np.asarray(u).dtype == np.asarray(v).dtype


def test_store_off_by_default_writes_nothing(tmp_path):
    assert programs.store_folder() is None
    out = programs.stored_jit(response)(Spring(jnp.array(2.0), "s"), jnp.arange(3.0), 0.5)
    _same(out, eqx.filter_jit(response)(Spring(jnp.array(2.0), "s"), jnp.arange(3.0), 0.5))
    assert not any(tmp_path.iterdir())


def test_stored_program_is_loaded_by_a_new_wrapper_with_the_same_bits(store):
    model, x = Spring(jnp.array([1.5, 2.0, 2.5]), "s"), jnp.linspace(0.0, 1.0, 3)
    reference = eqx.filter_jit(response)(model, x, 0.5, mode="cos")
    TRACES.clear()
    first = programs.stored_jit(response)
    out1 = first(model, x, 0.5, mode="cos")
    assert TRACES == ["cos"] and len(_files(store)) == 1
    _same(out1, reference)
    first(model, x + 1.0, 0.5, mode="cos")  # same program, other values: no new trace
    assert TRACES == ["cos"]
    fresh = programs.stored_jit(response)  # a later process: only the folder is shared
    out2 = fresh(model, x, 0.5, mode="cos")
    assert TRACES == ["cos"], "the stored program was traced again instead of loaded"
    _same(out2, reference)
    assert out2["label"] == "s-cos" and out2["none"] is None


def test_key_separates_static_values_shapes_and_environment(store, monkeypatch):
    f = programs.stored_jit(response)
    model = Spring(jnp.array(2.0), "s")
    f(model, jnp.arange(3.0), 0.5)
    f(model, jnp.arange(3.0), 0.25)  # a static float is part of the program
    f(model, jnp.arange(4.0), 0.5)  # so is a shape
    f(Spring(jnp.array(2.0), "t"), jnp.arange(3.0), 0.5)  # and a static field
    assert len(_files(store)) == 4 and len(TRACES) == 4
    _same(f(model, jnp.arange(3.0), 0.25), eqx.filter_jit(response)(model, jnp.arange(3.0), 0.25))
    monkeypatch.setattr(programs, "_environment", lambda: b"other jax or wingbeat source")
    programs.stored_jit(response)(model, jnp.arange(3.0), 0.5)
    assert len(_files(store)) == 5 and len(TRACES) == 5 + 1  # + the filter_jit reference


def test_traced_arguments_fall_back_to_filter_jit(store):
    f = programs.stored_jit(response)
    model = Spring(jnp.array(2.0), "s")

    def total(k, fn):
        return fn(Spring(k, "s"), jnp.arange(3.0), 0.5)["total"]

    g = jax.grad(total)(jnp.array(2.0), f)
    assert float(g) == pytest.approx(float(jax.grad(total)(jnp.array(2.0), response)), rel=1e-14)
    batched = jax.vmap(lambda k: f(Spring(k, "s"), jnp.arange(3.0), 0.5)["total"])(
        jnp.array([1.0, 2.0])
    )
    assert float(batched[1]) == pytest.approx(float(f(model, jnp.arange(3.0), 0.5)["total"]))
    assert len(_files(store)) == 1  # only the untraced call was stored


def apply(fn, x):
    return fn(x)


def times(c, x):
    return c * x


def energy(x):
    return jnp.sum(x**3)


def scale_by(c):
    def decorate(f):
        @functools.wraps(f)
        def scaled(x):
            return c * f(x)

        return scaled

    return decorate


class Holder:
    def __init__(self, c):
        self.c = c

    def m(self, x):
        return self.c * x


def test_functions_as_arguments_are_stored_only_when_named(store):
    """A function argument goes into the key by a name only if that name leads back to
    it; a closure, a lambda, ``jax.grad(f)`` (which wraps ``f``), a decorator's product
    or a bound method would share its name with a different computation."""
    f = programs.stored_jit(apply)
    x = jnp.array([0.0, 1.0, 2.0])
    for c in (2.0, 3.0):
        np.testing.assert_array_equal(f(lambda v, c=c: c * v, x), c * x)
        np.testing.assert_array_equal(f(scale_by(c)(energy), x), c * energy(x))
        np.testing.assert_array_equal(f(Holder(c).m, x), c * x)
    assert _files(store) == []
    np.testing.assert_array_equal(f(energy, x), energy(x))
    np.testing.assert_array_equal(f(jax.grad(energy), x), 3 * x**2)  # not energy's program
    np.testing.assert_array_equal(f(jax.vmap(jnp.sin), x), jnp.sin(x))
    assert len(_files(store)) == 1  # energy, by name; the transformed ones are refused
    for c in (2.0, 3.0):  # a Partial goes by value: its function by name, c as a static
        np.testing.assert_array_equal(f(jax.tree_util.Partial(times, c), x), c * x)
    np.testing.assert_allclose(f(jnp.sin, x), np.sin(x), rtol=1e-15)
    assert len(_files(store)) == 4


def test_only_module_level_functions_are_stored(store):
    def make(c):
        return programs.stored_jit(lambda x: c * x)

    assert float(make(2.0)(jnp.array(1.0))) == 2.0 and float(make(3.0)(jnp.array(1.0))) == 3.0
    assert _files(store) == []


def test_weak_types_and_settings_read_while_tracing(store):
    f = programs.stored_jit(response)
    model = Spring(jnp.array(2.0), "s")
    x = jnp.asarray(1.5)  # a weak-typed scalar array
    assert x.weak_type
    reference = eqx.filter_jit(response)(model, x, 0.5)
    for g in (f, programs.stored_jit(response)):  # exported, then loaded
        out = g(model, x, 0.5)
        assert [o.weak_type for o in jax.tree.leaves(out) if hasattr(o, "weak_type")] == [
            o.weak_type for o in jax.tree.leaves(reference) if hasattr(o, "weak_type")
        ]
        assert (out["y"] * jnp.ones(2, jnp.float32)).dtype == (
            reference["y"] * jnp.ones(2, jnp.float32)
        ).dtype
    assert len(_files(store)) == 1
    with jax.default_matmul_precision("bfloat16"):
        f(model, x, 0.5)
    assert len(_files(store)) == 2  # another setting, another program


def ignore_tag(x, tag):
    return 2.0 * x


def test_unhashable_static_arguments_fail_as_in_filter_jit(store):
    with pytest.raises(Exception) as plain:
        eqx.filter_jit(ignore_tag)(jnp.ones(2), {1, 2})
    with pytest.raises(type(plain.value)):
        programs.stored_jit(ignore_tag)(jnp.ones(2), {1, 2})
    assert _files(store) == []


def test_host_callbacks_damage_and_unwritable_folders_fall_back(store, tmp_path):
    f = programs.stored_jit(with_callback)
    assert float(f(jnp.array(2.0))) == 4.0 and float(f(jnp.array(3.0))) == 6.0
    assert _files(store) == []  # a program with a host callback cannot be exported
    g = programs.stored_jit(response)
    model = Spring(jnp.array(2.0), "s")
    reference = g(model, jnp.arange(3.0), 0.5)
    (path,) = _files(store)
    path.write_bytes(b"not a program")
    _same(programs.stored_jit(response)(model, jnp.arange(3.0), 0.5), reference)
    assert path.stat().st_size > 100  # traced again and written over the damaged file
    blocked = tmp_path / "a-file"
    blocked.write_text("")
    programs.enable_store(blocked / "programs")  # cannot be created: runs all the same
    _same(programs.stored_jit(response)(model, jnp.arange(3.0), 0.5), reference)


def test_wrapper_pickles_by_its_function(store):
    """A sweep sends its evaluate function to Dask workers: the wrapper goes as its
    function, not with the programs it holds."""
    import pickle

    import cloudpickle

    f = programs.stored_jit(response)
    model = Spring(jnp.array(2.0), "s")
    reference = f(model, jnp.arange(3.0), 0.5)
    for dumps in (pickle.dumps, cloudpickle.dumps):
        g = pickle.loads(dumps(f))
        assert g is not f and g.__wrapped__ is response
        _same(g(model, jnp.arange(3.0), 0.5), reference)


_CHILD = r"""
import json, logging, sys
logging.basicConfig(level=logging.WARNING)
log = logging.getLogger("wingbeat.programs")
log.setLevel(logging.DEBUG)
seen = []
log.addHandler(type("H", (logging.Handler,), {"emit": lambda s, r: seen.append(r.getMessage())})())
from wingbeat import programs
if sys.argv[1] == "cli":
    from wingbeat.cli.main import _enable_compilation_cache
    _enable_compilation_cache()
else:  # the library's switch, as the README's example calls it
    used = programs.use_cache()
    assert used == (None if not programs.default_cache_folder() else
                    __import__("pathlib").Path(programs.default_cache_folder()))
import jax
from wingbeat.analysis import crank_orbit
from wingbeat.cases import CASES
from wingbeat.design.load import load_design
model = load_design(CASES["apparatus"].design_path).system
tr = crank_orbit.simulate(model, 0.05, n_samples=51)
folder = programs.store_folder()
print(json.dumps({"folder": None if folder is None else str(folder),
                  "xla_cache": jax.config.jax_compilation_cache_dir,
                  "loaded": sum("loaded" in m for m in seen), "success": tr.success,
                  "theta": tr.theta.tolist(), "current": tr.current.tolist()}))
"""


def _child(cache, mode, switch="cli"):
    env = dict(os.environ, WINGBEAT_CACHE_DIR=str(cache), EQX_ON_ERROR=mode)
    proc = subprocess.run([sys.executable, "-c", _CHILD, switch], env=env,
                          capture_output=True, text=True, timeout=600)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_command_line_stores_solvers_in_nan_mode_only(tmp_path):
    """The CLI's cache switch turns the store on under EQX_ON_ERROR=nan (the console
    script's mode); a second process loads the crank drive's time-domain solve (a diffrax
    solve saved at given times) and gets the first process's trajectory to the bit."""
    first, second = _child(tmp_path, "nan"), _child(tmp_path, "nan")
    assert first["folder"] == str(tmp_path / "programs")
    assert first["loaded"] == 0 and second["loaded"] >= 2  # the solve and its signals
    assert first["success"] and second["success"]
    assert first["theta"] == second["theta"] and first["current"] == second["current"]
    assert first["theta"][-1] > 0.1  # the crank has turned: a real trajectory
    assert first["xla_cache"] == second["xla_cache"] == str(tmp_path)
    raised = _child(tmp_path / "raise", "raise")
    assert raised["folder"] is None and raised["loaded"] == 0
    assert raised["xla_cache"] == str(tmp_path / "raise")  # XLA's cache is on in both modes
    np.testing.assert_allclose(raised["theta"], first["theta"], rtol=1e-12, atol=1e-15)


def test_library_switch_is_the_command_lines(tmp_path):
    """``use_cache()`` (the README example's first line) turns on what the command line
    does, in the same folder: a second process loads the first one's programs and gets
    its trajectory to the bit; with ``WINGBEAT_CACHE_DIR`` empty it turns nothing on."""
    first, second = _child(tmp_path, "nan", "lib"), _child(tmp_path, "nan", "lib")
    assert first["folder"] == second["folder"] == str(tmp_path / "programs")
    assert first["xla_cache"] == str(tmp_path)
    assert first["loaded"] == 0 and second["loaded"] >= 2
    assert first["theta"] == second["theta"] and first["current"] == second["current"]
    off = _child("", "nan", "lib")
    assert off["folder"] is None and off["xla_cache"] is None and off["loaded"] == 0
    # the same program, traced in that process (the bits of a stored program's compiled
    # form may differ from a freshly traced one's)
    np.testing.assert_allclose(off["theta"], first["theta"], rtol=1e-12, atol=1e-15)
