"""Identification of eq. (10) (Table 2) and its validation (Fig. 8 d-f)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import optimize, stats

from fracgrasp.friction.anisotropic import AnisotropicFriction, load_friction_table
from fracgrasp.friction.identification import (
    PD_FLOOR,
    FitOptions,
    distinct_directions,
    fit_friction,
    fit_friction_table,
    recovery_table,
    validate_friction,
)
from fracgrasp.friction.riglogs import FRICTION_RATIO_RANGE, RigLogError, RigLogPlausibilityWarning

TRUTH = load_friction_table()


@st.composite
def pd_models(draw):
    mu_min = draw(st.floats(0.05, 1.0))
    ratio = draw(st.floats(1.0, 3.0))
    return AnisotropicFriction.from_principal(mu_min * ratio, mu_min, draw(st.floats(-4, 4)))


def _design(rng, directions_deg, per_direction=8, fn_range=(0.5, 3.0)):
    theta = np.radians(np.repeat(directions_deg, per_direction))
    fn = rng.uniform(*fn_range, theta.size)
    return theta, fn


def _binomial_band(n, p, z=4.0):
    mean, sd = n * p, math.sqrt(n * p * (1 - p))
    return mean - z * sd, mean + z * sd


@given(
    pd_models(), st.lists(st.floats(0, 2 * np.pi), min_size=3, max_size=8), st.integers(0, 2**31)
)
@settings(max_examples=50, deadline=None)
def test_noise_free_samples_recover_M(model, directions, seed):
    theta = np.asarray(directions)
    if distinct_directions(theta).size < 3 or np.ptp(np.mod(theta, np.pi)) < 0.2:
        theta = np.concatenate([theta, [0.0, 1.0, 2.0]])
    fn = np.random.default_rng(seed).uniform(0.5, 5.0, theta.size)
    fit = fit_friction(theta, fn, fn * model.mu(theta))
    np.testing.assert_allclose(fit.params, [model.mxx, model.mxy, model.myy], atol=1e-9)
    assert not fit.constrained
    np.testing.assert_allclose(fit.residuals, 0.0, atol=1e-9)


# relative weighting (the rig logs' fit) in the default tier, absolute in the slow tier
@pytest.mark.parametrize(
    "weighting", [pytest.param("absolute", marks=pytest.mark.slow), "relative"]
)
def test_t_intervals_cover_at_the_stated_rate(weighting):
    rng = np.random.default_rng(20261214)
    truth = TRUTH["wood"]
    reps, conf = 400, 0.9
    hits = np.zeros(3)
    for _ in range(reps):
        theta, fn = _design(rng, [30, 60, 135], per_direction=4)
        clean = fn * truth.mu(theta)
        noise = rng.normal(0, 0.02, theta.size) * (fn if weighting == "relative" else 1.0)
        fit = fit_friction(
            theta, fn, clean + noise, FitOptions(confidence=conf), weighting=weighting
        )
        truth_p = np.array([truth.mxx, truth.mxy, truth.myy])
        hits += (fit.intervals[:, 0] <= truth_p) & (truth_p <= fit.intervals[:, 1])
    lo, hi = _binomial_band(reps, conf)
    assert np.all((hits >= lo) & (hits <= hi)), hits


def test_prediction_intervals_cover_new_measurements():
    rng = np.random.default_rng(7)
    truth = TRUTH["tomato"]
    reps, conf, inside = 300, 0.9, 0
    for _ in range(reps):
        theta, fn = _design(rng, [30, 90, 120], per_direction=4)
        ft = fn * truth.mu(theta) + rng.normal(0, 0.02, theta.size)
        fit = fit_friction(theta, fn, ft, FitOptions(confidence=conf))
        new_theta, new_fn = math.radians(60.0), 2 * rng.uniform(0.5, 3.0)
        new_ft = new_fn * truth.mu(new_theta) + rng.normal(0, 0.02)
        lo, hi = fit.prediction_interval(new_theta, new_fn)
        inside += bool(lo[0] <= new_ft <= hi[0])
    lo, hi = _binomial_band(reps, conf)
    assert lo <= inside <= hi


# gaussian noise in the default tier, uniform noise in the slow tier
@pytest.mark.parametrize("noise", ["gaussian", pytest.param("uniform", marks=pytest.mark.slow)])
def test_bootstrap_t_intervals_cover_at_the_stated_rate_with_three_segments_per_direction(noise):
    """The rig's design: 3 directions x 3 set-points, one point per segment (9 samples, 6 dof)."""
    rng = np.random.default_rng(20261215)
    truth = TRUTH["tomato"]
    truth_p = np.array([truth.mxx, truth.mxy, truth.myy])
    theta = np.radians(np.repeat([30.0, 90.0, 120.0], 3))
    fn = np.tile([1.0, 2.0, 3.0], 3)
    reps, conf = 300, 0.9
    hits = np.zeros(3)
    for _ in range(reps):
        e = (
            rng.standard_normal(9)
            if noise == "gaussian"
            else rng.uniform(-math.sqrt(3), math.sqrt(3), 9)
        )
        ft = fn * (
            truth.mu(theta) + 0.01 * e
        )  # relative noise: the patch-to-patch scatter of the rig
        fit = fit_friction(
            theta,
            fn,
            ft,
            FitOptions(confidence=conf, n_bootstrap=300, seed=int(rng.integers(2**31))),
            weighting="relative",
        )
        hits += (fit.bootstrap_intervals[:, 0] <= truth_p) & (
            truth_p <= fit.bootstrap_intervals[:, 1]
        )
    lo, hi = _binomial_band(reps, conf)
    assert np.all((hits >= lo) & (hits <= hi)), hits / reps


