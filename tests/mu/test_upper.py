"""Certified upper bounds against SLICOT, textbook and derived values."""

import numpy as np
import pytest
import slycot

from vvbench.mu import (Certificate, DGProblem, check_certificate, lower_bound, upper_bound,
                        worst_case_gain_lower_bound, worst_case_gain_upper_bound)
from vvbench.mu.certificate import certified_value

from .mu_helpers import blocks

# SLICOT AB13MD.res: 0.4174753408e+02.
AB13MD_REF = 41.74753408


def test_ab13md_example(ab13md_example):
    Z, s = ab13md_example
    sly = slycot.ab13md(Z, np.array([1, 1, 2, 1, 1]), np.array([1, 1, 2, 2, 2]))[0]
    assert sly == pytest.approx(AB13MD_REF, rel=1e-9)
    ub = upper_bound(Z, s, method="dg")
    assert check_certificate(Z, s, ub.certificate)[0]
    # Same bound as AB13MD (Fan-Tits-Doyle); our bisection stops at rtol=1e-4
    # and the certificate inflation adds ~1e-12: within 2e-4 above, and never
    # more than 1e-3 below (it cannot be below: both are the same optimum).
    assert sly * (1 - 1e-3) <= ub.value <= sly * (1 + 2e-4)
    # D-only and Osborne bounds are weaker but valid; mu >= power iteration.
    d_only = upper_bound(Z, s, method="d").value
    osb = upper_bound(Z, s, method="osborne").value
    lb = lower_bound(Z, s).value
    assert lb <= ub.value <= d_only <= osb
    # The lower bound reaches the upper one here (the SLICOT bound is tight).
    assert lb >= AB13MD_REF * (1 - 1e-4)


M_SP85 = np.array([[2.0, 2.0], [-1.0, -1.0]])


@pytest.mark.parametrize("spec, exact", [
    # Skogestad & Postlethwaite (1996) ex. 8.5: one full 2x2 block -> sigma_max.
    # M = [2, -1]^T [1, 1] is rank one: sigma_max = |u| |v| = sqrt(5) sqrt(2).
    ([("full", 2)], np.sqrt(10.0)),
    # two complex scalars: rank-one mu = sum_i |u_i v_i| = 2 + 1 (Packard & Doyle 1993).
    ([("complex", 1), ("complex", 1)], 3.0),
    # two real scalars: u_i v_i real, det(I - M Delta) = 1 - 2 d1 + d2, so |d| = 1/3.
    ([("real", 1), ("real", 1)], 3.0),
    # one repeated real scalar: max |real eigenvalue|; eigenvalues of M are 1, 0.
    ([("real", 2)], 1.0),
    # one repeated complex scalar: spectral radius.
    ([("complex", 2)], 1.0),
])
def test_sp85_and_scalar_structures(spec, exact):
    s = blocks(*spec)
    ub = upper_bound(M_SP85, s)
    lb = lower_bound(M_SP85, s)
    assert check_certificate(M_SP85, s, ub.certificate)[0]
    # rtol 1e-4 of the bisection + certificate inflation: 2e-4.
    assert lb.value <= exact * (1 + 1e-12) and ub.value >= exact * (1 - 1e-12)
    assert ub.value == pytest.approx(exact, rel=2e-4)
    assert lb.value == pytest.approx(exact, rel=1e-9)
    assert lb.residual < 1e-12


def test_real_mu_below_complex_mu_rank_one():
    # M = u w^T, det(I - M Delta) = 1 - sum_i d_i z_i, z = (1+j, 1-j).
    # Real d: Re -> d1 + d2 = 1, Im -> d1 - d2 = 0, so d = 1/2 and mu_R = 2;
    # complex: mu = |z_1| + |z_2| = 2 sqrt(2).  For rank-one M the D-G bound
    # equals mu (Chen, Fan & Nett, IEEE TAC 39(5), 1994).
    M = np.outer([1 + 1j, 1 - 1j], [1.0, 1.0])
    sr, sc = blocks(("real", 1), ("real", 1)), blocks(("complex", 1), ("complex", 1))
    assert upper_bound(M, sr).value == pytest.approx(2.0, rel=2e-4)
    assert lower_bound(M, sr).value == pytest.approx(2.0, rel=1e-9)
    assert upper_bound(M, sc).value == pytest.approx(2 * np.sqrt(2), rel=2e-4)


def test_real_mu_of_pure_imaginary_scalar_is_zero():
    # det(1 - 6.78j d) != 0 for real d: mu_R = 0 (Skogestad & Postlethwaite 8.75).
    M = np.array([[6.78j]])
    s = blocks(("real", 1))
    ub = upper_bound(M, s)
    assert check_certificate(M, s, ub.certificate)[0]
    assert ub.value < 1e-3 and lower_bound(M, s).value == 0.0


