"""Crop batches and sweeps: one run of the report template per crop, in parallel, with an index.

Crop batches run the report template ``notebooks/07_crop_report.ipynb`` once
per crop (a :class:`ReportJob`), in parallel, and write into ``out/``::

    out/index.csv, out/index.html          the crops side by side (fracgrasp.reports.index)
    out/<crop>/<crop>.html                 the report (figures inline, no code)
    out/<crop>/<crop>.ipynb                the executed notebook
    out/<crop>/summary.json                the key results, written by the notebook
    out/<crop>/run.json                    status, error, fingerprint, output hashes (last)
    out/.fracgrasp.lock                    held by the running batch (its PID)

A job is skipped when its ``run.json`` carries the same fingerprint (a hash of
its parameters, the template, the package's source files, the lock file and
any rig log it reads) and its outputs are intact, so a re-run after a crash or
after adding a crop only does the missing work.  A failing job is recorded
with its error and the others go on; a bad row is refused before its kernel
starts.

Parallel runs go through Dask's distributed scheduler (a ``LocalCluster`` by
default, or an existing cluster given by its address; the output folder must
then be visible to the workers), or through a local process pool.  Each job
is a plain function call, :func:`execute_job`, so both give the same files.
A worker runs its reports one after another in one kernel that it keeps
(:class:`fracgrasp.reports.notebooks.WarmKernel`: the kernel's start, the
template's imports and the package's first calls are paid once per worker, not
once per crop), each from a clean state, with the same report as a fresh
kernel gives; a report that fails leaves its kernel behind, and the next one
gets a fresh kernel.
Papermill and the HTML export live in :mod:`fracgrasp.reports.notebooks`, the index
in :mod:`fracgrasp.reports.index`, the sweep plot in :mod:`fracgrasp.reports.plots`.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import difflib
import hashlib
import json
import logging
import signal
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..core import paths
from ..crop.parameters import (
    BEHAVIOURS,
    PARAMETER_DEFAULTS,
    PARAMETER_SPECS,
    PROFILES,
    REPORT_BOOKKEEPING,
    CropParameterError,
    default_map_sizes,
    unknown_names_error,
)
from ..crop.table import read_crop_table, report_slug, resolve_friction_log, validate_parameters
from ..robots.grippers import GRIPPERS as GRIPPER_FILES
from ..scene.plant import CROP_ROW_CHECKS, SCENES
from . import index, notebooks
from .index import (
    BatchSetupError,
    IndexWriteError,
    JobResult,
    OpenRow,
    batch_lock,
    usable_out,
)

__all__ = [
    "REPORT_TEMPLATE",
    "CELL_TIMEOUT_S",
    "ReportJob",
    "crop_jobs",
    "parse_value",
    "parse_settings",
    "value_choices",
    "check_overrides",
    "check_report_parameters",
    "code_fingerprint",
    "job_fingerprint",
    "execute_job",
    "outputs_intact",
    "check_jobs",
    "BatchOptions",
    "BatchInterrupted",
    "run_batch",
]


REPORT_TEMPLATE: Path = paths.NOTEBOOKS / "07_crop_report.ipynb"
"""The parameterised crop report."""

CELL_TIMEOUT_S: float = 900.0
"""Longest a report cell may run in a batch (s); a report that hangs is marked failed."""

# Parameters that only say where things go; they do not change a report's content.
_BOOKKEEPING = ("summary_path", "origin")


# -- jobs ----------------------------------------------------------------------


@dataclass(frozen=True)
class ReportJob:
    """One run of the report template.

    Attributes
    ----------
    name : str
        Unique within a batch; names the report folder.
    parameters : dict
        Overrides for the template's ``parameters`` cell.
    origin : str
        Where the parameters came from (shown in errors).
    label : dict
        Grid values of a sweep point (empty for a crop batch); become index columns.
    """

    name: str
    parameters: Mapping[str, object]
    origin: str = ""
    label: Mapping[str, object] = field(default_factory=dict)

    @property
    def slug(self) -> str:
        """The report's folder and file name (:func:`fracgrasp.crop.table.report_slug`)."""

        return report_slug(self.name)


def crop_jobs(
    table: Path | str | None = None,
    only: Iterable[str] | None = None,
    overrides: Mapping[str, object] | None = None,
) -> list[ReportJob]:
    """One :class:`ReportJob` per row of the crop table (``data/crops.csv`` by default).

    The map sizes follow this process's small-work switch and are written into
    the parameters, so a remote worker's environment cannot change a report
    and the fingerprint knows which size was run.  ``overrides`` (report
    parameter -> value) are applied to every row, after the table's values;
    a name that is not a report parameter is an error with a did-you-mean
    (:class:`fracgrasp.crop.parameters.CropParameterError`), before anything runs.
    """

    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - set(PARAMETER_DEFAULTS))
    if unknown:
        raise unknown_names_error(unknown, sorted(PARAMETER_DEFAULTS), "--set")
    sizes = default_map_sizes()
    records = read_crop_table(table)
    if only is not None:
        wanted = list(only)
        if not wanted:
            raise ValueError("no crop named; give crop names")
        names = [r.name for r in records]
        missing = [n for n in wanted if n not in names]
        if missing:
            raise ValueError(
                f"crop {_did_you_mean(missing[0], names)} is not in the table; it has {names}"
            )
        records = [r for r in records if r.name in set(wanted)]
    jobs = []
    for rec in records:
        params = {**sizes, **rec.parameters(), **overrides}
        params["estimated"] = [k for k in rec.estimates if k not in overrides]
        # the report prints each input's source beside it; an override replaces the table's value
        params["sources"] = {
            **{k: "batch runner (fracgrasp.core.config.work_size)" for k in sizes},
            **{k: v for k, v in rec.sources.items() if k not in overrides},
            **{k: "override for this batch" for k in overrides},
        }
        jobs.append(ReportJob(rec.name, params, origin=rec.origin))
    return jobs


