"""Scenes: geometry of the collision filter against closed forms, trusses at O2, bad files, a blocked best grasp."""

import math

import numpy as np
import pytest
import yaml

import fracgrasp as fg
import fracgrasp.robots.grippers as gr
from fracgrasp.crop import models, parameters
from fracgrasp.crop import table as crops
from fracgrasp.harvest import plan as harvest
from fracgrasp.harvest import scene_plan as spn
from fracgrasp.scene import collisions as co
from fracgrasp.scene import failure_point as fp
from fracgrasp.scene import plant as sc
from fracgrasp.scene.plant import CROP_ROW_CHECKS

P = crops.validate_parameters({})
M = models.crop_models(P)
FRUIT = M.fruit  # the paper's tomato: R 35 mm, pedicel 1.5 mm x 10 mm


def _scene(**extra):
    return sc.scene_from_dict({"name": "t", **extra}, FRUIT)


def _equator_map(sc_obj, friction=0.5):
    """One body site at the equator, azimuth 0, roll 0: closing axis = world x, approach = +y."""
    site = FRUIT.body_sites(1, max_elevation_rad=0.0)
    failure = fp.scene_failure(sc_obj, M, "paper")
    return fg.quality_map(site, friction, failure.tasks, 20.0), failure


def test_clearance_to_a_neighbour_is_the_gap_to_the_finger_face():
    """Robotiq finger box: inner face at the opening (35 + 5 mm), 12 mm thick; a sphere 7 mm beyond it."""
    R, gap = 0.02, 0.007
    x = 0.035 + 0.005 + 0.012 + gap + R
    s = _scene(neighbours=[{"name": "n", "center_mm": [x * 1e3, 0, -45], "radius_mm": R * 1e3}])
    qm, failure = _equator_map(s)
    f = co.check_candidates(s, qm, "robotiq_2f85", failure.motions)
    assert abs(f.clearance_at_grasp[0, 0, 0] - gap) < 1e-9
    assert f.ok.all() and (f.reasons == "").all()
    # 3 mm closer: inside the 5 mm margin, removed, and the reason names the part and the neighbour
    s2 = _scene(
        neighbours=[{"name": "n", "center_mm": [(x - 0.003) * 1e3, 0, -45], "radius_mm": R * 1e3}]
    )
    f2 = co.check_candidates(s2, qm, "robotiq_2f85", failure.motions)
    assert not f2.ok.any()
    assert f2.reasons[0, 0, 0, 0].startswith(
        "grasp pose: robotiq_finger_right_0 (fingers) 4.0 mm from n"
    )


def test_far_neighbour_changes_nothing():
    base = sc.load_scene("truss_neighbours", FRUIT)
    failure = fp.scene_failure(base, M, "paper")
    qm = fg.quality_map(FRUIT.sites(2, 3), 0.5, failure.tasks, 20.0, [0.0, 1.0], [0.0, 0.8, 1.6])
    f0 = co.check_candidates(base, qm, "crs", failure.motions)
    far = sc.Shape("far", "neighbour", "sphere", (0.03,), np.eye(3), np.array([2.0, 2.0, 2.0]))
    moved = sc.Scene(**{**base.__dict__, "shapes": base.shapes + (far,)})
    f1 = co.check_candidates(moved, qm, "crs", failure.motions)
    np.testing.assert_array_equal(f0.ok, f1.ok)
    np.testing.assert_array_equal(f0.reasons, f1.reasons)
    assert 0 < f0.ok.sum() < f0.ok.size  # the shipped scene removes some, not all


def test_the_moving_fruit_hitting_a_neighbour_removes_the_task_for_every_grasp():
    # a neighbour just beside the target fruit, in the path of its bend about x (the fruit swings towards +y)
    s = _scene(neighbours=[{"name": "n", "center_mm": [0, 75, -40], "radius_mm": 30}])
    qm, failure = _equator_map(s)
    f = co.check_candidates(s, qm, "robotiq_2f85", failure.motions)
    ((axis, angle, _),) = failure.motions.values()
    assert angle > 0
    assert all("target_fruit hits n" in r for r in f.reasons.ravel())


