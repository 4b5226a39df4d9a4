"""prob-mu on the paper's probabilistic problems: the guaranteed interval reached in a budget.

Run: python -m pytest benchmarks/bench_probmu.py --benchmark-only -o addopts=""
(``PROBMU_SECONDS`` sets the budget per problem, default 300 s, the budget of the README's prob-mu run.)
"""

import os

import pytest

import vvbench
from vvbench import Budget
from vvbench_plugins.probmu import ProbMu

SECONDS = float(os.environ.get("PROBMU_SECONDS", "300"))
CASES = ["req2:loop2:band=11-12@initial", "req2:loop1@optimal", "req2:loop2@optimal",
         "req2:loop3@optimal", "req2:band=11-12@initial"]


@pytest.mark.parametrize("pid", CASES)
def test_probmu_interval(benchmark, pid):
    p = vvbench.problem(pid)
    r = benchmark.pedantic(lambda: ProbMu().run(p, Budget(time_limit_s=SECONDS, seed=0)), rounds=1,
                           iterations=1)
    pr = r.probability
    cert = r.certificate["certificate"] if r.certificate["kind"] == "folded" else r.certificate
    benchmark.extra_info.update(lower=pr.lower, upper=pr.upper, width=pr.upper - pr.lower,
                                boxes=len(cert["boxes"]), messages=r.messages)
    assert 0.0 <= pr.lower <= pr.upper <= 1.0
