"""The ``wingbeat`` command line: ``cases``, ``check``, ``run``, ``calibrate``, ``sweep``,
``sensitivity``, ``optimize`` and ``plot``.

One error boundary (:func:`main`):

* bad input (missing file, TOML syntax, unknown key, wrong unit, impossible geometry,
  non-finite value, an option or output path that cannot be used) prints one line on
  stderr naming the key or option, its value and what is allowed, and exits with code 2;
  paths are checked before any computation, so nothing is written;
* a failure that is wingbeat's fault prints one line with the path of a log file that
  holds the traceback (``$WINGBEAT_LOG_DIR``, default ``~/.cache/wingbeat/logs``) and
  exits with code 1.

No command prints a raw traceback.
"""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from wingbeat.errors import DesignFileError, WingbeatError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Design and simulate flapping-wing micro air vehicles.",
    pretty_exceptions_enable=False,
)
_err = Console(stderr=True)
_out = Console()


QUIET, NORMAL, VERBOSE = 0, 1, 2
"""How much a long command tells about its progress (``--quiet``, default, ``--verbose``)."""

_QuietOption = Annotated[
    bool,
    typer.Option("--quiet", "-q", metavar="",
                 help="No progress output (results, warnings and errors are still printed)."),
]  # fmt: skip
_VerboseOption = Annotated[
    bool,
    typer.Option("--verbose", "-v", metavar="",
                 help="Timed progress lines for every stage (and every stored sweep chunk), "
                 "also on a terminal; lists every file written."),
]  # fmt: skip


_JsonOption = Annotated[
    bool, typer.Option("--json", help="Print the summary as JSON on stdout.", metavar="")
]


def _verbosity(quiet: bool, verbose: bool) -> int:
    if quiet and verbose:
        raise DesignFileError("give --quiet or --verbose, not both")
    return QUIET if quiet else VERBOSE if verbose else NORMAL


def _say_error(exc: Exception) -> None:
    msg = str(exc).replace("\n", " ")
    print(f"wingbeat: error: {msg}", file=sys.stderr)


def _fail(exc: Exception) -> typer.Exit:
    """Print the one-line input error and return the exit (code 2) to raise."""
    _say_error(exc)
    return typer.Exit(code=2)


def _resolve_target(target: str | None):
    """Return (resolved design, case or None, output name). The file is read before the
    design layer (and JAX) is imported, so a missing file or bad TOML fails at once."""
    from wingbeat.cases import CASES, DEFAULT_CASE
    from wingbeat.toml_file import read_toml

    name = DEFAULT_CASE if target is None else target
    if not name.strip():
        raise DesignFileError("the design file name is empty: give a file or a bundled case")
    case = CASES.get(name)
    path = case.design_path if case is not None else Path(name)
    if case is None and not path.suffix and not path.exists():
        raise DesignFileError(
            f"{name}: not a bundled case ({', '.join(CASES)}) and no such design file"
        )
    data = read_toml(path)
    _enable_compilation_cache()  # validation builds the system: its array operations too
    from wingbeat.design.load import validate

    resolved = validate(data, source=str(path))
    if case is not None:
        return resolved, case, case.name
    return resolved, None, resolved.design.meta.name or path.stem


@app.command("cases")
def cases_cmd() -> None:
    """List the bundled cases."""
    from wingbeat.cases import CASES, DEFAULT_CASE

    table = Table("case", "description", box=None)
    for c in CASES.values():
        table.add_row(c.name + (" (default)" if c.name == DEFAULT_CASE else ""), c.description)
    _out.print(table)


@app.command("check")
def check_cmd(
    file: Annotated[str, typer.Argument(help="Design file (TOML) or bundled case name.")],
) -> None:
    """Validate a design file without running it."""
    try:
        resolved, _, name = _resolve_target(file)
    except WingbeatError as exc:
        raise _fail(exc) from None
    print(f"{resolved.source}: valid design '{name}' ({resolved.describe()})")