def test_truss_gravity_and_lever_arms_at_O2():
    s = _scene(
        failure_point="peduncle",
        peduncle={"start_mm": [0, -50, 3], "end_mm": [0, 150, 3], "radius_mm": 3},
        truss=[{"at_mm": 150, "pedicel_length_mm": 12, "radius_mm": 30}],
        fruit_density_kg_m3=1000,
    )
    assert np.allclose(s.origin, [0, -0.05, 0.003])
    assert math.isclose(s.peduncle_lever, math.hypot(0.05, 0.003))
    # weight of each fruit times its lever arm about O2 (both hang 50 and 150 mm along y from it)
    m0 = 1000 * 4 / 3 * math.pi * 0.035**3
    m1 = 1000 * 4 / 3 * math.pi * 0.030**3
    expected_mx = -9.81 * (m0 * 0.05 + m1 * 0.15)
    Mg = s.gravity_moment()
    assert np.allclose(Mg, [expected_mx, 0, 0], rtol=1e-12, atol=1e-15)
    failure = fp.scene_failure(s, M, "paper")
    # the peduncle's section, not the pedicel's: modified-Mohr pure bending S_u pi c^3 / 4
    assert math.isclose(
        failure.task.failure.pure_bending_moment, 30e6 * math.pi * 0.003**3 / 4, rel_tol=1e-9
    )
    for name, w in failure.tasks.items():
        beam = failure.strategies[name]
        # the gripper supplies the failure moment minus the truss's weight, bending turned so gravity helps
        assert np.allclose(
            w[3:] + Mg, beam[3] * np.array([-1.0, 0, 0]) + beam[5] * np.array([0, 1.0, 0])
        )
    sites, grasped, _ = fp.truss_sites(s, 4, 2, [0.0, 1.0])
    ped = [x for x, g in zip(sites, grasped, strict=True) if g == "peduncle"]
    for x in ped:  # lever arm of a peduncle site = its distance from O2
        assert math.isclose(np.linalg.norm(x.center), x.parameter, rel_tol=1e-12)
    assert {"peduncle", "target_fruit", "truss0_fruit"} == set(grasped)


def test_truss_motion_carries_the_truss_so_only_fixed_parts_can_collide():
    s = sc.load_scene("truss_harvest", FRUIT)
    assert set(s.moving_roles()) >= {"peduncle", "truss_fruit", "target_fruit"}
    failure = fp.scene_failure(s, M, "paper")
    qm, grasped, _ = fp.scene_map(s, failure, 0.5, 20.0, 4, 4)
    f = co.check_candidates(s, qm, "crs", failure.motions, grasped=grasped)
    for r in f.reasons.ravel():
        if " motion at " in r:
            assert r.split(" from ")[-1] in ("other_truss_fruit", "heating_pipe"), r


@pytest.mark.parametrize(
    "field, data",
    [
        ("name", {}),
        (
            "neighbours[0].radius_mm",
            {"name": "x", "neighbours": [{"center_mm": [0, 90, -40], "radius_mm": "big"}]},
        ),
        (
            "neighbours[0].center_mm",
            {"name": "x", "neighbours": [{"center_mm": [0, 90], "radius_mm": 30}]},
        ),
        (
            "peduncle",
            {
                "name": "x",
                "peduncle": {"start_mm": [0, -50, 30], "end_mm": [0, 50, 30], "radius_mm": 3},
            },
        ),
        (
            "n",
            {
                "name": "x",
                "neighbours": [{"name": "n", "center_mm": [0, 40, -45], "radius_mm": 30}],
            },
        ),
        ("clearance_mm", {"name": "x", "clearance_mm": -1}),
        ("failure_point", {"name": "x", "failure_point": "branch"}),
        ("obstacles[0].kind", {"name": "x", "obstacles": [{"kind": "cloud"}]}),
    ],
)
def test_bad_scene_file_names_the_file_and_the_field(tmp_path, field, data):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(sc.SceneFileError) as info:
        sc.load_scene(path, FRUIT)
    assert info.value.field == field and str(path) in str(info.value)