def parse_value(text: str) -> object:
    """A value typed on the command line: an int, a float, or the text itself.

    Examples
    --------
    >>> parse_value("40"), parse_value("0.8"), parse_value(" panda "), parse_value("0 0; 2 0; 0 1")
    (40, 0.8, 'panda', '0 0; 2 0; 0 1')
    """
    text = text.strip()
    try:
        num = float(text)
    except ValueError:
        return text
    return int(num) if num.is_integer() and "." not in text and "e" not in text.lower() else num


def parse_settings(items: Sequence[str], option: str = "--set") -> dict[str, object]:
    """Parse ``["n_sides=8", "stem_points_mm=0,0; 2,0; 0,1"]`` into one value per name (commas kept).

    A name given twice is an error (the last would silently win), and so is an item without
    ``=``; the error names ``option``.

    Examples
    --------
    >>> parse_settings(["n_sides=8", "stem_points_mm=0,0; 2,0; 0,1"])
    {'n_sides': 8, 'stem_points_mm': '0,0; 2,0; 0,1'}
    >>> parse_settings(["n_sides=8", "n_sides=12"])
    Traceback (most recent call last):
    ...
    ValueError: --set n_sides is given twice (n_sides=8 and n_sides=12); give it once
    """
    out: dict[str, object] = {}
    texts: dict[str, str] = {}
    for item in items:
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise ValueError(f"{option} {item!r} must look like NAME=VALUE")
        if key in out:
            raise ValueError(
                f"{option} {key} is given twice ({texts[key]} and {item.strip()}); give it once"
            )
        out[key], texts[key] = parse_value(value), item.strip()
    return out


def _did_you_mean(name: str, known: Sequence[str]) -> str:
    """``'tomatoe' (did you mean 'tomato'?)``, or the bare ``'name'`` when nothing is close."""
    close = difflib.get_close_matches(str(name), [str(k) for k in known], n=1, cutoff=0.6)
    return f"{name!r}" + (f" (did you mean {close[0]!r}?)" if close else "")


def value_choices(name: str) -> list[str]:
    """The words a text parameter can take (for a did-you-mean), or ``[]`` when any text goes.

    Examples
    --------
    >>> value_choices("behaviour"), value_choices("crop_name")
    (['ductile', 'brittle'], [])
    """
    if name == "behaviour":
        return list(BEHAVIOURS)
    if name == "stem_profile":
        return list(PROFILES)
    if name == "gripper":
        return sorted(q.stem for q in GRIPPER_FILES.glob("*.yaml"))
    if name == "scene":
        return sorted(q.stem for q in SCENES.glob("*.yaml"))
    if PARAMETER_SPECS.get(name) is not None and PARAMETER_SPECS[name].kind == "bool":
        return ["true", "false"]
    return []


def check_report_parameters(job: ReportJob, given: Mapping[str, str]) -> None:
    """A report's ``-p`` parameters as the template will check them: names first, then values.

    An unknown name gets a did-you-mean (:func:`fracgrasp.crop.parameters.check_injected_parameters`),
    a bad value the words of :func:`check_overrides`; both as one ``ValueError`` naming ``-p``.
    """
    unknown = sorted(set(job.parameters) - set(PARAMETER_DEFAULTS))
    if unknown:
        raise unknown_names_error(unknown, sorted(PARAMETER_DEFAULTS), "-p")
    check_overrides([job], given, "-p")


def check_overrides(jobs: Sequence[ReportJob], given: Mapping[str, str], option: str) -> None:
    """Refuse a bad value given on the command line, naming the option, before anything runs.

    ``given`` maps each overridden parameter to the words typed (``"n_sides=abc"``).  Every
    job is validated (:func:`check_jobs`); an error on an overridden parameter is the
    option's fault, not the table row's, so it is raised as one ``ValueError`` naming
    ``option``, with a did-you-mean for a text parameter with known values
    (:func:`value_choices`).  Errors on other columns stay the rows' own (the batch records them).
    """
    for _, error in _job_errors(jobs):
        if error.field not in given:
            continue
        text = str(error)
        if error.origin and text.startswith(f"{error.origin}: "):
            text = text[len(error.origin) + 2 :]
        close = difflib.get_close_matches(
            str(error.value).strip().lower(), value_choices(error.field), n=1, cutoff=0.5
        )
        hint = f" (did you mean {error.field}={close[0]}?)" if close else ""
        raise ValueError(f"{option} {given[error.field]}: {text}{hint}")


