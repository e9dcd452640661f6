"""The failure motion in MuJoCo (issue 9 §4): break or slip as Q >= 1 predicts, logs marked simulated."""

from __future__ import annotations

import numpy as np
import pytest
from tiers import slow_except

from fracgrasp.crop.table import load_crops
from fracgrasp.experiment.failurelogs import load_failure_log, write_failure_log
from fracgrasp.physics import failure_motion as fm


def _paper_run(name: str, quality: float) -> dict:
    """The row of ``fm.paper_case(name, quality)``: tests share it through ``computed``."""
    return fm.run_case(fm.paper_case(name, quality))


# the tomato's two cases in the default tier (other tests read them too); steel's and wood's in
# the slow tier (the default tier's steel slip at Q 0.4 and wood break at Q 1.5 are their kind)
@pytest.mark.parametrize(
    "quality, name",
    slow_except(
        [(q, n) for q in (0.5, 2.0) for n in ("steel", "wood", "tomato")],
        [(0.5, "tomato"), (2.0, "tomato")],
    ),
)
def test_paper_case_breaks_iff_q_at_least_one(name, quality, computed):
    row = computed("failure_motion_case", _paper_run, name, quality)
    assert row["simulated"] == ("broke" if quality >= 1 else "slipped"), row["reason"]


def test_slipping_grasp_lets_go_at_q_times_the_failure_moment():
    case = fm.paper_case("steel", 0.4)
    res = fm.run_case(case)["result"]
    M_y = float(np.linalg.norm(case["task_moment"]))
    assert res.outcome == "slipped"
    # the joint reaction at O when the lag is detected: Q M_y within 1 % (the lag threshold)
    assert np.linalg.norm(res.moment) == pytest.approx(0.4 * M_y, rel=0.01)


def test_breaking_grasp_reaches_the_criterion_at_the_failure_moment():
    case = fm.paper_case("wood", 1.5)
    res = fm.run_case(case)["result"]
    assert res.outcome == "broke"
    assert np.linalg.norm(res.moment) == pytest.approx(
        np.linalg.norm(case["task_moment"]), rel=2e-3
    )


def test_motion_limit_before_failure(computed):
    case = fm.paper_case("tomato", 2.0)
    run = computed("failure_motion_case", _paper_run, "tomato", 2.0)
    case["max_angle"] = 0.5 * run["result"].predicted_rotation
    assert fm.run_case(case)["simulated"] == "motion_limit"


@pytest.mark.slow
def test_confusion_table_counts_and_accuracy_outside_the_band():
    rows = [fm.run_case(fm.paper_case("tomato", q)) for q in (0.3, 0.95, 3.0)]
    table, accuracy, wrong = fm.confusion_table(rows)
    assert table.loc["broke", "broke"] == 1 and table.loc["slipped", "slipped"] == 2
    assert accuracy == 1.0 and wrong.empty


def test_trace_is_a_failure_log_marked_simulated(tmp_path, computed):
    case = fm.paper_case("tomato", 2.0)
    res = computed("failure_motion_case", _paper_run, "tomato", 2.0)["result"]
    trace = fm.failure_motion_trace(res, "tomato", case["section"])
    path = write_failure_log(tmp_path / "tomato_mujoco_simulated.csv", trace)
    log = load_failure_log(path)
    assert log.simulated and log.metadata["outcome"] == "broke"
    # the moment about the motion axis recomputed from the logged contact forces reaches M_y
    assert log.moment_about_axis().max() == pytest.approx(
        float(np.linalg.norm(case["task_moment"])), rel=0.02
    )


def test_squeeze_must_be_given():
    case = fm.paper_case("steel", 1.0)
    with pytest.raises(ValueError, match="max_normal_force"):
        fm.simulate_failure_motion(
            case["grasp"].with_limits(max_normal_force=None), case["shape"],
            (case["material"], case["section"], case["length"]), case["task_moment"],
            case["max_angle"],
        )  # fmt: skip


# -- the truss: failure at the peduncle, O2 -------------------------------------------------------
WHAT_IF = {"max_bend_angle": np.radians(60)}  # the crop's 20 deg leaves eq. (9) infeasible at O2


def test_truss_case_fails_at_the_peduncle_with_its_section_and_lever():
    case = fm.truss_case("tomato")
    assert not case["task_feasible"] and "44.3" in case["relaxation"]
    case = fm.truss_case("tomato", quality=2.0, **WHAT_IF)
    assert case["task_feasible"]
    assert case["section"].c == pytest.approx(0.003) and case["length"] == pytest.approx(0.06)
    # the grasp is far from O2: lever arms of the truss (Fig. 4), not of the isolated fruit
    arms = [np.linalg.norm(c.position) for c in case["grasp"].contacts]
    assert min(arms) > 0.15
    # the weight of the truss about O2 (scene.gravity_moment) turned into the frame at O2
    assert np.linalg.norm(case["load_moment"]) == pytest.approx(0.4505, rel=1e-3)