def test_hidden_style_blocking_neighbour_moves_the_recommendation():
    """A neighbour placed where the nominal best grasp's fingers go: the choice moves, every removal has a reason."""
    import pinocchio as pin

    from fracgrasp.robots.arm import candidate_grasp_pose
    from fracgrasp.robots.grippers import gripper_geometry

    empty = _scene()
    failure = fp.scene_failure(empty, M, "paper")
    az = np.linspace(0, math.pi, 4, endpoint=False)
    rolls = np.linspace(0, math.pi, 6, endpoint=False)
    qm = fg.quality_map(FRUIT.sites(2, 4), 0.5, failure.tasks, 20.0, az, rolls)
    f0 = co.check_candidates(empty, qm, "robotiq_2f85", failure.motions)
    best0 = co.filtered_recommendation(qm, f0)
    i, j, k = best0.index
    # put a 30 mm fruit 4 mm outside the outer face of the best grasp's finger 1 (which is on +x of its grasp frame)
    site = qm.sites[i]
    pose = candidate_grasp_pose(site, az[j], rolls[k], (1.0, 0.0, 0.0))
    half = float(np.linalg.norm(site.contacts[0] - site.contacts[1]) / 2)
    geo = gripper_geometry("robotiq_2f85", half + empty.clearance)
    right = geo.placements[geo.names.index("robotiq_finger_right_0")]
    c = pose * pin.SE3(np.eye(3), right.translation + np.array([0.006 + 0.004 + 0.030, 0, 0]))
    blocked = _scene(
        neighbours=[
            {"name": "blocker", "center_mm": (c.translation * 1e3).tolist(), "radius_mm": 30}
        ]
    )
    f1 = co.check_candidates(blocked, qm, "robotiq_2f85", failure.motions)
    best1 = co.filtered_recommendation(qm, f1)
    assert not f1.ok[i, j, k].any() and "blocker" in f1.reasons[i, j, k, 0]
    assert best1 is not None and best1.index != best0.index
    assert f1.ok[best1.index + (qm.task_names.index(best1.strategy),)]
    assert best1.ratio <= best0.ratio
    # every discarded pair has a reason, every kept one none
    assert all(r for r in f1.reasons[~f1.ok]) and not any(r for r in f1.reasons[f1.ok])


def test_a_fruit_wider_than_the_stroke_is_removed_with_the_reason():
    big = fg.Fruit(0.041, 0.0015, 0.010)  # 82 mm + 2 x 5 mm clearance > the 2F-85's 85 mm stroke
    s = sc.scene_from_dict({"name": "big"}, big)
    failure = fp.scene_failure(s, M, "paper")
    qm = fg.quality_map(big.body_sites(1, 0.0) + big.stem_sites(1), 0.5, failure.tasks, 20.0)
    f = co.check_candidates(s, qm, "robotiq_2f85", failure.motions)
    assert not f.ok[0].any() and "exceeds the stroke 85 mm" in f.reasons[0, 0, 0, 0]
    assert (
        "stroke" not in f.reasons[1, 0, 0, 0]
    )  # the 3 mm stem fits (its fingers may still touch the fruit)


