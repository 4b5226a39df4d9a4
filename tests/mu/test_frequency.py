"""The frequency as a repeated real parameter: the LFT of an interval is exact, its covers sound and short."""

import math

import numpy as np
import pytest

from vvbench import problem
from vvbench.mu import Sweeper, cover_band, cover_certificate
from vvbench.mu import frequency_basis, frequency_matrix, frequency_structure
from vvbench.numerics import freqresp

from ..toys import DampedModeToy


def _upper_lft(M, n, delta):
    """``F_u(M, delta I_n)`` computed directly (not by the code under test)."""
    M11, M12, M21, M22 = M[:n, :n], M[:n, n:], M[n:, :n], M[n:, n:]
    return M22 + delta * M21 @ np.linalg.solve(np.eye(n) - delta * M11, M12)


@pytest.mark.parametrize("lo, hi", [(0.0, 6.0), (5.5, 5.9), (6.0, 12.0)])
def test_the_interval_lft_is_the_frequency_response_at_every_frequency_of_it(lo, hi):
    lfr = problem("req2:loop1@optimal").lft
    ss = lfr.interconnection()
    fb = frequency_basis(ss[0], lo, hi)
    assert sum(fb.groups) == ss[0].shape[0]
    M = frequency_matrix(ss, lo, hi, fb.basis)
    n = ss[0].shape[0]
    for delta in (-1.0, -0.37, 0.0, 0.5, 1.0):
        w = 0.5 * (lo + hi) + 0.5 * (hi - lo) * delta
        want = freqresp(*ss, [w])[0]
        got = _upper_lft(M, n, delta)
        # two solves against one: the residual of a 39-state solve near a mode of damping 0.005
        assert np.allclose(got, want, rtol=1e-8, atol=1e-9 * np.abs(want).max()), (w, np.abs(got - want).max())


def test_the_basis_decouples_the_states_and_stays_well_conditioned():
    A = problem("req2:loop1@optimal").lft.interconnection()[0]
    fb = frequency_basis(A, 0.0, 6.0)
    T = fb.basis
    assert np.linalg.cond(T) < 1e6
    At = np.linalg.solve(T, A @ T)
    # block diagonal along the frequency blocks after the coupled one (each an invariant subspace)
    off = 0
    for k, g in enumerate(fb.groups):
        if k > 0:
            outside = np.abs(At[off:off + g, :]).copy()
            outside[:, off:off + g] = 0
            assert outside.max() < 1e-8 * np.abs(A).max(), (k, g, outside.max())
        off += g
    # the coupled block holds the states the interval moves most: the solar-array mode at 5.74 rad/s
    lam = np.linalg.eigvals(At[:fb.groups[0], :fb.groups[0]])
    assert np.any(np.abs(lam - (-0.0295 + 5.7432j)) < 1e-3)


def test_the_augmented_structure_puts_the_frequency_blocks_first():
    st = problem("req2:loop1@optimal").lft.structure
    aug = frequency_structure(st, (3, 1))
    assert [b.name for b in aug][:2] == ["frequency#0", "frequency#1"]
    assert [b.kind for b in aug][:2] == ["real", "real"] and aug.rows == st.rows + 4
    assert list(aug)[2:] == list(st)


@pytest.mark.parametrize("slack", [1.01, 1.1])
def test_a_frequency_cover_of_a_moving_resonance_is_sound_tight_and_needs_fewer_solves(slack):
    toy = DampedModeToy()
    truth = toy.truth()
    point = cover_band(Sweeper(toy.lft), toy.band, slack * truth)
    freq = cover_band(Sweeper(toy.lft), toy.band, slack * truth, frequency=True)
    assert point.complete and freq.complete, (point.message, freq.message)
    # sound: at least the closed-form worst case; and each interval below the target
    assert truth <= freq.value <= slack * truth
    # measured: 4 solves for 13 (1.01), 2 for 17 (1.1); the bound 1.0010 and 1.0533 of the truth
    assert freq.solves * 3 <= point.solves, (freq.solves, point.solves)
    reach = toy.band[0]
    for iv in freq.intervals:
        assert iv.lo <= reach
        reach = max(reach, iv.hi)
    assert reach >= toy.band[1]


def test_a_frequency_cover_falls_back_to_the_pointwise_walk_where_intervals_fail():
    toy = DampedModeToy()
    # a target just above the worst case: the frequency intervals near the peak cannot all be
    # proved below it, so some of the cover is the pointwise walk's, at its local bounds
    cover = cover_band(Sweeper(toy.lft), toy.band, 1.0001 * toy.truth(), frequency=True)
    assert cover.complete, cover.message
    methods = {iv.certificate.info.get("method") for iv in cover.intervals}
    assert "frequency-parameter" in methods and methods - {"frequency-parameter"}
    assert cover.value >= toy.truth()


def test_a_frequency_cover_needs_a_finite_band_and_a_gain():
    toy = DampedModeToy()
    with pytest.raises(ValueError, match="finite band"):
        cover_band(Sweeper(toy.lft), (0.0, math.inf), 40.0, frequency=True)
    with pytest.raises(ValueError, match="stability"):
        Sweeper(toy.lft, stability=True).solve_on(1.0, 2.0)
    with pytest.raises(ValueError, match="lo < hi"):
        frequency_matrix(toy.lft.interconnection(), 2.0, 2.0, np.eye(2))


def test_the_certificate_of_a_frequency_cover_round_trips_with_its_basis():
    from vvbench.certificates import DGIntervals

    toy = DampedModeToy()
    sw = Sweeper(toy.lft)
    cover = cover_band(sw, toy.band, 1.1 * toy.truth(), frequency=True)
    cert = cover_certificate(cover, sw.structure, sw.n_out, sw.n_in)
    back = DGIntervals.from_json(cert)
    assert back.to_json() == cert
    iv = back.intervals[0]
    assert iv.frequency is not None and sum(iv.frequency.groups) == 2
    assert len(iv.D) == len(iv.frequency.groups) + len(sw.structure)


def test_a_fallback_cover_fills_what_the_pointwise_walk_left_with_frequency_intervals():
    toy = DampedModeToy()
    target = 1.01 * toy.truth()
    # measured: the pointwise walk alone needs 13 solves here
    alone = cover_band(Sweeper(toy.lft), toy.band, target, max_solves=4)
    assert not alone.complete and "gave up after 4" in alone.message
    cover = cover_band(Sweeper(toy.lft), toy.band, target, max_solves=4, frequency="fallback")
    assert cover.complete, cover.message
    assert toy.truth() <= cover.value <= target
    methods = [iv.certificate.info.get("method") for iv in cover.intervals]
    assert "frequency-parameter" in methods and len(set(methods)) > 1
    reach = toy.band[0]
    for iv in cover.intervals:
        assert iv.lo <= reach, f"gap [{reach}, {iv.lo}]"
        reach = max(reach, iv.hi)
    assert reach >= toy.band[1]
    with pytest.raises(ValueError, match="frequency must be"):
        cover_band(Sweeper(toy.lft), toy.band, target, frequency="sometimes")
