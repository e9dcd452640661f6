"""Monte Carlo P(success): zero spread is the nominal decision, closed forms, interval coverage, bootstrap."""

import math
import re

import numpy as np
import pytest
from scipy.stats import norm

import fracgrasp as fg
from fracgrasp.crop import models, parameters
from fracgrasp.crop import table as crops
from fracgrasp.scene import failure_point as fp
from fracgrasp.scene import plant as sc
from fracgrasp.scene import uncertainty as un

P = crops.validate_parameters({})
M = models.crop_models(P)
FRUIT = M.fruit
ISOLATED = sc.scene_from_dict({"name": "isolated"}, FRUIT)
FAIL = fp.scene_failure(ISOLATED, M, "paper")
FRICTION = M.friction.model
NOMINAL = (FRICTION.mxx, FRICTION.mxy, FRICTION.myy)


def _map():
    return fg.quality_map(
        FRUIT.sites(1, 2),
        FRICTION,
        FAIL.tasks,
        20.0,
        [0.0, 1.2],
        np.linspace(0, math.pi, 3, endpoint=False),
    )


def test_zero_spread_gives_the_nominal_decision():
    qm = _map()
    rm = un.crop_robust_map(M, ISOLATED, qm, un.Uncertainty(), 16, seed=3)
    nominal = qm.normal_force_needed.reshape(-1, len(qm.task_names))
    for squeeze in (0.5, 2.0, 5.0, 19.0):
        p, lo, hi = rm.p_success(squeeze)
        assert set(np.unique(p)) <= {0.0, 1.0}
        np.testing.assert_array_equal(p == 1.0, nominal <= squeeze)
    # above the bruise limit nothing is allowed
    assert not rm.p_success(P.bruise_limit * 1.01)[0].any()


@pytest.mark.slow
def test_p_success_is_monotone_in_the_squeeze_and_squeeze_for_95_delivers_it():
    qm = _map()
    u = un.Uncertainty(friction_cv=0.15, stem_radius_cv=0.1, strength_cv=0.2, fruit_size_cv=0.1)
    rm = un.crop_robust_map(M, ISOLATED, qm, u, 30, seed=5)
    grid = np.linspace(0.0, P.bruise_limit, 25)
    ps = np.array([rm.p_success(s)[0] for s in grid])
    assert np.all(np.diff(ps, axis=0) >= 0)
    assert ps[-1].max() > ps[0].max()  # the squeeze matters
    s95 = rm.squeeze_for(0.95)
    for c, t in zip(*np.nonzero(np.isfinite(s95)), strict=True):
        assert rm.p_success(s95[c, t])[0][c, t] >= 0.95
        assert (
            rm.p_success(s95[c, t] * (1 - 1e-9))[0][c, t] < 0.95 or s95[c, t] == rm.squeeze_range[0]
        )


def _strength_only(n, seed, cv, squeeze):
    """One grasp, the bend task: success iff the strength factor k <= min(squeeze / need, Δ / angle)."""
    qm = fg.quality_map(FRUIT.body_sites(1, 0.0), FRICTION, FAIL.tasks, 20.0)
    w = FAIL.tasks["bend"]
    angle, limit = FAIL.motions["bend"][1], FAIL.motions["bend"][2]

    def tasks(radius, strength, size):
        return {"bend": w * strength} if angle * strength <= limit else {}

    rm = un.robust_map(
        qm,
        lambda s: qm.sites,
        tasks,
        un.Uncertainty(strength_cv=cv),
        NOMINAL,
        un.MonteCarlo(n, seed, squeeze_range=(0.0, 20.0)),
    )
    need = float(qm.normal_force_needed[0, 0, 0, 0])
    x = min(squeeze / need, limit / angle)
    s2 = math.log1p(cv * cv)
    return rm, float(norm.cdf((math.log(x) + s2 / 2) / math.sqrt(s2)))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("n_samples", 0),
        ("seed", 1.5),
        ("squeeze_range", (5.0, 1.0)),
        ("squeeze_range", (-1.0, 2.0)),
    ],
)
def test_monte_carlo_options_name_the_bad_field_and_value(field, value):
    args = {"n_samples": 10, field: value}
    with pytest.raises(ValueError, match=rf"{field} must .* got {re.escape(repr(value))}"):
        un.MonteCarlo(**args)


