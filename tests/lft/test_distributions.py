"""Parameter distributions: exact box probabilities and sampling."""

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