# -- fingerprints --------------------------------------------------------------


def _hash_files(files: Iterable[Path], h) -> None:
    for f in sorted(files):
        h.update(str(f.name).encode())
        h.update(f.read_bytes())


def code_fingerprint(
    roots: Sequence[Path] | None = None, extra: Sequence[Path] | None = None
) -> str:
    """Hash of the code a report depends on: every ``*.py`` under ``roots`` plus ``extra`` files.

    Defaults: the installed ``fracgrasp`` package sources (every subpackage) and ``requirements.lock``.
    """
    h = hashlib.sha256()
    roots = list(roots) if roots is not None else [Path(__file__).resolve().parents[1]]
    for root in roots:
        _hash_files([p for p in Path(root).rglob("*.py") if "__pycache__" not in p.parts], h)
    extra = list(extra) if extra is not None else [paths.ROOT / "requirements.lock"]
    _hash_files([p for p in extra if p.is_file()], h)
    return h.hexdigest()


def job_fingerprint(job: ReportJob, template: Path, code: str) -> str:
    """Hash of a job's parameters, the template, the code hash and any rig log it reads."""
    h = hashlib.sha256()
    params = {k: v for k, v in job.parameters.items() if k not in _BOOKKEEPING}
    h.update(json.dumps(params, sort_keys=True, default=str).encode())
    h.update(Path(template).read_bytes())
    h.update(code.encode())
    log = params.get("friction_log")
    if isinstance(log, str) and log.strip():
        _hash_files(resolve_friction_log(log), h)
    return h.hexdigest()


# -- one job -------------------------------------------------------------------


