"""Running notebooks without a person: papermill, ``make reproduce``, and offline HTML reports.

:func:`run_notebook` is the one place a notebook is executed by papermill;
:func:`reproduce` runs every numbered notebook in reading order;
:func:`notebook_to_html` turns an executed notebook into one self-contained
HTML file.  The report template's side of a batch lives here too: it records
its stages and writes its summary with :func:`report_stage` and
:func:`write_summary` (:mod:`fracgrasp.reports.batch` reads what they wrote).
"""

from __future__ import annotations

import ast
import asyncio
import atexit
import contextlib
import functools
import gc
import html
import json
import math
import os
import queue
import re
import sys
import threading
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..core import paths

__all__ = [
    "numbered_notebooks",
    "run_notebook",
    "run_in_warm_kernel",
    "WarmKernel",
    "WarmKernelError",
    "WARM_KERNEL_RUNS",
    "close_warm_kernels",
    "quiet_kernel_manager",
    "save_kernel_state",
    "restore_kernel_state",
    "template_imports",
    "notebooks_imports",
    "HEADLESS_PARAMETERS",
    "live_widgets",
    "KERNEL_START_FAILURE",
    "KERNEL_START_RETRIES",
    "KERNEL_ARGUMENTS",
    "reproduce",
    "ReproduceFailed",
    "failure_in_words",
    "run_order",
    "EXPECTED_SECONDS",
    "notebook_to_html",
    "run_in_fresh_thread",
    "error_in_words",
    "write_atomic",
    "write_temp",
    "jsonable",
    "write_summary",
    "report_stage",
]


def numbered_notebooks() -> list[Path]:
    """The notebooks ``NN_name.ipynb`` in :data:`fracgrasp.core.paths.NOTEBOOKS`, in reading order."""
    return sorted(p for p in paths.NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))


def run_notebook(
    notebook: Path,
    output: Path,
    parameters: Mapping[str, object] | None = None,
    *,
    progress: bool = False,
    timeout: float | None = None,
) -> Path:
    """Execute ``notebook`` with papermill into ``output``, injecting ``parameters``.

    The kernel runs with the notebooks folder as working directory, although
    notebooks never rely on it (every path comes from :mod:`fracgrasp.core.paths`).
    ``timeout`` (s) bounds each cell, so a hung report fails instead of
    holding a batch worker forever.  Nobody watches this run: a notebook whose
    ``parameters`` cell declares a name of :data:`HEADLESS_PARAMETERS` gets
    that value unless ``parameters`` gives another (``08_explore`` then draws
    its figure once and builds no widget, see :func:`live_widgets`).  A kernel
    that dies before it answers (:data:`KERNEL_START_FAILURE`) is replaced up
    to :data:`KERNEL_START_RETRIES` times: no cell ran.
    """
    import papermill as pm

    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    given = _given_parameters(notebook, parameters)
    starts = 0
    while True:
        try:
            pm.execute_notebook(
                str(notebook),
                str(output),
                parameters=given,
                kernel_name="python3",
                cwd=str(paths.NOTEBOOKS),
                progress_bar=progress,
                execution_timeout=timeout,
                extra_arguments=list(KERNEL_ARGUMENTS),
                kernel_manager_class=quiet_kernel_manager(),
            )
            return output
        except RuntimeError as exc:  # no cell ran: always safe to start another kernel
            if KERNEL_START_FAILURE not in str(exc) or starts == KERNEL_START_RETRIES:
                raise
            starts += 1
            print(f"{Path(notebook).name}: its kernel did not start ({exc}); starting another")


def _given_parameters(notebook: Path, parameters: Mapping[str, object] | None) -> dict:
    """``parameters`` over :data:`HEADLESS_PARAMETERS` (those the notebook declares)."""
    declared = _declared_parameters(notebook)
    given = {k: v for k, v in HEADLESS_PARAMETERS.items() if k in declared}
    given.update(parameters or {})
    return given


HEADLESS_PARAMETERS: Mapping[str, object] = {"interactive": False}
"""The parameters :func:`run_notebook` gives every notebook that declares them: nobody looks at a
papermill run, so no live widgets (:func:`live_widgets`)."""


def _declared_parameters(notebook: Path) -> set[str]:
    """The names assigned in the notebook's ``parameters`` cell (none if it cannot be read)."""
    import papermill as pm

    try:
        return set(pm.inspect_notebook(str(notebook)))
    except (OSError, ValueError):
        return set()