@app.command("run")
def run_cmd(
    target: Annotated[
        str | None,
        typer.Argument(help="Bundled case name or design file; default: the default case."),
    ] = None,
    out: Annotated[
        Path | None, typer.Option("--out", help="Output folder (default ./wingbeat-out/CASE/).")
    ] = None,
    as_json: _JsonOption = False,
    quiet: _QuietOption = False,
    verbose: _VerboseOption = False,
) -> None:
    """Run a bundled case or a design file: figures (PNG + PDF), results (netCDF),
    summary.json."""
    try:
        level = _verbosity(quiet, verbose)
        resolved, case, name = _resolve_target(target)
    except WingbeatError as exc:
        raise _fail(exc) from None

    from wingbeat.reports import vehicle as report
    from wingbeat.reports.io import write_outputs
    from wingbeat.reports.style import deferred_layout
    from wingbeat.studies import vehicle as study

    out_dir = out if out is not None else Path("wingbeat-out") / name
    try:
        _check_output_folder(out_dir, "--out" if out is not None else "meta.name")
    except WingbeatError as exc:
        raise _fail(exc) from None
    with _status("running…", level) as status:
        run = study.run(resolved, progress=lambda m: status.update(f"{name}: {m}…"))
        summary = report.summary(run)
        rows = []
        if case is not None:
            mod = case.load_module()
            rows = mod.comparison(run)
            summary["paper"] = {
                k: (float(v) if v is not None else None) for k, v in mod.PAPER.items()
            }
            summary["comparison"] = [r.as_dict() for r in rows]
            summary["reference"] = case.reference.citation
        status.update(f"{name}: writing {out_dir}…")
        with deferred_layout():  # laid out once, when saved, with the citation under it
            figures = report.figures(run)
            if case is not None:  # every figure a case writes cites its paper
                from wingbeat.cases.references import cite_figures

                cite_figures(figures, case.reference)
            written = write_outputs(out_dir, summary, report.datasets(run), figures)
    if as_json:
        print(json.dumps(summary, indent=2))
    else:
        _print_summary(summary, rows, out_dir, written if level == VERBOSE else len(written))
    if not summary.get("converged", True):
        raise typer.Exit(code=1)


@app.command("calibrate")
def calibrate_cmd(
    case: Annotated[str, typer.Argument(help="Bundled case name.")],
    write: Annotated[
        Path | None,
        typer.Option(
            "--write",
            help="Write the case's design file with the calibrated values "
            "to this new file (comments and every other value kept).",
        ),
    ] = None,
    quiet: _QuietOption = False,
    verbose: _VerboseOption = False,
) -> None:
    """Rerun a case's calibration of the values its paper leaves out (by design-file keys)."""
    from wingbeat.cases import CASES

    try:
        level = _verbosity(quiet, verbose)
    except WingbeatError as exc:
        raise _fail(exc) from None
    if case not in CASES:
        raise _fail(DesignFileError(f"{case}: not a bundled case ({', '.join(CASES)})"))
    _enable_compilation_cache()
    mod = CASES[case].load_module()
    if not hasattr(mod, "calibrate"):
        raise _fail(DesignFileError(f"{case}: this case has no calibrated values"))
    if write is not None:
        if write.exists():
            what = "exists (choose a new file)"
        elif not write.parent.is_dir():
            what = "is in a folder that does not exist"
        elif not os.access(write.parent, os.W_OK | os.X_OK):
            what = "is in a folder that is not writable"
        else:
            what = None
        if what:
            raise _fail(DesignFileError(f"--write: {write} {what}"))
    from wingbeat.studies.calibration import calibrated_design, calibrated_values

    with _status(f"{case}: calibrating {', '.join(k.key for k in mod.CALIBRATED)} (minutes)…",
                 level):  # fmt: skip
        result = mod.calibrate(verbose=False)
    note = mod.calibration_note(result)
    print(note)
    if result.iterations > 0 and math.isfinite(result.solve_seconds):
        print(f"least squares: {result.iterations} Levenberg–Marquardt steps, objective "
              f"{result.objective:.4g}; compiled in {result.compile_seconds:.0f} s, solved in "
              f"{result.solve_seconds:.1f} s")  # fmt: skip
    for key, literal in calibrated_values(mod.CALIBRATED, result.params).items():
        print(f"{key} = {literal}")
    if write is not None:
        text = calibrated_design(CASES[case].design_path.read_text(), mod.CALIBRATED,
                                 result.params, note)  # fmt: skip
        tmp = write.with_name(write.name + ".tmp")
        tmp.write_text(text)
        os.replace(tmp, write)
        print(f"{write}: written")
    if not result.success:
        raise typer.Exit(code=1)


