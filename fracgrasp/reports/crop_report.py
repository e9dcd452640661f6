"""The words of one crop's harvest report (notebook 07), as Markdown, from its plan.

The report template ``notebooks/07_crop_report.ipynb`` plans a crop row
(:func:`fracgrasp.harvest.plan.plan_harvest`) and shows the plan section by section.
One source of truth: :func:`report_summary` computes, once, what the report writes to
``summary.json`` (the plan's :meth:`~fracgrasp.harvest.plan.HarvestPlan.results`, the
warnings of :func:`report_warnings`, the estimated inputs), and :func:`key_facts` turns
it into the few claims a reader takes away (the recommended grasp and its Q, the grasp in
the scene, P(success) with its interval, the squeeze for 95 %, the warnings), each a
``label: value`` phrase.  "At a glance" and every section that states one of them print
that same phrase, and :func:`check_sections` fails the report when a section says
otherwise.  The other functions write one section each; the notebook only displays
them and draws the figures (:mod:`fracgrasp.reports.plots`).  Numbers are printed with
three or four significant digits; a result the plan could not compute says why, in the
words of ``plan.unavailable``.

Two grasps: the *isolated fruit's* recommended grasp (the paper's planner, eq. 14,
sections 3-6: best Q over the candidates, no plant, nominal values) and the *scene's*
grasp (section 7: the most probable survivor of the collision and reach filters under
the Monte Carlo uncertainty).  Both are worded alike (:func:`grasp_words`: ``body 12
deg`` is a closing axis 12 deg above the fruit's equator, ``stem 4.0 mm`` a grasp on the
stem 4 mm from O), and each says whether it is the other.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager

from ..core.validation import PlausibilityWarning
from ..crop.detachment import ABSCISSION_MODEL, crop_levers, detachment_load, strategy_loads
from ..crop.models import ROBOT_OF_GRIPPER, excluded_strategies, finger_force_limit
from ..crop.parameters import CropParameters
from ..crop.table import read_crop_table
from ..harvest.plan import HarvestPlan
from ..harvest.sensitivity import joint_calibration
from ..harvest.strategies import load_words
from ..robots.grippers import load_gripper, min_force_warning

__all__ = [
    "GRASP",
    "SCENE_GRASP",
    "P_SUCCESS",
    "SQUEEZE_95",
    "WARNINGS",
    "NONE_WITHIN_LIMITS",
    "STRATEGY_INPUTS",
    "ReportMismatch",
    "grasp_words",
    "collect_warnings",
    "report_warnings",
    "report_summary",
    "key_facts",
    "check_sections",
    "at_a_glance",
    "task_text",
    "joint_task_text",
    "friction_text",
    "q_map_text",
    "squeeze_text",
    "arm_text",
    "scene_text",
    "strategies_text",
    "sensitivity_text",
    "closing_text",
]

GRASP = "Recommended grasp (isolated fruit)"
SCENE_GRASP = "Grasp in the scene"
P_SUCCESS = "P(success)"
SQUEEZE_95 = "Squeeze for 95 %"
WARNINGS = "Warnings"
"""The labels of :func:`key_facts`: every section states a fact as ``**label**: value``."""

NONE_WITHIN_LIMITS = "none within limits"
"""The squeeze for 95 % when no squeeze the gripper and the bruise limit allow reaches it."""

STRATEGY_INPUTS = (
    "stem_profile",
    "stem_radius_mm",
    "stem_width_mm",
    "stem_height_mm",
    "stem_points_mm",
    "stem_length_mm",
    "fruit_radius_mm",
    "fruit_length_mm",
    "behaviour",
    "youngs_modulus_MPa",
    "shear_modulus_MPa",
    "poisson_ratio",
    "yield_strength_MPa",
    "ultimate_strength_MPa",
    "max_bend_deg",
    "max_twist_deg",
    "max_deflection_mm",
    "friction_mxx",
    "friction_mxy",
    "friction_myy",
    "friction_log",
)
"""The inputs the choice of strategy depends on: the failure task (eq. 9) and the friction
(eq. 10).  The squeeze limits scale every strategy's wrench alike (eq. 15 is linear in
f_max), so the bruise and gripper limits do not change which strategy is best."""

_ROBOT_NAMES = {"lwr": "KUKA LWR IV", "panda": "Franka Panda"}
"""How the report names the arm a gripper is mounted on (``ROBOT_OF_GRIPPER``)."""


class ReportMismatch(AssertionError):
    """Two sections of a report state one fact differently (:func:`check_sections`)."""


def _fmt(x, unit: str = "", digits: int = 3) -> str:
    return "n/a" if x is None else f"{x:.{digits}g}{unit}"


def grasp_words(part: str, parameter: float, azimuth_deg: float, roll_deg: float) -> str:
    """A grasp in the report's one wording: ``'body 12 deg, azimuth 90 deg, roll 90 deg'``.

    ``parameter`` is the site's: the closing axis' elevation above the fruit's equator (rad)
    on the body, the distance from O (m) on the stem; the same words as the scene plan's
    :meth:`fracgrasp.harvest.scene_plan.ScenePlan.grasp_description` (and so the index).

    >>> grasp_words("body", math.radians(12), 90.0, 112.5)
    'body 12 deg, azimuth 90 deg, roll 112 deg'
    >>> grasp_words("stem", 0.004, 0.0, 45.0)
    'stem 4.0 mm, azimuth 0 deg, roll 45 deg'
    """
    where = (
        f"{part} {math.degrees(parameter):.0f} deg"
        if part == "body"
        else f"{part} {parameter * 1e3:.1f} mm"
    )
    return f"{where}, azimuth {azimuth_deg:.0f} deg, roll {roll_deg:.0f} deg"


def _isolated_grasp(res: Mapping) -> str | None:
    g = res.get("grasp")
    if not isinstance(g, Mapping) or res.get("strategy") is None:
        return None
    words = grasp_words(g["part"], g["parameter"], g["azimuth_deg"], g["roll_deg"])
    return f"{words}, {res['strategy']}"


def _scene_grasp(res: Mapping) -> str | None:
    """The scene plan's grasp without its scene's name (``'isolated: body 24 deg, ...'``)."""
    g = res.get("scene_grasp")
    if not g:
        return None
    scene = res.get("scene")
    prefix = f"{scene}: "
    return g[len(prefix) :] if scene and g.startswith(prefix) else g


def _same_grasp(res: Mapping) -> bool:
    """Whether the scene plan's grasp is the isolated fruit's (as worded, to the degree)."""
    iso = _isolated_grasp(res)
    return iso is not None and _scene_grasp(res) == iso


# -- warnings, computed once ----------------------------------------------------------------

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


@contextmanager
def collect_warnings() -> Iterator[list[str]]:
    """Collect the plausibility warnings raised inside the block, each once.

    A Monte Carlo P(success) re-checks the row hundreds of times, so a twist of 3,600 deg
    or a strength above E would warn once per sample (301 times in a report).  Inside the
    block every :class:`fracgrasp.core.validation.PlausibilityWarning` is recorded instead
    of printed; at its end the yielded list holds one message per kind (messages that differ
    only in their numbers count as one; the first is kept), in order.  Other warnings are
    shown as usual.
    """
    found: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlausibilityWarning)
        yield found
    seen: set[str] = set()
    for w in caught:
        if not issubclass(w.category, PlausibilityWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            continue
        text = str(w.message)
        key = _NUMBER.sub("#", text)
        if key not in seen:
            seen.add(key)
            found.append(text)


def _with_unit(x: float, unit: str) -> str:
    return f"{x:.4g} {unit}" if unit else f"{x:.4g}"


def _is_estimate(name: str, estimated: Sequence[str], sources: Mapping[str, str]) -> bool:
    src = str(sources.get(name) or "")
    return name in estimated or src.strip().lower().startswith("estimate")


def _gripper_floor(plan: HarvestPlan) -> str | None:
    """A gripper that cannot squeeze as little as the finger limit allows, in words (None if it can).

    The words and the test are the crop-row check's, :func:`fracgrasp.robots.grippers.min_force_warning`
    (the gripper's least force against the bruise limit and the row's ``gripper_force_limit_N``),
    with what it means for the report.  The gripper file's own force limit, the other part of
    the finger limit (:func:`fracgrasp.crop.models.finger_force_limit`), is never below its
    least force.
    """
    p = plan.params
    spec = plan.scene.gripper if plan.scene is not None else load_gripper(p.gripper)
    words = min_force_warning(spec, p.bruise_limit, p.gripper_force_limit)
    if words is None:
        return None
    return f"{words}: every grasp bruises the fruit, so no squeeze is allowed and P(success) is 0 (or not computed)"


def report_warnings(
    plan: HarvestPlan,
    res: Mapping,
    estimated: Sequence[str] = (),
    sources: Mapping[str, str] | None = None,
    caught: Sequence[str] = (),
) -> list[str]:
    """Every warning of one report, each once, in words: what ``summary.json["warnings"]`` holds.

    In order: the plan's own (:attr:`HarvestPlan.warnings`: a rig log, a non-convex friction
    curve, an infeasible task, a slip, a squeeze above the bruise limit, an arm that cannot);
    a gripper whose least squeeze is above the finger limit (the bruise limit or the row's
    gripper limit); P(success) below 0.5; a recommended strategy that rests on an estimate
    (a strategy flip of ``res["sensitivity"]`` within an input's range, once: the plan's own
    ``sensitivity: ...`` warning when it has one; or, without a sensitivity, the estimated
    inputs the strategy depends on, :data:`STRATEGY_INPUTS`);
    every plausibility warning ``caught`` (:func:`collect_warnings`).

    Parameters
    ----------
    plan : HarvestPlan
    res : mapping
        ``plan.results()``.
    estimated : sequence of str
        The inputs whose source is an estimate (set by the batch runner).
    sources : mapping, optional
        Input -> its source (the crop table's ``_src`` column); one starting ``estimate`` is one.
    caught : sequence of str
        Plausibility warnings raised while the row was validated and planned.
    """
    sources = sources or {}
    out = list(plan.warnings)
    floor = _gripper_floor(plan)
    if floor is not None:
        out.append(floor)
    p_s = res.get("p_success")
    if p_s is not None and p_s < 0.5:
        why = "; see the gripper warning" if floor is not None else ""
        out.append(
            f"P(success) of the grasp in the scene is {p_s:.3f} "
            f"(95 % interval {res.get('p_success_low') or 0:.3f}-{res.get('p_success_high') or 0:.3f}), "
            f"below 0.5{why}"
        )
    strategy = res.get("strategy")
    sens = res.get("sensitivity")
    # the plan words each flip itself ("sensitivity: ..."); a results dict without them gets these
    worded = any(w.startswith("sensitivity: ") for w in plan.warnings)
    if strategy is not None and isinstance(sens, Mapping):
        for f in () if worded else sens.get("flips") or ():
            name = f["input"]
            est = " (an estimate)" if _is_estimate(name, estimated, sources) else ""
            out.append(
                f"the recommended strategy rests on {name}{est}: it is {f['strategy_low']} at "
                f"{_with_unit(f['low'], f['unit'])} and {f['strategy_high']} at "
                f"{_with_unit(f['high'], f['unit'])}, within its plausible range"
            )
    elif strategy is not None:
        rests = [n for n in STRATEGY_INPUTS if _is_estimate(n, estimated, sources)]
        if rests:
            out.append(
                f"the recommended strategy ({strategy}) rests on estimated inputs: "
                + ", ".join(rests)
                + " (no sensitivity was computed to say whether a measurement would change it)"
            )
    # the gripper's floor said once: the row's validation may have said it too
    out += [c for c in caught if floor is None or "min_force" not in c]
    unique: list[str] = []
    for w in out:
        if w not in unique:
            unique.append(w)
    return unique


def report_summary(
    plan: HarvestPlan,
    estimated: Sequence[str] = (),
    sources: Mapping[str, str] | None = None,
    caught: Sequence[str] = (),
) -> dict:
    """What the report writes to ``summary.json``, computed once; every section reads it.

    ``status``, ``crop_name``, ``parameters`` (as given), ``results`` (``plan.results()``),
    ``warnings`` (:func:`report_warnings`), ``estimated``, ``gripper_floor`` (the warning of a
    gripper whose least squeeze is above the finger limit, or None) and ``facts``
    (:func:`key_facts`: the claims in words, as "At a glance" prints them).
    """
    res = plan.results()
    summary: dict[str, object] = {
        "status": "ok",
        "crop_name": plan.params.crop_name,
        "parameters": plan.params.as_person_facing(),
        "results": res,
        "warnings": report_warnings(plan, res, estimated, sources, caught),
        "estimated": list(estimated),
        "gripper_floor": _gripper_floor(plan),
    }
    summary["facts"] = key_facts(summary)
    return summary


def key_facts(summary: Mapping) -> dict[str, str]:
    """The claims of a report in words, ``label -> value``, from its summary alone.

    :data:`GRASP`: the isolated fruit's recommended grasp with its strategy and Q;
    :data:`SCENE_GRASP`: the scene plan's grasp with its Q (and whether it is the isolated
    one); :data:`P_SUCCESS`: that grasp's P(success) with its 95 % interval;
    :data:`SQUEEZE_95`: its least squeeze for P(success) >= 95 %, :data:`NONE_WITHIN_LIMITS`
    when none exists; :data:`WARNINGS`: ``'none'`` or how many.
    """
    res = summary["results"]
    unavailable = res.get("unavailable") or {}
    iso = _isolated_grasp(res)
    facts = {
        GRASP: (
            f"{iso} (Q = {_fmt(res.get('Q'))})"
            if iso is not None
            else f"not available ({unavailable.get('q_map', 'no Q map')})"
        )
    }
    scene = _scene_grasp(res)
    no_scene = f"not available ({unavailable.get('scene', 'no scene plan')})"
    floor = summary.get("gripper_floor")
    if floor and scene is None:
        facts[SCENE_GRASP] = "none: the gripper cannot squeeze as little as the finger limit allows"
    elif scene is not None:
        same = "the same grasp" if _same_grasp(res) else "not the isolated fruit's grasp"
        facts[SCENE_GRASP] = f"{scene} (Q = {_fmt(res.get('scene_Q'))}; {same})"
    elif res.get("scene") is not None:
        facts[SCENE_GRASP] = "none survives the scene's collision and reach filters"
    else:
        facts[SCENE_GRASP] = no_scene
    p_s = res.get("p_success")
    facts[P_SUCCESS] = (
        f"{p_s:.3f} (95 % interval {res['p_success_low']:.3f}-{res['p_success_high']:.3f})"
        if p_s is not None
        else "0: no squeeze is allowed (the gripper's least squeeze is above the finger limit)"
        if floor
        else no_scene
        if res.get("scene") is None
        else "not available (no grasp survives the scene)"
    )
    s95 = res.get("squeeze_95_N")
    facts[SQUEEZE_95] = (
        f"{s95:.3g} N per finger"
        if s95 is not None
        else NONE_WITHIN_LIMITS
        if p_s is not None or floor
        else facts[P_SUCCESS]
    )
    n = len(summary.get("warnings") or ())
    facts[WARNINGS] = f"{n} (listed at the end)" if n else "none"
    return facts


def _fact(facts: Mapping[str, str], label: str) -> str:
    return f"**{label}**: {facts[label]}"


_FACT_AT = {
    label: re.compile(r"\*{0,2}" + re.escape(label) + r"\*{0,2}:\s*")
    for label in (GRASP, SCENE_GRASP, P_SUCCESS, SQUEEZE_95, WARNINGS)
}


_WITHIN_BRUISE = re.compile(r"within the (?:[\d.]+ N )?bruise limit")


def check_sections(sections: Mapping[str, str], summary: Mapping) -> None:
    """Fail when two sections of a report disagree, or one disagrees with ``summary.json``.

    ``sections``: section name -> the Markdown it displayed.  Wherever a section states one
    of :func:`key_facts` (``label: ...``) it must state the summary's value; the squeeze
    cannot read "within the bruise limit" anywhere when none reaches 95 %; the strategy
    ranked first in ``results["strategies"]`` must be ``results["strategy"]``; and every
    warning must be listed where the warnings are (``"## Warnings"``).  Raises
    :class:`ReportMismatch` naming each section and what it said.
    """
    facts = key_facts(summary)
    res = summary["results"]
    problems = []
    for name, text in sections.items():
        for label, at in _FACT_AT.items():
            for m in at.finditer(text):
                said = text[m.end() : m.end() + len(facts[label])]
                if said != facts[label]:
                    problems.append(f"{name} says {label}: {said!r}, the summary {facts[label]!r}")
        if res.get("squeeze_95_N") is None and _WITHIN_BRUISE.search(text):
            problems.append(
                f"{name} says the squeeze is 'within the bruise limit', while {SQUEEZE_95}: "
                f"{facts[SQUEEZE_95]}"
            )
        if "## Warnings" in text:
            problems += [
                f"{name} does not list the warning {w!r}"
                for w in summary.get("warnings") or ()
                if w not in text
            ]
            if not summary.get("warnings") and "None." not in text:
                problems.append(f"{name} lists warnings where the summary has none")
    ranked = [s for s in res.get("strategies") or () if s.get("rank") == 1]
    if ranked and ranked[0]["strategy"] != res.get("strategy"):
        problems.append(
            f"strategies ranks {ranked[0]['strategy']!r} first, the recommended strategy is "
            f"{res.get('strategy')!r}"
        )
    if problems:
        raise ReportMismatch("the report contradicts itself:\n" + "\n".join(problems))


def at_a_glance(summary: Mapping) -> str:
    """The report's first section, from its summary: the grasp, Q, P(success), squeezes, arm, warnings."""
    res = summary["results"]
    facts = summary.get("facts") or key_facts(summary)
    lines = ["## At a glance", ""]
    if res.get("strategy") is not None:
        lines.append(
            f"* Strategy **{res['strategy']}**; {_fact(facts, GRASP)}; sections 3-6 "
            "(Q ≥ 1: the grasp can deliver the failure wrench, eq. 14)."
        )
    else:
        lines.append(f"* {_fact(facts, GRASP)}.")
    mode = res.get("failure_mode")
    if res.get("task_feasible"):
        lines.append(
            f"* Failure task (eq. 9): **{mode}**, M_b = {_fmt(res.get('eq9_M_b_Nm'), digits=4)} N·m, "
            f"M_t = {_fmt(res.get('eq9_M_t_Nm'), digits=4)} N·m."
        )
    else:
        lines.append(
            f"* Failure task (eq. 9): **infeasible within Δ and Θ**; it {res.get('relaxation')}."
        )
    lines.append(f"* {_fact(facts, SCENE_GRASP)} (section 7).")
    lines.append(f"* {_fact(facts, P_SUCCESS)}; {_fact(facts, SQUEEZE_95)}.")
    if res.get("squeeze_N") is not None:
        above = "" if res.get("squeeze_ok") else ", **above** the bruise limit"
        lines.append(
            f"* Least squeeze of the isolated fruit's grasp at the nominal values (no uncertainty): "
            f"{res['squeeze_N']:.3g} N per finger{above} (bruise limit {res['bruise_limit_N']:.3g} N)"
            + (
                ", less than the gripper can squeeze (see the warnings)."
                if summary.get("gripper_floor")
                else "."
            )
        )
    if res.get("arm_feasible") is not None:
        lines.append(
            "* Arm: "
            + (
                "feasible."
                if res["arm_feasible"]
                else f"not feasible: {res.get('arm_reason', '')}."
            )
        )
    else:
        lines.append(
            f"* Arm feasibility: not available ({(res.get('unavailable') or {}).get('arm', '')})."
        )
    lines.append(f"* {_fact(facts, WARNINGS)}" + ("." if facts[WARNINGS] == "none" else ":"))
    lines += [f"    * {w}" for w in summary.get("warnings") or ()]
    estimated = summary.get("estimated") or ()
    if estimated:
        lines.append(
            f"* {len(estimated)} input value(s) are estimates, not measurements: {', '.join(estimated)}."
        )
    return "\n".join(lines)


