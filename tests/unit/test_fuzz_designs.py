"""Bounded fuzzing of design files (issue 19): for any mutation of a bundled design,
``read_toml`` + ``validate`` (what ``wingbeat check`` runs) succeed or raise a
:class:`WingbeatError` whose message is one line.

The mutations are tests/unit/design_fuzzing.py's, shared with the long-running fuzzer
``benchmarks/fuzz_designs.py`` (which runs thousands of files in a worker process with a
timeout and groups the failures). Here hypothesis draws the random choices, without
shrinking to stay bounded (a failure's message names its mutation). ``FOUND`` holds one
edit per traceback or hang class the benchmark found (benchmarks/fuzz_findings.md), which
random examples may miss; each must now be a one-line input error within a second.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from design_fuzzing import (
    VALUE_KINDS,
    bundled_designs,
    byte_mutant,
    dumps,
    key_mutant,
)
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from wingbeat.design.load import validate
from wingbeat.errors import WingbeatError
from wingbeat.toml_file import read_toml

DESIGNS = bundled_designs()

FUZZ = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    database=None,
    phases=[Phase.explicit, Phase.generate],  # no shrinking: the failure names its mutation
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
"""Bounded and reproducible: the same 150 mutants every run, about 0.1 s each."""


def _check(tmp_path: Path, content: bytes, what: str) -> None:
    f = tmp_path / "design.toml"
    f.write_bytes(content)
    try:
        validate(read_toml(f), source=str(f))
    except WingbeatError as exc:
        assert "\n" not in str(exc) and "\r" not in str(exc), f"{what}: {str(exc)[:300]!r}"
    except Exception as exc:  # a traceback of `wingbeat check`
        raise AssertionError(f"{type(exc).__name__} from {what}") from exc


def test_designs_roundtrip_through_the_emitter():
    import tomllib

    for name, text in DESIGNS.items():
        data = tomllib.loads(text)
        assert tomllib.loads(dumps(data)) == data, name


MUTATION = {
    "base": st.sampled_from(sorted(DESIGNS)),
    "rnd": st.randoms(use_true_random=False),
    "n": st.integers(1, 3),
}
"""Which design, the random choices of the mutation functions, how many mutations."""


@settings(FUZZ, max_examples=300)
@given(**MUTATION)
def test_key_mutations_give_input_errors(tmp_path_factory, base, rnd, n):
    m = key_mutant(rnd, base, DESIGNS[base], n, VALUE_KINDS)
    _check(tmp_path_factory.mktemp("fuzz"), m.content, f"{base}: {m.detail}")


@FUZZ
@given(**MUTATION)
def test_byte_mutations_give_input_errors(tmp_path_factory, base, rnd, n):
    m = byte_mutant(rnd, base, DESIGNS[base], n)
    _check(tmp_path_factory.mktemp("fuzz"), m.content, f"{base}: {m.detail}")


APPARATUS = DESIGNS["apparatus"]
FOUND = {
    # the classes benchmarks/fuzz_designs.py found (benchmarks/fuzz_findings.md), one edit each
    "deep-table-repr": APPARATUS + "[" + ".".join(["a"] * 1000) + "]\nx = 1\n",
    "int-beyond-float": DESIGNS["drag_parity"].replace(
        "rotational_damping = 5.0", f"rotational_damping = {2**1024}", 1
    ),
    "digits-beyond-float": APPARATUS.replace('voltage = "24 V"', f'voltage = "1{"0" * 400} V"', 1),
    "gear-name-not-a-string": APPARATUS.replace(
        'input = "motor_spur"', 'input = ["motor_spur"]', 1
    ),
    "exponent-tower": APPARATUS.replace('voltage = "24 V"', 'voltage = "10**10**10 V"', 1),
    "parenthesised-tower": APPARATUS.replace('voltage = "24 V"', 'voltage = "10**(10**10) V"', 1),
    "long-quantity": APPARATUS.replace('voltage = "24 V"', f'voltage = "{"1e" * 20000}1 V"', 1),
    "long-dotted-key": APPARATUS + ".".join(["a"] * 100_000) + " = 1\n",
    "blank-key": APPARATUS.replace('voltage = "24 V"', 'voltage = "24 V"\n" " = "1 V"', 1),
}


@pytest.mark.parametrize("name", sorted(FOUND))
def test_found_classes_give_input_errors(tmp_path, name):
    assert FOUND[name] not in DESIGNS.values()  # the edit applied
    start = time.perf_counter()
    _check(tmp_path, FOUND[name].encode(), name)
    assert time.perf_counter() - start < 1.0, name


def test_a_blank_key_is_named_as_the_file_spells_it(tmp_path):
    f = tmp_path / "design.toml"
    f.write_text(FOUND["blank-key"])
    with pytest.raises(WingbeatError, match=r'^drive\." ": unknown key \(got \'1 V\''):
        validate(read_toml(f))
