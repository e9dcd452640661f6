"""fracgrasp.reports.plots, the sections of the experiment and wrench-space notebooks: what each figure shows."""

from __future__ import annotations

import itertools
import math
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

import fracgrasp as fg  # noqa: E402
from fracgrasp.core import paths  # noqa: E402
from fracgrasp.crop import models  # noqa: E402
from fracgrasp.crop import table as crops  # noqa: E402
from fracgrasp.experiment.failurelogs import load_failure_log  # noqa: E402
from fracgrasp.experiment.feasibility import FeasibilityStudy  # noqa: E402
from fracgrasp.harvest import plan as harvest  # noqa: E402
from fracgrasp.reports import plots  # noqa: E402
from fracgrasp.scene.collisions import CandidateFilter  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


class _Feasibility:
    """A stand-in FeasibilityMap: only ``feasible`` is drawn."""

    def __init__(self, feasible):
        self.feasible = feasible


def test_feasibility_map_marks_exactly_the_infeasible_candidates():
    beam = fg.Beam("circle", 0.003, 0.05, name="steel")
    tasks = {"bend": [0, 0, 0, 4.67, 0, 0]}
    qmap = fg.quality_map(
        beam.sites(3, max_arm=0.005), 0.2, tasks, 10.0, np.radians([0, 90, 180, 270]), [0.0]
    )
    feasible = np.ones(qmap.Q.shape, bool)
    feasible[0, 1, 0] = feasible[2, 3, 0] = False
    fig, ax = plt.subplots()
    im = plots.plot_feasibility_map(ax, qmap, _Feasibility(feasible), title="steel")
    np.testing.assert_allclose(im.get_array(), qmap.Q[:, :, 0] / np.nanmax(qmap.Q))
    marks = ax.collections[0].get_offsets()
    # Site index on y, azimuth at the middle of its cell on x (45 deg per half cell here).
    np.testing.assert_allclose(np.asarray(marks), [[90 + 45, 0], [270 + 45, 2]])
    assert ax.get_title() == "steel"


def test_gws_force_hull_is_drawn_on_the_space_vertices():
    g = fg.antipodal_grasp(0.003, fg.load_friction_table()["tomato"], n_sides=15)
    gws = fg.grasp_wrench_space(g, "L1", components="force")
    paper = fg.grasp_wrench_space(
        fg.antipodal_grasp(
            0.003, fg.load_friction_table()["tomato"], n_sides=15, conservative_cones=False
        ),
        "L1",
        components="force",
    )
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    plots.plot_gws_forces(ax, gws, outline=paper, title="tomato")
    from scipy.spatial import ConvexHull

    assert len(ax.collections) == 1  # the shaded hull

    assert len(ax.lines) == len(ConvexHull(paper.vertices).simplices)  # one wire per facet
    for line in ax.lines[:5]:
        x, y, z = line.get_data_3d()
        pts = np.column_stack([x, y, z])
        d = np.min(np.linalg.norm(pts[:, None, :] - paper.vertices[None, :, :], axis=2), axis=1)
        assert d.max() < 1e-12
    assert ax.get_title() == "tomato"


def test_pyramid_error_plot_draws_the_given_losses_and_the_bound():
    ns = np.array([3, 6, 15, 48])
    worst = np.array([0.4, 0.1, 0.02, 0.002])
    median = worst / 2
    fig, ax = plt.subplots()
    plots.plot_pyramid_errors(ax, ns, worst, median, mark=15)
    w, m, bound, mark = ax.get_lines()
    np.testing.assert_array_equal(w.get_ydata(), worst)
    np.testing.assert_array_equal(m.get_ydata(), median)
    np.testing.assert_allclose(bound.get_ydata(), 1 - np.cos(np.pi / ns))
    assert list(mark.get_xdata()) == [15, 15]
    assert ax.get_xscale() == ax.get_yscale() == "log"


