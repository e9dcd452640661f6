"""fracgrasp.reports.crop_report: each section of a crop's report says what its plan computed."""

from __future__ import annotations

import dataclasses
import math
import warnings

import pytest

from fracgrasp.core.validation import PlausibilityWarning
from fracgrasp.crop import models
from fracgrasp.crop import table as crops
from fracgrasp.harvest import plan as harvest
from fracgrasp.reports import crop_report
from fracgrasp.robots.grippers import min_force_warning

TINY = {"map_positions": 4, "map_orientations": 4, "n_sides": 8}


@pytest.fixture(scope="module")
def plan():
    return harvest.plan_harvest(models.crop_models(crops.validate_parameters(TINY)), arm=False)


def test_at_a_glance_names_the_strategy_the_task_and_the_estimates(plan):
    summary = crop_report.report_summary(plan, estimated=["stem_length_mm"])
    text = crop_report.at_a_glance(summary)
    res = plan.results()
    assert text.startswith("## At a glance\n")
    assert f"* Strategy **{plan.strategy}**; **Recommended grasp (isolated fruit)**: " in text
    assert f"(Q = {res['Q']:.3g})" in text
    w = plan.task.failure
    assert f"**{w.mode}**, M_b = {w.M_b:.4g} N·m, M_t = {w.M_t:.4g} N·m" in text
    assert f"at the nominal values (no uncertainty): {res['squeeze_N']:.3g} N per finger" in text
    assert f"Arm feasibility: not available ({plan.unavailable['arm']})" in text  # arm=False
    assert "1 input value(s) are estimates, not measurements: stem_length_mm." in text
    assert "estimates, not" not in crop_report.at_a_glance(crop_report.report_summary(plan))


def test_task_text_gives_the_pure_moments_the_limits_and_the_optimum(plan):
    w, p = plan.task.failure, plan.params
    text = crop_report.task_text(plan)
    assert f"virtual cylinder radius c = {p.section().c * 1e3:.3g} mm" in text
    assert f"S_u = {p.ultimate_strength / 1e6:.4g} MPa." in text  # the tomato is brittle
    assert f"Pure bending fails it at M_b = {w.pure_bending_moment:.4g} N·m" in text
    assert f"M_b ≤ {w.M_b_max:.4g} N·m (Δ) and M_t ≤ {w.M_t_max:.4g} N·m (Θ)" in text
    assert w.feasible and f"**Failure wrench: M_b = {w.M_b:.4g} N·m" in text
    low = crops.validate_parameters({**TINY, "max_bend_deg": 1.0, "max_twist_deg": 1.0})
    infeasible = harvest.plan_harvest(models.crop_models(low), arm=False)
    assert "**No wrench fails the stem within Δ and Θ.**" in crop_report.task_text(infeasible)


def test_friction_text_tabulates_the_coefficients(plan):
    m = plan.friction.model
    text = crop_report.friction_text(plan)
    assert text.startswith("Friction given as coefficients. Principal coefficients")
    for k in ("mxx", "mxy", "myy"):
        assert f"| μ_{k[1:]} | {getattr(m, k):.4f} | given, no interval |" in text
    assert f"the curve is {plan.friction.convexity}" in text


def test_q_map_squeeze_and_scene_texts(plan):
    qm, rec = plan.q_map, plan.recommendation
    summary = crop_report.report_summary(plan)
    text = crop_report.q_map_text(plan, summary)
    assert f"{qm.n_candidates} candidates ({len(qm.sites)} sites" in text
    assert f"finger limit {models.finger_force_limit(plan.params):.3g} N" in text
    # the recommended grasp as the planner found it, in the report's one wording
    site = qm.sites[rec.index[0]]
    assert site.part == rec.part and math.isclose(site.parameter, rec.parameter)
    assert math.isclose(qm.azimuths_rad[rec.index[1]], rec.azimuth_rad)
    words = crop_report.grasp_words(
        rec.part, rec.parameter, math.degrees(rec.azimuth_rad), math.degrees(rec.roll_rad)
    )
    assert (
        f"**Recommended grasp (isolated fruit)**: {words}, {rec.strategy} (Q = {rec.ratio:.3g})"
        in text
    )
    for k in models.excluded_strategies(plan.task):
        assert f"* *{k}* is not an option" in text
    sq = crop_report.squeeze_text(plan, summary)
    assert f"the largest, {plan.squeeze.max_normal_force:.3g} N, is below" in sq
    assert f"margin × {plan.params.bruise_limit / plan.squeeze.max_normal_force:.3g}" in sq
    assert crop_report.scene_text(summary).startswith("Not available: ")  # scene=False


