"""vvbench.analysis: exact values at batches of points, the best point, the clock, family results."""

import math
import time

import control
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import vvbench
from vvbench import LFR, Budget, Parameter, Result
from vvbench.analysis import Best, Clock, Evaluator, family_result
from vvbench.numerics import hinf_norm_batch

CERT = 2e-9  # the band norm's certificate: true value in [peak, (1 + CERT) peak]


@pytest.fixture(scope="module")
def req2_samples():
    p = vvbench.problem("req2")
    d = np.random.default_rng(3).uniform(-1, 1, (20, len(p.parameters)))
    ev = Evaluator(p)
    vals, freqs = ev(d)
    assert ev.evaluations == 20
    return p, d, vals, freqs


def _refined_sweep(p, point):
    """Dense sweep of the band (20 001 points) refined by Brent around its best sample."""
    w = np.linspace(*p.band, 20001)
    g = p.gain(point, w)
    k = int(np.argmax(g))
    lo, hi = w[max(k - 1, 0)], w[min(k + 1, len(w) - 1)]
    r = minimize_scalar(lambda x: -p.gain(point, [x])[0], bounds=(lo, hi), method="bounded",
                        options={"xatol": 1e-12})
    return max(g[k], -r.fun)


def test_values_equal_a_refined_dense_sweep(req2_samples):
    p, d, vals, freqs = req2_samples
    assert np.all(np.isfinite(vals))
    for point, v, w in zip(p.denormalize(d), vals, freqs):
        # Brent's xatol 1e-12 on a peak of half-width ~0.005 w leaves the sweep ~1e-8 low at worst
        assert v == pytest.approx(_refined_sweep(p, point), rel=1e-6)
        assert p.value(point, frequency=w) == pytest.approx(v, rel=1e-12)  # the witness reproduces


def test_values_equal_linfnorm_where_the_global_peak_is_in_band(req2_samples):
    p, d, vals, _ = req2_samples
    compared = 0
    for point, v in zip(p.denormalize(d), vals):
        norm, w = control.linfnorm(p.statespace(point), tol=1e-10)
        if p.band[0] <= w <= p.band[1]:
            assert v == pytest.approx(norm, rel=1e-6)
            compared += 1
        else:  # the global peak is outside the band: the band norm is below it
            assert v <= norm * (1 + 1e-9)
    assert compared >= 5


def test_values_equal_the_pole_started_kernel_and_problem_hinfnorm(req2_samples):
    p, d, vals, _ = req2_samples
    ref, _ = hinf_norm_batch(*p.lft.statespace_batch(d), band=p.band, start="poles")
    np.testing.assert_allclose(vals, ref, rtol=CERT + 1e-12)
    pts = p.denormalize(d)
    peaks, _ = p.hinfnorm({n: np.array([q[n] for q in pts]) for n in p.parameter_names})
    np.testing.assert_allclose(vals, peaks, rtol=1e-12)  # one path: the same numbers


def test_uncertified_values_are_lower_bounds_that_reproduce_at_their_frequency(req2_samples):
    """``certified=False``: each value is the gain at its frequency (the witness reproduces it),
    so at most the certified band norm; on these req2 samples the modal sweep finds the peak
    itself (agreement to the certificate, the method's documented measurement)."""
    p, d, vals, _ = req2_samples
    ev = Evaluator(p, certified=False)
    low, freqs = ev(d)
    assert ev.evaluations == len(d)
    assert np.all(low <= vals * (1 + 1e-12))
    for point, v, w in zip(p.denormalize(d), low, freqs):
        assert p.value(point, frequency=w) == pytest.approx(v, rel=1e-12)
    np.testing.assert_allclose(low, vals, rtol=CERT)
    with pytest.raises(ValueError, match="certified must be true or false, got 'no'"):
        Evaluator(p, certified="no")


class Toy:
    """``1 / (s + c)``, ``c`` in [-0.5, 1.5]: band norm ``1 / c`` at w = 0, unstable for ``c < 0``."""

    norm, band, fixed, is_family, members, id, bound = "hinf", (0.0, 12.0), {}, False, (), "toy", 2.0

    def __init__(self, norm="hinf"):
        self.norm = norm
        plant = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
        self.param = Parameter("c", 0.5, -0.5, 1.5)
        self.lft = plant.feedback(LFR.parameter(self.param))
        self.parameters = (self.param,)
        self.parameter_names = ("c",)

    def denormalize(self, d):
        return [{"c": float(self.param.denormalize(x[0]))} for x in np.atleast_2d(d)]


