"""wcsearch: conformance, and the published worst cases reached within its default budget."""

import pytest

import vvbench
from vvbench import Budget, check_analyzer
from vvbench.harness.verification import verify
from vvbench_plugins.wcsearch import WorstCaseSearch

DEFAULT = Budget(time_limit_s=60.0, seed=7)


def test_conformance():
    check_analyzer(WorstCaseSearch)


@pytest.mark.parametrize(
    "pid, published",
    [
        ("req2", 1.5003),  # docs/benchmark.md, section 8: wcgain / SMAC lower bounds 1.5003 / 1.5004
        ("req1", 0.9999),  # SMAC's lower bound on the full set
        ("req3", 0.1223),  # systune's worst-case variance
    ],
)
def test_reaches_the_published_worst_case(pid, published):
    p = vvbench.problem(pid)
    r = WorstCaseSearch().run(p, DEFAULT)
    assert r.lower_bound >= published
    v = verify(p, r)
    assert v.lower_bound_verified and not v.refuted, v


@pytest.mark.slow
def test_reaches_the_published_worst_case_on_the_grid():
    p = vvbench.problem("req2/grid72")
    r = WorstCaseSearch().run(p, DEFAULT)
    assert r.lower_bound >= 1.5003
    assert r.witness["member"] in ("req2/theta=-15deg@optimal", "req2/theta=165deg@optimal")
    # how many members the screening reaches before its deadline depends on the
    # machine's load; the worst members are what must be found
    assert len(r.members) >= 24
    v = verify(p, r)
    assert v.lower_bound_verified and not v.refuted, v
