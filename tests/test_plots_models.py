"""The failure-envelope figure of a crop report draws the row's failure model (issue 18)."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from fracgrasp.crop import table as crops  # noqa: E402
from fracgrasp.crop.detachment import strategy_loads  # noqa: E402
from fracgrasp.crop.models import failure_task  # noqa: E402
from fracgrasp.mechanics.failure import failure_boundary  # noqa: E402
from fracgrasp.reports import plots  # noqa: E402

ROWS = {rec.name: rec for rec in crops.read_crop_table()}


def _lines(ax):
    return {ln.get_label(): ln for ln in ax.get_lines()}


@pytest.mark.parametrize("name", ["apple", "cherry"])
def test_an_abscission_row_draws_the_joints_envelope_and_its_eq9(name):
    p = ROWS[name].validate()
    assert p.failure_model == "abscission"
    fig, ax = plt.subplots()
    plots.plot_failure_envelope(ax, p)
    lines = _lines(ax)
    joint = next(ln for label, ln in lines.items() if "abscission joint" in label)
    mb, mt = joint.get_xdata(), joint.get_ydata()
    a, s_t, t_s = p.abscission_radius, p.abscission_tensile_strength, p.abscission_shear_strength
    B0, T0 = s_t * math.pi * a**3 / 4, t_s * math.pi * a**3 / 2  # the joint's closed forms
    assert np.allclose((mb / B0) ** 2 + (mt / T0) ** 2, 1.0, rtol=1e-12)
    assert mb.max() == pytest.approx(B0) and mt.max() == pytest.approx(T0)
    # the beam drawn for comparison, labelled as not this row's model
    beam = lines["uniform beam (not this row's model)"]
    ref_b, ref_t = failure_boundary(p.material(), p.section(), np.linspace(0, math.pi / 2, 181))
    assert np.allclose(beam.get_xdata(), ref_b) and np.allclose(beam.get_ydata(), ref_t)
    # the point is the joint's eq. (9), the loads the plan scores
    w = strategy_loads(p)["bend_and_twist"]
    assert w.feasible
    point = lines[f"eq. (9) on the joint ({w.mode})"]
    assert (point.get_xdata()[0], point.get_ydata()[0]) == (w.M_b, w.M_t)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("abscission joint" in t for t in legend)
    plt.close(fig)


def test_a_joint_that_no_bend_or_twist_fails_marks_its_pure_loads():
    p = crops.validate_parameters(
        {**ROWS["apple"].validate().raw, "max_bend_deg": 1.0, "max_twist_deg": 1.0}
    )
    w = strategy_loads(p)["bend_and_twist"]
    assert not w.feasible
    fig, ax = plt.subplots()
    plots.plot_failure_envelope(ax, p)
    pure = _lines(ax)["pure bend and twist (beyond Δ, Θ)"]
    assert list(pure.get_xdata()) == [w.pure_bending_moment, 0.0]
    assert list(pure.get_ydata()) == [0.0, w.pure_torsion_moment]
    plt.close(fig)


def test_a_uniform_row_draws_the_beam_as_before():
    p = ROWS["tomato"].validate()
    fig, ax = plt.subplots()
    plots.plot_failure_envelope(ax, p)
    lines = _lines(ax)
    assert not any("abscission" in label for label in lines)
    beam = lines["failure boundary (virtual cylinder)"]
    ref_b, ref_t = failure_boundary(p.material(), p.section(), np.linspace(0, math.pi / 2, 181))
    assert np.allclose(beam.get_xdata(), ref_b) and np.allclose(beam.get_ydata(), ref_t)
    w = failure_task(p).failure
    point = lines[f"eq. (9) optimum ({w.mode})"]
    assert (point.get_xdata()[0], point.get_ydata()[0]) == (w.M_b, w.M_t)
    top = max(ref_b.max(), ref_t.max())
    assert ax.get_xlim() == pytest.approx((0, 1.15 * max(top, min(w.M_b_max, 1.5 * top))))
    plt.close(fig)