def _steel_map(n_rolls=3):
    beam = fg.Beam("circle", 0.003, 0.05, name="steel")
    tasks = {
        "w_y": [0, 0, 0, 4.67, 0, 0],
        "bend": [0, 0, 0, 4.67, 0, 0],
        "twist": [0, 0, 0, 0, 0, 5.4],
    }
    return fg.quality_map(
        beam.sites(3, max_arm=0.005),
        fg.load_friction_table()["steel"],
        tasks,
        10.0,
        np.radians([0, 90, 180, 270]),
        np.radians(np.arange(n_rolls) * 180.0 / n_rolls),
    )


def test_q_map_3d_colours_every_contact_by_its_best_roll_ratio():
    qmap = _steel_map()
    fig = plots.plot_q_map_3d(qmap, "w_y", title="steel")
    ax, cbar_ax, ax2 = fig.axes[0], fig.axes[1], fig.axes[2]
    contacts = ax.collections[0]
    best = qmap.ratios[..., 0].max(axis=2)
    # both fingers of a (site, azimuth) carry that candidate's best ratio over roll / the map's max
    expected = np.repeat((best / best.max())[:, :, None], 2, axis=2).ravel()
    np.testing.assert_allclose(contacts.get_array(), expected)
    x, y, z = contacts._offsets3d
    np.testing.assert_allclose(
        np.column_stack([x, y, z]), 1000 * qmap.contact_points().reshape(-1, 3)
    )
    assert ax.get_title() == "steel" and cbar_ax.get_ylabel().startswith("Q / max Q")
    # the roll panel: each strategy at the best (site, azimuth), over the roll, / its own max
    i, j = np.unravel_index(np.argmax(best), best.shape)
    for line, name in zip(ax2.get_lines(), ("bend", "twist"), strict=True):
        s = qmap.ratios[i, j, :, qmap.task_names.index(name)]
        np.testing.assert_allclose(line.get_xdata(), np.degrees(qmap.rolls_rad))
        np.testing.assert_allclose(line.get_ydata(), s / s.max())
        assert max(line.get_ydata()) == 1.0


def test_friction_cone_draws_the_paper_generators_and_the_mean_circle():
    f = fg.load_friction_table()["tomato"]
    fig = plots.plot_friction_cone(f, 15, title="tomato")
    (ax,) = fig.axes
    lines = ax.get_lines()
    assert len(ax.collections) == 1 and len(lines) == 15 + 2  # generators, polygon, circle
    gens = f.pyramid(15)
    for g, line in zip(gens, lines[:15], strict=True):
        x, y, z = line.get_data_3d()
        np.testing.assert_allclose([x[-1], y[-1], z[-1]], [g[0], g[1], 1.0])
    x, y, z = lines[-1].get_data_3d()
    np.testing.assert_allclose(np.hypot(x, y), 0.5 * (f.mxx + f.myy))
    np.testing.assert_allclose(z, 1.0)


def test_friction_polar_draws_the_curve_and_both_pyramids_on_it():
    f = fg.load_friction_table()["tomato"]
    fig, ax = plt.subplots(subplot_kw={"projection": "polar"})
    plots.plot_friction_polar(ax, f, 15)
    curve, paper, cons, iso = ax.get_lines()
    np.testing.assert_allclose(curve.get_ydata(), f.mu(curve.get_xdata()))
    # the paper's generators lie on the curve; the conservative ones never outside it
    np.testing.assert_allclose(paper.get_ydata(), f.mu(paper.get_xdata()), rtol=1e-12)
    assert np.all(cons.get_ydata() <= f.mu(cons.get_xdata()) + 1e-12)
    assert not np.allclose(cons.get_ydata(), paper.get_ydata())  # tomato is not convex
    assert ax.get_title() == f"mu_max/mu_min = {f.anisotropy_ratio:.3f}"


def test_pyramid_overclaim_plot_draws_the_direction_by_direction_ratio():
    f = fg.load_friction_table()["tomato"]
    phi = np.linspace(0, 2 * np.pi, 181)
    fig, ax = plt.subplots()
    plots.plot_pyramid_overclaim(ax, f, 15, phi)
    paper, cons, hull = ax.get_lines()[:3]
    np.testing.assert_allclose(paper.get_ydata(), 100 * (fg.pyramid_overclaim(f, 15, phi) - 1))
    assert max(cons.get_ydata()) <= 1e-10 < max(paper.get_ydata())
    assert max(paper.get_ydata()) <= hull.get_ydata()[0] + 1e-9
    assert len(ax.get_lines()) == 4 + 15  # one faint line per generator direction


