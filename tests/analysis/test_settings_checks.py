"""vvbench.analysis's checks of settings, and the shipped analyzers refusing bad ones when built."""

import math

import numpy as np
import pytest

from vvbench.analysis import check_choice, check_count, check_flag, check_number, check_power_of_two
from vvbench.lft import check_marginals


def test_accepted_values_come_back_typed():
    assert check_count("n", np.int64(3)) == 3 and type(check_count("n", np.int64(3))) is int
    assert check_count("n", None, none="no limit") is None
    assert check_number("tol", 1) == 1.0 and type(check_number("tol", 1)) is float
    assert check_number("rel", 0.5, low=0, high=1, low_open=True, high_open=True) == 0.5
    assert check_power_of_two("angle_boxes", 8) == 8
    assert check_flag("fold", False) is False
    assert check_choice("route", "cover", ("cover", "dissipation")) == "cover"
    assert check_marginals(None) == {} and check_marginals({"k": ["normal", 0.3]}) == {"k": ["normal", 0.3]}


@pytest.mark.parametrize("call, message", [
    (lambda: check_count("n", 0), "n must be an integer >= 1, got 0"),
    (lambda: check_count("n", True), "n must be an integer >= 1, got True"),
    (lambda: check_count("n", 2.0), "n must be an integer >= 1, got 2.0"),
    (lambda: check_count("n", "abc", none="no limit"), "n must be an integer >= 1 or null (no limit), got 'abc'"),
    (lambda: check_count("k", -1, 0, note=" (0: none)"), "k must be an integer >= 0 (0: none), got -1"),
    (lambda: check_number("tol", -0.1, low=0), "tol must be a finite number >= 0, got -0.1"),
    (lambda: check_number("tol", math.nan, low=0), "tol must be a finite number >= 0, got nan"),
    (lambda: check_number("tol", math.inf), "tol must be a finite number, got inf"),
    (lambda: check_number("tol", "0.1"), "tol must be a finite number, got '0.1'"),
    (lambda: check_number("rel", 1, low=0, high=1, high_open=True), "rel must be a finite number in [0, 1), got 1"),
    (lambda: check_number("x", 3, high=2), "x must be a finite number <= 2, got 3"),
    (lambda: check_power_of_two("angle_boxes", 3), "angle_boxes must be a power of two >= 1 (1, 2, 4, 8, ...), got 3"),
    (lambda: check_power_of_two("angle_boxes", 0), "got 0"),
    (lambda: check_flag("fold", 1), "fold must be true or false, got 1"),
    (lambda: check_choice("route", "lmi", ("cover", "dissipation")), "route must be one of cover, dissipation, got 'lmi'"),
    (lambda: check_choice("n", True, (1, 2)), "n must be one of 1, 2, got True"),
    (lambda: check_marginals("notjson"), "marginals must be a mapping of parameter names to marginals"),
    (lambda: check_marginals({"mB": ["weird", 1]}), "parameter 'mB': marginal ['weird', 1] is not"),
    (lambda: check_marginals({"mB": ["normal", -5]}), "parameter 'mB': a normal needs sd > 0, got -5"),
    (lambda: check_marginals({3: "uniform"}), "a parameter name must be a string, got 3"),
])
def test_a_bad_value_is_one_line_naming_it(call, message):
    with pytest.raises(ValueError) as e:
        call()
    assert message in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("module, cls, settings, message", [
    ("probmu", "ProbMu", {"target_width": -1}, "target_width must be a finite number in [0, 1]"),
    ("probmu", "ProbMu", {"marginals": [1, 2]}, "marginals must be a mapping"),
    ("montecarlo", "MonteCarlo", {"marginals": {"mB": ["normal", -5]}}, "a normal needs sd > 0"),
    ("mulmi", "MuLMI", {"angle_boxes": 0}, "angle_boxes must be a power of two"),
    ("mubnb", "MuBnB", {"angle_boxes": 3}, "angle_boxes must be a power of two"),
    ("mubnb", "MuBnB", {"max_boxes": "abc"}, "max_boxes must be an integer >= 1 or null"),
    ("mugrid", "MuGrid", {"tol": -1.0}, "tol must be a finite number >= 0"),
    ("h2bound", "H2Bound", {"route": "foo"}, "route must be one of cover, dissipation"),
    ("h2bound", "H2Bound", {"split_first": 5}, "split_first must be parameter names"),
])
def test_the_shipped_analyzers_refuse_a_bad_setting_when_built(module, cls, settings, message):
    """Built from settings, as the harness does when it plans a campaign: refused there, in one line."""
    import importlib

    analyzer = getattr(importlib.import_module(f"vvbench_plugins.{module}"), cls)
    with pytest.raises(ValueError) as e:
        analyzer.from_settings(settings)
    assert message in str(e.value) and "\n" not in str(e.value)
