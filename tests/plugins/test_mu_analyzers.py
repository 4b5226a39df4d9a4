"""mu-grid, mu-lmi, mu-bnb: conformance, the paper's worst cases, and certified upper bounds."""

import re

import pytest

import vvbench
from vvbench import Budget, check_analyzer
from vvbench.harness.certificates import CERTIFIED, check_certificates
from vvbench.harness.registry import load_registry
from vvbench.harness.verification import verify
from vvbench_plugins.dgcheck import vvbench_check_certificate
from vvbench_plugins.mubnb import MuBnB
from vvbench_plugins.mugrid import MuGrid
from vvbench_plugins.mulmi import MuLMI

# Cheap problems on which every mu analyzer finishes: req1 at theta = 90 deg is
# certified by balanced scalings alone; req3 (H2) is declined.
CHEAP = ["req1/theta=90deg", "req3"]
# The verified worst case of req1/theta=90deg (tests/benchmark/test_reference_results.py::test_req1_worst_case_is_not_at_dc).
REQ1_90_WORST = 1.000197


# Runs are bounded by evaluations (search points, D-G solves and reused certificates), so that
# what they reach does not depend on the machine's load; the time limit only guards against a hang.
GUARD_S = 1800.0


def bounds(cls, pid, max_evaluations=20_000, workers=1, **settings):
    p = vvbench.problem(pid)
    r = cls(**settings).run(p, Budget(time_limit_s=GUARD_S, max_evaluations=max_evaluations, seed=5,
                                      workers=workers))
    v = verify(p, r)
    assert v.lower_bound_verified and not v.refuted, v
    assert r.upper_bound is not None, r.messages
    # through the harness, which checks a folded certificate's fold before dgcheck checks its inside
    hook = load_registry(extra=["vvbench_plugins.dgcheck"], entry_points=False).hook
    status, messages, _, _ = check_certificates(hook, p, r, GUARD_S)
    assert status == CERTIFIED, messages
    assert r.upper_bound >= r.lower_bound
    return r


@pytest.mark.parametrize("cls", [MuGrid, MuLMI, MuBnB])
def test_conformance(cls):
    check_analyzer(cls, problems=CHEAP, time_limit_s=30.0)


@pytest.mark.parametrize("cls", [MuGrid, MuLMI, MuBnB])
def test_req3_declined(cls):
    assert not cls().supports(vvbench.problem("req3"))


def test_grid_declines_the_full_set_and_lmi_the_family():
    assert not MuGrid().supports(vvbench.problem("req2"))
    assert MuGrid().supports(vvbench.problem("req2/grid72"))
    assert not MuLMI().supports(vvbench.problem("req2/grid72"))


@pytest.mark.parametrize("cls", [MuGrid, MuLMI, MuBnB])
def test_req1_theta90_bounds_bracket_the_verified_violation(cls):
    # The paper's lower bounds on req1/grid72 stay below 1 (docs/benchmark.md, section 8.1); this member violates
    # the requirement (1.000197 at 0.2113 rad/s), and the certified bound brackets it.
    r = bounds(cls, "req1/theta=90deg")
    assert r.lower_bound <= r.upper_bound
    assert REQ1_90_WORST * (1 - 1e-6) <= r.lower_bound
    # each analyzer certifies max(lower bound x (1 + its tol), local D-G bound)
    assert REQ1_90_WORST <= r.upper_bound <= (1 + cls().tol) * r.lower_bound * (1 + 1e-9)
    assert 0.1 < r.witness["frequency"] < 0.4


@pytest.mark.slow
def test_grid_member_reproduces_the_paper_worst_case():
    r = bounds(MuGrid, "req2/theta=-15deg")
    assert r.lower_bound >= 1.5003  # docs/benchmark.md, section 8: 1.5003 at 11.7146 rad/s (wcgain), 1.5004 (SMAC)
    assert abs(r.witness["frequency"] - 11.72) < 0.05
    assert r.upper_bound <= 1.01 * r.lower_bound


@pytest.mark.slow
def test_bnb_splits_and_its_tree_certificate_checks():
    """A tolerance no box reaches (0; on req2 at theta = 165 deg the D-G bound stays 1e-3
    above the worst case near 11.72 rad/s): mu-bnb splits until its box limit (root +
    2 splits = 5 boxes), and the split tree, rebuilt by dgcheck from the box and the
    split points alone, must hold."""
    p = vvbench.problem("req2/theta=165deg")
    r = MuBnB(tol=0.0, max_boxes=5).run(p, Budget(time_limit_s=GUARD_S, max_evaluations=20_000, seed=2))
    assert any(m.startswith("5 boxes explored, 3 leaves") for m in r.messages), r.messages
    v = verify(p, r)
    assert v.lower_bound_verified and not v.refuted
    assert r.certificate["kind"] == "dg-boxes" and "split" in r.certificate["tree"]
    ok, why = vvbench_check_certificate(problem=p, result=r)
    assert ok, why
    assert 1.5003 <= r.lower_bound <= r.upper_bound <= 1.002 * r.lower_bound