def task_text(plan: HarvestPlan, sources: Mapping[str, str] | None = None) -> str:
    """Section 1: how the stem fails, from the row's ``failure_model``.

    A ``uniform`` row: the stem as a beam, its pure failure moments, the Δ/Θ limits and the
    wrench of eq. (9).  An ``abscission`` row: :func:`joint_task_text`.  ``sources``: column ->
    its ``_src`` (default: the crop table's row of the same name when it holds these values).
    """
    if plan.params.failure_model == "abscission":
        return joint_task_text(plan, sources)
    return _beam_task_text(plan)


def _beam_task_text(plan: HarvestPlan) -> str:
    """Section 1 of a uniform row: the stem as a beam (§III) and eq. (9) as printed."""
    p = plan.params
    w = plan.task.failure
    sec = p.section()
    strength = (
        f"S_y = {p.yield_strength / 1e6:.4g} MPa."
        if p.behaviour == "ductile" and p.yield_strength is not None
        else f"S_u = {p.ultimate_strength / 1e6:.4g} MPa."
        if p.ultimate_strength is not None
        else ""
    )
    text = [
        f"Stem: {p.stem_profile}, virtual cylinder radius c = {sec.c * 1e3:.3g} mm, length l = {p.stem_length * 1e3:.3g} mm; "
        f"{p.behaviour}, E = {p.youngs_modulus / 1e6:.4g} MPa, " + strength,
        "",
        f"Pure bending fails it at M_b = {w.pure_bending_moment:.4g} N·m, pure torsion at M_t = {w.pure_torsion_moment:.4g} N·m; "
        f"the motion limits allow M_b ≤ {w.M_b_max:.4g} N·m (Δ) and M_t ≤ {w.M_t_max:.4g} N·m (Θ).",
        "",
    ]
    if w.feasible:
        text.append(
            f"**Failure wrench: M_b = {w.M_b:.4g} N·m, M_t = {w.M_t:.4g} N·m ({w.mode})**"
            + (f", on the {w.active_limit} limit." if w.active_limit else ", inside both limits.")
        )
    else:
        r = plan.task.task
        text.append(
            f"**No wrench fails the stem within Δ and Θ.** The task {plan.task.relaxation}; "
            f"the rest of this report uses the relaxed task M_b = {r.M_b:.4g} N·m, M_t = {r.M_t:.4g} N·m ({r.mode})."
        )
    return "\n".join(text)