def test_repeated_real_scalar_max_real_eigenvalue():
    # mu of delta I_2 is max |real eigenvalue| = (5 + sqrt(33)) / 2.
    M = np.array([[1.0, 2.0], [3.0, 4.0]])
    s = blocks(("real", 2))
    exact = (5 + np.sqrt(33)) / 2
    assert lower_bound(M, s).value == pytest.approx(exact, rel=1e-12)
    ub = upper_bound(M, s).value
    assert exact * (1 - 1e-12) <= ub <= exact * (1 + 2e-4)


@pytest.mark.slow
def test_bounds_bracket_on_random_real_structures():
    rng = np.random.default_rng(7)
    s = blocks(("real", 2), ("real", 1), ("real", 1))
    for _ in range(5):
        M = rng.standard_normal((4, 4)) + 1j * rng.standard_normal((4, 4))
        lb, ub = lower_bound(M, s), upper_bound(M, s)
        ok, val = check_certificate(M, s, ub.certificate)
        assert ok and val <= ub.value
        assert lb.value <= ub.value
        # residual of det(I - M Delta) = 0 at rounding level (0 if no real
        # destabilizing Delta was found: real mu can be 0 for complex M).
        assert lb.residual < 1e-9 * max(1.0, np.linalg.norm(M, 2) * np.max(np.abs(lb.delta)))


def test_uncertified_value_is_rejected_and_inflated(ab13md_example):
    Z, s = ab13md_example
    c = upper_bound(Z, s).certificate
    fake = Certificate(c.structure, c.D, c.G, c.value * (1 - 1e-6), c.kind)
    ok, val = check_certificate(Z, s, fake)
    assert not ok and val == c.value  # the scalings certify c.value, no less
    # scalings of an inexact solve: perturb D, the value grows, stays certified
    D = [d * (1 + 0.01 * (i % 2)) for i, d in enumerate(c.D)]
    v = certified_value(Z, s, D, c.G)
    assert v > c.value
    assert check_certificate(Z, s, Certificate(s, tuple(D), c.G, v))[0]


def test_coarse_scs_never_reports_below_lower_bound():
    # SCS objectives fall below verified lower bounds (docs/benchmark.md, section 8.2).  With loose
    # tolerances the SDP objective is wrong, the certified value must not be.
    rng = np.random.default_rng(11)
    s = blocks(("real", 3), ("real", 1), ("real", 1), ("real", 4))
    prob = DGProblem(s, 2, 2, solver="SCS", solver_opts={"eps_abs": 1e-2, "eps_rel": 1e-2})
    for _ in range(3):
        M = rng.standard_normal((11, 11)) + 1j * rng.standard_normal((11, 11))
        M[:9, :9] *= 0.05  # well posed on the unit box: a finite worst case
        ub = prob.upper_bound(M)
        lb = worst_case_gain_lower_bound(M, s, 2, 2)
        # whatever SCS's objective sqrt(t) was (above or below), the value
        # reported is the one its scalings certify by the eigenvalue test.
        assert check_certificate(M, s, ub.certificate)[0]
        assert ub.value >= lb.value


def test_gain_bound_scalar_lft_closed_form():
    # F(d) = 1 + d / (1 - 0.5 d) is increasing on [-1, 1]: max F(1) = 3.
    M = np.array([[0.5, 1.0], [1.0, 1.0]])
    s = blocks(("real", 1))
    ub = worst_case_gain_upper_bound(M, s, 1, 1)
    assert check_certificate(M, s, ub.certificate)[0]
    assert ub.value == pytest.approx(3.0, rel=1e-4)
    assert ub.value >= 3.0


def test_stack_equals_single_and_reuses_problem(ab13md_example):
    Z, s = ab13md_example
    stack = np.stack([Z, 0.5 * Z])
    res = upper_bound(stack, s)
    assert len(res) == 2
    assert res[1].value == pytest.approx(0.5 * res[0].value, rel=3e-4)


@pytest.mark.parametrize("bad, msg", [
    (np.zeros((5, 6)), r"M has shape \(5, 6\)"),
    (np.zeros((2, 6, 5)), r"expected"),
    (np.full((6, 6), np.nan), "non-finite"),
])
def test_bad_matrix_raises(ab13md_example, bad, msg):
    _, s = ab13md_example
    with pytest.raises(ValueError, match=msg):
        upper_bound(bad, s)


def test_bad_arguments_raise(ab13md_example):
    Z, s = ab13md_example
    with pytest.raises(ValueError, match="method"):
        upper_bound(Z, s, method="lmi")
    with pytest.raises(ValueError, match="BlockStructure"):
        upper_bound(Z, [1, 1, 2, 1, 1])
    with pytest.raises(ValueError, match="n_out"):
        worst_case_gain_upper_bound(Z, s, 0, 1)
    with pytest.raises(ValueError, match="installed cvxpy solver .*got 'clarabel'"):
        DGProblem(s, solver="clarabel")