def test_arm_text_says_feasible_or_why_not(plan):
    assert crop_report.arm_text(plan).startswith("Not available: ")
    with_arm = harvest.plan_harvest(models.crop_models(crops.validate_parameters(TINY)))
    text = crop_report.arm_text(with_arm)
    a = with_arm.arm
    if a.feasible:
        assert text.startswith("**Feasible** on the KUKA LWR IV arm")
        assert f"{math.degrees(a.motion_angle):.3g}°" in text
    else:
        assert text == f"**Not feasible** on the KUKA LWR IV arm: {a.reason}."


def test_closing_text_lists_warnings_and_every_input_with_its_source(plan):
    summary = crop_report.report_summary(plan, ["stem_length_mm"])
    text = crop_report.closing_text(plan, summary, {"stem_radius_mm": "paper Table 1"})
    assert text.startswith("## Warnings\n\n")
    assert "| stem_radius_mm | 1.5 | paper Table 1 |" in text
    assert "| stem_length_mm | 10.0 | estimate |" in text
    assert "| youngs_modulus_MPa | 700.0 | template default |" in text
    assert "| crop_name | tomato |  |" in text
    bare = crop_report.closing_text(plan, crop_report.report_summary(plan))
    assert "| stem_length_mm | 10.0 |  |" in bare  # no sources given: nothing claimed
    rows = [line for line in text.splitlines() if line.startswith("| ") and "---" not in line]
    assert len(rows) - 1 == len(plan.params.as_person_facing())


# -- one source of truth (issue 20 §1) ------------------------------------------------------


def _in_scene(plan, **scene):
    """The plan's summary with a hand-made scene plan's results (the keys of ScenePlan.results)."""
    summary = crop_report.report_summary(plan)
    res = dict(summary["results"])
    res.update(
        scene="truss",
        failure_point="pedicel",
        gripper="crs",
        removed_by={"pairs": 40, "kept": 30, "collision at the grasp pose": 10},
        candidates_removed=10,
        scene_grasp="truss: body 24 deg, azimuth 90 deg, roll 112 deg, bend",
        scene_Q=9.5,
        p_success=0.9,
        p_success_low=0.769,
        p_success_high=0.96,
        p_success_samples=40,
        squeeze_95_N=None,
    )
    res.update(scene)
    summary["results"] = res
    summary["warnings"] = crop_report.report_warnings(plan, res)
    summary["facts"] = crop_report.key_facts(summary)
    return summary


def _sections(plan, summary):
    return {
        "at a glance": crop_report.at_a_glance(summary),
        "3": crop_report.q_map_text(plan, summary),
        "5": crop_report.squeeze_text(plan, summary),
        "7": crop_report.scene_text(summary),
        "end": crop_report.closing_text(plan, summary),
    }


def test_every_section_states_the_same_grasp_p_success_and_squeeze(plan):
    summary = _in_scene(plan)
    shown = _sections(plan, summary)
    crop_report.check_sections(shown, summary)  # they agree
    facts = summary["facts"]
    p = "**P(success)**: 0.900 (95 % interval 0.769-0.960)"
    assert facts["P(success)"] == "0.900 (95 % interval 0.769-0.960)"
    assert p in shown["at a glance"] and p in shown["7"]
    s95 = "**Squeeze for 95 %**: none within limits"
    assert all(s95 in shown[k] for k in ("at a glance", "5", "7"))
    # issue 20: a squeeze "within the bruise limit" next to "none reaches 95 %"
    assert not any("within the bruise limit" in t for t in shown.values())
    grasp = facts["Recommended grasp (isolated fruit)"]
    assert all(grasp in shown[k] for k in ("at a glance", "3", "7"))
    scene = "**Grasp in the scene**: body 24 deg, azimuth 90 deg, roll 112 deg, bend (Q = 9.5; "
    assert all(
        scene + "not the isolated fruit's grasp)" in shown[k] for k in ("at a glance", "3", "7")
    )
    assert "It is another grasp than the isolated fruit's of sections 3-6" in shown["7"]