def test_plan_in_scene_reports_removals_and_p_success():
    p = crops.validate_parameters({"map_positions": 4, "map_orientations": 4})
    sp = spn.plan_in_scene(
        models.crop_models(p), "truss_neighbours", n_samples=20, reach=False, top=5
    )
    r = sp.results()
    assert r["scene"] == "truss_neighbours" and r["gripper"] == "crs"
    assert r["candidates_removed"] == int((~sp.filter.ok).sum()) > 0
    assert 0 <= r["p_success_low"] <= r["p_success"] <= r["p_success_high"] <= 1
    assert len(sp.robust.candidates) <= 5
    iso = spn.plan_in_scene(models.crop_models(p), "", n_samples=20, reach=False, top=5).results()
    assert iso["scene"] == "isolated" and iso["candidates_removed"] <= r["candidates_removed"]


def test_scene_cell_validator_names_the_file_and_the_field(tmp_path):
    sc.check_scene_cell("")  # empty: the isolated fruit
    sc.check_scene_cell("truss_neighbours", {"fruit_radius_mm": 35.0})
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        yaml.safe_dump({"name": "b", "neighbours": [{"center_mm": [0, 0], "radius_mm": 30}]})
    )
    with pytest.raises(ValueError, match=r"bad\.yaml: field 'neighbours\[0\]\.center_mm'"):
        sc.check_scene_cell(str(bad))
    # a neighbour that overlaps this row's larger fruit is caught with the row's own size
    near = tmp_path / "near.yaml"
    near.write_text(
        yaml.safe_dump(
            {
                "name": "n",
                "neighbours": [{"name": "nb", "center_mm": [0, 80, -55], "radius_mm": 30}],
            }
        )
    )
    sc.check_scene_cell(str(near), {"fruit_radius_mm": 35.0})
    with pytest.raises(ValueError, match="overlaps"):
        sc.check_scene_cell(str(near), {"fruit_radius_mm": 55.0})


def test_plan_in_scene_of_a_truss_harvest():
    p = crops.validate_parameters({"map_positions": 4, "map_orientations": 4})
    sp = spn.plan_in_scene(models.crop_models(p), "truss_harvest", n_samples=10, reach=False, top=3)
    r = sp.results()
    assert r["failure_point"] == "peduncle" and sp.failure.params.stem_radius == 0.003
    assert r["p_success"] is not None and 0 <= r["p_success"] <= 1


# -- the crop table (issue 10 §4, §7) -------------------------------------------------------------


def test_crop_row_takes_a_gripper_name_or_path_and_a_scene():
    p = crops.validate_parameters({"gripper": "robotiq_2f85", "scene": "truss_neighbours"})
    assert (p.gripper, p.scene) == ("robotiq_2f85", "truss_neighbours")
    assert models.finger_force_limit(p) == 20.0  # the bruise limit, below the 2F-85's 235 N
    path = str(gr.GRIPPERS / "panda.yaml")
    assert (
        models.finger_force_limit(
            crops.validate_parameters(
                {"gripper": path, "bruise_limit_N": 90.0}, checks=CROP_ROW_CHECKS
            )
        )
        == 70.0
    )
    assert crops.validate_parameters({}).scene == ""


def test_bad_gripper_or_scene_cell_names_the_column_the_file_and_the_field(tmp_path):
    bad = tmp_path / "weak.yaml"
    data = yaml.safe_load((gr.GRIPPERS / "crs.yaml").read_text())
    data["model"]["urdf"] = str(gr.GRIPPERS.parent / "robots" / "kuka_lwr4_crs_gripper.urdf")
    data["limits"]["force_limit_per_finger_N"] = -3
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(parameters.CropParameterError) as info:
        crops.validate_parameters({"gripper": str(bad)}, checks=CROP_ROW_CHECKS)
    assert info.value.field == "gripper" and "weak.yaml" in str(info.value)
    assert "limits.force_limit_per_finger_N" in str(info.value)
    with pytest.raises(parameters.CropParameterError, match="no_such_scene") as info:
        crops.validate_parameters({"scene": "no_such_scene"}, checks=CROP_ROW_CHECKS)
    assert info.value.field == "scene"


