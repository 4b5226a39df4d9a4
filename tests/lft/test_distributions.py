"""Parameter distributions: exact box probabilities and sampling."""

import json
import math

import numpy as np
import pytest
from scipy import stats

from vvbench.lft import Distribution, Parameter

K = Parameter("k", 1.0, 0.0, 2.0)
TH = Parameter("theta", 0.0, -math.pi, math.pi, "rad", "tan4")


def test_uniform_box_probability_is_the_volume_fraction():
    d = Distribution([K, TH])
    assert d.box_probability({"k": (0.5, 1.0), "theta": (0.0, math.pi / 2)}) == pytest.approx(0.25 * 0.25, rel=1e-14)
    assert d.box_probability({}) == 1.0


def test_truncated_normal_mass_matches_scipy_truncnorm():
    sd = 0.5
    d = Distribution([K], {"k": ("normal", sd)})
    a, b = (0.0 - 1.0) / sd, (2.0 - 1.0) / sd
    ref = stats.truncnorm(a, b, loc=1.0, scale=sd)
    assert d.box_probability({"k": (1.2, 1.7)}) == pytest.approx(ref.cdf(1.7) - ref.cdf(1.2), rel=1e-12)


def test_sampling_follows_the_marginal():
    """A Kolmogorov-Smirnov test at the 1e-3 level on 20 000 draws: a correct
    sampler fails it with probability 1e-3, a wrong one (e.g. untruncated) always."""
    rng = np.random.default_rng(0)
    d = Distribution([K], {"k": stats.expon(scale=0.7)})
    x = d.sample(20000, rng)["k"]
    assert x.min() >= 0.0 and x.max() <= 2.0
    trunc = stats.truncexpon(b=2.0 / 0.7, scale=0.7)
    assert stats.kstest(x, trunc.cdf).pvalue > 1e-3


def test_bad_marginals():
    with pytest.raises(ValueError, match="unknown parameters"):
        Distribution([K], {"q": "uniform"})
    with pytest.raises(ValueError, match="not 'uniform'"):
        Distribution([K], {"k": "gaussian"})
    with pytest.raises(ValueError, match="no mass"):
        Distribution([K], {"k": stats.uniform(loc=5.0, scale=1.0)})


@pytest.mark.parametrize("spec", [("normal", 0.5), ["normal", 0.5, 1.3], stats.beta(2, 3, loc=0.0, scale=2.0),
                                  ["scipy", "gamma", {"a": 2.0, "scale": 0.4}], stats.expon(scale=0.7)])
def test_json_marginals_rebuild_the_same_probabilities(spec):
    d = Distribution([K, TH], {"k": spec})
    again = Distribution([K, TH], json.loads(json.dumps(d.to_json())))
    box = {"k": (0.3, 1.1), "theta": (0.0, 1.0)}
    assert again.box_probability(box) == d.box_probability(box)
    assert again.label == d.label != "uniform" and set(d.to_json()) == {"k"}


def test_a_normal_given_as_a_list_or_a_tuple_is_the_same():
    assert Distribution([K], {"k": ["normal", 0.5]}).to_json() == Distribution([K], {"k": ("normal", 0.5)}).to_json()
    assert Distribution([K]).label == "uniform" and Distribution([K]).to_json() == {}


def test_a_distribution_without_json_form_is_used_but_not_rebuilt_as_uniform():
    class Triangle:  # any cdf: F(x) = x^2 / 4 on [0, 2]
        def cdf(self, x):
            return np.clip(np.asarray(x, float), 0.0, 2.0) ** 2 / 4.0

    d = Distribution([K], {"k": Triangle()})
    assert d.box_probability({"k": (0.0, 1.0)}) == pytest.approx(0.25, rel=1e-14)
    assert d.to_json() == {"k": None} and "custom" in d.label
    with pytest.raises(ValueError, match="no JSON form"):
        Distribution([K], d.to_json())


@pytest.mark.parametrize("spec, match", [(["normal", "x"], "sd must be a finite number"),
                                         (["normal", -1.0], "sd > 0"),
                                         (["scipy", "nope", {}], "not a continuous distribution"),
                                         (["scipy", "beta", {"a": 2.0}], "is not a distribution"),
                                         (["scipy", "beta", [2, 3]], "must be a mapping")])
def test_bad_json_marginals_name_the_value(spec, match):
    with pytest.raises(ValueError, match=match):
        Distribution([K], {"k": spec})
