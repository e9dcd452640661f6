"""The abscission joint (fracgrasp.mechanics.abscission) and its calibration (fracgrasp.crop.calibration)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tiers import property_tiers

from fracgrasp.crop import calibration as cal
from fracgrasp.crop.detachment import ABSCISSION_MODEL, detachment_load
from fracgrasp.crop.parameters import CropParameterError
from fracgrasp.crop.table import read_crop_table, validate_parameters
from fracgrasp.mechanics.abscission import (
    AbscissionJoint,
    least_shear_to_tensile_ratio,
    power_law,
)

ROWS = cal.read_field_measurements()
BY_ID = {r.id: r for r in ROWS}
TABLE = {rec.name: rec for rec in read_crop_table()}

# -- the joint: closed forms ---------------------------------------------------------------

positive = st.floats(0.1, 10.0)


def pure_loads_are_the_closed_forms_and_lie_on_the_surface(a, s_t, t_s):
    j = AbscissionJoint(a * 1e-3, s_t * 1e6, t_s * 1e6)
    r = a * 1e-3
    assert j.pull_force() == pytest.approx(s_t * 1e6 * math.pi * r**2, rel=1e-12)
    assert j.twist_moment() == pytest.approx(t_s * 1e6 * math.pi * r**3 / 2, rel=1e-12)
    assert j.bending_moment() == pytest.approx(s_t * 1e6 * math.pi * r**3 / 4, rel=1e-12)
    assert j.failure_index(force=j.pull_force()) == pytest.approx(1.0, rel=1e-12)
    assert j.failure_index(torsion=j.twist_moment()) == pytest.approx(1.0, rel=1e-12)
    assert j.failure_index(bending=j.bending_moment()) == pytest.approx(1.0, rel=1e-12)
    # F / M_t = 2 sigma_t / (tau_s a): free, unlike the uniform beam's 2 / c
    assert j.pull_force() / j.twist_moment() == pytest.approx(2 * s_t / (t_s * r), rel=1e-12)


# one body in both tiers (tests/tiers.py): its first 25 examples here, all 100 in the slow tier
(
    test_pure_loads_are_the_closed_forms_and_lie_on_the_surface,
    test_pure_loads_are_the_closed_forms_and_lie_on_the_surface_100,
) = property_tiers(
    pure_loads_are_the_closed_forms_and_lie_on_the_surface,
    a=positive,
    s_t=positive,
    t_s=positive,
    examples=100,
    default=25,
)


@settings(max_examples=50)
@given(u=st.floats(0.0, 1.0), scale=st.floats(0.1, 10.0))
def test_pull_with_twist_is_the_quadratic_ellipse(u, scale):
    # (F/F0)^2 + (M_t/M0)^2 = 1 at failure: the quadratic stress criterion in load space
    j = AbscissionJoint(0.001, 5e6, 20e6)
    F0, M0 = j.pull_force(), j.twist_moment()
    F, M = u * F0, math.sqrt(1 - u * u) * M0
    assert j.failure_index(force=F, torsion=M) == pytest.approx(1.0, rel=1e-12)
    assert j.load_factor(force=scale * F, torsion=scale * M) == pytest.approx(1 / scale, rel=1e-12)


def test_compression_does_not_open_the_layer():
    j = AbscissionJoint(0.001, 5e6, 20e6)
    assert j.load_factor(force=-100.0) == math.inf
    assert j.failure_index(force=-j.pull_force(), torsion=j.twist_moment()) == pytest.approx(1.0)


def test_bad_joint_names_the_field():
    with pytest.raises(ValueError, match="shear_strength must be a positive"):
        AbscissionJoint(0.001, 5e6, -1.0)
    with pytest.raises(ValueError, match="predicts no 'length'"):
        power_law("abscission", "length")


def test_any_section_inside_c_needs_the_shear_ratio():
    # M_t <= tau_s c A, F = sigma_t A for any section inside c failing at uniform stress;
    # a solid joint of radius a <= c (elastic, M_t = tau pi a^3 / 2) carries even less.
    c, F, M = 1.25e-3, 28.3, 0.257
    k = least_shear_to_tensile_ratio(F, M, c)
    assert k == pytest.approx(M / (F * c))
    for a in (0.3 * c, c):
        j = AbscissionJoint(a, F / (math.pi * a**2), k * F / (math.pi * a**2))
        assert j.pull_force() == pytest.approx(F)
        assert j.twist_moment() <= M * (1 + 1e-12)


# -- calibration on synthetic data with a known answer -------------------------------------


TRUE = {"radius": 0.9e-3, "tensile_strength": 3e6, "shear_strength": 12e6}


def _synthetic(rng, s, n_each=4):
    laws = {q: power_law("abscission", q) for q in ("pull_force", "twisting_moment", "diameter")}
    obs = []
    for q, law in laws.items():
        for i in range(n_each):
            value = law(*TRUE.values()) * math.exp(s * rng.standard_normal())
            obs.append(cal.Observation(f"{q}{i}", q, value, s, "synthetic"))
    return obs


def test_calibration_recovers_the_parameters_without_noise():
    obs = [
        cal.Observation(
            o.label, o.quantity, power_law("abscission", o.quantity)(*TRUE.values()), 0.2, ""
        )
        for o in _synthetic(np.random.default_rng(0), 0.2, 1)
    ]
    fit = cal.fit_power_laws("syn", "abscission", obs, [])
    for name, value in TRUE.items():
        assert fit.estimate[name] == pytest.approx(value, rel=1e-10)
        lo, hi = fit.interval(name)
        assert lo < value < hi


def test_intervals_cover_at_the_nominal_rate():
    # 400 synthetic data sets: each 95 % interval covers the truth 95 % of the time
    # (binomial SD 1.1 %; the band 0.92-0.98 is 2.7 SD either side).
    rng = np.random.default_rng(7)
    hits = {name: 0 for name in TRUE}
    n = 400
    for _ in range(n):
        fit = cal.fit_power_laws("syn", "abscission", _synthetic(rng, 0.3), [])
        for name, value in TRUE.items():
            lo, hi = fit.interval(name)
            hits[name] += lo <= value <= hi
    for name, k in hits.items():
        assert 0.92 <= k / n <= 0.98, (name, k)


def test_bootstrap_agrees_with_the_profile_interval():
    fit = cal.fit_power_laws("syn", "abscission", _synthetic(np.random.default_rng(3), 0.3), [])
    boot = cal.bootstrap_intervals(fit, n=1500, seed=1)
    for name in TRUE:
        lo, hi = fit.interval(name)
        blo, bhi = boot[name]
        # same width in log space to the Monte Carlo error of 1500 draws (~5 %)
        assert math.log(bhi / blo) == pytest.approx(math.log(hi / lo), rel=0.08)


def test_pull_and_twist_alone_leave_the_radius_to_the_prior():
    obs = [o for o in _synthetic(np.random.default_rng(0), 0.2, 1) if o.quantity != "diameter"]
    with pytest.raises(cal.NotIdentifiedError, match="radius"):
        cal.fit_power_laws("syn", "abscission", obs, [])
    prior = cal.Prior("a", {"radius": 1.0}, 1e-3, 0.1, "")
    fit = cal.fit_power_laws("syn", "abscission", obs, [prior])
    assert fit.interval("radius") == pytest.approx(
        (1e-3 * math.exp(-cal.Z95 * 0.1), 1e-3 * math.exp(cal.Z95 * 0.1)), rel=1e-9
    )


# -- the field data -----------------------------------------------------------------------


def _apple():
    F1, T1 = BY_ID["FM001"].value, BY_ID["FM002"].value  # Dickinson 2022 (95th percentiles)
    F2, T2 = BY_ID["FM038"].value, BY_ID["FM039"].value  # J. JSAM 61(1)
    return F1, T1, F2, T2, TABLE["apple"].validate().stem_radius


def test_scatter_and_tissue_ratio_from_the_table():
    # pooled over the (crop, quantity) groups with two populations: apple pulls, apple twists,
    # cherry pulls; each pair adds (ln ratio)^2 / 2 and one degree of freedom
    s, ids = cal.cultivar_scatter(ROWS)
    pairs = [("FM001", "FM038"), ("FM002", "FM039"), ("FM004", "FM005")]
    assert set(ids) == {i for pair in pairs for i in pair}
    ss = sum(math.log(BY_ID[a].value / BY_ID[b].value) ** 2 / 2 for a, b in pairs)
    assert s == pytest.approx(math.sqrt(ss / 3), rel=1e-12)
    prior = cal.shear_to_tensile_prior(ROWS)
    ratios = [
        math.sqrt(BY_ID[sh].range_low * BY_ID[sh].range_high)
        / math.sqrt(BY_ID[te].range_low * BY_ID[te].range_high)
        for sh, te in (("FM016", "FM015"), ("FM018", "FM017"), ("FM020", "FM019"))
    ]
    assert prior.value == pytest.approx(math.exp(np.mean(np.log(ratios))), rel=1e-12)
    assert prior.log_sd == pytest.approx(np.std(np.log(ratios), ddof=1), rel=1e-12)


def test_apple_joint_is_the_geometric_mean_of_the_studies_and_the_table_holds_it():
    F1, T1, F2, T2, c = _apple()
    F, T = math.sqrt(F1 * F2), math.sqrt(T1 * T2)
    fit = cal.fit_with_ratio_if_needed("apple")
    assert fit.estimate["tensile_strength"] == pytest.approx(F / (math.pi * c**2), rel=1e-9)
    assert fit.estimate["shear_strength"] == pytest.approx(2 * T / (math.pi * c**3), rel=1e-9)
    assert fit.estimate["radius"] == pytest.approx(c, rel=1e-9)  # the prior: nothing measured it
    pull, twist = detachment_load("apple", "pull"), detachment_load("apple", "twist")
    assert pull.model == twist.model == ABSCISSION_MODEL
    assert pull.value == pytest.approx(F, rel=5e-4)  # the table's 4 significant figures
    assert twist.value == pytest.approx(T, rel=5e-4)
    assert twist.input("shear strength τ_s").source.startswith("measured: ")
    # the joint needs tau_s / sigma_t = 2 T / (F c), about 5; tissue measures about 0.2, and any
    # section inside c needs at least (T / F) / c
    ratio = fit.estimate["shear_strength"] / fit.estimate["tensile_strength"]
    assert ratio == pytest.approx(2 * T / (F * c), rel=1e-9)
    assert ratio > 20 * cal.shear_to_tensile_prior(ROWS).value
    assert least_shear_to_tensile_ratio(F1, T1, c) == pytest.approx(T1 / (F1 * c))
    assert least_shear_to_tensile_ratio(F1, T1, c) > 7  # Dickinson's pair
    assert least_shear_to_tensile_ratio(F2, T2, c) < 1  # the JSAM pair fits a tissue-like joint


def test_the_uniform_beam_cannot_fit_the_apple():
    F1, T1, F2, T2, c = _apple()
    # F / M_t = 2 / c = 1600 1/m under the beam; measured 110 1/m (Dickinson), 940 1/m (JSAM)
    assert 2 / c == pytest.approx(1600.0)
    assert F1 / T1 == pytest.approx(110.1, rel=1e-3)
    assert F2 / T2 == pytest.approx(940.0, rel=1e-3)
    fit = cal.calibrate_crop("apple", "uniform")
    res, c_hat = fit.residuals(), fit.estimate["radius"]
    # one strength: within each study the residuals differ by ln((2 / c) / (F / M_t))
    for f, t, (i, j) in ((F1, T1, ("FM001", "FM002")), (F2, T2, ("FM038", "FM039"))):
        assert res[i] - res[j] == pytest.approx(math.log((2 / c_hat) / (f / t)), rel=1e-9)
    assert res["FM001"] > math.log(2) and res["FM002"] < -math.log(2)


def test_cherry_joint_is_the_geometric_mean_of_the_cultivars():
    p = TABLE["cherry"].validate()
    force = math.sqrt(BY_ID["FM004"].value * BY_ID["FM005"].value)
    fit = cal.fit_with_ratio_if_needed("cherry")
    assert fit.predict("pull_force") == pytest.approx(force, rel=1e-9)
    assert p.abscission_tensile_strength == pytest.approx(
        force / (math.pi * p.abscission_radius**2), rel=5e-4
    )
    assert p.abscission_shear_strength == pytest.approx(
        cal.shear_to_tensile_prior(ROWS).value * p.abscission_tensile_strength, rel=5e-4
    )


# -- held out ------------------------------------------------------------------------------
# The band a held-out ratio is asserted in is its 95 % predictive factor: the fit's
# uncertainty and a new measurement's scatter s, the pooled between-population SD of the
# table's own detachment loads (cultivar_scatter, 0.73 in ln: the two apple studies' twists
# differ 5.1-fold).  That is what the data supports; it is wide, so each test also states
# the ratio's closed form and whether it is within 1.5.


def test_held_out_cherry_cultivar_predicts_the_other_within_its_band():
    # Fit to one cultivar, predict the other.  Both models have no cultivar input, so the
    # prediction is the other cultivar's value and the ratio is the cultivar spread,
    # 10.40 / 6.42 = 1.62: inside the band exp(1.96 sqrt(2) s), not within 1.5.
    f4, f5 = BY_ID["FM004"].value, BY_ID["FM005"].value
    s, _ = cal.cultivar_scatter(ROWS)
    for model in ("abscission", "uniform"):
        out = {h.id: h for h in cal.held_out("cherry", model)}
        assert out["FM004"].ratio == pytest.approx(f5 / f4, rel=1e-9)
        assert out["FM005"].ratio == pytest.approx(f4 / f5, rel=1e-9)
        for h in out.values():
            assert h.within_band and h.by == "group"
            assert h.band == pytest.approx(math.exp(cal.Z95 * s * math.sqrt(2)), rel=0.02)
            assert not 1 / 1.5 <= h.ratio <= 1.5
    assert cal.held_out("cherry", by="quantity") == ()  # pulls only: nothing to cross


def test_held_out_apple_study_predicts_the_other():
    # Fit the joint to one study, predict the other: its strengths are that study's loads.
    F1, T1, F2, T2, _ = _apple()
    joint = {h.id: h for h in cal.held_out("apple", "abscission")}
    assert joint["FM001"].ratio == pytest.approx(F2 / F1, rel=1e-9)  # 1.66
    assert joint["FM038"].ratio == pytest.approx(F1 / F2, rel=1e-9)
    assert joint["FM002"].ratio == pytest.approx(T2 / T1, rel=1e-9)  # 0.195
    assert joint["FM039"].ratio == pytest.approx(T1 / T2, rel=1e-9)  # 5.14
    assert all(h.within_band for h in joint.values())
    assert not any(1 / 1.5 <= h.ratio <= 1.5 for h in joint.values())


def test_held_out_apple_twist_from_pull_on_the_same_fruit():
    # Fit to the pull, predict the twist (and the reverse) within one study.  The beam:
    # M_t = F c / 2.  The joint needs tau_s / sigma_t, taken from measured tissue (k = 0.205):
    # M_t = k F c / 2.  The beam predicts the JSAM pair within 1.7 and misses Dickinson's by 14.5.
    F1, T1, F2, T2, c = _apple()
    k = cal.shear_to_tensile_prior(ROWS).value
    beam = {h.id: h for h in cal.held_out("apple", "uniform", by="quantity")}
    joint = {h.id: h for h in cal.held_out("apple", "abscission", by="quantity")}
    for f, t, i, j in ((F1, T1, "FM001", "FM002"), (F2, T2, "FM038", "FM039")):
        assert beam[j].ratio == pytest.approx((f * c / 2) / t, rel=1e-9)
        assert beam[i].ratio == pytest.approx((2 * t / c) / f, rel=1e-9)
        assert joint[j].ratio == pytest.approx((k * f * c / 2) / t, rel=1e-9)
        assert joint[i].ratio == pytest.approx((2 * t / (k * c)) / f, rel=1e-9)
        assert beam[i].fitted_to == (j, "stem radius (crop table)")
        assert "tissue shear/tensile strength ratio" in joint[j].fitted_to
    assert not beam["FM002"].within_band and not beam["FM001"].within_band
    assert beam["FM039"].within_band and 1 / 2 < beam["FM039"].ratio < 1 / 1.5
    assert not joint["FM002"].within_band


# -- the crop table's columns ---------------------------------------------------------------


def test_abscission_columns_are_all_or_none():
    with pytest.raises(CropParameterError, match="abscission_shear_MPa must be given"):
        validate_parameters({"abscission_radius_mm": 1.0, "abscission_tensile_MPa": 5.0})
    with pytest.raises(CropParameterError, match="needs the columns"):
        validate_parameters({"failure_model": "abscission"})
    with pytest.raises(CropParameterError, match="failure_model must be one of"):
        validate_parameters({"failure_model": "beam"})
    with pytest.warns(UserWarning, match="wider than the stem"):
        validate_parameters(
            {
                "abscission_radius_mm": 2.0,
                "abscission_tensile_MPa": 5.0,
                "abscission_shear_MPa": 1.0,
            }
        )
    p = validate_parameters(
        {"abscission_radius_mm": 1.0, "abscission_tensile_MPa": 5.0, "abscission_shear_MPa": 2.0}
    )
    assert p.abscission_joint() == AbscissionJoint(1e-3, 5e6, 2e6)
    assert p.failure_model == "uniform"  # the columns alone do not switch the model
    d = detachment_load(p, "bend", model="abscission")
    assert d.value == pytest.approx(5e6 * math.pi * 1e-9 / 4 / (p.stem_length + p.fruit_length / 2))
    with pytest.raises(ValueError, match="has no abscission model"):
        detachment_load("tomato", "pull", model="abscission")


# -- every measurement beside the crop table ------------------------------------------------


def test_field_comparison_lists_every_row_with_its_counterpart():
    comp = {c.id: c for c in cal.field_comparison(ROWS)}
    assert set(comp) == set(BY_ID)
    F1, T1, F2, T2, c = _apple()
    apple = TABLE["apple"].validate()
    S = apple.ultimate_strength
    assert comp["FM001"].uniform == pytest.approx(S * math.pi * c**2, rel=1e-12)
    assert comp["FM002"].uniform == pytest.approx(S * math.pi * c**3 / 2, rel=1e-12)
    # S_u from the torques' geometric mean: the beam's pull is 2 sqrt(T1 T2) / c
    assert comp["FM001"].ratio("uniform") == pytest.approx(
        2 * math.sqrt(T1 * T2) / c / F1, rel=5e-4
    )
    assert comp["FM001"].ratio("abscission") == pytest.approx(math.sqrt(F2 / F1), rel=5e-4)
    # a sideways pull at the fruit over a straight one: c / (4 l_b) for either model
    l_b = apple.stem_length + apple.fruit_length / 2
    assert comp["FM040"].kind == "detachment ratio"
    for model in ("uniform", "abscission"):
        assert comp["FM040"].ratio(model) == pytest.approx(
            c / (4 * l_b) / BY_ID["FM040"].value, rel=1e-9
        )
    assert comp["FM003"].kind == "no counterpart"  # derived from FM001/FM002
    tomato = TABLE["tomato"].validate()
    assert comp["FM028"].kind == "crop-table input"
    assert comp["FM028"].uniform == pytest.approx(tomato.stem_length)
    assert comp["FM021"].kind == "no counterpart"  # grape is not a crop row
    f4, f5 = BY_ID["FM004"].value, BY_ID["FM005"].value
    assert comp["FM004"].ratio("abscission") == pytest.approx(math.sqrt(f5 / f4), rel=5e-4)


def test_crops_within_a_factor():
    comp = cal.field_comparison(ROWS)
    # the apple's two studies differ 5.1-fold in twist: no single value is within 1.5 of both
    # (sqrt(5.1) = 2.27); the cherry's cultivars sit sqrt(1.62) = 1.27 either side
    assert cal.crops_within(comp, "uniform") == {"apple": False, "cherry": True}
    assert cal.crops_within(comp, "abscission") == {"apple": False, "cherry": True}
    assert cal.crops_within(comp, "abscission", factor=2.3) == {"apple": True, "cherry": True}
    assert cal.crops_within(comp, "abscission", factor=1.2) == {"apple": False, "cherry": False}


def test_the_figure_draws_every_load():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fracgrasp.reports import field_plots

    comp = cal.field_comparison(ROWS)
    fig, (a, b) = plt.subplots(1, 2)
    points = field_plots.plot_predicted_vs_measured(a, comp, "uniform")
    assert {p[0] for p in points} == {"FM001", "FM002", "FM004", "FM005", "FM038", "FM039"}
    for pid, _measured, predicted in points:
        assert predicted == pytest.approx(next(c for c in comp if c.id == pid).uniform)
    held = cal.held_out("cherry")
    assert [p[0] for p in field_plots.plot_held_out(b, held)] == [h.id for h in held]
    plt.close(fig)


def test_the_printed_report():
    text = cal.report_text(ROWS)
    assert "apple" in text and "OUTSIDE" in text and "within 1.5x" in text


def test_a_measured_bending_moment_is_compared_as_a_moment():
    fake = cal.FieldRow(
        "X1", "apple", "any", "pedicel", "bending_moment", 0.1, "N·m", "mean",
        math.nan, "", math.nan, math.nan, "synthetic", "none",
    )  # fmt: skip
    (c,) = cal.field_comparison([fake])
    p = TABLE["apple"].validate()
    r = p.stem_radius
    assert c.kind == "detachment load"
    assert c.uniform == pytest.approx(p.ultimate_strength * math.pi * r**3 / 4, rel=1e-12)
    joint = p.abscission_joint()
    assert c.abscission == pytest.approx(joint.bending_moment(), rel=1e-12)
