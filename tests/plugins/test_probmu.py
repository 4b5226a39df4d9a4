"""prob-mu: conformance, closed-form probabilities on toys, the paper's loop-2 problem, Monte Carlo."""

import json

import numpy as np
import pytest

import vvbench
from vvbench import LFR, Budget, Parameter, check_analyzer
from vvbench_plugins.montecarlo import MonteCarlo
from vvbench_plugins.probmu import ProbMu, pole_radius, plot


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


def test_pole_radius_bounds_the_poles():
    toy = BiproperToy(2.0)
    assert pole_radius(toy.lft) >= 1.0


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
    return p, ProbMu().run(p, Budget(time_limit_s=90, seed=0))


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
@pytest.mark.xfail(strict=True, reason="no box of the 8-D box is decided: in 255 s, 3362 leaf boxes, "
                   "57154 exact points but 11 D-G solves (2490 good proofs ruled out by a violating "
                   "point or skipped): the interval stays [0, 1] (see the report)")
def test_req2_loop2_inside_the_paper_interval(loop2_run):
    _, r = loop2_run
    assert 0.005 <= r.probability.lower and r.probability.upper <= 0.037

def test_high_frequency_tail_certificate_on_the_toy():
    from vvbench_plugins._mu_sweep import Sweeper
    from vvbench_plugins.probmu import _Run
    from vvbench_plugins._exact import Clock

    toy = BiproperToy(2.0)
    run = _Run(ProbMu(), toy, Clock(Budget(time_limit_s=30)), np.random.default_rng(0), None)
    sub = toy.lft.restrict({"k": (0.5, 1.5)})
    lo = run._tail(Sweeper(sub), 12.0)
    assert 12.0 <= lo < 1e3
