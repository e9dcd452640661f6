"""Benchmark: the crop batch (``python -m fracgrasp batch data/crops.csv``), a fresh kernel per
report against a warm kernel per worker, in the same run, with the same reports.

Both ways run :func:`fracgrasp.reports.batch.run_batch` on the same rows, backend and workers
(default: every row of ``data/crops.csv``, Dask, 2 workers, as ``make reproduce`` does), each into
a folder of its own, every report redone (``force``):

* ``fresh``: :func:`fracgrasp.reports.notebooks.run_notebook` runs each report in a kernel of its
  own (the batch before issue 21's report work): each pays for the kernel's start, the template's
  imports and the package's first calls;
* ``warm``: the batch's default, :func:`fracgrasp.reports.notebooks.run_in_warm_kernel`: each
  worker keeps one kernel, put back to a clean state before every report.

Each way's time is its wall time and its CPU time, this process's and every process below it
(``getrusage`` of self and children: Dask's nannies and workers and their kernels, all waited
for by the time the batch returns), with the load before and after (``os.getloadavg``).  The
reports are then compared row by row: ``summary.json`` exactly, but for the run times it
records (keys ``seconds``), the HTML report's text (the Sobol study's run time, the one timing
the report prints, masked), the figures' pixels (same size, every pixel equal) and the executed
notebook's outputs and execution counts.  The two ways run in the order given (``--ways``); on
a shared machine run it at a quiet moment, or twice in both orders::

    .venv/bin/python benchmarks/bench_batch.py                     # every row, as make reproduce
    .venv/bin/python benchmarks/bench_batch.py --only tomato,cherry,cucumber --backend local
    .venv/bin/python benchmarks/bench_batch.py --ways warm,fresh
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

RUNNERS = {"fresh": notebooks.run_notebook, "warm": notebooks.run_in_warm_kernel}

TIMING_KEYS = {"seconds"}
"""Keys of ``summary.json`` that hold a run time (they differ between any two runs)."""

RUN_TIME = re.compile(r"samples, [0-9.]+ s\)")
"""The Sobol study's run time in its sentence of the report ("3072 samples, 2.24 s)")."""


def _cpu() -> float:
    me, kids = (
        resource.getrusage(resource.RUSAGE_SELF),
        resource.getrusage(resource.RUSAGE_CHILDREN),
    )
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def run_way(way: str, jobs, out: Path, args) -> dict:
    load0 = os.getloadavg()[0]
    c0, w0 = _cpu(), time.perf_counter()
    options = batch.BatchOptions(
        backend=args.backend,
        workers=args.workers,
        force=True,
        progress=False,
        runner=RUNNERS[way],
    )
    results = batch.run_batch(jobs, out, options)
    cpu, wall = _cpu() - c0, time.perf_counter() - w0
    failed = [r.name for r in results if r.status != "ok"]
    return {"cpu": cpu, "wall": wall, "load": (load0, os.getloadavg()[0]), "failed": failed}


# -- comparing two reports -------------------------------------------------------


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


def compare_reports(a: Path, b: Path) -> tuple[list[str], int]:
    """What differs between two report folders of one crop (empty: nothing), and the figure count."""
    slug = a.name
    differ = []
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    if _without_timings(sa) != _without_timings(sb):
        differ.append("summary.json")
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
    return differ, len(fa)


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
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default="", help="crop names, comma separated (default: every row)")
    ap.add_argument("--backend", default="dask", choices=("dask", "local", "serial"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--ways", default="fresh,warm", help="fresh,warm in the order to run them")
    ap.add_argument("--keep", type=Path, default=None, help="folder to keep the reports in")
    args = ap.parse_args(argv)
    ways = [w.strip() for w in args.ways.split(",") if w.strip()]
    if not ways or any(w not in RUNNERS for w in ways):
        ap.error(f"--ways takes fresh and/or warm, got {args.ways!r}")
    only = [n.strip() for n in args.only.split(",") if n.strip()] or None
    jobs = batch.crop_jobs(only=only)
    print(
        f"bench_batch: {len(jobs)} report(s), backend {args.backend}, {args.workers} worker(s), "
        f"FRACGRASP_QUICK={os.environ.get('FRACGRASP_QUICK', '')!r}, load {os.getloadavg()[0]:.2f}"
    )
    root = Path(args.keep or tempfile.mkdtemp(prefix="bench_batch_"))
    runs = {}
    for way in ways:
        runs[way] = run_way(way, jobs, root / way, args)
        r = runs[way]
        print(
            f"  {way:>5}: wall {r['wall']:6.1f} s, CPU {r['cpu']:6.1f} s "
            f"({r['cpu'] / len(jobs):.1f} s a report), load {r['load'][0]:.2f} -> "
            f"{r['load'][1]:.2f}" + (f", FAILED: {r['failed']}" if r["failed"] else ""),
            flush=True,
        )
    if len(runs) == 2:
        a, b = (runs[w] for w in ways)
        ratio = {w: runs[w]["cpu"] for w in ways}
        print(
            f"  CPU fresh / warm: {ratio['fresh'] / ratio['warm']:.2f}; "
            f"wall fresh / warm: {runs['fresh']['wall'] / runs['warm']['wall']:.2f}"
        )
        same = 0
        for job in jobs:
            differ, figures = compare_reports(root / ways[0] / job.slug, root / ways[1] / job.slug)
            same += not differ
            print(
                f"    {job.name}: {'same' if not differ else 'DIFFER: ' + ', '.join(differ)} "
                f"({figures} figures)"
            )
        print(
            f"  reports the same (summary, text, figures' pixels, outputs): {same} of {len(jobs)}"
        )
    last = root / ways[-1]
    print(f"  index page: {index_write_ms(last):.1f} ms CPU a write; reports in {root}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