_JOINT_PARAMETERS = (  # (symbol, column, JOINT field, SI -> unit, unit, calibration name)
    ("a", "abscission_radius_mm", "radius", 1e3, "mm", "radius"),
    ("σ_t", "abscission_tensile_MPa", "tensile_strength", 1e-6, "MPa", "tensile_strength"),
    ("τ_s", "abscission_shear_MPa", "shear_strength", 1e-6, "MPa", "shear_strength"),
)


def _table_sources(p: CropParameters) -> dict[str, str]:
    """The ``_src`` of the crop table's row named as ``p``, when that row holds p's joint (else {})."""
    try:
        records = read_crop_table()
    except (OSError, ValueError):  # a report of a row that is not in any table
        return {}
    for rec in records:
        if rec.name != p.crop_name:
            continue
        try:
            q = rec.validate()
        except ValueError:
            return {}
        same = q.abscission_joint() == p.abscission_joint()
        return dict(rec.sources) if same else {}
    return {}


def joint_task_text(plan: HarvestPlan, sources: Mapping[str, str] | None = None) -> str:
    """Section 1 of an abscission row: the joint's criterion, its parameters, its failure loads.

    The criterion of :mod:`fracgrasp.mechanics.abscission`; the joint's radius and strengths
    with the calibration's 95 % intervals
    (:func:`fracgrasp.harvest.sensitivity.joint_calibration`) and each column's source; its
    pure pull, twist and bend as :func:`fracgrasp.crop.detachment.detachment_load` gives them;
    and every strategy's failure load on the joint (eq. 9 with the pull, the least hand force;
    :func:`fracgrasp.crop.detachment.strategy_loads`, the loads the plan scores), ending with the
    joint's eq. (9) (``bend_and_twist``), the wrench :func:`at_a_glance` states.
    """
    p = plan.params
    joint = p.abscission_joint()
    if joint is None:
        raise ValueError(f"crop {p.crop_name!r} has failure_model 'abscission' but no joint")
    src = dict(sources) if sources is not None else _table_sources(p)
    sec = p.section()
    fit = joint_calibration(p)
    l_b, l_t = crop_levers(p)
    text = [
        f"Stem: {p.stem_profile}, virtual cylinder radius c = {sec.c * 1e3:.3g} mm, "
        f"length l = {p.stem_length * 1e3:.3g} mm; {p.behaviour}, E = {p.youngs_modulus / 1e6:.4g} MPa: "
        "its stiffness (eq. 7-8) turns Δ and Θ into the moments allowed; it does not fail as a beam.",
        "",
        f"**Failure model: {ABSCISSION_MODEL}** (`failure_model = abscission`). The fruit comes "
        "off at its abscission layer when the quadratic stress criterion "
        "(⟨σ⟩/σ_t)² + (τ/τ_s)² ≥ 1 holds at the joint's outer fibre, σ = F/(π a²) + 4 M_b/(π a³), "
        "τ = 2 M_t/(π a³) (⟨σ⟩ = max(σ, 0): compression does not open it).",
        "",
        "| joint | value | 95 % interval | source |",
        "|---|---|---|---|",
    ]
    for symbol, col, attr, k, unit, name in _JOINT_PARAMETERS:
        value = getattr(joint, attr) * k
        if fit is not None:
            lo, hi = fit.interval(name)
            interval = f"{lo * k:.3g}-{hi * k:.3g} {unit}"
        else:
            interval = "none"
        where = src.get(col, "given")
        text.append(f"| {symbol} ({col}) | {value:.4g} {unit} | {interval} | {where} |")
    text.append("")
    if fit is not None:
        fitted = ", ".join(o.label for o in fit.observations)
        priors = "; ".join(
            f"{pr.label} ({src.get('stem_radius_mm', pr.source) if pr.source == 'given' else pr.source})"
            for pr in fit.priors
        )
        text.append(
            "Intervals: the calibration's 95 % profile-likelihood intervals "
            f"(fracgrasp.crop.calibration), fitted to {fitted}; priors: {priors}."
        )
    else:
        text.append(
            "Intervals: none; no calibration describes these values (no measured detachment load "
            f"of {p.crop_name!r}, or values outside the fit's 95 % intervals)."
        )
    pull, twist, bend = (detachment_load(p, s) for s in ("pull", "twist", "bend"))
    text += [
        "",
        f"Pure loads (detachment_load): pull F = {pull.value:.4g} N ({pull.formula}); "
        f"twist M_t = {twist.value:.4g} N·m ({twist.formula}); "
        f"bend M_b = {bend.value * l_b:.4g} N·m, a sideways force F_b = {bend.value:.4g} N at "
        f"l_b = {l_b * 1e3:.3g} mm ({bend.formula}).",
    ]
    loads = strategy_loads(p)
    w = loads["bend_and_twist"]
    text += [
        f"The motion limits allow M_b ≤ {w.M_b_max:.4g} N·m (Δ) and M_t ≤ {w.M_t_max:.4g} N·m (Θ).",
        "",
        "Failure loads of the strategies on the joint (eq. 9 with the pull: the least hand force "
        f"‖(F, M_b/l_b, M_t/l_t)‖, l_b = {l_b * 1e3:.3g} mm, l_t = {l_t * 1e3:.3g} mm):",
        "",
        "| strategy | failure load | hand force | within Δ and Θ |",
        "|---|---|---|---|",
    ]
    for name, f in loads.items():
        if f.feasible:
            text.append(f"| {name} | {load_words(f.wrench)} | {f.objective:.3g} N | yes |")
        else:
            text.append(f"| {name} | none | n/a | no: {f.reason} |")
    text.append("")
    if w.feasible:
        text.append(
            f"**Failure wrench (eq. 9 on the joint): M_b = {w.M_b:.4g} N·m, M_t = {w.M_t:.4g} N·m "
            f"({w.mode})**"
            + (
                f", on the {' and '.join(w.active_limits)} limit."
                if w.active_limits
                else ", inside both limits."
            )
        )
    else:
        text.append(
            f"**No bend and twist fails the joint within Δ and Θ** ({w.reason}); the plan scores "
            "the strategies above that do."
        )
    return "\n".join(text)


