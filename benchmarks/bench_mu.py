"""Speed of the per-frequency D-G kernel: compiled once (DPP) vs from scratch.

Run: python -m pytest benchmarks/bench_mu.py --benchmark-only -o addopts=""

Structures of the spacecraft benchmark (SPEC.md section 4, NOTES.md): the
theta grid member (mB 3, JBxx/JByy/JBzz 1 each, w1..w3 4 each: 18 real
repetitions) and the full set (+ theta 32: 50), each with a 3x3 performance
block (worst-case gain).  The matrices are frequency responses of a random
stable system with a contractive uncertainty channel, a stand-in of the same
sizes.
"""

import itertools

import numpy as np
import pytest

from vvbench.lft import Block, BlockStructure
from vvbench.mu import DGProblem, check_certificate, frequency_response

REPS = {"18": [3, 1, 1, 1, 4, 4, 4], "50": [3, 1, 1, 1, 4, 4, 4, 32]}


def _case(key, n_freq=4, seed=0):
    reps = REPS[key]
    s = BlockStructure([Block(f"p{i}", "real", r) for i, r in enumerate(reps)])
    n, k = 12, s.rows
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.3) * np.eye(n)
    B = rng.standard_normal((n, k + 3))
    C = rng.standard_normal((k + 3, n))
    D = rng.standard_normal((k + 3, k + 3))
    B[:, :k] *= 0.3 / np.sqrt(k)
    C[:k] *= 0.3 / np.sqrt(k)
    D[:k, :k] *= 0.1 / k
    return s, frequency_response((A, B, C, D), np.linspace(0.5, 5, n_freq))


@pytest.mark.parametrize("key", ["18", "50"])
def test_dg_compiled_once(benchmark, key):
    s, Ms = _case(key)
    prob = DGProblem(s, 3, 3)
    freqs = itertools.cycle(Ms)
    prob.upper_bound(Ms[0])  # the first solve carries cvxpy's DPP set-up
    res = benchmark.pedantic(lambda: prob.upper_bound(next(freqs)), rounds=8 if key == "18" else 3,
                             iterations=1)
    assert np.isfinite(res.value)


@pytest.mark.parametrize("key", ["18", "50"])
def test_dg_from_scratch(benchmark, key):
    s, Ms = _case(key)
    freqs = itertools.cycle(Ms)
    res = benchmark.pedantic(lambda: DGProblem(s, 3, 3).upper_bound(next(freqs)),
                             rounds=3 if key == "18" else 1, iterations=1)
    assert np.isfinite(res.value)


@pytest.mark.parametrize("key", ["18"])
def test_compiled_as_tight_as_scratch(key):
    s, Ms = _case(key)
    prob = DGProblem(s, 3, 3)
    for M in Ms:
        a, b = prob.upper_bound(M), DGProblem(s, 3, 3).upper_bound(M)
        assert check_certificate(M, s, a.certificate)[0]
        assert a.value <= b.value * (1 + 1e-9)
