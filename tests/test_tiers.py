"""tests/tiers.py: one property body as a default-tier test with few examples and a slow one."""

from __future__ import annotations

import pytest
from hypothesis import strategies as st
from tiers import property_tiers


def test_the_default_test_runs_at_most_its_examples_and_the_slow_one_all_of_them():
    seen: list[int] = []

    def body(x):
        seen.append(x)

    fast, full = property_tiers(body, st.integers(0, 10**6), examples=30, default=5)
    fast()
    n_fast = len(seen)
    full()
    assert 1 <= n_fast <= 5 and 5 < len(seen) - n_fast <= 30
    assert [m.name for m in getattr(full, "pytestmark", [])] == ["slow"]
    assert not getattr(fast, "pytestmark", [])


def test_a_default_that_is_not_below_the_examples_is_refused():
    with pytest.raises(ValueError, match="default must be between 0 and examples=10, got 10"):
        property_tiers(lambda x: None, st.integers(), examples=10, default=10)
