"""Execute notebooks for the documentation site: ``run_notebooks.py OUT_DIR NOTEBOOK...``.

``make docs`` (and ``make test``) calls this once, under the small-work switch
(``FRACGRASP_QUICK=1``), with the numbered notebooks whose executed copy in
``OUT_DIR`` is out of date, so the site shows the outputs of the same code that
nbmake checks.  The package's own runner does the work
(:func:`fracgrasp.reports.notebooks.reproduce`): the kernel options (inline
figures even under ``MPLBACKEND=Agg``) and the parameters of a run nobody
watches (``interactive = False``: the explorer's page shows its figure, not the
text of widgets that no browser will draw) are those of ``make reproduce``, and
so is the schedule: ``--workers`` notebooks at once, longest first, each worker
running its notebooks one after another in one warm kernel, put back before each
as a fresh kernel would be (the stack's imports once a worker instead of once a
notebook: ``benchmarks/bench_reproduce.py`` measures it and compares every output).
A failing notebook is named with its cell and error, the others still run, and
the exit status is 1.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

CELL_TIMEOUT_S = 120.0
"""Per-cell limit (s) under the small-work switch, where the longest cell takes
under 30 s on a busy machine: a cell that runs longer has hung, and the build
stops with its notebook's name instead of waiting forever."""


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", type=Path, help="where the executed copies go")
    parser.add_argument("notebooks", type=Path, nargs="*", help="the notebooks to execute")
    parser.add_argument("--workers", type=int, default=2, help="notebooks at once (default 2)")
    args = parser.parse_args(argv)
    if not args.notebooks:
        print(f"every executed notebook in {args.out_dir} is up to date")
        return 0
    from fracgrasp.reports.notebooks import ReproduceFailed, reproduce

    start = time.perf_counter()
    try:
        reproduce(
            args.out_dir,
            workers=min(args.workers, len(args.notebooks)),
            notebooks=args.notebooks,
            cell_timeout=CELL_TIMEOUT_S,
        )
    except ReproduceFailed as exc:
        print(exc, file=sys.stderr)
        return 1
    took = time.perf_counter() - start
    n = len(args.notebooks)
    print(f"executed {n} notebook{'s' * (n != 1)} in {took:.1f} s -> {args.out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