def test_monte_carlo_matches_the_lognormal_closed_form():
    need = float(
        fg.quality_map(
            FRUIT.body_sites(1, 0.0), FRICTION, FAIL.tasks, 20.0
        ).normal_force_needed.ravel()[0]
    )
    rm, p_true = _strength_only(4000, 11, 0.25, 1.1 * need)
    assert 0.2 < p_true < 0.9
    p, lo, hi = rm.p_success(1.1 * need, confidence=0.999)
    assert lo[0, 0] <= p_true <= hi[0, 0]


@pytest.mark.slow
def test_wilson_interval_covers_the_truth_at_its_nominal_level():
    need = float(
        fg.quality_map(
            FRUIT.body_sites(1, 0.0), FRICTION, FAIL.tasks, 20.0
        ).normal_force_needed.ravel()[0]
    )
    hits, runs = 0, 300
    for seed in range(runs):
        rm, p_true = _strength_only(80, 1000 + seed, 0.25, 1.1 * need)
        _, lo, hi = rm.p_success(1.1 * need, confidence=0.90)
        hits += bool(lo[0, 0] <= p_true <= hi[0, 0])
    assert abs(hits / runs - 0.90) <= 0.05, hits / runs


def test_wilson_interval_closed_form_values():
    lo, hi = un.wilson_interval(50, 100, 0.95)
    # p = 0.5, n = 100, z = 1.95996: centre 0.5, half-width z sqrt(0.25/100 + z^2/40000) / (1 + z^2/100)
    z = norm.ppf(0.975)
    half = z * math.sqrt(0.25 / 100 + z * z / 40000) / (1 + z * z / 100)
    assert math.isclose(lo, 0.5 - half, rel_tol=1e-12) and math.isclose(
        hi, 0.5 + half, rel_tol=1e-12
    )


def test_same_seed_same_answer_other_seed_other_samples():
    qm = _map()
    u = un.Uncertainty(friction_cv=0.1, strength_cv=0.2)
    a = un.crop_robust_map(M, ISOLATED, qm, u, 5, seed=7).need
    b = un.crop_robust_map(M, ISOLATED, qm, u, 5, seed=7).need
    c = un.crop_robust_map(M, ISOLATED, qm, u, 5, seed=8).need
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_recommendation_respects_the_scene_filter():
    qm = _map()
    rm = un.crop_robust_map(M, ISOLATED, qm, un.Uncertainty(strength_cv=0.2), 30, seed=2)
    best = rm.recommend()
    ok = np.ones(qm.ratios.shape, bool)
    ok[best["index"]] = False
    other = rm.recommend(ok=ok)
    assert other["index"] != best["index"] and other["p"] <= best["p"]
    assert rm.recommend(ok=np.zeros(qm.ratios.shape, bool))["index"] is None


def test_strength_cv_table_has_a_source_per_material():
    for m in ("steel", "wood", "tomato", "anything"):
        cv, src = un.strength_cv(m)
        assert 0 < cv < 1 and src


def test_bad_cv_names_the_field():
    with pytest.raises(ValueError, match="strength_cv"):
        un.Uncertainty(strength_cv=-0.1)


def test_friction_bootstrap_spread_matches_the_fit_standard_errors():
    """Case-bootstrap refits scatter like the least-squares standard errors (two independent estimates)."""
    from fracgrasp.core.paths import DATA
    from fracgrasp.friction.identification import fit_friction_table
    from fracgrasp.friction.riglogs import load_rig_logs, sliding_table

    table = sliding_table(
        load_rig_logs(sorted((DATA / "rig_logs").glob("tomato_identification_*.csv")))
    )
    fit = fit_friction_table(table)
    boot = un.friction_bootstrap(table, 150, seed=4)
    ratio = boot.std(axis=0, ddof=1) / fit.std_errors
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio
    assert np.allclose(boot.mean(axis=0), fit.params, atol=3 * fit.std_errors)