@app.command("sweep")
def sweep_cmd(
    target: Annotated[str, typer.Argument(help="Bundled case name or design file.")],
    out: Annotated[Path, typer.Option("--out", help="Result file (netCDF), e.g. map.nc.")],
    vary: Annotated[
        list[str] | None,
        typer.Option(
            "--vary", help='Grid axis KEY=START:STOP:N, e.g. "drive.frequency=20 Hz:40 Hz:21".'
        ),
    ] = None,
    sample: Annotated[
        list[str] | None,
        typer.Option("--sample", help="Random KEY=normal(MEAN, STD) or KEY=uniform(LOW, HIGH)."),
    ] = None,
    samples: Annotated[int, typer.Option("--samples", help="Number of random samples.")] = 0,
    seed: Annotated[int, typer.Option("--seed", help="Random seed for --sample.")] = 0,
    metric: Annotated[
        list[str] | None, typer.Option("--metric", help="Metric to keep (default: all).")
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", help="Start a local Dask cluster with N workers.")
    ] = None,
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="Use the Dask scheduler at ADDRESS.")
    ] = None,
    chunk: Annotated[int, typer.Option("--chunk", help="Points per batched solve.")] = 32,
    transient: Annotated[
        int | None,
        typer.Option(
            "--transient",
            help="Transient periods per point (default: the design's solver.transient_periods, "
            "which then becomes the fallback if Newton fails).",
        ),
    ] = None,
    warm_start: Annotated[
        bool,
        typer.Option(
            "--warm-start",
            metavar="",  # a flag takes no value: no "<bool>" in --help
            help="Start every point from the nominal design's periodic state "
            "(Monte Carlo around a design; pair with a short --transient).",
        ),
    ] = False,
    overwrite: Annotated[
        bool,
        typer.Option(
            "--overwrite",
            metavar="",  # a flag takes no value: no "<bool>" in --help
            help="Replace what --out holds (another sweep's result or any other file) and "
            "discard partial results of a different sweep.",
        ),
    ] = False,
    strict_resume: Annotated[
        bool,
        typer.Option(
            "--strict-resume",
            metavar="",  # a flag takes no value: no "<bool>" in --help
            help="Refuse to resume from a stored chunk that fails verification "
            "(default: warn and compute it again).",
        ),
    ] = False,
    quiet: _QuietOption = False,
    verbose: _VerboseOption = False,
) -> None:
    """Sweep design-file keys over a grid or random samples; resumable (rerun to continue).

    Every check (input, --out, --scheduler) is made before anything is computed: a
    failure is one line on stderr, exit 2, nothing written. Rerunning a finished sweep
    reports its result without computing.
    """
    from wingbeat.toml_file import read_toml

    try:
        level = _verbosity(quiet, verbose)
        from wingbeat.cases import CASES

        path = CASES[target].design_path if target in CASES else Path(target)
        design = read_toml(path)  # a missing or unreadable file fails before JAX loads
        _enable_compilation_cache()
        from wingbeat.studies.sweep import (
            SweepSpec,
            check_out,
            check_sweep,
            parse_grid,
            parse_sample,
            run_sweep,
        )

        if workers is not None and scheduler is not None:
            raise DesignFileError("give --workers or --scheduler, not both")
        if workers is not None and workers < 1:
            raise DesignFileError(f"--workers: {workers} is not a number of workers >= 1")
        spec = SweepSpec(
            axes=tuple(parse_grid(v) for v in vary or ()),
            samples=tuple(parse_sample(v) for v in sample or ()),
            n_samples=samples,
            seed=seed,
            metrics=tuple(metric or ()),
            chunk=chunk,
            transient_periods=transient,
            warm_start=warm_start,
        )
        finished = check_out(design, spec, out, overwrite)
        check_sweep(design, spec)
    except WingbeatError as exc:
        raise _fail(exc) from None

    from contextlib import ExitStack

    client = cluster = None
    try:
        with ExitStack() as stack:
            if scheduler is not None and not finished:
                client = _sweep_scheduler(scheduler)
            elif workers is not None and not finished:
                from distributed import Client, LocalCluster

                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True)
                client = Client(cluster)
            ds = run_sweep(
                design, spec, out, source=str(path), client=client, overwrite=overwrite,
                strict=strict_resume, progress=_sweep_progress(stack, level),
                warn=lambda msg: print(f"wingbeat: warning: {msg}", file=sys.stderr),
            )  # fmt: skip
    except WingbeatError as exc:
        raise _fail(exc) from None
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    failed = int(ds.attrs["failed_points"])
    done = " (already complete: nothing computed; --overwrite recomputes it)" if finished else ""
    print(f"{out}: {spec.n_points} points, {failed} failed, dims {dict(ds.sizes)}{done}")


