"""vvbench.analysis.worst_case_search: a known worst case, settings, and the wcsearch analyzer."""

import numpy as np
import pytest

import vvbench
from vvbench import Budget
from vvbench.analysis import worst_case_search
from vvbench.harness.verification import verify

from ..toys import ResonantToy as Toy


def test_finds_the_known_worst_corner():
    toy = Toy()
    r = worst_case_search(toy, Budget(time_limit_s=30, max_evaluations=400, seed=0))
    zeta = 0.05
    truth = 2.0 / (4.0 * 2 * zeta * np.sqrt(1 - zeta ** 2))
    assert r.lower_bound == pytest.approx(truth, rel=1e-8)  # the band norm's certificate and the peak
    assert r.witness["parameters"] == {"k": pytest.approx(2.0), "zeta": pytest.approx(0.05)}
    assert r.witness["frequency"] == pytest.approx(2 * np.sqrt(1 - 2 * zeta ** 2), rel=1e-6)
    assert 0 < r.evaluations <= 400


@pytest.mark.parametrize("kw, match", [({"angles": 0}, "angles must be an integer >= 1, got 0"),
                                       ({"local_starts": 1.5}, "local_starts must be an integer"),
                                       ({"screen_frequencies": 1}, "screen_frequencies must be")])
def test_bad_settings_are_one_line_errors(kw, match):
    with pytest.raises(ValueError, match=match):
        worst_case_search(Toy(), Budget(time_limit_s=1), **kw)


def test_a_screening_cut_short_still_gives_its_best_point_exactly():
    """Out of time before the screening ends (a deadline already past: whatever the machine's load),
    the search still evaluates its best screened point exactly and says that time ran out."""
    toy = Toy()
    r = worst_case_search(toy, Budget(time_limit_s=1e-6, seed=0))
    assert r.lower_bound is not None and np.isfinite(r.lower_bound)
    assert r.messages and r.messages[0].startswith("screened ") and r.messages[0].endswith("time ran out")
    # the corners are screened first, and the worst one is the closed-form worst case
    zeta = 0.05
    assert r.lower_bound == pytest.approx(2.0 / (4.0 * 2 * zeta * np.sqrt(1 - zeta ** 2)), rel=1e-8)
    assert r.witness["parameters"] == {"k": pytest.approx(2.0), "zeta": pytest.approx(0.05)}


def test_the_wcsearch_analyzer_is_the_search():
    from vvbench_plugins.wcsearch import WorstCaseSearch

    p = vvbench.problem("req3/theta=180deg")
    budget = Budget(time_limit_s=60, max_evaluations=600, seed=4)
    a, b = WorstCaseSearch().run(p, budget), worst_case_search(p, budget)
    assert (a.lower_bound, a.witness, a.evaluations, a.messages) == (b.lower_bound, b.witness, b.evaluations,
                                                                     b.messages)
    # systune's worst-case variance 0.1223 at theta = 180 deg (the vertex baseline's 0.12232)
    assert a.lower_bound >= 0.1223 and verify(p, a).lower_bound_verified


def test_two_workers_find_the_same_worst_corner_within_the_evaluations():
    """The screening and the local starts shared by two forked workers: the same worst case,
    every worker's evaluations counted, the cap kept."""
    toy = Toy()
    one = worst_case_search(toy, Budget(time_limit_s=30, max_evaluations=400, seed=0))
    two = worst_case_search(toy, Budget(time_limit_s=30, max_evaluations=400, seed=0, workers=2))
    assert two.lower_bound == pytest.approx(one.lower_bound, rel=1e-8)
    assert two.witness["parameters"] == {"k": pytest.approx(2.0), "zeta": pytest.approx(0.05)}
    # the screening is half the cap (200 candidates), half of them in the forked worker
    assert 200 < two.evaluations <= 400
