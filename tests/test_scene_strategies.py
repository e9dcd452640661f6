"""The scene plan scores every strategy of the harvest plan, on the row's failure model (issue 18).

Closed forms (a pull's force row at O and at O₂, its stretch), the scene's strategies against
the plan's, the paper rows unchanged, the Monte Carlo on the abscission joint, the pulls'
Monte Carlo against independent LPs, and the report's P(success), grasp, Q and strategy of one
strategy.
"""

import dataclasses
import math

import numpy as np
import pytest
from tiers import slow_except

import fracgrasp as fg
from fracgrasp.crop import models
from fracgrasp.crop import strategies as crop_strategies
from fracgrasp.crop import table as crops
from fracgrasp.crop.detachment import strategy_loads
from fracgrasp.grasping.quality import max_wrench
from fracgrasp.harvest import plan as harvest
from fracgrasp.harvest import scene_plan as spn
from fracgrasp.harvest.strategies import strategy_candidates
from fracgrasp.mechanics.materials import load_materials
from fracgrasp.scene import collisions as co
from fracgrasp.scene import failure_point as fp
from fracgrasp.scene import plant as sc
from fracgrasp.scene import uncertainty as un

TINY = {"map_positions": 4, "map_orientations": 4, "n_sides": 8}
ROWS = {rec.name: rec for rec in crops.read_crop_table()}


def row(name: str, **overrides):
    return crops.validate_parameters({**ROWS[name].validate().raw, **TINY, **overrides})


def paper_row(material: str):
    """A crop row of a Table 1 material (the tomato row's geometry and limits)."""
    mat = load_materials()[material]
    cols = {
        "behaviour": mat.behaviour,
        "youngs_modulus_MPa": mat.E / 1e6,
        "ultimate_strength_MPa": mat.ultimate_strength / 1e6,
        "yield_strength_MPa": None if mat.yield_strength is None else mat.yield_strength / 1e6,
        "poisson_ratio": mat.poisson_ratio,
        "shear_modulus_MPa": None if mat.poisson_ratio is not None else mat.shear_modulus / 1e6,
    }
    return row("tomato", **cols)


def isolated(m):
    return sc.scene_from_dict({"name": "isolated"}, m.fruit)


def fruit_weight(m, g=9.81) -> float:
    """m g of the row's fruit, N: a spheroid of the scene's density."""
    f = m.fruit
    return sc.DEFAULT_FRUIT_DENSITY * 4.0 / 3.0 * math.pi * f.body_radius**2 * f.polar * g


# every row's whole set in the default tier, the paper set of an abscission row and a beam's
# there too (the other rows' paper sets, a subset of the same rule's choice, in the slow tier)
@pytest.mark.parametrize(
    "strategies, name",
    slow_except(
        [(s, n) for s in ("all", "paper") for n in sorted(ROWS)],
        [("all", n) for n in sorted(ROWS)] + [("paper", "apple"), ("paper", "tomato")],
    ),
)
def test_the_scene_scores_the_plans_strategies_with_their_rows(name, strategies):
    m = models.crop_models(ROWS[name].validate())
    plan = {s.strategy: s for s in strategy_candidates(m, strategies) if s.scored}
    given = crop_strategies.scored_tasks(strategy_candidates(m, strategies))
    failure = fp.scene_failure(isolated(m), m, strategies, given)
    assert list(failure.strategies) == list(plan)
    for k, s in plan.items():
        assert np.array_equal(failure.strategies[k], s.wrench)
        assert (failure.components[k], failure.feasible[k]) == (s.components, s.feasible)
    # the scene's own choice (no plan given, or at a peduncle): each task is the row's load of
    # its stem model, with the force row prescribed exactly when it pulls
    loads = strategy_loads(m.params)
    joint = m.params.failure_model == "abscission"
    for k, t in crop_strategies.scored_strategy_tasks(m.params, m.task, strategies).items():
        assert t.components == ("axial_moment" if t.wrench[2] else "moment")
        if k in ("bend", "twist", "bend+twist") and not joint:
            assert np.array_equal(t.wrench, models.strategy_tasks(m.task)[k])
        elif t.feasible:
            assert np.array_equal(
                t.wrench, loads[{"bend+twist": "bend_and_twist"}.get(k, k)].wrench
            )


@pytest.mark.parametrize("name", sorted(ROWS))
def test_one_strategy_load_is_that_of_all_of_them(name):
    p = ROWS[name].validate()
    for key, load in strategy_loads(p).items():
        assert repr(models.strategy_load(p, key)) == repr(load)


