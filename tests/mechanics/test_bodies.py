"""Bodies as LFTs: the rigid hub, a flexible mode, the flexible appendage."""

import numpy as np
import pytest

from vvbench.benchmark import data
from vvbench.benchmark.spacecraft import solar_array
from vvbench.lft import Parameter
from vvbench.mechanics import FlexibleAppendage, mode_lft, rigid_body_lft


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
