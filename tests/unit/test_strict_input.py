"""Issue 19 regressions, in process: strict types, bounded unit expressions, safe names,
the CLI's error boundary and its output-path checks (each class has one reproducer)."""

from __future__ import annotations

import copy
import re
import sys
import time
import tomllib

import pytest

from wingbeat.cases import CASES
from wingbeat.design.load import validate
from wingbeat.errors import DesignError, WingbeatError
from wingbeat.units import MAX_LENGTH, parse_quantity, split_quantity

APPARATUS = tomllib.loads(CASES["apparatus"].design_path.read_text())
DRAG_PARITY = tomllib.loads(CASES["drag-parity"].design_path.read_text())
HYBRID = tomllib.loads(CASES["hybrid-actuator"].design_path.read_text())
BASES = {"apparatus": APPARATUS, "drag-parity": DRAG_PARITY, "hybrid-actuator": HYBRID}


def _with(base: dict, key: str, value) -> dict:
    data = copy.deepcopy(base)
    *tables, last = key.split(".")
    node = data
    for t in tables:
        node = node.setdefault(t, {})
    node[last] = value
    return data


def _error(data: dict) -> str:
    with pytest.raises(WingbeatError) as info:
        validate(data)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


# --- strict types: no bool -> int, no string -> number, no number -> bool ----------------
@pytest.mark.parametrize(
    ("base", "key", "value", "problem"),
    [
        ("apparatus", "solver.transient_periods", True, "valid integer"),
        ("apparatus", "solver.transient_periods", "2", "valid integer"),
        ("apparatus", "solver.transient_periods", 2.5, "valid integer"),
        ("hybrid-actuator", "studies.four_bar_kinematics.points", False, "valid integer"),
        ("drag-parity", "transmission.lock", 1, "valid boolean"),
        ("drag-parity", "transmission.lock", "true", "valid boolean"),
        ("drag-parity", "transmission.flexure.poissons_ratio", float("nan"), "finite number"),
        ("drag-parity", "transmission.flexure.poissons_ratio", "0.3", "valid number"),
        ("apparatus", "meta.description", 3, "valid string"),
        ("apparatus", "meta.name", ["apparatus"], "expected a name"),
    ],
)
def test_values_of_the_wrong_type_are_errors_at_their_key(base, key, value, problem):
    msg = _error(_with(BASES[base], key, value))
    assert msg.startswith(f"{key}: "), msg
    assert problem in msg, msg


@pytest.mark.parametrize("name", ["../x", "/abs/path", "a\x00b", "", ".hidden", "a/b", "x" * 65])
def test_meta_name_must_be_a_file_system_safe_slug(name):
    msg = _error(_with(APPARATUS, "meta.name", name))
    assert msg.startswith("meta.name: a name is 1-64 letters"), msg


def test_overrides_keep_their_type():
    """Booleans, integers and names are written as given (a boolean was read as 1.0, and a
    name such as a material was refused as "not a quantity")."""
    from wingbeat.design.values import apply_overrides

    data = apply_overrides(
        DRAG_PARITY, {"transmission.lock": True, "solver.transient_periods": 3, "a.b": "x y"}
    )
    assert data["transmission"]["lock"] is True
    assert data["solver"]["transient_periods"] == 3
    assert type(data["solver"]["transient_periods"]) is int
    assert data["a"] == {"b": "x y"}
    assert "lock" not in DRAG_PARITY["transmission"]  # the input is not changed
    varied = copy.deepcopy(DRAG_PARITY)
    varied["variants"]["one_cut"]["set"]["transmission.flexure.material"] = "pet_mylar"
    by_name = {v.name: v for v in validate(varied).variants}
    assert by_name["one_cut"].resolved.design.transmission.flexure.material == "pet_mylar"
    assert by_name["uncut"].resolved.design.transmission.flexure.material == "polyimide_kapton"


# --- unit expressions: bounded before pint evaluates them -------------------------------
@pytest.mark.parametrize(
    ("text", "dimension", "problem"),
    [
        ("2**1024 V", "voltage", "exponent 1024 is larger than 12"),
        ("10**10**10 m/s", "velocity", "chained powers"),
        ("10**(10**10) m/s", "velocity", "exponent must be a plain number"),
        ("1 V" * 100, "voltage", f"longer than {MAX_LENGTH} characters"),
        ("9" * 190 + " V", "voltage", None),  # 1e190 V is finite: accepted
        ("1" + "*9**12" * 28, "dimensionless", "value is too large"),
        ("1e308*10 V", "voltage", "value is not finite"),
        ("1 m\x00", "length", "unexpected character"),
    ],
)
def test_unit_expressions_are_bounded(text, dimension, problem):
    start = time.perf_counter()
    if problem is None:
        assert parse_quantity(text, dimension, "drive.voltage") == pytest.approx(1e190 / 9 * 9)
    else:
        with pytest.raises(DesignError, match=re.escape(problem)) as info:
            parse_quantity(text, dimension, "drive.voltage")
        assert str(info.value).startswith("drive.voltage: ")
        with pytest.raises(DesignError, match=re.escape(problem)):
            split_quantity(text, "--vary")
    assert time.perf_counter() - start < 1.0