def test_whole_map_through_robust_quality_map_equals_the_batches(monkeypatch):
    """The whole map goes through fracgrasp.grasping.robust_map; listing every candidate uses this module's batches."""
    qm = _map()
    u = un.Uncertainty(friction_cv=0.15, stem_radius_cv=0.1, strength_cv=0.2)
    with monkeypatch.context() as m:
        m.setattr(
            un, "_need_by_groups", lambda *a, **k: pytest.fail("whole map fell back to the batches")
        )
        a = un.crop_robust_map(M, ISOLATED, qm, u, 8, seed=9)
    b = un.crop_robust_map(
        M, ISOLATED, qm, u, 8, seed=9, candidates=np.argwhere(np.ones(qm.Q.shape, bool))
    )
    fa, fb = np.isfinite(a.need), np.isfinite(b.need)
    np.testing.assert_array_equal(fa, fb)
    assert fa.any() and (~fa).any()  # some samples exceed Δ
    np.testing.assert_allclose(a.need[fa], b.need[fb], rtol=1e-9)


# -- the coefficients of variation as crop-row columns a sweep varies (issue 10) -----------------


def _cv_sweep(overrides, items):
    """Plans of the tomato row over a ``--grid`` of CVs, through the sweep's jobs and the report's validation."""
    from fracgrasp.harvest import scene_plan as spn
    from fracgrasp.reports import batch, sweeps

    (base,) = batch.crop_jobs(None, ["tomato"], overrides=overrides)
    out = {}
    for job in sweeps.sweep_jobs(base, sweeps.parse_grid(items)):
        params = {k: v for k, v in job.parameters.items() if k not in parameters.REPORT_BOOKKEEPING}
        p = crops.validate_parameters(params, origin=job.origin)
        out[job.label["friction_cv"]] = spn.plan_in_scene(
            models.crop_models(p), p.scene, n_samples=60, reach=False, top=4
        )
    return out


@pytest.mark.slow
def test_sweep_over_friction_cv_gives_the_nominal_decision_at_zero_and_a_probability_above():
    fixed = {
        "map_positions": 4,
        "map_orientations": 4,
        "stem_radius_cv": 0,
        "strength_cv": 0,
        "fruit_size_cv": 0,
    }
    first = _cv_sweep(fixed, ["friction_cv=0"])[0]
    r = first.recommendation
    need = float(
        first.qmap.normal_force_needed[r["index"] + (first.qmap.task_names.index(r["task"]),)]
    )
    # a bruise limit 5 % above the best grasp's nominal squeeze: friction spread now matters
    plans = _cv_sweep({**fixed, "bruise_limit_N": 1.05 * need}, ["friction_cv=0,0.2"])
    zero, spread = plans[0], plans[0.2]
    rm = zero.robust
    hi = rm.squeeze_range[1]
    nominal = zero.qmap.normal_force_needed[tuple(rm.candidates.T)]  # (n_c, n_t)
    p0 = rm.p_success()[0]
    assert set(np.unique(p0)) <= {0.0, 1.0}
    np.testing.assert_array_equal(p0 == 1.0, nominal <= hi * (1 + 1e-9))
    # the best grasp's nominal decision: it fails the stem
    assert zero.results()["p_success"] == 1.0
    np.testing.assert_array_equal(spread.robust.candidates, rm.candidates)  # the same row's grasps
    p2 = spread.results()["p_success"]
    assert 0.0 < p2 < 1.0 and p2 != zero.results()["p_success"]
    assert (spread.robust.need.std(axis=0) / need).max() > 0.01  # M varies: so does the squeeze
    assert (rm.need.std(axis=0) / need).max() < 1e-12


