"""The simulated failure experiment (§V.B.4, Fig. 10): reaction models, runs, logs, trace analysis."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fracgrasp
from fracgrasp.core import paths
from fracgrasp.experiment import failurelogs as L
from fracgrasp.experiment import simulation as X
from fracgrasp.experiment import specimens as S
from fracgrasp.reports import plots

STEEL = dict(youngs_modulus=207e9, yield_strength=220e6, radius=0.003, length=0.005)


def _bilinear_moment_by_quadrature(model: S.SteelBending, kappa: float, n: int = 20001) -> float:
    """Independent route: integrate the bilinear stress over strips of the circle."""
    c, E, Et, sy = model.radius, model.youngs_modulus, model.hardening_modulus, model.yield_strength
    y = np.linspace(-c, c, n)
    eps = kappa * y
    ey = sy / E
    sigma = np.where(np.abs(eps) <= ey, E * eps, np.sign(eps) * (sy + Et * (np.abs(eps) - ey)))
    width = 2 * np.sqrt(np.maximum(c * c - y * y, 0.0))
    return float(np.trapezoid(sigma * y * width, y))


# --- Steel ---------------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(ratio=st.floats(0.05, 40.0), hardening=st.sampled_from([0.0, 0.01, 0.05]))
def test_steel_closed_form_matches_quadrature(ratio, hardening):
    model = S.SteelBending(**STEEL, hardening_modulus=hardening * STEEL["youngs_modulus"])
    kappa = ratio * model.kappa_y
    assert model.monotonic_moment(kappa) == pytest.approx(
        _bilinear_moment_by_quadrature(model, kappa), rel=2e-4
    )
    assert model.monotonic_moment(-kappa) == pytest.approx(-model.monotonic_moment(kappa))


def test_steel_first_yield_and_shape_factor():
    model = S.SteelBending(**STEEL, hardening_modulus=0.0)
    assert model.monotonic_moment(model.kappa_y) == pytest.approx(model.M_y, rel=1e-12)
    assert model.M_y == pytest.approx(220e6 * math.pi * 0.003**3 / 4, rel=1e-12)
    # Fully plastic circle: M_p / M_y = 16 / (3 pi).
    assert model.monotonic_moment(1e4 * model.kappa_y) / model.M_y == pytest.approx(
        16 / (3 * math.pi), rel=1e-4
    )


def test_steel_unloading_is_elastic_and_leaves_the_predicted_set():
    model = S.SteelBending(**STEEL)
    k_max = 5 * model.kappa_y
    angles = np.r_[
        np.linspace(0, k_max * model.length, 50), np.linspace(k_max * model.length, 0, 50)[1:]
    ]
    M = model.moments(angles)
    down = angles[50:]
    expected = model.monotonic_moment(k_max) - model.EI * (k_max - down / model.length)
    np.testing.assert_allclose(M[50:], expected, rtol=1e-12, atol=1e-12)
    set_angle = model.permanent_curvature(k_max) * model.length
    assert set_angle > 0
    assert np.interp(0.0, M[50:][::-1], down[::-1]) == pytest.approx(set_angle, rel=1e-6)


@settings(max_examples=20, deadline=None)
@given(strain=st.floats(1e-5, 0.02), hardening=st.sampled_from([0.0, 0.01, 0.05]))
def test_steel_inversions_round_trip(strain, hardening):
    model = S.SteelBending(**STEEL, hardening_modulus=hardening * STEEL["youngs_modulus"])
    k = model.curvature_at_permanent_strain(strain)
    assert k > model.kappa_y
    assert model.permanent_curvature(k) * model.radius == pytest.approx(strain, rel=1e-9)
    M = model.monotonic_moment(k)
    assert model.curvature_at_moment(M) == pytest.approx(k, rel=1e-9)


def test_steel_limit_moment_is_not_reached_without_hardening():
    model = S.SteelBending(**STEEL, hardening_modulus=0.0)
    with pytest.raises(ValueError, match="fully plastic"):
        model.curvature_at_moment(16 / (3 * math.pi) * model.M_y)


@pytest.fixture(scope="module")
def steel_trace():
    return X.paper_experiment("steel")


def test_steel_trace_yields_before_its_peak_and_keeps_a_permanent_set(steel_trace, tmp_path):
    log = L.load_failure_log(L.write_failure_log(tmp_path / "steel_simulated.csv", steel_trace))
    a = X.analyse_failure_log(log)
    assert a.failed and a.yield_index is not None
    assert a.yield_index < a.peak_index
    # Yield seen in the trace happens after the model's first yield, not before.
    model = S.SteelBending(207e9, 220e6, 0.003, 0.005)
    phi = log.data["angle_rad"].to_numpy()
    assert phi[a.yield_index] > model.kappa_y * model.length
    # Permanent set: the model's prediction from the peak curvature, and the
    # 0.2 % offset the controller aimed for (within one step).
    predicted = model.permanent_curvature(a.peak_angle / model.length) * model.length
    step = phi[1] - phi[0]
    assert a.permanent_set == pytest.approx(predicted, abs=step * 1e-3 + 1e-9)
    assert a.permanent_set * model.radius / model.length == pytest.approx(X.OFFSET_STRAIN, rel=0.05)
    # Stress from the trace exceeds S_y (plastic flow) but stays below the
    # fully-plastic apparent stress M_p c / I = 16/(3 pi) S_y (+ hardening).
    assert 220e6 < a.stress < 1.8 * 220e6


# --- Wood ----------------------------------------------------------------------------------


def test_wood_elastic_slope_is_EI_over_l():
    w = S.WoodBending(8.9e9, 40e6, 0.007, 0.03)
    phi = 0.2 * w.M_u / (8.9e9 * w.I) * 0.03
    assert w.moments([phi])[0] == pytest.approx(8.9e9 * w.I * phi / 0.03, rel=1e-9)


def test_wood_without_scatter_breaks_first_at_the_elastic_strength():
    w = S.WoodBending(8.9e9, 40e6, 0.007, 0.03, strength_cov=0.0)
    phi = np.linspace(0, 2 * w.M_u / (8.9e9 * w.I) * 0.03, 801)
    M = w.moments(phi)
    first = X.detect_drops(M)[0][0]
    # The outer ply (centre at h/2 - t/2) reaches S_u just before M_u.
    t = 0.007 / w.n_plies
    M_first = 40e6 * w.I / (0.007 / 2 - t / 2)
    assert M[first - 1] == pytest.approx(M_first, rel=2 / 800 * 2)


@pytest.fixture(scope="module")
def wood_trace():
    return X.paper_experiment("wood")


def test_wood_trace_has_a_greenstick_drop_before_the_final_one(wood_trace, tmp_path):
    log = L.load_failure_log(L.write_failure_log(tmp_path / "wood_simulated.csv", wood_trace))
    a = X.analyse_failure_log(log)
    assert a.failed and a.final_drop_index is not None
    assert a.greenstick_drops, "no partial drop before the final one"
    i, frac = a.greenstick_drops[0]
    assert i < a.final_drop_index and 0.02 < frac < 0.5
    M = log.moment_about_axis()
    # After the greenstick drop the beam carries load again (it is not broken).
    assert M[i + 1 : a.final_drop_index].max() > 0.5 * a.peak_moment


def test_wood_greenstick_is_the_fracture_mechanics_not_the_scatter():
    # No strength scatter: the first (outer-ply) rupture arrests when
    # K_I(a = t) at that load is below K_IC, and runs through when K_IC is low.
    tough = S.WoodBending(8.9e9, 40e6, 0.007, 0.03, strength_cov=0.0, fracture_toughness=2.0e6)
    brittle = S.WoodBending(8.9e9, 40e6, 0.007, 0.03, strength_cov=0.0, fracture_toughness=0.5e6)
    phi = np.linspace(0, 3 * tough.M_u / (8.9e9 * tough.I) * 0.03, 1201)
    d_tough = X.detect_drops(tough.moments(phi))
    d_brittle = X.detect_drops(brittle.moments(phi))
    assert d_tough[0][1] < 0.5 and len(d_tough) >= 2
    assert d_brittle[0][1] > 0.95


def test_senb_geometry_factor_limits():
    assert S.senb_geometry_factor(1e-8) == pytest.approx(1.122, abs=1e-3)
    # Tada's polynomial (valid to a/h = 0.6) and his closed form agree within 2.5 %.
    for x in (0.1, 0.3, 0.5, 0.6):
        poly = 1.122 - 1.40 * x + 7.33 * x**2 - 13.08 * x**3 + 14.0 * x**4
        assert S.senb_geometry_factor(x) == pytest.approx(poly, rel=0.025)


# --- Tomato --------------------------------------------------------------------------------


def test_tomato_fails_in_shear_at_the_strength():
    tr = X.paper_experiment("tomato")
    mats = fracgrasp.load_materials()
    p = S.PedicelTorsion(mats["tomato"].R, 30e6, 0.0015, 0.01)
    assert p.twist_at_failure == pytest.approx(30e6 * 0.01 / (mats["tomato"].R * 0.0015), rel=1e-12)
    log_a = X.analyse_failure_log(_roundtrip(tr))
    step = tr.data["angle_rad"].iloc[1]
    assert log_a.failed and log_a.final_drop_index == log_a.peak_index + 1
    assert 30e6 * (1 - step / p.twist_at_failure) - 1e3 <= log_a.stress <= 30e6 * (1 + 1e-6)


def _roundtrip(trace, tmp=None):
    import tempfile
    from pathlib import Path

    folder = Path(tempfile.mkdtemp()) if tmp is None else tmp
    return L.load_failure_log(L.write_failure_log(folder / "trace_simulated.csv", trace))


# --- the grasp in the loop ---------------------------------------------------------------------


def test_a_grasp_that_cannot_twist_about_its_closing_line_is_reported_as_slipping():
    # Two hard point contacts cannot apply a moment about the line through them.
    grasp = fracgrasp.antipodal_grasp(
        0.035, 0.3, center=(0, 0, 0), axis=(0, 0, 1.0), tangent=(1.0, 0, 0)
    )
    tr = X.run_failure_experiment(
        S.PedicelTorsion(0.27e9, 30e6, 0.0015, 0.01), grasp, (0, 0, 1.0), X.ExperimentSetup(0.01)
    )
    assert tr.slipped and "slip" in tr.status
    assert "cannot hold" in tr.reason
    # The first step (zero moment) holds and is logged; the second slips and ends the trace.
    assert tr.status == ("ok", "slip") and len(tr.data) == 1


def test_force_limit_makes_the_grasp_slip_when_the_reaction_grows():
    tr = X.paper_experiment("tomato", max_normal_force=3.0)
    assert tr.slipped and tr.status[-1] == "limit"
    # It held while the least squeeze was below the limit.
    fn = tr.data[["contact1_fn_N", "contact2_fn_N"]].to_numpy()
    assert len(fn) == len(tr.status) - 1 and np.max(fn) <= 3.0 + 1e-6
    assert "normal-force" in tr.reason or "limit" in tr.reason


def test_logged_forces_reproduce_the_reaction_moment(wood_trace):
    log = _roundtrip(wood_trace)
    np.testing.assert_allclose(
        log.moment_about_axis(), wood_trace.true_moment, rtol=1e-5, atol=1e-7
    )


def test_wrist_reading_balances_the_contact_moment():
    import pinocchio as pin

    from fracgrasp.robots import arm
    from fracgrasp.robots import models as robots

    lwr = robots.load_lwr()
    tr = X.paper_experiment("wood", robot=lwr, steps=20)
    log = _roundtrip(tr)
    origin = pin.SE3(np.eye(3), np.array(X.EXPERIMENT_OBJECT_POSITION))
    axis_obj = log.axis
    M_log = log.moment_about_axis()
    for k in (3, len(log.data) // 3):
        q = tr.q[k]
        S = robots.frame_placement(lwr, q, lwr.ft_frame)
        ft = log.data.loc[
            k, ["ft_fx_N", "ft_fy_N", "ft_fz_N", "ft_tx_Nm", "ft_ty_Nm", "ft_tz_Nm"]
        ].to_numpy(float)
        w_world = np.r_[S.rotation @ ft[:3], S.rotation @ ft[3:]]
        w_O = arm.wrench_about_point(w_world, S.translation, origin.translation)
        phi = log.data.loc[k, "angle_rad"]
        R = pin.AngleAxis(phi, axis_obj).toRotationMatrix()
        # The sensor feels the object's reaction: minus the hand's moment.
        assert float(w_O[3:] @ (R @ axis_obj)) == pytest.approx(-M_log[k], rel=1e-5, abs=1e-6)
    assert tr.torque_ratio.max() < 1.0 and tr.torque_ok
    # The gripper's one motor: t = T^T J^T f with the Pinocchio J; for the CRS
    # layout (J T = [x; -x] in grasp axes) it is minus the sum of the normal forces.
    fn = log.data[["contact1_fn_N", "contact2_fn_N"]].to_numpy()
    np.testing.assert_allclose(log.data["actuator1_effort"], -fn.sum(axis=1), atol=1e-6)


def test_fig10_panel_marks_what_the_analysis_found(wood_trace):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log = _roundtrip(wood_trace)
    a = X.analyse_failure_log(log)
    fig = plots.plot_failure_log(log, a, title="wood")
    ax, ax2 = fig.axes[:2]
    # One curve per finger; vertical markers: the peak, each greenstick drop, the final drop.
    curves = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == len(log.data)]
    assert len(curves) == log.n_contacts
    assert len(ax.get_lines()) - len(curves) == 1 + len(a.greenstick_drops) + 1
    np.testing.assert_allclose(ax2.get_lines()[0].get_ydata(), log.moment_about_axis())
    plt.close(fig)


# --- logs ----------------------------------------------------------------------------------------


def test_log_header_says_simulated(steel_trace, tmp_path):
    path = L.write_failure_log(tmp_path / "fig10a_steel_simulated.csv", steel_trace)
    text = path.read_text()
    assert text.startswith(f"# format: {L.FAILURE_LOG_FORMAT}\n# simulated: yes\n")
    assert L.load_failure_log(path).simulated


@pytest.mark.parametrize(
    "edit, column, row",
    [
        (
            lambda rows, h: rows.__setitem__(3, rows[3].replace(rows[3].split(",")[1], "abc", 1)),
            "angle_rad",
            3,
        ),
        (lambda rows, h: rows.__setitem__(4, rows[4].replace(",load,", ",spin,")), "phase", 4),
        (lambda rows, h: rows.__setitem__(5, "0" + rows[5][rows[5].index(",") :]), "time_s", 5),
        (
            lambda rows, h: rows.__setitem__(6, rows[6].replace(rows[6].split(",")[1], "inf", 1)),
            "angle_rad",
            6,
        ),
    ],
)
def test_loader_errors_name_file_column_and_row(wood_trace, tmp_path, edit, column, row):
    path = L.write_failure_log(tmp_path / "bad_simulated.csv", wood_trace)
    lines = path.read_text().splitlines()
    n_header = sum(1 for line in lines if line.startswith("#"))
    header, rows = lines[: n_header + 1], lines[n_header + 1 :]
    edit(rows, header)  # rows[k] is data row k + 1
    path.write_text("\n".join(header + rows) + "\n")
    with pytest.raises(fracgrasp.RigLogError) as err:
        L.load_failure_log(path)
    msg = str(err.value)
    assert str(path) in msg and f"column {column!r}" in msg and f"row {row + 1}" in msg


def test_loader_rejects_a_missing_column(wood_trace, tmp_path):
    data = wood_trace.data.drop(columns=["contact2_fn_N"])
    trace = L.ExperimentTrace(
        data, wood_trace.metadata, wood_trace.true_moment, wood_trace.status, False, ""
    )
    path = L.write_failure_log(tmp_path / "missing_simulated.csv", trace)
    with pytest.raises(
        fracgrasp.RigLogError, match="column 'contact2_fn_N'.*missing required column"
    ):
        L.load_failure_log(path)


@pytest.mark.parametrize(
    "key, value",
    [("axis_object", "0 0 0"), ("contact1_tangent", "0 0 1 2"), ("contact2_tangent", "1 0 0.5")],
)
def test_loader_rejects_bad_header_vectors(wood_trace, tmp_path, key, value):
    meta = {**wood_trace.metadata, key: value}
    trace = L.ExperimentTrace(
        wood_trace.data, meta, wood_trace.true_moment, wood_trace.status, False, ""
    )
    path = L.write_failure_log(tmp_path / "bad_header_simulated.csv", trace)
    with pytest.raises(fracgrasp.RigLogError) as err:
        L.load_failure_log(path)
    assert str(path) in str(err.value) and key in str(err.value)


SHIPPED_LOGS = {
    "steel": "fig10a_steel_simulated.csv",
    "wood": "fig10b_wood_simulated.csv",
    "tomato": "fig10c_tomato_simulated.csv",
}


def test_the_shipped_logs_are_the_three_materials():
    folder = paths.DATA / "experiment_logs"
    assert [f.name for f in sorted(folder.glob("fig10*_simulated.csv"))] == sorted(
        SHIPPED_LOGS.values()
    )


# a fresh run of each material (~0.4 s of CPU each): wood's in the default tier, the others slow
@pytest.mark.parametrize(
    "name",
    [
        pytest.param("steel", marks=pytest.mark.slow),
        "wood",
        pytest.param("tomato", marks=pytest.mark.slow),
    ],
)
def test_shipped_logs_are_simulated_and_agree_with_a_fresh_run(name):
    log = L.load_failure_log(paths.DATA / "experiment_logs" / SHIPPED_LOGS[name])
    assert log.simulated and log.metadata["material"] == name
    fresh = X.analyse_failure_log(_roundtrip(X.paper_experiment(name, **X.SHIPPED_LOG_SETTINGS)))
    assert X.analyse_failure_log(log).stress == pytest.approx(fresh.stress, rel=1e-4)


@functools.cache
def _turning_setup():
    """The unturned grasp, the wood specimen, the setup, and the unturned run's moment trace."""
    base = fracgrasp.antipodal_grasp(
        0.0035, 0.25, center=(0, 0, 0.03), axis=(1.0, 0, 0), tangent=(0, 0, 1.0)
    )
    wood = S.WoodBending(8.9e9, 40e6, 0.007, 0.03, seed=3)
    setup = X.ExperimentSetup(0.001, max_angle=0.02, section=fracgrasp.SquareSection(0.007))
    a = X.run_failure_experiment(wood, base, (0, 1.0, 0), setup)
    return base, wood, setup, _roundtrip(a).moment_about_axis()