def _file_record(path: Path) -> dict[str, object]:
    return {"bytes": path.stat().st_size, "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}


def outputs_intact(folder: Path, outputs: Mapping[str, Mapping[str, object]] | None) -> bool:
    """Whether every output listed in a ``run.json`` is still there, non-empty and unchanged.

    ``outputs`` maps a file name in ``folder`` to its ``bytes`` and ``sha256``
    as written when the report finished; a truncated or deleted file, or an
    old ``run.json`` without the list, is not intact (the report is redone).
    """
    if not isinstance(outputs, Mapping):
        return False
    try:
        return all(
            (folder / name).is_file()
            and (folder / name).stat().st_size > 0
            and _file_record(folder / name) == dict(want)
            for name, want in outputs.items()
        )
    except OSError:
        return False


def _previous_run(job: ReportJob, folder: Path, fingerprint: str, retry_failed: bool):
    """The recorded result when ``run.json`` says this exact job already ran (and its files are intact)."""
    try:
        prev = json.loads((folder / "run.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(prev, dict) or prev.get("fingerprint") != fingerprint:
        return None
    if prev.get("status") not in ("ok", "failed") or (
        prev["status"] == "failed" and not prev.get("error")
    ):
        return None  # a run.json this code did not write: run the report again
    if not outputs_intact(folder, prev.get("outputs")):
        return None
    if prev.get("status") != "ok" and retry_failed:
        return None
    return JobResult(
        job.name,
        prev["status"],
        prev.get("error"),
        prev.get("summary") or {},
        prev.get("report"),
        fingerprint,
        True,
        0.0,
        dict(job.label),
    )


def _run_report(job, out_dir: Path, folder: Path, template: Path, runner) -> tuple:
    """Execute the template into ``folder`` and export its HTML: (error or None, report, summary)."""
    nb_out = folder / f"{job.slug}.ipynb"
    html_out = folder / f"{job.slug}.html"
    summary_file = folder / "summary.json"
    params = {**job.parameters, "summary_path": str(summary_file.resolve()), "origin": job.origin}
    error = None
    try:
        notebooks.run_in_fresh_thread(
            lambda: runner(template, nb_out, params, timeout=CELL_TIMEOUT_S)
        )
    except Exception as exc:  # a failing report is a result, not a crash of the batch
        error = _in_words(exc, folder)
    report = None
    if nb_out.is_file():
        try:
            notebooks.notebook_to_html(nb_out, html_out)
            report = html_out.relative_to(out_dir).as_posix()
        except Exception as exc:  # the executed notebook is still there to read
            error = error or f"HTML export failed: {_in_words(exc, folder)}"
    summary: dict[str, object] = {}
    if summary_file.is_file():
        with contextlib.suppress(ValueError):
            summary = json.loads(summary_file.read_text())
    if error is None and summary.get("status") != "ok":
        error = str(summary.get("error") or "the report finished without writing its summary")
    if error is not None and summary.get("error"):
        error = str(summary["error"])  # the report's own words beat papermill's wrapper
    return error, report, summary


_WRITE_ERRORS = ("OSError", "PermissionError", "IsADirectoryError", "NotADirectoryError")


def _in_words(exc: BaseException, folder: Path) -> str:
    """An exception in words; one from writing a file (a full disk) names the report folder."""
    words = notebooks.error_in_words(exc)
    if isinstance(exc, OSError) or getattr(exc, "ename", None) in _WRITE_ERRORS:
        return f"cannot write the report folder {folder}: {words}"
    return words


def execute_job(
    job: ReportJob,
    out_dir: str | Path,
    template: str | Path,
    code: str,
    force: bool = False,
    retry_failed: bool = False,
    runner: Callable[..., object] | None = None,
) -> JobResult:
    """Run (or skip) one report; never raises for a failing report.

    Skips when ``out_dir/<slug>/run.json`` holds this job's fingerprint and the
    outputs it lists are intact (same size and SHA-256; and, for a failed run,
    unless ``retry_failed``).  ``run.json`` is written last, so an interrupted
    job is redone next time.  A report whose folder cannot be written (a
    permission, a full disk, a file where the folder should be) is a failed
    result naming the folder and the cause.  ``runner`` executes the template
    (default :func:`fracgrasp.reports.notebooks.run_in_warm_kernel`, a kernel this process
    keeps for its next report; :func:`fracgrasp.reports.notebooks.run_notebook`, a fresh
    kernel per report, has the same signature and gives the same report).
    """
    out_dir = Path(out_dir)
    folder = out_dir / job.slug
    start = time.perf_counter()
    try:
        fingerprint = job_fingerprint(job, Path(template), code)
    except OSError as exc:  # a rig log or the template went missing or unreadable
        error = f"cannot read the report's inputs: {type(exc).__name__}: {exc}"
        return JobResult(job.name, "failed", error, {}, None, "", False, 0.0, dict(job.label))
    try:
        if not force:
            prev = _previous_run(job, folder, fingerprint, retry_failed)
            if prev is not None:
                return prev
        folder.mkdir(parents=True, exist_ok=True)
        for stale in ("run.json", "summary.json", f"{job.slug}.html"):
            (folder / stale).unlink(missing_ok=True)
        error, report, summary = _run_report(
            job, out_dir, folder, Path(template), runner or notebooks.run_in_warm_kernel
        )
        names = (f"{job.slug}.ipynb", f"{job.slug}.html", "summary.json")
        outputs = {n: _file_record(folder / n) for n in names if (folder / n).is_file()}
    except OSError as exc:
        error = f"cannot write the report folder {folder}: {type(exc).__name__}: {exc}"
        return JobResult(
            job.name, "failed", error, {}, None, fingerprint, False, 0.0, dict(job.label)
        )
    seconds = time.perf_counter() - start
    result = JobResult(
        job.name,
        "ok" if error is None else "failed",
        error,
        summary,
        report,
        fingerprint,
        False,
        seconds,
        dict(job.label),
    )
    return _record_run(result, folder, outputs)


def _record_run(result: JobResult, folder: Path, outputs: Mapping[str, object]) -> JobResult:
    """Write ``run.json`` (last, atomically); a report that cannot record itself is failed."""
    record = {
        "name": result.name,
        "status": result.status,
        "error": result.error,
        "summary": result.summary,
        "report": result.report,
        "outputs": outputs,
        "fingerprint": result.fingerprint,
        "seconds": round(result.seconds, 3),
        "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "label": dict(result.label),
    }
    try:
        notebooks.write_atomic(
            folder / "run.json", json.dumps(notebooks.jsonable(record), indent=2, sort_keys=True)
        )
    except OSError as exc:  # the report is there, but without run.json it will be redone
        error = result.error or f"cannot write {folder / 'run.json'}: {type(exc).__name__}: {exc}"
        return dataclasses.replace(result, status="failed", error=error)
    return result


# -- many jobs -----------------------------------------------------------------


class BatchInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a batch: nothing new was started, the running reports were stopped.

    Its message is one line saying what finished; the index was written before it was
    raised, every row with its true status (``interrupted`` for the reports stopped or
    never started).  A ``KeyboardInterrupt``, so a caller that does not know it still stops.
    """


class _DeferredSigint:
    """Ignore SIGINT for a moment (in the main thread), so processes started now inherit that.

    Spawned processes (pool workers, Dask workers) then leave Ctrl-C to the batch, which stops
    them; a terminal sends SIGINT to the whole process group, and each would print a traceback.
    """

    def __enter__(self):
        self.saved = None
        if threading.current_thread() is threading.main_thread():
            self.saved = signal.signal(signal.SIGINT, signal.SIG_IGN)
        return self

    def __exit__(self, *exc) -> None:
        if self.saved is not None:
            signal.signal(signal.SIGINT, self.saved)


def _ignore_sigint() -> None:
    """A worker process's initializer: Ctrl-C is the batch's to handle, not the worker's."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _children() -> set[tuple[int, float]]:
    """(pid, start time) of every process below this one, to tell the batch's own apart."""
    import psutil  # type: ignore[import-untyped]

    seen = set()
    for child in psutil.Process().children(recursive=True):
        with contextlib.suppress(psutil.Error):
            seen.add((child.pid, child.create_time()))
    return seen


def _stop_children(before: set[tuple[int, float]], grace: float = 1.0) -> None:
    """Terminate the processes started since ``before`` (workers and their kernels), then kill."""
    import psutil

    procs = []
    for child in psutil.Process().children(recursive=True):
        with contextlib.suppress(psutil.Error):
            if (child.pid, child.create_time()) not in before:
                procs.append(child)
    for child in procs:
        with contextlib.suppress(psutil.Error):
            child.terminate()
    _, alive = psutil.wait_procs(procs, timeout=grace)
    for child in alive:
        with contextlib.suppress(psutil.Error):
            child.kill()
    psutil.wait_procs(alive, timeout=grace)


def _run_serial(calls, on_done):
    try:
        for i, args in enumerate(calls):
            on_done(i, execute_job(*args))
    finally:  # the kernel kept for the next report: this batch has none left
        notebooks.close_warm_kernels()


def _settle(fut):
    """A future's JobResult, or the exception that stopped it (a worker killed, a pool broken)."""
    try:
        return fut.result()
    except Exception as exc:
        return exc


def _run_local(calls, on_done, workers):
    """A process pool; when a worker process dies, the reports it took down are run again.

    A dead worker breaks the whole pool, so every unfinished report in it fails
    with ``BrokenProcessPool``.  Those are run once more, each in a pool of its
    own, so that only a report that kills its own worker is recorded as failed.
    """
    pending = dict(enumerate(calls))
    _run_pool(list(pending), pending, on_done, workers, retry_broken=True)
    for i in sorted(pending):
        _run_pool([i], pending, on_done, 1, retry_broken=False)


def _run_pool(group, pending, on_done, workers, retry_broken: bool) -> None:
    """Run ``pending[i]`` for ``i`` in ``group``; finished ones leave ``pending``.

    On Ctrl-C the queued reports are cancelled and the pool is left without waiting
    (the batch then stops its processes); ``with ProcessPoolExecutor`` would wait for
    every queued report to run first.
    """
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    # spawn: kernels and zmq sockets do not survive a fork well.
    context = mp.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(group)), mp_context=context, initializer=_ignore_sigint
    )
    futures = {}
    try:
        with _DeferredSigint():  # workers are spawned by submit: they inherit the ignored SIGINT
            futures = {pool.submit(execute_job, *pending[i]): i for i in group}
        for fut in as_completed(futures):
            i, res = futures[fut], _settle(fut)
            if isinstance(res, BrokenProcessPool) and retry_broken:
                continue  # the pool broke under it: run again, alone
            on_done(i, res)
            del pending[i]
    except KeyboardInterrupt:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


LOCAL_CLUSTER_CONFIG: Mapping[str, object] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
}
"""Dask settings of the ``LocalCluster`` a batch starts (a cluster given by its address keeps its own).

Each is bookkeeping for a dashboard, which a batch's cluster does not have (``dashboard_address=None``):
the workers' statistical profiler, sampling every worker thread's stack every 10 ms; the event loops'
health check, every 20 ms in the batch and every worker (the warning of a loop blocked for 3 s still
comes, within 1 s of it); and the resource monitor, every 500 ms.  Measured with
``benchmarks/bench_batch.py``: an idle 2-worker cluster takes about 4.5 s of CPU every 30 s with
Dask's defaults, 1.3 s with these, and the reports are the same."""