def test_cv_columns_reach_the_uncertainty_and_a_bad_one_names_the_field():
    from fracgrasp.reports import sweeps

    assert sweeps.parse_grid(["friction_cv=0,0.2"]) == {"friction_cv": [0, 0.2]}
    p = crops.validate_parameters(
        {"friction_cv": 0.2, "stem_radius_cv": 0.05, "strength_cv": 0.0, "fruit_size_cv": 0.3}
    )
    mp = models.crop_models(p)
    u = un.crop_uncertainty(mp)
    assert (u.friction_cv, u.stem_radius_cv, u.strength_cv, u.fruit_size_cv) == (
        0.2,
        0.05,
        0.0,
        0.3,
    )
    assert u.sources["friction_cv"] == "crop row (friction_cv)"
    d = un.crop_uncertainty(M)  # empty columns: the stated defaults
    assert (d.friction_cv, d.stem_radius_cv, d.fruit_size_cv) == (un.DEFAULT_CV,) * 3
    assert d.strength_cv == un.strength_cv("tomato")[0]
    assert un.crop_uncertainty(mp, friction_cv=0.0).friction_cv == 0.0  # an argument wins
    for name in crops.UNCERTAINTY_CVS:
        with pytest.raises(parameters.CropParameterError, match=name) as info:
            crops.validate_parameters({name: -0.1})
        assert info.value.field == name


def test_friction_cv_on_a_rig_log_row_widens_the_bootstrap_only_when_given():
    row = models.crop_models(crops.load_crops()["tomato_riglog"])
    boot = un.crop_uncertainty(row, n_bootstrap=30)
    assert boot.friction_cv == 0.0 and boot.friction_samples is not None  # the bootstrap alone
    wide = un.crop_uncertainty(row, friction_cv=0.3, n_bootstrap=30)
    a = boot.draw(NOMINAL, 2000, seed=1)
    b = wide.draw(NOMINAL, 2000, seed=1)
    for k in ("radius", "strength", "size"):  # the other factors keep their stream
        np.testing.assert_array_equal(a[k], b[k])
    ratio = b["friction"][:, 0] / a["friction"][:, 0]  # the same bootstrap rows, times the factor
    assert abs(ratio.mean() - 1) < 0.03 and abs(ratio.std() / ratio.mean() - 0.3) < 0.03


# -- fruit size of a truss (issue 10) -----------------------------------------------------------


TRUSS = sc.load_scene("truss_harvest", FRUIT)
# the tomato's Δ = 20° cannot fail the 3 mm peduncle (it needs 44°); allow the truss's swing
P_TRUSS = crops.validate_parameters({"max_bend_deg": 60, "max_twist_deg": 90})
M_TRUSS = models.crop_models(P_TRUSS)


def _truss_map(n_ped=1, n_body=2, az=(0.0, 1.0)):
    failure = fp.scene_failure(TRUSS, M_TRUSS, "paper")
    assert failure.task.feasible
    sites, _, _ = fp.truss_sites(TRUSS, n_ped, n_body, list(az))
    return fg.quality_map(sites, FRICTION, failure.tasks, 20.0, [0.0], [0.0, 1.5]), failure


def test_scaled_truss_weighs_factor_cubed_and_its_sites_match_a_rebuilt_truss():
    big = sc.scaled_fruits(TRUSS, 1.1)
    # the peduncle is horizontal, the fruits drop vertically: the lever arms about O2 stay
    np.testing.assert_allclose(big.gravity_moment(), 1.1**3 * TRUSS.gravity_moment(), rtol=1e-12)
    assert np.linalg.norm(TRUSS.gravity_moment()) > 0
    qm, _ = _truss_map()
    moved = fp.scaled_truss_sites(qm.sites, TRUSS, big)
    rebuilt, _, _ = fp.truss_sites(big, 1, 2, [0.0, 1.0])  # an independent construction
    assert len(moved) == len(rebuilt)
    for a, b in zip(moved, rebuilt, strict=True):
        assert a.part == b.part
        np.testing.assert_allclose(a.contacts, b.contacts, atol=1e-15)
        np.testing.assert_allclose(a.center, b.center, atol=1e-15)