def test_overclaim_vs_sides_returns_and_draws_each_pyramids_worst_overclaim():
    f = fg.load_friction_table()["tomato"]
    fig, ax = plt.subplots()
    worst = plots.plot_overclaim_vs_sides(ax, f, [3, 5, 15], mark=15)
    line, hull, mark = ax.get_lines()
    expected = [100 * (f.friction_pyramid(n).paper_overclaim - 1) for n in (3, 5, 15)]
    np.testing.assert_allclose(worst, expected)
    np.testing.assert_allclose(line.get_ydata(), expected)
    np.testing.assert_allclose(hull.get_ydata(), 100 * (f.convexity().hull_overclaim - 1))
    assert list(mark.get_xdata()) == [15, 15]


def test_scene_filter_plot_shows_the_best_roll_before_and_after_the_filter():
    qmap = _steel_map()
    ok = np.ones(qmap.ratios.shape, bool)
    ok[0, 1, :, 0] = False  # a (site, azimuth) cell with no roll left
    ok[1, 2, 0, 0] = False  # one roll of another cell removed
    f = CandidateFilter(
        qmap.task_names,
        ok,
        np.where(ok, "", "x"),
        np.zeros(qmap.Q.shape),
        -np.ones(ok.shape, int),
        0.005,
    )
    fig = plots.plot_scene_filter(qmap, f, task=0)
    before, after = (np.ma.filled(ax.images[0].get_array(), np.nan) for ax in fig.axes[:2])
    r = qmap.ratios[..., 0]
    np.testing.assert_allclose(before, r.max(axis=2))
    assert np.isnan(after[0, 1]) and np.isfinite(np.delete(after.ravel(), 1)).all()
    np.testing.assert_allclose(after[1, 2], r[1, 2, 1:].max())
    assert fig.axes[0].images[0].get_clim() == fig.axes[1].images[0].get_clim()
    assert fig.axes[1].get_title().endswith(f"{after.size - 1}/{after.size} cells")


def test_feasibility_maps_draw_one_panel_per_object_of_the_robot():
    steel = _steel_map(n_rolls=1)
    feasible = np.ones(steel.Q.shape, bool)
    feasible[1, 0, 0] = False
    maps = {
        ("lwr", "steel"): (steel, _Feasibility(feasible)),
        ("lwr", "wood"): (steel, _Feasibility(np.ones(steel.Q.shape, bool))),
        ("panda", "steel"): (steel, _Feasibility(~feasible)),
    }
    fig = plots.plot_feasibility_maps(FeasibilityStudy(pd.DataFrame(), maps), "lwr")
    panels = fig.axes[:2]
    assert [ax.get_title() for ax in panels] == [
        "steel: Q / max Q; x = the lwr cannot",
        "wood: Q / max Q; x = the lwr cannot",
    ]
    for ax in panels:
        np.testing.assert_allclose(ax.images[0].get_array(), steel.Q[:, :, 0] / np.nanmax(steel.Q))
    assert len(panels[0].collections[0].get_offsets()) == 1  # the one infeasible candidate
    assert len(panels[1].collections[0].get_offsets()) == 0
    assert len(fig.axes) == 3  # two panels and the colour bar
    fig = plots.plot_feasibility_maps(
        FeasibilityStudy(pd.DataFrame(), maps), "panda", robot_label="Franka Panda"
    )
    assert [ax.get_title() for ax in fig.axes[:-1]] == [
        "steel: Q / max Q; x = the Franka Panda cannot"
    ]


@pytest.fixture(scope="module")
def rig(shipped_rig_logs):
    return shipped_rig_logs


