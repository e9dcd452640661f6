"""Section 1 of a crop report follows the row's failure model (issue 18).

An abscission row's text names the joint, its criterion, its calibrated parameters with their
95 % intervals and sources, and the failure loads under it, checked against the joint's closed
forms written out here, against ``detachment_load`` and against the calibration; a uniform row's
text is the beam's, written out here in full from its eq. (9).
"""

from __future__ import annotations

import math
import re

import pytest

from fracgrasp.crop import models
from fracgrasp.crop import table as crops
from fracgrasp.crop.calibration import fit_with_ratio_if_needed
from fracgrasp.crop.detachment import ABSCISSION_MODEL, crop_levers, detachment_load, strategy_loads
from fracgrasp.harvest import plan as harvest
from fracgrasp.harvest.strategies import load_words
from fracgrasp.reports import crop_report

TINY = {"map_positions": 4, "map_orientations": 4, "n_sides": 8}
ROWS = {rec.name: rec for rec in crops.read_crop_table()}


def _plan(name: str | None = None, **overrides):
    raw = ROWS[name].validate().raw if name else {}
    p = crops.validate_parameters({**raw, **TINY, **overrides})
    return harvest.plan_harvest(models.crop_models(p), arm=False)


@pytest.fixture(scope="module")
def apple():
    return _plan("apple")


def _row_of(text: str, first_cell: str) -> list[str]:
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells[0] == first_cell:
            return cells
    raise AssertionError(f"no table row {first_cell!r} in:\n{text}")


def test_an_abscission_rows_task_text_names_the_joint_and_its_criterion(apple):
    text = crop_report.task_text(apple)
    assert f"**Failure model: {ABSCISSION_MODEL}**" in text
    assert "(⟨σ⟩/σ_t)² + (τ/τ_s)² ≥ 1" in text
    assert "Pure bending fails it" not in text and "S_u =" not in text  # not the beam's words


def test_the_joints_parameters_have_the_calibrations_intervals_and_the_tables_sources(apple):
    p = apple.params
    text = crop_report.task_text(apple)
    fit = fit_with_ratio_if_needed(p)
    src = ROWS["apple"].sources
    for symbol, col, value, name, k, unit in (
        ("a", "abscission_radius_mm", p.abscission_radius, "radius", 1e3, "mm"),
        ("σ_t", "abscission_tensile_MPa", p.abscission_tensile_strength, "tensile_strength", 1e-6, "MPa"),
        ("τ_s", "abscission_shear_MPa", p.abscission_shear_strength, "shear_strength", 1e-6, "MPa"),
    ):  # fmt: skip
        lo, hi = fit.interval(name)
        assert lo < value < hi
        cells = _row_of(text, f"{symbol} ({col})")
        assert cells[1] == f"{value * k:.4g} {unit}"
        assert cells[2] == f"{lo * k:.3g}-{hi * k:.3g} {unit}"
        assert cells[3] == src[col]
    assert "fitted to FM001, FM002, FM038, FM039" in text


def test_the_joints_pure_loads_are_its_closed_forms_and_detachment_load(apple):
    p = apple.params
    a, s_t, t_s = p.abscission_radius, p.abscission_tensile_strength, p.abscission_shear_strength
    l_b = p.stem_length + p.fruit_length / 2
    F, M_t, M_b = s_t * math.pi * a**2, t_s * math.pi * a**3 / 2, s_t * math.pi * a**3 / 4
    for strategy, value in (("pull", F), ("twist", M_t), ("bend", M_b / l_b)):
        assert detachment_load(p, strategy).value == pytest.approx(value, rel=1e-12)
    text = crop_report.task_text(apple)
    assert f"pull F = {F:.4g} N (F = σ_t pi a^2)" in text
    assert f"twist M_t = {M_t:.4g} N·m (M_t = τ_s pi a^3 / 2)" in text
    assert f"bend M_b = {M_b:.4g} N·m, a sideways force F_b = {M_b / l_b:.4g} N" in text