def test_validate_table_fails_the_bad_gripper_row_and_keeps_the_others(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"name": "bad"}))
    table = tmp_path / "crops.csv"
    table.write_text(
        "crop_name,gripper,gripper_src,scene,scene_src\n"
        "good,robotiq_2f85,test,truss_neighbours,test\n"
        f"bad,{bad},test,,\n"
        "alone,crs,test,,\n"
    )
    checks = {c.record.name: c for c in crops.validate_table(table, checks=CROP_ROW_CHECKS)}
    assert checks["good"].ok and checks["alone"].ok
    assert not checks["bad"].ok and "bad.yaml" in str(checks["bad"].error)


def test_harvest_plan_results_carry_p_success_and_the_squeeze_for_95():
    p = crops.validate_parameters(
        {"map_positions": 4, "map_orientations": 4, "scene": "truss_neighbours"}
    )
    plan = harvest.plan_harvest(models.crop_models(p), scene=True)
    r = plan.results()
    assert "scene" not in plan.unavailable, plan.unavailable
    assert r["scene"] == "truss_neighbours" and r["candidates_removed"] > 0
    assert 0 <= r["p_success_low"] <= r["p_success"] <= r["p_success_high"] <= 1
    from fracgrasp.reports.index import RESULT_COLUMNS

    assert {"p_success", "squeeze_95_N"} <= set(RESULT_COLUMNS)


def test_index_reports_q_and_p_success_of_one_named_grasp():
    """The index's scene_Q and p_success are the same candidate's, named in scene_grasp (issue 10)."""
    from fracgrasp.reports.index import RESULT_COLUMNS, JobResult

    p = crops.validate_parameters(
        {"map_positions": 4, "map_orientations": 4, "scene": "truss_neighbours"}
    )
    plan = harvest.plan_harvest(models.crop_models(p), scene=True)
    r = plan.results()
    sp = plan.scene
    rec = sp.recommendation
    i, j, k = rec["index"]
    t = sp.qmap.task_names.index(rec["task"])
    # the robust map at zero spread, through the engine's own batches, needs f_max / Q there
    from fracgrasp.scene import uncertainty as un

    rm = un.crop_robust_map(
        models.crop_models(p), sp.scene, sp.qmap, un.Uncertainty(), 2, candidates=[rec["index"]]
    )
    assert math.isclose(rm.need[0, 0, t], sp.qmap.max_normal_force / r["scene_Q"], rel_tol=1e-9)
    c = int(np.nonzero((sp.robust.candidates == rec["index"]).all(axis=1))[0][0])
    assert r["p_success"] == sp.robust.p_success()[0][c, t]  # the same candidate's P(success)
    az, roll = np.degrees(sp.qmap.azimuths_rad[j]), np.degrees(sp.qmap.rolls_rad[k])
    assert r["scene_grasp"].startswith("truss_neighbours: ") and rec["task"] in r["scene_grasp"]
    assert f"azimuth {az:.0f} deg, roll {roll:.0f} deg" in r["scene_grasp"]
    assert sp.qmap.sites[i].part in r["scene_grasp"]
    # in the index, the isolated planner's Q and the scene grasp's columns sit side by side
    row = JobResult("tomato", "ok", None, {"results": r}, None, "", False, 0.0).row()
    assert row["scene_Q"] == pytest.approx(r["scene_Q"], rel=1e-5) and row["Q"] is not None
    cols = list(RESULT_COLUMNS)
    assert cols.index("arm_feasible") < cols.index("scene_grasp") < cols.index("p_success")


def test_index_page_says_which_columns_belong_to_which_grasp(tmp_path):
    from fracgrasp.reports.index import JobResult, read_index, write_index

    res = {
        "Q": 14.8,
        "scene_grasp": "t: body 0 deg, azimuth 0 deg, roll 0 deg, bend",
        "scene_Q": 9.5,
    }
    write_index([JobResult("a", "ok", None, {"results": res}, None, "", False, 0.0)], tmp_path)
    page = (tmp_path / "index.html").read_text()
    assert "Q, squeeze and arm are the isolated-fruit planner's best grasp" in page
    assert "scene Q, P(success) and the squeeze for 95 % are that grasp's" in page
    (row,) = read_index(tmp_path)
    assert (row["Q"], row["scene_Q"], row["scene_grasp"]) == ("14.8", "9.5", res["scene_grasp"])