def _dask_client(scheduler, workers, processes, timeout):
    import dask
    from distributed import Client, LocalCluster

    if not scheduler:
        # its worker processes inherit the ignored SIGINT; the scheduler's HTTP port (no
        # dashboard here) moving aside for another cluster on this machine is not news;
        # the nannies hand the settings to their workers as they start them
        with _DeferredSigint(), warnings.catch_warnings(), dask.config.set(LOCAL_CLUSTER_CONFIG):
            warnings.filterwarnings("ignore", "Port .* is already in use", UserWarning)
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=processes,
                dashboard_address=None,
                silence_logs=logging.CRITICAL,  # worker heartbeats racing the shutdown are not news
            )
            return Client(cluster), cluster
    try:
        return Client(scheduler, timeout=timeout), None
    except (OSError, TimeoutError) as exc:
        raise BatchSetupError(
            f"cannot reach the Dask scheduler at {scheduler} within {timeout:g} s ({exc})"
        ) from None


def _run_dask(calls, on_done, workers, scheduler, processes, timeout=10.0):
    from distributed import as_completed

    client, cluster = _dask_client(scheduler, workers, processes, timeout)
    futures = []
    interrupted = False
    try:
        futures = [
            client.submit(execute_job, *args, key=f"report-{i}-{args[0].slug}", pure=False)
            for i, args in enumerate(calls)
        ]
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in as_completed(futures):
            on_done(index[fut.key], _settle(fut))
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        with _DeferredSigint():
            _close_dask(client, cluster, futures, interrupted)


def _close_dask(client, cluster, futures, interrupted: bool) -> None:
    """Close the client (and the LocalCluster); after Ctrl-C, cancel first and do not linger."""
    wait = 1.0 if interrupted else 30.0
    with contextlib.suppress(Exception):
        if interrupted and futures:
            client.cancel(futures, force=True)  # queued reports never start
    if not interrupted:  # the workers' kernels kept for a next report (a remote cluster's too)
        with contextlib.suppress(Exception):
            client.run(notebooks.close_warm_kernels)
    with contextlib.suppress(Exception):
        client.close(timeout=wait)
    if cluster is not None:
        with contextlib.suppress(Exception):
            cluster.close(timeout=wait)


