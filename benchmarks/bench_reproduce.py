"""Benchmark: ``reproduce``'s notebooks, a fresh kernel each against one warm kernel for all, in one run.

Both ways run the numbered notebooks (default: all 11) one after another in this process,
in reading order, each into a folder of its own:

* ``fresh``: :func:`fracgrasp.reports.notebooks.run_notebook`, a kernel per notebook (what
  ``reproduce`` does by default);
* ``warm``: :func:`fracgrasp.reports.notebooks.run_in_warm_kernel` with every notebook's imports
  (:func:`fracgrasp.reports.notebooks.notebooks_imports`): ONE kernel runs them all, one after
  another, put back before each (``reproduce(warm=True)`` keeps one such kernel per worker).

Each way's wall time and CPU time (``getrusage`` of this process and its children: every kernel
is shut down and waited for by the end of its way), with the load before and after.  After each
notebook the figures it wrote (PNG files in :data:`fracgrasp.core.paths.FIGURES` new or with
another modification time than before it) are copied aside; then the two ways are compared notebook by notebook: every
``text/plain`` and ``stream`` output of every cell, in order, as text (a cell's consecutive
stream messages joined: how its prints are cut into messages depends on timing), and every figure's pixels
(``matplotlib.image.imread``, same shape, every value equal), and the same set of figures.
FRACGRASP_QUICK=1 runs the notebooks in quick mode (figures into ``build/figures-quick``)::

    FRACGRASP_QUICK=1 .venv/bin/python benchmarks/bench_reproduce.py
    .venv/bin/python benchmarks/bench_reproduce.py --only 01,02,03 --ways warm,fresh
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np

from fracgrasp.core import paths
from fracgrasp.reports import notebooks as nbk


def cpu_seconds() -> float:
    """CPU (user + system) of this process and of its waited-for children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def outputs(executed: Path) -> list[tuple[int, str, str]]:
    """(cell index, kind, text) of every text/plain and stream output of an executed notebook."""
    cells = json.loads(executed.read_text())["cells"]
    found: list[tuple[int, str, str]] = []
    for i, cell in enumerate(cells):
        for out in cell.get("outputs", []):
            if out["output_type"] == "stream":
                kind, text = "stream:" + out["name"], "".join(out["text"])
                if found and found[-1][:2] == (i, kind):  # how prints are cut into messages
                    found[-1] = (i, kind, found[-1][2] + text)  # depends on timing: join them
                else:
                    found.append((i, kind, text))
            plain = out.get("data", {}).get("text/plain")
            if plain is not None:
                found.append((i, out["output_type"], "".join(plain)))
    return found


def run_way(way: str, nbs: list[Path], out: Path) -> tuple[float, float, dict[str, float]]:
    """Run ``nbs`` one after another the ``way`` given; (wall s, CPU s, each notebook's wall s)."""
    imports = nbk.notebooks_imports(nbk.numbered_notebooks())
    each: dict[str, float] = {}
    cpu0, wall0 = cpu_seconds(), time.perf_counter()
    for nb in nbs:
        before = {p: p.stat().st_mtime_ns for p in paths.FIGURES.glob("*.png")}
        t0 = time.perf_counter()
        executed = out / nb.name
        if way == "fresh":
            nbk.run_notebook(nb, executed, timeout=nbk.REPRODUCE_CELL_TIMEOUT_S)
        else:
            nbk.run_in_warm_kernel(
                nb, executed, timeout=nbk.REPRODUCE_CELL_TIMEOUT_S, imports=imports
            )
        each[nb.stem] = time.perf_counter() - t0
        figs = out / "figures" / nb.stem
        figs.mkdir(parents=True)
        for fig in paths.FIGURES.glob("*.png"):
            if before.get(fig) != fig.stat().st_mtime_ns:  # written by this notebook
                shutil.copy2(fig, figs / fig.name)
        print(f"  {way} {nb.stem}: {each[nb.stem]:.1f} s", flush=True)
    nbk.close_warm_kernels()
    return time.perf_counter() - wall0, cpu_seconds() - cpu0, each


def compare(nb: Path, a: Path, b: Path) -> list[str]:
    """How notebook ``nb``'s run in folder ``a`` differs from its run in ``b`` (empty: not at all)."""
    diffs = []
    oa, ob = outputs(a / nb.name), outputs(b / nb.name)
    if len(oa) != len(ob):
        diffs.append(f"{len(oa)} against {len(ob)} text outputs")
    for x, y in zip(oa, ob, strict=False):
        if x != y:
            diffs.append(f"cell {x[0]} {x[1]}: {x[2][:200]!r} against {y[2][:200]!r}")
    fa = {p.name for p in (a / "figures" / nb.stem).glob("*.png")}
    fb = {p.name for p in (b / "figures" / nb.stem).glob("*.png")}
    if fa != fb:
        diffs.append(f"figures {sorted(fa ^ fb)} written by one way only")
    for name in sorted(fa & fb):
        pa = mpimg.imread(a / "figures" / nb.stem / name)
        pb = mpimg.imread(b / "figures" / nb.stem / name)
        if pa.shape != pb.shape or not np.array_equal(pa, pb):
            diffs.append(f"figure {name}: pixels differ")
    return diffs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="notebook numbers, comma-separated (default all)")
    parser.add_argument("--ways", default="fresh,warm", help="order of the two ways")
    args = parser.parse_args(argv)
    nbs = nbk.numbered_notebooks()
    if args.only:
        wanted = {n.strip().zfill(2) for n in args.only.split(",")}
        nbs = [nb for nb in nbs if nb.stem[:2] in wanted]
    ways = [w.strip() for w in args.ways.split(",")]
    if sorted(ways) != ["fresh", "warm"]:
        parser.error("--ways must name fresh and warm, once each")
    quick = os.environ.get("FRACGRASP_QUICK", "") not in ("", "0")
    print(f"{len(nbs)} notebooks, quick={quick}, figures in {paths.FIGURES}")
    root = Path(tempfile.mkdtemp(prefix="bench_reproduce_"))
    times = {}
    for way in ways:
        load0 = os.getloadavg()
        wall, cpu, _ = run_way(way, nbs, root / way)
        times[way] = (wall, cpu)
        print(
            f"{way}: wall {wall:.1f} s, CPU {cpu:.1f} s "
            f"(load {load0[0]:.2f} before, {os.getloadavg()[0]:.2f} after)",
            flush=True,
        )
    differ = 0
    for nb in nbs:
        diffs = compare(nb, root / "fresh", root / "warm")
        differ += bool(diffs)
        print(f"{nb.stem}: " + ("same" if not diffs else "DIFFERS\n    " + "\n    ".join(diffs)))
    (fw, fc), (ww, wc) = times["fresh"], times["warm"]
    print(
        f"fresh -> warm: CPU {fc:.1f} -> {wc:.1f} s ({fc / wc:.2f}x, {fc - wc:.1f} s saved), "
        f"wall {fw:.1f} -> {ww:.1f} s ({fw / ww:.2f}x); "
        f"{len(nbs) - differ} of {len(nbs)} notebooks the same; load now {os.getloadavg()[0]:.2f}"
    )
    print(f"runs kept in {root}")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
