"""tests/_shards.py: make unit's shards are a partition of the files, balanced by their weights."""

from __future__ import annotations

import itertools

import _shards
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

weights_st = st.dictionaries(
    st.text("abcdefgh", min_size=1, max_size=4), st.floats(0.0, 100.0), min_size=1, max_size=30
)


@given(weights=weights_st, n=st.integers(1, 4), extra=st.lists(st.text("xyz", min_size=1)))
def test_every_file_goes_to_exactly_one_shard_and_shards_are_within_one_file_of_even(
    weights, n, extra
):
    files = sorted(set(weights) | set(extra))
    shard = _shards.assign(files, n, weights)
    assert sorted(shard) == files and all(0 <= k < n for k in shard.values())
    w = {f: weights.get(f, _shards.default_weight(f, weights)) for f in files}
    load = [sum(w[f] for f in files if shard[f] == k) for k in range(n)]
    # list scheduling's bound: no shard exceeds the mean by more than the heaviest file
    assert max(load) <= sum(w.values()) / n + max(w.values()) + 1e-9


def test_the_assignment_is_the_same_in_every_process_whatever_the_order_of_the_files():
    weights = {f"f{i}": float(i % 5) for i in range(20)}
    files = list(weights) + ["new"]
    first = _shards.assign(files[:6], 2, weights)
    assert all(_shards.assign(p, 2, weights) == first for p in itertools.permutations(files[:6]))
    assert _shards.assign(reversed(files), 2, weights) == _shards.assign(files, 2, weights)


def test_lpt_is_optimal_on_a_case_small_enough_to_check_by_hand():
    weights = {"a": 7.0, "b": 5.0, "c": 4.0, "d": 3.0, "e": 1.0}
    shard = _shards.assign(weights, 2, weights)
    load = [sum(v for f, v in weights.items() if shard[f] == k) for k in range(2)]
    assert sorted(load) == [10.0, 10.0]  # a+d / b+c+e: the even split


@pytest.mark.parametrize("text", ["2/2", "-1/2", "1", "a/b", "0/0", ""])
def test_a_bad_shard_names_the_variable(text):
    with pytest.raises(ValueError, match="FRACGRASP_TEST_SHARD must be k/n"):
        _shards.parse_shard(text)


def test_the_shipped_weights_cover_most_of_the_unit_tier_and_name_real_files():
    weights = _shards.load_weights()
    candidates = set(_shards.candidate_files())
    tests = {f for f in candidates if f.startswith("tests/")}
    named = set(weights) & tests
    # a test file added since the table was measured counts as the median test file
    assert len(named) >= 0.8 * len(tests), sorted(tests - named)
    assert all(v >= 0 for v in weights.values())


def test_the_candidates_are_the_test_modules_and_the_package_modules():
    files = _shards.candidate_files()
    assert "tests/test_shards.py" in files and "fracgrasp/core/paths.py" in files
    assert "tests/conftest.py" not in files and "tests/_shards.py" not in files
    assert _shards.relative(_shards.ROOT / "tests" / "test_shards.py") == "tests/test_shards.py"
    assert _shards.relative(_shards.ROOT.parent) is None


@settings(max_examples=25)
@given(weights=weights_st, n=st.integers(1, 4), cut=st.integers(0, 30))
def test_a_group_of_files_goes_to_one_shard_and_the_shards_stay_balanced(weights, n, cut):
    files = sorted(weights)
    groups = [files[:cut:2], files[1:cut:2]]  # two disjoint groups, possibly empty
    shard = _shards.assign(files, n, weights, groups)
    assert sorted(shard) == files and all(0 <= k < n for k in shard.values())
    for g in groups:
        assert len({shard[f] for f in g}) <= 1, g
    # list scheduling's bound, a group counting as one file of its summed weight
    units = [sum(weights[f] for f in g) for g in groups] + [
        weights[f] for f in files if not any(f in g for g in groups)
    ]
    load = [sum(weights[f] for f in files if shard[f] == k) for k in range(n)]
    assert max(load) <= sum(units) / n + max(units) + 1e-9


def test_a_file_in_two_groups_is_refused():
    with pytest.raises(ValueError, match=r"groups: \['b'\] in more than one group"):
        _shards.assign(["a", "b", "c"], 2, {}, [("a", "b"), ("b", "c")])


def test_the_shared_groups_name_test_files_once_each():
    files = [f for g in _shards.SHARED for f in g]
    assert len(files) == len(set(files))
    assert set(files) <= set(_shards.candidate_files())
    shard = _shards.assign(_shards.candidate_files(), 2, _shards.load_weights(), _shards.SHARED)
    assert all(len({shard[f] for f in g}) == 1 for g in _shards.SHARED)