def friction_text(plan: HarvestPlan, friction_log: str = "") -> str:
    """Section 2: where the friction model comes from, its coefficients with their intervals, its convexity.

    ``friction_log``: the report's parameter as given (the rig log file names), for the text.
    """
    p = plan.params
    fe = plan.friction
    m = fe.model
    iv = fe.intervals()
    rows = ["| coefficient | value | 95 % interval |", "|---|---|---|"]
    for k in ("mxx", "mxy", "myy"):
        rng = f"[{iv[k][0]:.4f}, {iv[k][1]:.4f}]" if iv else "given, no interval"
        rows.append(f"| μ_{k[1:]} | {getattr(m, k):.4f} | {rng} |")
    lo, hi = m.principal_coefficients
    src = (
        f"identified from {len(p.friction_log or ())} rig log(s) `{friction_log}` ({fe.fit.n_samples} slide segments, R² = {fe.fit.r_squared:.4f})"
        if fe.fit is not None
        else "given as coefficients"
    )
    note = f" and scaled by {fe.scale:g}" if fe.scale != 1 else ""
    return (
        f"Friction {src}{note}. Principal coefficients {min(lo, hi):.4f} and {max(lo, hi):.4f}; "
        f"the curve is {fe.convexity}.\n\n" + "\n".join(rows)
    )


