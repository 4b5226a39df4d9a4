"""Worst-case gain bounds against closed forms and grids; frequency intervals."""

import numpy as np
import pytest

from vvbench.numerics import freqresp
from vvbench.mu import (certified_interval, check_certificate, lmi_matrix,
                        lower_bound, mu_from_delta, power_iteration, worst_case_gain_lower_bound,
                        worst_case_gain_upper_bound)

from .mu_helpers import blocks


def upper_lft(M, Delta, n_z, n_w):
    """F_u(M, Delta) = M22 + M21 Delta (I - M11 Delta)^-1 M12 (Zhou, Doyle and Glover,
    *Robust and Optimal Control*, 1996, sec. 10.1), written here as the tests' own reference."""
    M11, M12, M21, M22 = M[:n_z, :n_w], M[:n_z, n_w:], M[n_z:, :n_w], M[n_z:, n_w:]
    return M22 + M21 @ Delta @ np.linalg.solve(np.eye(n_z) - M11 @ Delta, M12)


def test_gain_lower_bound_scalar_closed_form():
    # F(d) = 1 + d / (1 - 0.5 d), increasing on [-1, 1]: max F(1) = 3, exactly.
    M = np.array([[0.5, 1.0], [1.0, 1.0]])
    lb = worst_case_gain_lower_bound(M, blocks(("real", 1)), 1, 1)
    assert lb.value == pytest.approx(3.0, rel=1e-12)
    assert lb.values[0] == pytest.approx(1.0)


def test_gain_complex_scalar_lft_against_fine_grid():
    rng = np.random.default_rng(5)
    M = rng.standard_normal((2, 2)) + 1j * rng.standard_normal((2, 2))
    M[0, 0] = 0.4 + 0.3j
    s = blocks(("real", 1))
    d = np.linspace(-1, 1, 200001)
    F = M[1, 1] + M[1, 0] * d * M[0, 1] / (1 - M[0, 0] * d)
    grid = np.abs(F).max()  # |F| smooth: grid error O(h^2 |F''|) ~ 1e-10
    lb = worst_case_gain_lower_bound(M, s, 1, 1)
    ub = worst_case_gain_upper_bound(M, s, 1, 1)
    assert lb.value >= grid * (1 - 1e-9)
    assert lb.value <= ub.value
    assert check_certificate(M, s, ub.certificate)[0]


def test_gain_two_reals_mimo_against_grid():
    rng = np.random.default_rng(2)
    s = blocks(("real", 2), ("real", 1))
    M = rng.standard_normal((5, 5)) + 1j * rng.standard_normal((5, 5))
    M[:3, :3] *= 0.2
    g = np.linspace(-1, 1, 81)
    grid = max(np.linalg.norm(upper_lft(M, s.delta([a, b]).astype(complex), 3, 3), 2)
               for a in g for b in g)
    lb = worst_case_gain_lower_bound(M, s, 2, 2)
    ub = worst_case_gain_upper_bound(M, s, 2, 2)
    # a local search from every vertex: at least the grid's best up to the
    # grid's resolution (h = 0.025, so a relative 1e-3 on a smooth maximum).
    assert lb.value >= grid * (1 - 1e-3)
    assert lb.value == pytest.approx(np.linalg.norm(upper_lft(M, lb.delta, 3, 3), 2), rel=1e-12)
    assert ub.value >= lb.value and check_certificate(M, s, ub.certificate)[0]


def test_gain_full_and_complex_blocks_stay_in_unit_ball():
    rng = np.random.default_rng(3)
    s = blocks(("complex", 2), ("full", 1, 2))
    M = rng.standard_normal((6, 5)) + 1j * rng.standard_normal((6, 5))
    M[:4, :3] *= 0.2
    lb = worst_case_gain_lower_bound(M, s, 2, 2)
    assert abs(lb.values[0]) <= 1 + 1e-12 and np.linalg.norm(lb.values[1], 2) <= 1 + 1e-12
    ub = worst_case_gain_upper_bound(M, s, 2, 2)
    assert lb.value <= ub.value


def test_lower_bound_perturbation_is_destabilizing(ab13md_example):
    Z, s = ab13md_example
    lb = power_iteration(Z, s)
    # det(I - Z Delta) = 0 to rounding; the size of Delta is 1 / value.
    assert np.linalg.svd(np.eye(6) - Z @ lb.delta, compute_uv=False)[-1] < 1e-12 * 40
    assert max(abs(lb.values[0]), abs(lb.values[1]),
               *(np.linalg.norm(v, 2) for v in lb.values[2:])) == pytest.approx(1 / lb.value)
    assert mu_from_delta(Z, s, lb.delta * lb.value)[0] == pytest.approx(lb.value, rel=1e-9)


def test_lower_bound_bad_input():
    with pytest.raises(ValueError, match="method"):
        lower_bound(np.eye(2), blocks(("real", 2)), method="x")
    with pytest.raises(ValueError, match="real blocks only"):
        lower_bound(np.eye(2), blocks(("complex", 2)), method="real")


def _random_system(seed, n, p, m):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    return A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))


