"""montecarlo: conformance, Clopper-Pearson coverage on known cases, the benchmark.

The exact per-sample norms are vvbench.analysis.Evaluator's (tests/analysis/test_evaluation.py).
"""

import math

import numpy as np
import pytest
from scipy import stats

import vvbench
from vvbench import LFR, Budget, Parameter, check_analyzer
from vvbench.harness.verification import verify
from vvbench_plugins.montecarlo import (MonteCarlo, MonteCarloLHS, MonteCarloNormal, clopper_pearson)

# The runs below are bounded by max_evaluations, and their assertions count on every sample being
# drawn; the time limit only guards against a hang (the time limit itself: test_time_limit_is_honoured).
HANG_GUARD_S = 600


@pytest.mark.parametrize("cls", [MonteCarlo, MonteCarloLHS, MonteCarloNormal])
def test_conformance(cls):
    check_analyzer(cls)


# ---------------------------------------------------------- Clopper-Pearson
def test_clopper_pearson_closed_forms():
    n = 50
    assert clopper_pearson(0, n) == (0.0, pytest.approx(1 - 0.025 ** (1 / n)))
    assert clopper_pearson(n, n) == (pytest.approx(0.025 ** (1 / n)), 1.0)
    lo, hi = clopper_pearson(10, 100)
    assert lo < 0.1 < hi
    with pytest.raises(ValueError):
        clopper_pearson(3, 2)