# -- issue 20: the scene file's schema ----------------------------------------------------


def _shipped_scene_text(tmp_path, old: str, new: str):
    text = (sc.SCENES / "truss_neighbours.yaml").read_text()
    assert old in text
    p = tmp_path / "mine.yaml"
    p.write_text(text.replace(old, new))
    line = next(n for n, ln in enumerate(p.read_text().splitlines(), 1) if new.strip() in ln)
    return p, line


def test_us_spelling_of_neighbours_is_refused_with_did_you_mean(tmp_path):
    """``neighbors:`` used to drop the neighbour fruit without a word."""
    p, line = _shipped_scene_text(tmp_path, "neighbours:", "neighbors:")
    with pytest.raises(sc.SceneFileError) as info:
        sc.load_scene(p, FRUIT)
    e = info.value
    assert e.field == "neighbors" and e.line == line and str(p) in str(e)
    assert "did you mean 'neighbours'" in str(e)


def test_unknown_key_in_a_scene_list_item_names_its_position(tmp_path):
    p, line = _shipped_scene_text(tmp_path, "radius_mm: 33}", "radius: 33}")
    with pytest.raises(sc.SceneFileError) as info:
        sc.load_scene(p, FRUIT)
    assert info.value.field == "neighbours[0].radius" and info.value.line == line
    assert "did you mean 'radius_mm'" in str(info.value)
    with pytest.raises(sc.SceneFileError, match="did you mean 'neighbours'"):
        sc.scene_from_dict({"name": "x", "neighbors": []}, FRUIT)  # a dict is checked alike


def test_a_scene_typed_in_metres_is_an_error(tmp_path):
    """A 0.033 mm fruit (33 mm typed as 0.033 m) cannot be a fruit."""
    p, line = _shipped_scene_text(
        tmp_path,
        "center_mm: [75, 20, -60], radius_mm: 33}",
        "center_mm: [0.075, 0.020, -0.060], radius_mm: 0.033}",
    )
    with pytest.raises(sc.SceneFileError, match="cannot be right for a fruit") as info:
        sc.load_scene(p, FRUIT)
    assert info.value.field == "neighbours[0].radius_mm" and info.value.line == line


def test_an_unusual_scene_size_warns(tmp_path):
    from fracgrasp.core.schema import FilePlausibilityWarning

    p, _ = _shipped_scene_text(tmp_path, "radius_mm: 33}", "radius_mm: 3}")
    with pytest.warns(FilePlausibilityWarning, match=r"neighbours\[0\]\.radius_mm.*3 mm"):
        s = sc.load_scene(p, FRUIT)
    assert any(sh.size == (0.003,) for sh in s.shapes if sh.role == "neighbour")


def test_shipped_scenes_load_without_warnings():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in ("truss_neighbours", "truss_harvest"):
            sc.validate_scene_file(name)


def test_a_scene_path_that_is_a_folder_names_it(tmp_path):
    with pytest.raises(sc.SceneFileError, match="is a folder"):
        sc.load_scene(tmp_path, FRUIT)
    with pytest.raises(ValueError, match="is a folder"):
        sc.check_scene_cell(str(tmp_path))


def test_an_overlap_error_gives_the_line_of_the_fruit(tmp_path):
    p, line = _shipped_scene_text(tmp_path, "center_mm: [75, 20, -60]", "center_mm: [0, 20, -60]")
    with pytest.raises(sc.SceneFileError, match="overlaps") as info:
        sc.load_scene(p, FRUIT)
    assert info.value.line == line