def test_bootstrap_of_a_robust_fit_and_its_limits():
    rng = np.random.default_rng(8)
    theta, fn = _design(rng, [30, 90, 120], per_direction=6)
    ft = fn * TRUTH["tomato"].mu(theta) + rng.normal(0, 0.01, theta.size)
    fit = fit_friction(theta, fn, ft, FitOptions(robust=True, n_bootstrap=100, seed=1))
    assert np.all(fit.bootstrap_intervals[:, 0] < fit.params) and np.all(
        fit.params < fit.bootstrap_intervals[:, 1]
    )
    with pytest.raises(ValueError, match="n_bootstrap needs at least 4 samples"):
        fit_friction(theta[[0, 6, 12]], fn[[0, 6, 12]], ft[[0, 6, 12]], FitOptions(n_bootstrap=10))


def test_bootstrap_intervals_agree_with_t_intervals_on_a_large_sample():
    rng = np.random.default_rng(3)
    theta, fn = _design(rng, [30, 90, 135], per_direction=60)
    ft = fn * TRUTH["steel"].mu(theta) + rng.normal(0, 0.02, theta.size)
    fit = fit_friction(theta, fn, ft, FitOptions(n_bootstrap=400, seed=11))
    t_width = np.diff(fit.intervals, axis=1).ravel()
    b_width = np.diff(fit.bootstrap_intervals, axis=1).ravel()
    np.testing.assert_allclose(b_width / t_width, 1.0, atol=0.25)
    again = fit_friction(theta, fn, ft, FitOptions(n_bootstrap=400, seed=11))
    np.testing.assert_array_equal(again.bootstrap_intervals, fit.bootstrap_intervals)


@given(st.floats(-7, 7), st.integers(0, 2**31))
@settings(max_examples=30, deadline=None)
def test_rotating_all_directions_gives_the_rotated_model(alpha, seed):
    rng = np.random.default_rng(seed)
    theta, fn = _design(rng, [30, 90, 120], per_direction=3)
    ft = fn * TRUTH["tomato"].mu(theta) + rng.normal(0, 0.01, theta.size)
    base = fit_friction(theta, fn, np.abs(ft))
    turned = fit_friction(theta + alpha, fn, np.abs(ft))
    expected = base.friction.rotated(-alpha)
    np.testing.assert_allclose(turned.params, [expected.mxx, expected.mxy, expected.myy], atol=1e-9)
    np.testing.assert_allclose(turned.residuals, base.residuals, atol=1e-9)


