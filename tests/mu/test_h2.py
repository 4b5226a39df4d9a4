"""The worst-case H2 kernel: s^k G exact, bounds that contain closed-form worst cases and close on them."""

import math

import numpy as np
import pytest

import vvbench
from vvbench.mu import h2_cover, strictly_proper_degree

from ..toys import BiproperToy, DampedModeH2Toy, FirstOrderH2Toy


def test_differentiated_is_s_times_the_system():
    toy = DampedModeH2Toy()
    assert toy.lft.relative_degree() == 2
    w = np.array([0.3, 1.9, 2.05, 40.0])
    for wn in (1.8, 2.0, 2.2):
        G = toy.lft.freqresp({"wn": wn}, w)
        for k in (1, 2):
            sG = toy.lft.differentiated(k).freqresp({"wn": wn}, w)
            # exact algebra: equal to rounding (the responses are about 1e-3 to 30)
            np.testing.assert_allclose(sG, (1j * w)[:, None, None] ** k * G, rtol=1e-10)
    with pytest.raises(ValueError, match="not proper"):
        toy.lft.differentiated(3)
    with pytest.raises(ValueError, match="non-negative integer"):
        toy.lft.differentiated(-1)


@pytest.mark.parametrize("rel", [0.05, 0.01])
def test_first_order_bound_contains_the_worst_case(rel):
    toy = FirstOrderH2Toy()  # b / (s + a), a in [0.5, 2]: worst case b / sqrt(2 a1) = 2
    got = h2_cover(toy.lft, toy.truth(), rel=rel)
    assert got.complete, got.message
    # Sound, and within the slack the walk allows: levels (1 + rel) over the bound at each end of a
    # falling piece, (1 + rel)^2 in the square, plus a budget of rel x the integral: 1 + 2.5 rel at most
    assert toy.truth() <= got.value <= toy.truth() * (1 + 3 * rel)
    assert got.columns[0].pieces[-1].hi == math.inf and got.columns[0].pieces[-1].power == 1


def test_first_order_bound_closes_with_the_slack():
    toy = FirstOrderH2Toy()
    values = [h2_cover(toy.lft, toy.truth(), rel=r).value for r in (0.05, 0.01)]
    assert values[1] < values[0]
    assert values[1] - toy.truth() < 0.5 * (values[0] - toy.truth())


def test_damped_mode_envelope_shrinks_on_smaller_boxes():
    toy = DampedModeH2Toy()  # worst case at wn = 1.8: 1.46385
    whole = h2_cover(toy.lft, toy.truth(), rel=0.05).value
    cuts = np.linspace(1.8, 2.2, 5)
    parts = [h2_cover(toy.lft.restrict({"wn": (a, b)}), toy.truth(), rel=0.05).value for a, b in zip(cuts[:-1], cuts[1:])]
    # each part bounds its own worst member, wn at its lower end (1 / sqrt(4 zeta wn^3))
    for a, v in zip(cuts[:-1], parts):
        assert v >= 1 / math.sqrt(4 * toy.zeta * a**3)
    # the frequency-wise envelope of a quarter of the sweep is much closer to its worst member
    # (measured: 3.67 for the whole box, 2.46 to 1.84 for the quarters; the walk's pieces differ
    # from box to box, so a part's bound is not below its parent's by construction)
    assert toy.truth() <= max(parts) < 0.85 * whole


@pytest.fixture(scope="module")
def damped_parent():
    toy = DampedModeH2Toy()
    parent = h2_cover(toy.lft, toy.truth(), rel=0.05)
    return toy, parent, {0: parent.columns[0].effective()}


def test_a_sub_box_keeps_its_parents_pieces_outside_its_windows(damped_parent):
    """wn in [2, 2.2] re-covers [0, 2] only, where the parent's envelope holds the peaks of
    wn < 2: the parent's pieces above stay, the bound falls and stays above the half's worst
    member (wn = 2: 1 / sqrt(4 zeta wn^3))."""
    toy, parent, inherited = damped_parent
    pieces = inherited[0]
    b = max(p[1] for p in pieces if p[1] <= 2.0)
    got = h2_cover(toy.lft.restrict({"wn": (2.0, 2.2)}), toy.truth(), rel=0.05, inherited=inherited,
                   windows={0: [(0.0, b)]})
    col = got.columns[0]
    assert got.complete and col.windows == col.improved == 1
    assert col.kept == [p for p in pieces if p[0] >= b]            # untouched above the window
    assert max(p.hi for p in col.pieces) == b and min(p.lo for p in col.pieces) == 0.0
    eff = col.effective()
    assert eff[0][0] == 0.0 and math.isinf(eff[-1][1]) and all(p[1] == q[0] for p, q in zip(eff, eff[1:]))
    assert 1 / math.sqrt(4 * toy.zeta * 2.0**3) <= got.value < parent.value