_SCHEDULER_TIMEOUT = "5s"


def _sweep_scheduler(address: str):
    """A Dask client of the scheduler at ``address``, connected within a short timeout
    (DesignError at ``--scheduler`` if the address is malformed or nothing answers)."""
    import copy

    import dask
    from distributed import Client

    from wingbeat.errors import DesignError

    saved = copy.deepcopy(dask.config.config)
    try:
        # not the process's default client: the sweep submits to it explicitly, and a
        # Client that fails to connect must not stay behind as the current one (xarray
        # then takes a distributed lock for every netCDF write in the process, and the
        # write fails trying to reach the bad address: a CI run did, in test_readme)
        return Client(address, timeout=_SCHEDULER_TIMEOUT, set_as_default=False)
    except Exception as exc:  # malformed (ValueError, TypeError) or unreachable (OSError)
        # a Client that fails to start on a malformed address has already set dask's
        # global scheduler to it; later dask work in this process would then fail
        dask.config.config.clear()
        dask.config.config.update(saved)
        why = str(exc).splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DesignError("--scheduler", address, f"cannot connect to a Dask scheduler ({why})",
                          "the address of a running scheduler, e.g. tcp://HOST:8786") from None  # fmt: skip


class _LogStatus:
    """What a command is doing, as lines on stderr with the elapsed time: the form of
    :meth:`rich.console.Console.status` for a log (stderr not a terminal), where a
    spinner would show nothing."""

    def __init__(self, message: str):
        import time

        self._clock = time.perf_counter
        self._start = self._clock()
        self.update(message)

    def update(self, message: str) -> None:
        print(f"wingbeat: [{self._clock() - self._start:6.1f} s] {message}", file=sys.stderr)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        return None


class _NoStatus:
    """``--quiet``: progress updates go nowhere."""

    def update(self, message: str) -> None:
        return None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        return None


def _status(message: str, level: int = NORMAL):
    """A live spinner on a terminal, progress lines in a log (see :class:`_LogStatus`) or
    with ``--verbose``, nothing with ``--quiet``."""
    if level == QUIET:
        return _NoStatus()
    return _err.status(message) if _err.is_terminal and level == NORMAL else _LogStatus(message)


LOG_EVERY_FRACTION = 0.05
LOG_EVERY_SECONDS = 10.0
"""A sweep in a log prints a progress line when another 5 % of its points are done or
10 s have passed since the last line, whichever comes first (and at the end)."""