def live_widgets(interactive: bool | None = None) -> bool:
    """Whether a notebook builds live ipywidgets (``True``) or draws static figures (``False``).

    ``interactive`` decides when given: it is the notebook's parameter, which
    :func:`run_notebook` sets to ``False`` (:data:`HEADLESS_PARAMETERS`).  ``None`` asks whether
    someone can move a slider: a Jupyter server (JupyterLab, Notebook) starts a notebook's kernel
    with ``JPY_SESSION_NAME`` set to the notebook's path, which papermill, nbmake and nbconvert
    never set.

    Without a browser a live widget is worse than useless.  The executed notebook, and the docs
    page made from it, show ``VBox(children=(FloatSlider(...`` and ``Output()``, the figure being
    hidden in the Output widget's state.  And nbclient stands in for the browser: its copy of the
    Output widget sends every output it captures back to the kernel as a ``comm_msg`` on the shell
    socket, while the cell's wait for its ``execute_reply`` polls that same socket
    (jupyter/nbclient#312).  jupyter_client sends through a synchronous shadow of the asyncio
    socket, so pyzmq's asyncio layer is not told; when the reply has just arrived, the send takes
    its wake-up and the wait ends only at the cell's time limit, or never without one.  Measured
    here: 2 of 130 headless runs of ``08_explore`` sat out a 30 s limit in a widget cell (then
    found the reply and went on), and 20 of 602 cells printing into an Output widget sat out a
    5 s limit, against 0 of 602 when the same message went through the asyncio socket and 0 of
    602 with sliders but no Output widget.  With no live widget the client sends nothing.

    >>> live_widgets(True), live_widgets(False)
    (True, False)
    """
    if interactive is not None:
        return bool(interactive)
    return bool(os.environ.get("JPY_SESSION_NAME"))


KERNEL_START_FAILURE = "Kernel died before replying to kernel_info"
"""jupyter_client's words for a kernel that died while starting.  With kernels starting at once
(``make reproduce`` starts four), two can be handed the same free TCP port and one dies with
"Address already in use" (seen once, on 09_physics_check); another kernel then starts fine."""

KERNEL_START_RETRIES = 2
"""Kernels :func:`run_notebook` starts again after :data:`KERNEL_START_FAILURE`."""


REPRODUCE_CELL_TIMEOUT_S = 900.0
"""Per-cell limit (s) in ``make reproduce``: the longest full-size cell takes
about 2 min on a busy 2-core machine, so 900 s only ends a hang, which then
fails the notebook, named in the error, instead of holding ``make reproduce``."""

REPRODUCE_WARM = True
"""Whether :func:`reproduce` runs its notebooks in warm kernels (one a worker) by default.

``benchmarks/bench_reproduce.py`` runs the 11 notebooks fresh and one after another in one warm
kernel and compares every text output and figure's pixels: all the same, quick and full size,
for about 4 s of CPU less a notebook (the kernel's start and the stack's imports)."""


KERNEL_ARGUMENTS: tuple[str, ...] = ("--IPKernelApp.log_level=ERROR", "--matplotlib=inline")
"""Command-line options for papermill's kernels.

``--matplotlib=inline`` draws figures into the executed notebook (and so into
the HTML report) even when the caller's environment sets ``MPLBACKEND=Agg``,
which a kernel would otherwise inherit and draw nothing with.

ipykernel logs a warning on every start that its TCP channel is unencrypted
(the kernel runs on the machine that runs the notebook, a Dask worker included,
and listens on localhost), which in a batch is one identical warning per
report.  Only the kernel application's own log is raised to ERROR: an error in
a report cell still fails the run (papermill raises it, and the executed
notebook and ``run.json`` hold it), and kernel errors are still printed.
(jupyter_client's own manager interrupts a kernel before shutting it down, and a
kernel still in its last handler then logged "KeyboardInterrupt caught in
kernel." at ERROR; :func:`quiet_kernel_manager` shuts kernels down without the
interrupt.)
"""


EXPECTED_SECONDS: Mapping[str, float] = {
    "09_physics_check": 166.0,
    "10_scene_planning": 36.5,
    "07_crop_report": 29.0,
    "06_failure_experiment": 26.1,
}
"""Seconds the longest notebooks took in ``make reproduce`` (fresh clone of c049615, two at a
time beside the crop batch, load ~1-2), used only to start them first when no run of this
checkout has been recorded yet (:func:`run_order`).  Only the order depends on it, never what runs."""

DURATIONS_FILE = "durations.json"
"""Per-notebook seconds of the last :func:`reproduce`, in its output folder."""


def run_order(nbs: list[Path], out_dir: Path) -> list[Path]:
    """The notebooks longest first, so that running several at once ends as early as it can.

    A notebook's expected time is the one recorded by the last :func:`reproduce` into
    ``out_dir/durations.json``, else :data:`EXPECTED_SECONDS`, else 0 (reading order among those).
    With two workers the longest notebook (09) then runs beside all the others instead of
    starting last.
    """
    expected = dict(EXPECTED_SECONDS)
    with contextlib.suppress(OSError, ValueError):
        recorded = json.loads((Path(out_dir) / DURATIONS_FILE).read_text())
        expected.update({k: float(v) for k, v in recorded.items() if isinstance(v, (int, float))})
    # sorted is stable: ties keep reading order
    return sorted(nbs, key=lambda nb: -expected.get(nb.stem, 0.0))


class ReproduceFailed(RuntimeError):
    """Some notebooks of :func:`reproduce` failed; the message names each, with its error in one line.

    Each failure was printed once as it happened (by :func:`reproduce`); this is the summary.
    """