def arm_text(plan: HarvestPlan) -> str:
    """Section 6: whether the gripper's arm reaches the grasp, holds the wrench and makes the failure motion."""
    p = plan.params
    arm = plan.arm
    robot = _ROBOT_NAMES.get(ROBOT_OF_GRIPPER.get(p.gripper, ""), f"{p.gripper} gripper's")
    if arm is None:
        return f"Not available: {plan.unavailable.get('arm', '')}"
    if arm.feasible:
        return (
            f"**Feasible** on the {robot} arm: the grasp pose is reachable, the largest joint torque is "
            f"{100 * arm.max_torque_ratio:.3g} % of its limit, and the failure motion of "
            f"{math.degrees(arm.motion_angle):.3g}° stays within the joint limits and the motion limit."
        )
    return f"**Not feasible** on the {robot} arm: {arm.reason}."


def q_map_text(plan: HarvestPlan, summary: Mapping) -> str:
    """Section 3: the candidates, the best ratio of each strategy, the strategies left out, the recommendation."""
    p = plan.params
    rec = plan.recommendation
    qm = plan.q_map
    if qm is None or rec is None:
        return f"Not available: {plan.unavailable.get('q_map', '')}"
    facts = summary.get("facts") or key_facts(summary)
    best = ", ".join(f"{k}: {v:.3g}" for k, v in rec.ratios_by_strategy.items())
    left_out = "".join(
        f"\n* *{k}* is not an option: {why}." for k, why in excluded_strategies(plan.task).items()
    )
    return (
        f"{qm.n_candidates} candidates ({len(qm.sites)} sites × {len(qm.azimuths_rad)} azimuths × {len(qm.rolls_rad)} rolls), "
        f"{qm.pyramid} {p.n_sides}-sided pyramids, finger limit {finger_force_limit(p):.3g} N. "
        f"Best ratio per strategy: {best}.{left_out}\n\n"
        f"{_fact(facts, GRASP)}; at the nominal values it needs {rec.normal_force_needed:.3g} N "
        f"per finger (bruise limit {p.bruise_limit:.3g} N); *body N deg* is a closing axis N° above "
        "the fruit's equator, *stem N mm* a grasp on the stem N mm from O.\n\n"
        f"In its scene (section 7): {_fact(facts, SCENE_GRASP)}"
        + (
            "."
            if _same_grasp(summary["results"])
            else ": the scene plan picks by P(success) among the candidates that survive the "
            "plant and the arm's reach, this planner by Q alone."
        )
    )