def trace_is_invariant_to_turning_the_setup_about_the_motion_axis(angle):
    # Rotating the whole grasp about the bending axis changes the contact
    # frames and world forces, not the moment the trace reports.
    import pinocchio as pin

    base, wood, setup, unturned = _turning_setup()
    R = pin.AngleAxis(angle, np.array([0.0, 1.0, 0.0])).toRotationMatrix()
    b = X.run_failure_experiment(wood, base.moved(R, np.zeros(3)), (0, 1.0, 0), setup)
    np.testing.assert_allclose(_roundtrip(b).moment_about_axis(), unturned, rtol=1e-6, atol=1e-9)


def test_trace_is_invariant_to_turning_the_setup_about_the_motion_axis():
    trace_is_invariant_to_turning_the_setup_about_the_motion_axis(2.0)  # the slow tier: 8 angles


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(angle=st.floats(-math.pi, math.pi))
def test_trace_is_invariant_to_turning_the_setup_about_any_angle(angle):
    trace_is_invariant_to_turning_the_setup_about_the_motion_axis(angle)


# --- names moved in issue 12 -----------------------------------------------------------------

MOVED_FROM_EXPERIMENT = {
    "fracgrasp.experiment.specimens": (
        "STEEL_HARDENING_RATIO",
        "WOOD_STRENGTH_COV",
        "WOOD_FRACTURE_TOUGHNESS",
        "WOOD_N_PLIES",
        "SteelBending",
        "WoodBending",
        "PedicelTorsion",
    ),
    "fracgrasp.experiment.failurelogs": (
        "FAILURE_LOG_FORMAT",
        "PHASES",
        "FailureLog",
        "write_failure_log",
        "load_failure_log",
    ),
    "fracgrasp.reports.plots": ("plot_failure_log",),
}