def _sweep_progress(stack, level: int = NORMAL, clock=None):
    """A sweep progress callback ``progress(done, total)``.

    On a terminal: a bar (on stderr, entered on the ExitStack ``stack`` at its first
    call, once every check has passed, so an error raised before has no bar above it).
    In a log: timed lines at a bounded rate (:data:`LOG_EVERY_FRACTION`,
    :data:`LOG_EVERY_SECONDS`); with ``--verbose`` one per stored chunk; with ``--quiet``
    nothing. ``clock`` (seconds) is for tests.
    """
    from rich.progress import (
        BarColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    if level == QUIET:
        return lambda done, total: None
    if not _err.is_terminal or level == VERBOSE:
        import time

        clock = clock or time.perf_counter
        log: list = []  # [status, last done, time of the last line]

        def progress(done: int, total: int) -> None:
            now = clock()
            if not log:
                log.extend([_LogStatus(f"sweep: {done}/{total} points"), done, now])
                return
            step = max(1, math.ceil(LOG_EVERY_FRACTION * total))
            due = (level == VERBOSE or done >= total or done - log[1] >= step
                   or now - log[2] >= LOG_EVERY_SECONDS)  # fmt: skip
            if due and done != log[1]:
                log[0].update(f"sweep: {done}/{total} points")
                log[1], log[2] = done, now

        return progress

    bar: list = []

    def progress(done: int, total: int) -> None:
        if not bar:
            columns = (
                TextColumn("sweep"), BarColumn(), TextColumn("{task.completed}/{task.total} points"),
                TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
            )  # fmt: skip
            p = stack.enter_context(Progress(*columns, console=_err))
            bar.extend([p, p.add_task("sweep", total=total)])
        bar[0].update(bar[1], completed=done)

    return progress


@app.command("sensitivity")
def sensitivity_cmd(
    target: Annotated[str, typer.Argument(help="Bundled case name or design file.")],
    wrt: Annotated[
        list[str] | None,
        typer.Option(
            "--wrt",
            help="Design key to differentiate with respect to (repeat), "
            "e.g. --wrt drive.frequency --wrt wings.rotation.hinge_stiffness.",
        ),
    ] = None,
    metric: Annotated[
        list[str] | None,
        typer.Option(
            "--metric",
            help="Cycle metric (repeat; default: all but max_floquet_multiplier, which is "
            "differentiated only when named).",
        ),
    ] = None,
    check: Annotated[
        bool,
        typer.Option(
            "--check",
            metavar="",
            help="Also compute central differences of the full solve "
            "(2 more solves per key) and show them beside the exact values.",
        ),
    ] = False,
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Output folder (default ./wingbeat-out/NAME-sensitivity/)."),
    ] = None,
    as_json: _JsonOption = False,
    quiet: _QuietOption = False,
    verbose: _VerboseOption = False,
) -> None:
    """Exact sensitivities ∂log M/∂log p of a forced design's (or a crank drive's) steady
    cycle metrics to design keys (implicit function theorem): a table, sensitivity.nc,
    sensitivity.png/pdf and summary.json."""
    from wingbeat.toml_file import read_toml

    try:
        level = _verbosity(quiet, verbose)
        from wingbeat.cases import CASES

        case = CASES.get(target)
        path = case.design_path if case is not None else Path(target)
        data = read_toml(path)  # a missing or unreadable file fails before JAX loads
        name = case.name if case is not None else (data.get("meta") or {}).get("name") or path.stem
        out_dir = out if out is not None else Path("wingbeat-out") / f"{name}-sensitivity"
        _check_output_folder(out_dir, "--out")
        if not wrt:
            raise DesignFileError("--wrt: give at least one design key, e.g. --wrt drive.frequency")
    except WingbeatError as exc:
        raise _fail(exc) from None
    _enable_compilation_cache()
    from wingbeat.reports import sensitivity as report
    from wingbeat.reports.io import write_outputs
    from wingbeat.studies.sensitivity import design_sensitivities, prepare_sensitivities

    try:  # every refusal before anything is computed or printed
        problem = prepare_sensitivities(data, wrt, metric or (), source=str(path))
    except WingbeatError as exc:
        raise _fail(exc) from None
    try:
        with _status("sensitivities…", level) as status:
            result = design_sensitivities(
                problem, check=check, progress=lambda m: status.update(f"{name}: {m}…")
            )
            status.update(f"{name}: writing {out_dir}…")
            summary = report.summary(result)
            written = write_outputs(out_dir, summary, report.datasets(result),
                                    report.figures(result))  # fmt: skip
    except WingbeatError as exc:
        raise _fail(exc) from None
    if as_json:
        print(json.dumps(summary, indent=2))
    else:
        header, rows = report.rows(result)
        what = "∂log M/∂log p" + (", exact / central differences" if check else "")
        t = Table(title=f"wingbeat sensitivity · {name} ({what})", box=None)
        for i, h in enumerate(header):
            t.add_column(h, no_wrap=i < 2, justify="left" if i < 2 else "right")
        for r in rows:
            t.add_row(*r)
        _out.print(t)
        for line in report.key_legend(result):
            _out.print(line)
        mult = summary["max_floquet_multiplier"]
        mult = f"{mult:.4g}" if mult is not None else "—"
        _out.print(f"largest Floquet multiplier {mult}; {len(written)} files written to {out_dir}/")
    if not result.success:
        print(f"wingbeat: no sensitivities: {result.message}", file=sys.stderr)
        raise typer.Exit(code=1)


