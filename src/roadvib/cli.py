"""The ``roadvib`` command: thin subcommands over the scenario layer; no physics here.

Exit codes: 0 success, 2 invalid scenario or usage, 1 runtime failure. Messages go to
stderr; results and tables to stdout.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import logging
import os
import signal
import sys
import textwrap
import warnings
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any, NoReturn, TextIO, TypeVar

from roadvib import __version__

if TYPE_CHECKING:
    from roadvib.cost import Estimate
    from roadvib.scenario import Scenario

_T = TypeVar("_T")

__all__ = ["main"]

logger = logging.getLogger("roadvib")

EXIT_OK, EXIT_FAILURE, EXIT_USAGE = 0, 1, 2
#: Widest line of the side-by-side block `compare` prints [characters].
TERMINAL_WIDTH = 120


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of exiting, so ``main`` returns the exit code."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{self.prog}: {message}")


class _UsageError(Exception):
    pass


def _global_options(parser: argparse.ArgumentParser, default: str | None) -> None:
    """--quiet and --log-level, on the main parser (with defaults) and again on every
    subcommand (``default=SUPPRESS``, so they do not reset a value given before it)."""
    parser.add_argument(
        "--quiet",
        "-q",
        action="store_true",
        default=False if default is None else default,
        help="no progress bars or tables",
    )
    parser.add_argument(
        "--max-memory",
        type=float,
        default=None if default is None else default,
        metavar="GB",
        help="refuse a run planned to need more memory [GB] (default: 75 %% of what is free)",
    )
    parser.add_argument(
        "--log-level",
        default="WARNING" if default is None else default,
        choices=["DEBUG", "INFO", "WARNING", "ERROR"],
        help="logging level (default WARNING)",
    )


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="roadvib",
        description="Predict road-traffic-induced ground-borne vibration from a scenario file.",
    )
    parser.add_argument("--version", action="version", version=f"roadvib {__version__}")
    _global_options(parser, None)
    common = argparse.ArgumentParser(add_help=False)
    _global_options(common, argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    # typeshed asks the parents to be of the subcommands' class; any ArgumentParser works
    add = functools.partial(sub.add_parser, parents=[common])  # type: ignore[list-item]

    p = add("init", help="write a commented scenario template")
    p.add_argument("file", nargs="?", default="scenario.toml", type=Path)
    p.add_argument("--force", action="store_true", help="overwrite an existing file")

    p = add("check", help="validate a scenario, sweep or design file and print it resolved")
    p.add_argument("file", type=Path)
    _max_cases(p)

    p = add("run", help="run a scenario; results, figures and report in DIR")
    p.add_argument("file", type=Path)
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    p.add_argument("--force", action="store_true", help="replace an existing DIR")

    p = add("compare", help="run scenarios and put them side by side in DIR")
    p.add_argument("files", type=Path, nargs="+")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    p.add_argument("--force", action="store_true", help="replace an existing DIR")

    p = add(
        "report", help="rebuild report.html from the results (design, calibration) saved in DIR"
    )
    p.add_argument("directory", type=Path)

    _add_sweep_parser(add)

    p = add("calibrate", help="fit the ground to a site test; ground.toml and report in DIR")
    p.add_argument("file", type=Path, help="calibration file (TOML; examples/calibrate_site.toml)")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    p.add_argument("--force", action="store_true", help="replace an existing DIR")
    p.add_argument(
        "--workers", type=int, metavar="N", help="processes of the global search (fit.workers)"
    )
    p.add_argument(
        "--scheduler",
        metavar="WHERE",
        help="the global search on 'processes', 'dask' (a local cluster of --workers) or "
        "an existing Dask cluster's ADDRESS (fit.scheduler)",
    )

    p = add("design", help="optimise a hump's shape: calming cars, sparing the neighbours")
    p.add_argument("file", type=Path, help="design file (TOML; see examples/hump_design.toml)")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    p.add_argument("--force", action="store_true", help="replace an existing DIR")
    p.add_argument(
        "--workers",
        type=_workers,
        default="auto",
        metavar="N",
        help="judge candidates on a local Dask cluster of N processes; 1: here, one after "
        "the other; default auto: on this machine's cores (up to 4), forked after the "
        "set-up, for a search of 40 humps or more",
    )
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="judge candidates on an existing Dask cluster"
    )
    return parser


def _workers(text: str) -> int | str:
    """``--workers``: a number of processes (>= 1) or ``auto``."""
    if text == "auto":
        return text
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number >= 1 or 'auto', got {text!r}"
        ) from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a number >= 1 or 'auto', got {text!r}")
    return value


def _cmd_init(args: argparse.Namespace) -> int:
    if args.file.exists() and not args.force:
        print(f"roadvib: {args.file} exists; use --force to overwrite", file=sys.stderr)
        return EXIT_USAGE
    template = resources.files("roadvib.data").joinpath("template.toml").read_text()
    args.file.write_text(template)
    if not args.quiet:
        print(f"wrote {args.file}; edit it, then: roadvib check {args.file}")
    return EXIT_OK


def _cmd_check(args: argparse.Namespace) -> int:
    from roadvib import preflight, runner, scenario, sweep
    from roadvib.design import spec as design_spec

    if design_spec.is_design_file(args.file):
        return _check_design(args)
    if _is_calibration(args.file):
        return _check_calibration(args)
    if sweep.is_sweep_file(args.file):
        try:
            print(sweep.check(sweep.load(args.file, max_cases=args.max_cases)))
        except sweep.SweepError as exc:
            print(f"roadvib: invalid sweep: {exc}", file=sys.stderr)
            return EXIT_USAGE
        return EXIT_OK
    sc = _load(args.file, every=True)
    spent = _print_cost(sc, args.file, args.quiet)
    print(sc.resolved_toml(), end="")
    print(scenario.derived_summary(sc), end="")
    for label, estimate in preflight.plan(sc):
        print(f"# finite-element run, {label}: {estimate.summary()}")
    for geometry, cases in _quietly(runner.site_plan, sc):
        print(
            f"# site {geometry.key()[:12]}: Green's table of {geometry.path_x.size} path "
            f"points x {geometry.wheel_lines.size} line(s) x {len(geometry.receivers)} points, "
            f"{geometry.frequencies.size} frequencies, {geometry.site_bytes / 1e6:.0f} MB "
            f"kept (the whole table {geometry.table_bytes / 1e6:.0f} MB); "
            f"computed once for {len(cases)} case(s): {', '.join(cases)}"
        )
    _print_valid(sc, spent)
    return EXIT_OK


def _print_cost(sc: Scenario, path: Path, quiet: bool) -> Estimate | None:
    """The planned cost of a run of ``sc`` on stderr, before the resolved scenario (each
    piece's time and the peak memory); returns the plan (None when it cannot be made)."""
    from roadvib import cost, preflight

    spent = preflight.planned_cost(sc)
    if spent is not None and not quiet:
        print(f"roadvib: {cost.describe(spent, str(path))}", file=sys.stderr)
    return spent


def _print_valid(sc: Scenario, spent: Estimate | None) -> None:
    """The last line of a valid check, on stderr: "valid: 4 cases, about 2 min and 0.7 GB"."""
    from roadvib import cost

    if spent is None:
        n = len(sc.roads) * len(sc.runs)
        print(f"valid: {n} case{'' if n == 1 else 's'}", file=sys.stderr)
    else:
        print(cost.summary(spent), file=sys.stderr)


def _quietly(fn: Callable[..., _T], *args: Any) -> _T:
    """``fn(*args)`` with the library's warnings silenced (check has reported them)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*args)


def _print_plan(scenarios: Sequence[Scenario], quiet: bool) -> None:
    """Size, memory and expected time of the finite-element runs, before they start."""
    from roadvib import runner

    if quiet:
        return
    for sc in scenarios:
        for label, estimate in runner.plan(sc):
            print(f"roadvib: {sc.title}, {label}: {estimate.summary()}", file=sys.stderr)


def _cmd_run(args: argparse.Namespace) -> int:
    from roadvib import runner

    sc = _load(args.file)
    _print_plan([sc], args.quiet)
    hook: Callable[..., runner.PendingUncertainty | None] | None = None
    if sc.data["analysis"].get("uncertainty") is not None:
        from roadvib.sweep.uncertainty import start_uncertainty as hook
    doc = runner.run_to_directory(
        [sc], args.output, force=args.force, quiet=args.quiet, uncertainty=hook
    )
    if not args.quiet:
        _print_results(doc, args.output)
    _print_case_warnings(doc)
    return EXIT_OK


def _print_case_warnings(doc: dict[str, Any]) -> None:
    """Each warning the run stored with a case, once, on stderr: ``warning: <case>:
    <message>`` (the traffic's with its period); the scenario's check warnings (kind
    'check') were printed before the run."""
    from roadvib import results

    for label, (_, case) in zip(results.case_labels(doc), results.case_rows(doc), strict=True):
        for w in case.get("warnings", []):
            if w.get("kind") != "check":
                print(f"warning: {label}: {w.get('message', '')}", file=sys.stderr)
    for sc in doc["scenarios"]:
        for road in sc.get("traffic", {}).get("roads", []):
            for w in road.get("warnings", []):
                where = " · ".join(p for p in (road["road"], w.get("period", "")) if p != "road")
                print(f"warning: traffic {where}: {w['message']}", file=sys.stderr)


def _print_results(doc: dict[str, Any], output: Path) -> None:
    """The tables of a finished run: loads, verdicts (``!`` flags a case with warnings,
    printed on stderr after them), the comparison (several scenarios or road variants), the
    band levels, then the one-line conclusion (the report's)."""
    from roadvib import results

    print("Axle loads\n" + results.generation_table(doc) + "\n")
    print("Assessment\n" + results.summary_table(doc) + "\n")
    sampled = results.uncertainty_table(doc)
    if sampled:
        print(
            "Verdicts over the sampled grounds (nominal: the scenario's ground; the value's "
            "quantiles and the probability of exceeding over the samples)\n" + sampled + "\n"
        )
    traffic = results.traffic_table(doc)
    if traffic:
        print("Traffic: each period's passages, VDV and verdicts\n" + traffic + "\n")
    if doc.get("comparison"):
        comparison = doc["comparison"]
        heading = (
            f"Side by side: each case against the case of the same {comparison['matched_on']} "
            f"in the reference {comparison['reference']!r} (ratio: PPV / the reference's; dB: "
            "20 log10 of the velocity ratio, of PPV and of the 5-30 Hz band velocity)"
        )
        if any("ground" in r for row in comparison["rows"] for r in row["receivers"]):
            heading += (
                "; PPV, ratio and dB are the nominal grounds'; the ground columns are the "
                "PPV's p05 / p50 / p95 [mm/s] over each side's sampled grounds, and the "
                "ratio's taken sample by sample where both sides sampled the same grounds"
            )
        print(textwrap.fill(heading, TERMINAL_WIDTH))
        print(results.comparison_table(doc) + "\n")
    print("1/3-octave velocity levels [dB re 1e-9 m/s], band [Hz]")
    print(results.band_table(doc) + "\n")
    print(f"Conclusion: {_conclusion_of(doc)}")
    print(f"report: {output / 'report.html'}")


def _conclusion_of(doc: dict[str, Any]) -> str:
    """The document's one-line conclusion (results/conclusion.py), the same as the report's."""
    from roadvib import results

    if "conclusion" in doc:
        stored: str = doc["conclusion"]
        return stored
    expected = any("statistics" in case for _, case in results.case_rows(doc))
    return results.conclusion.conclusion(results.verdict_rows(doc), expected=expected)


def _cmd_compare(args: argparse.Namespace) -> int:
    from roadvib import runner

    scenarios = [_load(f) for f in args.files]
    _print_plan(scenarios, args.quiet)
    hook: Callable[..., runner.PendingUncertainty | None] | None = None
    if any(sc.data["analysis"].get("uncertainty") is not None for sc in scenarios):
        from roadvib.sweep.uncertainty import start_uncertainty as hook
    doc = runner.run_to_directory(
        scenarios, args.output, force=args.force, quiet=args.quiet, uncertainty=hook
    )
    if not args.quiet:
        _print_results(doc, args.output)
    _print_case_warnings(doc)
    return EXIT_OK


def _cmd_report(args: argparse.Namespace) -> int:
    """``roadvib report DIR``: report.html rebuilt from a run's results.json and data.npz,
    from a design folder's design.json, or from a calibration folder's calibration.json."""
    if (args.directory / "design.json").is_file():
        from roadvib.design import report as design_report

        rebuild = design_report.rebuild
    elif (args.directory / "calibration.json").is_file():
        from roadvib.calibration import report as calibration_report

        rebuild = calibration_report.rebuild
    else:
        from roadvib import report

        rebuild = functools.partial(report.rebuild, quiet=args.quiet)
    try:
        path = rebuild(args.directory)
    except KeyboardInterrupt as exc:
        print(f"roadvib: {_interrupted(exc)}; the old report is left in place", file=sys.stderr)
        return EXIT_FAILURE
    if not args.quiet:
        print(f"report: {path}")
    return EXIT_OK


def _add_sweep_parser(add: Callable[..., argparse.ArgumentParser]) -> None:
    p = add("sweep", help="run a parameter study on Dask; cases.csv and report.html in DIR")
    p.add_argument("file", type=Path, metavar="SWEEP.toml")
    p.add_argument("-o", "--output", type=Path, metavar="DIR", help="required unless --dry-run")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--scheduler", metavar="ADDRESS", help="existing Dask scheduler, e.g. tcp://host:8786"
    )
    where.add_argument(
        "--workers", type=int, metavar="N", help="local cluster workers (default: one per core)"
    )
    where.add_argument("--serial", action="store_true", help="run in this process, no Dask")
    p.add_argument(
        "--dry-run", action="store_true", help="print the table of cases and run nothing"
    )
    _max_cases(p)


def _max_cases(p: argparse.ArgumentParser) -> None:
    from roadvib.sweep.spec import MAX_CASES

    p.add_argument(
        "--max-cases",
        type=int,
        default=MAX_CASES,
        metavar="N",
        help=f"refuse a sweep of more than N cases, counted first (default {MAX_CASES})",
    )


def _cmd_sweep(args: argparse.Namespace) -> int:
    from roadvib import sweep

    if args.workers is not None and args.workers < 1:
        print(f"roadvib: --workers must be >= 1, got {args.workers}", file=sys.stderr)
        return EXIT_USAGE
    if args.output is None and not args.dry_run:
        print("roadvib sweep: the following arguments are required: -o/--output", file=sys.stderr)
        return EXIT_USAGE
    try:
        study = sweep.load(args.file, max_cases=args.max_cases)
        if args.dry_run:
            print(sweep.case_table(study))
            return EXIT_OK
        summary = sweep.run_sweep(
            study,
            args.output,
            scheduler=args.scheduler,
            workers=args.workers,
            serial=args.serial,
            quiet=args.quiet,
        )
    except sweep.SweepError as exc:
        print(f"roadvib: invalid sweep: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as exc:
        print(
            f"roadvib: {_interrupted(exc)}; finished cases are kept in "
            f"{args.output / 'cases'}: run the same command again to resume",
            file=sys.stderr,
        )
        return EXIT_FAILURE
    if not args.quiet:
        print(
            f"{summary.n_cases} cases: {summary.computed} run ({summary.executor}), "
            f"{summary.cached} finished before, {summary.failed} failed; "
            f"{summary.elapsed_s:.1f} s"
        )
        print(f"table: {args.output / 'cases.csv'}\nreport: {args.output / 'report.html'}")
    if summary.failed:
        print(f"roadvib: {summary.failed} case(s) failed; see the error column", file=sys.stderr)
        return EXIT_FAILURE
    return EXIT_OK


def _load(path: Path, *, every: bool = False) -> Scenario:
    """The scenario of ``path``, checked for everything a run would meet
    (:func:`roadvib.preflight.check`): its problems raise ``ScenarioError`` (exit 2); its
    warnings are printed here, once, on stderr, before anything is computed -- for a run
    those of the scenario only (``every``: also those of its vehicle passes, which a run
    prints with their case when it has finished)."""
    from roadvib import preflight, scenario

    sc = preflight.check(path)
    said = [w for w in sc.warnings if every or w not in sc.pass_warnings]
    if said:
        print(f"roadvib: {scenario.format_warnings(said, str(path))}", file=sys.stderr)
    return sc


def _invalid_design(exc: Exception) -> int:
    """A design file's problems, headed "invalid design" (exit 2)."""
    print(f"roadvib: invalid design: {exc}", file=sys.stderr)
    return EXIT_USAGE


def _check_design(args: argparse.Namespace) -> int:
    """``roadvib check DESIGN.toml``: the design as it will run (site, frame, families,
    budget, calming test) and its estimated time from a candidate's cost measured here;
    the design's and the site scenario's warnings on stderr, the site's prefixed
    ``site.``."""
    import warnings

    from roadvib import preflight, scenario
    from roadvib.design import run, spec

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            design = spec.load(args.file)
            # a design read from a file names its site's scenario file: a source
            site = preflight.check(design.site.scenario.source)  # type: ignore[arg-type]
        except spec.DesignError as exc:
            return _invalid_design(exc)
        except scenario.ScenarioError as exc:
            problems = [spec.site_problem(p) for p in exc.problems]
            return _invalid_design(spec.DesignError(problems, str(args.file)))
    found = [str(w.message) for w in caught] + [spec.site_problem(w) for w in site.warnings]
    if found:
        print(f"roadvib: {scenario.format_warnings(found, str(args.file))}", file=sys.stderr)
    print(run.describe(design), flush=True)
    if not args.quiet:
        print("measuring the cost of one candidate ...", file=sys.stderr)
    cost = _quietly(run.measure_cost, design)
    print(
        f"estimated time: about {run.duration_words(cost['estimate_s'])} here, one after the "
        f"other (set-up {cost['set_up_s']:.1f} s, then {cost['per_candidate_s']:.2f} s a "
        f"candidate, measured on one, x {cost['candidates']}; an illegal candidate costs less;"
        " --workers N divides the candidates' part)"
    )
    forks = run.auto_workers(design)
    if forks > 1:
        share = cost["set_up_s"] + (cost["estimate_s"] - cost["set_up_s"]) / forks
        print(
            f"roadvib design judges them on {forks} processes forked here (--workers auto, "
            f"the default): about {run.duration_words(share)}; --workers 1 for one after "
            "the other"
        )
    return EXIT_OK


def _cmd_design(args: argparse.Namespace) -> int:
    from roadvib.design import spec
    from roadvib.design.run import run_design

    try:
        design = spec.load(args.file)
    except spec.DesignError as exc:
        return _invalid_design(exc)
    try:
        doc = run_design(
            design,
            args.output,
            force=args.force,
            quiet=args.quiet,
            workers=args.workers,
            scheduler=args.scheduler,
        ).document
    except KeyboardInterrupt as exc:
        store = args.output.parent / f".{args.output.name}.candidates"
        print(
            f"roadvib: {_interrupted(exc)}; the candidates judged so far are kept in {store}: "
            "run the same command again to resume",
            file=sys.stderr,
        )
        return EXIT_FAILURE
    if not args.quiet:
        timing = doc["timing"]
        print(
            f"{len(doc['candidates'])} candidates in {timing['candidates_s']:.1f} s "
            f"(set-up {timing['set_up_s']:.1f} s)"
        )
        print(doc["answer"])
        if doc["best"] is not None:
            print(f"construction table: {args.output / 'construction_table.csv'}")
        print(f"report: {args.output / 'report.html'}")
    return EXIT_OK


def _is_calibration(path: Path) -> bool:
    from roadvib import calibration

    return calibration.is_calibration_file(path)


def _check_calibration(args: argparse.Namespace) -> int:
    """``roadvib check CAL.toml``: the data read and the parameters to fit, or the
    problems with their key paths (exit 2)."""
    import numpy as np

    from roadvib import calibration

    try:
        cal = calibration.load(args.file)
    except calibration.CalibrationError as exc:
        print(f"roadvib: invalid calibration: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if cal.dispersion is not None:
        d = cal.dispersion
        modes = np.unique(d.modes())
        which = f" (modes {', '.join(map(str, modes))})" if modes.size > 1 or modes[0] else ""
        print(
            f"dispersion: {d.frequency.size} points{which}, {d.frequency.min():g}-"
            f"{d.frequency.max():g} Hz ({d.source})"
        )
    if cal.mobility is not None:
        m = cal.mobility
        print(
            f"mobility: {np.unique(m.distance).size} distances {m.distance.min():g}-"
            f"{m.distance.max():g} m x {np.unique(m.frequency).size} frequencies ({m.source})"
        )
        if m.phase is not None:
            fitted = "fitted (fit.use_phase)" if cal.settings.use_phase else "not fitted"
            print(f"mobility phase: {fitted}")
    for term in cal.passby:
        print(f"passby: {'; '.join(term.data.notes)}")
    for p in cal.profile.free():
        print(f"fit {p.label}: {p.lower:g} to {p.upper:g} {p.unit}")
    print(f"valid: {len(cal.profile.free())} free parameters", file=sys.stderr)
    return EXIT_OK


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from roadvib import calibration

    try:
        doc = calibration.run_calibration(
            args.file,
            args.output,
            force=args.force,
            quiet=args.quiet,
            workers=args.workers,
            scheduler=args.scheduler,
        )
    except calibration.CalibrationError as exc:
        print(f"roadvib: invalid calibration: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if not args.quiet:
        mis = doc["misfit"]
        print(
            f"chi2 = {mis['chi2']:.4g} ({mis['n_data']} data, {mis['n_free']} free "
            f"parameters), {mis['evaluations']} models in {doc['timing']['total_s']:.1f} s"
        )
        for p in doc["parameters"]:
            lo, hi = p["band"]
            print(f"{p['label']}: {p['best']:.4g} {p['unit']} ({lo:.4g} to {hi:.4g})")
        print(f"ground: {args.output / 'ground.toml'}")
        print(f"report: {args.output / 'report.html'}")
    return EXIT_OK


COMMANDS = {
    "init": _cmd_init,
    "check": _cmd_check,
    "run": _cmd_run,
    "compare": _cmd_compare,
    "report": _cmd_report,
    "sweep": _cmd_sweep,
    "design": _cmd_design,
    "calibrate": _cmd_calibrate,
}


class Terminated(KeyboardInterrupt):
    """SIGTERM (``timeout``, schedulers, ``docker stop``, ``kill``), handled like Ctrl-C."""


def _on_sigterm(signum: int, frame: FrameType | None) -> NoReturn:
    raise Terminated()


def _interrupted(exc: BaseException) -> str:
    return "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted"


def _quiet_dask(level: str) -> None:
    """At the default log level nothing of Dask's reaches the terminal (its scheduler and
    nanny warnings, the tracebacks of workers stopped by Ctrl-C): roadvib says what
    happened. The variable reaches the worker processes too."""
    if level in ("WARNING", "ERROR"):
        os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "critical")
        logging.getLogger("distributed").setLevel(logging.CRITICAL)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``roadvib`` with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    SIGTERM is handled like SIGINT: the command stops, removes what it was staging and
    says what is left (``docs/results.md``)."""
    previous = None
    try:
        with contextlib.suppress(ValueError):  # not the main thread (a library caller)
            previous = signal.signal(signal.SIGTERM, _on_sigterm)
        return _main(argv)
    except KeyboardInterrupt as exc:  # during start-up, before a command took over
        print(f"roadvib: {_interrupted(exc)}; nothing was written", file=sys.stderr)
        return EXIT_FAILURE
    finally:
        if previous is not None:
            with contextlib.suppress(ValueError):
                signal.signal(signal.SIGTERM, previous)
        if "roadvib.machine" in sys.modules:  # --max-memory holds for this call only
            sys.modules["roadvib.machine"].set_memory_limit(None)


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """A warning that no case stored (the runner keeps those of its cases), on stderr:
    roadvib's as ``warning: <message>``, others as Python formats them."""
    from roadvib._checks import RoadvibWarning

    if issubclass(category, RoadvibWarning):
        print(f"warning: {message}", file=sys.stderr if file is None else file)
    else:
        text = warnings.formatwarning(message, category, filename, lineno, line)
        (sys.stderr if file is None else file).write(text)


def _main(argv: Sequence[str] | None) -> int:
    from roadvib.atomic import OutputFolderError
    from roadvib.results.folder import ResultsFolderError
    from roadvib.scenario import ScenarioError

    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        print(exc, file=sys.stderr)
        print("try 'roadvib --help'", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0)
    logging.basicConfig(
        level=getattr(logging, args.log_level), format="%(levelname)s %(name)s: %(message)s"
    )
    _quiet_dask(args.log_level)
    if args.max_memory is not None:
        from roadvib import machine

        if not args.max_memory > 0:
            print(f"roadvib: --max-memory must be > 0 GB, got {args.max_memory}", file=sys.stderr)
            return EXIT_USAGE
        machine.set_memory_limit(args.max_memory * 1e9)
    try:
        with warnings.catch_warnings():  # restores the caller's showwarning after
            warnings.showwarning = _show_warning
            return COMMANDS[args.command](args)
    except ScenarioError as exc:
        print(f"roadvib: invalid scenario: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (OutputFolderError, FileExistsError) as exc:
        print(f"roadvib: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ResultsFolderError as exc:
        print(f"roadvib: cannot read the result folder: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as exc:
        where = getattr(args, "output", None)
        kept = f": {where} is as it was" if where is not None else ""
        print(f"roadvib: {_interrupted(exc)}; no results were written{kept}", file=sys.stderr)
        return EXIT_FAILURE
    except Exception as exc:  # a runtime failure: say what, exit 1, leave no half results
        logger.debug("run failed", exc_info=True)
        print(f"roadvib: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
