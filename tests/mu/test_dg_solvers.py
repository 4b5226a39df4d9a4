"""The D-G solvers (interior point, Clarabel) against the cvxpy reference formulation and known SDPs."""

import numpy as np
import pytest
import scipy.sparse as sp

import vvbench
from vvbench.mu import (DGProblem, check_certificate, refine_certificate,
                        worst_case_gain_lower_bound)
from vvbench.mu.clarabel_sdp import _Svec

from .mu_helpers import blocks


def test_clarabel_svec_convention_on_known_sdp():
    # min tr(C X) s.t. tr X = 1, X >= 0: lambda_min(C), X = v v^T.  The order
    # of the svec entries matters (a swapped (0, 2) / (1, 1) changes X).
    import clarabel

    rng = np.random.default_rng(0)
    C = rng.standard_normal((3, 3))
    C = C + C.T
    iu, ju = np.triu_indices(3)
    order = np.lexsort((iu, ju))
    i, j = iu[order], ju[order]
    sc = np.where(i == j, 1.0, np.sqrt(2))
    m = len(i)
    A = sp.vstack([sp.csc_matrix((np.eye(3)[i, j] * sc)[None]), -sp.identity(m)]).tocsc()
    s = clarabel.DefaultSettings()
    s.verbose = False
    sol = clarabel.DefaultSolver(sp.csc_matrix((m, m)), C[i, j] * sc, A,
                                 np.r_[1.0, np.zeros(m)],
                                 [clarabel.ZeroConeT(1), clarabel.PSDTriangleConeT(3)], s).solve()
    X = np.zeros((3, 3))
    X[i, j] = np.array(sol.x) / sc
    X = X + X.T - np.diag(np.diag(X))
    w, V = np.linalg.eigh(C)
    assert sol.obj_val == pytest.approx(w[0], abs=1e-7)
    assert np.abs(X - np.outer(V[:, 0], V[:, 0])).max() < 1e-6
    # _Svec (the embedding's svec) uses the same order: (0,0), (0,1), (1,1), ...
    sv = _Svec(1)
    assert list(zip(sv.i, sv.j)) == [(0, 0), (0, 1), (1, 1)]


def _case(name, freqs):
    st, Mw = vvbench.problem(name).lft.frequency_lft(freqs)
    return st, Mw, Mw.shape[1] - st.cols, Mw.shape[2] - st.rows


@pytest.mark.parametrize("name, freqs", [("req2/theta=-15deg", [2.0, 8.0, 11.73, 15.0]),
                                         pytest.param("req1/theta=90deg", [1.0, 5.0],
                                                      marks=pytest.mark.xfail(strict=True, reason=(
                                             "known gap: on req1 (Osborne scales ~1e3) the IPM's "
                                             "scalings certify 0.033 in the pre-scaled coordinates "
                                             "but 0.178 (5 rad/s; 4.71 at 1 rad/s) once checked in "
                                             "M's, where cvxpy's certify 0.101 (4.484)")))])
@pytest.mark.slow
def test_fast_at_least_as_tight_as_cvxpy(name, freqs):
    st, Mw, p, m = _case(name, freqs)
    fast, ref = DGProblem(st, p, m), DGProblem(st, p, m, solver="cvxpy-clarabel")
    for M in Mw:
        a, b = fast.upper_bound(M), ref.upper_bound(M)
        lb = worst_case_gain_lower_bound(M, st, p, m).value
        ok, val = check_certificate(M, st, a.certificate)
        assert ok and val <= a.value
        assert a.value <= b.value * (1 + 1e-4)
        assert a.value >= lb


def test_small_gain_bound_reaches_the_optimum():
    """A gain of 1e-2 (gamma^2 ~ 1e-4) is solved to the optimum, not to a tolerance absolute in
    gamma^2.  Req3's first noise column at 10.6 rad/s: the local search's lower bound of the
    worst-case gain is 9.155e-3, Clarabel's D-G bound 9.156e-3, so the D-G optimum lies within
    1e-4 of the lower bound; the fast solver's bound must be within 1e-3 of it (its tolerance is
    1e-4 relative), where a tolerance absolute in gamma^2 gave 1.117e-2."""
    from vvbench.mu import Sweeper

    col = vvbench.problem("req3/theta=0deg@optimal").lft[:, 0]
    n_out = col.shape[0]
    fast = Sweeper(col, dg=DGProblem(col.structure, n_out, 1))
    M = fast.matrix(10.6)
    got = fast.solve(M, 10.6).value
    lb = worst_case_gain_lower_bound(M, col.structure, n_out, 1).value
    assert lb <= got <= (1 + 1e-3) * lb


def test_clarabel_direct_is_certified():
    st, Mw, p, m = _case("req2/theta=-15deg", [11.73])
    a = DGProblem(st, p, m, solver="clarabel-direct").upper_bound(Mw[0])
    assert check_certificate(Mw[0], st, a.certificate)[0]
    assert a.value <= 1.5004 * (1 + 1e-3)


