"""The benchmark's closed loops as LFTs: exact against the direct evaluation, the realizations' structure."""

import math

import numpy as np
import pytest

import vvbench
from vvbench.benchmark import REQUIREMENTS, Gains, direct_dsc, direct_responses

from .points import W_EXACT, random_points

N_POINTS = 50


@pytest.mark.parametrize("realization", ["minimal", "paper"])
@pytest.mark.parametrize("controller", ["optimal", "initial"])
def test_lft_equals_direct_evaluation(controller, realization):
    """docs/benchmark.md, section 4: the LFT is exact, to 1e-9 relative at every frequency.

    The error is relative to the response at that frequency, floored at 1e-4
    of its largest value over 1e-3..1e3 rad/s.  The floor matters only for
    the input sensitivity below ~1e-2 rad/s, where |S| ~ 1e-5: any
    state-space realization computes the double zero of S at s = 0 as
    I + (C (sI - A)^-1 B ~ -I), so it carries the rounding of O(1) terms,
    ~1e-14 absolute (1.5e-9 relative to |S| at 1e-3 rad/s, checked against
    a 50-digit evaluation in test_lft_matches_a_50_digit_evaluation)."""
    pts = random_points(N_POINTS)
    gains = Gains.named(controller)
    for req in REQUIREMENTS:
        p = vvbench.problem(f"{req}@{controller}", realization=realization)
        H = p.freqresp(pts, W_EXACT)
        assert H.shape == (N_POINTS, len(W_EXACT)) + p.shape
        for k, v in enumerate(pts):
            ref = direct_responses(gains, v, W_EXACT)[req]
            scale = np.linalg.norm(ref, axis=(1, 2))
            scale = np.maximum(scale, 1e-4 * scale.max())
            err = np.linalg.norm(H[k] - ref, axis=(1, 2)) / scale
            assert err.max() < 1e-9, (req, k, err.max())


@pytest.mark.parametrize("w", [1e-3, 1.0, 11.72])
def test_lft_matches_a_50_digit_evaluation(w):
    """Both evaluations against mpmath at 50 digits: the direct one to 1e-14
    (it inverts well-conditioned 6x6 and 3x3 matrices), the LFT to 1e-12
    where |S| is of order one, and to 1e-14 absolute everywhere."""
    from ._mp_reference import S_mp  # sets mpmath to 50 digits on import

    g = Gains.named("optimal")
    p = vvbench.problem("req2")
    for v in random_points(2, seed=11):
        ref = S_mp(v, w, g)
        nref = np.linalg.norm(ref)
        assert np.linalg.norm(direct_responses(g, v, [w])["req2"][0] - ref) / nref < 1e-14
        err = np.linalg.norm(p.freqresp(v, [w])[0] - ref)
        assert err < 1e-14 * max(1.0, nref)
        if nref > 0.1:
            assert err / nref < 1e-12


def test_paper_realization_has_the_repetitions_of_section_4():
    p = vvbench.problem("req2", realization="paper")
    reps = {q.name: q.repetitions for q in p.parameters}
    assert reps == {"mB": 3, "JBxx": 1, "JByy": 1, "JBzz": 1, "w1": 8, "w2": 8, "w3": 8, "theta": 32}
    assert p.structure.rows == 62


def test_minimal_realization_is_smaller():
    p = vvbench.problem("req2")
    reps = {q.name: q.repetitions for q in p.parameters}
    assert reps == {"mB": 3, "JBxx": 1, "JByy": 1, "JBzz": 1, "w1": 4, "w2": 4, "w3": 4, "theta": 16}


def test_dc_mass_matches_section_3():
    D0 = direct_dsc([0.0])[0].real
    np.testing.assert_allclose(np.diag(D0)[3:], [767.881, 768.236, 115.075], atol=5e-4)


def test_theta_and_theta_plus_pi_give_the_same_loop():
    """The symmetry of docs/benchmark.md, section 2, which theta declares (``period``: prob-mu folds
    the circle on it)."""
    p = vvbench.problem("req2")
    theta = {q.name: q for q in p.parameters}["theta"]
    assert theta.period == math.pi and p.lft.restrict({"theta": (0.0, 1.0)}).parameters[-1].period == math.pi
    pts = random_points(10, seed=3)
    for v in pts:
        th = -abs(v["theta"])
        a = p.freqresp({**v, "theta": th}, W_EXACT)
        b = p.freqresp({**v, "theta": th + math.pi}, W_EXACT)
        assert np.abs(a - b).max() / np.abs(a).max() < 1e-9


@pytest.mark.parametrize("controller", ["optimal", "initial"])
def test_folded_realization_equals_direct_evaluation_over_the_whole_circle(controller):
    """docs/benchmark.md, section 4: the realization on one period of theta, at theta folded into
    [-pi/2, pi/2], against the direct evaluation at theta itself, anywhere on the circle: the
    exactness of the realization and the period it rests on, at once (tolerance as above)."""
    pts = random_points(20, seed=7)
    gains = Gains.named(controller)
    for req in REQUIREMENTS:
        p = vvbench.problem(f"{req}@{controller}").folded
        assert p.id == f"{req}@{controller}#folded"
        folded = [dict(v, theta=(v["theta"] + math.pi / 2) % math.pi - math.pi / 2) for v in pts]
        H = p.freqresp(folded, W_EXACT)
        for k, v in enumerate(pts):
            ref = direct_responses(gains, v, W_EXACT)[req]
            scale = np.linalg.norm(ref, axis=(1, 2))
            scale = np.maximum(scale, 1e-4 * scale.max())
            assert (np.linalg.norm(H[k] - ref, axis=(1, 2)) / scale).max() < 1e-9, (req, k)


def test_folded_realization_halves_theta_and_is_for_theta_free():
    p = vvbench.problem("req3").folded
    reps = {q.name: q.repetitions for q in p.parameters}
    assert reps == {"mB": 3, "JBxx": 1, "JByy": 1, "JBzz": 1, "w1": 4, "w2": 4, "w3": 4, "theta": 8}
    theta = p.parameters[-1]
    assert (theta.low, theta.high, theta.map, theta.period) == (-math.pi / 2, math.pi / 2, "tan2", math.pi)
    assert p.folded is None and vvbench.problem("req3/theta=30deg").folded is None
    assert vvbench.problem("req2:loop2:band=11-12@initial").folded.id == "req2:loop2:band=11-12@initial#folded"
    with pytest.raises(ValueError, match="takes the minimal realization"):
        vvbench.problem("req3/grid72#folded")
    # the folded problem keeps the band exactly (an id writes it to 6 digits)
    assert vvbench.problem("req2:band=11.1234567-12").folded.band == (11.1234567, 12.0)