def squeeze_text(plan: HarvestPlan, summary: Mapping) -> str:
    """Section 5: the least squeeze of the recommended grasp against the bruise limit (or why it slips)."""
    sq, rec = plan.squeeze, plan.recommendation
    if sq is None or rec is None:
        return f"Not available: {plan.unavailable.get('q_map', '')}"
    if sq.status == "slip":
        return f"**The recommended grasp would slip**: {sq.reason}"
    facts = summary.get("facts") or key_facts(summary)
    p = plan.params
    fn = ", ".join(f"{f:.3g} N" for f in (sq.normal_forces if sq.normal_forces is not None else ()))
    verdict = "below" if summary["results"]["squeeze_ok"] else "**above**"
    return (
        f"At the nominal values (no uncertainty), normal forces {fn}: the largest, "
        f"{sq.max_normal_force:.3g} N, is {verdict} the bruise limit of {p.bruise_limit:.3g} N "
        f"(margin × {p.bruise_limit / sq.max_normal_force:.3g}). "
        f"The planner's own estimate f_max / ratio = {rec.normal_force_needed:.3g} N. "
        f"Under the uncertainty of section 7: {_fact(facts, SQUEEZE_95)}."
    )


def scene_text(summary: Mapping) -> str:
    """Section 7, from the summary: the candidates the scene removes, by cause, and P(success) of its grasp."""
    r = summary["results"]
    facts = summary.get("facts") or key_facts(summary)
    if r.get("scene") is None:
        return (
            f"Not available: {(r.get('unavailable') or {}).get('scene', '')}\n\n"
            f"{_fact(facts, P_SUCCESS)}; {_fact(facts, SQUEEZE_95)}."
        )
    removed = r["removed_by"]
    causes = {k: v for k, v in removed.items() if k not in ("pairs", "kept", "reach checked")}
    lines = [
        f"Scene **{r['scene']}** (failure at the {r['failure_point']}), gripper **{r['gripper']}**: "
        f"{r['candidates_removed']} of {removed['pairs']} (candidate, task) pairs removed"
        + "".join(f"; {v} by {k}" for k, v in causes.items() if v),
        f"{_fact(facts, SCENE_GRASP)}: the most probable survivor, with its Q in the scene's map. "
        + (
            "It is the isolated fruit's recommended grasp of sections 3-6."
            if _same_grasp(r)
            else "It is another grasp than the isolated fruit's of sections 3-6, "
            f"{_fact(facts, GRASP)}: the isolated planner picks by Q alone, the scene plan by "
            "P(success) among the candidates that survive the plant and the arm's reach."
        ),
    ]
    s95 = _fact(facts, SQUEEZE_95)
    if r.get("p_success") is not None and r.get("squeeze_95_N") is None:
        s95 += (
            ": P(success) stays below 95 % at every squeeze the gripper and the bruise limit "
            "allow, or Δ and Θ keep it there"
        )
    lines.append(
        f"{_fact(facts, P_SUCCESS)}, from {r.get('p_success_samples') or 0} Monte Carlo samples; {s95}."
    )
    return "\n\n".join(lines)


