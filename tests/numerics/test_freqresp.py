"""Frequency responses: closed forms for defective and clustered poles, python-control, batches."""

import control
import numpy as np
import pytest

from vvbench.numerics import freqresp, freqresp_batch, is_stable

from .systems import random_modal

W = np.r_[0.0, np.geomspace(1e-2, 1e2, 41)]


def _jordan(n=4, a=-1.0, seed=0):
    """Defective A = Q J Q^T, J = a I + N (one Jordan block), B = Q e_n, C = e_1^T Q^T:
    (sI - J)^-1 = sum_k N^k / (s - a)^(k+1), so H(s) = 1 / (s - a)^n exactly."""
    J = a * np.eye(n) + np.eye(n, k=1)
    Q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((n, n)))
    return Q @ J @ Q.T, Q[:, -1:], Q[:, :1].T, np.zeros((1, 1))


@pytest.mark.parametrize("method", ["solve", "eig"])
def test_defective_jordan_block(method):
    # eig's eigenvector matrix is numerically singular here: the guard must fall back.
    # Up to 10 rad/s: beyond, |H| = |s|^-4 comes out of a cancellation of terms ~1/|s| in the
    # rotated basis, and any double evaluation keeps only an absolute accuracy ~eps/|s|.
    w = W[W <= 10]
    A, B, C, D = _jordan()
    H = freqresp(A, B, C, D, w, method=method)
    np.testing.assert_allclose(H[:, 0, 0], 1.0 / (1j * w + 1.0) ** 4, rtol=1e-12, atol=0)


@pytest.mark.parametrize("method", ["solve", "eig"])
def test_clustered_lightly_damped_modes(method):
    # Two modes 1e-6 apart in frequency (damping 0.005), decoupled: H = sum of the two
    # second-order responses, each known in closed form; the dense basis hides the structure.
    w1, w2, z = 5.6, 5.6 * (1 + 1e-6), 0.005
    A0 = np.zeros((4, 4))
    A0[:2, :2] = [[0, 1], [-w1 ** 2, -2 * z * w1]]
    A0[2:, 2:] = [[0, 1], [-w2 ** 2, -2 * z * w2]]
    Q, _ = np.linalg.qr(np.random.default_rng(1).standard_normal((4, 4)))
    B0, C0 = np.array([[0.0], [1.0], [0.0], [1.0]]), np.array([[1.0, 0.0, 1.0, 0.0]])
    s = 1j * np.r_[W, w1, w2]
    exact = 1 / (s ** 2 + 2 * z * w1 * s + w1 ** 2) + 1 / (s ** 2 + 2 * z * w2 * s + w2 ** 2)
    H = freqresp(Q @ A0 @ Q.T, Q @ B0, C0 @ Q.T, None, np.r_[W, w1, w2], method=method)
    # the problem's own conditioning: eps * cond(jwI - A) <= 4e-14 here
    np.testing.assert_allclose(H[:, 0, 0], exact, rtol=1e-12, atol=0)


@pytest.mark.parametrize("method", ["solve", "eig"])
def test_matches_python_control(method):
    rng = np.random.default_rng(5)
    A, B, C, D = random_modal(rng, modes=6, reals=3, p=3, m=2, zeta=0.05, feedthrough=True)
    ref = np.moveaxis(control.ss(A, B, C, D).horner(1j * W), -1, 0)
    H = freqresp(A, B, C, D, W, method=method)
    # Two backward-stable evaluations (LU here, Hessenberg in SLICOT tb05ad): each X = (jwI - A)^-1 B
    # is within about eps * cond(jwI - A) * ||X|| of the truth, so each H = C X + D within that
    # times ||C|| (Higham, "Accuracy and Stability of Numerical Algorithms", 2nd ed., 2002,
    # sec. 7.1), and the two within twice it; 4 leaves a factor 2 for the constants (measured
    # here: 0.18 of the first-order bound, its largest part eps * cond = 3.8e-12 at damping 0.05).
    eps, n = np.finfo(float).eps, A.shape[0]
    for k, w in enumerate(W):
        R = 1j * w * np.eye(n) - A
        X = np.linalg.solve(R, B)
        bound = 4 * eps * np.linalg.cond(R) * np.linalg.norm(C, 2) * np.linalg.norm(X, 2)
        assert np.linalg.norm(H[k] - ref[k], 2) <= bound, (w, np.linalg.norm(H[k] - ref[k], 2), bound)


def test_batch_equals_single_and_shapes():
    rng = np.random.default_rng(2)
    sys = [random_modal(rng, modes=3, reals=1, p=2, m=3, feedthrough=True) for _ in range(5)]
    A, B, C, D = (np.stack(x) for x in zip(*sys))
    Hb = freqresp_batch(A, B, C, D, W)
    assert Hb.shape == (5, W.size, 2, 3)
    for k, s in enumerate(sys):
        np.testing.assert_array_equal(Hb[k], freqresp(*s, W))
    He = freqresp_batch(A, B, C, D, W, method="eig")
    np.testing.assert_allclose(He, Hb, rtol=1e-10)


def test_chunking_does_not_change_results(monkeypatch):
    import vvbench.numerics.frequency_response as fr

    A, B, C, D = random_modal(np.random.default_rng(4), modes=2, reals=1, p=1, m=1)
    full = freqresp(A, B, C, D, W)
    monkeypatch.setattr(fr, "_CHUNK_ENTRIES", 7)
    np.testing.assert_array_equal(freqresp(A, B, C, D, W), full)


def test_is_stable_and_errors():
    assert is_stable([[-1.0, 5.0], [0.0, -2.0]])
    assert not is_stable([[0.0, 1.0], [-1.0, 0.0]])  # undamped: eigenvalues on the axis
    np.testing.assert_array_equal(is_stable(np.array([[[-1.0]], [[1.0]]])), [True, False])
    with pytest.raises(ValueError, match="A must have shape"):
        is_stable([1.0, 2.0])
    with pytest.raises(ValueError, match="w must be a 1-D"):
        freqresp([[-1.0]], [[1.0]], [[1.0]], None, [[1.0]])
    with pytest.raises(ValueError, match="method"):
        freqresp([[-1.0]], [[1.0]], [[1.0]], None, [1.0], method="hessenberg")