def test_isotropic_data_gives_an_isotropic_fit():
    rng = np.random.default_rng(5)
    theta, fn = _design(rng, [0, 50, 100, 150], per_direction=10)
    exact = fit_friction(theta, fn, 0.4 * fn)
    assert exact.params[1] == pytest.approx(0.0, abs=1e-12)
    assert exact.params[0] == pytest.approx(exact.params[2], abs=1e-12)
    noisy = fit_friction(theta, fn, 0.4 * fn + rng.normal(0, 0.01, theta.size))
    z_mxy = noisy.params[1] / noisy.std_errors[1]
    diff = noisy.params[0] - noisy.params[2]
    sd_diff = math.sqrt(
        noisy.covariance[0, 0] + noisy.covariance[2, 2] - 2 * noisy.covariance[0, 2]
    )
    assert abs(z_mxy) < 4 and abs(diff / sd_diff) < 4


def test_too_few_directions_says_so():
    fn = np.ones(6)
    with pytest.raises(
        ValueError,
        match=r"at least 3 distinct sliding directions modulo 180 deg.*got 2: \[30.0, 90.0\]",
    ):
        fit_friction(np.radians([30, 90, 210, 270, 30, 90]), fn, 0.2 * fn)
    with pytest.raises(ValueError, match="got 1"):
        fit_friction(np.radians([10, 190, 370.1]), fn[:3], 0.2 * fn[:3])


def test_bad_inputs_are_rejected():
    theta = np.radians([0, 60, 120])
    with pytest.raises(ValueError, match="same length"):
        fit_friction(theta, [1, 1], [0.2, 0.2, 0.2])
    with pytest.raises(ValueError, match="normal_forces must be positive"):
        fit_friction(theta, [1, -1, 1], [0.2, 0.2, 0.2])
    with pytest.raises(ValueError, match="tangential_forces must be finite"):
        fit_friction(theta, [1, 1, 1], [0.2, np.nan, 0.2])
    with pytest.raises(ValueError, match="weighting"):
        fit_friction(theta, [1, 1, 1], [0.2, 0.2, 0.2], weighting="log")


def test_distinct_directions_merge_modulo_pi_and_wrap():
    got = distinct_directions(np.radians([179.9, 0.1, 360.0, 45, 225]))
    np.testing.assert_allclose(np.sort(np.degrees(got) % 180 % 179.9), [0.0, 45.0], atol=0.2)
    assert got.size == 2


def _sse(params, x, y):
    return float(np.sum((x @ params - y) ** 2))


def test_pd_constrained_fit_when_the_free_one_is_not():
    rng = np.random.default_rng(2)
    # mu(0) = mu(90) = 0.1 and mu(45) = 0.3 give mxx = myy = 0.1, mxy = 0.2: det < 0.
    theta = np.radians(np.repeat([0.0, 45.0, 90.0], 10))
    fn = rng.uniform(1, 3, theta.size)
    ft = fn * np.repeat([0.1, 0.3, 0.1], 10) + rng.normal(0, 0.01, theta.size)
    with pytest.warns(RigLogPlausibilityWarning, match="friction ratio"):
        fit = fit_friction(theta, fn, np.abs(ft))  # mu_min at the PD floor: implausible
    mxx, mxy, myy = fit.free_params
    assert mxy**2 > mxx * myy  # the free fit is not positive definite
    with pytest.raises(ValueError, match="positive definite"):
        AnisotropicFriction(*fit.free_params)
    assert fit.constrained and len(fit.warnings) == 1
    assert fit.friction.min_eigenvalue >= PD_FLOOR * (1 - 1e-6)
    # Cross-check the SDP with an independent parametrisation M = L L^T + floor I.
    c, s = np.cos(theta), np.sin(theta)
    x = fn[:, None] * np.column_stack([c * c, 2 * c * s, s * s])

    def from_chol(p):
        m = np.array([[p[0], 0], [p[1], p[2]]])
        m = m @ m.T + PD_FLOOR * np.eye(2)
        return np.array([m[0, 0], m[0, 1], m[1, 1]])

    best = min(
        (
            optimize.minimize(
                lambda p: _sse(from_chol(p), x, np.abs(ft)),
                p0,
                method="Nelder-Mead",
                options={"xatol": 1e-10, "fatol": 1e-14, "maxiter": 20000},
            )
            for p0 in ([0.4, 0.0, 0.1], [0.4, 0.2, 0.01], [0.4, -0.2, 0.01])
        ),
        key=lambda r: r.fun,
    )
    assert _sse(fit.params, x, np.abs(ft)) <= best.fun * (1 + 1e-6)
    assert _sse(fit.params, x, np.abs(ft)) >= _sse(fit.free_params, x, np.abs(ft))


