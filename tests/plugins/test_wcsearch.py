"""wcsearch: conformance, and the published worst cases reached within an evaluation budget."""

import pytest

import vvbench
from vvbench import Budget, check_analyzer
from vvbench.harness.verification import verify
from vvbench_plugins.wcsearch import WorstCaseSearch

# Bounded by evaluations, so that what a run reaches does not depend on the machine's load; the
# time limit only guards against a hang.  Half of a budget goes to the screening: 10 000 screen
# all 128 x 36 vertices and 256 random points and leave the local searches more than they use
# (~150 exact evaluations on req1 and req2, ~1000 on req3).
HANG_GUARD_S = 600.0
BUDGET = Budget(time_limit_s=HANG_GUARD_S, max_evaluations=10_000, seed=7)
# on a family, a quarter of a budget is spread over the members' screening: here the 128 vertices of each
GRID_BUDGET = Budget(time_limit_s=HANG_GUARD_S, max_evaluations=4 * 72 * 128, seed=7)


def test_conformance():
    check_analyzer(WorstCaseSearch)


@pytest.mark.slow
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
    r = WorstCaseSearch().run(p, BUDGET)
    assert r.lower_bound >= published
    v = verify(p, r)
    assert v.lower_bound_verified and not v.refuted, v


@pytest.mark.slow
def test_reaches_the_published_worst_case_on_the_grid():
    p = vvbench.problem("req2/grid72")
    r = WorstCaseSearch().run(p, GRID_BUDGET)
    assert r.lower_bound >= 1.5003
    assert r.witness["member"] in ("req2/theta=-15deg@optimal", "req2/theta=165deg@optimal")
    assert len(r.members) == 72 and r.evaluations <= GRID_BUDGET.max_evaluations
    assert "screened 72 of 72 members (128 points each)" in r.messages[0]
    v = verify(p, r)
    assert v.lower_bound_verified and not v.refuted, v