_PLANNER_WORDS = re.compile(
    r"^\S+ from the (?:body, closing axis (?P<deg>-?\d+) deg above the equator|"
    r"(?P<part>\w+) at (?P<mm>-?[\d.]+) mm from O), azimuth (?P<az>-?\d+) deg, "
    r"roll (?P<roll>-?\d+) deg(?:: ratio [^,]+, needs (?P<need>[\d.]+) N per finger)?"
)
"""The planner's own words for a grasp (:class:`fracgrasp.grasping.planner.Recommendation`)."""


def _grasp_cell(text: str | None) -> str:
    """A strategy's best grasp in the report's one wording (:func:`grasp_words`), if it is
    in the planner's; otherwise as given."""
    if not text:
        return ""
    m = _PLANNER_WORDS.match(text)
    if m is None:
        return text
    where = (
        f"body {m['deg']} deg" if m["deg"] is not None else f"{m['part']} {float(m['mm']):.1f} mm"
    )
    need = f"; needs {float(m['need']):.3g} N per finger" if m["need"] else ""
    return f"{where}, azimuth {m['az']} deg, roll {m['roll']} deg{need}"


def strategies_text(summary: Mapping) -> str:
    """The ``strategies`` of the results as a table: every strategy scored, its load, Q, feasible, rank.

    Empty when the results have none (a plan from before they were scored).
    """
    rows = summary["results"].get("strategies")
    if not rows:
        return ""
    rows = sorted(rows, key=lambda s: (s.get("rank") is None, s.get("rank") or 0))
    table = [
        "| rank | strategy | failure load | Q | feasible | best grasp | note |",
        "|---:|---|---|---:|---|---|---|",
    ]
    for s in rows:
        cells = [
            "" if s.get("rank") is None else str(s["rank"]),
            f"**{s['strategy']}**" if s.get("rank") == 1 else s["strategy"],
            s.get("load") or "",
            _fmt(s.get("Q")),
            "yes" if s.get("feasible") else "no",
            _grasp_cell(s.get("grasp")),
            s.get("note") or "",
        ]
        table.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
    return (
        "## Strategies\n\nEvery way of failing the stem the planner scored (rank 1 is the "
        "recommended strategy; Q of its best grasp, eq. 14).\n\n" + "\n".join(table)
    )


