"""prob-mu: conformance, closed-form probabilities on toys, the paper's loop-2 problem, Monte Carlo."""

import json

import numpy as np
import pytest

import vvbench
from vvbench import LFR, Budget, Parameter, check_analyzer
from vvbench_plugins.montecarlo import MonteCarlo
from vvbench_plugins._mu_sweep import Sweeper, cover_band
from vvbench_plugins.probmu import ProbMu, plot


def test_conformance():
    check_analyzer(ProbMu)


class BiproperToy:
    """``(s + k) / (s + 1)``, ``k`` in [0.5, 3]: band norm on [0, 12] is ``max(k, ~1)``, biproper.

    For a bound ``b > 1``, ``P(violation) = P(k > b) = (3 - b) / 2.5`` (uniform).
    """

    norm, band, fixed, is_family, members, id = "hinf", (0.0, 12.0), {}, False, (), "toy"

    def __init__(self, bound):
        self.bound = bound
        plant = LFR.from_statespace(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.param = Parameter("k", 1.0, 0.5, 3.0)
        self.lft = LFR.constant([[1.0]]) + (LFR.parameter(self.param) - 1.0) @ plant
        self.parameters = (self.param,)
        self.parameter_names = ("k",)

    def denormalize(self, d):
        return [{"k": float(self.param.denormalize(x[0]))} for x in np.atleast_2d(d)]

    def truth(self):
        return (self.param.high - self.bound) / (self.param.high - self.param.low)


class Fine(ProbMu):
    target_width = 1e-4


def test_toy_interval_contains_the_exact_probability_and_shrinks():
    toy = BiproperToy(2.0)
    widths = []
    for n in (20, 60, 400):
        r = Fine().run(toy, Budget(time_limit_s=30, max_evaluations=n, seed=1))
        pr = r.probability
        assert pr.confidence is None
        assert pr.lower <= toy.truth() <= pr.upper
        widths.append(pr.upper - pr.lower)
    assert widths[0] > widths[1] > widths[2] and widths[2] < 2e-3
    assert r.certificate["kind"] == "prob-boxes"
    json.dumps(r.certificate)
    assert any("undecided" in m for m in r.messages)


class FeedbackToy:
    """``k / (s + 1 - k)`` (``1 / (s + 1)`` in positive feedback with the gain ``k``), ``k`` uniform.

    The pole ``k - 1`` crosses into the right half-plane at ``k = 1``; the band
    norm of a stable point is its DC gain ``k / (1 - k)`` (``k >= 0``), so with
    the bound ``b`` the requirement fails for ``k > b / (1 + b)`` (unstable
    points included): ``P = (high - b / (1 + b)) / (high - low)``.
    """

    norm, band, fixed, is_family, members, id = "hinf", (0.0, 12.0), {}, False, (), "feedback-toy"

    def __init__(self, bound, low=-0.5, high=1.5):
        self.bound = bound
        plant = LFR.from_statespace(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.param = Parameter("k", 0.0, low, high)
        self.lft = (LFR.parameter(self.param) @ plant).feedback(sign=1.0)
        self.parameters = (self.param,)
        self.parameter_names = ("k",)

    def denormalize(self, d):
        return [{"k": float(self.param.denormalize(x[0]))} for x in np.atleast_2d(d)]

    def truth(self):
        t = self.bound / (1 + self.bound)
        return (self.param.high - t) / (self.param.high - self.param.low)


@pytest.mark.parametrize("high, stable", [(0.8, True), (1.2, False)])
def test_stability_cover_proves_exactly_the_robustly_stable_boxes(high, stable):
    """The pole ``k - 1`` of the feedback toy: robustly stable on ``[-0.5, high]`` iff ``high < 1``.

    At ``w = 0`` the real mu of the (real) ``M11`` is ``|M11(0)|``, 1 exactly at
    ``high = 1``; at ``w > 0`` it is 0 (a complex scalar), so everything
    rests on the cover's treatment of the band's end ``w = 0``.
    """
    lfr = FeedbackToy(1.0, low=-0.5, high=high).lft
    sweeper = Sweeper(lfr, stability=True)
    cover = cover_band(sweeper, (0.0, np.inf), 0.999)
    # a proof is a complete cover below 1 (at w = 0, where mu = 1.2 / 1.35... > 1, none exists for high > 1)
    assert (cover.complete and cover.value < 1.0) is stable
    if stable:
        assert cover.intervals[-1].hi == np.inf and min(iv.lo for iv in cover.intervals) == 0.0
        assert cover.value < 1.0 and all(iv.certificate.kind == "mu" for iv in cover.intervals)
        # the certificates re-check at frequencies of every interval, from their own scalings
        from vvbench.mu import certificate_holds, frequency_response
        for iv in cover.intervals:
            w = iv.lo + 0.5 * (min(iv.hi, iv.lo + 100.0) - iv.lo)
            ss = sweeper.scaled_ss(iv.certificate.info["scaling"])
            assert certificate_holds(frequency_response(ss, [w])[0], sweeper.structure, iv.certificate)


def test_unstable_points_count_as_violations_and_stable_boxes_are_proved_good():
    toy = FeedbackToy(1.0)  # P = (1.5 - 0.5) / 2 = 0.5: k in (0.5, 1) too large a gain, k > 1 unstable
    r = Fine().run(toy, Budget(time_limit_s=60, max_evaluations=3000, seed=2))
    pr = r.probability
    assert pr.lower <= toy.truth() <= pr.upper
    # not biproper: no bad proofs, but the good side reaches k = 0.5 (stability covers included)
    assert pr.lower == 0.0 and pr.upper < toy.truth() + 0.01  # 0.5039 measured: boxes halve towards 0.5
    assert any("stability proofs" in m for m in r.messages)


def test_supports():
    a = ProbMu()
    assert a.supports(vvbench.problem("req2:loop2:band=11-12@initial"))
    assert not a.supports(vvbench.problem("req3"))
    assert not a.supports(vvbench.problem("req2/grid72"))


def test_plot_writes_a_png(tmp_path):
    r = Fine().run(BiproperToy(2.0), Budget(time_limit_s=30, max_evaluations=60, seed=1))
    path = plot(r, tmp_path / "boxes.png", params=("k",))
    assert path.stat().st_size > 1000


LOOP2 = "req2:loop2:band=11-12@initial"


@pytest.fixture(scope="module")
def loop2_run():
    p = vvbench.problem(LOOP2)
    return p, ProbMu().run(p, Budget(time_limit_s=90, seed=0, workers=2))


@pytest.mark.slow
def test_req2_loop2_interval_meets_monte_carlo_and_no_good_box_holds_a_violation(loop2_run):
    p, r = loop2_run
    pr = r.probability
    assert pr.confidence is None and 0.0 <= pr.lower <= pr.upper <= 1.0
    run = MonteCarlo().run(p, Budget(time_limit_s=60, max_evaluations=2000, seed=3))
    mc = run.probability
    assert pr.lower <= mc.upper and mc.lower <= pr.upper
    # no good box holds a verified violation: random points, and the worst Monte Carlo witnesses
    names = r.certificate["parameters"]
    good = [(np.array(lo), np.array(hi)) for lo, hi, s in r.certificate["boxes"] if s == "good"]
    rng = np.random.default_rng(7)
    points = [np.array([q.low + rng.random() * (q.high - q.low) for q in p.parameters]) for _ in range(300)]
    points.append(np.array([run.witness["parameters"][n] for n in names]))  # the worst sample
    assert run.lower_bound > p.bound
    for x in points:
        value, _ = p.hinfnorm({n: float(v) for n, v in zip(names, x)})
        if value > p.bound:
            assert not any(np.all(lo <= x) and np.all(x <= hi) for lo, hi in good)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="not reached: in 300 s on 2 workers the interval is [0.073 %, "
                   "3.64 %] (results/probmu; 90 s here: one piece decided); 170 s go to the robust "
                   "stability covers of the 8 angle pieces, and a bad box carries ~1e-4 of probability: "
                   "the single-frequency inverse bound needs boxes narrow in JByy, w1 and theta, which "
                   "move the peak frequency (see the report)")
def test_req2_loop2_inside_the_paper_interval(loop2_run):
    _, r = loop2_run
    assert 0.005 <= r.probability.lower and r.probability.upper <= 0.037


@pytest.mark.slow
def test_req2_loop2_proves_good_boxes_in_90_s(loop2_run):
    """A piece of the circle proved good (stability cover of [0, inf] and band cover) within 90 s.

    Measured on 2 workers: upper 0.875 (one 45-degree piece; a stability cover of a
    piece takes about 40 s); with 300 s, 0.164.
    """
    _, r = loop2_run
    assert r.probability.upper < 1.0
    good = [(lo, hi) for lo, hi, s in r.certificate["boxes"] if s == "good"]
    assert good and r.probability.lower == 0.0


def test_a_cover_stops_at_its_solve_budget():
    """``max_solves``: a stability cover of a 45-degree piece of Req2 (31 solves when complete,
    measured) stops, incomplete, before its fourth solve, and says why."""
    lfr = vvbench.problem(LOOP2).lft.restrict({"theta": (0.0, np.pi / 4)})
    cover = cover_band(Sweeper(lfr, stability=True), (0.0, np.inf), 0.999, max_solves=3)
    assert not cover.complete and cover.solves == 3 and cover.value == np.inf
    assert "gave up after 3 D-G solves" in cover.message