def reproduce(
    out_dir: Path | None = None,
    workers: int = 1,
    warm: bool | None = None,
    notebooks: Sequence[Path] | None = None,
    cell_timeout: float = REPRODUCE_CELL_TIMEOUT_S,
) -> list[Path]:
    """Run every numbered notebook; executed copies go to ``build/notebooks``.

    The notebooks are independent (each reproduces its own figures from the
    package), so ``workers`` > 1 runs that many at once, each worker in its own
    process, longest first (:func:`run_order`); serially they run in
    reading order.  Either way every notebook runs, a line is printed as each
    starts and ends, and a failing one is printed once, as it fails, with its
    cell, its error and the line that raised it (:func:`failure_in_words`); then
    :class:`ReproduceFailed` names them all.  The seconds each notebook took go
    to ``durations.json`` beside the executed copies.

    ``warm``: each worker runs its notebooks one after another in one :class:`WarmKernel`
    (:func:`run_in_warm_kernel`), which has imported every notebook's modules
    (:func:`notebooks_imports`) and is put back before each as a fresh kernel would be;
    a notebook that fails drops the kernel (the next gets a new one).  Else each notebook
    gets a fresh kernel (:func:`run_notebook`).  None: :data:`REPRODUCE_WARM`.

    ``notebooks``: these instead of every numbered notebook (``make docs`` runs those whose
    executed copy is out of date, ``docs/run_notebooks.py``).  ``cell_timeout`` (s) bounds
    each cell (:data:`REPRODUCE_CELL_TIMEOUT_S` at full size).
    """
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    out_dir = Path(out_dir) if out_dir is not None else paths.BUILD / "notebooks"
    nbs = numbered_notebooks() if notebooks is None else [Path(nb) for nb in notebooks]
    if warm is None:
        warm = REPRODUCE_WARM
    imports = notebooks_imports(nbs) if warm else None
    if workers == 1:
        runs = {nb: _reproduce_one(nb, out_dir, imports, cell_timeout) for nb in nbs}
        close_warm_kernels()
    else:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {
                nb: pool.submit(_reproduce_one, nb, out_dir, imports, cell_timeout)
                for nb in run_order(nbs, out_dir)
            }
            runs = {nb: futures[nb].result() for nb in nbs}
    _record_durations(out_dir, {nb.stem: t for nb, (t, err) in runs.items() if err is None})
    failed = [f"{nb.name}: {err}" for nb, (_, err) in runs.items() if err is not None]
    if failed:
        raise ReproduceFailed(
            f"{len(failed)} of {len(nbs)} notebooks failed:\n  " + "\n  ".join(failed)
        )
    return _figures_done(nbs, out_dir)


def _record_durations(out_dir: Path, seconds: Mapping[str, float]) -> None:
    """Merge this run's per-notebook seconds into ``out_dir/durations.json`` (failed ones keep theirs)."""
    path = Path(out_dir) / DURATIONS_FILE
    old: dict[str, float] = {}
    with contextlib.suppress(OSError, ValueError):
        old = json.loads(path.read_text())
    out_dir.mkdir(parents=True, exist_ok=True)
    write_atomic(
        path, json.dumps({**old, **{k: round(v, 1) for k, v in seconds.items()}}, indent=1)
    )


def _figures_done(nbs: list[Path], out_dir: Path) -> list[Path]:
    print(f"figures in {paths.FIGURES}")
    return [out_dir / nb.name for nb in nbs]


def _reproduce_one(
    nb: Path, out_dir: Path, imports: str | None, cell_timeout: float
) -> tuple[float, str | None]:
    """One notebook of :func:`reproduce`: ``(seconds, None)``, or ``(seconds, the error in one
    line)`` after printing that line once.  ``imports``: in this process's warm kernel for them
    (:func:`run_in_warm_kernel`), else (None) in a fresh kernel."""
    start = time.perf_counter()
    print(f"running {nb.name} ...", flush=True)
    try:
        if imports is None:
            run_notebook(nb, out_dir / nb.name, timeout=cell_timeout)
        else:
            _close_kernels_at_worker_exit()
            run_in_warm_kernel(nb, out_dir / nb.name, timeout=cell_timeout, imports=imports)
    except Exception as exc:  # papermill raises PapermillExecutionError with the cell
        took = time.perf_counter() - start
        error = failure_in_words(exc)
        print(f"FAILED {nb.name} after {took:.1f} s: {error}", file=sys.stderr, flush=True)
        return took, error
    took = time.perf_counter() - start
    print(f"  {nb.name} done in {took:.1f} s -> {out_dir / nb.name}", flush=True)
    return took, None


_FINALIZER: list = []


def _close_kernels_at_worker_exit() -> None:
    """Close this process's warm kernels as it exits, also in a pool's worker (whose exit runs
    multiprocessing's finalizers but not :mod:`atexit`)."""
    if not _FINALIZER:
        import multiprocessing.util

        _FINALIZER.append(multiprocessing.util.Finalize(None, close_warm_kernels, exitpriority=10))


_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_RAISED = re.compile(r"\s*-+>\s*\d+\s(.*)")


