"""vvbench.analysis: the corners of the box times the angle grid, from Parameter metadata."""

import math

import numpy as np
import pytest

import vvbench
from vvbench import Parameter
from vvbench.analysis import angle_values, vertex_points


class Box:
    def __init__(self, *params):
        self.parameters = params


MASS = Parameter("m", 1.0, 0.5, 1.5)
STIFF = Parameter("k", 2.0, 1.0, 3.0)
TURN = Parameter("phi", 0.0, -math.pi, math.pi, "rad", "tan4")
ARC = Parameter("psi", 0.2, 0.0, math.pi / 2, "rad", "tan4")


def test_angle_values_on_a_turn_and_on_an_arc():
    np.testing.assert_allclose(np.degrees(angle_values(TURN, 72)), np.arange(-175, 181, 5), atol=1e-12)
    np.testing.assert_allclose(angle_values(ARC, 3), [0.0, math.pi / 4, math.pi / 2])
    assert angle_values(ARC, 1).tolist() == [math.pi / 4]
    with pytest.raises(ValueError, match="'psi'.*integer >= 1, got 0"):
        angle_values(ARC, 0)


def test_corners_only_without_an_angle():
    pts = vertex_points(Box(MASS, STIFF))
    assert pts.tolist() == [[-1, -1], [-1, 1], [1, -1], [1, 1]]
    assert vertex_points(Box()).shape == (1, 0)


def test_angles_are_gridded_in_their_physical_value_and_normalized():
    pts = vertex_points(Box(MASS, ARC, STIFF), angles=3)
    assert pts.shape == (12, 3)
    # corners fastest, in the columns of the affine parameters
    np.testing.assert_array_equal(pts[:4][:, [0, 2]], [[-1, -1], [-1, 1], [1, -1], [1, 1]])
    # the angle column: psi in {0, pi/4, pi/2} through its own tan4 map
    psi = np.array([ARC.denormalize(x) for x in pts[::4, 1]])
    np.testing.assert_allclose(psi, [0.0, math.pi / 4, math.pi / 2], atol=1e-12)
    np.testing.assert_array_equal(pts[:, 1], np.repeat(pts[::4, 1], 4))


def test_two_angles_make_a_product_grid():
    pts = vertex_points(Box(TURN, MASS, ARC), angles=2)
    assert pts.shape == (2 * 2 * 2, 3)
    assert len({tuple(r) for r in pts}) == 8


def test_benchmark_grid_is_the_grid72_values():
    p = vvbench.problem("req2")
    pts = vertex_points(p)
    assert pts.shape == (128 * 72, 8)
    assert np.all(np.abs(pts[:, :7]) == 1)
    # on the whole circle the normalized angle is sigma4 = tan(theta / 4) (docs/benchmark.md, section 2)
    thetas = np.unique(np.degrees(4 * np.arctan(pts[:, 7])).round(9))
    np.testing.assert_allclose(thetas, np.arange(-175, 181, 5))
    member = vertex_points(vvbench.problem("req2/theta=-15deg"))
    assert member.shape == (128, 7) and len({tuple(r) for r in member}) == 128


def test_one_declared_period_is_gridded_as_a_turn():
    """On one period the ends are the same system: one of them is kept, as on a full turn."""
    half = Parameter("theta", 0.0, -math.pi / 2, math.pi / 2, "rad", "tan2", period=math.pi)
    np.testing.assert_allclose(angle_values(half, 4), np.radians([-45.0, 0.0, 45.0, 90.0]), atol=1e-15)
    arc = Parameter("theta", 0.0, -math.pi / 2, math.pi / 2, "rad", "tan2")  # no period declared
    np.testing.assert_allclose(angle_values(arc, 3), np.radians([-90.0, 0.0, 90.0]), atol=1e-15)