def test_ordinary_unit_expressions_still_parse():
    assert parse_quantity("467 mN/mm", "stiffness", "k") == pytest.approx(467.0)
    assert parse_quantity("0.4 g*cm**2", "moment_of_inertia", "k") == pytest.approx(4e-8)
    assert parse_quantity("3 s^-1", "frequency", "k") == pytest.approx(3.0)
    assert parse_quantity("10**-6 m", "length", "k") == pytest.approx(1e-6)
    assert parse_quantity("30 °", "angle", "k") == pytest.approx(0.5235987755982988)
    assert parse_quantity("(2 m)**2", "area", "k") == pytest.approx(4.0)
    assert split_quantity("20 Hz", "k") == (20.0, "Hz")
    # an angle keeps its unit (pint calls it dimensionless): a swept "30 deg" is not 30
    assert split_quantity("30 deg", "k") == (30.0, "deg")
    assert split_quantity("0.5", "k") == (0.5, "")


# --- the CLI's error boundary -----------------------------------------------------------
def _main(monkeypatch, capsys, argv):
    from wingbeat.cli import main as cli

    monkeypatch.setattr(sys, "argv", ["wingbeat", *argv])
    with pytest.raises(SystemExit) as info:
        cli.main()
    return info.value.code, capsys.readouterr()


def test_a_bug_is_one_line_with_a_log_of_the_traceback(monkeypatch, capsys, tmp_path):
    from wingbeat.cli import main as cli

    def broken(target):
        raise RuntimeError("deliberately broken\nsecond line")

    monkeypatch.setattr(cli, "_resolve_target", broken)
    monkeypatch.setenv("WINGBEAT_LOG_DIR", str(tmp_path / "logs"))
    code, io = _main(monkeypatch, capsys, ["check", "apparatus"])
    assert code == 1
    lines = io.err.strip().splitlines()
    assert len(lines) == 1, io.err
    assert lines[0].startswith("wingbeat: internal error: RuntimeError: deliberately broken")
    assert "Traceback" not in io.err
    (log,) = (tmp_path / "logs").iterdir()
    assert str(log) in lines[0]
    text = log.read_text()
    assert "Traceback" in text and "deliberately broken" in text and "check apparatus" in text


def test_bad_input_outside_a_command_check_is_still_exit_2(monkeypatch, capsys):
    from wingbeat.cli import main as cli

    def bad(target):
        raise DesignError("wings.span", "x", "not a length")

    monkeypatch.setattr(cli, "_resolve_target", bad)
    monkeypatch.setattr(cli, "_fail", lambda exc: (_ for _ in ()).throw(exc))  # escape
    code, io = _main(monkeypatch, capsys, ["check", "apparatus"])
    assert code == 2
    assert io.err.strip() == "wingbeat: error: wings.span: not a length (got 'x')"


@pytest.mark.parametrize("make", ["file", "under_file"])
def test_run_refuses_an_unusable_out_before_computing(monkeypatch, capsys, tmp_path, make):
    blocker = tmp_path / "taken"
    blocker.write_text("not a folder")
    out = blocker if make == "file" else blocker / "sub"
    code, io = _main(monkeypatch, capsys, ["run", "apparatus", "--out", str(out)])
    assert code == 2
    (line,) = io.err.strip().splitlines()
    assert line.startswith(f"wingbeat: error: --out: {blocker}")
    assert io.out == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]
    assert blocker.read_text() == "not a folder"


def test_plot_refuses_an_out_that_is_a_file(monkeypatch, capsys, tmp_path):
    blocker = tmp_path / "taken"
    blocker.write_text("not a folder")
    code, io = _main(monkeypatch, capsys, ["plot", str(tmp_path / "any.nc"), "--out", str(blocker)])
    assert code == 2
    assert (
        io.err.strip()
        == f"wingbeat: error: --out: {blocker} exists and is not a folder (choose a folder)"
    )


@pytest.mark.parametrize(
    ("key", "value"),
    [("wings.thickness", "1e308 mm"), ("wings.span", "1e-320 mm"), ("wings.span", "2e30 m")],
)
def test_magnitudes_beyond_any_device_are_errors_not_overflows(key, value):
    msg = _error(_with(APPARATUS, key, value))
    assert msg.startswith(f"{key}: "), msg
    assert "outside the magnitudes wingbeat computes with (1e-30 to 1e+30" in msg


def test_messages_quoting_long_values_stay_short():
    data = copy.deepcopy(APPARATUS)
    gears = data["actuator"]["gear_train"]["gears"]
    gears[1]["name"] = "1" * 20000
    msg = _error(data)
    assert len(msg) < 1000, len(msg)
    assert msg.startswith("actuator.gear_train.meshes[0]: unknown gear 'double_24'"), msg[:200]


def test_a_log_gets_progress_lines_where_a_terminal_gets_a_spinner(capsys):
    """No silent stage (issue 13): with stderr not a terminal (a log, CI), what a command
    is doing is printed as lines with the elapsed time."""
    from wingbeat.cli import main as cli

    with cli._status("apparatus: running…") as status:
        status.update("apparatus: steady state…")
    progress = cli._sweep_progress(None)
    progress(0, 4)
    progress(2, 4)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 4, lines
    assert all(re.match(r"^wingbeat: \[ *\d+\.\d s\] ", line) for line in lines), lines
    assert lines[1].endswith("apparatus: steady state…")
    assert lines[3].endswith("sweep: 2/4 points")
