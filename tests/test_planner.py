"""Planner (§V.B.3, Fig. 9): object models, candidate grasps, Q maps, recommendation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from grasp_factories import crs_world_jacobian, table2
from hypothesis import given, settings
from hypothesis import strategies as st

import fracgrasp as fg
from fracgrasp.grasping.quality import contact_forces

BEND = [0, 0, 0, 1.0, 0, 0]
TWIST = [0, 0, 0, 0, 0, 1.0]


def test_bending_a_round_beam_closed_form():
    """Fingers closing across the bending plane (azimuth 90 deg) at arm l: one finger pushes f,
    the other's friction adds mu f r, so M* = f (l + mu r) (generator along the axis, n_s = 16)."""
    r, mu, f = 0.003, 0.25, 10.0
    beam = fg.Beam("circle", r, 0.05)
    sites = beam.sites(5, max_arm=0.005)
    qm = fg.quality_map(
        sites,
        mu,
        {"bend": BEND, "twist": TWIST},
        f,
        [math.pi / 2],
        options=fg.MapOptions(n_sides=16),
    )
    arms = np.array([s.parameter for s in sites])
    assert np.allclose(qm.ratios[:, 0, 0, 0], f * (arms + mu * r), rtol=1e-9)
    assert np.allclose(qm.ratios[:, 0, 0, 1], 2 * mu * f * r, rtol=1e-9)  # twist: arm-independent
    rec = qm.recommend()
    assert rec.strategy == "bend" and rec.index[0] == len(sites) - 1  # the longest arm
    assert rec.normal_force_needed == pytest.approx(f / qm.ratios[-1, 0, 0, 0])


def test_fruit_body_twists_better_than_stem_by_the_radius_ratio():
    R, rho, mu, f = 0.035, 0.0015, 0.3, 10.0
    fruit = fg.Fruit(R, rho, 0.01)
    sites = fruit.stem_sites(2) + fruit.body_sites(1, max_elevation_rad=0.0)
    qm = fg.quality_map(sites, mu, {"twist": TWIST}, f, options=fg.MapOptions(n_sides=16))
    stem, body = qm.ratios[0, 0, 0, 0], qm.ratios[2, 0, 0, 0]
    assert body / stem == pytest.approx(R / rho, rel=1e-9)
    assert body == pytest.approx(2 * mu * f * R, rel=1e-9)
    assert fg.quality_map(sites, mu, {"twist": TWIST}, f).recommend().part == "body"


def test_square_support_points():
    sq = fg.Beam("square", 0.007, 0.1)
    assert sq.support(0.0) == pytest.approx((0.0035, 0.0))
    assert sq.support(math.pi / 4) == pytest.approx((0.0035 * math.sqrt(2), 0.0), abs=1e-15)
    h, e = sq.support(math.radians(30))
    assert h == pytest.approx(0.0035 * (math.cos(math.radians(30)) + math.sin(math.radians(30))))
    assert e == pytest.approx(0.0035 * (math.cos(math.radians(30)) - math.sin(math.radians(30))))


def test_square_beam_map_uses_per_azimuth_contacts():
    sq = fg.Beam("square", 0.007, 0.1)
    az = np.radians([0.0, 30.0])
    qm = fg.beam_quality_map(
        fg.BeamSites(sq, 2, max_arm=0.03), table2("wood"), {"bend": BEND}, 10.0, az
    )
    for j, a in enumerate(az):
        single = fg.quality_map(
            sq.sites(2, 0.03, azimuth_rad=a),
            table2("wood"),
            {"bend": BEND},
            10.0,
            [a],
            options=fg.MapOptions(method="lp"),
        )
        assert np.allclose(qm.ratios[:, j], single.ratios[:, 0], rtol=1e-7)