def failure_in_words(exc: BaseException) -> str:
    """A failed notebook in one line: for a failed cell, ``"<Error> in cell [n]: <message> (at:
    <the source line that raised>)"`` (IPython marks that line with an arrow, ``----> 3``, in the
    cell's traceback, so a bare ``assert`` still says what failed); else :func:`error_in_words`.

    Examples
    --------
    >>> failure_in_words(ValueError("no crop"))
    'ValueError: no crop'
    """
    ename = getattr(exc, "ename", None)
    if not ename:
        return error_in_words(exc)
    lines = [_ANSI.sub("", t) for t in getattr(exc, "traceback", None) or []]
    # IPython pads the arrow to the line number's width: "----> 3", "---> 28", "--> 100"
    marked = [m.group(1) for t in lines for ln in t.splitlines() if (m := _RAISED.match(ln))]
    source = marked[-1].strip() if marked else ""
    where = getattr(exc, "exec_count", None)
    message = str(getattr(exc, "evalue", "") or "").strip()
    text = f"{ename}" + (f" in cell [{where}]" if where else "")
    if message and source:
        return f"{text}: {message} (at: {source})"
    return f"{text}: {message or source or 'no message'}"


# -- kernels -------------------------------------------------------------------


@functools.cache
def quiet_kernel_manager() -> type:
    """jupyter_client's ``AsyncKernelManager``, except that it shuts a kernel down without SIGINT.

    jupyter_client interrupts a kernel before every shutdown request (to stop a cell that still
    runs).  An idle ipykernel ignores SIGINT, but one still inside a message handler (it has sent
    its reply to the last request and not yet put back its SIG_IGN, ipykernel's
    ``post_handler_hook``) takes it as a ``KeyboardInterrupt`` and logs ``[IPKernelApp] ERROR |
    KeyboardInterrupt caught in kernel.``: seen now and then as a notebook of ``make reproduce``
    or a batch report ends on a loaded machine.  Papermill shuts a kernel down after its last
    reply, so this manager only asks it to stop over the control channel, waits
    ``shutdown_wait_time`` (5 s) and then terminates and kills it as jupyter_client does; a
    kernel stuck in a cell (over its time limit) is thus ended by SIGTERM and SIGKILL.  It
    also keeps the clients it hands out (``handed_out``), so that :class:`WarmKernel` closes
    those of a notebook run while the kernel stays.
    """
    from jupyter_client.manager import AsyncKernelManager

    class QuietShutdownKernelManager(AsyncKernelManager):
        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.handed_out: list = []

        def client(self, **kwargs):
            kc = super().client(**kwargs)
            self.handed_out.append(kc)
            return kc

        async def shutdown_kernel(  # type: ignore[override]
            self, now: bool = False, restart: bool = False
        ) -> None:
            if not self.owns_kernel:
                return
            self.shutting_down = True
            self.stop_restarter()
            if self.has_kernel and not now:
                await self.request_shutdown(restart=restart)
            if self.has_kernel:
                await self.finish_shutdown(waittime=0.0 if now else None, restart=restart)
            await self.cleanup_resources(restart=restart)

    return QuietShutdownKernelManager


WARM_KERNEL_RUNS = 25
"""Notebooks one :class:`WarmKernel` runs before a fresh kernel replaces it (what a long batch
can leave behind in one process stays bounded)."""

_KERNEL_STATE: dict[str, Any] = {}


def save_kernel_state() -> None:
    """Inside a warm kernel, once its imports are done: remember what a notebook may change.

    :class:`WarmKernel` runs this function's source in the kernel (a module of its own, so that
    nothing of ``fracgrasp`` is imported for it) once the kernel has imported the template's
    modules; :func:`restore_kernel_state` puts it back before every notebook: the working folder,
    the environment, ``sys.path``, the warning filters, IPython's traceback mode,
    matplotlib's rcParams and numpy's error and print options.
    """
    import copy

    from IPython import get_ipython

    shell = get_ipython()
    state: dict[str, Any] = {
        "cwd": os.getcwd(),
        "environ": dict(os.environ),
        "path": list(sys.path),
        "filters": list(warnings.filters),
        "xmode": shell.InteractiveTB.mode if shell is not None else None,
        # __spec__, __loader__, ... of __main__: a reset drops them, spawn's pools need __spec__
        "dunders": {
            k: v
            for k, v in (shell.user_ns.items() if shell is not None else ())
            if len(k) > 4 and k[:2] == k[-2:] == "__"
        },
    }
    if "matplotlib" in sys.modules:
        import matplotlib

        state["rc"] = copy.deepcopy(
            {k: v for k, v in matplotlib.rcParams.items() if k != "backend"}
        )
    if "numpy" in sys.modules:
        import numpy as np

        state["numpy_err"], state["numpy_print"] = np.geterr(), np.get_printoptions()
    _KERNEL_STATE.clear()
    _KERNEL_STATE.update(state)