@app.command("optimize")
def optimize_cmd(
    problem: Annotated[
        str,
        typer.Argument(
            help="Optimisation problem file (TOML), or a bundled case that has one (apparatus, drag-parity)."
        ),
    ],
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Output folder (default ./wingbeat-out/NAME-optimize/)."),
    ] = None,
    as_json: _JsonOption = False,
    quiet: _QuietOption = False,
    verbose: _VerboseOption = False,
) -> None:
    """Optimise design keys for an objective over cycle metrics under constraints, on exact
    gradients of the steady state (SLSQP or trust-constr): a start/optimum table, the
    optimised design file, optimization.nc, optimization.png/pdf and summary.json."""
    try:
        level = _verbosity(quiet, verbose)
        from wingbeat.cases import CASES

        case = CASES.get(problem)
        if case is not None:
            path = case.optimize_path
            if path is None:
                with_one = [c for c in CASES if CASES[c].optimize_path is not None]
                raise DesignFileError(f"{problem}: this case has no bundled optimisation "
                                      f"problem (cases with one: {', '.join(with_one)}); "
                                      "give a problem file")  # fmt: skip
        else:
            path = Path(problem)
        from wingbeat.problem_file import load_problem

        named = {n: c.design_path for n, c in CASES.items()}
        table, design, design_source, text = load_problem(path, named)  # before JAX loads
        name = case.name if case is not None else path.stem
        out_dir = out if out is not None else Path("wingbeat-out") / f"{name}-optimize"
        _check_output_folder(out_dir, "--out")
    except WingbeatError as exc:
        raise _fail(exc) from None
    _enable_compilation_cache()
    from wingbeat.reports import optimize as report
    from wingbeat.reports.io import write_outputs
    from wingbeat.studies.optimize import optimize, prepare_optimization

    try:  # every refusal before anything is computed or printed
        prob = prepare_optimization(table, design, source=str(path),
                                    design_source=design_source, design_text=text)  # fmt: skip
    except WingbeatError as exc:
        raise _fail(exc) from None
    try:
        with _status("optimising…", level) as status:
            result = optimize(prob, progress=lambda m: status.update(f"{name}: {m}…"))
            status.update(f"{name}: writing {out_dir}…")
            summary = report.summary(result)
            design_name = Path(design_source).stem + "-optimized.toml"
            written = write_outputs(out_dir, summary, report.datasets(result),
                                    report.figures(result),
                                    {design_name: result.optimized_design})  # fmt: skip
    except WingbeatError as exc:  # an infeasible start: found by the first solve
        raise _fail(exc) from None
    if as_json:
        print(json.dumps(summary, indent=2))
    else:
        header, rows = report.rows(result)
        t = Table(title=f"wingbeat optimize · {name} ({result.method}, {result.iterations} "
                  f"iterations, {result.evaluations} steady states)", box=None)  # fmt: skip
        for i, h in enumerate(header):
            t.add_column(h, justify="left" if i == 0 else "right", no_wrap=i == 0)
        for r in rows:
            t.add_row(*r)
        _out.print(t)
        for line in report.legend(result):
            _out.print(line)
        _out.print(f"KKT residual {result.kkt_residual:.2g}; compiled in "
                   f"{result.compile_seconds:.0f} s, {result.elapsed:.0f} s in all; "
                   f"{len(written)} files written to {out_dir}/ (the design: {design_name})")  # fmt: skip
    if not result.success:
        print(f"wingbeat: no optimum: {result.message}", file=sys.stderr)
        raise typer.Exit(code=1)