@pytest.mark.slow
@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 10_000), square=st.booleans())
def test_fast_map_equals_lp_and_cvxpy_maps(seed, square):
    rng = np.random.default_rng(seed)
    mxx, myy = rng.uniform(0.15, 0.5, size=2)
    friction = fg.AnisotropicFriction(mxx, rng.uniform(-0.3, 0.3) * min(mxx, myy), myy)
    tasks = {f"t{i}": np.concatenate([np.zeros(3), rng.normal(size=3)]) for i in range(3)}
    az, rolls = rng.uniform(0, 2 * np.pi, 3), rng.uniform(0, np.pi, 2)
    if square:
        obj_sites = fg.Beam("square", 0.007, 0.05).sites(2, 0.03)
    else:
        obj_sites = fg.Fruit(0.03, 0.002, 0.01).sites(1, 2)
    fast = fg.quality_map(obj_sites, friction, tasks, 8.0, az, rolls, fg.MapOptions(n_sides=7))
    lp_opts = fg.MapOptions(n_sides=7, method="lp")
    lp = fg.quality_map(obj_sites, friction, tasks, 8.0, az, rolls, lp_opts)
    assert fast.method == "support" and lp.method == "lp"
    assert np.allclose(fast.ratios, lp.ratios, rtol=1e-6, atol=1e-12)
    cv = fg.quality_map(
        obj_sites[:1], friction, tasks, 8.0, az[:1], rolls[:1], fg.MapOptions(7, method="cvxpy")
    )
    assert np.allclose(cv.ratios, fast.ratios[:1, :1, :1], rtol=1e-6, atol=1e-10)


def test_frictionless_candidates_get_zero_and_the_frame_has_every_candidate():
    sites = fg.Beam("circle", 0.003, 0.05).sites(3, 0.005)
    qm = fg.quality_map(sites, 0.0, {"bend": BEND}, 10.0, np.radians([0, 90]), np.radians([0, 45]))
    assert not qm.closure.any() and np.all(qm.Q == 0)
    df = qm.to_frame()
    assert len(df) == qm.n_candidates == 12 and set(df.columns) >= {"Q", "binding", "ratio_bend"}


def test_bruise_limit_in_the_recommendation():
    fruit = fg.Fruit(0.035, 0.0015, 0.01)
    qm = fg.quality_map(
        fruit.body_sites(2),
        table2("tomato"),
        {"twist": [0, 0, 0, 0, 0, 0.2]},
        10.0,
        rolls_rad=np.radians([0, 90]),
    )
    rec = qm.recommend(bruise_limit=20.0)
    assert rec.within_bruise_limit == (rec.normal_force_needed <= 20.0)
    assert rec.normal_force_needed == pytest.approx(10.0 / rec.ratio)
    assert "bruise limit" in str(rec)


def test_actuator_limits_take_the_batched_simplex_with_the_closed_form():
    J = crs_world_jacobian()
    site = fg.Beam("circle", 0.003, 0.05).sites(1, 0.005)
    qm = fg.quality_map(
        site,
        0.3,
        {"twist": TWIST},
        10.0,
        options=fg.MapOptions(jacobian=J, actuator_limits=[2.0, 2.0], n_sides=16),
    )
    assert qm.method == "simplex"
    assert qm.ratios[0, 0, 0, 0] == pytest.approx(2 * 0.3 * 2.0 * 0.003, rel=1e-7)


def test_total_force_budget_takes_the_batched_simplex_with_the_closed_form():
    """Twisting a round beam under a 15 N budget (below 2 x 10 N per finger): mu r F_total."""
    site = fg.Beam("circle", 0.003, 0.05).sites(1, 0.005)
    qm = fg.quality_map(
        site,
        0.3,
        {"twist": TWIST},
        10.0,
        options=fg.MapOptions(max_total_normal_force=15.0, n_sides=16),
    )
    assert qm.method == "simplex"
    assert qm.ratios[0, 0, 0, 0] == pytest.approx(0.3 * 0.003 * 15.0, rel=1e-7)


@pytest.mark.parametrize("task", ["bend", "twist"])
def test_normal_force_needed_is_the_least_largest_squeeze(task):
    """f_max / ratio (homogeneity of the force polytope) equals the least-max-normal-force LP of
    contact_forces at the recommended grasp -- an independent program."""
    fruit = fg.Fruit(0.035, 0.0015, 0.01)
    tasks = {"bend": [0, 0, 0, 0.08, 0, 0], "twist": [0, 0, 0, 0, 0, 0.16]}
    qm = fg.quality_map(
        fruit.sites(2, 3),
        table2("tomato"),
        tasks,
        10.0,
        np.radians([0, 60, 90]),
        np.radians([0, 45, 90]),
        options=fg.MapOptions(n_sides=9),
    )
    rec = qm.recommend(strategies=[task])
    site = qm.sites[rec.index[0]]
    g = site.world_grasp(
        table2("tomato"), rec.azimuth_rad, rec.roll_rad, max_normal_force=10.0, n_sides=9
    )
    need = contact_forces(g, tasks[task], objective="max", components="moment")
    assert need.status in ("ok", "limit")
    assert rec.normal_force_needed == pytest.approx(need.max_normal_force, rel=1e-6)