def test_the_scene_grasp_is_called_the_same_when_it_is_the_isolated_one(plan):
    res = plan.results()
    g = res["grasp"]
    words = crop_report.grasp_words(g["part"], g["parameter"], g["azimuth_deg"], g["roll_deg"])
    summary = _in_scene(plan, scene_grasp=f"truss: {words}, {res['strategy']}")
    shown = _sections(plan, summary)
    crop_report.check_sections(shown, summary)
    assert "the same grasp)" in summary["facts"]["Grasp in the scene"]
    assert "It is the isolated fruit's recommended grasp of sections 3-6." in shown["7"]


def test_the_check_fails_a_report_whose_sections_disagree(plan):
    summary = _in_scene(plan)
    shown = _sections(plan, summary)
    wrong = dict(shown, **{"7": shown["7"].replace("0.900 (95 %", "0.500 (95 %")})
    with pytest.raises(crop_report.ReportMismatch, match=r"7 says P\(success\): '0.500"):
        crop_report.check_sections(wrong, summary)
    bruise = dict(shown, glance="* Squeeze needed: 1.36 N, within the bruise limit of 20 N.")
    with pytest.raises(crop_report.ReportMismatch, match="glance says the squeeze is 'within"):
        crop_report.check_sections(bruise, summary)
    lost = dict(shown, end=shown["end"].replace(summary["warnings"][0], "something else"))
    with pytest.raises(crop_report.ReportMismatch, match="end does not list the warning"):
        crop_report.check_sections(lost, summary)
    s95 = _in_scene(plan, squeeze_95_N=3.25)
    assert s95["facts"]["Squeeze for 95 %"] == "3.25 N per finger"
    with pytest.raises(crop_report.ReportMismatch, match="Squeeze for 95 %: 'none within"):
        crop_report.check_sections(shown, s95)  # the old sections against the new summary


def test_a_gripper_whose_least_squeeze_exceeds_the_bruise_limit_is_a_warning():
    # issue 20's plum: a Robotiq 2F-85 (20 N to 235 N per finger) on a 10 N bruise limit
    row = crops.validate_parameters(
        {**TINY, "crop_name": "plum", "gripper": "robotiq_2f85", "bruise_limit_N": 10.0}
    )
    plum = harvest.plan_harvest(models.crop_models(row), arm=False)
    spec = models.crop_models(row).gripper
    assert spec.min_force_N > row.bruise_limit  # the case: 20 N > 10 N
    # one source of the words: the crop-row check's (robots.grippers.min_force_warning), said once
    check = min_force_warning(spec, row.bruise_limit, row.gripper_force_limit)
    assert check is not None and "above the bruise limit bruise_limit_N = 10 N" in check
    summary = crop_report.report_summary(plum, caught=[check])
    floor = [w for w in summary["warnings"] if check in w]
    assert floor == [summary["gripper_floor"]] and floor[0].startswith(check)
    assert "no squeeze is allowed" in floor[0]
    glance = crop_report.at_a_glance(summary)
    assert "Warnings**: none" not in glance and floor[0] in glance
    assert "**P(success)**: 0: no squeeze is allowed" in glance
    assert "**Grasp in the scene**: none: the gripper cannot squeeze as little" in glance
    assert "**Squeeze for 95 %**: none within limits" in glance
    # a P(success) computed as 0 (the 0.000 (0-0.013)) gets its reason and the 0.5 warning
    res = {**summary["results"], "p_success": 0.0, "p_success_low": 0.0, "p_success_high": 0.013}
    ws = crop_report.report_warnings(plum, res)
    assert any(
        "0.000 (95 % interval 0.000-0.013), below 0.5; see the gripper warning" in w for w in ws
    )
    # the tomato's CRS gripper (no least force) on the same limit: no such warning
    tomato = harvest.plan_harvest(
        models.crop_models(crops.validate_parameters({**TINY, "bruise_limit_N": 10.0})), arm=False
    )
    assert crop_report.report_summary(tomato)["gripper_floor"] is None


def test_p_success_below_one_half_is_a_warning_and_above_is_not(plan):
    low = _in_scene(plan, p_success=0.3, p_success_low=0.2, p_success_high=0.45)
    assert any(
        "below 0.5" in w and "0.300 (95 % interval 0.200-0.450)" in w for w in low["warnings"]
    )
    assert not any("below 0.5" in w for w in _in_scene(plan)["warnings"])


