"""Bounded fuzzing of design files (issue 19): for any mutation of a bundled design,
``read_toml`` + ``validate`` (what ``wingbeat check`` runs) succeed or raise a
:class:`WingbeatError` whose message is one line.

The mutations are tests/unit/design_fuzzing.py's, shared with the long-running fuzzer
``benchmarks/fuzz_designs.py`` (which runs thousands of files in a worker process with a
timeout and groups the failures). Here hypothesis draws the random choices, without
shrinking to stay bounded (a failure's message names its mutation). Exponent towers
(``"10**10**10 m/s"``) and strings of thousands of characters are left out of the
in-process examples (minutes or seconds per file today, see ``SLOW_KINDS``); one test
checks towers in a subprocess with a timeout. ``FOUND`` holds one edit per traceback
class the benchmark found (benchmarks/fuzz_findings.md), which random examples may miss.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from design_fuzzing import (
    SLOW_KINDS,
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
FAST_KINDS = tuple(k for k in VALUE_KINDS if k not in SLOW_KINDS)
SHALLOW = (50, 500, 2000)
"""Nesting depths of the in-process examples: 100,000 levels take minutes and many GB
today (the benchmark's worker, under a memory limit, tries them)."""
WIP = "fixed in issue 19 work in progress"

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


@pytest.mark.xfail(strict=False, reason=WIP)
@settings(FUZZ, max_examples=300)
@given(**MUTATION)
def test_key_mutations_give_input_errors(tmp_path_factory, base, rnd, n):
    m = key_mutant(rnd, base, DESIGNS[base], n, FAST_KINDS)
    _check(tmp_path_factory.mktemp("fuzz"), m.content, f"{base}: {m.detail}")


@pytest.mark.xfail(strict=False, reason=WIP)
@FUZZ
@given(**MUTATION)
def test_byte_mutations_give_input_errors(tmp_path_factory, base, rnd, n):
    m = byte_mutant(rnd, base, DESIGNS[base], n, SHALLOW)
    _check(tmp_path_factory.mktemp("fuzz"), m.content, f"{base}: {m.detail}")


@pytest.mark.xfail(strict=False, reason=WIP)
def test_exponent_towers_fail_fast(tmp_path):
    """``"10**10**10 m/s"`` is an input error within seconds (not minutes of integer
    arithmetic): run in a subprocess, so a hang is a failure and not a stuck suite."""
    files = []
    for i, tower in enumerate(["10**10**10 m/s", "9**9**9 V", "10**(10**10) mm"]):
        text = DESIGNS["apparatus"].replace('voltage = "24 V"', f'voltage = "{tower}"', 1)
        files.append(tmp_path / f"tower{i}.toml")
        files[-1].write_text(text)
    code = textwrap.dedent(
        """
        import sys
        from wingbeat.design.load import validate
        from wingbeat.errors import WingbeatError
        from wingbeat.toml_file import read_toml
        for f in sys.argv[1:]:
            try:
                validate(read_toml(f), source=f)
            except WingbeatError as exc:
                assert "\\n" not in str(exc)
        """
    )
    try:
        subprocess.run([sys.executable, "-c", code, *map(str, files)], check=True, timeout=15)
    except subprocess.TimeoutExpired:
        pytest.fail("an exponent tower took more than 15 s to reject")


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
}


@pytest.mark.xfail(strict=False, reason=WIP)
@pytest.mark.parametrize("name", sorted(FOUND))
def test_found_classes_give_input_errors(tmp_path, name):
    assert FOUND[name] not in DESIGNS.values()  # the edit applied
    _check(tmp_path, FOUND[name].encode(), name)
