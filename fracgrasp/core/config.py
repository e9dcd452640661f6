"""Run-mode switches, defined once.

``QUICK`` is the small-work switch: ``make test`` sets ``FRACGRASP_QUICK=1`` so
that notebooks under nbmake use coarser maps and fewer samples while running
exactly the same code.  Notebooks read it through :func:`work_size`.
"""

from __future__ import annotations

import os

QUICK: bool = os.environ.get("FRACGRASP_QUICK", "0").strip().lower() in {"1", "true", "yes"}
"""True when the environment asks for small work (CI, ``make test``)."""


def _perturb_seed() -> int | None:
    raw = os.environ.get("FRACGRASP_PERTURB", "").strip()
    if not raw:
        return None
    try:
        return int(raw)
    except ValueError:
        raise ValueError(
            f"FRACGRASP_PERTURB must be an integer seed (or empty), got {raw!r}"
        ) from None


PERTURB_SEED: int | None = _perturb_seed()
"""Seed of the round-off switch ``FRACGRASP_PERTURB=<seed>`` (None when unset).

Another CPU (BLAS kernels, SIMD paths) changes the last digits of every number a simulation
reads.  With the switch set, every MuJoCo input (contact positions, shape sizes, commanded
forces and loads) is multiplied by ``1 + 1e-9 z``, ``z`` standard normal drawn from the seed and
the input's own bytes (:func:`perturbed`), so one machine can show what another would: a result
that changes under it by more than its stated tolerance is not a result.  ``make test`` runs the
physics tests and notebook 09 under two seeds besides the unperturbed run."""

PERTURB_RELATIVE: float = 1e-9
"""Relative size of the round-off switch's perturbation (about a thousand ulps of a double)."""


def perturbed(values, seed: int | None = None):
    """``values`` times ``1 + PERTURB_RELATIVE z`` under the round-off switch, else unchanged.

    ``z`` is drawn from ``seed`` (default :data:`PERTURB_SEED`) and the bytes of ``values``, so the
    same input is perturbed the same way wherever and however often it is read.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.array([0.01, -2.0])
    >>> bool(np.array_equal(perturbed(x, None), x)) if PERTURB_SEED is None else True
    True
    >>> y = perturbed(x, 3)
    >>> bool(np.all(np.abs(y / x - 1) < 1e-8) and not np.array_equal(y, x))
    True
    >>> bool(np.array_equal(y, perturbed(x, 3)))
    True
    """
    import zlib

    import numpy as np

    seed = PERTURB_SEED if seed is None else seed
    x = np.asarray(values, dtype=float)
    if seed is None:
        return x
    rng = np.random.default_rng([int(seed), zlib.crc32(x.tobytes())])
    return x * (1.0 + PERTURB_RELATIVE * rng.standard_normal(x.shape))


def printable(values, decimals: int = 12):
    """``values`` rounded to ``decimals`` with every zero positive, for printing.

    Another CPU's BLAS kernel may sum ``0.3 - 0.3`` as ``-0.0`` or leave ``1e-17`` where this one
    gives ``-1e-17``; printed, such entries read ``-0.`` on one machine and ``0.`` on another.
    Rounded past the round-off and with ``+ 0.0`` (which turns ``-0.0`` into ``0.0``), the printed
    output is the same everywhere.  Only for showing numbers: compute with the values themselves.

    Examples
    --------
    >>> import numpy as np
    >>> printable(np.array([-1e-17, -0.0, 0.25]))
    array([0.  , 0.  , 0.25])
    >>> f"{printable(-3e-13, 6):+.2%}"
    '+0.00%'
    """
    import numpy as np

    out = np.round(np.asarray(values, dtype=float), decimals) + 0.0
    return float(out) if out.ndim == 0 else out


def work_size(full: int, quick: int) -> int:
    """Pick a problem size: ``full`` normally, ``quick`` under the small-work switch.

    Examples
    --------
    >>> work_size(100, 10) in (100, 10)
    True
    """
    return quick if QUICK else full


def use_batch_backend() -> None:
    """Select matplotlib's non-interactive Agg backend unless a GUI/inline one is active.

    Jupyter kernels keep their inline backend; scripts and papermill runs
    without a display get Agg.
    """
    import matplotlib

    if "ipykernel" in os.environ.get("MPLBACKEND", "") or _in_notebook():
        return
    matplotlib.use("Agg")


def _in_notebook() -> bool:
    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - IPython ships with jupyterlab
        return False
    shell = get_ipython()
    return shell is not None and shell.__class__.__name__ == "ZMQInteractiveShell"