def test_truss_fruit_size_zero_cv_is_nominal_and_a_spread_moves_every_grasp():
    qm, failure = _truss_map()
    zero = un.crop_robust_map(M_TRUSS, TRUSS, qm, un.Uncertainty(), 6, seed=2)
    nominal = qm.normal_force_needed.reshape(-1, len(qm.task_names))
    fin = np.isfinite(nominal)
    assert fin.any()
    for n in range(zero.n_samples):
        np.testing.assert_allclose(zero.need[n][fin], nominal[fin], rtol=1e-9)
    rm = un.crop_robust_map(M_TRUSS, TRUSS, qm, un.Uncertainty(fruit_size_cv=0.15), 12, seed=2)
    spread = np.nanstd(np.where(np.isfinite(rm.need), rm.need, np.nan), axis=0)
    body = np.array([s.part == "body" for s in qm.sites])
    site_of = rm.candidates[:, 0]
    # body grasps move with their fruit; peduncle grasps feel the truss's weight change
    assert np.all(spread[body[site_of] & fin.all(axis=1)] > 0)
    assert np.all(spread[~body[site_of] & fin.all(axis=1)] > 0)
    # closed form on the peduncle: the weight is factor**3 times the nominal, the gripper
    # supplies M_b b - factor**3 M_g along the same line, so the squeeze scales with its length
    Mg = TRUSS.gravity_moment()
    w = failure.tasks[qm.task_names[0]][3:]
    size = un.Uncertainty(fruit_size_cv=0.15).draw(NOMINAL, 12, seed=2)["size"]
    kept = size[size**3 * np.linalg.norm(Mg) < failure.task.failure.pure_bending_moment]
    assert rm.n_samples == len(kept) and rm.rejected == 12 - len(kept)
    ped = np.nonzero(~body[site_of] & fin.all(axis=1))[0]
    for n, k in enumerate(kept):
        w_n = w + Mg - k**3 * Mg
        expect = nominal[ped, 0] * np.linalg.norm(w_n) / np.linalg.norm(w)
        np.testing.assert_allclose(rm.need[n, ped, 0], expect, rtol=1e-9)
    assert len(kept) >= 6


def test_a_truss_that_its_own_weight_would_break_is_rejected_not_counted():
    """Samples where k**3 |M_g| reaches the peduncle's bending strength s c**3 ... contradict the plant."""
    qm, failure = _truss_map()
    u = un.Uncertainty(stem_radius_cv=0.1, strength_cv=0.2, fruit_size_cv=0.3)
    rm = un.crop_robust_map(M_TRUSS, TRUSS, qm, u, 200, seed=4)
    d = u.draw(NOMINAL, 200, seed=4)
    # pure bending fails at S pi c**3 / 4: it scales with the strength and the radius cubed
    strength = failure.task.failure.pure_bending_moment * d["strength"] * d["radius"] ** 3
    broken = d["size"] ** 3 * np.linalg.norm(TRUSS.gravity_moment()) >= strength
    assert 10 < broken.sum() < 190  # both kinds present at these spreads
    assert rm.rejected == int(broken.sum()) and rm.n_samples == 200 - rm.rejected
    assert np.isfinite(rm.need).any()
    with pytest.raises(
        ValueError, match="contradict the plant"
    ):  # a truss too heavy for any sample
        heavy = sc.scaled_fruits(TRUSS, 1.6)
        un.crop_robust_map(M_TRUSS, heavy, qm, un.Uncertainty(), 3, seed=0)


# -- the Monte Carlo's per-sample geometry (issue 21 §3) ------------------------------------------


def test_a_draw_is_its_base_friction_times_its_factor_in_the_old_stream():
    """``friction`` = ``friction_base * friction_factor``, drawn as before: the nominal case is the
    lognormal factor of ``friction_cv`` (first in the stream), a bootstrap row times one."""
    u = un.Uncertainty(friction_cv=0.2, stem_radius_cv=0.1, strength_cv=0.1, fruit_size_cv=0.1)
    d = u.draw(NOMINAL, 50, seed=7)
    rng = np.random.default_rng(7)
    factor = un.lognormal_factors(rng, 0.2, 50)
    np.testing.assert_array_equal(d["friction_factor"], factor)
    np.testing.assert_array_equal(d["friction"], np.outer(factor, NOMINAL))
    np.testing.assert_array_equal(d["friction_base"], np.tile(NOMINAL, (50, 1)))
    np.testing.assert_array_equal(d["radius"], un.lognormal_factors(rng, 0.1, 50))
    rows = np.array([NOMINAL, (0.3, 0.01, 0.2), (0.25, -0.02, 0.3)])
    for cv in (0.0, 0.3):
        b = un.Uncertainty(friction_cv=cv, friction_samples=rows).draw(NOMINAL, 40, seed=2)
        assert {tuple(r) for r in b["friction_base"]} <= {tuple(r) for r in rows}
        np.testing.assert_array_equal(
            b["friction"], b["friction_base"] * b["friction_factor"][:, None]
        )
        assert (np.all(b["friction_factor"] == 1.0)) == (cv == 0.0)