def test_a_strategy_resting_on_an_estimate_is_a_warning(plan):
    res = plan.results()
    ws = crop_report.report_warnings(plan, res, estimated=["stem_length_mm", "bruise_limit_N"])
    rest = [w for w in ws if "rests on" in w]
    # the bruise limit scales every strategy alike: only the stem length is named
    assert rest == [
        f"the recommended strategy ({res['strategy']}) rests on estimated inputs: stem_length_mm "
        "(no sensitivity was computed to say whether a measurement would change it)"
    ]
    assert not any("rests on" in w for w in crop_report.report_warnings(plan, res))
    sens = {
        "outputs": ["p_success", "strategy"],
        "top_inputs": [],
        "flips": [
            {
                "input": "poisson_ratio",
                "low": 0.2,
                "high": 0.45,
                "unit": "",
                "strategy_low": "bend",
                "strategy_high": "twist",
            }
        ],
        "samples": 64,
        "seconds": 1.5,
    }
    sources = {"poisson_ratio": "estimate: as data/materials.csv (tomato)"}
    flipped = crop_report.report_warnings(plan, {**res, "sensitivity": sens}, (), sources)
    assert [w for w in flipped if "rests on" in w] == [
        "the recommended strategy rests on poisson_ratio (an estimate): it is bend at 0.2 and "
        "twist at 0.45, within its plausible range"
    ]
    # a plan that words its flips itself (plan_harvest(sensitivity=...)): each said once
    own = "sensitivity: the recommended strategy changes from bend to twist between 0.2 and 0.45"
    worded = dataclasses.replace(plan, warnings=(*plan.warnings, own))
    once = crop_report.report_warnings(worded, {**res, "sensitivity": sens}, (), sources)
    assert [w for w in once if "poisson_ratio" in w or "changes from" in w] == [own]
    steady = crop_report.report_warnings(
        plan, {**res, "sensitivity": {**sens, "flips": []}}, ["stem_length_mm"]
    )
    assert not any("rests on" in w for w in steady)  # a sensitivity found no flip


def test_plausibility_warnings_are_collected_once_each():

    with crop_report.collect_warnings() as found:
        for k in range(301):  # a Monte Carlo sample each, numbers varying
            warnings.warn(
                f"ultimate_strength = {3e9 + k:.6g} Pa exceeds E", PlausibilityWarning, stacklevel=2
            )
        warnings.warn("max_twist = 62.83 rad is above 180 deg", PlausibilityWarning, stacklevel=2)
    assert found == [
        "ultimate_strength = 3e+09 Pa exceeds E",
        "max_twist = 62.83 rad is above 180 deg",
    ]
    with pytest.warns(RuntimeWarning, match="not a plausibility"):  # other warnings still show
        with crop_report.collect_warnings() as found:
            warnings.warn("not a plausibility warning", RuntimeWarning, stacklevel=2)
    assert found == []
    # a row typed with a twist of 3,600 deg: validated and planned, one warning
    with crop_report.collect_warnings() as found:
        row = crops.validate_parameters({**TINY, "max_twist_deg": 3600.0})
        wild = harvest.plan_harvest(models.crop_models(row), arm=False)
    twist = [w for w in found if "max_twist" in w]
    assert len(twist) == 1 and "3600 deg" in twist[0]
    summary = crop_report.report_summary(wild, caught=found)
    assert summary["warnings"].count(twist[0]) == 1


def test_warnings_none_only_when_there_are_none(plan):
    summary = crop_report.report_summary(plan)
    clean = {**summary, "warnings": []}
    clean["facts"] = crop_report.key_facts(clean)
    assert "* **Warnings**: none." in crop_report.at_a_glance(clean)
    assert crop_report.closing_text(plan, clean).startswith("## Warnings\n\nNone.")
    one = {**summary, "warnings": ["rig log: a log"]}
    one["facts"] = crop_report.key_facts(one)
    glance = crop_report.at_a_glance(one)
    assert "none" not in glance.split("**Warnings**")[1].splitlines()[0]
    assert "* **Warnings**: 1 (listed at the end):\n    * rig log: a log" in glance
    with pytest.raises(
        crop_report.ReportMismatch, match="lists warnings where the summary has none"
    ):
        crop_report.check_sections({"end": crop_report.closing_text(plan, one)}, clean)