def test_rig_traces_shade_the_steady_part_and_draw_the_tangential_norm(rig):
    logs, _ = rig
    log = logs[0]
    steady = fg.extract_sliding(log)
    fig = plots.plot_rig_traces(log, steady)
    top, bottom = fig.axes
    raw, filtered, setpoint = top.get_lines()
    np.testing.assert_array_equal(raw.get_ydata(), log.data["normal_raw_N"])
    np.testing.assert_array_equal(setpoint.get_ydata(), log.data["normal_setpoint_N"])
    local = fg.finger_forces(log)
    np.testing.assert_allclose(
        bottom.get_lines()[0].get_ydata(), np.hypot(local[:, 0], local[:, 1])
    )
    (span,) = bottom.patches
    x0, x1 = span.get_x(), span.get_x() + span.get_width()
    assert (x0, x1) == pytest.approx((steady.time_s.min(), steady.time_s.max()))
    assert fig.texts[0].get_text() == f"SIMULATED rig log: {log.path.name}"


def test_chattering_plot_counts_the_slide_samples_off_the_surface():
    t = np.arange(10.0)
    trace = pd.DataFrame(
        {
            "time_s": t,
            "normal_raw_N": [2, 2, 0.1, 2, 0.0, 2, 2, 2, 2, 2],
            "phase": ["press"] * 2 + ["slide"] * 8,
        }
    )
    fig, ax = plt.subplots()
    off = plots.plot_chattering(ax, {"raw": trace, "kalman": trace.assign(normal_raw_N=2.0)}, 2.0)
    assert off == {"raw": 2 / 8, "kalman": 0.0}
    lines = ax.get_lines()
    np.testing.assert_array_equal(lines[0].get_ydata(), trace.normal_raw_N)
    assert lines[0].get_label() == "raw: finger off the surface 25% of the slide"
    assert list(lines[2].get_ydata()) == [2.0, 2.0]  # the set-point


def test_friction_fit_plot_draws_each_direction_and_its_fitted_line(rig):
    _, table = rig
    ident = table[(table.material == "wood") & (table.purpose == "identification")]
    fit = fg.fit_friction_table(ident)
    fig, ax = plt.subplots()
    plots.plot_friction_fit(ax, ident, fit)
    lines = ax.get_lines()
    directions = sorted(ident.direction_deg.unique())
    assert len(lines) == 2 * len(directions)
    for k, deg in enumerate(directions):
        points, line = lines[2 * k], lines[2 * k + 1]
        grp = ident[ident.direction_deg == deg]
        np.testing.assert_array_equal(points.get_ydata(), grp.tangential_N)
        np.testing.assert_allclose(line.get_ydata(), fit.predict(np.radians(deg), line.get_xdata()))


def test_friction_validation_plot_marks_seen_directions(rig):
    _, table = rig
    m = "tomato"
    fit = fg.fit_friction_table(table[(table.material == m) & (table.purpose == "identification")])
    sets = [table[(table.material == m) & (table.purpose == p)] for p in ("validation", "unseen")]
    fig, ax = plt.subplots()
    plots.plot_friction_validation(ax, fit, sets)
    labels = [line.get_label() for line in ax.get_lines()]
    # the paper's Tomato validation direction (120 deg) is one it was identified at
    assert labels == [
        "120° predicted",
        "120° measured (seen direction)",
        "165° predicted",
        "165° measured",
    ]
    pred = ax.get_lines()[2]
    np.testing.assert_allclose(pred.get_ydata(), fit.predict(np.radians(165.0), pred.get_xdata()))
    assert len(ax.collections) == 2  # one prediction band per direction


def test_physics_agreement_plot_draws_the_ok_cases_by_direction_and_the_diagonal():
    study = pd.DataFrame(
        {
            "status": ["ok", "ok", "unstable", "ok"],
            "direction": ["force", "torque", "force", "mixed"],
            "socp": [1.0, 2.0, 3.0, 4.0],
            "simulated": [1.01, 1.98, np.nan, 4.0],
        }
    )
    soft = pd.DataFrame({"socp": [0.5, 0.7], "simulated": [0.5, 0.71]})
    fig, ax = plt.subplots()
    plots.plot_physics_agreement(ax, study, {"soft": soft})
    force, torque, mixed, soft_line, diagonal = ax.get_lines()
    np.testing.assert_array_equal(force.get_xdata(), [1.0])  # the unstable case is left out
    np.testing.assert_array_equal(torque.get_ydata(), [1.98])
    np.testing.assert_array_equal(soft_line.get_ydata(), soft.simulated)
    assert soft_line.get_label() == "soft (condim 4)"
    np.testing.assert_allclose(diagonal.get_xdata(), [0.5, 8.0])
    np.testing.assert_array_equal(diagonal.get_xdata(), diagonal.get_ydata())
    assert ax.get_xscale() == ax.get_yscale() == "log"


