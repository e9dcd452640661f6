"""The exact-cone SOCP without cvxpy (issue 21): socp_cone_program writes out the data cvxpy derives.

:func:`fracgrasp.grasping.conic.socp_max_wrench` hands Clarabel (and SCS, its fallback) the cone data
of :func:`fracgrasp.grasping.conic.socp_cone_program` directly.  Here that data is compared with
what cvxpy itself derives from the independent cvxpy statement of the program
(:func:`fracgrasp.grasping.conic.socp_problem`, ``get_problem_data``) for each solver: the same
rows, columns and entries, bit for bit, so the same solver gives the same answer; and the answers
of the two paths, with their statuses and fallbacks, are compared too.  The grasps cover every
kind of row: 2-4 isotropic tips, moments only, soft fingers, elliptic friction, a budget, actuator
limits, no force limit (``s <= 1``), and a case whose Clarabel solve ends inaccurate (SCS then).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import cvxpy as cp
import numpy as np
import pytest
from grasp_factories import crs_transmission, crs_world_jacobian

import fracgrasp as fg
from fracgrasp.grasping import conic
from fracgrasp.grasping.edge_structure import SPAN_TOL
from fracgrasp.grasping.quality import task_equality, unit_direction
from fracgrasp.grasping.wrench_space import components_rows
from fracgrasp.physics.agreement import study_case

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from bench_socp_status import census_cases  # noqa: E402


def _soft(grasp: fg.Grasp, torsions) -> fg.Grasp:
    return grasp.with_limits(
        contacts=tuple(
            fg.Contact(c.position, c.normal, c.tangent, c.friction, float(t))
            for c, t in zip(grasp.contacts, torsions, strict=True)
        )
    )


def _elliptic(grasp: fg.Grasp, mus, angle: float) -> fg.Grasp:
    return grasp.with_limits(
        contacts=tuple(
            fg.Contact(c.position, c.normal, c.tangent, fg.EllipticFriction(m1, m2, angle))
            for c, (m1, m2) in zip(grasp.contacts, mus, strict=True)
        )
    )


def _kinds():
    """``(name, grasp, direction, components)``: one of each kind of row."""
    pair = fg.antipodal_grasp(0.01, 0.5, max_normal_force=10.0)
    crs = {"jacobian": crs_world_jacobian(), "actuator_limits": [2.0, 3.0]}
    out = [(f"study {i}", *study_case(0, i)[::2], "all") for i in (0, 1, 2)]
    g, _, d, _ = study_case(0, 4)
    out += [
        ("moments only", g, d, "moment"),
        ("pair twist", pair, [0, 0, 0, 0, 0, 1.0], "all"),
        ("no force limit", fg.antipodal_grasp(0.01, 0.5), [0, 0, 1.0, 0, 0, 0], "all"),
        ("soft", _soft(pair, (1e-3, 2.5e-3)), [0.3, 0.2, 0.1, 1.0, 0.2, 0.4], "all"),
        ("elliptic", _elliptic(pair, ((0.3, 0.7), (0.9, 0.4)), 0.6), [0, 1.0, 0.5, 0, 0.2, 0.3], "all"),
        ("budget", pair.with_limits(max_total_normal_force=15.0), [0, 1.0, 0, 0, 0, 0], "all"),
        ("actuators", fg.antipodal_grasp(0.01, 0.5, max_normal_force=10.0, **crs), [0, 1.0, 0, 0, 0, 0.2], "all"),
        (
            "soft, one motor, budget",
            _soft(
                fg.antipodal_grasp(
                    0.01, 0.5, max_normal_force=10.0, max_total_normal_force=12.0,
                    jacobian=crs_world_jacobian(), transmission=crs_transmission(), actuator_limits=[1.5],
                ),
                (2e-3, 2e-3),
            ),
            [0, 0.2, 0, 1.0, 0, 0.1],
            "all",
        ),
    ]  # fmt: skip
    for g, d, comp in census_cases(40):  # the first whose Clarabel solve is inaccurate
        if conic.socp_max_wrench(g, d, comp, full_output=True, fallback=()).status == "inaccurate":
            out.append(("Clarabel inaccurate", g, d, comp))
            break
    return out


KINDS = _kinds()


def _same_data(grasp: fg.Grasp, direction, components: str) -> None:
    rows = components_rows(components)
    d_hat, metric = unit_direction(direction, rows)
    P, e, off = task_equality(grasp, d_hat, rows, metric)
    assert off <= SPAN_TOL
    mine = conic.socp_cone_program(grasp, P @ fg.grasp_matrix(grasp)[list(rows)], e)
    problem, _ = conic.socp_problem(grasp, P, e, rows)
    for solver in (cp.CLARABEL, cp.SCS):
        data, _, _ = problem.get_problem_data(solver)
        theirs, dims = data["A"].tocsc(), data["dims"]
        assert (dims.zero, dims.nonneg, tuple(dims.soc)) == (mine.zero, mine.nonneg, mine.soc)
        assert theirs.shape == mine.A.shape
        for field in ("indptr", "indices", "data"):
            np.testing.assert_array_equal(getattr(theirs, field), getattr(mine.A, field), field)
        np.testing.assert_array_equal(data["b"], mine.b)
        np.testing.assert_array_equal(data["c"], np.eye(1, mine.A.shape[1])[0] * -1.0)


def _same_answer(grasp: fg.Grasp, direction, components: str) -> conic.ConicWrench:
    direct = conic.socp_max_wrench(grasp, direction, components, full_output=True)
    through = conic.socp_max_wrench_cvxpy(grasp, direction, components, full_output=True)
    assert direct.attempts == through.attempts and direct.solver == through.solver
    assert direct.status == through.status == "ok", direct.reason
    assert direct.value == pytest.approx(through.value, rel=1e-12, abs=1e-15)
    return direct


@pytest.mark.parametrize("name, grasp, direction, components", KINDS, ids=[k[0] for k in KINDS])
def test_cone_data_is_cvxpys_and_so_is_the_answer(name, grasp, direction, components):
    _same_data(grasp, direction, components)
    res = _same_answer(grasp, direction, components)
    if name == "Clarabel inaccurate":
        assert res.attempts == (("CLARABEL", "optimal_inaccurate"), ("SCS", "optimal"))


def test_the_fallback_is_among_the_kinds():
    names = [k[0] for k in KINDS]
    assert "Clarabel inaccurate" in names, "no inaccurate Clarabel solve in the seeded census"


def test_closed_forms_through_both_paths():
    """2 mu f rho twisting a pair, and 2 gamma f with soft fingers twisting about their line."""
    pair = fg.antipodal_grasp(0.01, 0.5, max_normal_force=10.0)
    assert conic.socp_max_wrench(pair, [0, 0, 0, 0, 0, 1.0]) == pytest.approx(0.1, rel=1e-8)
    soft = _soft(pair, (2e-3, 2e-3))
    line = [0, 0, 0, 1.0, 0, 0]  # about the closing axis: only the torsion of both fingers
    assert conic.socp_max_wrench(soft, line) == pytest.approx(2 * 2e-3 * 10.0, rel=1e-8)
    assert conic.socp_max_wrench_cvxpy(soft, line) == pytest.approx(0.04, rel=1e-8)


def test_other_solvers_go_through_cvxpy_and_u_M_u_friction_is_refused_by_both():
    pair = fg.antipodal_grasp(0.01, 0.5, max_normal_force=10.0)
    res = conic.socp_max_wrench(
        pair, [0, 0, 0, 0, 0, 1.0], solver="OSQP", fallback=(), full_output=True
    )
    assert res.status == "failed" and math.isnan(res.value) and "OSQP" in res.reason
    aniso = pair.with_limits(
        contacts=tuple(
            fg.Contact(c.position, c.normal, c.tangent, fg.AnisotropicFriction(0.5, 0.1, 0.4))
            for c in pair.contacts
        )
    )
    for solve in (conic.socp_max_wrench, conic.socp_max_wrench_cvxpy):
        with pytest.raises(ValueError, match="isotropic or elliptic"):
            solve(aniso, [0, 0, 0, 0, 0, 1.0])