STRATEGIES = [
    {"strategy": "twist", "load": "M_t = 0.159 N·m", "wrench": [0, 0, 0, 0, 0, 0.159], "Q": 3.21,
     "grasp": "body 24 deg, azimuth 90 deg, roll 112 deg", "feasible": True, "rank": 2, "note": ""},
    {"strategy": "bend", "load": "M_b = 0.0795 N·m", "wrench": [0, 0, 0, 0.0795, 0, 0], "Q": 14.66,
     "grasp": "body 12 deg, azimuth 90 deg, roll 90 deg", "feasible": True, "rank": 1, "note": ""},
    {"strategy": "pull", "load": "F = 28.3 N", "wrench": [0, 0, 28.3, 0, 0, 0], "Q": None,
     "grasp": None, "feasible": False, "rank": None, "note": "beyond Δ | Θ"},
]  # fmt: skip


def test_the_strategies_table_lists_every_strategy_by_rank(plan):
    summary = crop_report.report_summary(plan)
    summary["results"] = {**summary["results"], "strategy": "bend", "strategies": STRATEGIES}
    text = crop_report.strategies_text(summary)
    rows = [line for line in text.splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert rows == [
        "| 1 | **bend** | M_b = 0.0795 N·m | 14.7 | yes | body 12 deg, azimuth 90 deg, roll 90 deg |  |",
        "| 2 | twist | M_t = 0.159 N·m | 3.21 | yes | body 24 deg, azimuth 90 deg, roll 112 deg |  |",
        "|  | pull | F = 28.3 N | n/a | no |  | beyond Δ / Θ |",
    ]
    crop_report.check_sections({"strategies": text}, summary)
    summary["results"]["strategy"] = "twist"  # the recommended one is not the rank-1 entry
    with pytest.raises(crop_report.ReportMismatch, match="strategies ranks 'bend' first"):
        crop_report.check_sections({"strategies": text}, summary)
    none = crop_report.report_summary(plan)
    none["results"] = {k: v for k, v in none["results"].items() if k != "strategies"}
    assert crop_report.strategies_text(none) == ""  # a plan from before strategies were scored
    # the planner's own words for a grasp come out in the report's one wording, without the
    # nominal "within the bruise limit" (which section 7's squeeze for 95 % may deny)
    rec = plan.recommendation
    planner = {**STRATEGIES[1], "grasp": str(rec)}
    summary["results"] = {**summary["results"], "strategy": "bend", "strategies": [planner]}
    row = crop_report.strategies_text(summary).splitlines()[-1]
    words = crop_report.grasp_words(
        rec.part, rec.parameter, math.degrees(rec.azimuth_rad), math.degrees(rec.roll_rad)
    )
    assert f"| {words}; needs {rec.normal_force_needed:.3g} N per finger |" in row
    assert "bruise" not in row and "within" in str(rec)


def test_the_sensitivity_shows_the_three_top_inputs_and_each_flip(plan):
    sens = {
        "outputs": ["p_success", "strategy"],
        "top_inputs": [
            {"input": "stem_length_mm", "S1": 0.51, "ST": 0.62, "source": "estimate"},
            {"input": "poisson_ratio", "S1": 0.2, "ST": 0.31, "source": "estimate"},
            {"input": "stem_radius_mm", "S1": 0.1, "ST": 0.12, "source": "paper"},
            {"input": "fruit_radius_mm", "S1": 0.01, "ST": 0.02, "source": "paper"},
        ],
        "flips": [
            {"input": "stem_length_mm", "low": 5.0, "high": 20.0, "unit": "mm",
             "strategy_low": "twist", "strategy_high": "bend"},
        ],
        "samples": 256,
        "seconds": 4.2,
    }  # fmt: skip
    summary = crop_report.report_summary(plan)
    summary["results"] = {**summary["results"], "sensitivity": sens}
    text = crop_report.sensitivity_text(summary)
    rows = [line for line in text.splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert rows == [
        "| stem_length_mm | 0.51 | 0.62 | estimate |",
        "| poisson_ratio | 0.20 | 0.31 | estimate |",
        "| stem_radius_mm | 0.10 | 0.12 | paper |",
    ]  # three, most influential first; the fourth left out
    assert "p_success and strategy" in text and "256 samples, 4.2 s" in text
    assert "flips from twist at stem_length_mm = 5 mm to bend at 20 mm" in text
    ws = crop_report.report_warnings(plan, summary["results"], estimated=["stem_length_mm"])
    assert any(
        w.startswith("the recommended strategy rests on stem_length_mm (an estimate)") for w in ws
    )
    assert crop_report.sensitivity_text(crop_report.report_summary(plan)) == ""  # not computed