def test_toy_values_are_the_closed_forms():
    c = np.array([[-0.6], [1e-3], [0.6]])  # normalized: c = 0.5 + delta
    vals, freqs = Evaluator(Toy())(c)
    assert vals[0] == math.inf and np.isnan(freqs[0])
    np.testing.assert_allclose(vals[1:], [1 / 0.501, 1 / 1.1], rtol=1e-9)
    # H2 norm of 1 / (s + c): 1 / sqrt(2 c) (Zhou, Doyle and Glover 1996, sec. 4.6)
    vals, freqs = Evaluator(Toy("h2"))(c)
    assert vals[0] == math.inf and np.all(np.isnan(freqs))
    np.testing.assert_allclose(vals[1:], 1 / np.sqrt(2 * np.array([0.501, 1.1])), rtol=1e-9)


def test_evaluator_refuses_another_norm():
    with pytest.raises(ValueError, match="'hinf' or 'h2'.*'l1'"):
        Evaluator(Toy("l1"))


def test_evaluator_refuses_parameters_out_of_the_lfrs_order():
    """Points are normalized in the LFR's order of parameters: a problem that lists its parameters in
    another order would be evaluated at the wrong points, so it is refused with both orders named."""
    from ..toys import MovingPeakToy

    toy = MovingPeakToy(6.0)
    Evaluator(toy)  # in the LFR's order: accepted
    toy.parameters = toy.parameters[::-1]
    with pytest.raises(ValueError, match=r"parameters \['wn', 'b'\] are not its LFR's, in the LFR's order \['b', 'wn'\]"):
        Evaluator(toy)


def test_best_keeps_the_largest_finite_value_and_gives_a_result():
    toy = Toy()
    b = Best()
    assert b.result(toy).lower_bound is None
    assert "no stable point: no lower bound" in b.result(toy, messages=["m"]).messages
    b.update(np.array([[0.1], [0.2]]), np.array([np.inf, 1.2]), np.array([np.nan, 0.0]))
    b.update(np.array([[0.3]]), np.array([1.1]), np.array([0.0]))  # lower: ignored
    r = b.result(toy, evaluations=3)
    assert r.lower_bound == 1.2 and r.evaluations == 3
    assert r.witness == {"parameters": {"c": pytest.approx(0.7)}, "frequency": 0.0}


def test_clock_counts_evaluations_and_time():
    c = Clock(Budget(time_limit_s=1.0, max_evaluations=10))
    assert c.left(3) == 7 and c.left(12) == 0
    assert math.isinf(Clock(Budget(time_limit_s=1.0)).left(10 ** 9))
    assert "units/s (5 in" in c.rate(5, "units")
    c.deadline = time.monotonic() - 1.0  # past the deadline: nothing is left
    assert c.left(0) == 0


def test_family_result_takes_the_best_member():
    members = {"a": Result(lower_bound=1.0, witness={"parameters": {}, "frequency": 1.0}, evaluations=2),
               "b": Result(lower_bound=3.0, witness={"parameters": {}, "frequency": 2.0}, evaluations=5),
               "c": Result(evaluations=1)}
    r = family_result(None, members, ["m"])
    assert r.lower_bound == 3.0 and r.witness["member"] == "b" and r.evaluations == 8
    none = family_result(None, {"c": Result(evaluations=1)}, ["m"])
    assert none.lower_bound is None and none.messages == ["m", "no stable point: no lower bound"]


@pytest.mark.parametrize("limit, work", [(60.0, 51.0), (200.0, 170.0), (810.0, 780.0)])
def test_clock_keeps_15_percent_but_at_most_30_s(limit, work):
    c = Clock(Budget(time_limit_s=limit))
    assert c.deadline - c.t0 == pytest.approx(work)


# ------------------------------------------------------------------ the response sweep ----