def _job_errors(jobs: Sequence[ReportJob]):
    """``(position, CropParameterError)`` for every job whose parameters the report would refuse."""
    for i, job in enumerate(jobs):
        params = {k: v for k, v in job.parameters.items() if k not in REPORT_BOOKKEEPING}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the report shows them; here only errors count
            try:
                validate_parameters(params, origin=job.origin, checks=CROP_ROW_CHECKS)
            except CropParameterError as exc:
                yield i, exc


def check_jobs(jobs: Sequence[ReportJob]) -> dict[int, JobResult]:
    """Validate every job's parameters as the report would, without a kernel.

    Returns the failed ones (position in ``jobs`` -> failed :class:`JobResult`
    with the error in words), which a batch records without running them.
    """

    failed = {}
    for i, exc in _job_errors(jobs):
        job = jobs[i]
        error = f"{type(exc).__name__}: {exc}"
        failed[i] = JobResult(job.name, "failed", error, {}, None, "", False, 0.0, dict(job.label))
    return failed


def _crashed(job: ReportJob, exc: BaseException) -> JobResult:
    error = (
        f"the worker running this report stopped ({type(exc).__name__}: {exc}), also when "
        "run again on its own; nothing of it was kept, and a rerun redoes it"
    )
    return JobResult(job.name, "failed", error, {}, None, "", False, 0.0, dict(job.label))


def _check_names(jobs: Sequence[ReportJob]) -> None:
    seen: dict[str, str] = {}
    for job in jobs:
        key = job.slug.lower()
        if key in seen:
            raise BatchSetupError(
                f"jobs {seen[key]!r} and {job.name!r} would share the report folder {job.slug!r} "
                "(names are compared ignoring case and spacing)"
            )
        seen[key] = job.name


def _reporter(progress) -> Callable[[str], None]:
    if callable(progress):
        return progress
    if progress:
        return lambda s: print(s, flush=True)
    return lambda s: None


@dataclass(frozen=True)
class BatchOptions:
    """How a batch runs: where, on how many workers, what it reruns (:func:`run_batch`).

    Attributes
    ----------
    backend : {"dask", "local", "serial"}
        ``dask``: a ``LocalCluster`` of ``workers`` single-threaded workers, or the
        cluster at ``scheduler`` (``tcp://host:port``); ``local``: a process pool;
        ``serial``: in this process, one after another.
    workers : int
        Workers or processes, at least 1.
    scheduler : str, optional
        Address of a running Dask scheduler (``backend='dask'``).
    processes : bool
        Dask LocalCluster workers as processes, or as threads of this process (default).  A
        report runs in its kernel's process either way; a worker only drives that kernel
        (papermill) and writes the HTML, so a process of its own per worker mostly adds its
        imports and Dask's traffic: the 10-row batch at full size took about 30 % less CPU in
        threads (``benchmarks/bench_batch.py --ways warm,threads``), the same reports.
    template : path, optional
        The report notebook (default :data:`REPORT_TEMPLATE`).
    code : str, optional
        Code fingerprint; default :func:`code_fingerprint` of the package now.
    force, retry_failed : bool
        Re-run everything / re-run jobs that failed last time.
    progress : bool or callable
        Print a line per finished job (or pass each line to the callable).
    validate : bool
        Check every job's parameters first (:func:`check_jobs`): a bad row is
        recorded failed with its error, in seconds, without starting its kernel.
    connect_timeout : float
        Seconds to wait for ``scheduler`` before giving up.
    runner : callable, optional
        Executes the template (default :func:`fracgrasp.reports.notebooks.run_in_warm_kernel`:
        each worker keeps one kernel for report after report; ``run_notebook`` starts a fresh
        kernel for each).
    title : str
        The index page's title.
    plot : callable, optional
        ``plot(results) -> figure`` draws a summary figure at the end of the batch and returns
        its path relative to ``out``, shown under the index's title (a sweep's ``sweep.png``).

    Raises
    ------
    BatchSetupError
        (a ``ValueError``) for an unknown ``backend``, ``workers`` < 1 or a
        ``connect_timeout`` that is not a positive number of seconds.
    """

    backend: str = "dask"
    workers: int = 2
    scheduler: str | None = None
    processes: bool = False
    template: str | Path | None = None
    code: str | None = None
    force: bool = False
    retry_failed: bool = False
    progress: bool | Callable[[str], None] = True
    validate: bool = True
    connect_timeout: float = 10.0
    runner: Callable[..., object] | None = None
    title: str = "Crop reports"
    plot: Callable[[list[JobResult]], str | None] | None = None

    def __post_init__(self) -> None:
        if self.backend not in ("dask", "local", "serial"):
            raise BatchSetupError(
                f"backend must be 'dask', 'local' or 'serial', got {self.backend!r}"
            )
        if not isinstance(self.workers, int) or isinstance(self.workers, bool) or self.workers < 1:
            raise BatchSetupError(
                f"--workers must be a whole number of at least 1, got {self.workers!r}"
            )
        t = self.connect_timeout
        if isinstance(t, bool) or not isinstance(t, int | float) or not t > 0:
            raise BatchSetupError(
                f"connect_timeout must be a positive number of seconds, got {t!r}"
            )


