import math

import numpy as np
import pytest

from vvbench import ProbabilityBounds, Result
from vvbench.harness.result import MalformedResult


def test_round_trip_keeps_every_field():
    r = Result(lower_bound=np.float64(1.2), witness={"parameters": {"a": 1}, "frequency": 2.0},
               upper_bound=1.3, certificate={"kind": "x"}, probability=ProbabilityBounds(0, 0.1, 0.99),
               evaluations=7, messages=["hi"],
               members={"m": Result(upper_bound=2.0)})
    back = Result.from_dict(r.to_dict())
    assert back.lower_bound == 1.2 and back.witness["parameters"] == {"a": 1.0}
    assert back.probability == ProbabilityBounds(0.0, 0.1, 0.99)
    assert back.members["m"].upper_bound == 2.0 and back.messages == ["hi"]


@pytest.mark.parametrize("bad, why", [
    ({"lower_bound": 1.0}, "needs a witness"),
    ({"lower_bound": "lots", "witness": {"parameters": {}}}, "real number"),
    ({"upper_bound": math.nan}, "finite"),
    ({"upper_bound": True}, "real number"),
    ({"lower_bound": 1.0, "witness": {"parameters": {"a": 1}, "frequency": -1}}, ">= 0"),
    ({"evaluations": -1}, "evaluations"),
    ({"messages": "text"}, "messages"),
    ({"probability": {"lower": 0.5, "upper": 0.1}}, "probability"),
    ({"members": {"m": {"upper_bound": "x"}}}, "member m"),
    ({"bogus": 1}, "unknown result fields"),
])
def test_malformed_results_say_what_is_wrong(bad, why):
    with pytest.raises(MalformedResult, match=why):
        Result.from_dict(bad)


def test_to_dict_validates():
    with pytest.raises(MalformedResult):
        Result(lower_bound=1.0).to_dict()


@pytest.mark.parametrize("kwargs, msg", [
    ({"time_limit_s": 0}, "time_limit_s must be a finite number > 0 (seconds), got 0"),
    ({"time_limit_s": "10"}, "time_limit_s must be a finite number > 0 (seconds), got '10'"),
    ({"time_limit_s": float("nan")}, "time_limit_s must be a finite number > 0 (seconds), got nan"),
    ({"max_evaluations": 0}, "max_evaluations must be an integer >= 1 or null (no limit), got 0"),
    ({"max_evaluations": 2.5}, "max_evaluations must be an integer >= 1 or null (no limit), got 2.5"),
    ({"seed": "x"}, "seed must be an integer >= 0, got 'x'"),
    ({"workers": 0}, "workers must be an integer >= 1, got 0"), ({"workers": 1.5}, "workers must be an integer"),
    ({"memory_limit_mb": -5}, "memory_limit_mb must be a finite number > 0 (MB), got -5"),
])
def test_bad_budgets_say_what_is_wrong(kwargs, msg):
    from vvbench import Budget

    with pytest.raises(ValueError) as e:
        Budget(**kwargs)
    assert msg in str(e.value)
