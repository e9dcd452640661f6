"""Property tests in two tiers: a few examples in the default tier, all of them in the slow one.

``make unit`` and ``make test`` run the default tier; ``make test-slow`` runs the slow tier.
A property whose many examples cost seconds keeps its class of bug caught by ``make unit`` with
its first examples, and its whole search in the slow tier: the same body, the same assertions.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest
from hypothesis import given, settings


def property_tiers(body: Callable, *strategies, examples: int, default: int, **named):
    """``(default_test, slow_test)``: ``body`` under ``@given(*strategies, **named)`` with
    ``default`` examples, and marked slow with all ``examples`` (hypothesis derandomized: the
    same examples every run, tests/conftest.py).  Bind both to ``test_*`` names of the module.
    """
    if not 0 < default < examples:
        raise ValueError(f"default must be between 0 and examples={examples}, got {default}")
    fast = settings(max_examples=default, deadline=None)(given(*strategies, **named)(body))
    full = settings(max_examples=examples, deadline=None)(given(*strategies, **named)(body))
    return fast, pytest.mark.slow(full)


def slow_except(values, keep) -> list:
    """``values`` for ``pytest.mark.parametrize``, each marked slow unless it is in ``keep``.

    The default tier runs the representatives ``keep``, the slow tier the others: every value
    runs in exactly one tier.  A value is one argument's, or a tuple of one value per argument
    name (``"a, b"``); ``keep`` must name values of ``values``.

    >>> [p if isinstance(p, int) else p.values for p in slow_except([1, 2, 3], [2])]
    [(1,), 2, (3,)]
    """
    values, keep = list(values), list(keep)
    missing = [k for k in keep if k not in values]
    if missing or not keep:
        raise ValueError(f"keep must be some of {values}, got {keep}")
    return [
        v
        if v in keep
        else pytest.param(*(v if isinstance(v, tuple) else (v,)), marks=pytest.mark.slow)
        for v in values
    ]
