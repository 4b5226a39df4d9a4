import pytest

import vvbench_testplugins as tp
from fakes import fake_problems
from vvbench import Analyzer, check_analyzer

# check_analyzer's runs are bounded by max_evaluations (20); the time limit only guards against a
# hang, so that the "ends within the time limit" check does not depend on the machine's load
HANG_GUARD_S = 30


def test_a_good_analyzer_passes():
    checks = check_analyzer(tp.Sampler, problems=fake_problems(), time_limit_s=HANG_GUARD_S)
    assert all(c.passed for c in checks) and len(checks) >= 8


@pytest.mark.parametrize("cls, failing", [
    (tp.Raises, "gives status ok"),
    (tp.FalseLowerBound, "gives status ok"),
    (tp.Garbage, "gives status ok"),
])
def test_a_broken_analyzer_is_told_what_fails(cls, failing):
    checks = check_analyzer(cls, problems=fake_problems()[:1], time_limit_s=HANG_GUARD_S, raise_on_failure=False)
    assert [c.name for c in checks if not c.passed and failing in c.name]


def test_unseeded_randomness_is_caught():
    import numpy as np
    from vvbench import Result

    class Unseeded(Analyzer):
        name = "unseeded"

        def run(self, problem, budget):
            rng = np.random.default_rng()
            return Result(upper_bound=float(10 + rng.uniform()))

    with pytest.raises(AssertionError, match="same seed"):
        check_analyzer(Unseeded, problems=fake_problems()[:1], time_limit_s=HANG_GUARD_S)


def test_not_an_analyzer():
    checks = check_analyzer(object, problems=[], raise_on_failure=False)
    assert not checks[0].passed and "Analyzer" in checks[0].message