def restore_kernel_state() -> None:
    """Inside a warm kernel, before a notebook: the state :func:`save_kernel_state` saw, a new session.

    IPython's namespace, output cache and history are emptied and its execution count starts
    at 1 again (``InteractiveShell.reset(new_session=True)``), every figure is closed, and each
    item :func:`save_kernel_state` remembered is put back.  ``warnings.resetwarnings`` also
    makes Python forget which warnings it has shown once (each module's registry), so a
    notebook shows the same warnings as in a fresh kernel.  ``__main__``'s dunder names that the
    reset drops (``__spec__``, which multiprocessing's spawn reads, ``__loader__``, ...) are put
    back.  numpy's global ``RandomState``
    (``np.random.seed``) and Python's ``random`` are seeded again from the operating system,
    as in a new process: a seed one notebook set does not reach the next.  Imported modules
    stay imported.
    """
    import copy

    from IPython import get_ipython

    state = _KERNEL_STATE
    if not state:
        raise RuntimeError("restore_kernel_state() before save_kernel_state() in this kernel")
    shell = get_ipython()
    if shell is not None:
        shell.reset(new_session=True)
        for name, value in state["dunders"].items():
            shell.user_ns.setdefault(name, value)
        if state["xmode"]:
            shell.InteractiveTB.set_mode(state["xmode"])
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        plt.close("all")
    if "rc" in state:
        import matplotlib

        matplotlib.rcParams.update(copy.deepcopy(state["rc"]))
    warnings.resetwarnings()
    warnings.filters[:] = state["filters"]  # type: ignore[index]
    once = getattr(warnings, "onceregistry", None)
    if isinstance(once, dict):
        once.clear()
    if "numpy_err" in state:
        import numpy as np

        np.seterr(**state["numpy_err"])
        np.set_printoptions(**state["numpy_print"])
        np.random.seed()  # noqa: NPY002 (the legacy global RandomState: fresh entropy, as a new process)
    if "random" in sys.modules:
        import random

        random.seed()
    os.chdir(str(state["cwd"]))
    environ: dict = state["environ"]
    for name in set(os.environ) - set(environ):
        del os.environ[name]
    for name, value in environ.items():
        if os.environ.get(name) != value:
            os.environ[name] = value
    sys.path[:] = state["path"]
    gc.collect()


def template_imports(notebook: Path) -> str:
    """The import statements at the top level of the notebook's code cells, one a line, in order.

    A :class:`WarmKernel` runs them before it saves its state (:func:`save_kernel_state`), so
    that the state it puts back before each notebook is the one after those imports.
    """
    import nbformat

    nb = nbformat.read(str(notebook), as_version=4)
    lines: dict[str, None] = {}
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        try:
            tree = ast.parse(cell.source)
        except SyntaxError:  # IPython syntax (magics): not Python
            continue
        for node in tree.body:
            if isinstance(node, ast.Import | ast.ImportFrom):
                lines[ast.unparse(node)] = None
    return "\n".join(lines)


def notebooks_imports(notebooks: list[Path]) -> str:
    """The top-level imports of all ``notebooks`` (:func:`template_imports`), each once, in order."""
    lines: dict[str, None] = {}
    for nb in notebooks:
        lines.update(dict.fromkeys(template_imports(nb).splitlines()))
    return "\n".join(line for line in lines if line)


_KERNEL_MODULE = "fracgrasp_warm_kernel"
"""The module a warm kernel holds :func:`save_kernel_state` and :func:`restore_kernel_state` in."""

_RESTORE = f"__import__('sys').modules[{_KERNEL_MODULE!r}].restore_kernel_state()"


def _kernel_functions() -> str:
    """Code that gives a kernel :func:`save_kernel_state` and :func:`restore_kernel_state`.

    Their source, run in a module of their own: preparing a kernel imports nothing that the
    template does not (importing ``fracgrasp`` would import numpy, scipy and their warning
    filters into a kernel whose notebook never asked for them).
    """
    import inspect

    source = "\n".join(
        [
            "import gc, os, sys, warnings",
            "_KERNEL_STATE = {}",
            inspect.getsource(save_kernel_state),
            inspect.getsource(restore_kernel_state),
        ]
    )
    return "\n".join(
        [
            "import sys as _sys, types as _types",
            f"_module = _types.ModuleType({_KERNEL_MODULE!r})",
            f"exec({source!r}, _module.__dict__)",
            "_sys.modules[_module.__name__] = _module",
            "_module.save_kernel_state()",
            # what the imports made lives as long as the kernel: the cyclic collector need not
            # walk it in every collection of every notebook (reference counting still frees it);
            # a crop report's collections then take about half the CPU (~0.14 s less a report)
            "import gc as _gc",
            "_gc.collect()",
            "_gc.freeze()",
        ]
    )


class WarmKernelError(RuntimeError):
    """A warm kernel could not be started or prepared: the notebook runs in a fresh kernel instead.

    ``lasting``: the template itself is the reason (its imports print or fail), so this process
    runs it in fresh kernels from then on; else only this kernel's start failed.
    """

    def __init__(self, message: str, lasting: bool = True):
        super().__init__(message)
        self.lasting = lasting