def test_a_pull_at_the_pedicel_is_the_strategys_force_along_the_stem_less_the_weight():
    m = models.crop_models(row("apple"))  # the abscission joint: F = sigma_t pi a^2
    joint = m.params.abscission_joint()
    F = joint.tensile_strength * math.pi * joint.radius**2
    s = isolated(m)
    f = fp.scene_failure(s, m)
    assert f.stem_model == "abscission" and f.components["pull"] == "axial_moment"
    w = f.tasks["pull"]
    # the fruit hangs below O: its weight already pulls the pedicel with m g
    np.testing.assert_allclose(w, [0, 0, -F + fruit_weight(m), 0, 0, 0], rtol=1e-12, atol=1e-15)
    weightless = dataclasses.replace(s, fruit_density=0.0)
    w0 = fp.scene_failure(weightless, m).tasks["pull"]
    np.testing.assert_allclose(w0, [0, 0, -F, 0, 0, 0], rtol=1e-12, atol=0)
    # the moment tasks keep free force rows (their map prescribes moments only)
    assert np.all(f.tasks["bend"][:3] == 0)
    # the motion: no turn, the stretch F l / (E A) away from O (down the stem)
    axis, angle, _ = f.motions["pull"]
    p = m.params
    stretch = F * p.stem_length / (p.material().E * math.pi * p.section().c ** 2)
    assert angle == 0.0
    np.testing.assert_allclose(f.motions["pull"].shift, [0, 0, -stretch], rtol=1e-12)


def test_a_pull_at_the_peduncle_is_the_peduncles_section():
    m = models.crop_models(row("apple"))  # an abscission row: at O2 the peduncle is a beam
    truss = sc.load_scene("truss_harvest", m.fruit)
    f = fp.scene_failure(truss, m)
    assert f.stem_model == "uniform" and f.params.stem_radius == truss.peduncle_radius
    F = m.params.material().S_u * math.pi * truss.peduncle_radius**2  # brittle: S_u pi r^2
    d = truss.peduncle_axis
    w = f.tasks["pull"]
    # a pull along the peduncle, away from O2 (its weight hangs across it: no axial part)
    np.testing.assert_allclose(w[:3], F * d, rtol=1e-12, atol=1e-12 * F)
    np.testing.assert_allclose(w[3:], -truss.gravity_moment(), rtol=1e-12)
    shift = f.motions["pull"].shift
    E = m.params.material().E
    np.testing.assert_allclose(
        shift, F * truss.peduncle_lever / (E * math.pi * truss.peduncle_radius**2) * d
    )


def test_the_pull_motion_is_followed_by_the_collision_filter():
    m = models.crop_models(row("tomato"))
    s = isolated(m)
    f = fp.scene_failure(s, m)
    mo = f.motions["twist_and_pull"]
    pts = fp.motion_points(mo, 4)
    assert pts[0] == (0.0, 0.0) and pts[-1] == (mo.angle, 1.0)
    end = fp.motion_step(mo, mo.angle, 1.0, s.origin)
    turn = fp.motion_step(fp.FailureMotion(mo.axis, mo.angle, 0.0), mo.angle, 1.0, s.origin)
    np.testing.assert_allclose(end.translation - turn.translation, mo.shift, atol=1e-15)
    np.testing.assert_allclose(end.rotation, turn.rotation, atol=0)
    # a plain (axis, angle, limit) motion is the rotation it always was
    plain = (mo.axis, mo.angle, mo.limit)
    assert fp.motion_words(plain, 0.5, 0.5) == "29 deg"
    assert fp.motion_words(f.motions["pull"], 0.0, 0.5).endswith(" mm")


def _today_tasks(scene, p, task=None):
    """The scene tasks as the paper-only scene computed them (strategy_tasks of eq. 9, turned)."""
    q = fp.failure_section(scene, p)
    task = models.failure_task(q) if task is None or q is not p else task
    Mg = scene.gravity_moment()
    if scene.failure_point == "pedicel":
        b, t = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    else:
        t = scene.peduncle_axis
        b = np.cross(t, [0, 0, 1.0])
        b = b / np.linalg.norm(b)
        b = -b if b @ Mg < 0 else b
    return task, {
        n: np.concatenate([np.zeros(3), w[3] * b + w[5] * t - Mg])
        for n, w in models.strategy_tasks(task).items()
    }