@pytest.mark.slow
def test_lmi_full_set_req1_below_smac():
    """Req1 on the full set (theta included): an upper bound <= 1.05, far below SMAC's
    1.2092 (docs/benchmark.md, section 8), certified on every box of the angle partition,
    the boxes shared by two workers (the second half covered in a forked process).  The bound
    is of the folded problem (theta on one period), the harness checking the fold."""
    r = bounds(MuLMI, "req1", workers=2)
    assert r.certificate["kind"] == "folded" and r.certificate["problem"] == "req1@optimal#folded"
    assert r.certificate["certificate"]["kind"] == "dg-boxes"
    assert "bounded on one period: req1@optimal#folded (26 parameter channels, 34 unfolded)" in r.messages
    # the slack asked for (0.1 %) over the lower bound: no local D-G bound exceeds it here
    assert r.upper_bound <= (1 + MuLMI().tol) * r.lower_bound * (1 + 1e-9)
    assert any(m.startswith("16 of 16 boxes certified") for m in r.messages), r.messages
    assert REQ1_90_WORST * (1 - 1e-6) <= r.lower_bound <= r.upper_bound <= 1.05


@pytest.mark.slow
def test_bnb_bounds_the_full_set_on_one_period():
    """mu-bnb on Req1's full set folds it by default: its tree is of the folded problem, the fold
    checked by the harness; the bound closes within its tol (1e-3) of its own lower bound and is
    not below the worst case known (docs/benchmark.md, section 8)."""
    r = bounds(MuBnB, "req1")
    assert r.certificate["kind"] == "folded" and r.certificate["problem"] == "req1@optimal#folded"
    assert r.certificate["certificate"]["kind"] == "dg-boxes"
    assert "bounded on one period: req1@optimal#folded (26 parameter channels, 34 unfolded)" in r.messages
    assert REQ1_90_WORST * (1 - 1e-6) <= r.upper_bound <= (1 + MuBnB().tol) * r.lower_bound * (1 + 1e-9)


@pytest.mark.slow
def test_grid_with_two_workers_certifies_every_member():
    """budget.workers = 2: the second half of the members is covered in a forked worker;
    the family's bounds are those of one process (req1/grid72: 1.000197, 1.001197)."""
    p = vvbench.problem("req1/grid72")
    r = MuGrid().run(p, Budget(time_limit_s=GUARD_S, max_evaluations=40_000, seed=5, workers=2))
    assert "upper bounds certified on 72 of 72 members (2 workers)" in r.messages
    v = verify(p, r)
    assert v.lower_bound_verified and not v.refuted
    assert len(r.members) == 72 and all(m.upper_bound is not None for m in r.members.values())
    assert REQ1_90_WORST * (1 - 1e-6) <= r.lower_bound <= r.upper_bound <= 1.001 * r.lower_bound * (1 + 1e-9)
    for key in (p.members[0].id, p.members[-1].id):  # one member of each process, checked alone
        m = r.members[key]
        ok, why = vvbench_check_certificate(problem=vvbench.problem(key), result=m)
        assert ok, why


@pytest.mark.parametrize("tol", [-0.1, float("nan"), float("inf")])
def test_a_tolerance_that_certifies_nothing_is_a_one_line_error(tol):
    """A negative, NaN or infinite slack: refused before any solve, naming the value."""
    with pytest.raises(ValueError, match=r"tol must be a finite number >= 0 .*got"):
        MuGrid(tol=tol).run(vvbench.problem("req1/theta=90deg"), Budget(time_limit_s=GUARD_S, max_evaluations=50))


def test_lmi_bounds_the_box_as_given_without_the_fold():
    """fold=false: no folded problem, and a fold setting that is not a boolean is refused by name.
    (40 evaluations: not every box of the whole circle certified, so no bound.)"""
    p = vvbench.problem("req1")
    r = MuLMI(fold=False).run(p, Budget(time_limit_s=GUARD_S, max_evaluations=40, seed=5))
    assert not any("one period" in m for m in r.messages), r.messages
    assert any(re.match(r"\d+ of 16 boxes certified", m) for m in r.messages), r.messages
    assert r.certificate is None and r.upper_bound is None
    with pytest.raises(ValueError, match="fold must be true or false, got 'yes'"):
        MuLMI(fold="yes").run(p, Budget(time_limit_s=GUARD_S, max_evaluations=40))