@app.command("plot")
def plot_cmd(
    file: Annotated[Path, typer.Argument(help="A sweep result (netCDF) from wingbeat sweep.")],
    metric: Annotated[
        list[str] | None, typer.Option("--metric", help="Metric to plot (default: all).")
    ] = None,
    out: Annotated[
        Path | None, typer.Option("--out", help="Folder for the PNGs (default: next to FILE).")
    ] = None,
) -> None:
    """Heatmaps (two swept keys), lines (one) or histograms (samples) of sweep metrics."""
    from wingbeat.reports.sweep import plot_sweep

    try:
        _check_output_folder(out if out is not None else file.parent, "--out")
        written = plot_sweep(file, metrics=metric, out_dir=out)
    except WingbeatError as exc:
        raise _fail(exc) from None
    print(f"{len(written)} figures written to {written[0].parent}/")


def _print_summary(summary: dict, rows, out_dir: Path, files) -> None:
    """The summary and comparison tables; ``files`` is the number of files written or
    (``--verbose``) their list."""
    from wingbeat.quantities import lookup

    t = Table(title=f"wingbeat · {summary['case']}", show_header=False, box=None)
    for k, v in summary.items():
        if (isinstance(v, dict) and v and lookup(k) is not None
                and all(_is_number(x) for x in v.values())):  # fmt: skip
            for sub, x in v.items():  # one quantity per mode, material, side …
                t.add_row(f"{k}.{sub}", str(x))
            continue
        if isinstance(v, dict | list) or k in ("case", "reference"):
            continue
        t.add_row(k, str(v))
    _out.print(t)
    if rows:
        _print_comparison(rows, summary.get("reference"))
    if isinstance(files, int):
        _out.print(f"{files} files written to {out_dir}/")
        return
    _out.print(f"{len(files)} files written to {out_dir}/:")
    for f in files:
        _out.print(f"  {f.name}")


def _is_number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _print_comparison(rows, reference: str | None) -> None:
    """The paper-vs-wingbeat table without its long columns: each row's tolerance and note
    are a numbered footnote under it, so the table fits 80 columns and nothing is cut."""
    from rich import box
    from rich.text import Text

    if reference:
        _out.print(Text.assemble(("Paper: ", "bold"), reference))
    c = Table(title="paper vs wingbeat (verdicts: docs/verdicts.md)", box=box.SIMPLE_HEAD,
              padding=(0, 1), pad_edge=False, expand=_out.width < 120)  # fmt: skip
    widths = {"quantity": 6, "paper": 4, "wingbeat": 5}  # share of the width left over
    for name in ("#", "quantity", "paper", "wingbeat", "unit", "verdict"):
        c.add_column(name, overflow="fold", no_wrap=name in ("#", "unit"), ratio=widths.get(name))
    notes = []
    for r in rows:
        text = "; ".join(x for x in (r.tolerance and f"tolerance: {r.tolerance}", r.note) if x)
        mark = ""
        if text:
            notes.append(text)
            mark = str(len(notes))
        c.add_row(*map(Text, (mark, r.quantity, r.paper, r.wingbeat, r.unit, r.verdict)))
    _out.print(c)
    footnotes = Table.grid(padding=(0, 1))
    footnotes.add_column(justify="right", no_wrap=True)
    footnotes.add_column(overflow="fold")
    for i, text in enumerate(notes, 1):
        footnotes.add_row(f"{i}.", Text(text))
    _out.print(footnotes)