def test_every_strategys_failure_load_on_the_joint_is_listed(apple):
    p = apple.params
    loads = strategy_loads(p)
    text = crop_report.task_text(apple)
    l_b, l_t = crop_levers(p)
    for name, w in loads.items():
        cells = _row_of(text, name)
        if w.feasible:
            hand = math.hypot(w.F, w.M_b / l_b, w.M_t / l_t)  # the hand's force, written out
            assert cells[1:] == [load_words(w.wrench), f"{hand:.3g} N", "yes"], name
        else:
            assert cells[1] == "none" and cells[3] == f"no: {w.reason}", name
    # the joint's pure twist is beyond Θ for the apple: T0 = τ_s π a^3 / 2 > T
    twist = loads["twist"]
    assert not twist.feasible and twist.pure_torsion_moment > twist.M_t_max
    # the wrench the summary states (at a glance) is the one this section states in bold
    res = apple.results()
    w = loads["bend_and_twist"]
    assert res["eq9_M_b_Nm"] == w.M_b
    assert f"**Failure wrench (eq. 9 on the joint): M_b = {w.M_b:.4g} N·m" in text


def test_a_joint_no_calibration_describes_has_no_intervals_and_given_sources():
    plan = _plan("apple", abscission_tensile_MPa=100.0)
    text = crop_report.task_text(plan)
    assert "Intervals: none; no calibration describes these values" in text
    assert _row_of(text, "σ_t (abscission_tensile_MPa)")[1:] == ["100 MPa", "none", "given"]
    # the pull follows the row's value: σ_t π a^2
    a = plan.params.abscission_radius
    assert f"pull F = {100e6 * math.pi * a**2:.4g} N" in text
    # sources passed in are used as they are
    given = crop_report.task_text(plan, {"abscission_tensile_MPa": "a test value"})
    assert _row_of(given, "σ_t (abscission_tensile_MPa)")[3] == "a test value"


def test_a_uniform_rows_task_text_is_the_beams():
    """The tomato's section 1, every line written out from its eq. (9)."""
    plan = _plan()
    p, w = plan.params, plan.task.failure
    assert p.failure_model == "uniform" and w.feasible and p.behaviour == "brittle"
    expected = "\n".join(
        [
            f"Stem: circle, virtual cylinder radius c = {p.section().c * 1e3:.3g} mm, length l = "
            f"{p.stem_length * 1e3:.3g} mm; brittle, E = {p.youngs_modulus / 1e6:.4g} MPa, "
            f"S_u = {p.ultimate_strength / 1e6:.4g} MPa.",
            "",
            f"Pure bending fails it at M_b = {w.pure_bending_moment:.4g} N·m, pure torsion at "
            f"M_t = {w.pure_torsion_moment:.4g} N·m; the motion limits allow M_b ≤ "
            f"{w.M_b_max:.4g} N·m (Δ) and M_t ≤ {w.M_t_max:.4g} N·m (Θ).",
            "",
            f"**Failure wrench: M_b = {w.M_b:.4g} N·m, M_t = {w.M_t:.4g} N·m ({w.mode})**"
            + (f", on the {w.active_limit} limit." if w.active_limit else ", inside both limits."),
        ]
    )
    assert crop_report.task_text(plan) == expected
    assert not re.search("abscission|σ_t", expected)


def test_the_sensitivity_section_names_the_stem_model_and_the_joints_coupled_inputs():
    from fracgrasp.harvest.sensitivity import SensitivityOptions

    p = crops.validate_parameters({**ROWS["apple"].validate().raw, **TINY})
    small = SensitivityOptions(samples=32, sweep_points=9)
    plan = harvest.plan_harvest(models.crop_models(p), arm=False, sensitivity=small)
    text = crop_report.sensitivity_text(crop_report.report_summary(plan))
    assert f"The plan's failure loads here are the {ABSCISSION_MODEL}'s." in text
    # the apple's pull fixes σ_t a^2 and its twist τ_s a^3: exponents -2 and -3 on the radius
    assert "abscission_tensile_MPa × (abscission_radius_mm / its nominal)^-2" in text
    assert "abscission_shear_MPa × (abscission_radius_mm / its nominal)^-3" in text
    beam = harvest.plan_harvest(
        models.crop_models(crops.validate_parameters(TINY)), arm=False, sensitivity=small
    )
    beam_text = crop_report.sensitivity_text(crop_report.report_summary(beam))
    assert "uniform beam (virtual cylinder)'s." in beam_text and "correlates" not in beam_text