def test_task_summary_of_the_round_beam_closed_form():
    """f (l + mu r) at the longest arm; isotropic friction: the roll changes nothing."""
    r, mu, f = 0.003, 0.25, 10.0
    sites = fg.Beam("circle", r, 0.05).sites(4, max_arm=0.005)
    qm = fg.quality_map(
        sites,
        mu,
        {"bend": BEND},
        f,
        np.radians([0, 90, 180]),
        np.radians([0, 30, 60]),
        options=fg.MapOptions(n_sides=16),
    )
    s = qm.task_summary("bend")
    assert s["index"][0] == 3 and s["parameter"] == pytest.approx(0.005)
    assert s["ratio"] == pytest.approx(f * (0.005 + mu * r), rel=1e-6)
    assert s["roll_change"] < 0.02 and s["roll_max"] == pytest.approx(s["ratio"])
    assert np.all(np.diff(s["by_site"]) > 0)  # longer arm, more bending
    with pytest.raises(ValueError, match="task"):
        qm.task_summary("twist")
    with pytest.raises(ValueError, match="parts"):
        qm.task_summary("bend", parts=("body",))


# -- tasks with a pull: the axial force row prescribed (issue 18) ------------------------------

PULL = [0, 0, -1.0, 0, 0, 0]


def _sphere_map(tasks, mu=0.5, f=10.0, n_sides=64, method="auto", rolls=None):
    fruit = fg.Fruit(0.03, 0.001, 0.02)
    sites = fruit.sites(2, 3)
    opts = fg.MapOptions(n_sides=n_sides, components="axial_moment", method=method)
    az = np.linspace(0.0, math.pi, 3, endpoint=False)
    rolls = np.linspace(0.0, math.pi, 4, endpoint=False) if rolls is None else rolls
    return fg.quality_map(sites, mu, tasks, f, az, rolls, opts)


AXIAL_TASKS = {
    "pull": PULL,
    "twist_and_pull": [0, 0, -20.0, 0, 0, 0.15],
    "bend_and_pull": [0, 0, -5.0, 0.08, 0, 0],
    "bend_twist_and_pull": [0, 0, -5.0, 0.05, 0, 0.1],
}


# the pull alone and with both moments in the default tier; with one moment in the slow tier
@pytest.mark.parametrize(
    "names",
    [
        ("pull", "bend_twist_and_pull"),
        pytest.param(("twist_and_pull", "bend_and_pull"), marks=pytest.mark.slow),
    ],
)
def test_axial_rows_map_agrees_with_one_lp_per_candidate(names):
    """The batched simplex on (F_z, M) at every azimuth against one HiGHS LP per candidate."""
    tasks = {n: AXIAL_TASKS[n] for n in names}
    fast = _sphere_map(tasks, n_sides=8)
    slow = _sphere_map(tasks, n_sides=8, method="lp")
    assert fast.method == "simplex" and slow.method == "lp"
    assert np.all(fast.ratios > 0)
    assert np.allclose(fast.ratios, slow.ratios, rtol=1e-8, atol=1e-12)