def test_equal_squeeze_quality_is_the_planner_q_for_a_symmetric_grasp():
    case = fm.paper_case("steel", 3.0)
    assert fm.squeeze_quality(case["grasp"], case["task_moment"]) == pytest.approx(3.0, rel=2e-3)


# slow: 4.6 s; the truss's MuJoCo run in the default tier is the one-finger push below
@pytest.mark.slow
def test_truss_weight_is_carried_by_the_springs_and_the_hand_supplies_the_rest():
    case = fm.truss_case("tomato", quality=8.0, **WHAT_IF)
    row = fm.run_case(case)
    assert row["simulated"] == "broke", row["reason"]
    hand = row["result"].moment - case["load_moment"]  # joint reaction at O2 minus the weight
    np.testing.assert_allclose(hand, case["task_moment"], rtol=0.02, atol=1e-3)


def test_truss_grasp_pushing_with_one_finger_slips_as_the_equal_squeeze_predicts():
    # the planner's optimum pushes with one finger (the hinge at O2 reacts it): Q = 2, but with
    # both fingertips held at the squeeze Q is 0.4, and MuJoCo's force-controlled tips slip
    case = fm.truss_case("tomato", quality=2.0, **WHAT_IF)
    row = fm.run_case(case)
    assert row["Q_equal_squeeze"] == pytest.approx(0.4, abs=0.02)
    assert row["predicted"] == "broke" and row["simulated"] == "slipped"


def test_squeezed_case_scales_the_squeeze_to_the_asked_q():
    base = fm.paper_case("wood", 1.0)
    case = fm.squeezed(base, 2.5)
    np.testing.assert_allclose(
        case["grasp"].max_normal_force, 2.5 * np.asarray(base["grasp"].max_normal_force)
    )
    assert fm.squeeze_quality(case["grasp"], case["task_moment"]) == pytest.approx(2.5, rel=2e-3)
    with pytest.raises(ValueError, match="quality"):
        fm.squeezed(base, 0.0)


def _fixed_squeeze_socp(grasp, task_moment):
    """Independent check of squeeze_quality: exact elliptic cones in cvxpy, normal forces fixed."""
    import cvxpy as cp

    from fracgrasp.grasping.grasp import grasp_matrix

    n = grasp.n_contacts
    ft, s = cp.Variable((n, 2)), cp.Variable()
    squeeze = np.broadcast_to(grasp.max_normal_force, (n,))
    f, cons = [], []
    for i, c in enumerate(grasp.contacts):
        f.append(cp.hstack([ft[i, 0], ft[i, 1], squeeze[i]]))
        cons.append(cp.norm(c.friction.principal_matrix @ ft[i, :]) <= squeeze[i])
    m = np.asarray(task_moment) / np.linalg.norm(task_moment)
    cons.append(grasp_matrix(grasp)[3:] @ cp.hstack(f) == s * m)
    cp.Problem(cp.Maximize(s), cons).solve()
    return float(s.value) / float(np.linalg.norm(task_moment))


def test_squeeze_quality_agrees_with_an_exact_cone_program_with_the_normal_forces_fixed():
    case = fm.squeezed(fm.truss_case("tomato", **WHAT_IF), 2.0)
    lp = fm.squeeze_quality(case["grasp"], case["task_moment"])
    exact = _fixed_squeeze_socp(case["grasp"], case["task_moment"])
    assert exact * (1 - 2e-3) <= lp <= exact * (1 + 1e-6)  # the dense pyramid is inscribed


@pytest.mark.slow
def test_cases_spread_over_worker_processes_give_the_rows_of_one_process():
    cases = [fm.paper_case("tomato", q) for q in (0.3, 3.0)] + [fm.paper_case("steel", 1.05)]
    keys = ("case", "Q", "predicted", "simulated", "agree", "reason", "Q_equal_squeeze")
    serial, spread = fm.run_cases(cases), fm.run_cases(cases, processes=2)
    assert [[r[k] for k in keys] for r in spread] == [[r[k] for k in keys] for r in serial]
    assert [r["simulated"] for r in serial] == ["slipped", "broke", "broke"]


def test_a_crop_row_on_an_abscission_joint_is_refused_by_the_failure_motion():
    # the simulated stem breaks by the uniform beam's criterion; a joint row would be judged wrongly
    joints = [n for n, p in load_crops().items() if p.failure_model != "uniform"]
    assert joints  # the table has calibrated joints (apple, cherry)
    with pytest.raises(ValueError, match="failure_model"):
        fm.crop_case(joints[0])