# each material and each scene once in the default tier (the diagonal), the rest slow
@pytest.mark.parametrize(
    "scene, material",
    slow_except(
        [
            (s, m)
            for s in ("", "truss_neighbours", "truss_harvest")
            for m in ("tomato", "steel", "wood")
        ],
        [("", "steel"), ("truss_neighbours", "wood"), ("truss_harvest", "tomato")],
    ),
)
def test_paper_rows_with_the_paper_strategies_are_unchanged(material, scene):
    m = models.crop_models(paper_row(material))
    s = sc.load_scene(scene, m.fruit) if scene else isolated(m)
    f = fp.scene_failure(s, m, "paper")
    _, today = _today_tasks(s, m.params, m.task)
    assert list(f.tasks) == list(today)
    for n in today:
        assert np.array_equal(f.tasks[n], today[n])
        assert not f.motions[n].shift.any() and f.components[n] == "moment"
    qm, grasped, _ = fp.scene_map(s, f, m.friction.model, m.finger_force_limit, 4, 4)
    plain = {n: tuple(mo) for n, mo in f.motions.items()}
    a = co.check_candidates(s, qm, m.gripper, f.motions, grasped)
    b = co.check_candidates(s, qm, m.gripper, plain, grasped)
    assert np.array_equal(a.ok, b.ok) and np.array_equal(a.reasons, b.reasons)
    # every Monte Carlo sample's tasks are the paper-only ones of the sample's row
    sampling = un.crop_sampling(m, s, qm)
    for radius, strength in ((1.0, 1.0), (0.93, 1.1), (1.05, 0.8)):
        q = un._scaled_params(m.params, radius, strength)
        sc_q = s
        if s.failure_point == "peduncle":
            sc_q = dataclasses.replace(s, peduncle_radius=s.peduncle_radius * radius)
        task, expect = _today_tasks(sc_q, q)
        got = sampling.tasks(radius, strength, 1.0)
        if got is None:  # a truss that its weight would break: rejected as before
            assert np.linalg.norm(sc_q.gravity_moment()) >= task.failure.pure_bending_moment
            continue
        expect = expect if task.feasible else {}
        assert list(got) == [n for n in qm.task_names if n in expect]
        for n in got:
            assert np.array_equal(got[n], expect[n])


def test_the_monte_carlo_rescales_the_abscission_joint():
    m = models.crop_models(row("apple"))
    s = isolated(m)
    f = fp.scene_failure(s, m)
    qm, _, _ = fp.scene_map(s, f, m.friction.model, m.finger_force_limit, 4, 4)
    sampling = un.crop_sampling(m, s, qm)
    joint = m.params.abscission_joint()
    W = fruit_weight(m)
    k, r = 1.3, 0.9  # strength and stem (and joint) radius factors
    got = sampling.tasks(r, k, 1.0)
    F = k * joint.tensile_strength * math.pi * (r * joint.radius) ** 2
    np.testing.assert_allclose(got["pull"][2], -F + W, rtol=1e-12)
    nominal = sampling.tasks(1.0, 1.0, 1.0)
    assert list(nominal) == list(qm.task_names)  # bend, pull, twist_and_pull (bend_and_pull: bend)
    for n in qm.task_names:  # the nominal sample is the map's task
        np.testing.assert_allclose(nominal[n], qm.tasks[qm.task_names.index(n)], rtol=1e-12)
    # the joint's pure bend, sigma_t pi a^3 / 4, scales as k r^3 (Δ still allows it)
    Mb = joint.tensile_strength * math.pi * joint.radius**3 / 4
    np.testing.assert_allclose(nominal["bend"][3], Mb, rtol=1e-12)
    np.testing.assert_allclose(got["bend"][3], k * r**3 * Mb, rtol=1e-12)
    # a bigger fruit weighs more on the pedicel: the pull's row follows it
    big = sampling.tasks(1.0, 1.0, 1.2)
    np.testing.assert_allclose(big["pull"][2], nominal["pull"][2] + (1.2**3 - 1) * W, rtol=1e-9)


@pytest.mark.parametrize("scene", ["", "truss_harvest"])
def test_pull_monte_carlo_at_zero_spread_is_the_nominal_map(scene):
    m = models.crop_models(row("tomato"))
    s = sc.load_scene(scene, m.fruit) if scene else isolated(m)
    f = fp.scene_failure(s, m)
    qm, _, _ = fp.scene_map(s, f, m.friction.model, m.finger_force_limit, 4, 4)
    assert any(qm.components_of(n) == "axial_moment" for n in qm.task_names)
    cand = np.argwhere(np.ones(qm.Q.shape, bool))
    samp = un.crop_sampling(m, s, qm)
    rm = samp.robust_map(un.Uncertainty(), un.MonteCarlo(2, 0, cand))
    nominal = qm.normal_force_needed[tuple(cand.T)]
    for t, n in enumerate(qm.task_names):
        if not f.feasible[n]:  # a relaxed task: scored in the map, never a success
            assert np.all(rm.need[:, :, t] == np.inf)
            continue
        for row_ in rm.need[:, :, t]:
            fin = np.isfinite(nominal[:, t])
            assert np.array_equal(np.isfinite(row_), fin), n
            np.testing.assert_allclose(row_[fin], nominal[fin, t], rtol=1e-9)


