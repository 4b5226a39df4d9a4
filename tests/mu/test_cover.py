"""Band covers on a resonance with a closed-form worst case: complete, gapless, each interval proved."""

import math

import numpy as np
import pytest

from vvbench.mu import Sweeper, certificate_holds_at, certified_interval, cover_band
from vvbench.numerics import freqresp

from ..toys import ResonantToy


def _truth():
    zeta = 0.05  # ResonantToy's worst corner: k = 2, zeta = 0.05, wn = 2
    return 2.0 / (4.0 * 2 * zeta * math.sqrt(1 - zeta ** 2))


@pytest.mark.parametrize("slack", [1.01, 1.1])
def test_cover_of_a_resonance_is_complete_gapless_and_proved_interval_by_interval(slack):
    toy = ResonantToy()
    sweeper = Sweeper(toy.lft)
    cover = cover_band(sweeper, toy.band, slack * _truth(), max_solves=200)
    assert cover.complete, cover.message
    # a bound of the worst case (5.0063), within the target or the local D-G bound
    assert _truth() <= cover.value <= slack * _truth() * (1 + 1e-9)
    reach = toy.band[0]
    for iv in sorted(cover.intervals, key=lambda iv: iv.lo):
        assert iv.lo <= reach, f"gap [{reach}, {iv.lo}]"
        reach = max(reach, iv.hi)
        c = iv.certificate
        ss = sweeper.scaled_ss(c.info["scaling"])
        mid = 0.5 * (iv.lo + iv.hi)
        # the interval lies inside what both crossing computations allow from its middle
        for method in ("pencil", "hamiltonian"):
            got = certified_interval(ss, mid, c, iv.value, method=method)
            assert got.lo <= iv.lo and iv.hi <= got.hi, (method, got, iv)
        # and the LMI holds with its rounding margin on a fine grid of it, ends included
        ws = np.linspace(iv.lo, iv.hi, 41)
        at = type(c)(c.structure, c.D, c.G, iv.value, c.kind, c.n_out, c.n_in)
        assert certificate_holds_at(freqresp(*ss, ws), sweeper.structure, at).all()
    assert reach >= toy.band[1]


def test_a_tight_target_needs_more_solves_than_a_loose_one():
    toy = ResonantToy()
    tight = cover_band(Sweeper(toy.lft), toy.band, 1.001 * _truth(), max_solves=300)
    loose = cover_band(Sweeper(toy.lft), toy.band, 1.2 * _truth(), max_solves=300)
    assert tight.complete and loose.complete
    assert loose.solves + loose.reused < tight.solves + tight.reused


@pytest.mark.parametrize("band", [(6.0, 5.0), (5.0, 5.0), (-1.0, 2.0), (float("nan"), 2.0)])
def test_a_band_that_is_not_an_interval_is_a_one_line_error(band):
    with pytest.raises(ValueError, match=r"band must satisfy 0 <= wmin < wmax .*got"):
        cover_band(Sweeper(ResonantToy().lft), band, 10.0)


def test_stop_above_ends_a_cover_at_the_first_frequency_above_the_target():
    """Below the resonance's peak (5.0063) no cover is complete at the target; ``stop_above`` stops
    the walk where the local bound first exceeds it and records that bound, spending fewer solves
    than the walk that goes on at the local bounds (which here runs out of its 300 solves)."""
    toy = ResonantToy()
    target = 0.9 * _truth()
    on = cover_band(Sweeper(toy.lft), toy.band, target, max_solves=300)
    stopped = cover_band(Sweeper(toy.lft), toy.band, target, max_solves=300, stop_above=True)
    # without it the walk goes on at local bounds above the target
    assert math.isnan(on.above) and max(iv.value for iv in on.intervals) > target
    assert not stopped.complete and stopped.value == math.inf
    assert stopped.above > target and "exceeds the target" in stopped.message
    assert stopped.solves < on.solves
    # every interval kept lies below the target, as a proof's must
    assert stopped.intervals and all(iv.value <= target for iv in stopped.intervals)


def test_a_cover_started_at_the_box_itself_stops_above_in_one_solve():
    """The ladder of inflations (1.1, 1.0125, then the box) tries the inflated boxes first; where the
    box's own bound already exceeds the target at the first frequency, they are solves that fail
    (their bounds are larger still): ``inflation=1`` tries the box alone.  The biproper toy on
    ``k`` in [1.9, 2.1] peaks at ``w = 0`` with ``k``: above the target 2.05 at the first frequency."""
    from ..toys import BiproperToy

    lfr = BiproperToy(2.0).lft.restrict({"k": (1.9, 2.1)})
    default = cover_band(Sweeper(lfr), (0.0, 12.0), 2.05, stop_above=True)
    own = cover_band(Sweeper(lfr), (0.0, 12.0), 2.05, stop_above=True, inflation=1.0)
    assert default.above > 2.05 and own.above > 2.05
    assert (default.solves, own.solves) == (3, 1)
    assert own.above == pytest.approx(default.above, rel=1e-6)  # the same local bound: the box's own


@pytest.mark.parametrize("bad", [0.5, float("nan"), "1.1"])
def test_an_inflation_below_one_is_a_one_line_error(bad):
    with pytest.raises(ValueError, match=r"inflation must be a finite number >= 1 .*got"):
        cover_band(Sweeper(ResonantToy().lft), (0.0, 12.0), 10.0, inflation=bad)