class Toy:
    """A one-parameter problem whose violation probability is known in closed form.

    ``kind="gain"``: ``k / (s + 1)``, ``k`` in [0, 2]; its band norm is ``k`` (at w = 0).
    ``kind="pole"``: ``1 / (s + c)``, ``c`` in [-0.5, 1.5]; norm ``1 / c``, unstable for ``c < 0``.
    """

    norm, band, fixed, is_family, members, id = "hinf", (0.0, 12.0), {}, False, (), "toy"

    def __init__(self, kind, bound):
        self.bound = bound
        plant = LFR.from_statespace(A=[[-1.0 if kind == "gain" else 0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        if kind == "gain":
            self.param = Parameter("k", 1.0, 0.0, 2.0)
            self.lft = LFR.parameter(self.param) @ plant
        else:
            self.param = Parameter("c", 0.5, -0.5, 1.5)
            self.lft = plant.feedback(LFR.parameter(self.param))
        self.parameters = (self.param,)
        self.parameter_names = (self.param.name,)

    def denormalize(self, d):
        return [{self.param.name: float(self.param.denormalize(x[0]))} for x in np.atleast_2d(d)]

    def truth(self, distribution):
        """P(norm > bound): P(k > b) for the gain, P(c < 1 / b) (unstable included) for the pole."""
        p = self.param
        if self.param.name == "k":
            edge, upper = self.bound, True
        else:
            edge, upper = 1.0 / self.bound, False
        if distribution == "uniform":
            cdf = (edge - p.low) / (p.high - p.low)
        else:
            sd = (p.high - p.low) / 6
            cdf = stats.truncnorm.cdf(edge, (p.low - p.nominal) / sd, (p.high - p.nominal) / sd,
                                      loc=p.nominal, scale=sd)
        return 1 - cdf if upper else cdf


@pytest.mark.parametrize("cls, kind, bound", [
    (MonteCarlo, "gain", 1.8),        # P = 0.1
    (MonteCarlo, "pole", 2.0),        # P = 0.5, half of it unstable
    (MonteCarloLHS, "gain", 1.9),     # P = 0.05
    (MonteCarloNormal, "gain", 1.5),  # P = 0.0062 (truncated normal tail)
])
def test_interval_coverage_on_a_known_probability(cls, kind, bound):
    toy = Toy(kind, bound)
    truth = toy.truth(cls().distribution)
    hits = 0
    for seed in range(200):
        r = cls().run(toy, Budget(time_limit_s=HANG_GUARD_S, max_evaluations=100, seed=seed))
        assert r.evaluations == 100 and r.probability.confidence == 0.95
        hits += r.probability.lower <= truth <= r.probability.upper
    assert hits >= 180  # nominal >= 95 %
    big = cls().run(toy, Budget(time_limit_s=HANG_GUARD_S, max_evaluations=20000, seed=12345))
    assert big.probability.lower <= truth <= big.probability.upper
    assert big.probability.upper - big.probability.lower < 0.02
    if kind == "pole":
        assert any("unstable" in m for m in big.messages)


@pytest.mark.parametrize("design", ["random", "lhs"])
def test_marginals_in_json_cover_their_own_probability(design):
    """k ~ Beta(2, 5) on [0, 2] (the range itself: no truncation): P(k > 1) = 1 - I_{1/2}(2, 5) = 7/64."""
    toy = Toy("gain", 1.0)
    spec = {"k": ["scipy", "beta", {"a": 2.0, "b": 5.0, "loc": 0.0, "scale": 2.0}]}
    truth = 7 / 64
    assert truth == pytest.approx(1 - stats.beta(2, 5).cdf(0.5), rel=1e-12)
    hits = 0
    for seed in range(200):
        r = MonteCarlo(design=design, marginals=spec).run(toy, Budget(time_limit_s=HANG_GUARD_S,
                                                                      max_evaluations=100, seed=seed))
        hits += r.probability.lower <= truth <= r.probability.upper
    assert hits >= 180  # nominal >= 95 %
    assert r.probability.distribution.startswith('marginals {"k": ["scipy", "beta"')


def test_marginals_and_a_normal_distribution_are_refused_together():
    with pytest.raises(ValueError, match="not both"):
        MonteCarlo(distribution="normal", marginals={"k": ["normal", 0.3]})
    with pytest.raises(ValueError, match="marginals must be a mapping"):
        MonteCarlo(marginals=["normal", 0.3])


def test_unstable_samples_are_violations_never_bounds():
    toy = Toy("pole", 2.0)
    r = MonteCarlo().run(toy, Budget(time_limit_s=HANG_GUARD_S, max_evaluations=400, seed=1))
    assert math.isfinite(r.lower_bound) and r.lower_bound > 2.0
    assert r.probability.lower > 0.25  # the unstable quarter alone


# -------------------------------------------------------------- the benchmark
def test_req2_result_is_verified_with_rate_and_probability():
    p = vvbench.problem("req2")
    r = MonteCarlo().run(p, Budget(time_limit_s=HANG_GUARD_S, max_evaluations=256, seed=5))
    assert r.evaluations == 256
    assert 1.3 < r.lower_bound < 1.5005
    assert r.probability is not None and 0 <= r.probability.lower <= r.probability.upper <= 1
    assert any("samples/s" in m for m in r.messages)
    v = verify(p, r)
    assert v.lower_bound_verified and not v.refuted


def test_req3_has_no_probability():
    p = vvbench.problem("req3")
    r = MonteCarlo().run(p, Budget(time_limit_s=HANG_GUARD_S, max_evaluations=64, seed=5))
    assert r.probability is None and r.witness["frequency"] is None
    assert verify(p, r).lower_bound_verified


def test_family_gives_per_member_results():
    p = vvbench.problem("req2/grid72")
    r = MonteCarloLHS().run(p, Budget(time_limit_s=HANG_GUARD_S, max_evaluations=72 * 8 * 2, seed=2))
    assert len(r.members) == 72 and all(m.evaluations == 16 for m in r.members.values())
    assert r.witness["member"] in r.members
    assert r.probability is not None and any("2 full rounds" in m for m in r.messages)
    v = verify(p, r)
    assert v.lower_bound_verified and not v.refuted


def test_the_members_of_a_family_share_one_distribution(monkeypatch):
    """The grid's members have the same parameters: their marginals are built once, not per member
    (freezing scipy's distributions per member took more than the suite's 5 s on the 1001-member grid)."""
    import vvbench_plugins.montecarlo as mc

    built = []

    class Counted(mc.Distribution):
        def __init__(self, *a, **kw):
            built.append(1)
            super().__init__(*a, **kw)

    monkeypatch.setattr(mc, "Distribution", Counted)
    p = vvbench.problem("req2/grid72")
    r = MonteCarloNormal().run(p, Budget(time_limit_s=HANG_GUARD_S, max_evaluations=72 * 8, seed=2))
    assert len(r.members) == 72 and len(built) == 1


def test_time_limit_is_honoured():
    import time

    p = vvbench.problem("req2/grid1001")
    t = time.monotonic()
    r = MonteCarlo().run(p, Budget(time_limit_s=4.0, seed=0))
    assert time.monotonic() - t < 4.0
    assert 0 < len(r.members) <= 1001