class WarmKernel:
    """One IPython kernel that runs a template notebook again and again, each run as in a fresh kernel.

    A batch runs the same report template once per crop.  In a fresh kernel each run pays for
    the kernel's start, the template's imports and every first call (numba's cached loops,
    fonts, robot models): about 5 s of CPU of a crop report here, more than the figures and
    the HTML together.  A warm kernel pays for them once: it is started with the options of
    :func:`run_notebook` (:data:`KERNEL_ARGUMENTS`, working folder
    :data:`fracgrasp.core.paths.NOTEBOOKS`), imports the template's modules
    (:func:`template_imports`) and saves its state (:func:`save_kernel_state`, sent as
    source: preparing the kernel imports nothing the template does not); before each
    run it puts that state back (:func:`restore_kernel_state`: an empty namespace, execution
    count 1, the same warning filters, figures, rcParams, folder and environment), and
    papermill runs the notebook in it as usual.

    The kernel is dropped, and the next run gets a fresh one, after any run that raised (a
    failed cell, a cell over its time limit, a dead kernel), after :data:`WARM_KERNEL_RUNS`
    runs, and when the template changes.  All work with the kernel happens in one thread of
    its own with its own asyncio loop, so any thread may call :meth:`run`.
    """

    def __init__(self, template: Path, imports: str | None = None) -> None:
        self.key = _kernel_key(template, imports)
        self.imports = imports
        self.km = None
        self.runs = 0
        self.busy = False
        self._calls: queue.SimpleQueue = queue.SimpleQueue()
        self._thread = threading.Thread(
            target=self._serve, name="fracgrasp-warm-kernel", daemon=True
        )
        self._thread.start()

    # the kernel's thread

    def _serve(self) -> None:
        asyncio.set_event_loop(asyncio.new_event_loop())
        while True:
            fn, box, done = self._calls.get()
            if fn is None:
                done.set()
                return
            try:
                box["value"] = fn()
            except BaseException as exc:  # handed to the caller
                box["error"] = exc
            done.set()

    def _call(self, fn, wait: float | None = None):
        box: dict[str, object] = {}
        done = threading.Event()
        self._calls.put((fn, box, done))
        if not done.wait(wait):
            raise TimeoutError(f"the warm kernel's thread did not answer within {wait} s")
        if "error" in box:
            raise box["error"]  # type: ignore[misc]
        return box.get("value")

    def _execute(self, code: str, timeout: float = 120.0) -> list:
        """Run ``code`` in the kernel without a history entry; its outputs (iopub messages)."""
        from jupyter_core.utils import run_sync

        outputs: list = []

        def keep(msg) -> None:
            if msg["msg_type"] in ("stream", "display_data", "execute_result", "error"):
                outputs.append(msg)

        kc = self.km.client()  # type: ignore[attr-defined]
        kc.start_channels()
        try:
            reply = run_sync(kc.execute_interactive)(
                code, store_history=False, timeout=timeout, output_hook=keep
            )
        finally:
            kc.stop_channels()
            self.km.handed_out.remove(kc)  # type: ignore[attr-defined]
        content = reply["content"]
        if content.get("status") != "ok":
            raise WarmKernelError(f"{content.get('ename')}: {content.get('evalue')}")
        return outputs

    def _start(self, template: Path) -> None:
        from jupyter_core.utils import run_sync

        km = quiet_kernel_manager()(kernel_name="python3")
        run_sync(km.start_kernel)(
            extra_arguments=[*KERNEL_ARGUMENTS, "--HistoryManager.hist_file=:memory:"],
            cwd=str(paths.NOTEBOOKS),
        )
        self.km = km
        kc = km.client()
        kc.start_channels()
        try:
            run_sync(kc.wait_for_ready)(timeout=60)
        finally:
            kc.stop_channels()
            km.handed_out.remove(kc)
        imports = template_imports(template) if self.imports is None else self.imports
        shown = self._execute(imports + "\n" + _kernel_functions(), 600.0)
        if shown:  # a fresh kernel would show this in the notebook: run it in one
            raise WarmKernelError(f"the template's imports print {len(shown)} output(s)")

    def _alive(self) -> bool:
        from jupyter_core.utils import run_sync

        return self.km is not None and bool(run_sync(self.km.is_alive)())

    def _run_here(self, notebook: Path, output: Path, parameters: dict, timeout) -> Path:
        import papermill as pm

        try:  # no cell of the notebook has run yet: on a failure a fresh kernel runs it
            if not self._alive():
                self._shutdown_here()
                self._start(notebook)
        except WarmKernelError:
            raise
        except Exception as exc:
            raise WarmKernelError(f"the kernel did not start ({exc})", lasting=False) from exc
        try:
            self._execute(_RESTORE)
        except Exception as exc:
            raise WarmKernelError(f"the kernel was not put back ({exc})", lasting=False) from exc
        km = self.km
        before = len(km.handed_out)  # type: ignore[attr-defined]
        try:
            pm.execute_notebook(
                str(notebook),
                str(output),
                parameters=parameters,
                kernel_name="python3",
                progress_bar=False,
                execution_timeout=timeout,
                km=km,
            )
        finally:  # papermill leaves a client it did not start the kernel for open
            for kc in km.handed_out[before:]:  # type: ignore[attr-defined]
                kc.stop_channels()
            del km.handed_out[before:]  # type: ignore[attr-defined]
        self.runs += 1
        return output

    def _shutdown_here(self) -> None:
        from jupyter_core.utils import run_sync

        km, self.km = self.km, None
        if km is not None:
            with contextlib.suppress(Exception):
                run_sync(km.shutdown_kernel)()

    # any thread

    def run(self, notebook: Path, output: Path, parameters: dict, timeout=None) -> Path:
        """Run ``notebook`` into ``output`` with papermill in this kernel (see the class)."""
        self.busy = True
        try:
            return self._call(lambda: self._run_here(notebook, output, parameters, timeout))
        finally:
            self.busy = False

    def kill(self) -> None:
        """End the kernel's process now, from any thread (also while a run waits on it)."""
        km = self.km
        process = getattr(getattr(km, "provisioner", None), "process", None)
        if process is not None:
            with contextlib.suppress(OSError):
                process.kill()

    def close(self, wait: float = 15.0) -> None:
        """Shut the kernel down (killed when busy or not down within ``wait`` s) and end its thread."""
        if self.busy:
            self.kill()
            return
        try:
            self._call(self._shutdown_here, wait)
            self._call(None, wait)
        except TimeoutError:
            self.kill()