def test_soft_finger_maps_show_both_maps_and_every_candidate():
    point = _steel_map()
    soft = _steel_map()
    soft.ratios[...] = point.ratios * 1.5  # a stand-in: soft fingers 50 % better everywhere
    fig = plots.plot_soft_finger_maps({"steel": {"point": point, "soft": soft}}, 0.001)
    left, middle, scatter = fig.axes[:3]
    best = point.ratios[..., point.task_names.index("w_y")].max(axis=2)
    np.testing.assert_allclose(np.ma.filled(left.images[0].get_array(), np.nan), best.T)
    np.testing.assert_allclose(np.ma.filled(middle.images[0].get_array(), np.nan), 1.5 * best.T)
    assert left.images[0].norm.vmax == middle.images[0].norm.vmax == pytest.approx(1.5 * best.max())
    pts, diag = scatter.get_lines()
    r = point.ratios[..., 0]
    np.testing.assert_allclose(pts.get_xdata(), r[r > 0])
    np.testing.assert_allclose(pts.get_ydata(), 1.5 * r[r > 0])
    assert middle.get_title() == "steel: soft, gamma = 1 mm"


def test_mujoco_failure_plot_draws_both_moments_and_the_finger_forces():
    log = load_failure_log(paths.DATA / "experiment_logs" / "fig10b_wood_simulated.csv")
    fig = plots.plot_mujoco_failure(log, log)
    moments, forces = fig.axes
    qs, mj = moments.get_lines()
    np.testing.assert_allclose(qs.get_ydata(), log.moment_about_axis())
    np.testing.assert_allclose(mj.get_xdata(), np.degrees(log.data.angle_rad))
    assert len(forces.get_lines()) == 2 * log.n_contacts
    np.testing.assert_array_equal(forces.get_lines()[0].get_ydata(), log.data["contact1_fn_N"])


def test_stress_strain_plot_draws_the_material_curves_to_fracture():
    mats = fg.load_materials()
    steel, wood, tomato = (mats[k] for k in ("steel", "wood", "tomato"))
    fig = plots.plot_stress_strain(steel, [wood, tomato])
    a, b = fig.axes
    (inset,) = a.child_axes
    curve = a.get_lines()[0]
    eps = curve.get_xdata() / 100
    np.testing.assert_allclose(curve.get_ydata(), fg.stress_strain_curve(steel, eps) / 1e6)
    assert eps[-1] == fg.mechanics.materials.FRACTURE_STRAIN
    hlines = [ln.get_ydata()[0] for ln in a.get_lines()[1:3]]
    assert hlines == [steel.S_y / 1e6, steel.S_u / 1e6]
    for m, (line, mark) in zip(
        (wood, tomato), (b.get_lines()[:2], b.get_lines()[2:4]), strict=True
    ):
        assert mark.get_xdata()[0] == pytest.approx(100 * m.S_u / m.E)
        assert mark.get_ydata()[0] == pytest.approx(m.S_u / 1e6)
        np.testing.assert_allclose(
            line.get_ydata(), fg.stress_strain_curve(m, line.get_xdata() / 100) / 1e6
        )
        assert max(line.get_ydata()) <= m.S_u / 1e6 * (1 + 1e-12)  # brittle: a line up to S_u
    assert max(inset.get_lines()[0].get_xdata()) == pytest.approx(400 * steel.S_y / steel.E)


