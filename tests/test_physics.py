"""MuJoCo against eq. (15) (issue 9): closed forms, bad input, the agreement study."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fracgrasp.grasping.conic import socp_max_wrench
from fracgrasp.grasping.grasp import Contact, Grasp, antipodal_grasp
from fracgrasp.grasping.planner import Beam
from fracgrasp.physics import agreement
from fracgrasp.physics import failure_motion as fm
from fracgrasp.physics import simulation as physics

CYLINDER = {"kind": "cylinder", "radius": 0.01, "length": 0.04}


def two_finger(mu=0.5, f=10.0, **kw):
    return antipodal_grasp(0.01, mu, max_normal_force=f, **kw)


def test_twist_of_two_fingertips_slips_at_2_mu_fn_r():
    # The case: two spheres at 10 N, mu = 0.5, radius 1 cm: 2 mu f_n r = 0.1 N m.
    res = physics.simulate_max_wrench(two_finger(), [0, 0, 0, 0, 0, 1], CYLINDER)
    assert res.status == "ok"
    assert abs(res.value / 0.1 - 1) < 1e-3
    # at slip both contacts carry their full normal force and friction mu f_n
    np.testing.assert_allclose(res.forces_local[:, 2], 10.0, rtol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(res.forces_local[:, :2], axis=1), 5.0, rtol=2e-3)


@pytest.mark.parametrize(
    "direction, closed_form",
    [
        ([0, 0, 1, 0, 0, 0], 2 * 0.5 * 10.0),  # pull along the axis: friction of both
        ([1, 0, 0, 0, 0, 0], 10.0),  # push along the closing axis: one finger's limit
        ([0, 0, 0, 0, 1, 0], 2 * 0.5 * 10.0 * 0.01),  # torque about y: friction couple
    ],
)
def test_fingertips_let_go_at_the_closed_form_load(direction, closed_form):
    res = physics.simulate_max_wrench(two_finger(), direction, CYLINDER)
    assert res.status == "ok"
    assert abs(res.value / closed_form - 1) < 1e-3


def test_moment_components_hold_the_object_at_O_and_leave_the_force_free():
    # A beam grasped 5 mm above O, bent about y: the fingers' friction couple about y is
    # 2 mu f r and the push along x adds f l; with the force free the limit is reached
    # where the exact cones give it (the SOCP of the same program).
    beam = Beam("circle", 0.003, 0.005)
    g = antipodal_grasp(0.003, 0.4, center=(0, 0, 0.005), max_normal_force=10.0)
    d = [0, 0, 0, 0, 1, 0]
    res = physics.simulate_max_wrench(g, d, beam, components="moment")
    assert res.status == "ok"
    assert abs(res.value / socp_max_wrench(g, d, components="moment") - 1) < 3e-3


def test_shape_mujoco_cannot_build_names_the_field():
    g = two_finger()
    with pytest.raises(ValueError, match=r"shape\['kind'\]"):
        physics.simulate_max_wrench(g, [0, 0, 0, 0, 0, 1], {"kind": "torus", "radius": 0.01})
    with pytest.raises(ValueError, match=r"shape\['radius'\]"):
        physics.simulate_max_wrench(g, [0, 0, 0, 0, 0, 1], {"kind": "cylinder", "radius": -1})
    with pytest.raises(ValueError, match=r"shape\['size'\]"):
        physics.simulate_max_wrench(g, [0, 0, 0, 0, 0, 1], {"kind": "box", "size": [1, 2]})
    with pytest.raises(ValueError, match="shape must be"):
        physics.simulate_max_wrench(g, [0, 0, 0, 0, 0, 1], "cylinder")


def test_grasp_without_normal_force_limit_is_refused():
    g = antipodal_grasp(0.01, 0.5)
    with pytest.raises(ValueError, match="max_normal_force"):
        physics.simulate_max_wrench(g, [0, 0, 0, 0, 0, 1], CYLINDER)


def test_direction_outside_the_span_is_refused():
    # two point contacts cannot twist about the line through them (x)
    with pytest.raises(ValueError, match="direction lies outside the span"):
        physics.simulate_max_wrench(two_finger(), [0, 0, 0, 1, 0, 0], CYLINDER)
    with pytest.raises(ValueError, match="direction must be"):
        physics.simulate_max_wrench(two_finger(), [0, 0, 1], CYLINDER)


def test_contact_off_the_surface_is_refused():
    g = antipodal_grasp(0.012, 0.5, max_normal_force=10.0)  # 2 mm outside the cylinder
    with pytest.raises(ValueError, match=r"grasp.contacts\[0\] is not on the shape's surface"):
        physics.simulate_max_wrench(g, [0, 0, 0, 0, 0, 1], CYLINDER)


def test_tips_that_slide_as_soon_as_the_squeeze_settles_give_no_number():
    # The engine compiled with mu = 0.01 simulates a grasp that claims mu = 0.5: at the ramp's first
    # load (5 % of 2 mu f_n r = 0.1 N m) the compiled friction carries 0.002 N m of the 0.005, so the
    # tips slide at the edge of their cones from the start.  That must read 'sliding_at_rest', with
    # no number and the tip named, never a slip load read off the creep.
    claimed = two_finger(mu=0.5)
    engine = physics.build_grasp_model(two_finger(mu=0.01), CYLINDER)
    res = physics.simulate_max_wrench(claimed, [0, 0, 0, 0, 0, 1], CYLINDER, model=engine)
    assert res.status == "sliding_at_rest"
    assert math.isnan(res.value) and math.isnan(res.candidate)
    assert "creeps through tip" in res.reason and "of its cone" in res.reason
    assert res.cone_usage.max() >= physics.EDGE_USAGE
    with pytest.raises(ValueError, match="value must be finite exactly when status is 'ok'"):
        physics.SimulatedWrench(
            0.1, "unsettled", "", math.nan, None, None, 0.1, np.zeros(2), "all", 1.0
        )


def test_engine_granting_a_little_more_friction_is_outside_the_bracket():
    # Compiled with mu = 0.55 for a grasp that claims 0.5: MuJoCo lets go near 2 * 0.55 * f_n r,
    # 10 % above the exact-cone SOCP of the claimed grasp; that number must not be 'ok'.
    claimed = two_finger(mu=0.5)
    engine = physics.build_grasp_model(two_finger(mu=0.55), CYLINDER)
    res = physics.simulate_max_wrench(claimed, [0, 0, 0, 0, 0, 1], CYLINDER, model=engine)
    assert res.status == "outside_bracket" and math.isnan(res.value)
    lp, socp = res.bracket
    assert socp == pytest.approx(0.1, rel=1e-6) and lp < socp
    assert res.candidate / socp == pytest.approx(1.1, rel=2e-3)
    assert "above the exact-cone SOCP" in res.reason


def test_ensemble_of_a_closed_form_agrees_and_reports_its_spread():
    run = physics.SimulationRun(ensemble=2)
    res = physics.simulate_max_wrench(two_finger(), [0, 0, 0, 0, 0, 1], CYLINDER, run=run)
    assert res.status == "ok" and abs(res.value / 0.1 - 1) < 1e-3
    assert [m[0] for m in res.ensemble] == ["ok", "ok"]
    assert 0.0 <= res.spread < 1e-4
    with pytest.raises(ValueError, match="ensemble must be a count >= 0, got -1"):
        physics.SimulationRun(ensemble=-1)


def _result(status, candidate):
    value = candidate if status == "ok" else math.nan
    return physics.SimulatedWrench(
        value, status, "" if status == "ok" else "why", 0.0, None, None, 1.0, np.zeros(2),
        "all", 1.0, candidate=candidate,
    )  # fmt: skip


@pytest.mark.parametrize(
    "members, status",
    [
        ([("ok", 1.0 + 1e-3), ("ok", 1.0 - 2e-3)], "ok"),
        ([("ok", 1.0), ("ok", 1.0 + 2 * physics.ENSEMBLE_TOL)], "unstable"),
        ([("ok", 1.0), ("unsettled", math.nan)], "unstable"),
    ],
)
def test_an_ok_needs_every_ensemble_member_to_agree(members, status):
    out = physics.combine_ensemble(_result("ok", 1.0), [_result(*m) for m in members])
    assert out.status == status
    assert len(out.ensemble) == 2
    if status == "ok":
        assert out.value == 1.0 and out.spread == pytest.approx(2e-3)
    else:
        assert math.isnan(out.value) and "changes the answer" in out.reason


def test_round_off_switch_perturbs_every_input_by_about_1e_9():
    from fracgrasp.core.config import PERTURB_RELATIVE, perturbed

    x = np.linspace(0.001, 0.05, 50)
    y = perturbed(x, 7)
    rel = np.abs(y / x - 1)
    assert 0.1 * PERTURB_RELATIVE < np.median(rel) < 3 * PERTURB_RELATIVE
    np.testing.assert_array_equal(y, perturbed(x, 7))  # the same input, the same shift
    assert not np.array_equal(y, perturbed(x, 8))


def _ok_rows_in_their_brackets(table):
    ok = table[table.status == "ok"]
    tol = physics.BRACKET_TOL
    assert (ok.simulated >= ok.lp * (1 - tol)).all(), ok[ok.simulated < ok.lp * (1 - tol)]
    assert (ok.simulated <= ok.socp * (1 + tol)).all(), ok[ok.simulated > ok.socp * (1 + tol)]
    assert (ok.spread <= physics.ENSEMBLE_TOL).all()
    bad = table[table.status != "ok"]
    assert bad.simulated.isna().all() and (bad.reason.str.len() > 20).all(), bad
    return ok


def test_agreement_with_the_exact_cones_on_a_seeded_subset(computed):
    table = computed("agreement_study", agreement.agreement_study, 9, seed=0)
    ok = _ok_rows_in_their_brackets(table)
    assert len(ok) >= 8, table[["case", "status", "reason"]]
    rel = ok.rel_socp.abs()
    assert rel.median() <= 1e-3 and rel.max() <= 0.03, table


def test_margin_squeeze_of_a_grasp_without_internal_force_is_zero():
    c1 = Contact([0.01, 0, 0], [-1, 0, 0], [0, 0, 1], 0.3)
    c2 = Contact([0, 0.01, 0], [0, -1, 0], [0, 0, 1], 0.3)  # 90 deg apart: no squeeze holds
    g = Grasp((c1, c2), max_normal_force=10.0)
    np.testing.assert_allclose(physics.margin_squeeze(g), 0.0, atol=1e-9)


def test_start_squeeze_kind_is_checked():
    with pytest.raises(ValueError, match="squeeze must be one of"):
        physics.SimulatedWrench(
            math.nan, "unsettled", "", math.nan, None, None, 0.1, np.zeros(2), "all", 1.0, "hard"
        )


def test_one_compiled_model_serves_every_direction_of_a_grasp():
    g = two_finger()
    model = physics.build_grasp_model(g, CYLINDER)
    a = physics.simulate_max_wrench(g, [0, 1, 0, 0, 0, 0], CYLINDER, model=model)
    b = physics.simulate_max_wrench(g, [0, 1, 0, 0, 0, 0], CYLINDER)
    assert a.value == pytest.approx(b.value, rel=1e-9)


def test_study_cases_are_force_closure_with_directions_in_their_span():
    for i in range(6):
        grasp, shape, d, kind = agreement.study_case(3, i)
        assert grasp.n_contacts == 2 + i % 3
        rows = {"force": slice(3, 6), "torque": slice(0, 3)}.get(kind)
        if rows is not None:  # a pure force has no torque part, and conversely
            assert np.allclose(d[rows], 0.0)
        physics.build_grasp_model(grasp, shape)  # contacts on the surface


@pytest.mark.slow
def test_agreement_study_of_200_grasps(computed):
    # Properties, not which case fails here: every ok lies in its bracket and survived its
    # ensemble, at most 3 % are not ok (2.5 % on the developers' machine, every seed of
    # FRACGRASP_PERTURB tried), and the ok ones agree with the exact cones.
    table = computed("agreement_study", agreement.agreement_study, 200, seed=0, processes=2)
    ok = _ok_rows_in_their_brackets(table)
    assert len(ok) >= 194, table[table.status != "ok"]
    rel = ok.rel_socp.abs()
    assert rel.median() <= 1e-3 and rel.max() <= 0.03


def test_margin_squeeze_stays_within_the_limits():
    for i in (1, 2, 4, 5):
        grasp, _, _, _ = agreement.study_case(0, i)
        fb = physics.margin_squeeze(grasp)
        assert np.all(fb >= -1e-9) and np.all(fb <= grasp.max_normal_force * (1 + 1e-9))


def test_fruit_shape_has_a_stem_and_a_body():
    from fracgrasp.grasping.planner import Fruit

    geoms = physics.shape_geoms(Fruit(0.035, 0.0015, 0.010))
    assert [g[0] for g in geoms] == ["cylinder", "sphere"]
    assert geoms[1][2] == pytest.approx((0.0, 0.0, -0.045), abs=1e-15)


def test_contact_on_a_box_face():
    box = {"kind": "box", "size": [0.02, 0.04, 0.06]}
    c1 = Contact([0.01, 0, 0], [-1, 0, 0], [0, 0, 1], 0.3)
    c2 = Contact([-0.01, 0, 0], [1, 0, 0], [0, 0, 1], 0.3)
    g = Grasp((c1, c2), max_normal_force=[8.0, 8.0])
    res = physics.simulate_max_wrench(g, [0, 0, 1, 0, 0, 0], box)
    assert abs(res.value / (2 * 0.3 * 8.0) - 1) < 1e-3


def test_engine_granting_more_friction_than_the_grasp_reports_no_slip_not_a_number():
    # The model compiled with mu = 1.0 simulates a grasp that claims mu = 0.2: the engine holds
    # the twist to the ramp's end (1.5 x 2 mu f_n r of the claimed grasp), which must come back as
    # 'no_slip' with no value, and the forces at the end must carry that twist.
    claimed = two_finger(mu=0.2)
    engine = physics.build_grasp_model(two_finger(mu=1.0), CYLINDER)
    res = physics.simulate_max_wrench(claimed, [0, 0, 0, 0, 0, 1], CYLINDER, model=engine)
    assert res.status == "no_slip"
    assert math.isnan(res.value) and math.isnan(res.slip_time)
    assert abs(res.reference / (2 * 0.2 * 10.0 * 0.01) - 1) < 2e-3
    np.testing.assert_allclose(res.forces_local[:, 2], 10.0, rtol=1e-3)
    held = 0.01 * np.sum(np.linalg.norm(res.forces_local[:, :2], axis=1))  # twist of the couple
    assert abs(held / (physics.RAMP_END * res.reference) - 1) < 1e-3


def test_lightly_loaded_redundant_tip_gives_the_exact_cone_or_no_number():
    # Study case 173: four tips on a cylinder, one commanded only 0.34 N.  At impratio 100 its
    # friction saturated from 70 % of the load and the object crept into an 11 % early "slip".
    # Whatever this CPU's round-off does to it, it must never come back as a wrong number.
    grasp, shape, d, _ = agreement.study_case(0, 173)
    res = physics.simulate_max_wrench(grasp, d, shape, run=physics.SimulationRun(ensemble=1))
    assert res.status != "ok" or abs(res.value / socp_max_wrench(grasp, d) - 1) < 0.01
    assert res.status == "ok" or (math.isnan(res.value) and res.reason)


def test_placed_shape_mujoco_cannot_build_names_the_field():
    g = antipodal_grasp(0.01, 0.5, max_normal_force=10.0)
    with pytest.raises(ValueError, match=r"shape\['geoms'\]\[0\]\['type'\]"):
        physics.simulate_max_wrench(
            g, [0, 0, 0, 0, 0, 1], {"kind": "placed", "geoms": [{"type": "torus"}]}
        )
    with pytest.raises(ValueError, match=r"shape\['geoms'\]\[0\]\['size'\]\[0\]"):
        physics.simulate_max_wrench(
            g, [0, 0, 0, 0, 0, 1], {"kind": "placed", "geoms": [{"type": "sphere", "size": [-1]}]}
        )


def test_placed_sphere_off_o_is_the_sphere_dict_moved():
    g = antipodal_grasp(0.01, 0.5, max_normal_force=10.0)
    moved = g.moved(np.eye(3), [0.0, 0.0, 0.05])
    placed = {"kind": "placed", "geoms": [{"type": "sphere", "size": [0.01], "pos": [0, 0, 0.05]}]}
    a = physics.simulate_max_wrench(moved, [0, 0, 1, 0, 0, 0], placed)
    b = physics.simulate_max_wrench(g, [0, 0, 1, 0, 0, 0], {"kind": "sphere", "radius": 0.01})
    assert a.status == b.status == "ok" and a.value == pytest.approx(b.value, rel=1e-3)


def test_ensemble_member_model_is_the_compiled_model_of_the_moved_grasp():
    # A member runs a copy of the compiled model with the fingertips' bodies moved (issue 21): it
    # must be the model compiled from the grasp with its contacts moved, up to round-off, in every
    # field the solver reads (positions and the constants derived from them) and in what it does.
    shape = {"kind": "box", "size": [0.02, 0.04, 0.06]}
    c1 = Contact([0.01, 0.003, 0.004], [-1, 0, 0], [0, 0, 1], 0.3)
    c2 = Contact([-0.01, 0.003, 0.004], [1, 0, 0], [0, 0, 1], 0.3)
    grasp = Grasp((c1, c2), max_normal_force=[8.0, 8.0])
    # the object on slides (the support reacts moments), pulled along z: 2 mu f_n wherever the pair is
    d = [0, 0, 1, 0, 0, 0]
    # the pair moved within its faces (the tips still touch them, the pull stays in the span)
    shifts = np.array([[0.0, 1.3e-4, -0.8e-4]] * 2)
    nominal = physics.build_grasp_model(grasp, shape, "force")
    member = physics.moved_tips_model(nominal, shifts)
    moved = grasp.with_limits(
        contacts=tuple(
            Contact(c.position + s, c.normal, c.tangent, c.friction, c.torsion)
            for c, s in zip(grasp.contacts, shifts, strict=True)
        )
    )
    compiled = physics.build_grasp_model(moved, shape, "force").model
    # (the round-off switch, FRACGRASP_PERTURB, moves every compiled length by ~1e-9 relative, the
    # moved grasp's by other draws: 3e-11 m here, against the 1e-4 m moves)
    for name in ("body_pos", "body_invweight0", "dof_invweight0", "pair_friction", "geom_size"):
        np.testing.assert_allclose(
            getattr(member.model, name),
            getattr(compiled, name),
            rtol=1e-7,
            atol=1e-10,
            err_msg=name,
        )
    assert not np.allclose(member.model.body_pos, nominal.model.body_pos, rtol=0, atol=1e-6)
    a = physics.simulate_max_wrench(moved, d, shape, "force", model=member)
    b = physics.simulate_max_wrench(moved, d, shape, "force")
    # round-off can flip one probe's verdict, which moves the bisected load by up to its tolerance
    assert a.status == b.status == "ok"
    assert a.value == pytest.approx(b.value, rel=3 * physics.ONSET_TOL)
    assert a.value == pytest.approx(2 * 0.3 * 8.0, rel=1e-3)


def test_displacement_is_the_largest_norm_of_the_tips_motion():
    # The ramp's slip reading (issue 21 takes one square root per chunk, of the largest square):
    # against the straightforward norm of every tip's motion at every step, bit for bit.
    rng = np.random.default_rng(7)
    grasp, shape, _, _ = agreement.study_case(0, 2)
    gm = physics.build_grasp_model(grasp, shape)
    run = physics._Run(gm, np.eye(6)[0], 1.0, np.ones(grasp.n_contacts), np.ones(grasp.n_contacts))
    pts = np.array([c.position for c in grasp.contacts])
    x0, r0 = 1e-4 * rng.normal(size=3), np.linalg.qr(rng.normal(size=(3, 3)))[0]
    turns = [np.linalg.qr(np.eye(3) + 1e-3 * rng.normal(size=(3, 3)))[0] for _ in range(10)]
    rs = np.array([(t @ r0).reshape(-1) for t in turns])
    xs = x0 + 1e-6 * rng.normal(size=(10, 3))
    expected = max(
        float(np.linalg.norm((p - x0) @ (r.reshape(3, 3) @ r0.T).T + x - p)) / gm.size
        for r, x in zip(rs, xs, strict=True)
        for p in pts
    )
    got = run._displacement((pts - x0, r0), xs, rs, pts, None)
    assert abs(got / expected - 1) < 1e-15 and expected > 1e-5  # a real motion, not zero


@pytest.mark.parametrize(
    ("name", "quality", "outcome"), [("wood", 3.0, "broke"), ("tomato", 0.3, "slipped")]
)
def test_failure_motion_read_in_blocks_is_the_chunk_by_chunk_run(
    name, quality, outcome, monkeypatch
):
    # Outcomes read over OUTCOME_CHUNKS log chunks at once (issue 21), then stepped again to the
    # end, against reading every chunk: the same outcome, rotation, reaction and log.
    case = fm.paper_case(name, quality)
    block = fm.run_case(case)["result"]
    monkeypatch.setattr(fm, "OUTCOME_CHUNKS", 1)
    each = fm.run_case(case)["result"]
    assert block.outcome == each.outcome == outcome and block.reason == each.reason
    assert block.angle == each.angle and np.array_equal(block.moment, each.moment)
    assert block.rows == each.rows and len(block.rows) > 2 * fm.OUTCOME_CHUNKS