@pytest.mark.parametrize("kind", ["mu", "gain"])
def test_certified_interval_against_dense_grid(kind):
    from vvbench.mu import upper_bound
    s = blocks(("real", 2), ("real", 1))
    n_out = n_in = 2 if kind == "gain" else 0
    A, B, C, D = _random_system(4, 6, 3 + n_out, 3 + n_in)
    if kind == "gain":  # a small uncertainty loop: the worst-case gain is finite
        B[:, :3] *= 0.3
        C[:3] *= 0.3
        D[:3, :3] *= 0.1
    sys = (A, B, C, D)
    w0 = 1.3
    M0 = freqresp(*sys, [w0])[0]
    ub = upper_bound(M0, s, n_out=n_out, n_in=n_in)
    iv = certified_interval(sys, w0, ub.certificate, value=ub.value * 1.01)
    assert iv.lo < w0 < iv.hi
    lo, hi = max(iv.lo, w0 - 50), min(iv.hi, w0 + 50)
    ws = np.linspace(lo, hi, 4001)[1:-1]
    worst = max(np.linalg.eigvalsh(lmi_matrix(Mk, ub.certificate, iv.value))[-1]
                for Mk in freqresp(*sys, ws))
    assert worst < 0  # negative definite everywhere inside
    # and the interval is the largest one: definiteness is lost just outside
    # a finite end (1e-6 relative beyond it; the crossing is simple).
    for end, out in ((iv.lo, iv.lo - 1e-6 * (1 + abs(iv.lo))), (iv.hi, iv.hi + 1e-6 * (1 + abs(iv.hi)))):
        if np.isfinite(end):
            L = lmi_matrix(freqresp(*sys, [out])[0], ub.certificate, iv.value)
            assert np.linalg.eigvalsh(L)[-1] > 0


def test_interval_rejects_value_below_certificate():
    s = blocks(("complex", 1))
    sys = _random_system(1, 3, 1, 1)
    from vvbench.mu import upper_bound
    ub = upper_bound(freqresp(*sys, [1.0])[0], s)
    with pytest.raises(ValueError, match="below the certified value"):
        certified_interval(sys, 1.0, ub.certificate, value=ub.value / 2)


def test_interval_refuses_a_complex_realization():
    s = blocks(("complex", 1))
    A, B, C, D = _random_system(1, 3, 1, 1)
    from vvbench.mu import upper_bound
    ub = upper_bound(freqresp(A, B, C, D, [1.0])[0], s)
    with pytest.raises(ValueError, match="real realization; B has complex entries"):
        certified_interval((A, B * 1j, C, D), 1.0, ub.certificate)


@pytest.mark.parametrize("kind", ["mu", "gain"])
def test_hamiltonian_and_pencil_find_the_same_crossings(kind):
    """The 2n Hamiltonian (algebraic part eliminated) and the (2n + m) QZ pencil are two
    computations of the same crossings: they agree to the accuracy of a double eigenvalue
    (about sqrt(eps) relative)."""
    from vvbench.mu import upper_bound
    s = blocks(("real", 2), ("real", 1))
    n_out = n_in = 2 if kind == "gain" else 0
    for seed in range(4):
        A, B, C, D = _random_system(seed, 6, 3 + n_out, 3 + n_in)
        if kind == "gain":
            B[:, :3] *= 0.3
            C[:3] *= 0.3
            D[:3, :3] *= 0.1
        ub = upper_bound(freqresp(A, B, C, D, [1.3])[0], s, n_out=n_out, n_in=n_in)
        a = certified_interval((A, B, C, D), 1.3, ub.certificate, value=ub.value * 1.01)
        b = certified_interval((A, B, C, D), 1.3, ub.certificate, value=ub.value * 1.01, method="hamiltonian")
        for x, y in ((a.lo, b.lo), (a.hi, b.hi)):
            assert x == y or abs(x - y) <= 1e-7 * (1 + abs(x))


def test_interval_method_is_checked():
    s = blocks(("complex", 1))
    sys = _random_system(1, 3, 1, 1)
    from vvbench.mu import upper_bound
    ub = upper_bound(freqresp(*sys, [1.0])[0], s)
    with pytest.raises(ValueError, match="method must be 'pencil' or 'hamiltonian', got 'qr'"):
        certified_interval(sys, 1.0, ub.certificate, method="qr")


def test_batched_holds_agrees_with_the_test_at_each_frequency():
    from vvbench.mu import certificate_holds, certificate_holds_at, upper_bound
    s = blocks(("real", 2), ("real", 1))
    A, B, C, D = _random_system(4, 6, 5, 5)
    B[:, :3] *= 0.3
    C[:3] *= 0.3
    D[:3, :3] *= 0.1
    ub = upper_bound(freqresp(A, B, C, D, [1.3])[0], s, n_out=2, n_in=2)
    Ms = freqresp(A, B, C, D, np.linspace(0.0, 5.0, 41))
    one = [certificate_holds(M, s, ub.certificate) for M in Ms]
    assert list(certificate_holds_at(Ms, s, ub.certificate)) == one
    assert any(one) and not all(one)  # the test distinguishes frequencies here
