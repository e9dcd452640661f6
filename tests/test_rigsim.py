"""The simulated friction rig: reproducible, says it is simulated, and its logs give back Table 2."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from fracgrasp.core import paper
from fracgrasp.friction.anisotropic import AnisotropicFriction, load_friction_table
from fracgrasp.friction.identification import FitOptions, fit_friction, validate_friction
from fracgrasp.friction.riglogs import RigLog, load_rig_log, sliding_table
from fracgrasp.friction.rigsim import (
    CHATTER_PARAMETERS,
    EXTRA_VALIDATION_DIRECTION_DEG,
    HARD_SURFACE_STIFFNESS_N_PER_M,
    IDENTIFICATION_SETPOINTS_N,
    RIG_LOG_DIR,
    RigParameters,
    RigRun,
    rig_plan,
    simulate_material,
    simulate_run,
    write_simulated_rig_logs,
)

TRUTH = load_friction_table()
CONFIDENCE = 0.99


def _fit(table: pd.DataFrame, material: str, purpose: str = "identification", **options):
    sel = table[(table["material"] == material) & table["file"].str.contains(purpose)]
    return fit_friction(
        np.radians(sel["direction_deg"]),
        sel["normal_N"],
        sel["tangential_N"],
        FitOptions(confidence=CONFIDENCE, **options),
        weighting="relative",
    ), sel


def test_same_seed_same_log_other_seed_other_log():
    f = TRUTH["wood"]
    a = simulate_run(f, 60.0, 2.0, np.random.default_rng(5))
    b = simulate_run(f, 60.0, 2.0, np.random.default_rng(5))
    c = simulate_run(f, 60.0, 2.0, np.random.default_rng(6))
    pd.testing.assert_frame_equal(a, b)
    assert not np.allclose(a["ft_fx_N"], c["ft_fx_N"])


def test_rig_plan_follows_the_paper():
    for material, directions in paper.FRICTION_DIRECTIONS_DEG.items():
        plan = rig_plan(material)
        ident = [r for r in plan if r.purpose == "identification"]
        assert sorted({r.direction_deg for r in ident}) == sorted(directions)
        assert {r.normal_setpoint_N for r in ident} == set(IDENTIFICATION_SETPOINTS_N)
        val = [r for r in plan if r.purpose == "validation"]
        assert {r.direction_deg for r in val} == {paper.VALIDATION_DIRECTION_DEG[material]}
        assert {r.normal_setpoint_N for r in val} == {2 * f for f in IDENTIFICATION_SETPOINTS_N}
        unseen = [r for r in plan if r.purpose == "unseen"]
        assert {r.direction_deg for r in unseen} == {EXTRA_VALIDATION_DIRECTION_DEG}
        assert EXTRA_VALIDATION_DIRECTION_DEG not in directions
    # The paper's Tomato validation direction is one of its identification directions.
    assert paper.VALIDATION_DIRECTION_DEG["tomato"] in paper.FRICTION_DIRECTIONS_DEG["tomato"]


SHIPPED_STEEL = RIG_LOG_DIR / RigRun("steel", 90.0, 2.0, "identification").file_name
"""A shipped log: its header's seed regenerates the steel logs (:func:`regenerated_steel`)."""


@pytest.fixture(scope="module")
def regenerated_steel(tmp_path_factory):
    """The steel logs written again from :data:`SHIPPED_STEEL`'s header seed (simulated once for
    both tests below, ~0.4 s): ``(seed, paths)``."""
    seed = int(load_rig_log(SHIPPED_STEEL).metadata["seed"])
    out = tmp_path_factory.mktemp("regenerated_steel")
    return seed, write_simulated_rig_logs(out, seed=seed, materials=("steel",))


def test_written_logs_say_simulated_and_reload(regenerated_steel):
    seed, paths = regenerated_steel
    assert len(paths) == len(rig_plan("steel"))
    for p in paths:
        assert "simulated" in p.name
        log = load_rig_log(p)
        assert log.simulated and log.metadata["seed"] == str(seed) and log.material == "steel"
        assert "simulated" in p.read_text().splitlines()[1]


def test_regenerating_from_the_header_seed_reproduces_a_shipped_log(regenerated_steel):
    _, again = regenerated_steel
    same = [p for p in again if p.name == SHIPPED_STEEL.name][0]
    assert same.read_text() == SHIPPED_STEEL.read_text()
    # and every other steel log of the same seed, byte for byte
    for p in again:
        assert p.read_text() == (RIG_LOG_DIR / p.name).read_text(), p.name


def test_shipped_logs_are_small_and_complete():
    files = sorted(RIG_LOG_DIR.glob("*.csv"))
    assert all("simulated" in p.name for p in files)
    assert len(files) == sum(len(rig_plan(m)) for m in TRUTH)
    assert sum(p.stat().st_size for p in files) < 400_000


@pytest.fixture(scope="module")
def shipped_table(shipped_rig_logs):
    return shipped_rig_logs[1]


@pytest.mark.parametrize("material", ["steel", "wood", "tomato"])
def test_fit_from_the_shipped_logs_recovers_table2_within_its_intervals(shipped_table, material):
    fit, _ = _fit(shipped_table, material, n_bootstrap=999, seed=1)
    truth = np.array([TRUTH[material].mxx, TRUTH[material].mxy, TRUTH[material].myy])
    assert np.all((fit.intervals[:, 0] <= truth) & (truth <= fit.intervals[:, 1])), (
        fit.params,
        truth,
    )
    boot = fit.bootstrap_intervals
    assert np.all((boot[:, 0] <= truth) & (truth <= boot[:, 1])), (boot, truth)
    assert fit.r_squared > 0.95


