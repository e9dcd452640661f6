"""The ramp reads the held onset's contact forces from the end of the probe that found it held
(kept by ``_probe``) instead of stepping that probe again: the same numbers, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fracgrasp.grasping.grasp import antipodal_grasp
from fracgrasp.physics import agreement
from fracgrasp.physics import simulation as physics

CYLINDER = {"kind": "cylinder", "radius": 0.01, "length": 0.04}


def _replaying_probe(run, state, load, stop=math.inf):
    """``_probe`` without keeping its end: the ramp then steps the onset's probe again."""
    run.restore(state)
    run.apply(load)
    moved = run.moved(physics.PROBE_STEPS, stop)
    return moved, not moved > stop


def _same(a, b) -> None:
    assert (a.status, a.reason, a.squeeze) == (b.status, b.reason, b.squeeze)
    for name in ("value", "candidate", "slip_time"):
        x, y = getattr(a, name), getattr(b, name)
        assert (math.isnan(x) and math.isnan(y)) or x == y, name
    for name in ("forces_local", "torsion", "cone_usage"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("case", ["twist", 0, 3])
def test_kept_probe_end_gives_the_replayed_forces(case, monkeypatch):
    if case == "twist":
        args = (antipodal_grasp(0.01, 0.5, max_normal_force=10.0), [0, 0, 0, 0, 0, 1], CYLINDER)
    else:
        grasp, shape, d, _ = agreement.study_case(0, case)
        args = (grasp, d, shape)
    calls = []
    moved = physics._Run.moved
    monkeypatch.setattr(physics._Run, "moved", lambda run, *a: calls.append(1) or moved(run, *a))
    kept = physics.simulate_max_wrench(*args)
    n_kept = len(calls)
    monkeypatch.setattr(physics, "_probe", _replaying_probe)
    replayed = physics.simulate_max_wrench(*args)
    _same(kept, replayed)
    assert kept.status == "ok" and n_kept == len(calls) - n_kept - 1  # one probe fewer stepped
    assert kept.forces_local is not replayed.forces_local  # two runs, not one result shared


def test_kept_ends_are_per_load_and_independent_of_the_run():
    g = antipodal_grasp(0.01, 0.5, max_normal_force=10.0)
    d_hat = np.array([0, 0, 0, 0, 0, 1.0])
    gm = physics.build_grasp_model(g, CYLINDER)
    ref, squeeze = physics._reference(g, d_hat, "all", 1.0)
    run = physics._Run(gm, d_hat, ref.value, np.asarray(ref.normal_forces), squeeze)
    run.squeeze_in(0.05 * ref.value, 200)
    run.moved(400)
    state = run.save()
    low, high = 0.3 * ref.value, 0.6 * ref.value
    for s in (low, high):
        moved, whole = physics._probe(run, state, s)
        assert whole and moved <= physics.SLIP_DISPLACEMENT  # both held: both kept
    assert run.rest_from is state and set(run.rest) == {low, high}
    f_low, f_high = run.rest[low][0], run.rest[high][0]  # (tip_forces, cone_usage) kept per load
    # the twist grows with the load: a kept end belongs to its own load ...
    assert abs(f_high[0][:, :2]).sum() > 1.5 * abs(f_low[0][:, :2]).sum()
    # ... and equals stepping that probe again, whatever the run did in between
    run.restore(state)
    run.apply(low)
    run.moved(physics.PROBE_STEPS)
    np.testing.assert_array_equal(physics.tip_forces(gm, run.d)[0], f_low[0])
    np.testing.assert_array_equal(physics.cone_usage(gm, run.d), run.rest[low][1])
    # a probe from another state starts a new set
    other = run.save()
    physics._probe(run, other, low)
    assert run.rest_from is other and set(run.rest) == {low}