def test_unconstrained_fit_refuses_negative_coefficients():
    theta = np.radians([0.0, 60.0, 120.0])
    fn = np.ones(3)
    # mu(0) = 0.3 and mu(60) = mu(120) = 0.01 force myy = (4 * 0.01 - 0.3) / 3 < 0.
    ft = np.array([0.3, 0.01, 0.01])
    with pytest.raises(ValueError, match="negative friction coefficient"):
        fit_friction(theta, fn, ft, FitOptions(positive_definite=False))
    assert fit_friction(theta, fn, ft).constrained


def test_huber_resists_chattering_outliers():
    rng = np.random.default_rng(9)
    truth = TRUTH["tomato"]
    err_ols, err_hub = [], []
    for _ in range(30):
        theta, fn = _design(rng, [30, 90, 120], per_direction=20)
        ft = fn * truth.mu(theta) + rng.normal(0, 0.01, theta.size)
        spikes = rng.random(theta.size) < 0.1
        ft[spikes] += rng.uniform(0.2, 0.6, spikes.sum())  # chattering spikes
        p = np.array([truth.mxx, truth.mxy, truth.myy])
        err_ols.append(np.linalg.norm(fit_friction(theta, fn, ft).params - p))
        hub = fit_friction(theta, fn, ft, FitOptions(robust=True))
        err_hub.append(np.linalg.norm(hub.params - p))
        assert (
            hub.method == "huber"
            and hub.robust_weights[spikes].mean() < hub.robust_weights[~spikes].mean()
        )
    assert np.median(err_hub) < 0.3 * np.median(err_ols)


def test_huber_matches_ols_without_outliers():
    rng = np.random.default_rng(10)
    theta, fn = _design(rng, [30, 90, 135], per_direction=30)
    ft = fn * TRUTH["steel"].mu(theta) + rng.normal(0, 0.01, theta.size)
    ols, hub = fit_friction(theta, fn, ft), fit_friction(theta, fn, ft, FitOptions(robust=True))
    assert np.all(np.abs(ols.params - hub.params) < 2 * ols.std_errors)


def test_validation_at_a_new_direction_and_doubled_force():
    rng = np.random.default_rng(4)
    truth = TRUTH["steel"]
    theta, fn = _design(rng, [30, 90, 135], per_direction=5, fn_range=(1.0, 3.0))
    fit = fit_friction(theta, fn, fn * truth.mu(theta))
    v_theta = np.radians([60, 60, 90])
    v_fn = 2 * np.array([1.0, 2.0, 3.0])
    v = validate_friction(fit, v_theta, v_fn, v_fn * truth.mu(v_theta))
    assert v.rmse == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_array_equal(v.unseen, [True, True, False])
    assert v.normal_force_ratio == pytest.approx(v_fn.mean() / fn.mean())
    biased = validate_friction(truth, v_theta, v_fn, 1.1 * v_fn * truth.mu(v_theta))
    np.testing.assert_allclose(biased.relative_error, 1 / 1.1 - 1, rtol=1e-12)
    assert biased.mean_relative_error == pytest.approx(1 - 1 / 1.1)
    with pytest.raises(TypeError, match="FrictionFit or an AnisotropicFriction"):
        validate_friction(0.3, v_theta, v_fn, v_fn)


def test_r_squared_and_sigma_are_consistent():
    rng = np.random.default_rng(12)
    theta, fn = _design(rng, [30, 60, 135], per_direction=50)
    ft = fn * TRUTH["wood"].mu(theta) + rng.normal(0, 0.03, theta.size)
    fit = fit_friction(theta, fn, ft)
    assert fit.sigma == pytest.approx(0.03, rel=0.15)
    r2 = 1 - np.sum(fit.residuals**2) / np.sum((ft - ft.mean()) ** 2)
    assert fit.r_squared == pytest.approx(r2, rel=1e-12)
    t = stats.t.ppf(0.975, fit.dof)
    np.testing.assert_allclose(fit.intervals[:, 1] - fit.params, t * fit.std_errors, rtol=1e-12)