def sensitivity_text(summary: Mapping) -> str:
    """The ``sensitivity`` of the results: the three inputs that drive P(success) and the strategy, and flips.

    Empty when the results have none (not computed).
    """
    sens = summary["results"].get("sensitivity")
    if not isinstance(sens, Mapping):
        return ""
    outputs = " and ".join(sens.get("outputs") or ())
    table = ["| input | S1 | ST | source |", "|---|---:|---:|---|"]
    for t in (sens.get("top_inputs") or ())[:3]:
        table.append(
            f"| {t['input']} | {t['S1']:.2f} | {t['ST']:.2f} | {str(t.get('source', '')).replace('|', '/')} |"
        )
    flips = sens.get("flips") or ()
    flip_lines = (
        "\n".join(
            f"* The strategy flips from {f['strategy_low']} at {f['input']} = "
            f"{_with_unit(f['low'], f['unit'])} to {f['strategy_high']} at "
            f"{_with_unit(f['high'], f['unit'])} (a warning)."
            for f in flips
        )
        if flips
        else "* No input flips the recommended strategy within its range."
    )
    return (
        f"## Sensitivity\n\nThe inputs that drive {outputs} most (Sobol indices: S1 alone, ST "
        f"with its interactions; {sens.get('samples', 0)} samples, {_fmt(sens.get('seconds'))} s), "
        "most influential first:\n\n" + "\n".join(table) + "\n\n" + flip_lines + _model_words(sens)
    )


def _model_words(sens: Mapping) -> str:
    """The stem model the indices are of, and the inputs varied given others (a calibrated joint)."""
    if not sens.get("model"):
        return ""
    out = f"\n\nThe plan's failure loads here are the {sens['model']}'s."
    coupled = [
        f"{name} × " + " × ".join(f"({other} / its nominal)^{e:.3g}" for other, e in given.items())
        for name, i in (sens.get("inputs") or {}).items()
        if (given := i.get("given"))
    ]
    if coupled:
        out += (
            " The joint's calibrated inputs are varied as their fit correlates them (each given the "
            "ones before it, so that the measured loads hold): " + "; ".join(coupled) + "."
        )
    return out


def closing_text(
    plan: HarvestPlan, summary: Mapping, sources: Mapping[str, str] | None = None
) -> str:
    """The report's end: its warnings, what this version could not compute, and every input with its source.

    The warnings are ``summary["warnings"]`` (:func:`report_warnings`); ``sources``:
    parameter -> its source (the crop table's ``_src`` column, set by the batch runner);
    without them an input is an *estimate* when ``summary["estimated"]`` names it, else blank.
    """
    sources = sources or {}
    estimated = summary.get("estimated") or ()
    found = summary.get("warnings") or ()
    parts = ["## Warnings\n\n" + ("\n".join(f"* {w}" for w in found) if found else "None.")]
    if plan.unavailable:
        parts.append(
            "## Not available in this version\n\n"
            + "\n".join(f"* {k}: {v}" for k, v in plan.unavailable.items())
        )
    inputs = ["| parameter | value | source |", "|---|---|---|"]
    for name, value in plan.params.as_person_facing().items():
        source = sources.get(name) or (
            "estimate" if name in estimated else "template default" if sources else ""
        )
        if value is None or name == "crop_name":
            source = ""  # not given, or the name itself: nothing to source
        inputs.append(f"| {name} | {value} | {source.replace('|', '/')} |")
    parts.append(
        "## Inputs\n\nAs given (units in the names), with the source of each value; *estimate* marks values "
        "that are not measurements (derivations in `data/crops_sources.md`); *template default* is the "
        "value of the template's parameters cell (the paper's tomato, `fracgrasp.crop.parameters.PARAMETERS`).\n\n"
        + "\n".join(inputs)
    )
    return "\n\n".join(parts)