def _kernel_key(template: Path, imports: str | None) -> tuple[str, str]:
    """What a warm kernel is kept for: its template (path and content), or the imports it was given."""
    import hashlib

    if imports is not None:
        return "imports", hashlib.sha256(imports.encode()).hexdigest()
    path = Path(template).resolve()
    return str(path), hashlib.sha256(path.read_bytes()).hexdigest()


_WARM: list[WarmKernel] = []  # this process's warm kernels
_IDLE: list[WarmKernel] = []  # those waiting for a run
_COLD: set[tuple[str, str]] = set()  # templates whose imports print: fresh kernels for them
_WARM_LOCK = threading.Lock()


def run_in_warm_kernel(
    notebook: Path,
    output: Path,
    parameters: Mapping[str, object] | None = None,
    *,
    timeout: float | None = None,
    imports: str | None = None,
) -> Path:
    """:func:`run_notebook`, in a :class:`WarmKernel` of this process that the next run reuses.

    The same parameters, executed notebook and errors as :func:`run_notebook`.  Runs at once
    (from several threads) each get a kernel of their own; a kernel is dropped after any run
    that raised.  A template whose imports print something, or whose kernel cannot be
    prepared, runs in a fresh kernel (:func:`run_notebook`).  :func:`close_warm_kernels`
    ends them all (also done when the process exits).  ``imports`` (statements, one a line):
    a kernel that imports these instead of the template's, kept for any notebook run with
    the same ``imports`` (:func:`reproduce` gives all its notebooks' imports,
    :func:`notebooks_imports`, so one kernel runs them one after another).
    """
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    given = _given_parameters(notebook, parameters)
    key = _kernel_key(notebook, imports)
    if key in _COLD:
        return run_notebook(notebook, output, given, timeout=timeout)
    kernel = _take_kernel(key, notebook, imports)
    try:
        result = kernel.run(notebook, output, given, timeout)
    except WarmKernelError as exc:
        _drop(kernel)
        if exc.lasting:
            _COLD.add(key)
        return run_notebook(notebook, output, given, timeout=timeout)
    except BaseException:
        _drop(kernel)
        raise
    with _WARM_LOCK:
        if kernel.runs >= WARM_KERNEL_RUNS:
            _WARM.remove(kernel)
            kernel_done = kernel
        else:
            _IDLE.append(kernel)
            kernel_done = None
    if kernel_done is not None:
        kernel_done.close()
    return result


def _take_kernel(key, template: Path, imports: str | None) -> WarmKernel:
    with _WARM_LOCK:
        for kernel in _IDLE:
            if kernel.key == key:
                _IDLE.remove(kernel)
                return kernel
        stale = [k for k in _IDLE if k.key != key]
        for kernel in stale:
            _IDLE.remove(kernel)
            _WARM.remove(kernel)
        kernel = WarmKernel(template, imports)
        _WARM.append(kernel)
    for old in stale:
        old.close()
    return kernel


def _drop(kernel: WarmKernel) -> None:
    with _WARM_LOCK:
        if kernel in _WARM:
            _WARM.remove(kernel)
    kernel.close()


def close_warm_kernels() -> None:
    """Shut down this process's warm kernels (a busy one is killed); the next run starts one."""
    with _WARM_LOCK:
        kernels = list(_WARM)
        _WARM.clear()
        _IDLE.clear()
    for kernel in kernels:
        kernel.close()


atexit.register(close_warm_kernels)  # a process that exits leaves no kernel of its own behind


# -- files ---------------------------------------------------------------------


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that a reader sees the old file or the new one, never a part.

    The text goes to a temporary file with a unique name in the same folder
    (:func:`write_temp`: two writers never share one) and is renamed over ``path``.
    """
    tmp = write_temp(Path(path), text)
    try:
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_temp(path: Path, text: str) -> Path:
    """Write ``text`` to a new file with a unique name beside ``path``; return that file's path.

    The file is created with mode 0666 less the umask, as ``open`` would (``tempfile.mkstemp``
    makes it 0600 whatever the umask); a failed write leaves no file behind.
    """
    import secrets

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        tmp = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:  # pragma: no cover - 48 random bits
            continue
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return tmp


def jsonable(obj):
    """JSON-safe copy: numpy scalars to Python, NaN/inf to None."""
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if hasattr(obj, "item") and callable(obj.item) and getattr(obj, "shape", None) == ():
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, (str, int, float, bool)) or obj is None:
        return obj
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "tolist"):
        return jsonable(obj.tolist())
    return str(obj)


def write_summary(path: str | Path | None, summary: Mapping[str, object]) -> None:
    """Write a report's JSON summary (the report notebook calls this; no-op without a path)."""
    if not path:
        return
    write_atomic(Path(path), json.dumps(jsonable(summary), indent=2, sort_keys=True))


