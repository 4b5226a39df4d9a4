"""Multibody blocks: kinematics, rotations as LFTs, bodies."""

import math

import numpy as np
import pytest

from vvbench.benchmark import data
from vvbench.benchmark.spacecraft import solar_array
from vvbench.lft import Parameter
from vvbench.mechanics import (
    FlexibleAppendage,
    axis_rotation,
    half_rotation_lft,
    mode_lft,
    rigid_body_lft,
    rotation6_lft,
    rotation_lft,
    rx,
    skew,
    tau,
)

THETA = Parameter("theta", 0.0, -math.pi, math.pi, "rad", "tan4")


def test_skew_is_the_cross_product():
    a, b = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.7, -1.1])
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b), rtol=1e-15)


def test_tau_composes_and_transports():
    a, b = np.array([0.1, 0.2, 0.3]), np.array([-1.0, 0.5, 2.0])
    np.testing.assert_allclose(tau(a) @ tau(b), tau(a + b), atol=1e-15)
    # rigid motion of one body: v_P = v_Q + w x (P - Q), and w is the same at P and Q
    r = b  # r = P - Q
    vq, w = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 2.0])
    out = tau(r) @ np.concatenate([vq, w])
    np.testing.assert_allclose(out, np.concatenate([vq + np.cross(w, r), w]), atol=1e-15)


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


@pytest.mark.parametrize("realization, reps", [("minimal", 2), ("paper", 4)])
def test_mode_lft(realization, reps):
    w = Parameter.relative("w", 19.3, 0.2)
    m = mode_lft(w, 0.005, realization)
    assert m.repetitions == {"w": reps} and m.nstates == 2
    s = 1j * np.array([0.1, 15.0, 19.3, 23.1, 100.0])
    for wv in (w.low, 19.3, w.high):
        ex = (2 * 0.005 * wv * s + wv**2) / (s**2 + 2 * 0.005 * wv * s + wv**2)
        np.testing.assert_allclose(m.freqresp({"w": wv}, s.imag)[:, 0, 0], ex, rtol=1e-11)


def test_flexible_appendage_model_and_residual_mass():
    arr = solar_array()
    assert arr.check_residual_mass() > 0
    # DC gain = total mass (the paper's M_P(0) = D_P)
    np.testing.assert_allclose(arr.direct([0.0])[0].real, arr.total_mass, rtol=1e-14)
    M = arr.lft("minimal")
    assert M.repetitions == {"w1": 2, "w2": 2, "w3": 2}
    w = np.array([0.0, 3.0, 30.0])
    vals = {"w1": 6.0, "w2": 17.0, "w3": 40.0}
    np.testing.assert_allclose(M.freqresp(vals, w), arr.direct(1j * w, (6.0, 17.0, 40.0)), rtol=1e-11, atol=1e-9)


def test_residual_mass_must_be_positive_definite():
    with pytest.raises(ValueError, match="not positive definite"):
        FlexibleAppendage(
            mass=data.MA, inertia=data.JA, com=data.OA_A, frequencies=(5.6, 19.3, 35.4),
            damping=0.005, participation=data.L_P * 3.0,
        )


def test_rigid_body_lft():
    mB = Parameter.relative("mB", 1000.0, 0.2)
    J = [Parameter.relative(n, v, 0.2) for n, v in (("Jx", 75.0), ("Jy", 40.0), ("Jz", 80.0))]
    B = rigid_body_lft(mB, J, (1.0, 2.0, -1.0))
    assert B.repetitions == {"mB": 3, "Jx": 1, "Jy": 1, "Jz": 1}
    got = B.freqresp({"mB": 900.0, "Jx": 70.0, "Jy": 45.0, "Jz": 64.0}, [0.0])[0].real
    want = np.zeros((6, 6))
    want[:3, :3] = 900.0 * np.eye(3)
    want[3:, 3:] = [[70.0, 1.0, 2.0], [1.0, 45.0, -1.0], [2.0, -1.0, 64.0]]
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-12)
