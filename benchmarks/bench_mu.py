"""Speed of the per-frequency D-G kernel: fast IPM vs cvxpy compiled from scratch.

Run: python -m pytest benchmarks/bench_mu.py --benchmark-only -o addopts=""

The benchmark's real matrices: ``req2/theta=-15deg`` (18 real repetitions +
3x3 performance block) at 11.73 rad/s, and the full ``req2`` set (34
repetitions, theta 16).  "from scratch": the reference formulation
(:mod:`vvbench.mu.reference`, ``DGProblem(..., solver="cvxpy-clarabel")``)
built and solved per frequency.
"""

import numpy as np
import pytest

import vvbench
from vvbench.mu import DGProblem, check_certificate

CASES = {"18": "req2/theta=-15deg", "34": "req2"}
_CACHE = {}


def _case(key):
    if key not in _CACHE:
        st, Mw = vvbench.problem(CASES[key]).lft.frequency_lft([11.73])
        _CACHE[key] = st, Mw[0]
    return _CACHE[key]


@pytest.mark.parametrize("key", ["18", "34"])
def test_dg_fast_ipm(benchmark, key):
    s, M = _case(key)
    prob = DGProblem(s, 3, 3)
    res = benchmark.pedantic(lambda: prob.upper_bound(M), rounds=10 if key == "18" else 3,
                             iterations=1)
    benchmark.extra_info.update(value=res.value, status=res.status)
    if key == "18":  # on the full set neither path certifies a finite bound yet
        assert check_certificate(M, s, res.certificate)[0]


def test_dg_fast_ipm_loop_box(benchmark):
    """One worst-case gain SDP of prob-mu's size: the folded loop-2 problem (26 parameter
    channels) restricted to a small box near its violating set, at 11.6 rad/s (a bound of
    about 1.12, proved below the requirement's 1.5)."""
    lfr = vvbench.problem("req2:loop2:band=11-12@initial").folded.lft.restrict(
        {"JByy": (40.0, 41.0), "w1": (5.0, 5.07), "w3": (35.0, 35.9), "theta": (1.2, 1.25)})
    st, Mw = lfr.frequency_lft([11.6])
    prob = DGProblem(st, *lfr.shape)
    res = benchmark.pedantic(lambda: prob.upper_bound(Mw[0]), rounds=20, iterations=1)
    benchmark.extra_info.update(value=res.value, status=res.status)
    assert check_certificate(Mw[0], st, res.certificate)[0] and res.value < 1.5


@pytest.mark.parametrize("key", ["18", "34"])
def test_dg_cvxpy_from_scratch(benchmark, key):
    s, M = _case(key)
    res = benchmark.pedantic(lambda: DGProblem(s, 3, 3, solver="cvxpy-clarabel").upper_bound(M),
                             rounds=3 if key == "18" else 1, iterations=1)
    benchmark.extra_info.update(value=res.value, status=res.status)
    if key == "18":
        assert np.isfinite(res.value)


@pytest.mark.parametrize("key", ["18"])
def test_fast_as_tight_as_cvxpy(key):
    s, M = _case(key)
    a = DGProblem(s, 3, 3).upper_bound(M)
    b = DGProblem(s, 3, 3, solver="cvxpy-clarabel").upper_bound(M)
    assert check_certificate(M, s, a.certificate)[0]
    assert a.value <= b.value * (1 + 1e-4)


@pytest.mark.parametrize("pid", ["req2/theta=165deg", "req1/theta=90deg"])
def test_band_cover_of_a_grid_member(benchmark, pid):
    """One member of mu-grid: the D-G cover of the whole band at the level of its
    verified worst case (from the search) times 1.001: what mu-grid pays per member."""
    import math

    from vvbench import Budget
    from vvbench.analysis import certify, worst_case_search

    p = vvbench.problem(pid)
    lower = worst_case_search(p, Budget(time_limit_s=10, seed=0))
    res, cover = benchmark.pedantic(lambda: certify(p, lower, math.inf), rounds=3, iterations=1)
    benchmark.extra_info.update(upper=res.upper_bound, lower=res.lower_bound, solves=cover.solves,
                                reused=cover.reused, intervals=len(cover.intervals))
    assert cover.complete and res.upper_bound <= 1.001 * res.lower_bound * (1 + 1e-9)


def test_dg_fast_ipm_mu_at_level(benchmark):
    """One robust stability SDP (mu of ``M11`` alone at the level 1/2, as a stability cover
    solves it) on the full ``req2`` set (34 repetitions) restricted to theta in [0, 45] deg."""
    lfr = vvbench.problem("req2").lft.restrict({"theta": (0.0, np.pi / 4)})
    st = lfr.structure
    M = lfr.frequency_lft([9.0])[1][0][: st.cols, : st.rows]
    prob = DGProblem(st)
    res = benchmark.pedantic(lambda: prob.at_level(M, 0.5), rounds=5, iterations=1)
    benchmark.extra_info.update(value=res.value, status=res.status)
    assert res.value < 0.5
