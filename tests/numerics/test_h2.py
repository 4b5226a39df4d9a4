"""H2 norm: closed forms, python-control, frequency-domain quadrature, batches."""

import control
import numpy as np
import pytest
import scipy.integrate

from vvbench.numerics import freqresp, h2_norm, h2_norm_batch

from .systems import random_modal, second_order


@pytest.mark.parametrize("a", [0.1, 1.0, 37.0])
def test_first_order(a):
    # ||1/(s+a)||_2^2 = (1/2pi) int dw / (w^2 + a^2) = 1 / (2a)
    assert h2_norm([[-a]], [[1.0]], [[1.0]]) == pytest.approx(1 / np.sqrt(2 * a), rel=1e-14)


@pytest.mark.parametrize("wn,zeta", [(5.6, 0.005), (1.0, 0.1), (19.3, 0.5), (2.0, 2.0)])
def test_second_order_closed_form(wn, zeta):
    # G = b0 / (s^2 + a1 s + a0) in controllable form, A = [[0, 1], [-a0, -a1]], B = e2,
    # C = [b0, 0].  A P + P A^T + B B^T = 0 gives p12 = 0 (entry 1,1), p22 = a0 p11
    # (entry 1,2), p22 = 1 / (2 a1) (entry 2,2); ||G||^2 = b0^2 p11 = b0^2 / (2 a0 a1)
    # (the I_2 entry of the table of Astrom, Introduction to Stochastic Control Theory,
    # 1970, ch. 5).  With b0 = a0 = wn^2, a1 = 2 zeta wn: ||G||_2 = sqrt(wn / (4 zeta)).
    A, B, C, _ = second_order(wn, zeta)
    assert h2_norm(A, B, C) == pytest.approx(np.sqrt(wn / (4 * zeta)), rel=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_matches_python_control(seed):
    # control.norm(p=2) solves the Lyapunov equation with SLICOT (slycot sb03md): a different
    # implementation of the same formula, accurate to ~1e-13 on these systems.
    A, B, C, _ = random_modal(np.random.default_rng(seed), modes=5, reals=3, p=3, m=2)
    ref = control.norm(control.ss(A, B, C, 0), p=2)
    assert h2_norm(A, B, C) == pytest.approx(ref, rel=1e-8)


@pytest.mark.parametrize("seed", range(3))
def test_matches_frequency_quadrature(seed):
    # ||H||_2^2 = (1/pi) int_0^inf ||H(jw)||_F^2 dw (H(-jw) = conj H(jw)); substitute
    # w = tan(t) on [0, pi/2) and integrate adaptively, split at the mode frequencies.
    # Damping 0.1 keeps the integrand smooth enough for quad to reach 1e-12 relative.
    A, B, C, _ = random_modal(np.random.default_rng(seed), modes=3, reals=2, p=2, m=2, zeta=0.1)
    poles = np.linalg.eigvals(A)
    f = lambda t: np.sum(np.abs(freqresp(A, B, C, None, [np.tan(t)])) ** 2) / np.cos(t) ** 2  # noqa
    cuts = np.unique(np.arctan(np.abs(poles.imag[poles.imag > 0])))
    val, _ = scipy.integrate.quad(f, 0, np.pi / 2, points=cuts, limit=500, epsabs=0, epsrel=1e-13)
    assert h2_norm(A, B, C) == pytest.approx(np.sqrt(val / np.pi), rel=1e-8)


def test_batch_equals_single():
    rng = np.random.default_rng(9)
    sys = [random_modal(rng, modes=4, reals=2, p=3, m=3) for _ in range(6)]
    A, B, C, D = (np.stack(x) for x in zip(*sys))
    # the batch loops over the same scipy call: identical results
    np.testing.assert_array_equal(h2_norm_batch(A, B, C, D), [h2_norm(*s) for s in sys])
    np.testing.assert_array_equal(h2_norm_batch(A, B, C), h2_norm_batch(A, B, C, D))


def test_statespace_input():
    sys = control.ss(*second_order(2.0, 0.1))
    assert h2_norm(sys) == h2_norm(*second_order(2.0, 0.1)[:3])


def test_errors():
    with pytest.raises(ValueError, match="D is not zero"):
        h2_norm([[-1.0]], [[1.0]], [[1.0]], [[0.1]])
    with pytest.raises(ValueError, match=r"not stable: eigenvalue 2"):
        h2_norm([[2.0]], [[1.0]], [[1.0]])
    with pytest.raises(ValueError, match="system 1: D is not zero"):
        h2_norm_batch(-np.ones((2, 1, 1)), np.ones((2, 1, 1)), np.ones((2, 1, 1)),
                      np.array([[[0.0]], [[1.0]]]))