def test_pull_monte_carlo_batched_per_sample_and_highs_agree():
    m = models.crop_models(row("cucumber"))
    s = isolated(m)
    f = fp.scene_failure(s, m)
    qm, _, _ = fp.scene_map(s, f, m.friction.model, m.finger_force_limit, 4, 4)
    pulls = [n for n in qm.task_names if qm.components_of(n) == "axial_moment"]
    sub = un.task_subset(qm, pulls)
    u = un.Uncertainty(0.15, 0.1, 0.1, 0.1)
    cand = np.argwhere(np.ones(qm.Q.shape, bool))[::3]
    samp = un.crop_sampling(m, s, sub)
    new = samp.robust_map(u, un.MonteCarlo(5, 4, cand))
    old = samp.robust_map(u, un.MonteCarlo(5, 4, cand, batched=False))
    assert np.array_equal(np.isfinite(new.need), np.isfinite(old.need))
    fin = np.isfinite(new.need)
    np.testing.assert_allclose(new.need[fin], old.need[fin], rtol=1e-9)
    # independent: one HiGHS LP on the sample's world grasp (eq. 15, F_z and M prescribed)
    draws = u.draw(np.asarray(samp.friction), 5, 4)
    kw = fg.MapOptions(n_sides=m.params.n_sides).grasp_kwargs(qm.max_normal_force)
    checked = 0
    for n in range(5):
        z = float(draws["size"][n])
        sites = samp.sites(z)
        model = fg.AnisotropicFriction(*draws["friction"][n])
        tasks = samp.tasks(float(draws["radius"][n]), float(draws["strength"][n]), z)
        for c, (i, j, k) in enumerate(cand[:6]):
            g = sites[i].world_grasp(model, qm.azimuths_rad[j], qm.rolls_rad[k], **kw)
            for t, name in enumerate(pulls):
                if name not in tasks:
                    assert new.need[n, c, t] == math.inf
                    continue
                w = tasks[name]
                v = max_wrench(g, w, "axial_moment").value
                need = qm.max_normal_force * np.linalg.norm(w[2:]) / v if v > 1e-9 else math.inf
                assert new.need[n, c, t] == pytest.approx(need, rel=1e-7)
                checked += 1
    assert checked > 0


def _agree(r: dict, plan):
    sp = plan.scene
    assert r["scene_strategy"] == r["strategy"] == plan.strategy
    assert r["scene_strategy_rule"] == spn.RULES["plan"]
    rec = sp.recommendation
    if rec.get("index") is None:
        assert r["p_success"] is None and r["scene_grasp"] is None and r["scene_Q"] is None
        return
    assert rec["task"] == r["strategy"] and r["scene_grasp"].endswith(f", {r['strategy']}")
    t = sp.qmap.task_names.index(r["strategy"])
    assert r["scene_Q"] == float(sp.qmap.ratios[tuple(rec["index"]) + (t,)])
    c = [tuple(x) for x in sp.robust.candidates].index(tuple(rec["index"]))
    p = sp.robust.p_success()[0][c, list(sp.robust.task_names).index(r["strategy"])]
    assert r["p_success"] == float(p)


# an abscission row and a beam row's report in the default tier, the other two in the slow tier
@pytest.mark.parametrize(
    "name",
    slow_except(
        ["apple", "cherry", "cucumber", "tomato_truss_robotiq"], ["apple", "tomato_truss_robotiq"]
    ),
)
def test_the_reports_p_success_grasp_q_and_strategy_are_of_one_strategy(name):
    m = models.crop_models(row(name))
    plan = harvest.plan_harvest(m, scene=True)
    assert "scene" not in plan.unavailable
    r = plan.results()
    _agree(r, plan)
    assert r["scene_stem_model"] == m.params.failure_model
    assert sorted(r["scene_strategies"]) == sorted(plan.tasks)  # every strategy the plan scored


def test_a_paper_plans_scene_scores_the_paper_strategies():
    m = models.crop_models(row("apple"))
    plan = harvest.plan_harvest(m, scene=True, strategies="paper")
    r = plan.results()
    _agree(r, plan)
    assert sorted(r["scene_strategies"]) == sorted(plan.tasks)
    # the apple's scene Q is of the joint's task, on the plan's own candidates (isolated):
    # at most the plan's best Q of that strategy
    joint = strategy_loads(m.params)
    for name, w in plan.scene.failure.strategies.items():
        key = {"bend+twist": "bend_and_twist"}.get(name, name)
        np.testing.assert_array_equal(w, joint[key].wrench)
    assert r["scene_Q"] <= r["Q"] * (1 + 1e-9)


def test_a_strategy_the_scene_cannot_score_is_said():
    m = models.crop_models(row("tomato"))
    run = spn.SceneRun(n_samples=4, reach=False, top=2)
    sp = spn.plan_strategy_in_scene(m, "twist", "", run)  # Θ rules out the tomato's twist
    r = sp.results()
    assert r["p_success"] is None and r["scene_strategy"] == "twist"
    assert "has no task" in r["scene_note"]