def run_batch(
    jobs: Sequence[ReportJob], out: str | Path, options: BatchOptions | None = None
) -> list[JobResult]:
    """Run every job through the report template in parallel and keep the index.

    Parameters
    ----------
    jobs : sequence of ReportJob
        Names must be unique, ignoring case (they name folders).
    out : path
        Batch folder; one sub-folder per job, ``index.csv`` and ``index.html``.
    options : BatchOptions, optional
        Backend, workers, reruns, progress (default ``BatchOptions()``: Dask, 2 workers).

    Returns
    -------
    list of JobResult, in the order of ``jobs``.

    The books: the index is written as soon as the batch holds the folder (every job
    ``pending``, or ``failed`` when refused up front), then after every finished job, so
    a killed batch leaves an index of what it did.  Rows of earlier batches into the same
    folder that this one does not run are kept (with their reports) where they were.
    Ctrl-C (on any backend) starts nothing new, stops the running reports and their
    kernels, writes the index with the true status of each row, and raises
    :class:`BatchInterrupted`.

    Raises
    ------
    BatchSetupError
        Before any report runs: an ``out`` that cannot be written, two jobs sharing a
        folder, another live batch on ``out``
        (:class:`fracgrasp.reports.index.BatchLockedError`), or an unreachable ``scheduler``.
    IndexWriteError
        When the last index cannot be written (a full disk); the reports are kept, and the
        index on disk is the last whole one.
    BatchInterrupted
        After Ctrl-C, once the index says what finished.
    """
    opts = BatchOptions() if options is None else options
    _check_names(jobs)
    out = usable_out(Path(out))
    with batch_lock(out):  # the write test is done once the lock is held
        return _run_locked(jobs, out, opts)


class _Books:
    """The index of a batch folder while a batch runs: earlier rows and this batch's, in order."""

    def __init__(self, out: Path, jobs: Sequence[ReportJob], title: str):
        self.out, self.jobs, self.title = out, jobs, title
        self.figure: str | None = None
        mine = {j.slug.lower(): k for k, j in enumerate(jobs)}
        self.layout: list[int | JobResult | OpenRow] = []  # a job's position, or an earlier row
        for row in _earlier_rows(out):
            k = mine.get(report_slug(row["crop"]).lower())
            if k is None:
                self.layout.append(_earlier_row(out, row))
            elif k not in self.layout:
                self.layout.append(k)
        self.layout += [k for k in range(len(jobs)) if k not in self.layout]

    def write(self, results: Sequence[JobResult | OpenRow | None]) -> None:
        """Write the index (``None``: pending); raises ``OSError`` and leaves the old pair then."""
        entries = [
            (results[e] or OpenRow(self.jobs[e].name, "pending", label=dict(self.jobs[e].label)))
            if isinstance(e, int)
            else e
            for e in self.layout
        ]
        index.write_index(entries, self.out, title=self.title, figure=self.figure)


def _earlier_rows(out: Path) -> list[dict[str, str]]:
    """The rows of the folder's index before this batch (none when it has none, or a broken one)."""
    try:
        rows = index.read_index(out)
    except (OSError, ValueError, csv.Error):
        return []
    return [r for r in rows if r.get("crop")]


def _earlier_row(out: Path, row: Mapping[str, str]) -> JobResult | OpenRow:
    """An earlier batch's row, from its report's ``run.json`` when its outputs are intact."""
    name = row["crop"]
    folder = out / report_slug(name)
    label = {
        k: parse_value(v)
        for k, v in row.items()
        if k not in index.INDEX_COLUMNS and k != "top_inputs" and v
    }
    try:
        rec = json.loads((folder / "run.json").read_text())
    except (OSError, ValueError):
        rec = None
    if (
        isinstance(rec, dict)
        and rec.get("name") == name
        and (rec.get("status") == "ok" or (rec.get("status") == "failed" and rec.get("error")))
        and outputs_intact(folder, rec.get("outputs"))
    ):
        return JobResult(
            name,
            rec["status"],
            rec.get("error"),
            rec.get("summary") or {},
            rec.get("report"),
            str(rec.get("fingerprint") or ""),
            True,
            0.0,
            rec.get("label") or label,
        )
    if row.get("status") == "failed" and row.get("error") and not row.get("report"):
        return JobResult(name, "failed", row["error"], {}, None, "", True, 0.0, label)
    note = (
        "an earlier batch stopped before this report finished, and no batch ran it since"
        if row.get("status") in index.OPEN_STATUSES
        else f"its report in {folder} is missing or damaged; a batch with this crop redoes it"
    )
    return OpenRow(name, "interrupted", note, label)