def test_failure_task_plot_draws_the_envelope_the_limits_and_the_optimum():
    mats, sections = fg.load_materials(), fg.paper_sections()
    w = fg.paper_failure_wrench("tomato", length=0.015)  # bending limit active, inside the plot
    fig, ax = plt.subplots()
    plots.plot_failure_task(ax, mats["tomato"], sections["tomato"], w, title="tomato", n=91)
    envelope = ax.get_lines()[0]
    mb, mt = fg.failure_boundary(mats["tomato"], sections["tomato"], np.linspace(0, np.pi / 2, 91))
    np.testing.assert_allclose(envelope.get_xdata(), mb)
    np.testing.assert_allclose(envelope.get_ydata(), mt)
    assert w.feasible and w.M_b_max < ax.get_xlim()[1]
    (bend_limit,) = [ln for ln in ax.get_lines() if list(ln.get_xdata()) == [w.M_b_max, w.M_b_max]]
    optimum = ax.get_lines()[-1]
    assert (optimum.get_xdata()[0], optimum.get_ydata()[0]) == (w.M_b, w.M_t)
    (twist_limit,) = [ln for ln in ax.get_lines() if list(ln.get_ydata()) == [w.M_t_max, w.M_t_max]]
    assert ax.texts[0].get_text() == (
        f"$M_{{b,max}}$ = {w.M_b_max:.3g}\n$M_{{t,max}}$ = {w.M_t_max:.3g} N m"
    )
    fig, ax = plt.subplots()
    steel = fg.paper_failure_wrench("steel")  # a 60 deg bend of the 5 mm stub: 2758 N m
    plots.plot_failure_task(ax, mats["steel"], sections["steel"], steel)
    assert ax.texts[0].get_text().count("off the plot") == 2
    fig, ax = plt.subplots()
    plots.plot_failure_task(
        ax, mats["wood"], sections["wood"], fg.paper_failure_wrench("wood"), real=True
    )
    assert ax.get_lines()[1].get_linestyle() == ":"  # the real square's envelope


def test_task_vs_length_plot_draws_each_objectives_moments():
    lengths = [0.005, 0.01, 0.02]
    by_norm = [fg.paper_failure_wrench("tomato", length=ell) for ell in lengths]
    fig, ax = plt.subplots()
    plots.plot_task_vs_length(
        ax, lengths, {"norm": by_norm, "again": by_norm}, infeasible_from=0.018
    )
    mb, mt, mb2 = ax.get_lines()[:3]
    np.testing.assert_allclose(mb.get_xdata(), [5, 10, 20])
    np.testing.assert_array_equal(mt.get_ydata(), [w.M_t for w in by_norm])
    assert mb.get_linestyle() == "-" and mb2.get_linestyle() == "--"
    (span,) = ax.patches
    assert span.get_x() == pytest.approx(18.0)


def test_plan_overview_draws_the_envelope_and_the_recommended_q_map():
    p = crops.validate_parameters({"map_positions": 4, "map_orientations": 4, "n_sides": 8})
    plan = harvest.plan_harvest(models.crop_models(p), arm=False)
    fig = plots.plot_plan_overview(plan)
    envelope, q_map = fig.axes[:2]
    assert envelope.get_title() == "failure envelope (eq. 9)"
    assert q_map.get_title() == f"Q map ({plan.strategy}); white line: Q = 1"
    res = plan.results()
    assert fig._suptitle.get_text() == f"tomato: task feasible; {plan.strategy}, Q = {res['Q']:.3g}"
    t = plan.q_map.task_names.index(plan.strategy)
    np.testing.assert_allclose(
        q_map.images[0].get_array(), np.nanmax(plan.q_map.ratios[..., t], axis=1).T
    )


class _Robust:
    """A stand-in RobustMap: P(success) of 2 candidates x 1 task rising with the squeeze."""

    squeeze_range = (0.0, 4.0)

    def p_success(self, squeeze=None):
        s = self.squeeze_range[1] if squeeze is None else squeeze
        p = np.array([[min(1.0, s / 4)], [min(1.0, s / 8)]])
        return p, p - 0.1, p + 0.1


