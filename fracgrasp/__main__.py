"""Command line: ``python -m fracgrasp reproduce | validate | batch | sweep | report`` (also ``fracgrasp``).

Examples::

    fracgrasp reproduce
    fracgrasp validate data/crops.csv
    fracgrasp report out.ipynb -p crop_name cherry -p stem_radius_mm 0.6
    fracgrasp batch data/crops.csv --out reports/
    fracgrasp batch data/crops.csv --out reports/ --only tomato,apple --backend local
    fracgrasp batch data/crops.csv --out reports/ --scheduler tcp://scheduler-host:8786
    fracgrasp sweep data/crops.csv --crop tomato --out reports/sweeps/tomato \\
        --grid friction_scale=0.8,1.0,1.2 --grid max_twist_deg=20,40,60

A re-run skips every report whose fingerprint is unchanged: its parameters, the
report template, any rig log it reads, requirements.lock and every .py file of
the fracgrasp package.  Any edit to the package (even a comment) therefore
re-runs all reports; --force re-runs them regardless.  Each report's folder holds
its HTML (self-contained, opens offline), the executed notebook, summary.json and
run.json; index.html and index.csv compare the crops.  Before any kernel starts,
every row is validated (as ``validate`` does) and a bad row is marked failed
with its error.  One batch at a time writes into a folder (``--out/.fracgrasp.lock``).
The index is written as soon as the batch starts (every row pending) and after
each report; it keeps the rows of earlier batches into the same folder.
Exit status: 0 when every report (or row, for ``validate``) is ok, 1 when any
failed (the others are still written), 2 for a broken table or an unusable
option (``--out``, ``--workers``, ``--scheduler``, ``--set``, ``--grid``, ``--only``,
``--crop``, or a folder another batch is writing into), in one line naming the
option, with a did-you-mean where one is close; 130 after Ctrl-C (one line;
the index says which reports finished).
"""

from __future__ import annotations

import argparse
import difflib
import os
import re
import sys
from pathlib import Path

from .crop.table import CropTableError, read_crop_table, validate_table
from .reports import batch, sweeps
from .reports.index import IndexWriteError
from .reports.notebooks import ReproduceFailed, error_in_words, reproduce, run_notebook
from .scene.plant import CROP_ROW_CHECKS


