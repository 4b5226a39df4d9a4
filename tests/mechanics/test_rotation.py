"""Rotations, as matrices and as exact LFTs of the angle."""

import math

import numpy as np
import pytest

from vvbench.lft import Parameter
from vvbench.mechanics import axis_rotation, half_rotation_lft, rotation6_lft, rotation_lft, rx

THETA = Parameter("theta", 0.0, -math.pi, math.pi, "rad", "tan4")


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 0, 1), (0, -1, 0), (1, 2, -2)])
@pytest.mark.parametrize("angle", [-math.pi, -2.0, -0.3, 0.0, 1.1, math.pi])
def test_rotation_lft_is_the_rotation(axis, angle):
    R = rotation_lft(axis, THETA)
    assert R.repetitions == {"theta": 4}
    got = R.freqresp({"theta": angle}, [0.0])[0].real
    np.testing.assert_allclose(got, axis_rotation(axis, angle), atol=1e-14)
    H = half_rotation_lft(axis, THETA)
    assert H.repetitions == {"theta": 2}
    np.testing.assert_allclose(H.freqresp({"theta": angle}, [0.0])[0].real, axis_rotation(axis, angle / 2), atol=1e-14)
    R6 = rotation6_lft(axis, THETA)
    assert R6.repetitions == {"theta": 8}
    np.testing.assert_allclose(R6.freqresp({"theta": angle}, [0.0])[0].real, np.kron(np.eye(2), axis_rotation(axis, angle)), atol=1e-14)


def test_rx_matches_the_documented_rotation():
    t = 0.7
    np.testing.assert_allclose(rx(t), [[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]], atol=1e-15)


HALF_TURN = Parameter("theta", 0.0, -math.pi / 2, math.pi / 2, "rad", "tan2")


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 0, 1), (1, 2, -2)])
@pytest.mark.parametrize("angle", [-math.pi / 2, -0.9, 0.0, 0.4, math.pi / 2])
def test_rotation_lft_in_tan_half_angle_is_the_rotation_with_half_the_repetitions(axis, angle):
    R = rotation_lft(axis, HALF_TURN)
    assert R.repetitions == {"theta": 2}
    np.testing.assert_allclose(R.freqresp({"theta": angle}, [0.0])[0].real, axis_rotation(axis, angle), atol=1e-14)
    R6 = rotation6_lft(axis, HALF_TURN)
    assert R6.repetitions == {"theta": 4}
    np.testing.assert_allclose(R6.freqresp({"theta": angle}, [0.0])[0].real,
                               np.kron(np.eye(2), axis_rotation(axis, angle)), atol=1e-14)


def test_a_rotation_refuses_an_angle_not_on_its_unit_range():
    with pytest.raises(ValueError, match="'tan2' angle on \\[-pi/2, pi/2\\]"):
        rotation_lft((0, 0, 1), Parameter("theta", 0.0, -1.0, 1.0, "rad", "tan2"))
    with pytest.raises(ValueError, match="'tan4' angle on \\[-pi, pi\\]"):
        half_rotation_lft((0, 0, 1), HALF_TURN)
