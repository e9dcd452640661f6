"""Benchmark: the crop batch (``python -m fracgrasp batch data/crops.csv``) run in different ways, in
the same run, with the same reports.

Every way runs :func:`fracgrasp.reports.batch.run_batch` on the same rows, backend and workers
(default: every row of ``data/crops.csv``, Dask, 2 workers, as ``make reproduce`` does), each into
a folder of its own, every report redone (``force``):

* ``fresh``: :func:`fracgrasp.reports.notebooks.run_notebook` runs each report in a kernel of its
  own, Dask's workers as processes with Dask's own settings (the batch before issue 21's report
  work): each report pays for the kernel's start, the template's imports and the package's first calls;
* ``warm``: :func:`fracgrasp.reports.notebooks.run_in_warm_kernel` (each worker keeps one kernel,
  put back to a clean state before every report), the workers still processes with Dask's own
  settings (the batch before its workers became threads);
* ``threads``: the batch's default: warm kernels, the ``LocalCluster``'s workers threads of the
  batch's process (``BatchOptions.processes=False``) and its dashboard bookkeeping off
  (:data:`fracgrasp.reports.batch.LOCAL_CLUSTER_CONFIG`).

Each way's time is its wall time and its CPU time, this process's and every process below it
(``getrusage`` of self and children: Dask's workers and their kernels, waited for by the time the
batch returns; this process is their subreaper, so one whose parent ended first is counted too:
``/usr/bin/time`` misses such a process, one a run with worker processes), with the load before
and after (``os.getloadavg``).  The reports are then
compared row by row: ``summary.json`` exactly, but for the run times it records (keys
``seconds``), with the largest relative difference of its numbers printed; the HTML report's text
(the Sobol study's run time, the one timing the report prints, masked), the figures' pixels (same
size, every pixel equal) and the executed notebook's outputs and execution counts.  Each way runs in a
process of its own, as the command line does (its imports counted, nothing of an earlier way's
cluster left in it), in the order given (``--ways``); ``--rounds 2`` runs them again in the other
order and compares the means (a shared machine's load moves the CPU of a batch by 10-20 %)::

    .venv/bin/python benchmarks/bench_batch.py                     # warm,threads: every row, as make reproduce
    .venv/bin/python benchmarks/bench_batch.py --only tomato,cherry,cucumber --backend local
    .venv/bin/python benchmarks/bench_batch.py --rounds 2              # warm, threads, threads, warm
    .venv/bin/python benchmarks/bench_batch.py --ways fresh,threads
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import os
import re
import resource
import sys
import tempfile
import time
from html.parser import HTMLParser
from pathlib import Path

import numpy as np

from fracgrasp.reports import batch, index, notebooks

WAYS = {
    "fresh": (notebooks.run_notebook, True, {}),
    "warm": (notebooks.run_in_warm_kernel, True, {}),
    "threads": (notebooks.run_in_warm_kernel, False, dict(batch.LOCAL_CLUSTER_CONFIG)),
}
"""Each way: its report runner, whether the LocalCluster's workers are processes, its Dask settings."""

TIMING_KEYS = {"seconds"}
"""Keys of ``summary.json`` that hold a run time (they differ between any two runs)."""

RUN_TIME = re.compile(r"samples, [0-9.]+ s\)")
"""The Sobol study's run time in its sentence of the report ("3072 samples, 2.24 s)")."""


def _adopt_orphans() -> bool:
    """Make this process the reaper of its orphaned descendants (Linux ``PR_SET_CHILD_SUBREAPER``).

    A process whose parent ended first (with worker processes, a worker's helper outliving it) is
    then handed to this process, not to init, so :func:`_cpu` counts its CPU too once
    :func:`_reap_orphans` has waited for it.  False where the call is not available.
    """
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(36, 1, 0, 0, 0) == 0  # PR_SET_CHILD_SUBREAPER
    except (OSError, AttributeError):
        return False


def _reap_orphans(seconds: float = 30.0) -> int:
    """Wait for the descendants handed to this process (:func:`_adopt_orphans`); how many there were."""
    reaped, deadline = 0, time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            pid, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            break
        if pid:
            reaped += 1
        else:
            time.sleep(0.1)
    return reaped


