"""Running notebooks without a person: ``make reproduce`` and papermill batches.

:func:`run_notebook` is the one place a notebook is executed by papermill;
:func:`reproduce` runs every numbered notebook in reading order.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from pathlib import Path

from . import paths

__all__ = ["numbered_notebooks", "run_notebook", "reproduce"]


def numbered_notebooks() -> list[Path]:
    """The notebooks ``NN_name.ipynb`` in :data:`fracgrasp.paths.NOTEBOOKS`, in reading order."""
    return sorted(p for p in paths.NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))


def run_notebook(
    notebook: Path,
    output: Path,
    parameters: Mapping[str, object] | None = None,
    *,
    progress: bool = False,
) -> Path:
    """Execute ``notebook`` with papermill into ``output``, injecting ``parameters``.

    The kernel runs with the notebooks folder as working directory, although
    notebooks never rely on it (every path comes from :mod:`fracgrasp.paths`).
    """
    import papermill as pm

    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    pm.execute_notebook(
        str(notebook),
        str(output),
        parameters=dict(parameters or {}),
        kernel_name="python3",
        cwd=str(paths.NOTEBOOKS),
        progress_bar=progress,
    )
    return output


def reproduce(out_dir: Path | None = None) -> list[Path]:
    """Run every numbered notebook in order; executed copies go to ``build/notebooks``.

    Stops at the first failing notebook with its name, since later notebooks
    reproduce figures from the same package and would hide the cause.
    """
    out_dir = Path(out_dir) if out_dir is not None else paths.BUILD / "notebooks"
    done = []
    for nb in numbered_notebooks():
        start = time.perf_counter()
        print(f"running {nb.name} ...", flush=True)
        try:
            run_notebook(nb, out_dir / nb.name)
        except Exception as exc:  # papermill raises PapermillExecutionError with the cell
            print(f"FAILED {nb.name}: {exc}", file=sys.stderr, flush=True)
            raise
        print(f"  done in {time.perf_counter() - start:.1f} s -> {out_dir / nb.name}", flush=True)
        done.append(out_dir / nb.name)
    print(f"figures in {paths.FIGURES}")
    return done
