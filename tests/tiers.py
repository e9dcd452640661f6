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