def test_unknown_name_of_experiment_is_still_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'SteelBendingg'"):
        X.SteelBendingg  # noqa: B018


def test_experiment_exports_no_moved_name():
    # A star import must not trigger the deprecation path.
    moved = {n for names in MOVED_FROM_EXPERIMENT.values() for n in names}
    assert not moved & set(X.__all__)
    assert all(hasattr(X, n) for n in X.__all__)


@pytest.mark.parametrize(
    "section", [fracgrasp.CircularSection(0.003), fracgrasp.SquareSection(0.007)]
)
def test_section_header_round_trips(section):
    back = L.section_from_header(L.section_header(section))
    assert type(back) is type(section) and back == section


def test_unknown_section_in_a_header_is_named():
    with pytest.raises(ValueError, match="section: .*'RectangularSection'"):
        L.section_from_header({"section": "RectangularSection"})


def test_a_robot_without_its_placement_is_refused():
    from fracgrasp.robots import models as robots

    grasp = fracgrasp.antipodal_grasp(0.0035, 0.25, center=(0, 0, 0.03))
    with pytest.raises(ValueError, match="object_placement and grasp_in_object"):
        X.run_failure_experiment(
            S.WoodBending(8.9e9, 40e6, 0.007, 0.03),
            grasp,
            (0, 1.0, 0),
            X.ExperimentSetup(0.001),
            X.ArmSetup(robots.load_lwr(), None, None),
        )


@pytest.mark.parametrize(
    ("field", "value"),
    [("step", 0.0), ("dt", -1.0), ("max_angle", math.nan), ("noise_N", -0.1), ("hold_steps", 1.5)],
)
def test_an_experiment_setup_names_the_bad_field_and_value(field, value):
    args = {"step": 0.01, field: value}
    with pytest.raises(ValueError, match=rf"{field} must .* got {value!r}"):
        X.ExperimentSetup(**args)
    with pytest.raises(ValueError, match="components must be one of"):
        X.ExperimentSetup(0.01, components="forces")