def _resonant_points(n=30, seed=5):
    """Normalized points of ``ResonantToy`` and their closed-form peaks and peak frequencies."""
    from ..toys import ResonantToy

    toy = ResonantToy()
    d = np.random.default_rng(seed).uniform(-1, 1, (n, 2))
    k, z = (np.array([q[n] for q in toy.denormalize(d)]) for n in ("k", "zeta"))
    peak = k / (4.0 * 2 * z * np.sqrt(1 - z ** 2))  # Ogata, 5th ed., sec. 8-2, wn = 2
    return toy, d, peak, 2.0 * np.sqrt(1 - 2 * z ** 2)


def test_response_peaks_are_gains_at_their_frequencies_below_the_closed_form_and_converge():
    """Each value is the gain at its returned frequency (evaluated there), so at most the
    resonant peak; with the peak frequency among the samples it is the peak to rounding; and
    successive parabolic interpolation closes the gap from the coarse grid (0.8 rad/s apart about
    peaks 0.2 to 0.8 rad/s wide) step after step, to rounding."""
    from vvbench.analysis import response_peaks

    toy, d, peak, wr = _resonant_points()
    gaps = []
    for steps in (0, 2, 6, 12):
        vals, freqs = response_peaks(toy.lft, d, toy.band, steps=steps)
        direct = np.abs(toy.lft.frequency_response_pairs(d, freqs)[:, 0, 0])
        np.testing.assert_allclose(vals, direct, rtol=1e-12)
        assert np.all(vals <= peak * (1 + 1e-12))
        gaps.append(np.max(1 - vals / peak))
    assert gaps[0] > 1e-3 and all(b <= a for a, b in zip(gaps, gaps[1:])) and gaps[-1] < 1e-12
    vals, _ = response_peaks(toy.lft, d, toy.band, frequencies=wr, steps=0)  # the peaks sampled
    np.testing.assert_allclose(vals, peak, rtol=1e-12)


def test_the_evaluators_response_sweep_finds_a_lightly_damped_peak_given_its_frequency():
    """The damped-mode toy's peak (``zeta = 0.005``: 0.02 rad/s wide) falls between the grid's
    frequencies (0.8 rad/s apart), so the grid and its parabolas alone may fall far short (below
    half the peak at most of these points); given a nearby point's peak frequency (here the modal
    sweep's of the same point), the response sweep finds the modal value."""
    from ..toys import DampedModeToy

    toy = DampedModeToy()
    d = np.linspace(-1, 1, 9)[:, None]
    modal, wm = Evaluator(toy, certified=False)(d)
    ev = Evaluator(toy, certified=False, sweep="response")
    alone, _ = ev(d)
    assert np.all(alone <= modal * (1 + 1e-12)) and np.mean(alone < 0.5 * modal) > 0.5
    given, _ = ev(d, frequencies=wm)
    np.testing.assert_allclose(given, modal, rtol=1e-9)
    assert ev.evaluations == 2 * len(d)


def test_a_pole_at_a_sampled_frequency_gives_an_infinite_response_value():
    """The feedback toy ``k / (s + 1 - k)`` at ``k = 1`` has its pole at ``s = 0``, the band's first
    sample: its closure is singular there, and its value is infinite (not an error, nor the gain of
    another frequency); the other points of the batch keep their DC gains ``k / (1 - k)``."""
    from vvbench.analysis import response_peaks

    from ..toys import FeedbackToy

    toy = FeedbackToy(2.0)
    k = np.array([1.0, 0.5, 0.9])
    d = toy.param.normalize(k)[:, None]
    vals, freqs = response_peaks(toy.lft, d, toy.band)
    assert vals[0] == math.inf and freqs[0] == 0.0
    np.testing.assert_allclose(vals[1:], k[1:] / (1 - k[1:]), rtol=1e-12)


def test_the_response_sweep_is_refused_where_it_cannot_serve():
    p = vvbench.problem("req2:loop2:band=11-12@initial")
    with pytest.raises(ValueError, match="sweep must be one of .*got 'grid'"):
        Evaluator(p, certified=False, sweep="grid")
    with pytest.raises(ValueError, match="the 'response' sweep is not certified: it needs certified=False"):
        Evaluator(p, sweep="response")
    toy = Toy()
    toy.band = (0.0, math.inf)
    with pytest.raises(ValueError, match=r"the response sweep needs a finite band, got \[0.0, inf\]"):
        Evaluator(toy, certified=False, sweep="response")