def _add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("table", nargs="?", default=None, help="crop table (default: data/crops.csv)")
    p.add_argument(
        "--out", required=True, type=Path, help="output folder for reports and the index"
    )
    p.add_argument(
        "--backend",
        choices=("dask", "local", "serial"),
        default="dask",
        help="dask (default: a LocalCluster, or --scheduler), local process pool, or serial",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        help="address of an existing Dask scheduler, e.g. tcp://host:8786; its workers need this "
        "package installed and must see --out and the template at the same paths",
    )
    p.add_argument(
        "--workers", type=int, default=2, help="parallel reports on this machine (default 2)"
    )
    p.add_argument(
        "--connect-timeout",
        type=float,
        default=10.0,
        metavar="SECONDS",
        help="how long to wait for --scheduler before giving up (default 10)",
    )
    workers_as = p.add_mutually_exclusive_group()
    workers_as.add_argument(
        "--threads",
        action="store_true",
        help="Dask LocalCluster workers as threads of this process (the default)",
    )
    workers_as.add_argument(
        "--processes",
        action="store_true",
        help="Dask LocalCluster workers as processes instead of threads",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="re-run every report, changed or not (unchanged = same parameters, template, rig logs, lock file and package sources)",
    )
    p.add_argument(
        "--retry-failed", action="store_true", help="re-run reports that failed last time"
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a report parameter for every run, e.g. --set n_sides=8",
    )
    p.add_argument(
        "-p",
        "--parameter",
        action="append",
        nargs=2,
        default=[],
        metavar=("NAME", "VALUE"),
        help="the same as --set NAME=VALUE, in papermill's spelling",
    )


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors in one line that adds a did-you-mean.

    argparse names the option and the value, but prints its usage first and suggests nothing
    for ``--backend dasj`` or ``--gird``.
    """

    def error(self, message: str):
        choice = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if choice:
            known = re.findall(r"'([^']*)'", choice.group(2))
            close = difflib.get_close_matches(choice.group(1), known, n=1, cutoff=0.5)
            if close:
                message += f"; did you mean {close[0]!r}?"
        unknown = re.search(r"unrecognized arguments: (\S+)", message)
        if unknown and unknown.group(1).startswith("-"):
            options = [o for a in self._actions for o in a.option_strings]
            close = difflib.get_close_matches(unknown.group(1), options, n=1, cutoff=0.6)
            if close:
                message += f" (did you mean {close[0]}?)"
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def main(argv: list[str] | None = None) -> int:
    parser = _Parser(
        prog="fracgrasp", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    pr = sub.add_parser(
        "reproduce", help="run every numbered notebook with papermill; figures into figures/"
    )
    pr.add_argument(
        "--workers", type=int, default=2, help="notebooks run at once (default 2, the cores here)"
    )
    raw = argparse.RawDescriptionHelpFormatter
    pb = sub.add_parser(
        "batch",
        help="one report per crop of the table, in parallel, with an index",
        description=__doc__,
        formatter_class=raw,
    )
    _add_run_options(pb)
    pb.add_argument("--only", default=None, help="comma-separated crop names to run")
    ps = sub.add_parser(
        "sweep",
        help="one crop's report over a grid of parameters, with a summary plot",
        description=__doc__,
        formatter_class=raw,
    )
    _add_run_options(ps)
    ps.add_argument("--crop", required=True, help="crop_name of the row to sweep")
    ps.add_argument(
        "--grid",
        action="append",
        required=True,
        metavar="NAME=V1,V2,...",
        help="a report parameter and its values; repeat for more axes",
    )
    pv = sub.add_parser(
        "validate",
        help="check every row of a crop table, rig logs included, without running a report",
    )
    pv.add_argument("table", nargs="?", default=None, help="crop table (default: data/crops.csv)")
    pp = sub.add_parser(
        "report",
        help="one report by hand, as `papermill notebooks/07_crop_report.ipynb OUT -p NAME VALUE`"
        " does, with its errors in one line",
    )
    pp.add_argument("output", type=Path, help="the executed notebook to write (.ipynb)")
    pp.add_argument(
        "-p",
        "--parameter",
        action="append",
        nargs=2,
        default=[],
        metavar=("NAME", "VALUE"),
        help="a report parameter (papermill's -p); the names are fracgrasp.crop.parameters.PARAMETERS",
    )
    args, extra = parser.parse_known_args(argv)
    if extra:  # told by the subcommand's parser, which knows its options
        {"reproduce": pr, "batch": pb, "sweep": ps, "validate": pv, "report": pp}[
            args.command
        ].error(f"unrecognized arguments: {' '.join(extra)}")
    if args.command == "reproduce":
        if args.workers < 1:
            print(f"fracgrasp: --workers must be at least 1, got {args.workers}", file=sys.stderr)
            return 2
        try:
            reproduce(workers=args.workers)
        except ReproduceFailed as exc:  # each failure was printed once as it happened
            print(f"fracgrasp reproduce: {exc}", file=sys.stderr)
            return 1
        return 0
    if args.command == "validate":
        return _validate(args.table)
    if args.command == "report":
        return _report(args.output, args.parameter)
    code = _run(args)
    if code == 130 and argv is None:
        # After Ctrl-C the books are written and the batch's processes stopped; tearing down
        # the interpreter (every imported module's objects) can take seconds on a busy machine.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


def _validate(table) -> int:
    """``fracgrasp validate``: one line per row and its warnings, then a count; exit 0, 1 (a bad row) or 2 (table).

    A row's problem (a short row, a value without a source, a bad gripper or scene file)
    fails that row only; the table's own (an unknown column) exits 2 in one line.
    """

    try:
        checks = validate_table(table, checks=CROP_ROW_CHECKS)
    except CropTableError as exc:
        print(f"fracgrasp validate: {exc}", file=sys.stderr)
        return 2
    for check in checks:
        verdict = "ok" if check.ok else str(check.error)
        print(f"{check.record.name}: {verdict}")
        for warning in check.warnings:
            print(f"  warning: {warning}")
    bad = sum(not c.ok for c in checks)
    warned = sum(bool(c.warnings) for c in checks)
    print(
        f"{len(checks)} row(s): {len(checks) - bad} ok, {bad} with errors, {warned} with warnings"
    )
    return 1 if bad else 0


def _report(output: Path, given: list[list[str]]) -> int:
    """``fracgrasp report``: the template run by papermill; any error in one line (exit 2 or 1).

    ``papermill`` itself prints the report's own message under some 30 lines of its traceback.
    Names and values are checked before the kernel starts (exit 2, naming ``-p``).
    """
    settings = [f"{name}={value}" for name, value in given]
    try:
        params = batch.parse_settings(settings, option="-p")
        job = batch.ReportJob(str(params.get("crop_name", "report")), params, origin="-p")
        batch.check_report_parameters(job, _typed(settings))
    except ValueError as exc:
        print(f"fracgrasp report: {exc}", file=sys.stderr)
        return 2
    try:
        run_notebook(batch.REPORT_TEMPLATE, output, params, timeout=batch.CELL_TIMEOUT_S)
    except Exception as exc:  # papermill's error, with the report's own words in it
        print(f"fracgrasp report: {output}: {error_in_words(exc)}", file=sys.stderr)
        return 1
    print(f"report: {output}")
    return 0


def _run(args) -> int:
    """``fracgrasp batch`` and ``fracgrasp sweep``."""

    if args.scheduler and args.backend != "dask":
        print(f"fracgrasp {args.command}: --scheduler needs --backend dask", file=sys.stderr)
        return 2
    try:
        settings = [*args.set, *(f"{k}={v}" for k, v in args.parameter)]
        options = batch.BatchOptions(
            backend=args.backend,
            workers=args.workers,
            scheduler=args.scheduler,
            processes=args.processes,
            force=args.force,
            retry_failed=args.retry_failed,
            progress=not args.quiet,
            connect_timeout=args.connect_timeout,
        )
        overrides = batch.parse_settings(settings)
        typed = {k: text for k, text in _typed(settings).items() if k in overrides}
        if args.command == "batch":
            only = None if args.only is None else _names(args.only, "--only", args.table)
            jobs = batch.crop_jobs(args.table, only, overrides)
            batch.check_overrides(jobs, typed, "--set")
            results = batch.run_batch(jobs, args.out, options)
        else:
            grid = sweeps.parse_grid(args.grid)
            sweeps.check_settings(grid, overrides)
            (base,) = batch.crop_jobs(
                args.table, _names(args.crop, "--crop", args.table), overrides
            )
            batch.check_overrides([base], typed, "--set")
            points = sweeps.sweep_jobs(base, grid)
            batch.check_overrides(points, _grid_words(args.grid), "--grid")
            results = sweeps.run_sweep(base, grid, args.out, options)
    except (CropTableError, ValueError) as exc:
        print(f"fracgrasp {args.command}: {exc}", file=sys.stderr)
        return 2
    except IndexWriteError as exc:
        print(f"fracgrasp {args.command}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:  # BatchInterrupted says what finished; the index says which
        words = str(exc) if isinstance(exc, batch.BatchInterrupted) else "interrupted (Ctrl-C)"
        print(f"fracgrasp {args.command}: {words}", file=sys.stderr, flush=True)
        return 130
    return 0 if all(r.status == "ok" for r in results) else 1


def _typed(settings: list[str]) -> dict[str, str]:
    """Parameter -> the ``NAME=VALUE`` words typed for it (for errors that quote them)."""
    return {item.partition("=")[0].strip(): item.strip() for item in settings}


def _grid_words(items: list[str]) -> dict[str, str]:
    """Parameter -> the ``--grid NAME=V1,V2`` words typed for it."""
    return {item.partition("=")[0].strip(): item.strip() for item in items}


def _names(text: str, option: str, table) -> list[str]:
    """Comma-separated crop names of the table.

    An empty name (``''``, ``a,,b``, ``a,``), a repeat or a name not in the table is an error
    naming ``option`` (the last with a did-you-mean).
    """
    names = [n.strip() for n in text.split(",")]
    if not text.strip():
        raise ValueError(f"{option} {text!r} names no crop; give crop names separated by commas")
    known = [r.name for r in read_crop_table(table)]
    for n, name in enumerate(names, start=1):
        if not name:
            raise ValueError(f"{option} {text!r}: name {n} is empty (a stray comma?)")
        if name in names[: n - 1]:
            raise ValueError(f"{option} {text!r}: {name!r} is given twice")
        if name not in known:
            close = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(
                f"{option}: crop {name!r}{hint} is not in the table; it has {', '.join(known)}"
            )
    return names


if __name__ == "__main__":
    sys.exit(main())