def test_pull_and_twist_and_pull_on_the_equator_are_the_friction_cone():
    """Fingers on the equator (normals through the centre) carry a pull and a twist by friction
    alone: each tip needs F / 2 along the stem and M_t / (2 r) around it, so with a circular cone
    lambda = 2 mu f / ||(F, M_t / r)||, the hand's force of eq. (9)'s weighted norm with l_t = r;
    an inscribed pyramid gives between cos(pi / n_s) of that and all of it, all of it at roll 0
    for the pull (a generator along the stem)."""
    mu, f, r, n = 0.5, 10.0, 0.03, 64
    F, Mt = 20.0, 0.15
    qm = _sphere_map({"pull": PULL, "twist_and_pull": [0, 0, -F, 0, 0, Mt]}, mu, f, n)
    equator = [i for i, s in enumerate(qm.sites) if s.part == "body" and s.parameter == 0.0]
    (i,) = equator
    assert np.allclose(qm.ratios[i, :, 0, 0], 2 * mu * f, rtol=1e-9)  # every azimuth
    lam = 2 * mu * f / math.hypot(F, Mt / r)
    tp = qm.ratios[i, :, :, 1]
    assert np.all(tp <= lam * (1 + 1e-9)) and np.all(tp >= lam * math.cos(math.pi / n) * (1 - 1e-9))
    # and no candidate pulls harder than the two cones allow
    assert np.all(qm.ratios[..., 0] <= 2 * mu * f * (1 + 1e-9))


def test_a_pull_from_a_horizontal_grasp_is_carried_by_friction_alone():
    """On the stem and the equator the closing line is horizontal through the axis: unequal
    squeezes would bend the stem, so the pads squeeze alike and only friction pulls, and the
    ratio scales with mu.  A tilted body grasp is not linear in mu: there the friction's moment
    about O must be cancelled by unequal squeezes."""
    a = _sphere_map({"pull": PULL}, mu=0.4, n_sides=8)
    b = _sphere_map({"pull": PULL}, mu=0.6, n_sides=8)
    flat = [i for i, s in enumerate(a.sites) if s.part == "stem" or s.parameter == 0.0]
    tilted = [i for i in range(len(a.sites)) if i not in flat]
    assert len(flat) == 3 and tilted
    assert np.allclose(b.ratios[flat], 1.5 * a.ratios[flat], rtol=1e-9)
    assert not np.allclose(b.ratios[tilted], 1.5 * a.ratios[tilted], rtol=1e-3)


def test_mixed_rows_map_is_the_maps_of_each_kind():
    """One map with per-task rows equals a moment map and an axial map of the same candidates."""
    fruit = fg.Fruit(0.03, 0.001, 0.02)
    sites = fruit.sites(2, 3)
    az = np.linspace(0.0, math.pi, 3, endpoint=False)
    rolls = np.linspace(0.0, math.pi, 3, endpoint=False)
    tasks = {"bend": [0, 0, 0, 0.05, 0, 0], "pull": PULL, "twist": [0, 0, 0, 0, 0, 0.1]}
    mixed = fg.quality_map(
        sites, 0.4, tasks, 10.0, az, rolls,
        fg.MapOptions(n_sides=8, task_components=(("pull", "axial_moment"),)),
    )  # fmt: skip
    moment = fg.quality_map(
        sites,
        0.4,
        {k: tasks[k] for k in ("bend", "twist")},
        10.0,
        az,
        rolls,
        fg.MapOptions(n_sides=8),
    )
    axial = _sphere_map({"pull": PULL}, mu=0.4, n_sides=8, rolls=rolls)
    assert mixed.task_components == ("moment", "axial_moment", "moment")
    assert mixed.components_of("pull") == "axial_moment" and mixed.components_of("bend") == "moment"
    assert np.allclose(mixed.ratios[..., [0, 2]], moment.ratios, rtol=1e-12)
    assert np.allclose(mixed.ratios[..., 1], axial.ratios[..., 0], rtol=1e-12)
    assert np.array_equal(mixed.Q, np.min(mixed.ratios, axis=-1))


def test_axial_rows_are_named_in_errors():
    with pytest.raises(ValueError, match="task_components names tasks"):
        fg.quality_map(
            fg.Fruit(0.03, 0.001, 0.02).sites(1, 2), 0.4, {"pull": PULL}, 10.0,
            options=fg.MapOptions(task_components=(("twist", "axial_moment"),)),
        )  # fmt: skip
    with pytest.raises(ValueError, match="components must be one of"):
        fg.MapOptions(task_components=(("pull", "sideways"),))
    with pytest.raises(ValueError, match="takes three or six rows"):
        _sphere_map({"pull": PULL}, method="support")


# -- the planner's memo (issue 21 §3: a crop plan asks some maps twice) ---------------------------