@pytest.mark.slow
def test_gain_rescaling_matches_a_dense_search_of_the_common_factor():
    """make_certificate's common factor c of (c D, c G): the value it certifies is the
    minimum over c, found here independently by certified_value on a dense log grid."""
    from vvbench.mu.certificate import make_certificate

    rng = np.random.default_rng(3)
    s = blocks(("real", 2), ("real", 1), ("real", 3))
    for _ in range(5):
        M = 0.05 * (rng.standard_normal((8, 8)) + 1j * rng.standard_normal((8, 8)))
        D = []
        for r in (2, 1, 3):
            X = rng.standard_normal((r, r)) + 1j * rng.standard_normal((r, r))
            P = X @ X.conj().T + r * np.eye(r)
            D.append((P + P.conj().T) / 2)
        G = [0.02 * (lambda X: X + X.conj().T)(rng.standard_normal((r, r)) + 1j * rng.standard_normal((r, r)))
             for r in (2, 1, 3)]
        cert = make_certificate(M, s, D, G, "gain", 2, 2)
        dense = min(certified_value(M, s, [c * d for d in D], [c * g for g in G], "gain", 2, 2)
                    for c in 10.0 ** np.linspace(-8, 8, 4001))
        assert np.isfinite(dense) and np.isfinite(cert.value)
        # The golden search ends within 1e-9 in log c of the optimum and the dense
        # grid steps by 4e-3 in log c: the two minima agree to a few 1e-6.
        assert cert.value <= dense * (1 + 1e-6)
        assert cert.value >= dense * (1 - 1e-4)
        assert check_certificate(M, s, cert)[0]


def test_channel_scaling_balances_inside_a_repeated_scalar():
    """delta I2 with M = [[0.5, 100], [1e-4, 0.5]]: real mu = the largest real eigenvalue
    0.5 + sqrt(100 * 1e-4) = 0.6.  One scale per block leaves M as it is (||M|| ~ 100);
    diag(t) commutes with delta I2 and balances the channels: t1 / t2 = sqrt(1e-4 / 100)
    and the balanced matrix [[0.5, 0.1], [0.1, 0.5]] has norm 0.6, so the Osborne
    certificate D = diag(t^2) is already exact."""
    from vvbench.mu import channel_scaling, scaling_vectors

    M = np.array([[0.5, 100.0], [1e-4, 0.5]])
    s = blocks(("real", 2))
    (t,) = channel_scaling(M, s)
    assert t[0] / t[1] == pytest.approx(1e-3, rel=1e-6)
    rows, cols = scaling_vectors(s, [t])
    assert np.linalg.norm(rows[:, None] * M / cols[None, :], 2) == pytest.approx(0.6, rel=1e-6)
    from vvbench.mu.certificate import make_certificate

    N = rows[:, None] * M / cols[None, :]
    assert make_certificate(N, s, [np.eye(2)], [None]).value == pytest.approx(0.6, rel=1e-6)
    # In M's own coordinates D = diag(t^2) spans six decades and the checker's rounding
    # margin (1e3 eps n ||M||^2 ||D||, against a gap scaled by 1e-6) costs ~0.5 %; one
    # scale per block (D = I) proves only ||M|| ~ 100.
    ub = upper_bound(M, s, method="osborne")
    assert check_certificate(M, s, ub.certificate)[0]
    assert 0.6 <= ub.value <= 0.61
    assert make_certificate(M, s, [np.eye(2)], [None]).value > 99


@pytest.mark.parametrize("scaling, msg", [([[1.0, 2.0, 3.0]], "1 number or 2"), ([[1.0, -2.0]], "positive"),
                                          ([1.0, 1.0], "one scaling per block")])
def test_scaling_vectors_rejects_bad_scalings(scaling, msg):
    from vvbench.mu import scaling_vectors

    with pytest.raises(ValueError, match=msg):
        scaling_vectors(blocks(("real", 2)), scaling)


def test_at_level_keeps_a_margin_above_mu_and_never_goes_below_it():
    """One feasibility solve at a level (what a stability cover asks for).

    The textbook ``delta I2`` case above: real mu = 0.6 exactly.  Feasible
    levels give scalings certifying a value between mu and the level (the
    margin a frequency interval needs); below mu no scalings can certify the
    level, and the value certified is still an upper bound (>= 0.6).
    """
    M = np.array([[0.5, 100.0], [1e-4, 0.5]])
    s = blocks(("real", 2))
    dg = DGProblem(s)
    for level in (0.7, 0.9):
        ub = dg.at_level(M, level)
        assert 0.6 * (1 - 1e-9) <= ub.value <= level * (1 + 1e-6)
        assert check_certificate(M, s, ub.certificate)[0]
        assert ub.certificate.kind == "mu" and ub.certificate.info["level"] == level
    low = dg.at_level(M, 0.4)
    assert low.value > 0.6 * (1 - 1e-9)  # an upper bound: never below the true mu
    with pytest.raises(ValueError, match="level must be a finite positive"):
        dg.at_level(M, -1.0)
    with pytest.raises(ValueError, match="for mu problems"):
        DGProblem(s, 1, 1).at_level(np.zeros((3, 3)), 0.5)
