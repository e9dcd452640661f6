"""Every figure of fracgrasp, in one module.

Notebooks and batch reports draw through these functions, so a figure looks
the same wherever it appears and a test can check what it shows.  Each function
takes the package's result objects (never raw arrays a caller had to
assemble), draws on axes it is given or on a new figure, and returns the
figure; saving is the caller's business (``fracgrasp.core.paths.figure_path``).

matplotlib is imported inside each function, so importing this module is
cheap.  Sections, one per owner of the results they draw:

* the failure task (Fig. 2, Fig. 4, notebook 01): :func:`plot_stress_strain`,
  :func:`plot_failure_task`, :func:`plot_task_vs_length`;
* failure experiment (Fig. 10): :func:`plot_failure_log`;
* arm feasibility over a planner map (notebook 06): :func:`plot_feasibility_map`,
  :func:`plot_feasibility_maps`;
* Q maps over the object (Fig. 9(a)-(c), notebook 05): :func:`plot_q_map_3d`;
* friction identification from rig logs (Fig. 7, Fig. 8(a)-(f), notebook 02):
  :func:`plot_rig_traces`, :func:`plot_chattering`, :func:`plot_friction_fit`,
  :func:`plot_friction_validation`;
* friction cones and their pyramids (Fig. 8(g)-(i), notebook 03): :func:`plot_friction_cone`,
  :func:`plot_friction_polar`, :func:`plot_pyramid_overclaim`, :func:`plot_overclaim_vs_sides`;
* grasp wrench spaces (Fig. 8(j)-(l), notebook 04): :func:`plot_gws_forces`,
  :func:`plot_pyramid_errors`;
* an independent physics engine (notebook 09): :func:`plot_physics_agreement`,
  :func:`plot_soft_finger_maps`, :func:`plot_mujoco_failure`;
* crop reports and sweeps (notebook 07, ``fracgrasp sweep``):
  :func:`plot_failure_envelope` (an abscission row's: :func:`plot_joint_envelope`),
  :func:`plot_friction`, :func:`plot_q_map`,
  :func:`plot_gws`, :func:`plot_sweep`; the explorer's :func:`plot_plan_overview` (notebook 08);
  a plant scene's filters and P(success) (notebook 10):
  :func:`plot_scene_filter`, :func:`plot_p_success`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..crop.detachment import strategy_loads
from ..crop.models import failure_task, finger_force_limit, strategy_tasks
from ..experiment.failurelogs import FailureLog
from ..experiment.simulation import FailureAnalysis, analyse_failure_log
from ..friction.anisotropic import friction_pyramid, pyramid_overclaim
from ..friction.identification import validate_friction_table
from ..friction.riglogs import finger_forces
from ..harvest.plan import HarvestPlan
from ..mechanics.failure import failure_boundary
from ..mechanics.materials import FRACTURE_STRAIN, stress_strain_curve

__all__ = ["plot_failure_log"]


# --- the failure task (Fig. 2, Fig. 4, notebook 01) ----------------------------------------

__all__ += ["plot_stress_strain", "plot_failure_task", "plot_task_vs_length"]


def plot_stress_strain(ductile, brittle: Sequence, fracture_strain: float = FRACTURE_STRAIN):
    """Fig. 2: engineering stress-strain curves of a ductile material (a) and brittle ones (b).

    (a) :func:`fracgrasp.stress_strain_curve` of ``ductile`` up to ``fracture_strain`` (an x at
    fracture), dashed lines at S_y and S_u, and an inset of its elastic part (up to 4 S_y / E);
    (b) each of ``brittle`` as a straight line to fracture at S_u (an x), to 1.2 S_u / E.
    Strains in %, stresses in MPa.

    Parameters
    ----------
    ductile : fracgrasp.Material
    brittle : sequence of fracgrasp.Material

    Returns
    -------
    matplotlib.figure.Figure
        Axes (a), (b), then the inset.  The first line of (a) is the curve; (b) has a curve and
        its fracture mark per material.
    """
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
    eps = np.linspace(0.0, fracture_strain, 2001)
    ax1.plot(
        100 * eps,
        stress_strain_curve(ductile, eps) / 1e6,
        color="C0",
        label=f"{ductile.name} (ductile)",
    )
    for value, name in ((ductile.S_y, "$S_y$"), (ductile.S_u, "$S_u$")):
        ax1.axhline(value / 1e6, ls="--", lw=0.8, color="k")
        ax1.annotate(
            f"{name} = {value / 1e6:.0f} MPa",
            (1, value / 1e6),
            xytext=(0, 4),
            textcoords="offset points",
        )
    ax1.plot(
        100 * fracture_strain,
        stress_strain_curve(ductile, fracture_strain) / 1e6,
        "x",
        color="C0",
        ms=9,
    )
    ax1.set(
        xlabel="strain (%)",
        ylabel="stress (MPa)",
        title=f"(a) ductile: {ductile.name} (x = fracture)",
        ylim=(0, 1.15 * ductile.S_u / 1e6),
    )
    inset = ax1.inset_axes([0.5, 0.08, 0.45, 0.27])
    e_small = np.linspace(0, 4 * ductile.S_y / ductile.E, 400)
    inset.plot(100 * e_small, stress_strain_curve(ductile, e_small) / 1e6, color="C0")
    inset.axhline(ductile.S_y / 1e6, ls="--", lw=0.8, color="k")
    inset.set_title("elastic part, $S_y/E$ = %.3f %%" % (100 * ductile.S_y / ductile.E), fontsize=8)
    inset.tick_params(labelsize=7)
    for k, m in enumerate(brittle, start=1):
        e = np.linspace(0, 1.2 * m.S_u / m.E, 400)
        ax2.plot(
            100 * e,
            stress_strain_curve(m, e) / 1e6,
            color=f"C{k}",
            label=f"{m.name} (brittle), $S_u$ = {m.S_u / 1e6:.0f} MPa",
        )
        ax2.plot(100 * m.S_u / m.E, m.S_u / 1e6, "x", color=f"C{k}", ms=9)
    names = ", ".join(m.name for m in brittle)
    ax2.set(
        xlabel="strain (%)",
        ylabel="stress (MPa)",
        title=f"(b) brittle: {names} ($S_y = S_u$, x = fracture)",
    )
    ax2.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig


def plot_failure_task(ax, material, section, w, title: str = "", n: int = 721, real=False):
    """Fig. 4: the failure envelope in the (M_b, M_t) plane, the Δ/Θ limits and the optimum of eq. (9).

    Parameters
    ----------
    ax : matplotlib Axes
    material : fracgrasp.Material
    section
        The object's section; its virtual cylinder fails first (:func:`fracgrasp.failure_boundary`).
    w : fracgrasp.FailureWrench
        Eq. (9) for them (:func:`fracgrasp.failure_wrench`): its ``M_b_max`` and ``M_t_max``
        are drawn as dashed lines where they fall on the plot (the box text says which are
        off it); a feasible optimum as a dot with the arc of its norm.
    n : int
        Points on the envelope.
    real : bool
        Also draw the envelope of the real section (dotted), e.g. the Wood square's face bending.

    Returns ``ax`` (equal aspect, both axes from 0 to 1.25 x the envelope's largest moment).
    """
    psi = np.linspace(0.0, np.pi / 2, n)
    mb, mt = failure_boundary(material, section, psi)
    ax.plot(mb, mt, color="C3", label="failure envelope (virtual cylinder)")
    if real:
        rb, rt = failure_boundary(material, section, psi, real=True)
        ax.plot(rb, rt, color="C3", ls=":", label="real square (face bending)")
    top = 1.25 * max(mb.max(), mt.max())
    box = []
    for value, name, line in (
        (w.M_b_max, "$M_{b,max}$", ax.axvline),
        (w.M_t_max, "$M_{t,max}$", ax.axhline),
    ):
        if value < top:
            line(value, color="C0", ls="--", lw=1)
            box.append(f"{name} = {value:.3g}")
        else:
            box.append(f"{name} = {value:.3g} (off the plot)")
    if w.feasible:
        arc = np.linspace(0, np.pi / 2, 100)
        ax.plot(w.norm * np.cos(arc), w.norm * np.sin(arc), color="0.6", lw=0.8, ls="-.")
        ax.plot(
            w.M_b, w.M_t, "o", color="k", ms=7, clip_on=False, zorder=5, label=f"eq. (9): {w.mode}"
        )
    ax.set(xlim=(0, top), ylim=(0, top), xlabel="$M_b$ (N m)", ylabel="$M_t$ (N m)", title=title)
    ax.set_aspect("equal")
    ax.locator_params(axis="both", nbins=5)
    ax.text(
        0.97,
        0.97,
        "\n".join(box) + " N m",
        transform=ax.transAxes,
        ha="right",
        va="top",
        fontsize=7,
    )
    ax.legend(loc="upper right", bbox_to_anchor=(1.0, 0.88), fontsize=7)
    return ax


def plot_task_vs_length(
    ax,
    lengths,
    objectives: Mapping[str, Sequence],
    infeasible_from=None,
    infeasible_label: str = "infeasible",
):
    """The optimum of eq. (9) against the beam length l: M_b and M_t for each objective.

    ``objectives``: label -> the :class:`fracgrasp.FailureWrench` at each of ``lengths`` (m);
    the first is drawn solid, the next dashed (then dotted ...), M_b in C0 and M_t in C3.
    ``infeasible_from`` (m) shades the lengths from there on, where no wrench fits the limits
    (legend ``infeasible_label``).  Returns ``ax``.
    """
    lengths = np.asarray(lengths, dtype=float)
    for style, (label, results) in zip(("-", "--", ":", "-."), objectives.items(), strict=False):
        ax.plot(1e3 * lengths, [w.M_b for w in results], style, color="C0", label=f"$M_b$, {label}")
        ax.plot(1e3 * lengths, [w.M_t for w in results], style, color="C3", label=f"$M_t$, {label}")
    if infeasible_from is not None and not math.isnan(infeasible_from):
        ax.axvspan(1e3 * infeasible_from, 1e3 * lengths[-1], color="0.85", label=infeasible_label)
    ax.set(xlabel="stem length l (mm)", ylabel="moment (N m)")
    return ax


# --- failure experiment ---------------------------------------------------------------------


def plot_failure_log(
    log: FailureLog, analysis: FailureAnalysis | None = None, axes=None, title: str = ""
):
    """Fig. 10 panel: contact forces over time (left) and the moment at O against the rotation (right).

    The left plot marks the peak, the yield seen in the trace, the greenstick
    drops and the final drop; the right one the permanent set.  For a twist
    the tangential force of finger 1 is drawn too (the forces that twist the
    stem).  Returns the figure.

    Parameters
    ----------
    log : fracgrasp.experiment.failurelogs.FailureLog
    analysis : fracgrasp.experiment.simulation.FailureAnalysis, optional
        Default :func:`fracgrasp.experiment.simulation.analyse_failure_log` of ``log``.
    axes : pair of matplotlib Axes, optional
        Default: a new 11 x 3.6 in figure.
    """
    import matplotlib.pyplot as plt

    a = analyse_failure_log(log) if analysis is None else analysis
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), layout="constrained")
    ax, ax2 = axes
    t = log.data["time_s"].to_numpy()
    f = log.contact_forces_local()
    for i in range(log.n_contacts):
        ax.plot(t, f[:, i, 2], label=f"finger {i + 1} normal force")
    if a.mode == "twist":
        ax.plot(t, np.hypot(f[:, 0, 0], f[:, 0, 1]), "--", label="finger 1 tangential force")
    ax.axvline(t[a.peak_index], color="grey", lw=0.8, ls=":")
    if a.yield_index is not None:
        ax.axvline(t[a.yield_index], color="k", lw=1, ls="--", label="yield seen in the trace")
    for i, frac in a.greenstick_drops:
        ax.axvline(t[i], color="tab:green", lw=1, label=f"greenstick drop ({frac:.0%})")
    if a.final_drop_index is not None:
        ax.axvline(t[a.final_drop_index], color="tab:red", lw=1, label="failure (final drop)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("contact force (N)")
    ax.set_title(title)
    ax.legend(fontsize=7)
    ax2.plot(np.degrees(log.data["angle_rad"].to_numpy()), log.moment_about_axis())
    ax2.set_xlabel("rotation about O (deg)")
    ax2.set_ylabel(("bending" if a.mode == "bend" else "twisting") + " moment at O (N m)")
    if a.permanent_set is not None:
        ax2.axvline(
            math.degrees(a.permanent_set),
            color="tab:purple",
            lw=1,
            label=f"permanent set {math.degrees(a.permanent_set):.3f} deg",
        )
        ax2.legend(fontsize=7)
    return ax.figure


# --- arm feasibility over a planner map (notebook 06) ----------------------------------------

__all__ += ["plot_feasibility_map", "plot_feasibility_maps"]


def plot_feasibility_map(
    ax, qmap, feasibility, title: str = "", ylabel: str = "site index (from O)"
):
    """Q / max Q of a planner map over azimuth and site, with an x where the arm cannot (Fig. 9 with an arm).

    Parameters
    ----------
    ax : matplotlib Axes
    qmap : fracgrasp.QualityMap
        Its first roll is drawn.
    feasibility : fracgrasp.robots.arm.FeasibilityMap
        Of the same map (:func:`fracgrasp.robots.arm.map_feasibility`).

    Returns
    -------
    matplotlib.image.AxesImage
        The map, for a colour bar.
    """
    Q = qmap.Q[:, :, 0]
    im = ax.imshow(
        Q / np.nanmax(Q),
        aspect="auto",
        cmap="jet",
        origin="lower",
        extent=[0, 360, -0.5, len(qmap.sites) - 0.5],
    )
    ii, jj = np.nonzero(~feasibility.feasible[:, :, 0])
    ax.scatter(
        np.degrees(qmap.azimuths_rad[jj]) + 180 / len(qmap.azimuths_rad),
        ii,
        marker="x",
        c="k",
        label="arm cannot",
    )
    ax.set_xlabel("azimuth of the closing axis (deg)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=7)
    return im


def plot_feasibility_maps(
    study, robot: str, objects: Sequence[str] | None = None, robot_label: str | None = None
):
    """One :func:`plot_feasibility_map` panel per object of a feasibility study, for one robot.

    Parameters
    ----------
    study : fracgrasp.experiment.feasibility.FeasibilityStudy
    robot : str
        The robot's name (``RobotModel.name``).
    objects : sequence of str, optional
        Default: every object the study checked with ``robot``, in its order.
    robot_label : str, optional
        How the titles name the robot (default ``robot``), e.g. ``"LWR IV"``.

    Returns
    -------
    matplotlib.figure.Figure
        The panels in the order of ``objects``, then a shared colour bar.
    """
    import matplotlib.pyplot as plt

    names = list(objects) if objects is not None else [n for r, n in study.maps if r == robot]
    fig, axes = plt.subplots(
        1, len(names), figsize=(14 * len(names) / 3, 4.2), layout="constrained", squeeze=False
    )
    images = []
    for ax, name in zip(axes[0], names, strict=True):
        qmap, fm = study.maps[robot, name]
        stem_and_body = any(s.part == "body" for s in qmap.sites)
        images.append(
            plot_feasibility_map(
                ax,
                qmap,
                fm,
                title=f"{name}: Q / max Q; x = the {robot_label or robot} cannot",
                ylabel="site index (stem, then body)" if stem_and_body else "site index (from O)",
            )
        )
    fig.colorbar(images[-1], ax=axes[0], shrink=0.8, label="Q / max Q")
    return fig


# --- Q maps over the object (Fig. 9(a)-(c), notebook 05) ------------------------------------

__all__ += ["plot_q_map_3d"]


def plot_q_map_3d(qmap, task: str, title: str = "", strategies=("bend", "twist")):
    """Fig. 9 panel: a task's ratio on the object's contact points (left), and its roll dependence (right).

    Left, a 3-D scatter of both fingers' contact points (mm, O at the origin, a black x)
    coloured by the ratio ``||w*|| / ||w_y||`` of ``task`` (eq. 14 with ``n_t = 1``), best over
    the gripper roll and normalised by its maximum, as the paper's Fig. 9 colours Q / max Q.
    Right, at the best (site, azimuth) of that map, each of ``strategies``' ratio against the
    gripper roll (which turns the pads' Table 2 friction axes), each normalised by its own maximum.

    Parameters
    ----------
    qmap : fracgrasp.QualityMap
        With ``task`` and every one of ``strategies`` among its ``task_names``.
    task : str
        The task that colours the scatter.
    title : str
        Title of the 3-D panel.

    Returns
    -------
    matplotlib.figure.Figure
        Its first axes hold the scatter (one collection of the contacts, then O), the second
        one line per strategy.
    """
    import matplotlib.pyplot as plt

    best_over_roll = qmap.ratios[..., qmap.task_names.index(task)].max(axis=2)  # (site, azimuth)
    norm = best_over_roll / best_over_roll.max()
    pts = qmap.contact_points()  # (site, azimuth, finger, xyz)
    fig = plt.figure(figsize=(10, 4.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    colours = np.repeat(norm[:, :, None], 2, axis=2)
    sc = ax.scatter(
        *(1000 * pts.reshape(-1, 3)).T, c=colours.ravel(), cmap="jet", vmin=0, vmax=1, s=14
    )
    ax.scatter([0], [0], [0], c="k", marker="x", s=40)
    ax.set_xlabel("x / mm")
    ax.set_ylabel("y / mm")
    ax.set_zlabel("z / mm")
    ax.set_title(title)
    fig.colorbar(sc, ax=ax, shrink=0.6, label="Q / max Q (best roll)")
    ax2 = fig.add_subplot(1, 2, 2)
    i, j = np.unravel_index(int(np.argmax(best_over_roll)), best_over_roll.shape)
    for name in strategies:
        s = qmap.ratios[i, j, :, qmap.task_names.index(name)]
        ax2.plot(
            np.degrees(qmap.rolls_rad),
            s / s.max(),
            "o-",
            label=f"{name}: {s.min():.3g} to {s.max():.3g}",
        )
    ax2.set_xlabel("gripper roll / deg (pad friction axes turned)")
    ax2.set_ylabel("ratio / its max over roll")
    ax2.set_title("friction-dependent variation at the best site")
    ax2.legend()
    fig.tight_layout()
    return fig


# --- friction identification from rig logs (Fig. 7, Fig. 8(a)-(f), notebook 02) -------------

__all__ += [
    "plot_rig_traces",
    "plot_chattering",
    "plot_friction_fit",
    "plot_friction_validation",
]


def plot_rig_traces(log, steady, title: str | None = None):
    """One rig run: the normal force (raw, Kalman filtered, set-point) over the tangential force, steady part shaded.

    Parameters
    ----------
    log : fracgrasp.friction.riglogs.RigLog
    steady : pandas.DataFrame
        Its steady sliding samples, :func:`fracgrasp.extract_sliding` (``time_s`` spans the shading).
    title : str, optional
        Default ``"SIMULATED rig log: <file>"`` for a simulated log, else ``"rig log: <file>"``.

    Returns
    -------
    matplotlib.figure.Figure
        Top axes: raw, filtered, set-point lines; bottom: ``|f_t|`` in the contact frame, bias
        removed (:func:`fracgrasp.finger_forces`), N.
    """
    import matplotlib.pyplot as plt

    d = log.data
    local = finger_forces(log)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax1.plot(d["time_s"], d["normal_raw_N"], ".", ms=3, color="0.6", label="load cell, raw")
    ax1.plot(d["time_s"], d["normal_filtered_N"], "-", color="C0", label="Kalman filtered")
    ax1.plot(d["time_s"], d["normal_setpoint_N"], "--", color="k", lw=1, label="set-point")
    ax1.set_ylabel("normal force (N)")
    ax1.legend(fontsize=8, loc="lower right")
    ax2.plot(
        d["time_s"],
        np.hypot(local[:, 0], local[:, 1]),
        "-",
        color="C3",
        label="|f_t| (bias removed)",
    )
    for a in (ax1, ax2):
        a.axvspan(steady.time_s.min(), steady.time_s.max(), color="C2", alpha=0.15)
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("tangential force (N)")
    ax2.legend(fontsize=8, loc="upper left")
    if title is None:
        title = f"{'SIMULATED ' if log.simulated else ''}rig log: {log.path.name}"
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def plot_chattering(ax, traces: Mapping[str, Any], setpoint_N: float, off_fraction: float = 0.2):
    """The raw load cell of rig runs over time, one line per run, with the set-point (Fig. 7's chattering).

    ``traces``: label -> a :func:`fracgrasp.simulate_run` trace.  Each legend entry adds
    the share of the slide phase in which the finger is off the surface, read as a raw
    force below ``off_fraction`` of the set-point.  Returns that share per label.
    """
    off = {}
    for k, (label, trace) in enumerate(traces.items()):
        sliding = trace[trace.phase == "slide"]
        off[label] = float(np.mean(sliding.normal_raw_N < off_fraction * setpoint_N))
        ax.plot(
            trace.time_s,
            trace.normal_raw_N,
            "-",
            color=("C3", "C0", "C2", "C1")[k % 4],
            lw=1,
            label=f"{label}: finger off the surface {100 * off[label]:.0f}% of the slide",
        )
    ax.axhline(setpoint_N, color="k", ls="--", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("load cell (N)")
    ax.legend(fontsize=7, loc="upper left")
    return off


def plot_friction_fit(ax, segments, fit, title: str = ""):
    """Fig. 8(a)-(c): friction against normal force per sliding direction, with the fit's lines ``f_n u^T M u``.

    ``segments``: rows of :func:`fracgrasp.sliding_table` of one material (one point per
    slide segment); ``fit``: its :class:`fracgrasp.friction.identification.FrictionFit`.
    Draws, per direction in increasing order, the points and then the line.  Returns ``ax``.
    """
    fn_line = np.linspace(0, segments.normal_N.max() * 1.1, 50)
    for k, (deg, grp) in enumerate(segments.groupby("direction_deg")):
        ax.plot(grp.normal_N, grp.tangential_N, "o", color=f"C{k}", label=f"{deg:g}°")
        ax.plot(fn_line, fit.predict(np.radians(deg), fn_line), "-", color=f"C{k}", lw=1)
    ax.set_xlabel("normal force $f_n$ (N)")
    ax.set_ylabel("friction force $\\|f_t\\|$ (N)")
    ax.set_title(title, fontsize=10)
    ax.legend(title="direction", fontsize=8)
    return ax


def plot_friction_validation(ax, fit, measured: Sequence, title: str = ""):
    """Fig. 8(d)-(f): held-out segments against the fit's prediction and its prediction interval.

    ``measured``: one :func:`fracgrasp.sliding_table` selection per sliding direction (each
    one direction).  Per selection: the shaded prediction interval, the predicted line and
    the measured points, labelled "(seen direction)" when the fit was identified at that
    direction (:func:`fracgrasp.validate_friction_table`).  Returns ``ax``.
    """
    for k, sel in enumerate(measured):
        v = validate_friction_table(fit, sel)
        deg = sel.direction_deg.iloc[0]
        fn_line = np.linspace(0, sel.normal_N.max() * 1.1, 50)
        lo, hi = fit.prediction_interval(np.radians(deg), fn_line)
        ax.fill_between(fn_line, lo, hi, color=f"C{k}", alpha=0.15)
        ax.plot(
            fn_line,
            fit.predict(np.radians(deg), fn_line),
            "-",
            color=f"C{k}",
            lw=1,
            label=f"{deg:g}° predicted",
        )
        seen = "" if v.unseen.all() else " (seen direction)"
        ax.plot(
            sel.normal_N, sel.tangential_N, "o", color=f"C{k}", label=f"{deg:g}° measured{seen}"
        )
    ax.set_xlabel("normal force $f_n$ (N)")
    ax.set_ylabel("friction force $\\|f_t\\|$ (N)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7)
    return ax


# --- friction cones and their pyramids (Fig. 8(g)-(i), notebook 03) -------------------------

__all__ += [
    "plot_friction_cone",
    "plot_friction_polar",
    "plot_pyramid_overclaim",
    "plot_overclaim_vs_sides",
]


def _mean_mu(friction) -> float:
    """The isotropic comparison of notebook 03: (mu_xx + mu_yy) / 2, the mean of u^T M u over directions."""
    return 0.5 * (friction.mxx + friction.myy)


def plot_friction_cone(friction, n_sides: int, title: str = "", n_ring: int = 241):
    """Fig. 8(g)-(i): the cone ``||f_t|| <= mu(u) f_n`` of eq. (10) for ``f_n`` in [0, 1] N, its pyramid (eq. 11).

    The surface is the cone; black lines are the paper's ``n_sides`` generators
    ``[mu(phi_k) cos phi_k, mu(phi_k) sin phi_k, 1]`` and the polygon through their tips;
    the dashed circle at ``f_n = 1`` is the isotropic cone with the mean friction
    ``(mu_xx + mu_yy) / 2``.

    Parameters
    ----------
    friction : fracgrasp.AnisotropicFriction
    n_sides : int
        Sides of the paper's pyramid (15 in §V.B.2).

    Returns
    -------
    matplotlib.figure.Figure
        One 3-D axes: the surface (its only collection), one line per generator, then the
        pyramid's polygon, then the isotropic circle.
    """
    import matplotlib.pyplot as plt

    ring = np.linspace(0, 2 * np.pi, n_ring)
    fig = plt.figure(figsize=(4.6, 4.2))
    ax = fig.add_subplot(projection="3d")
    P, FN = np.meshgrid(ring, np.linspace(0, 1, 12))
    R = friction.mu(P) * FN
    ax.plot_surface(R * np.cos(P), R * np.sin(P), FN, color="C1", alpha=0.35, linewidth=0)
    gens = friction.pyramid(n_sides)
    for g in gens:
        ax.plot([0, g[0]], [0, g[1]], [0, 1], color="k", lw=0.6)
    loop = np.vstack([gens, gens[:1]])
    ax.plot(*loop.T, color="k", lw=1, label=f"paper {n_sides}-sided pyramid")
    mu_bar = _mean_mu(friction)
    ax.plot(
        mu_bar * np.cos(ring),
        mu_bar * np.sin(ring),
        np.ones_like(ring),
        "--",
        color="C0",
        label=f"isotropic, mu = {mu_bar:.3f}",
    )
    ax.set_xlabel("$f_{t,x}$")
    ax.set_ylabel("$f_{t,y}$")
    ax.set_zlabel("$f_n$")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def plot_friction_polar(ax, friction, n_sides: int, title: str | None = None, n_ring: int = 241):
    """``mu(u) = u^T M u`` (eq. 10) at unit normal force, in polar axes, with both ``n_sides``-sided pyramids.

    Lines, in order: the curve, the paper's pyramid (generators on the curve), the
    conservative one (shrunk so that it never leaves the curve), the isotropic circle
    of the mean friction.  ``ax`` must be polar (``subplot_kw={"projection": "polar"}``);
    the title defaults to the anisotropy ratio.  Returns ``ax``.
    """
    ring = np.linspace(0, 2 * np.pi, n_ring)
    ax.plot(ring, friction.mu(ring), color="C1", lw=2, label="$u^T M u$")
    for kind, style in (("paper", "k-"), ("conservative", "C2--")):
        pyr = friction.friction_pyramid(n_sides, conservative=(kind == "conservative"))
        g = np.vstack([pyr.generators, pyr.generators[:1]])
        ax.plot(
            np.arctan2(g[:, 1], g[:, 0]),
            np.hypot(g[:, 0], g[:, 1]),
            style,
            lw=1,
            label=f"{kind} pyramid",
        )
    ax.plot(ring, np.full_like(ring, _mean_mu(friction)), ":", color="C0", label="isotropic")
    if title is None:
        title = f"mu_max/mu_min = {friction.anisotropy_ratio:.3f}"
    ax.set_title(title, fontsize=9)
    ax.set_rlim(0, 0.36)
    ax.set_rticks([0.1, 0.2, 0.3])
    ax.tick_params(labelsize=7)
    return ax


def plot_pyramid_overclaim(ax, friction, n_sides: int, directions_rad, title: str = ""):
    """Pyramid reach / ``u^T M u`` - 1 (%) per sliding direction, both pyramids (:func:`fracgrasp.pyramid_overclaim`).

    Lines, in order: the paper's pyramid, the conservative one, the limit for
    ``n_s -> inf`` (the convex hull of the curve, ``convexity().hull_overclaim``),
    zero, then a faint vertical line at each generator's direction.  Above 0 the
    pyramid grants friction that eq. (10) does not.  Returns ``ax``.
    """
    deg = np.degrees(directions_rad)
    for conservative, colour, label in (
        (False, "k", f"paper {n_sides}-sided pyramid"),
        (True, "C2", "conservative pyramid"),
    ):
        over = pyramid_overclaim(friction, n_sides, directions_rad, conservative=conservative)
        ax.plot(deg, 100 * (over - 1), color=colour, label=label)
    hull = friction.convexity().hull_overclaim
    ax.axhline(100 * (hull - 1), color="C3", ls=":", label="limit n_s -> inf (hull of the curve)")
    ax.axhline(0, color="0.5", lw=0.5)
    for k in range(n_sides):
        ax.axvline(360 * k / n_sides, color="0.85", lw=0.5)
    ax.set_xlabel("sliding direction (deg)")
    ax.set_ylabel("pyramid reach / $u^T M u$ - 1 (%)")
    ax.set_xlim(0, 360)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    return ax


def plot_overclaim_vs_sides(ax, friction, n_sides, mark: int | None = None, title: str = ""):
    """The worst over-claim of the paper's pyramid (%) against its number of sides, with the hull's limit.

    Lines, in order: ``100 (paper_overclaim - 1)`` for each of ``n_sides``, the
    limit of the convex hull of ``u^T M u``, and (``mark``) a vertical line at one
    ``n_s`` (the paper's 15).  Returns the worst over-claims (%) drawn, one per
    entry of ``n_sides``, for the caller's numbers.
    """
    ns = np.asarray(n_sides, dtype=int)
    worst = np.array([100 * (friction.friction_pyramid(int(n)).paper_overclaim - 1) for n in ns])
    ax.plot(ns, worst, "o-", ms=3)
    ax.axhline(100 * (friction.convexity().hull_overclaim - 1), color="C3", ls=":")
    if mark is not None:
        ax.axvline(mark, color="0.6", lw=0.8)
    ax.set_xlabel("pyramid sides $n_s$")
    ax.set_ylabel("worst over-claim (%)")
    ax.set_title(title, fontsize=10)
    return worst


# --- grasp wrench spaces (Fig. 8(j)-(l), notebook 04) ----------------------------------------

__all__ += ["plot_gws_forces", "plot_pyramid_errors"]


def plot_gws_forces(ax, gws, outline=None, title: str = ""):
    """A GWS projected on the force space (f_x, f_y, f_z), as the shaded hull of its vertices.

    Parameters
    ----------
    ax : matplotlib 3-D Axes (``projection="3d"``)
    gws : fracgrasp.WrenchSpace
        Computed with ``components="force"`` (three-dimensional vertices), N.
    outline : fracgrasp.WrenchSpace, optional
        Another such space drawn as a wireframe over it (e.g. the paper's pyramid).
    """
    from scipy.spatial import ConvexHull

    v = gws.vertices
    hull = ConvexHull(v)
    ax.plot_trisurf(
        v[:, 0],
        v[:, 1],
        v[:, 2],
        triangles=hull.simplices,
        color="tab:orange",
        alpha=0.6,
        lw=0.2,
        edgecolor="k",
    )
    if outline is not None:
        pv = outline.vertices
        for s in ConvexHull(pv).simplices:
            ax.plot(*pv[np.r_[s, s[0]]].T, color="tab:blue", lw=0.3)
    ax.set_xlabel("$f_x$ (closing) / N")
    ax.set_ylabel("$f_y$ / N")
    ax.set_zlabel("$f_z$ (pad x axis) / N")
    ax.set_title(title)
    return ax


def plot_pyramid_errors(ax, n_sides, worst, median, mark: int | None = None):
    """Relative loss of the maximal wrench of an n_s-sided pyramid against the exact cone, log-log.

    Draws the worst and median loss over task directions against the
    single-contact bound ``1 - cos(pi / n_s)``; ``mark`` draws a vertical line
    at one n_s (the paper's 15).
    """
    ns = np.asarray(n_sides)
    ax.loglog(ns, worst, "o-", label="worst over directions")
    ax.loglog(ns, median, "s-", label="median")
    ax.loglog(ns, 1 - np.cos(np.pi / ns), "k--", label=r"$1-\cos(\pi/n_s)$")
    if mark is not None:
        ax.axvline(mark, color="grey", lw=0.8)
    ax.set_xlabel("pyramid sides $n_s$")
    ax.set_ylabel("relative error of $w^*$ (LP vs SOCP)")
    ax.legend()
    return ax


# --- an independent physics engine (notebook 09) ---------------------------------------------

__all__ += ["plot_physics_agreement", "plot_soft_finger_maps", "plot_mujoco_failure"]


def plot_physics_agreement(ax, study, contact_models: Mapping[str, Any] | None = None):
    """MuJoCo's load at slip against the predicted maximal wrench (exact cones, SOCP), log-log.

    Parameters
    ----------
    ax : matplotlib Axes
    study : pandas.DataFrame
        :func:`fracgrasp.physics.agreement.agreement_study`; its ``ok`` cases are drawn, one
        marker per ``direction`` kind (force, torque, mixed), in that order.
    contact_models : dict model -> DataFrame, optional
        :func:`fracgrasp.physics.agreement.contact_model_study` tables (``'soft'``,
        ``'ellipse'``), drawn after the point contacts.

    The last line is the diagonal ``simulated = predicted`` over the study's SOCP range.
    Returns ``ax``.
    """
    ok = study[study.status == "ok"]
    for kind, marker in (("force", "o"), ("torque", "s"), ("mixed", "^")):
        sel = ok[ok.direction == kind]
        ax.loglog(sel.socp, sel.simulated, marker, ms=4, label=f"point contacts, {kind}")
    markers = {"soft": ("x", 4), "ellipse": ("+", 3)}
    for model, df in (contact_models or {}).items():
        marker, condim = markers.get(model, (".", 3))
        ax.loglog(df.socp, df.simulated, marker, label=f"{model} (condim {condim})")
    lim = [study.socp.min() * 0.5, study.socp.max() * 2]
    ax.plot(lim, lim, "k-", lw=0.5)
    ax.set_xlabel("predicted ||w*|| (exact cones, SOCP)")
    ax.set_ylabel("MuJoCo: load at slip")
    ax.legend(fontsize=7)
    return ax


def plot_soft_finger_maps(maps: Mapping[str, Any], torsion_m: float, task: str = "w_y"):
    """Point contacts against soft fingers over each object's Q map (eq. 14), one row per object.

    ``maps``: :func:`fracgrasp.physics.agreement.soft_finger_maps` (name -> ``{"point": QualityMap,
    "soft": QualityMap}``), ``torsion_m`` its soft-finger coefficient gamma (m).  Per row: the
    best ratio over roll for ``task`` per (site, azimuth) with point contacts, then with soft
    fingers (one logarithmic colour scale per row, NaN where the ratio is 0), and every
    candidate's soft ratio against its point ratio with the diagonal.

    Returns
    -------
    matplotlib.figure.Figure
        ``len(maps)`` x 3 panels, row-major, then one colour bar per row.
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    from matplotlib.ticker import NullFormatter

    fig, axes = plt.subplots(len(maps), 3, figsize=(11, 3 * len(maps)), squeeze=False)
    for row, (name, pair) in zip(axes, maps.items(), strict=True):
        t = pair["point"].task_names.index(task)
        pt, sf = (pair[k].ratios[..., t] for k in ("point", "soft"))
        top = [m.max(axis=2) for m in (pt, sf)]  # best roll per (site, azimuth)
        norm = LogNorm(max(min(m[m > 0].min() for m in top), 1e-3 * sf.max()), sf.max())
        kinds = ("point contacts", f"soft, gamma = {1e3 * torsion_m:g} mm")
        images = []
        for ax, m, kind in zip(row[:2], top, kinds, strict=True):
            images.append(
                ax.imshow(
                    np.where(m > 0, m, np.nan).T,
                    origin="lower",
                    aspect="auto",
                    norm=norm,
                    cmap="viridis",
                )
            )
            ax.set(title=f"{name}: {kind}", xlabel="site (from O)", ylabel="azimuth index")
        fig.colorbar(images[-1], ax=row[1], label="||w*|| / ||w_y|| (best roll)")
        ok = pt > 0
        row[2].loglog(pt[ok], sf[ok], ".", ms=3)
        row[2].plot([pt[ok].min(), pt.max()], [pt[ok].min(), pt.max()], "k-", lw=0.5)
        row[2].set(title=f"{name}: every candidate", xlabel="point contacts", ylabel="soft fingers")
        for axis in (row[2].xaxis, row[2].yaxis):
            axis.set_minor_formatter(NullFormatter())
    fig.tight_layout()
    return fig


def plot_mujoco_failure(quasi_static: FailureLog, mujoco: FailureLog):
    """A failure motion in MuJoCo beside notebook 06's quasi-static trace (Fig. 10(b) style).

    Left: the moment about the motion axis at O (recomputed from the logged contact
    forces, :meth:`FailureLog.moment_about_axis`) against the hand's rotation, the
    quasi-static trace first.  Right: the MuJoCo run's normal and friction (b) force of
    each finger over time.  Returns the figure.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))
    for log, label in (
        (quasi_static, "notebook 06 (quasi-static, ply model)"),
        (mujoco, "MuJoCo (eq. 7 spring, criterion)"),
    ):
        axes[0].plot(np.degrees(log.data.angle_rad), log.moment_about_axis(), label=label)
    axes[0].set_xlabel("hand rotation about O (deg)")
    axes[0].set_ylabel("moment about the motion axis (N m)")
    axes[0].legend(fontsize=7)
    d = mujoco.data
    for i in range(1, mujoco.n_contacts + 1):
        axes[1].plot(d.time_s, d[f"contact{i}_fn_N"], label=f"finger {i} normal")
        axes[1].plot(d.time_s, d[f"contact{i}_fb_N"], "--", label=f"finger {i} friction (b)")
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("contact force (N)")
    axes[1].legend(fontsize=7)
    return fig


# --- crop reports and sweeps -----------------------------------------------------------------
# The crop report (notebooks/07) and the explorer (notebooks/08) draw a
# fracgrasp.harvest.plan.HarvestPlan with these; a sweep's summary plot is plot_sweep.

__all__ += [
    "plot_failure_envelope",
    "plot_joint_envelope",
    "plot_friction",
    "plot_q_map",
    "plot_q_maps",
    "plot_gws",
    "plot_plan_overview",
    "plot_scene_filter",
    "plot_p_success",
    "plot_sweep",
]


def plot_failure_envelope(ax, plan_or_params, task=None, n: int = 181):
    """The failure boundary in the (M_b, M_t) plane, the Δ/Θ box and the optimum of eq. (9).

    ``plan_or_params``: a :class:`fracgrasp.harvest.plan.HarvestPlan`, or
    :class:`fracgrasp.crop.parameters.CropParameters` with ``task``
    (:class:`fracgrasp.crop.models.TaskResult`, default computed).  The boundary is the row's
    ``failure_model``'s: the uniform beam's (virtual cylinder, §III), or on an ``abscission``
    row the joint's (:func:`plot_joint_envelope`; ``task`` is then not used).  The legend names
    the model.  Returns ``ax``.
    """

    p = plan_or_params.params if isinstance(plan_or_params, HarvestPlan) else plan_or_params
    if p.failure_model == "abscission":
        return plot_joint_envelope(ax, p, n)
    task = (
        task
        if task is not None
        else (plan_or_params.task if isinstance(plan_or_params, HarvestPlan) else failure_task(p))
    )
    w = task.failure
    mb, mt = failure_boundary(p.material(), p.section(), np.linspace(0.0, math.pi / 2, n))
    ax.plot(mb, mt, "k-", lw=2, label="failure boundary (virtual cylinder)")
    top = max(float(np.max(mb)), float(np.max(mt)))
    bx, by = _motion_box_patch(ax, w.M_b_max, w.M_t_max, top)
    if w.feasible:
        ax.plot([w.M_b], [w.M_t], "o", color="tab:red", ms=9, label=f"eq. (9) optimum ({w.mode})")
    else:
        t = task.task
        ax.plot([t.M_b], [t.M_t], "v", color="tab:orange", ms=9, label="optimum after relaxation")
    _envelope_axes(ax, top, bx, by, w.M_b_max, w.M_t_max)
    return ax


def _motion_box_patch(ax, B: float, T: float, top: float) -> tuple[float, float]:
    """The Δ/Θ box ``M_b <= B``, ``M_t <= T`` shaded (clipped at 1.5 x ``top``); its corner."""
    bx = min(B, 1.5 * top)
    by = min(T, 1.5 * top)
    ax.fill_between([0, bx], 0, by, color="tab:green", alpha=0.12, label="allowed by Δ and Θ")
    ax.plot([0, bx, bx], [by, by, 0], color="tab:green", lw=1)
    return bx, by


def _envelope_axes(ax, top: float, bx: float, by: float, B: float, T: float) -> None:
    ax.set_xlim(0, 1.15 * max(top, bx if B < 1.5 * top else 0))
    ax.set_ylim(0, 1.15 * max(top, by if T < 1.5 * top else 0))
    ax.set_xlabel("bending moment M_b (N m)")
    ax.set_ylabel("twisting moment M_t (N m)")
    ax.legend(fontsize=8, loc="upper right")


def plot_joint_envelope(ax, p, n: int = 181):
    """An abscission row's failure boundary without a pull, the Δ/Θ box and the joint's eq. (9).

    The joint of :mod:`fracgrasp.mechanics.abscission` fails at F = 0 on the quarter ellipse
    ``(M_b / M_b0)^2 + (M_t / M_t0)^2 = 1`` (``M_b0 = σ_t π a^3 / 4``, ``M_t0 = τ_s π a^3 / 2``),
    drawn solid; the uniform beam of the same row (virtual cylinder, §III), which this row does
    not fail by, dotted for comparison.  The box is the moments Δ and Θ allow through the stem's
    stiffness (eq. 7-8) and the point the joint's eq. (9), ``bend_and_twist`` of
    :func:`fracgrasp.crop.detachment.strategy_loads` (the least hand force, the loads the plan
    scores); when no bend and twist fits, the joint's pure bend and twist, beyond the box.
    ``p``: :class:`fracgrasp.crop.parameters.CropParameters`.  Returns ``ax``.
    """
    w = strategy_loads(p)["bend_and_twist"]
    B0, T0 = w.pure_bending_moment, w.pure_torsion_moment
    psi = np.linspace(0.0, math.pi / 2, n)
    ax.plot(
        B0 * np.cos(psi),
        T0 * np.sin(psi),
        "k-",
        lw=2,
        label="failure boundary: abscission joint (σ_t, τ_s, a)",
    )
    mb, mt = failure_boundary(p.material(), p.section(), psi)
    ax.plot(mb, mt, ls=":", color="0.5", lw=1.2, label="uniform beam (not this row's model)")
    top = max(B0, T0)
    bx, by = _motion_box_patch(ax, w.M_b_max, w.M_t_max, top)
    if w.feasible:
        ax.plot(
            [w.M_b], [w.M_t], "o", color="tab:red", ms=9, label=f"eq. (9) on the joint ({w.mode})"
        )
    else:
        ax.plot(
            [B0, 0.0],
            [0.0, T0],
            "v",
            color="tab:orange",
            ms=9,
            label="pure bend and twist (beyond Δ, Θ)",
        )
    _envelope_axes(ax, top, bx, by, w.M_b_max, w.M_t_max)
    return ax


def plot_friction(ax, plan, n_sides: int | None = None):
    """Polar plot (in Cartesian axes) of μ(φ) = uᵀMu with the pyramid the grasp uses."""

    f = plan.friction.model
    phi = np.linspace(0, 2 * np.pi, 361)
    r = f.mu(phi)
    ax.plot(r * np.cos(phi), r * np.sin(phi), "k-", label="μ(φ) = uᵀMu, eq. (10)")
    n_sides = n_sides or plan.params.n_sides
    for conservative, style in ((False, "--"), (True, "-")):
        if conservative is False and plan.friction.convexity.convex:
            continue
        pyr = friction_pyramid(f, n_sides, conservative=conservative)
        g = np.asarray(pyr.generators)
        g = np.vstack([g, g[:1]])
        kind = "conservative" if conservative else "paper's"
        ax.plot(g[:, 0], g[:, 1], style, marker=".", label=f"{kind} {n_sides}-sided pyramid")
    if plan.friction.samples is not None:
        d, mu = plan.friction.samples
        # the model is symmetric under u -> -u: show each measured point on both sides
        for sign in (1.0, -1.0):
            ax.plot(
                sign * mu * np.cos(d),
                sign * mu * np.sin(d),
                "o",
                color="tab:red",
                ms=5,
                label="rig-log slides (unscaled)" if sign > 0 else None,
            )
    ax.set_aspect("equal")
    ax.axhline(0, color="0.8", lw=0.5)
    ax.axvline(0, color="0.8", lw=0.5)
    ax.set_xlabel("tangential / normal force along x")
    ax.set_ylabel("along y")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2)
    return ax


def _site_labels(q_map) -> list[str]:
    out = []
    for site in q_map.sites:
        if site.part == "body":
            out.append(f"body {math.degrees(site.parameter):.0f}°")
        else:
            out.append(f"{site.part} {site.parameter * 1e3:.1f} mm")
    return out


SITE_TICK_FONT_PT = 7.0
"""Font size of a Q map's site labels, pt."""


def _site_ticks(ax, labels: Sequence[str]) -> None:
    """Site labels under a Q map's columns, upright-rotated and thinned so that none overlap.

    Each label is turned 90 deg, so it takes one line height of the axis' width; every
    ``k``-th site is labelled, ``k`` the least that leaves 1.5 line heights per label on the
    axes as they stand (``tight_layout`` only widens them).
    """
    fig = ax.figure
    width_pt = ax.get_position().width * fig.get_figwidth() * 72.0
    per_label = 1.5 * 1.2 * SITE_TICK_FONT_PT
    n = len(labels)
    step = max(1, math.ceil(n * per_label / max(width_pt, 1.0)))
    shown = list(range(0, n, step))
    ax.set_xticks(shown, [labels[i] for i in shown], rotation=90, fontsize=SITE_TICK_FONT_PT)
    if step > 1:
        ax.set_xticks(range(n), minor=True)  # every site still has its tick


def plot_q_maps(plan, ncols: int = 3):
    """Section 3 of a crop report: :func:`plot_q_map` of every strategy of the plan's Q map.

    At most ``ncols`` panels a row (5.5 x 4.2 in each), so a plan that scores many
    strategies stays as wide as three.  Returns the figure.
    """
    import matplotlib.pyplot as plt

    names = list(plan.q_map.task_names) if plan.q_map is not None else [None]
    cols = max(1, min(ncols, len(names)))
    rows = math.ceil(len(names) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 4.2 * rows), squeeze=False)
    for ax, name in zip(axes.flat, names, strict=False):
        plot_q_map(ax, plan, strategy=name)
    for ax in list(axes.flat)[len(names) :]:
        ax.set_axis_off()
    fig.tight_layout()
    return fig


def plot_q_map(ax, plan, strategy: str | None = None):
    """Fig. 9 style: the ratio ||w*|| / ||w_y|| of a strategy (default: the recommended one) over
    grasp site and gripper roll (best azimuth), with the Q = 1 contour and the recommendation marked."""
    if plan.q_map is None:
        ax.text(
            0.5,
            0.5,
            "Q map not available:\n" + plan.unavailable.get("q_map", ""),
            ha="center",
            va="center",
            wrap=True,
            transform=ax.transAxes,
        )
        ax.set_axis_off()
        return ax
    qm = plan.q_map
    rec = plan.recommendation
    strategy = strategy or rec.strategy
    t = qm.task_names.index(strategy)
    ratio = np.nanmax(qm.ratios[..., t], axis=1)  # (site, roll): best azimuth
    rolls = np.degrees(qm.rolls_rad)
    step = (
        rolls[1] - rolls[0] if len(rolls) > 1 else 1.0
    )  # each roll's cell spans [roll, roll + step)
    img = ax.imshow(
        ratio.T,
        origin="lower",
        aspect="auto",
        cmap="jet",
        extent=(-0.5, len(qm.sites) - 0.5, rolls[0], rolls[-1] + step),
    )
    ax.figure.colorbar(img, ax=ax, label=f"{strategy}: ||w*|| / ||w_y||")
    if np.nanmax(ratio) > 1 > np.nanmin(ratio):
        ax.contour(
            np.arange(len(qm.sites)),
            rolls + step / 2,
            ratio.T,
            levels=[1.0],
            colors="w",
            linewidths=1.5,
        )
    if strategy == rec.strategy:
        ax.plot([rec.index[0]], [math.degrees(rec.roll_rad) + step / 2], "w*", ms=16, mec="k")
    _site_ticks(ax, _site_labels(qm))
    ax.set_ylabel("gripper roll (deg)")
    ax.set_title(f"Q map ({strategy}); white line: Q = 1", fontsize=10)
    return ax


def plot_plan_overview(plan):
    """A crop's plan at a glance (the explorer, notebook 08): its failure envelope and its Q map.

    Left :func:`plot_failure_envelope`, right :func:`plot_q_map` of the recommended strategy;
    the title says whether eq. (9) is feasible (else the relaxation) and the strategy with its
    Q.  Returns the figure.
    """
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8))
    plot_failure_envelope(ax1, plan)
    ax1.set_title("failure envelope (eq. 9)")
    plot_q_map(ax2, plan)
    res = plan.results()
    fig.suptitle(
        f"{plan.params.crop_name}: "
        + ("task feasible" if plan.task.feasible else "infeasible: " + plan.task.relaxation)
        + (f"; {plan.strategy}, Q = {res['Q']:.3g}" if res["Q"] is not None else ""),
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def plot_scene_filter(qmap, candidate_filter, task: int = 0):
    """A Q map of a plant scene before and after its collision and reach filters (notebook 10).

    Each panel shows, over (site, azimuth), the best ratio ``||w*|| / ||w_y||`` over the
    gripper rolls of task ``task`` (eq. 14 with ``n_t = 1``): left every candidate, right
    only those :class:`fracgrasp.scene.collisions.CandidateFilter` keeps for that task (NaN
    where none of a cell's rolls survives).  Both panels share one colour scale.

    Returns
    -------
    matplotlib.figure.Figure
        Axes 0 and 1 hold the two images (``get_array()``: the arrays drawn), axis 2 the colour bar.
    """
    import matplotlib.pyplot as plt

    ratios = qmap.ratios[..., task]
    before = np.nanmax(ratios, axis=2)
    after = np.max(np.where(candidate_filter.ok[..., task], ratios, -np.inf), axis=2)
    after[~np.isfinite(after)] = np.nan
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    vmax = np.nanmax(before)
    az_deg = [f"{a:.0f}" for a in np.degrees(qmap.azimuths_rad)]
    images = []
    for ax, m, title in (
        (axes[0], before, "before the filters"),
        (axes[1], after, "after collision + reach"),
    ):
        images.append(
            ax.imshow(m, aspect="auto", origin="lower", vmin=0, vmax=vmax, cmap="viridis")
        )
        ax.set_title(f"{title}: {np.isfinite(m).sum()}/{m.size} cells", fontsize=10)
        ax.set_xticks(range(len(az_deg)), az_deg)
        ax.set_xlabel("azimuth (deg)")
    labels = [
        f"stem {s.parameter * 1e3:.1f} mm"
        if s.part == "stem"
        else f"body {math.degrees(s.parameter):.0f} deg"
        for s in qmap.sites
    ]
    axes[0].set_yticks(range(len(qmap.sites)), labels, fontsize=7)
    fig.colorbar(images[-1], ax=axes, label=f"best ratio over rolls, task {qmap.task_names[task]}")
    return fig


def plot_p_success(
    ax, robust, chosen: Mapping[str, tuple[int, int]], squeeze_N=None, target: float = 0.95, n=41
):
    """P(success) against the squeeze per finger for chosen candidates of a scene's robust map (notebook 10).

    Parameters
    ----------
    ax : matplotlib Axes
    robust : fracgrasp.scene.uncertainty.RobustMap
        Its ``p_success(squeeze)`` (Monte Carlo share of successes, per candidate row and task)
        is read at ``n`` squeezes from 0 to the largest allowed (``squeeze_range[1]``), N.
    chosen : dict label -> (candidate row of ``robust.candidates``, task index)
    squeeze_N : float, optional
        The working squeeze, a dotted vertical line.
    target : float
        A dashed horizontal line at this probability.

    Returns
    -------
    dict label -> ndarray
        The curves drawn (one P per squeeze), for the caller's checks.
    """
    squeezes = np.linspace(0.0, robust.squeeze_range[1], n)
    p = np.array([robust.p_success(s)[0] for s in squeezes])  # (squeeze, candidate, task)
    curves = {label: p[:, c, t] for label, (c, t) in chosen.items()}
    for label, pc in curves.items():
        ax.plot(squeezes, pc, label=label)
    ax.axhline(target, color="grey", lw=0.8, ls="--")
    if squeeze_N is not None:
        ax.axvline(squeeze_N, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("squeeze per finger (N)")
    ax.set_ylabel("P(success)")
    ax.legend()
    return curves


def plot_gws(ax, plan):
    """The moment part of the recommended grasp's GWS (§IV.B, L∞, per-finger limit), cut by the
    (M_x, M_z) = (bend, twist) plane, with the failure wrenches of every strategy."""
    if plan.gws is None:
        ax.text(0.5, 0.5, "GWS not available", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        return ax

    gws = plan.gws
    angles = np.linspace(0, 2 * np.pi, 241)
    dirs = np.zeros((angles.size, 3))
    dirs[:, 0], dirs[:, 2] = np.cos(angles), np.sin(angles)
    reach = gws.reach(dirs)
    ax.fill(
        reach * np.cos(angles),
        reach * np.sin(angles),
        color="tab:blue",
        alpha=0.25,
        label=f"GWS at {finger_force_limit(plan.params):.3g} N per finger",
    )
    for name, w in strategy_tasks(plan.task).items():
        ax.plot(
            [w[3]],
            [w[5]],
            "o" if name == plan.strategy else "s",
            ms=8,
            label=f"failure wrench: {name}",
        )
    ax.axhline(0, color="0.7", lw=0.5)
    ax.axvline(0, color="0.7", lw=0.5)
    ax.set_xlabel("M_x, bending (N m)")
    ax.set_ylabel("M_z, twisting (N m)")
    ax.legend(fontsize=8, loc="upper right")
    return ax


def plot_sweep(results, grid: Mapping[str, Sequence[object]], path: str | Path) -> Path:
    """Summary plot of a sweep (:func:`fracgrasp.reports.sweeps.run_sweep`), saved to ``path``.

    Q (eq. 14) against the first grid parameter, one line per combination of
    the others, markers by recommended strategy (twist, bend, failed run or
    infeasible task); ``results`` are :class:`fracgrasp.reports.index.JobResult`.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    keys = list(grid)
    xs = list(grid[keys[0]])
    numeric = all(isinstance(x, (int, float)) for x in xs)
    fig, ax = plt.subplots(figsize=(9.0, 4.5))
    by_label = {tuple(r.label.get(k) for k in keys): r for r in results}
    for combo in itertools.product(*(grid[k] for k in keys[1:])):
        line_x: list[Any] = []
        line_q: list[float] = []
        for i, x in enumerate(xs):
            r = by_label.get((x, *combo))
            xv = x if numeric else i
            q = _sweep_point(ax, r, xv) if r is not None else None
            if q is not None:
                line_x.append(xv)
                line_q.append(q)
        label = ", ".join(f"{k}={v}" for k, v in zip(keys[1:], combo, strict=True)) or None
        ax.plot(line_x, line_q, "-", alpha=0.6, label=label)
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.text(ax.get_xlim()[0], 1.0, " Q = 1", va="bottom", fontsize=8)
    if not numeric:
        ax.set_xticks(range(len(xs)), [str(x) for x in xs])
    ax.set_xlabel(keys[0])
    ax.set_ylabel("Q of the recommended grasp (eq. 14)")
    legend = _sweep_legend(ax, bool(keys[1:]))
    name = results[0].name.split("__")[0] if results else ""
    ax.set_title(f"Sweep of {name}: how the recommendation changes")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight", bbox_extra_artists=(legend,))
    plt.close(fig)
    return path


_SWEEP_MARKERS = {
    "twist": ("o", "tab:red", "twist"),
    "bend": ("s", "tab:blue", "bend"),
    "bend+twist": ("D", "tab:purple", "bend+twist (eq. 9 optimum)"),
    "infeasible": ("v", "tab:orange", "task infeasible (relaxed)"),
    "failed": ("x", "k", "run failed"),
}
"""Marker, colour and legend text of each outcome of a sweep point."""


def _sweep_point(ax, r, xv) -> float | None:
    """Draw one sweep point's marker; its Q, or None when the run failed (drawn at 0)."""
    res = r.summary.get("results") or {}
    q = res.get("Q") if r.status == "ok" else None
    if q is None:
        m, c, _ = _SWEEP_MARKERS["failed"]
        ax.plot([xv], [0.0], m, color=c, ms=9)
        return None
    outcome = "infeasible" if res.get("task_feasible") is False else res.get("strategy") or ""
    m, c, _ = _SWEEP_MARKERS.get(outcome, ("P", "tab:gray", ""))
    ax.plot([xv], [q], m, color=c, ms=8, zorder=3)
    return q


def _sweep_legend(ax, with_lines: bool):
    """The strategy legend right of the axes (and the lines' legend under it)."""
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], marker=m, color=c, ls="", label=text)
        for m, c, text in _SWEEP_MARKERS.values()
    ]
    legend = ax.legend(
        handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, title="strategy"
    )
    if with_lines:
        ax.add_artist(legend)
        ax.legend(loc="lower left", bbox_to_anchor=(1.01, 0.0), fontsize=8)
    return legend