def _cpu() -> float:
    me, kids = (
        resource.getrusage(resource.RUSAGE_SELF),
        resource.getrusage(resource.RUSAGE_CHILDREN),
    )
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _child(spec: dict) -> None:
    """One way's batch, in a process of its own (what :func:`run_way` starts); prints its failures."""
    runner, processes, settings = WAYS[spec["way"]]
    options = batch.BatchOptions(
        backend=spec["backend"],
        workers=spec["workers"],
        processes=processes,
        force=True,
        progress=False,
        runner=runner,
    )
    batch.LOCAL_CLUSTER_CONFIG = settings  # read by the batch as it starts its cluster
    results = batch.run_batch(batch.crop_jobs(only=spec["only"]), Path(spec["out"]), options)
    print(json.dumps([r.name for r in results if r.status != "ok"]))


def run_way(way: str, only, out: Path, args) -> dict:
    """One way's batch in a fresh process, as the command line runs it (its imports included, and
    nothing of an earlier way's cluster left in it): CPU of that process and all below it."""
    import subprocess

    spec = {"way": way, "only": only, "backend": args.backend, "workers": args.workers}
    spec["out"] = str(out)
    load0 = os.getloadavg()[0]
    c0, w0 = _cpu(), time.perf_counter()
    done = subprocess.run(
        [sys.executable, __file__, "--child", json.dumps(spec)],
        capture_output=True,
        text=True,
        check=False,
    )
    wall = time.perf_counter() - w0
    orphans = _reap_orphans()
    cpu = _cpu() - c0
    lines = done.stdout.strip().splitlines()
    failed = json.loads(lines[-1]) if done.returncode == 0 and lines else [done.stderr[-2000:]]
    return {
        "cpu": cpu,
        "wall": wall,
        "load": (load0, os.getloadavg()[0]),
        "failed": failed,
        "orphans": orphans,
    }


# -- comparing two reports -------------------------------------------------------


def _numbers(obj, where=""):
    """``(path, value)`` of every number in a summary (bools are words, not numbers)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _numbers(v, f"{where}/{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _numbers(v, f"{where}/{i}")
    elif isinstance(obj, int | float) and not isinstance(obj, bool):
        yield where, float(obj)


def largest_difference(a: dict, b: dict) -> float:
    """The largest relative difference (absolute below 1) between the numbers two summaries share
    at the same place; inf when they hold numbers at different places."""
    na, nb = dict(_numbers(_without_timings(a))), dict(_numbers(_without_timings(b)))
    if na.keys() != nb.keys():
        return float("inf")
    return max((abs(x - nb[k]) / max(1.0, abs(x), abs(nb[k])) for k, x in na.items()), default=0.0)


def _without_timings(obj):
    if isinstance(obj, dict):
        return {k: _without_timings(v) for k, v in obj.items() if k not in TIMING_KEYS}
    if isinstance(obj, list):
        return [_without_timings(v) for v in obj]
    return obj


class _Page(HTMLParser):
    """The text of an HTML report (outside style and script) and its inline PNG figures."""

    def __init__(self) -> None:
        super().__init__()
        self.text: list[str] = []
        self.figures: list[str] = []
        self._hidden = 0

    def handle_starttag(self, tag, attrs):
        if tag in ("style", "script"):
            self._hidden += 1
        src = dict(attrs).get("src") or ""
        if tag == "img" and src.startswith("data:image/png;base64,"):
            self.figures.append(src.split(",", 1)[1])

    def handle_endtag(self, tag):
        if tag in ("style", "script"):
            self._hidden -= 1

    def handle_data(self, data):
        if not self._hidden and data.strip():
            self.text.append(RUN_TIME.sub("samples, # s)", data.strip()))


def _pixels(b64: str) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(base64.b64decode(b64))).convert("RGBA"))


def _page(path: Path) -> tuple[list[str], list[np.ndarray]]:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page.text, [_pixels(f) for f in page.figures]


def _outputs(path: Path) -> list:
    """Every code cell's execution count and outputs (text, Markdown, errors; figures by kind)."""
    nb = json.loads(path.read_text(encoding="utf-8"))
    out: list = []
    for cell in nb["cells"]:
        if cell["cell_type"] != "code":
            continue
        out.append(("count", cell.get("execution_count")))
        for o in cell.get("outputs", []):
            data = o.get("data", {})
            markdown = RUN_TIME.sub("samples, # s)", "".join(data.get("text/markdown", [])))
            out.append(
                (
                    o["output_type"],
                    o.get("name"),
                    o.get("text"),
                    data.get("text/plain"),
                    markdown,
                    o.get("ename"),
                    o.get("evalue"),
                    "image/png" in data,
                )
            )
    return out