def _run_locked(jobs, out: Path, opts: BatchOptions) -> list[JobResult]:
    say = _reporter(opts.progress)
    backend, workers, scheduler = opts.backend, opts.workers, opts.scheduler
    template = Path(opts.template) if opts.template is not None else REPORT_TEMPLATE
    results: list[JobResult | OpenRow | None] = [None] * len(jobs)
    books = _Books(out, jobs, opts.title)
    before = _children()
    calls: list[tuple] = []
    todo: list[int] = []
    try:
        code = opts.code if opts.code is not None else code_fingerprint()
        for i, res in (check_jobs(jobs) if opts.validate else {}).items():
            results[i] = res
        _index_or_say(say, books, results)  # the books open with every row
        todo = [i for i, r in enumerate(results) if r is None]
        calls = [
            (jobs[i], str(out), str(template), code, opts.force, opts.retry_failed, opts.runner)
            for i in todo
        ]
        start = time.perf_counter()
        where = {
            "dask": scheduler or f"{workers} local worker(s)",
            "local": f"{workers} process(es)",
        }
        say(f"{len(jobs)} report(s) -> {out} via {backend} ({where.get(backend, 'this process')})")
        refused = [r for r in results if isinstance(r, JobResult)]
        for n, bad in enumerate(refused, start=1):
            say(f"[{n}/{len(jobs)}] {bad.name}: failed before running: {bad.error}")

        def on_done(k: int, res: JobResult | BaseException) -> None:
            i = todo[k]
            done = res if isinstance(res, JobResult) else _crashed(jobs[i], res)
            results[i] = done
            _say_done(say, results, done, len(jobs))
            _index_or_say(say, books, results)

        if not calls:
            pass  # every row was refused: no cluster to start
        elif backend == "serial":
            _run_serial(calls, on_done)
        elif backend == "local":
            _run_local(calls, on_done, workers)
        else:
            _run_dask(calls, on_done, workers, scheduler, opts.processes, opts.connect_timeout)
    except KeyboardInterrupt:
        with _DeferredSigint():  # a second Ctrl-C does not cut the books short
            raise _interrupted(jobs, results, books, before, calls) from None
    final = [r for r in results if isinstance(r, JobResult)]
    if opts.plot is not None:
        books.figure = opts.plot(final)
    try:
        books.write(results)
    except OSError as exc:
        raise IndexWriteError(
            f"cannot write the index in {out} ({exc.strerror or exc}); the reports are "
            "kept, and index.csv and index.html are the last whole pair written; "
            "free space and run the batch again (finished reports are not redone)"
        ) from None
    failed = [r.name for r in final if r.status != "ok"]
    ran = sum(not r.skipped for r in final)
    say(
        f"done in {time.perf_counter() - start:.1f} s: {ran} run, {len(final) - ran} unchanged, "
        f"{len(failed)} failed{' (' + ', '.join(failed) + ')' if failed else ''}; "
        f"index: {out / 'index.html'}"
    )
    return final


def _interrupted(jobs, results, books: _Books, before, calls) -> BatchInterrupted:
    """After Ctrl-C: stop the batch's processes, settle every row truly, write the index."""
    _stop_children(before)
    by_job = {args[0].name: args for args in calls}
    stopped = 0
    for i, job in enumerate(jobs):
        if results[i] is not None:
            continue
        args = by_job.get(job.name)
        finished = None
        if args is not None:  # it may have finished (run.json written) as Ctrl-C came
            with contextlib.suppress(OSError):
                fingerprint = job_fingerprint(job, Path(args[2]), args[3])
                finished = _previous_run(job, Path(args[1]) / job.slug, fingerprint, False)
        if finished is not None:
            results[i] = finished
            continue
        stopped += 1
        results[i] = OpenRow(
            job.name,
            "interrupted",
            "the batch was stopped (Ctrl-C) before this report finished; a rerun does it",
            dict(job.label),
        )
    done = len(jobs) - stopped
    try:
        books.write(results)
        where = f"the index in {books.out} says which"
    except OSError as exc:
        where = f"the index in {books.out} could not be updated ({exc.strerror or exc})"
    return BatchInterrupted(
        f"interrupted (Ctrl-C): {done} of {len(jobs)} report(s) finished, {stopped} stopped or "
        f"not started; {where}; a rerun does only what is missing"
    )


def _say_done(say, results, res: JobResult, total: int) -> None:
    n = sum(r is not None for r in results)
    q = (res.summary.get("results") or {}).get("Q")
    what = "skipped (unchanged)" if res.skipped else f"{res.seconds:.1f} s"
    detail = f"Q={q:.3g}" if isinstance(q, (int, float)) else ""
    if res.status != "ok":
        detail = res.error or ""
    say(f"[{n}/{total}] {res.name}: {res.status} {detail} ({what})")


def _index_or_say(say, books: _Books, results) -> None:
    """Rewrite the index; a failure to write it (a full disk) is said, not fatal."""
    try:
        books.write(results)
    except OSError as exc:
        say(
            f"could not update the index in {books.out} ({exc.strerror or exc}); "
            "it is written again after the next report"
        )


# -- sweeps --------------------------------------------------------------------