def test_p_success_plot_reads_each_chosen_candidate_at_every_squeeze():
    fig, ax = plt.subplots()
    curves = plots.plot_p_success(ax, _Robust(), {"a": (0, 0), "b": (1, 0)}, squeeze_N=3.0, n=5)
    np.testing.assert_allclose(curves["a"], [0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(curves["b"], [0, 0.125, 0.25, 0.375, 0.5])
    a, b, target, working = ax.get_lines()
    np.testing.assert_allclose(a.get_xdata(), [0, 1, 2, 3, 4])
    np.testing.assert_array_equal(b.get_ydata(), curves["b"])
    assert list(target.get_ydata()) == [0.95, 0.95] and list(working.get_xdata()) == [3.0, 3.0]


def _stand_in_plan(n_stem: int, n_body: int, tasks=("bend", "twist")):
    """A plan-shaped stand-in for the Q map: ``n_stem + n_body`` sites, 4 rolls, ratio = site + task."""
    sites = [SimpleNamespace(part="stem", parameter=0.002 * (i + 1)) for i in range(n_stem)]
    sites += [
        SimpleNamespace(part="body", parameter=math.radians(-60 + 120 * i / max(1, n_body - 1)))
        for i in range(n_body)
    ]
    n, rolls = len(sites), np.radians([0.0, 45.0, 90.0, 135.0])
    ratios = np.add.outer(np.arange(n, dtype=float), np.zeros((2, len(rolls), len(tasks))))
    ratios += np.arange(len(tasks))
    q_map = SimpleNamespace(sites=sites, ratios=ratios, rolls_rad=rolls, task_names=tasks)
    rec = SimpleNamespace(strategy=tasks[0], index=(n - 1, 0, 2), roll_rad=rolls[2])
    return SimpleNamespace(q_map=q_map, recommendation=rec, unavailable={})


def _overlaps(ax, draw: bool = True) -> list[tuple[str, str]]:
    """Pairs of the axes' visible x tick labels whose boxes overlap, as drawn."""
    if draw:
        ax.figure.canvas.draw()
    r = ax.figure.canvas.get_renderer()
    shown = [t for t in ax.get_xticklabels() if t.get_visible() and t.get_text()]
    boxes = [(t.get_text(), t.get_window_extent(r)) for t in shown]
    return [(a, b) for (a, p), (b, q) in itertools.combinations(boxes, 2) if p.overlaps(q)]


# the report's 24 sites in the default tier; fewer (2 + 4) and more (20 + 40) in the slow tier
@pytest.mark.parametrize(
    "n_stem, n_body",
    [
        pytest.param(2, 4, marks=pytest.mark.slow),
        (8, 16),
        pytest.param(20, 40, marks=pytest.mark.slow),
    ],
)
def test_q_map_site_labels_do_not_overlap(n_stem, n_body):
    # issue 20: the report's Q map (24 sites in a 5.5 in panel) had its labels on top of each other
    plan = _stand_in_plan(n_stem, n_body)
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    plots.plot_q_map(ax, plan)
    fig.tight_layout()
    assert _overlaps(ax) == []
    labels = plots._site_labels(plan.q_map)  # each label stands under its own site's column
    ticks = ax.get_xticks()
    assert [t.get_text() for t in ax.get_xticklabels()] == [labels[int(i)] for i in ticks]
    assert ticks[0] == 0 and len(ticks) >= min(len(labels), 10)  # thinned, not emptied
    minor = ax.get_xticks(minor=True)  # every site keeps a tick, labelled or not
    assert set(ticks) | set(minor) == set(range(len(labels))) or len(ticks) == len(labels)
    plt.close(fig)


def test_q_maps_of_many_strategies_wrap_at_three_a_row_without_overlap():
    tasks = ("bend", "twist", "pull", "twist_and_pull", "bend_and_pull")
    plan = _stand_in_plan(8, 16, tasks)
    fig = plots.plot_q_maps(plan)
    maps = [ax for ax in fig.axes if ax.images]
    assert [ax.get_title() for ax in maps] == [f"Q map ({t}); white line: Q = 1" for t in tasks]
    assert tuple(fig.get_size_inches()) == (16.5, 8.4)  # 3 columns, 2 rows
    fig.set_dpi(40)  # the boxes scale with the dpi alike; a smaller canvas draws faster
    fig.canvas.draw()
    for ax, t in zip(maps, range(len(tasks)), strict=True):
        np.testing.assert_array_equal(
            ax.images[0].get_array(), plan.q_map.ratios[..., t].max(axis=1).T
        )
        assert _overlaps(ax, draw=False) == []
    plt.close(fig)