def test_random_matrices_fast_vs_cvxpy():
    rng = np.random.default_rng(3)
    s = blocks(("real", 3), ("real", 1), ("complex", 2), ("full", 2))
    fast, ref = DGProblem(s, 2, 2), DGProblem(s, 2, 2, solver="cvxpy-clarabel")
    for _ in range(3):
        M = rng.standard_normal((10, 10)) + 1j * rng.standard_normal((10, 10))
        M[:8, :8] *= 0.1
        a, b = fast.upper_bound(M), ref.upper_bound(M)
        assert check_certificate(M, s, a.certificate)[0]
        assert a.value <= b.value * (1 + 1e-4)
        assert a.value >= worst_case_gain_lower_bound(M, s, 2, 2).value


def test_warm_start_from_previous_frequency():
    st, Mw, p, m = _case("req2/theta=-15deg", [11.73, 11.8])
    prob = DGProblem(st, p, m)
    first = prob.upper_bound(Mw[0])
    cheap = refine_certificate(Mw[1], first.certificate)
    assert check_certificate(Mw[1], st, cheap)[0]
    again = prob.upper_bound(Mw[1], start=first.certificate)
    assert again.value <= cheap.value
    # neighbouring frequency: the old scalings are already within 1 %
    assert cheap.value <= again.value * 1.01


@pytest.mark.parametrize("n_out, n_in", [(0, 0), (1, 1)])
def test_schur_complements_are_the_trace_formula(n_out, n_in):
    """Both Schur complements of the interior point method (the LMI's, gathered from its
    coefficients as congruences of elementary matrices; the D >= floor block's, gathered from
    its elementary matrices) equal the definition
    ``H_kj = Re tr(F_k Z F_j S^-1)`` on random positive definite Z and S, to rounding (1e-12
    relative; the entries are sums of ~10^3 products of O(1) numbers)."""
    from vvbench.mu.ipm import _ElementaryBlock, ipm_blocks
    from vvbench.mu.lmi_basis import LMIBasis

    # repeated real scalars (D and G), a scalar, a repeated complex scalar and a full block
    st = blocks(("real", 3), ("real", 1), ("complex", 2), ("full", 2))
    rng = np.random.default_rng(3)
    B = LMIBasis(st, n_out, n_in)
    N = rng.standard_normal((B.nz, B.nw)) + 1j * rng.standard_normal((B.nz, B.nw))
    sdp = ipm_blocks(B, *B.matrices(N), 1e-6, N)
    assert all(isinstance(blk, _ElementaryBlock) for blk in sdp)
    for blk in sdp:
        m = len(blk.F0)
        Z, S = (X @ X.conj().T + np.eye(m) for X in
                (rng.standard_normal((m, m)) + 1j * rng.standard_normal((m, m)) for _ in range(2)))
        V = np.linalg.inv(S)
        k = rng.choice(len(blk.F), size=min(40, len(blk.F)), replace=False)
        want = np.real(np.einsum("kab,bc,jcd,da->kj", blk.F[k], Z, blk.F[k], V))
        got = blk.schur(Z, V)[np.ix_(k, k)]
        assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()


@pytest.mark.parametrize("n_out, n_in", [(0, 0), (2, 1)])
def test_lifted_coefficients_are_congruences_of_elementary_matrices(n_out, n_in):
    """``A_k = Phi^H E_k Phi`` with ``Phi = [N; I]`` for every coordinate, on a random ``N`` (to
    rounding of O(1) sums), and each ``E_k`` has at most four nonzero entries here (an
    off-diagonal coordinate of a repeated scalar's D: an entry and its transpose in each of the
    two diagonal blocks; of its G: in each off-diagonal block; the 2 x 2 full block's D: its
    identity in both diagonal blocks)."""
    from vvbench.mu.lmi_basis import LMIBasis

    st = blocks(("real", 3), ("real", 1), ("complex", 2), ("full", 2))
    rng = np.random.default_rng(5)
    B = LMIBasis(st, n_out, n_in)
    N = rng.standard_normal((B.nz, B.nw)) + 1j * rng.standard_normal((B.nz, B.nw))
    C, A = B.matrices(N)
    a, b, E = B.lifted()
    Phi = np.vstack([N, np.eye(B.nw)])
    for k in range(B.n):
        Ek = np.zeros((B.nz + B.nw,) * 2, complex)
        row = E.getrow(k).toarray()[0]
        Ek[a, b] = row
        assert np.count_nonzero(row) <= 4
        assert np.abs(Phi.conj().T @ Ek @ Phi - A[k]).max() <= 1e-12 * max(1.0, np.abs(A[k]).max())


def test_single_thread_blas_limits_the_blas_and_restores_it():
    """Inside the block the BLAS libraries of the process (numpy's and scipy's OpenBLAS
    here) run one thread; after it, each has its previous count again.  The count is set
    to two first, so that the test does not pass on a BLAS that already runs one thread;
    a library built single-threaded (SCS's own OpenBLAS) stays at one and is left out."""
    from threadpoolctl import threadpool_info, threadpool_limits

    from vvbench.mu.ipm import single_thread_blas

    def counts():
        return {i["filepath"]: i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}

    with threadpool_limits(limits=2, user_api="blas"):
        before = counts()
        raised = [k for k, v in before.items() if v == 2]
        assert raised, f"no BLAS runs two threads: {before}"
        with single_thread_blas():
            inside = counts()
            assert [inside[k] for k in raised] == [1] * len(raised)
        assert counts() == before