def compare_reports(a: Path, b: Path) -> tuple[list[str], int, float]:
    """What differs between two report folders of one crop (empty: nothing), the figure count and
    the summaries' largest difference (:func:`largest_difference`)."""
    slug = a.name
    differ = []
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    if _without_timings(sa) != _without_timings(sb):
        differ.append("summary.json")
    gap = largest_difference(sa, sb)
    ta, fa = _page(a / f"{slug}.html")
    tb, fb = _page(b / f"{slug}.html")
    if ta != tb:
        differ.append("HTML text")
    if len(fa) != len(fb) or any(
        x.shape != y.shape or not np.array_equal(x, y) for x, y in zip(fa, fb, strict=False)
    ):
        differ.append("figures")
    if _outputs(a / f"{slug}.ipynb") != _outputs(b / f"{slug}.ipynb"):
        differ.append("notebook outputs")
    return differ, len(fa), gap


def index_write_ms(out: Path, repeat: int = 20) -> float:
    """CPU ms of one write of the index page of ``out`` (the batch writes it after every report)."""
    rows = index.read_index(out)
    results = [
        index.JobResult(
            r["crop"], r["status"], r.get("error") or None, {}, r.get("report"), "", True, 0.0, {}
        )
        for r in rows
    ]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.process_time()
        for _ in range(repeat):
            index.write_index(results, Path(tmp))
        return 1e3 * (time.process_time() - t0) / repeat


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--child"]:
        _child(json.loads(argv[1]))
        return 0
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default="", help="crop names, comma separated (default: every row)")
    ap.add_argument("--backend", default="dask", choices=("dask", "local", "serial"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--ways", default="warm,threads", help=f"two or one of {sorted(WAYS)}, in the order to run"
    )
    ap.add_argument(
        "--rounds", type=int, default=1, help="rounds, each in the order of the last reversed"
    )
    ap.add_argument("--keep", type=Path, default=None, help="folder to keep the reports in")
    args = ap.parse_args(argv)
    ways = [w.strip() for w in args.ways.split(",") if w.strip()]
    if not ways or len(ways) > 2 or any(w not in WAYS for w in ways) or len(set(ways)) < len(ways):
        ap.error(f"--ways takes one or two of {sorted(WAYS)}, got {args.ways!r}")
    only = [n.strip() for n in args.only.split(",") if n.strip()] or None
    jobs = batch.crop_jobs(only=only)
    print(
        f"bench_batch: {len(jobs)} report(s), backend {args.backend}, {args.workers} worker(s), "
        f"FRACGRASP_QUICK={os.environ.get('FRACGRASP_QUICK', '')!r}, load {os.getloadavg()[0]:.2f}"
    )
    if not _adopt_orphans():
        print(
            "  (no child subreaper here: the CPU of a process orphaned by its parent is not counted)"
        )
    root = Path(args.keep or tempfile.mkdtemp(prefix="bench_batch_"))
    runs: dict[str, list[dict]] = {w: [] for w in ways}
    for n in range(max(1, args.rounds)):
        for way in ways if n % 2 == 0 else ways[::-1]:
            r = run_way(way, only, root / way, args)
            runs[way].append(r)
            print(
                f"  {way:>7}: wall {r['wall']:6.1f} s, CPU {r['cpu']:6.1f} s "
                f"({r['cpu'] / len(jobs):.1f} s a report), load {r['load'][0]:.2f} -> "
                f"{r['load'][1]:.2f}, orphans reaped {r['orphans']}"
                + (f", FAILED: {r['failed']}" if r["failed"] else ""),
                flush=True,
            )
    if len(runs) == 2:
        a, b = (float(np.mean([r["cpu"] for r in runs[w]])) for w in ways)
        wa, wb = (float(np.mean([r["wall"] for r in runs[w]])) for w in ways)
        same, gap = 0, 0.0
        for job in jobs:
            differ, figures, g = compare_reports(
                root / ways[0] / job.slug, root / ways[1] / job.slug
            )
            same += not differ
            gap = max(gap, g)
            print(
                f"    {job.name}: {'same' if not differ else 'DIFFER: ' + ', '.join(differ)} "
                f"({figures} figures, summaries' largest difference {g:.1e})"
            )
        print(
            f"  mean CPU {ways[0]} / {ways[1]}: {a / b:.2f} ({a:.1f} -> {b:.1f} s, "
            f"{100 * (1 - b / a):.0f} % less); wall {ways[0]} / {ways[1]}: {wa / wb:.2f}; "
            f"summaries' largest difference {gap:.1e}; reports the same (summary, text, figures' "
            f"pixels, outputs): {same} of {len(jobs)}"
        )
    last = root / ways[-1]
    print(f"  index page: {index_write_ms(last):.1f} ms CPU a write; reports in {root}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