def _counting(monkeypatch, name):
    from fracgrasp.grasping import planner

    calls = []
    inner = getattr(planner, name)
    monkeypatch.setattr(planner, name, lambda *a, **k: calls.append(1) or inner(*a, **k))
    planner._SOLVED.store.clear()
    planner._CANONICAL.store.clear()
    return calls


def test_a_map_asked_again_is_answered_from_the_memo_and_only_the_same_question_is(monkeypatch):
    calls = _counting(monkeypatch, "_solve_map")
    fruit = fg.Fruit(0.035, 0.0015, 0.010)
    sites, az, rolls = fruit.sites(2, 2), [0.0, 0.9], [0.0, 1.1, 2.0]
    m1, m2 = table2("tomato"), fg.AnisotropicFriction(0.3, 0.0, 0.25)
    tasks = {"bend": [0, 0, 0, 0.05, 0, 0], "twist": [0, 0, 0, 0, 0, 0.02]}
    first = fg.quality_map(sites, m1, tasks, 10.0, az, rolls)
    assert len(calls) == 1
    again = fg.quality_map(fruit.sites(2, 2), m1, tasks, 10.0, az, rolls)  # new, equal objects
    signed = {"bend": [0, 0, -0.0, 0.05, 0, 0], "twist": [-0.0, 0, 0, 0, 0, 0.02]}
    zero_sign = fg.quality_map(sites, m1, signed, 10.0, az, rolls)  # a zero's sign asks the same
    assert len(calls) == 1
    for qm in (again, zero_sign):
        np.testing.assert_array_equal(qm.ratios, first.ratios)
    other = [
        fg.quality_map(sites, m2, tasks, 10.0, az, rolls),  # other friction
        fg.quality_map(sites, m1, {**tasks, "bend": [0, 0, 0, 0.05, 1e-4, 0]}, 10.0, az, rolls),
        fg.quality_map(sites, m1, tasks, 12.0, az, rolls),  # another finger limit
        fg.quality_map(sites, m1, tasks, 10.0, az, rolls, fg.MapOptions(n_sides=9)),
    ]
    assert len(calls) == 1 + len(other)
    for qm in other:
        assert not np.array_equal(qm.ratios, first.ratios)
    # each answer from the memo is the one a fresh solve gives, bit for bit
    from fracgrasp.grasping import planner

    planner._SOLVED.store.clear()
    planner._CANONICAL.store.clear()
    np.testing.assert_array_equal(
        fg.quality_map(sites, m1, tasks, 10.0, az, rolls).ratios, first.ratios
    )
    first.ratios[...] = 0.0  # a caller changing its map does not change the memo's answer
    np.testing.assert_array_equal(
        fg.quality_map(sites, m1, tasks, 10.0, az, rolls).ratios, again.ratios
    )


def test_stem_sites_of_one_round_stem_share_their_canonical_grasps(monkeypatch):
    from fracgrasp.grasping import planner

    made = []
    inner = planner.GraspSite.canonical_grasp
    monkeypatch.setattr(
        planner.GraspSite,
        "canonical_grasp",
        lambda self, *a, **k: made.append(1) or inner(self, *a, **k),
    )
    planner._CANONICAL.store.clear()
    fruit = fg.Fruit(0.035, 0.0015, 0.010)
    sites, rolls = fruit.sites(4, 2), [0.0, 1.0, 2.0]
    assert len({s.contacts.tobytes() for s in sites[:4]}) == 1  # the stem's sites: one pair
    qm = fg.quality_map(sites, 0.4, {"twist": TWIST}, 10.0, [0.0], rolls)
    assert len(made) <= (1 + 2) * len(rolls) < len(sites) * len(rolls)
    # the same answer as one LP per candidate
    lp = fg.quality_map(
        sites, 0.4, {"twist": TWIST}, 10.0, [0.0], rolls, fg.MapOptions(method="lp")
    )
    np.testing.assert_allclose(qm.ratios, lp.ratios, rtol=1e-7)


def test_the_memo_drops_its_oldest_answer_beyond_its_size():
    from fracgrasp.grasping import planner

    memo = planner._Memo(2)
    for k in "abc":
        assert memo.get(k, lambda k=k: k.upper()) == k.upper()
    assert list(memo.store) == ["b", "c"]
    assert memo.get("b", lambda: "new") == "B" and memo.get(None, lambda: "x") == "x"