def test_a_window_above_0_is_covered_from_its_start(damped_parent):
    """wn in [1.8, 2]: above 2 rad/s its gain falls where the parent's envelope still holds the
    peaks of wn > 2; a window from about 2 to 2.34 rad/s is covered anew, end to end."""
    toy, parent, inherited = damped_parent
    ends = sorted({p[0] for p in inherited[0]})
    a, b = min(ends, key=lambda x: abs(x - 2.0)), min(ends, key=lambda x: abs(x - 2.34))
    got = h2_cover(toy.lft.restrict({"wn": (1.8, 2.0)}), toy.truth(), rel=0.05, inherited=inherited,
                   windows={0: [(a, b)]})
    col = got.columns[0]
    assert got.complete and col.improved == 1 and not col.stopped
    assert min(p.lo for p in col.pieces) == a and max(p.hi for p in col.pieces) == b
    assert 1 / math.sqrt(4 * toy.zeta * 1.8**3) <= got.value < parent.value


def test_no_window_keeps_every_inherited_piece(damped_parent):
    toy, parent, inherited = damped_parent
    got = h2_cover(toy.lft.restrict({"wn": (2.0, 2.2)}), toy.truth(), rel=0.05, inherited=inherited)
    assert got.solves == 0 and got.columns[0].kept == inherited[0]
    assert got.value == pytest.approx(parent.value, rel=1e-12)


def test_a_sub_box_out_of_solves_keeps_its_inherited_pieces(damped_parent):
    """At the solve cap the windows left keep the parent's pieces: still a bound of the sub-box."""
    toy, parent, inherited = damped_parent
    b = max(p[1] for p in inherited[0] if p[1] <= 2.0)
    got = h2_cover(toy.lft.restrict({"wn": (2.0, 2.2)}), toy.truth(), rel=0.05, inherited=inherited,
                   windows={0: [(0.0, b)]}, max_solves=1)
    col = got.columns[0]
    assert got.complete and col.stopped.startswith("gave up after 1 D-G solves")
    assert col.kept == inherited[0] and not col.pieces
    assert got.value == pytest.approx(parent.value, rel=1e-12)


def test_bad_windows_and_inherited_pieces_are_named(damped_parent):
    toy, _, inherited = damped_parent
    pieces = inherited[0]
    sub = toy.lft.restrict({"wn": (2.0, 2.2)})
    with pytest.raises(ValueError, match=r"window \(0.0, 0.123\) is not a finite run of whole inherited pieces"):
        h2_cover(sub, toy.truth(), rel=0.05, inherited=inherited, windows={0: [(0.0, 0.123)]})
    with pytest.raises(ValueError, match="overlaps another"):
        h2_cover(sub, toy.truth(), rel=0.05, inherited=inherited,
                 windows={0: [(pieces[0][0], pieces[2][1]), (pieces[1][0], pieces[3][1])]})
    with pytest.raises(ValueError, match=r"must cover \[0, inf\]"):
        h2_cover(sub, toy.truth(), rel=0.05, inherited={0: pieces[1:]})


def test_not_strictly_proper_is_refused_with_its_reason():
    lft = BiproperToy(2.0).lft
    assert lft.relative_degree() == 0
    with pytest.raises(ValueError, match="not strictly proper.*nominal feedthrough is nonzero"):
        strictly_proper_degree(lft)
    with pytest.raises(ValueError, match="not strictly proper"):
        h2_cover(lft, 1.0)


def test_bad_estimate_is_named():
    with pytest.raises(ValueError, match="estimate must be a positive finite number, got 0"):
        h2_cover(FirstOrderH2Toy().lft, 0.0)
    with pytest.raises(ValueError, match="rel must be positive"):
        h2_cover(FirstOrderH2Toy().lft, 1.0, rel=0.0)


@pytest.mark.slow
def test_benchmark_column_bound_is_above_every_vertex():
    """Req3 at theta = 0, the third noise input: its column bound is at least the column's squared
    H2 norm at every vertex of the box (exact, from the Gramian)."""
    p = vvbench.problem("req3/theta=0deg@optimal")
    col = p.lft[:, 2]
    got = h2_cover(col, p.h2norm(), rel=0.05)
    assert got.complete, got.message
    from vvbench.numerics import h2_norm

    worst = 0.0
    for v in p.vertices():
        sys = col.statespace(v)
        worst = max(worst, h2_norm(sys.A, sys.B, sys.C))
    assert got.value >= worst