@pytest.mark.parametrize("conservative", [True, False])
@pytest.mark.parametrize("m", [NOMINAL, (0.3, 0.0, 0.3), (0.2031, -0.0073, 0.2106)])
def test_the_pyramid_of_a_scaled_friction_is_the_scaled_pyramid_with_the_same_edges(
    m, conservative
):
    """Eq. (10)'s mu is linear in M and the conservative LP homogeneous: the pyramid of c M is
    diag(c, c, 1) times that of M (what the batched Monte Carlo builds once per base), and a
    cone's edges are those of its linear image."""
    from fracgrasp.grasping.edge_structure import contact_edges
    from fracgrasp.grasping.grasp import contact_pyramid

    g0, _ = contact_pyramid(fg.AnisotropicFriction(*m), 15, conservative)
    edges0 = {tuple(sorted(e)) for e in contact_edges(g0.T)}
    for c in (0.7, 0.93, 1.0 + 1e-9, 1.4):
        g, _ = contact_pyramid(fg.AnisotropicFriction(*(c * np.asarray(m))), 15, conservative)
        np.testing.assert_allclose(g0 * [c, c, 1.0], g, rtol=1e-12, atol=1e-15)
        assert {tuple(sorted(e)) for e in contact_edges(g.T)} == edges0


def test_a_scaled_fruit_s_sites_are_the_rebuilt_fruit_s():
    """crop_sampling scales the body sites about the calyx (contacts times the factor, the centre
    dropping by the polar semi-axis); a fruit rebuilt with the scaled semi-axes has the same."""
    qm = fg.quality_map(FRUIT.sites(2, 4), FRICTION, FAIL.tasks, 20.0, [0.0], [0.0])
    sampling = un.crop_sampling(M, ISOLATED, qm)
    assert sampling.sites(1.0) is qm.sites
    for z in (0.8, 1.13):
        f = fg.Fruit(FRUIT.body_radius * z, FRUIT.stem_radius, FRUIT.stem_length, FRUIT.polar * z)
        rebuilt = f.sites(2, 4, qm.sites[-1].parameter)
        for a, b in zip(sampling.sites(z), rebuilt, strict=True):
            assert (a.part, a.parameter) == (b.part, b.parameter)
            np.testing.assert_allclose(a.contacts, b.contacts, rtol=1e-14, atol=1e-16)
            np.testing.assert_allclose(a.center, b.center, rtol=1e-14, atol=1e-16)
            np.testing.assert_array_equal(a.frame, b.frame)
        assert sampling.sites(z)[-1].center[2] == pytest.approx(
            -(FRUIT.stem_length + FRUIT.polar * z)
        )


def test_friction_bootstrap_refits_as_fit_friction_table_on_the_drawn_rows():
    """The columns read once give the refits of fit_friction_table on each resampled table, bit
    for bit (the same rows drawn, the same fit)."""
    import warnings

    table = models.crop_models(crops.load_crops()["tomato_riglog"]).friction.table
    got = un.friction_bootstrap(table, 6, seed=3)
    rng = np.random.default_rng(3)
    dirs = np.round(np.asarray(table["direction_deg"], float) % 180.0, 6)
    want = []
    while len(want) < 6:
        idx = rng.integers(0, len(table), len(table))
        if len(np.unique(dirs[idx])) < min(len(np.unique(dirs)), 3):
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            want.append(fg.fit_friction_table(table.iloc[idx].reset_index(drop=True)).params)
    np.testing.assert_array_equal(got, np.array(want))