@contextlib.contextmanager
def report_stage(stage: str, summary_path: str | Path | None, **context):
    """Run one stage of the report; on an exception, record it and show it in words.

    Inside the report notebook::

        with report_stage("parameters", summary_path, crop_name=crop_name):
            p = validate_parameters(...)

    The exception is written to the summary (``status: failed``, the stage,
    ``"<Type>: <message>"``), shown as a short Markdown message, and re-raised
    so that papermill stops the report there.
    """
    try:
        yield
    except Exception as exc:
        message = f"{type(exc).__name__}: {exc}"
        write_summary(
            summary_path, {"status": "failed", "stage": stage, "error": message, **context}
        )
        with contextlib.suppress(ImportError):
            from IPython.display import Markdown, display

            display(
                Markdown(
                    f"**This report stopped at the {stage} stage.**\n\n> {html.escape(str(exc))}"
                )
            )
        raise


# -- HTML ----------------------------------------------------------------------

# nbconvert's lab template loads require.js, MathJax and mermaid from a CDN (and the
# widget manager when a notebook holds widget state); a report holds only Markdown,
# tables and PNG figures, so it needs none of them, and must open offline.
_OFFLINE_TEMPLATE = """{%- extends 'index.html.j2' -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
{%- block html_head_js_mathjax -%}{%- endblock html_head_js_mathjax -%}
{%- block html_head_js_mermaidjs -%}{%- endblock html_head_js_mermaidjs -%}
{%- block jupyter_widgets -%}{%- endblock jupyter_widgets -%}
"""


_EXPORTERS = threading.local()
"""Each thread's HTML exporters by ``show_code``: a new exporter compiles its Jinja templates
again (~90 ms a report); one exporter renders any number of notebooks alike (nbconvert's own
command reuses one), and one a thread keeps two batch threads off each other's filters."""


def _html_exporter(show_code: bool):
    """This thread's exporter for :func:`notebook_to_html` (made on first use)."""
    made = _EXPORTERS.__dict__.setdefault("by_show_code", {})
    if show_code not in made:
        from nbconvert import HTMLExporter
        from traitlets.config import Config

        config = Config()
        # The template's how-to-use notes are for people editing the template, not for readers.
        config.TagRemovePreprocessor.remove_cell_tags = (
            "template-note",
            "papermill-error-cell-tag",
        )
        config.TagRemovePreprocessor.enabled = True
        exporter = HTMLExporter(
            config=config,
            template_name="lab",
            exclude_input=not show_code,
            exclude_input_prompt=True,
            exclude_output_prompt=True,
        )
        exporter.raw_template = _OFFLINE_TEMPLATE
        made[show_code] = exporter
    return made[show_code]


def notebook_to_html(notebook: Path, output: Path, *, show_code: bool = False) -> Path:
    """Export an executed notebook as one self-contained HTML file that opens offline.

    Figures are inline (PNG data URIs), the CSS is inlined, and no script is
    loaded from anywhere (nbconvert's CDN scripts for require.js, MathJax,
    mermaid and widgets are left out, so LaTeX in Markdown stays as typed).
    Code cells are hidden unless ``show_code``; the report reads as a document.
    A report that failed ends at the failing cell, with its error.
    """
    import nbformat

    nb = nbformat.read(str(notebook), as_version=4)
    # A report that stopped shows where and why (report_stage's message and the error);
    # the sections it never reached are left out, and so is papermill's banner, which
    # points at a code cell the reader cannot see.
    nb.cells = [c for c in nb.cells if c.metadata.get("papermill", {}).get("status") != "pending"]
    exporter = _html_exporter(show_code)
    # the page's title: the crop's name (papermill's parameters), else the file's, not "Notebook"
    name = nb.metadata.get("papermill", {}).get("parameters", {}).get("crop_name")
    body, _ = exporter.from_notebook_node(nb, {"metadata": {"name": name or Path(output).stem}})
    write_atomic(Path(output), body)
    return Path(output)


def run_in_fresh_thread(fn, *args):
    """Call ``fn(*args)`` in a new thread with its own asyncio loop, re-raising its exception.

    papermill drives the kernel through asyncio; inside a Dask worker thread
    (or a Jupyter kernel) a loop is already running there, so it gets its own.
    """
    import asyncio
    import threading

    box: dict[str, object] = {}

    def target():
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        try:
            box["value"] = fn(*args)
        except BaseException as exc:  # handed to the caller below
            box["error"] = exc
        finally:
            asyncio.set_event_loop(None)
            loop.close()

    # a daemon: after Ctrl-C the process may end without waiting for a kernel that is being stopped
    thread = threading.Thread(target=target, name="fracgrasp-papermill", daemon=True)
    thread.start()
    thread.join()
    if "error" in box:
        raise box["error"]
    return box.get("value")


def error_in_words(exc: BaseException) -> str:
    """``"<Type>: <message>"`` of an exception; for a failed papermill cell, the cell's own error.

    Examples
    --------
    >>> error_in_words(ValueError("stem_radius_mm must be positive"))
    'ValueError: stem_radius_mm must be positive'
    """
    ename = getattr(exc, "ename", None)
    evalue = getattr(exc, "evalue", None)
    if ename:
        where = getattr(exc, "exec_count", None)
        return f"{ename}: {evalue}" + (f" (report cell [{where}])" if where else "")
    return f"{type(exc).__name__}: {exc}"