def _check_output_folder(folder: Path, key: str) -> None:
    """Refuse, before any computation, an output folder that cannot be written: a path
    that exists and is not a folder, or whose nearest existing parent is not a writable
    folder (``key`` is the option or design key the folder came from)."""
    if folder.exists() and not folder.is_dir():
        raise DesignFileError(f"{key}: {folder} exists and is not a folder (choose a folder)")
    parent = folder
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise DesignFileError(f"{key}: {parent} is not a folder, so {folder} cannot be made")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise DesignFileError(
            f"{key}: {parent} is not writable, so {folder} cannot be written (choose another --out)"
        )


def _enable_compilation_cache() -> None:
    """Turn on JAX's persistent compilation cache for the commands that build a design's
    system (``check``, ``run``, ``calibrate``, ``sweep``, ``sensitivity``, ``optimize``),
    before they build it (the build's own array operations are compiled programs too);
    ``--help``, ``cases`` and ``plot`` do not import JAX.

    Compiled solvers are stored in ``$WINGBEAT_CACHE_DIR`` (default
    ``~/.cache/wingbeat/jax``; set it to an empty string to disable), so a second run of
    the same case skips XLA compilation. In equinox's ``nan`` mode (the console script's,
    :func:`console_main`) the solvers' traced programs are kept in its ``programs``
    folder too (:mod:`wingbeat.programs`), so a second run skips tracing them as well;
    under ``raise`` they hold host callbacks, which can be neither cached nor exported.
    Library use (``import wingbeat``) is unaffected unless it calls
    :func:`wingbeat.programs.use_cache`, which this calls.
    """
    if os.environ.get("WINGBEAT_CACHE_DIR") == "":
        return  # turned off: not even JAX imported for it
    from wingbeat.programs import use_cache

    use_cache()


def _crash_log(exc: BaseException) -> Path | None:
    """Write the traceback of ``exc`` to a new log file; its path, or None if no log
    folder is writable."""
    import tempfile
    import time
    import traceback

    text = "".join(traceback.format_exception(exc))
    stamp = time.strftime("%Y%m%d-%H%M%S")
    default = Path.home() / ".cache" / "wingbeat" / "logs"
    for folder in (
        Path(os.environ.get("WINGBEAT_LOG_DIR") or default),
        Path(tempfile.gettempdir()),
    ):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / f"wingbeat-crash-{stamp}-{os.getpid()}.log"
            path.write_text(f"wingbeat {' '.join(sys.argv[1:])}\n\n{text}")
            return path
        except OSError:
            continue
    return None


def main() -> None:
    """Console-script entry point: the CLI's error boundary (see the module docstring)."""
    try:
        app()
    except WingbeatError as exc:  # bad input found outside a command's own check
        _say_error(exc)
        raise SystemExit(2) from None
    except Exception as exc:  # wingbeat's fault: one line and a log, never a traceback
        log = _crash_log(exc)
        where = f"traceback in {log}" if log else "no log folder was writable"
        msg = str(exc).replace("\n", " ")[:200]
        print(
            f"wingbeat: internal error: {type(exc).__name__}: {msg} "
            f"(a bug in wingbeat, not in your input; {where})",
            file=sys.stderr,
        )
        raise SystemExit(1) from None


def console_main() -> None:
    """The ``wingbeat`` console script: :func:`main` in a process of its own.

    Equinox's runtime checks (inside diffrax, optimistix and lineax) raise through a host
    callback, and JAX does not store a program holding a host callback in its persistent
    compilation cache (``_enable_compilation_cache``), so every run compiled its solvers
    again: a second ``wingbeat run`` of drag-parity took 92 s, 35 s with this
    (benchmarks/README.md). ``EQX_ON_ERROR=nan`` makes a failed check give NaN instead of
    raising; every wingbeat solver reports a non-finite result as failed, with its
    reason. It is set here, before equinox is imported, and only for the command's own
    process (and the Dask workers it starts); a value the user set wins, and library use
    (``import wingbeat``, or :func:`main` called in a process) keeps equinox's default.
    """
    os.environ.setdefault("EQX_ON_ERROR", "nan")
    main()


if __name__ == "__main__":  # pragma: no cover
    console_main()