def _table(directions_deg, mu=(0.2, 0.25, 0.3), scale=1.0, warnings=()):
    """Segment rows as fracgrasp.sliding_table gives them: 3 directions x 2 set-points."""
    import pandas as pd

    rows = []
    for d, m in zip(directions_deg, mu, strict=True):
        for fn in (1.0, 2.0):
            rows.append(
                {
                    "file": "rig_x.csv",
                    "direction_deg": d,
                    "normal_N": fn,
                    "tangential_N": scale * m * fn,
                    "warnings": warnings,
                }
            )
    return pd.DataFrame(rows)


@pytest.mark.parametrize("scale", [1000.0, 1e-3])
def test_a_friction_ratio_outside_the_plausible_range_warns_in_the_fit(scale):
    # Before: a tangential force logged in mN (x1000) fitted mu ~ 250 without a word.
    table = _table([30.0, 90.0, 135.0], scale=scale)
    with pytest.warns(RigLogPlausibilityWarning, match=r"outside the plausible \[0.01, 3\]"):
        fit = fit_friction_table(table)
    lo, hi = fit.friction.principal_coefficients
    assert not (FRICTION_RATIO_RANGE[0] <= lo and hi <= FRICTION_RATIO_RANGE[1])
    assert len(fit.warnings) == 1 and "friction ratio" in fit.warnings[0]
    with pytest.raises(ValueError, match="strict=True"):
        fit_friction_table(table, strict=True)


def test_directions_typed_in_radians_warn_in_the_fit():
    # Before: radians in the degree column (0.52, 1.57, 2.36) fitted a model 57x off in angle, quietly.
    table = _table(np.radians([30.0, 90.0, 135.0]).tolist())
    with pytest.warns(RigLogPlausibilityWarning, match="radians typed as degrees"):
        fit = fit_friction_table(table)
    assert any("rig_x.csv" in w and "radians" in w for w in fit.warnings)
    with pytest.raises(RigLogError, match="rig_x.csv.*radians"):
        fit_friction_table(table, strict=True)


def test_the_fit_carries_the_rig_logs_warnings():
    table = _table([30.0, 90.0, 135.0], warnings=("rig_x.csv: the load cell reads 1000 times",))
    fit = fit_friction_table(table)  # already warned when the log was loaded
    assert fit.warnings == ("rig_x.csv: the load cell reads 1000 times",)
    with pytest.raises(RigLogError, match="load cell"):
        fit_friction_table(table, strict=True)


def test_plausible_data_fits_without_warnings():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = fit_friction_table(_table([30.0, 90.0, 135.0]))
    assert fit.warnings == ()


def test_recovery_table_puts_each_coefficient_beside_the_truth_and_its_intervals():
    truth = {"a": AnisotropicFriction(0.2, 0.01, 0.3), "b": AnisotropicFriction(0.4, -0.02, 0.25)}
    phi = np.radians(np.repeat([0.0, 60.0, 120.0], 3))
    fn = np.tile([2.0, 4.0, 6.0], 3)
    rng = np.random.default_rng(3)
    fits = {
        k: fit_friction(
            phi,
            fn,
            fn * t.mu(phi) + rng.normal(0, 0.01, fn.size),
            FitOptions(n_bootstrap=50, seed=0),
        )
        for k, t in truth.items()
    }
    fits["c"] = fit_friction(phi, fn, fn * truth["a"].mu(phi) * 1.5)  # off the truth, no bootstrap
    table = recovery_table(fits, {**truth, "c": truth["a"]})
    assert list(table.index) == [(k, c) for k in "abc" for c in ("mxx", "mxy", "myy")]
    for k, f in fits.items():
        rows = table.loc[k]
        np.testing.assert_array_equal(rows["fit"], f.params)
        np.testing.assert_array_equal(rows[["t low", "t high"]].to_numpy(), f.intervals)
        expected = [getattr(truth.get(k, truth["a"]), c) for c in ("mxx", "mxy", "myy")]
        np.testing.assert_array_equal(rows["Table 2 (truth)"], expected)
        inside = (f.intervals[:, 0] <= expected) & (expected <= f.intervals[:, 1])
        np.testing.assert_array_equal(rows["truth in t-interval"], inside)
    assert (
        table.loc["c", "boot low"].isna().all()
        and not table.loc["c", "truth in boot interval"].any()
    )
    assert not table.loc["c", "truth in t-interval"].all()  # 1.5 x the truth is not recovered
    with pytest.raises(KeyError, match="material 'c'"):
        recovery_table(fits, truth)