@pytest.mark.slow
def test_fit_from_fresh_logs_is_unbiased_across_seeds():
    """Over seeds, the standardised errors of the fit average to ~0 (no bias in the rig/extraction chain)."""
    z = []
    for seed in range(8):
        rows = []
        for run, df, meta in simulate_material("tomato", seed):
            if run.purpose == "identification":
                rows.append(_rows_from_frame(df, meta))
        table = pd.concat(rows, ignore_index=True)
        fit, _ = _fit(table, "tomato")
        truth = np.array([TRUTH["tomato"].mxx, TRUTH["tomato"].mxy, TRUTH["tomato"].myy])
        z.append((fit.params - truth) / fit.std_errors)
    z = np.array(z)
    # t(6) errors have sd ~1.22; the mean of 8 has sd ~0.43: 4 sd is 1.7.
    assert np.all(np.abs(z.mean(axis=0)) < 1.7), z.mean(axis=0)


def _rows_from_frame(df, meta):
    """Sliding rows of a simulated run without a round trip through a file."""
    log = RigLog(
        path=Path(f"{meta['material']}_{meta['purpose']}.csv"),
        metadata={k: str(v) for k, v in meta.items()},
        data=df,
    )
    return sliding_table(log)


@pytest.mark.parametrize("material", ["steel", "wood", "tomato"])
def test_validation_at_doubled_force_stays_within_prediction_intervals(shipped_table, material):
    fit, ident = _fit(shipped_table, material)
    for purpose in ("validation", "unseen"):
        sel = shipped_table[
            (shipped_table["material"] == material) & shipped_table["file"].str.contains(purpose)
        ]
        v = validate_friction(
            fit, np.radians(sel["direction_deg"]), sel["normal_N"], sel["tangential_N"]
        )
        assert v.normal_force_ratio == pytest.approx(
            2.0, rel=0.05
        )  # the paper's doubled normal force
        assert v.mean_relative_error < 0.1
        assert v.coverage >= 2 / 3
    val = shipped_table[
        (shipped_table["material"] == material) & shipped_table["file"].str.contains("validation")
    ]
    unseen = validate_friction(
        fit, np.radians(val["direction_deg"]), val["normal_N"], val["tangential_N"]
    ).unseen
    assert unseen.all() == (material != "tomato")


def test_stick_slip_peak_exceeds_steady_friction(shipped_table):
    ratio = shipped_table["static_peak_N"] / shipped_table["tangential_N"]
    assert (ratio > 1.0).all()  # logged at 50 Hz, the peak itself may fall between samples
    assert ratio.median() == pytest.approx(RigParameters().static_ratio, rel=0.25)


def test_friction_opposes_the_commanded_direction(shipped_table):
    assert np.all(np.abs(shipped_table["friction_angle_deg"] - 180.0) < 3.0)


def test_isotropic_truth_gives_an_isotropic_fit():
    rows = []
    for run, df, meta in simulate_material("steel", 1, friction=AnisotropicFriction.isotropic(0.3)):
        if run.purpose == "identification":
            rows.append(_rows_from_frame(df, meta))
    fit, _ = _fit(pd.concat(rows, ignore_index=True), "steel")
    # Student-t with the fit's 6 degrees of freedom, two-sided 99.9 %.
    t = stats.t.ppf(0.9995, fit.dof)
    cov = fit.covariance
    assert abs(fit.params[1]) < t * fit.std_errors[1]
    assert abs(fit.params[0] - fit.params[2]) < t * np.sqrt(cov[0, 0] + cov[2, 2] - 2 * cov[0, 2])


def test_parameters_are_validated():
    with pytest.raises(ValueError, match="static_ratio"):
        RigParameters(static_ratio=0.5)
    with pytest.raises(ValueError, match="orthonormal"):
        RigParameters(contact_normal_ft=(0.0, 1.0, 0.0), contact_tangent_x_ft=(0.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="purpose"):
        RigRun("steel", 30.0, 1.0, "other")


def _bounce_fraction(params, setpoint, seed, stiffness=HARD_SURFACE_STIFFNESS_N_PER_M):
    """Fraction of logged sliding samples where the load cell reads under 20 % of the set-point (finger off)."""
    df = simulate_run(
        TRUTH["steel"],
        90.0,
        setpoint,
        np.random.default_rng(seed),
        stiffness_N_per_m=stiffness,
        params=params,
    )
    raw = df.loc[df["phase"] == "slide", "normal_raw_N"].to_numpy()
    return float(np.mean(raw < 0.2 * setpoint)), float(raw.std() / setpoint)


@pytest.mark.parametrize("setpoint", [1.0, 3.0])
def test_one_tuning_on_a_hard_surface_chatters_without_the_kalman_filter(setpoint):
    off, spread = _bounce_fraction(replace(CHATTER_PARAMETERS, use_kalman=False), setpoint, seed=4)
    assert off > 0.15 and spread > 0.5  # bouncing: out of contact for a good part of the slide
    off, spread = _bounce_fraction(CHATTER_PARAMETERS, setpoint, seed=4)
    assert off == 0.0 and spread < 0.25  # the filtered loop holds contact
    # Gains tuned for the surface actually pressed (the default) do not chatter, filtered or not.
    for use_kalman in (True, False):
        off, spread = _bounce_fraction(
            replace(CHATTER_PARAMETERS, use_kalman=use_kalman, gain_design_stiffness_N_per_m=None),
            setpoint,
            seed=4,
        )
        assert off == 0.0 and spread < 0.1
