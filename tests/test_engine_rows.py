"""The batch engine refuses the rows it has no path for (a pull's four rows), naming the argument
and the function that solves them; that function gives the closed form on the same grasp."""

import numpy as np
import pytest

import fracgrasp as fg
from fracgrasp.grasping.engine import fast_max_wrench, max_wrench_batch
from fracgrasp.grasping.grasp import antipodal_grasp

PULL = [0.0, 0.0, -1.0, 0.0, 0.0, 0.0]


def grasp():
    # a 1 cm cylinder closed along x, mu = 0.5, 10 N a finger, 64 sides (edges along y and z)
    return antipodal_grasp(0.01, 0.5, max_normal_force=10.0, n_sides=64)


@pytest.mark.parametrize("method", ["auto", "simplex", "support", "hull"])
def test_axial_rows_are_refused_with_the_argument_and_the_function_that_takes_them(method):
    place = ([np.eye(3)], np.zeros((1, 3)))
    with pytest.raises(ValueError, match=r"components 'axial_moment' prescribes 4 rows") as err:
        max_wrench_batch(grasp(), place, [PULL], "axial_moment", method=method)
    assert "quality_map" in str(err.value) and "max_wrench" in str(err.value)
    with pytest.raises(ValueError, match="'axial_moment'"):
        fast_max_wrench(grasp(), *place, [PULL], "axial_moment")


def test_the_function_it_points_to_pulls_with_the_fingers_friction():
    # two contacts, each mu f along -z at most (an edge of the pyramid): 2 mu f = 10 N
    assert fg.max_wrench(grasp(), PULL, "axial_moment").value == pytest.approx(10.0, rel=1e-9)
    # the moments alone are still the engine's: the twist 2 mu f r = 0.1 N m about z
    res = max_wrench_batch(
        grasp(), ([np.eye(3)], np.zeros((1, 3))), [[0, 0, 0, 0, 0, 1.0]], "moment"
    )
    assert res.values[0, 0, 0] == pytest.approx(0.1, rel=1e-9)
