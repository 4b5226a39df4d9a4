"""prob-mu: conformance, closed-form probabilities on toys, the paper's loop-2 problem, Monte Carlo."""

import json
import math

import numpy as np
import pytest

import vvbench
from vvbench import Budget, check_analyzer
from vvbench.analysis import Clock
from vvbench.mu import Sweeper, cover_band
from vvbench_plugins.montecarlo import MonteCarlo
from vvbench_plugins.probmu import BranchAndBound, ProbBox, ProbMu, vvbench_plot_result
from vvbench_plugins.probmu.search import point_sweep
from vvbench_plugins.probmu.splitting import bad_split

from ..toys import (BiproperToy, DampedModeToy, FeedbackToy, HighPassToy, MimoPeakToy, MimoToy, MovingPeakToy,
                   RotatedGainToy, UnstableLowGainToy)

# Runs are bounded by evaluations (sampled points and D-G solves): what they reach does not depend on
# the machine's load; the time limit only guards against a hang.
GUARD_S = 3600.0
#: The loop-2 run: 12 000 evaluations (sampled points and D-G solves), about 18 s on one core alone.
LOOP2_EVALUATIONS = 12_000


@pytest.mark.slow
def test_conformance():
    check_analyzer(ProbMu)


def Fine():
    """prob-mu with a target width the toy runs stop short of."""
    return ProbMu(target_width=1e-4)


def test_toy_interval_contains_the_exact_probability_and_shrinks():
    toy = BiproperToy(2.0)
    widths = []
    for n in (20, 60, 400):
        r = Fine().run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=n, seed=1))
        pr = r.probability
        assert pr.confidence is None
        assert pr.lower <= toy.truth() <= pr.upper
        widths.append(pr.upper - pr.lower)
    assert widths[0] > widths[1] > widths[2] and widths[2] < 2e-3
    assert r.certificate["kind"] == "prob-boxes"
    json.dumps(r.certificate)
    assert any("undecided" in m for m in r.messages)


def test_mimo_toy_interval_contains_the_exact_probability_and_shrinks():
    """The 2x2 toy (``P = 1 - ((b - 0.5) / 2.5)^2 = 0.64`` at ``b = 2``) with
    ``mimo_proof="scalar"``: its violations are proved through a direction (its ``sigma_min`` never
    exceeds the bound where a ``k`` is below it), and the independent checker re-verifies every proof.

    Measured (seed 1, six points a box): [43.75 %, 75 %] at 100 evaluations, [63.48 %, 64.45 %]
    at 400, [64.00 %, 64.01 %] at 1600 (with twelve: [25 %, 75 %], [60.9 %, 65.6 %],
    [63.98 %, 64.01 %])."""
    from vvbench_plugins.probcheck import check

    toy = MimoToy(2.0)
    widths = []
    for n in (100, 400, 1600):
        r = ProbMu(target_width=1e-4, mimo_proof="scalar").run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=n, seed=1))
        pr = r.probability
        assert pr.lower <= toy.truth() <= pr.upper
        widths.append(pr.upper - pr.lower)
    assert widths[0] > widths[1] > widths[2] and widths[2] < 1e-3
    kinds = {p["kind"] for p in r.certificate["proofs"]}
    assert "direction" in kinds and "bad" not in kinds
    verdict, why = check(toy, r)
    assert verdict is True, why
    # no bad box holds a satisfying point, no good box a violating one (exact values at random points)
    rng = np.random.default_rng(5)
    for lo, hi, status, *_ in r.certificate["boxes"]:
        if status == "undecided":
            continue
        X = np.array(lo) + rng.random((20, 2)) * (np.array(hi) - np.array(lo))
        violates = X.max(axis=1) > toy.bound  # closed form: max(k1, k2) > b
        assert violates.all() if status == "bad" else not violates.any()


def test_two_workers_share_the_dealt_queue_and_the_proofs_made_before_it():
    """With two workers and ``deal_after=8`` one run goes first until its queue holds 8 boxes per
    worker, then deals them; each worker sends back only the proofs it made, its boxes naming the
    dealing run's by their index in the first part.  On the 2x2 toy (closed form 0.64, one piece:
    without ``deal_after`` one worker alone) the interval contains the probability, probcheck
    re-verifies every proof, and no proof is sent twice."""
    from vvbench_plugins.probcheck import check
    from vvbench_plugins.probmu import _merged

    toy = MimoToy(2.0)
    r = ProbMu(target_width=1e-4, deal_after=8).run(
        toy, Budget(time_limit_s=GUARD_S, max_evaluations=3000, seed=1, workers=2))
    assert "2 workers" in r.messages
    assert r.probability.lower <= toy.truth() <= r.probability.upper
    assert r.probability.upper - r.probability.lower < 1e-3
    proofs = [json.dumps(p, sort_keys=True) for p in r.certificate["proofs"]]
    assert len(set(proofs)) == len(proofs)
    verdict, why = check(toy, r, full=True)
    assert verdict is True, why
    # the indices: the second part's first two proofs are the first part's (shared), its own follow
    first = {"boxes": [[[0], [1], "good", 1.0, {"band": 1, "stability": 0}]], "proofs": ["a", "b", "c"]}
    second = {"boxes": [[[1], [2], "good", 1.0, {"band": [1, 2], "stability": 0}]], "proofs": ["d"],
              "shared_proofs": 2}
    boxes, merged = _merged([first, second])
    assert merged == ["a", "b", "c", "d"]
    assert boxes[1][4] == {"band": [1, 3], "stability": 0}


def test_dealt_regions_are_a_partition_of_neighbours_with_balanced_probability():
    """Recursive coordinate bisection of a 4 x 4 grid of unit boxes with random probabilities: the
    groups partition the boxes; two groups are split along one axis (no centre of one lies beyond
    the other's along it: they share at most one slab, cut along the next axis); the cut is the cumulative probability nearest the half, so the
    two groups' probabilities differ by at most the largest box's.  With 4 and with 16 workers
    every worker gets a box; with more workers than boxes the extra groups are empty."""
    from vvbench_plugins.probmu.boxes import ProbBox
    from vvbench_plugins.probmu.search import bisect_regions

    rng = np.random.default_rng(3)
    grid = [ProbBox("ab", [i, j], [i + 1, j + 1], rng.random()) for i in range(4) for j in range(4)]
    for k in (1, 2, 3, 4, 16):
        groups = bisect_regions(grid, k)
        assert len(groups) == k and all(groups)
        assert sorted(id(b) for g in groups for b in g) == sorted(id(b) for b in grid)
    a, b = bisect_regions(grid, 2)
    separated = [max(x.centre[ax] for x in a) <= min(x.centre[ax] for x in b)
                 or max(x.centre[ax] for x in b) <= min(x.centre[ax] for x in a) for ax in (0, 1)]
    assert any(separated)
    assert abs(sum(x.prob for x in a) - sum(x.prob for x in b)) <= max(x.prob for x in grid)
    assert [len(g) for g in bisect_regions(grid[:2], 3)].count(0) == 1


def test_the_queue_is_dealt_in_whole_pieces_where_they_balance_else_in_regions():
    """Four pieces along a, each cut into four boxes.  Pieces of probability 4, 3, 2 and 1: the
    longest-processing-time rule gives pieces 0 and 3 to one worker, 1 and 2 to the other (5
    each; regions would be contiguous along a).  All the probability in one piece, as where
    the others are proved: an even split of that piece in two regions instead, each worker's
    probability half of it (the boxes are equal, so the cut is exact)."""
    from vvbench_plugins.probmu.boxes import ProbBox
    from vvbench_plugins.probmu.search import deal_boxes

    pieces = [ProbBox("ab", [i, 0], [i + 1, 1]) for i in range(4)]
    boxes = [ProbBox("ab", [i + q / 4, 0], [i + (q + 1) / 4, 1], 1 - i / 4) for i in range(4) for q in range(4)]
    dealt = deal_boxes(boxes, pieces, 2)
    assert [{int(b.lo[0]) for b in g} for g in dealt] == [{0, 3}, {1, 2}]
    assert [sum(b.prob for b in g) for g in dealt] == [5.0, 5.0]
    for b in boxes:
        b.prob = 1.0 if b.lo[0] < 1 else 0.0
    dealt = deal_boxes([b for b in boxes if b.prob], pieces, 2)
    assert [sum(b.prob for b in g) for g in dealt] == [2.0, 2.0]


def test_kept_band_starts_made_before_the_deal_are_recorded_once():
    """On the high-pass toy with one solve per cover, covers stop part-way and keep the band's
    start before the queue is dealt (``deal_after=2``, 2 workers): the deal records each kept
    start the queued boxes name as a proof, so that every worker finds its index among the
    proofs it shares instead of recording it once per worker.  The whole run then sends no proof
    twice, and probcheck re-verifies every proof."""
    from vvbench_plugins.probcheck import check

    toy = HighPassToy(2.0)
    cfg = ProbMu(target_width=1e-4, band_solves=1, deal_after=2)
    budget = Budget(time_limit_s=GUARD_S, max_evaluations=600, seed=1, workers=2)
    run = BranchAndBound(cfg, toy, Clock(budget), np.random.default_rng(1), 300)
    run.go(run.roots(), deal_to=2)
    kept = [part for _, _, b in run.queue for part in b.band_parts]
    assert kept and all(part.index is None for part in kept)
    before = len(run.prover.proofs)
    dealt = run.deal(2)
    assert all(dealt) and all(part.index is not None for part in kept)
    assert len(run.prover.proofs) == before + len({id(p) for p in kept})

    r = cfg.run(toy, budget)
    assert "2 workers" in r.messages
    assert r.probability.lower <= toy.truth() <= r.probability.upper
    proofs = [json.dumps(p, sort_keys=True) for p in r.certificate["proofs"]]
    assert len(set(proofs)) == len(proofs)
    verdict, why = check(toy, r, full=True)
    assert verdict is True, why


def test_the_queue_is_dealt_once_a_tenth_of_the_budget_is_spent():
    """``deal_after`` far beyond what the queue reaches: the dealing run still deals its queue once
    it has spent a tenth of its evaluations (here 150 of the 1500 per worker), and the two workers
    share the rest; the interval still contains the closed form of the 2x2 toy."""
    toy = MimoToy(2.0)
    r = ProbMu(target_width=1e-4, deal_after=10**6).run(
        toy, Budget(time_limit_s=GUARD_S, max_evaluations=3000, seed=1, workers=2))
    assert "2 workers" in r.messages
    assert r.probability.lower <= toy.truth() <= r.probability.upper


def test_the_column_proof_narrows_the_mimo_toy_around_its_closed_form():
    """The column proof (the default ``mimo_proof``) on the 2x2 toy: the interval contains ``P =
    0.64`` and narrows with the evaluations, its violations proved by column proofs only, all
    re-verified by the checker.  Measured (seed 1): [43.75 %, 75 %] at 100 evaluations, [63.48 %,
    64.45 %] at 400, [63.995 %, 64.005 %] at 1600, as the scalar proof (the toy's output direction
    does not turn)."""
    from vvbench_plugins.probcheck import check

    toy = MimoToy(2.0)
    widths = []
    for n in (100, 400, 1600):
        r = Fine().run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=n, seed=1))
        assert r.probability.lower <= toy.truth() <= r.probability.upper
        widths.append(r.probability.upper - r.probability.lower)
    assert widths[0] > widths[1] > widths[2] and widths[2] < 1e-3
    kinds = {p["kind"] for p in r.certificate["proofs"]}
    assert "column" in kinds and not {"bad", "direction"} & kinds
    verdict, why = check(toy, r)
    assert verdict is True, why
    with pytest.raises(ValueError, match="mimo_proof must be one of"):
        ProbMu(mimo_proof="row")


def _prover(cfg, toy):
    """The D-G prover of a branch and bound of ``toy`` with the settings ``cfg`` (nothing run)."""
    return BranchAndBound(cfg, toy, Clock(Budget(time_limit_s=GUARD_S)), np.random.default_rng(1), None).prover


def test_the_directions_are_the_best_pair_of_the_centre_and_the_points():
    """``Prover.directions`` takes per frequency the pair (the top singular vectors of the centre's
    response or of a point's) whose smallest value over the centre and the points is largest, for
    both proofs: checked against a loop over the candidates, on random 2x2 responses at two
    frequencies (the centre's from the 2x2 toy); the centre's pair is not the best on these."""
    toy = MimoToy(2.0)
    rng = np.random.default_rng(4)
    centre, cands = np.array([2.0, 1.5]), np.array([0.0, 1.0])
    F = rng.normal(size=(7, 2, 2, 2)) + 1j * rng.normal(size=(7, 2, 2, 2))
    for proof in ("column", "scalar"):
        prover = _prover(ProbMu(mimo_proof=proof), toy)
        us, vs = prover.directions(centre, cands, F)
        every = np.concatenate([prover.responses(centre[None, :], cands), F])
        for k in range(len(cands)):
            def score(u, v):
                return min(np.linalg.norm(R[k] @ v) if proof == "column" else abs(u.conj() @ R[k] @ v)
                           for R in every)

            scores = []
            for R in every:
                U, _, Vh = np.linalg.svd(R[k])
                scores.append(score(U[:, 0], Vh[0].conj()))
            assert score(us[k], vs[k]) == pytest.approx(max(scores), rel=1e-12)
            assert max(scores) > scores[0]
            assert np.linalg.norm(us[k]) == pytest.approx(1.0) and np.linalg.norm(vs[k]) == pytest.approx(1.0)


def test_a_direction_proof_tries_its_vertices_at_the_next_frequency():
    """The 2x2 moving-peak toy at the bound 5 on the box ``wn`` in [2.0, 2.1], ``b`` in [0.3, 0.35],
    its points at ``(wn, b) = (2.1, 0.3)`` and ``(2.055, 0.35)`` (their peaks the candidates):
    their smallest gain is 6 at 2.1 rad/s, where the vertex ``(2.0, 0.3)`` has 4.35 (closed
    form), and 5.52 at 2.055 rad/s, where every vertex is above 5.29.  The pre-check passes at the
    second frequency, the column proof is made there, and the closed-form gain at 2.055 rad/s is
    above the bound at 400 random points of the box."""
    toy = MimoPeakToy(5.0)
    names = [p.name for p in toy.parameters]
    at = {"wn": (2.0, 2.1), "b": (0.3, 0.35)}
    box = ProbBox(names, [at[n][0] for n in names], [at[n][1] for n in names], prob=0.1)
    points = ({"wn": 2.1, "b": 0.3}, {"wn": 2.055, "b": 0.35})
    box.X = np.array([[x[n] for n in names] for x in points])
    box.freqs, box.vals = np.array([x["wn"] for x in points]), np.zeros(len(points))
    prover = _prover(ProbMu(), toy)
    cands = prover.bad_frequencies(box)
    np.testing.assert_allclose(cands, [2.055, 2.1])
    assert prover.bad_by_direction(box, box.restrict(toy.lft), cands, prover.responses(box.X, cands))
    assert prover.counts["direction passed its vertices at a later frequency"] == 1
    proof = prover.proofs[box.bad_proof]
    assert proof["kind"] == "column"
    assert proof["certificate"]["band"] == [2.055, 2.055]
    X = np.random.default_rng(2).uniform(box.lo, box.hi, (400, 2))
    assert MimoPeakToy.gain(X[:, names.index("wn")], X[:, names.index("b")], 2.055).min() > 5.0


def test_a_tampered_column_proof_is_rejected():
    """A violation's column proof (``||F v|| > bound`` over its box) with its vector replaced by
    ``e1`` (``||F e1||^2 = 0.75 k1^2 + 0.25 k2^2`` on the toy, below the bound on its boxes), and
    one with a ``D`` made indefinite: the checker rejects both, naming the proof; a column proof
    in a certificate that says version 3 is refused."""
    import copy

    from vvbench import Result
    from vvbench_plugins.probcheck import check

    toy = MimoToy(2.0)
    r = Fine().run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=400, seed=1))
    assert check(toy, r, max_points=0)[0] is True
    k = next(i for i, p in enumerate(r.certificate["proofs"]) if p["kind"] == "column")
    c = copy.deepcopy(r.certificate)
    c["proofs"][k]["v"] = {"re": [[1.0], [0.0]], "im": [[0.0], [0.0]]}
    verdict, why = check(toy, Result(certificate=c, probability=r.probability), max_points=0)
    assert verdict is False and f"proof {k} (column)" in why, why
    c = copy.deepcopy(r.certificate)
    record = c["proofs"][k]["certificate"]["intervals"][0]
    record["D"][0] = {"re": [[-1.0]], "im": [[0.0]]}
    verdict, why = check(toy, Result(certificate=c, probability=r.probability), max_points=0)
    assert verdict is False and f"proof {k} (column)" in why, why
    from vvbench.certificates import CertificateError, ProbBoxes

    c = copy.deepcopy(r.certificate)
    c["version"] = 3  # column proofs came with version 4
    with pytest.raises(CertificateError, match="column proof needs version 4"):
        ProbBoxes.from_json(c)


def test_a_tampered_direction_proof_is_rejected():
    """The vectors of a direction proof replaced by ``e1`` (not the rotated direction): the bound of
    the inverse of ``e1^H F v`` does not hold with the recorded scalings."""
    import copy

    from vvbench import Result
    from vvbench_plugins.probcheck import check

    toy = MimoToy(2.0)
    r = ProbMu(target_width=1e-4, mimo_proof="scalar").run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=400, seed=1))
    c = copy.deepcopy(r.certificate)
    k = next(i for i, p in enumerate(c["proofs"]) if p["kind"] == "direction")
    c["proofs"][k]["u"] = {"re": [[1.0], [0.0]], "im": [[0.0], [0.0]]}
    verdict, why = check(toy, Result(certificate=c, probability=r.probability), max_points=0)
    assert verdict is False and f"proof {k} (direction)" in why, why


def test_a_bad_cover_proves_a_violation_that_no_single_frequency_shows():
    """The moving-peak toy (``P = 0.5`` at the bound 6: ``b > 0.3``, closed form): its peak follows
    ``wn`` across [1.8, 2.2], and at one frequency the gain stays above 6 over a ``wn``-range of
    0.18 rad/s at most (``b = 0.5``).  Bad covers cut a violating box into pieces proved bad at
    frequencies of their own; at the same evaluations they prove more than the branch and bound
    alone, every bad box holds violating points only, and probcheck re-verifies every proof.

    Measured (seed 1, 300 evaluations, six points a box): lower bound 42.2 % with bad covers,
    18.75 % without (6.25 % with twelve points a box)."""
    from vvbench_plugins.probcheck import check

    toy = MovingPeakToy(6.0)
    runs = {c: ProbMu(target_width=1e-4, bad_cover=c).run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=300,
                                                                       seed=1)) for c in (0, 16)}
    for r in runs.values():
        assert r.probability.lower <= toy.truth() <= r.probability.upper
        # the running totals (history, target-width stop) count every decided box, cover pieces too
        assert r.certificate["history"][-1][1] == pytest.approx(r.probability.lower, rel=1e-9, abs=1e-12)
    r = runs[16]
    assert r.probability.lower > runs[0].probability.lower
    pieces = int(next(m for m in r.messages if "bad pieces" in m).split("bad pieces ")[1].split(",")[0])
    assert pieces > 0
    w0 = {p["certificate"]["intervals"][0]["lo"] for p in r.certificate["proofs"] if p["kind"] == "bad"}
    assert len(w0) > 2  # the pieces are proved at frequencies of their own
    verdict, why = check(toy, r)
    assert verdict is True, why
    j = toy.parameter_names.index("b")
    rng = np.random.default_rng(3)
    for lo, hi, status, *_ in r.certificate["boxes"]:
        if status == "bad":
            X = np.array(lo) + rng.random((20, 2)) * (np.array(hi) - np.array(lo))
            assert np.all(X[:, j] > toy.bound * toy.zeta)  # the band norm is b / zeta


@pytest.mark.parametrize("value", [-1, 1.5, True])
def test_bad_cover_setting_is_checked(value):
    with pytest.raises(ValueError, match=f"bad_cover must be an integer >= 0 .*got {value!r}"):
        ProbMu(bad_cover=value)


@pytest.mark.parametrize("value", [-1, 1.5, True])
def test_deal_after_setting_is_checked(value):
    with pytest.raises(ValueError, match=f"deal_after must be an integer >= 0 .*got {value!r}"):
        ProbMu(deal_after=value)


def test_the_point_settings_are_checked_and_give_the_same_run_on_a_toy():
    """The points' values only guide the search: on the toy, whose peak the modal sweep finds
    exactly and the response sweep to rounding, certified, modal and response points make the
    same boxes."""
    with pytest.raises(ValueError, match="certified_points must be true or false, got 1"):
        ProbMu(certified_points=1)
    with pytest.raises(ValueError, match="point_sweep must be one of .*got 'grid'"):
        ProbMu(point_sweep="grid")
    toy = BiproperToy(2.0)
    kinds = {"certified": {"certified_points": True}, "modal": {"point_sweep": "modal"},
             "response": {"point_sweep": "response"}}
    runs = {k: ProbMu(target_width=1e-4, **kw).run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=200, seed=1))
            for k, kw in kinds.items()}
    for k, r in runs.items():
        assert r.certificate["boxes"] == runs["certified"].certificate["boxes"]
        assert f"{k} points" in r.messages[2]


def test_the_automatic_sweep_takes_the_modal_one_where_a_lightly_damped_mode_is_in_the_band():
    """The damped-mode toy (``zeta = 0.005``, ``wn`` in [1.8, 2.2]) on its band [0, 12] holds the
    mode: modal; on [5, 8] (the mode outside, beyond the grid spacing's margin) and the biproper
    toy (a real pole at 1): response; a band up to infinity: modal; and Req2's bands as the
    docstring says (its loop on [11, 12] rad/s, its whole band [0, 12] with the arrays' modes)."""
    auto = ProbMu()
    assert auto.point_sweep == "auto"
    toy = DampedModeToy()
    assert point_sweep(auto, toy) == "modal"
    toy.band = (5.0, 8.0)
    assert point_sweep(auto, toy) == "response"
    toy.band = (5.0, np.inf)
    assert point_sweep(auto, toy) == "modal"
    assert point_sweep(auto, BiproperToy(2.0)) == "response"
    assert point_sweep(ProbMu(point_sweep="modal"), BiproperToy(2.0)) == "modal"
    assert point_sweep(auto, vvbench.problem(LOOP2).folded) == "response"
    assert point_sweep(auto, vvbench.problem("req2@optimal").folded) == "modal"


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
        from vvbench.mu import certificate_holds
        from vvbench.numerics import freqresp
        for iv in cover.intervals:
            w = iv.lo + 0.5 * (min(iv.hi, iv.lo + 100.0) - iv.lo)
            ss = sweeper.scaled_ss(iv.certificate.info["scaling"])
            assert certificate_holds(freqresp(*ss, [w])[0], sweeper.structure, iv.certificate)


@pytest.mark.slow
def test_unstable_points_count_as_violations_and_stable_boxes_are_proved_good():
    toy = FeedbackToy(1.0)  # P = (1.5 - 0.5) / 2 = 0.5: k in (0.5, 1) too large a gain, k > 1 unstable
    r = Fine().run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=3000, seed=2))
    pr = r.probability
    assert pr.lower <= toy.truth() <= pr.upper
    # not biproper: no bad proofs, but the good side reaches k = 0.5 (stability covers included)
    assert pr.lower == 0.0 and pr.upper < toy.truth() + 0.01  # 0.5039 measured: boxes halve towards 0.5
    assert any("stability proofs" in m for m in r.messages)


@pytest.mark.parametrize("sweep", ["modal", "response"])
def test_a_box_whose_points_look_satisfying_is_not_proved_stable_unless_its_centre_is(sweep):
    """The low-gain toy on ``c`` in ``[-2, -1]``: every point unstable, yet with the response sweep
    its points' band gains (at most ``1 / sqrt(2)``) look satisfying, and no pole crosses the axis
    inside the box, so a stability cover of it succeeds; the stability proof's own test of its
    centre refuses it.  On ``[1, 2]`` (stable) the same proof succeeds.  On the whole range the run's
    interval holds the closed form 1/2."""
    from vvbench_plugins.probcheck import check

    toy = UnstableLowGainToy()
    run = BranchAndBound(ProbMu(point_sweep=sweep), toy, Clock(Budget(time_limit_s=GUARD_S)),
                         np.random.default_rng(0), None)
    for lo, hi, stable in ((-2.0, -1.0, False), (1.0, 2.0, True)):
        box = ProbBox(("c",), np.array([lo]), np.array([hi]))
        run.sample(box)
        assert bool(np.all(np.isfinite(box.vals))) == (sweep == "response" or stable)
        assert bool(np.all(box.vals < toy.bound)) == (sweep == "response" or stable)
        assert run.prover.robustly_stable(box, box.restrict(toy.lft)) is stable
    r = ProbMu(target_width=1e-4, point_sweep=sweep).run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=400,
                                                                       seed=1))
    assert r.probability.lower <= toy.truth() <= r.probability.upper < toy.truth() + 0.05
    verdict, why = check(toy, r)
    assert verdict is True, why


def test_supports():
    a = ProbMu()
    assert a.supports(vvbench.problem("req2:loop2:band=11-12@initial"))
    assert not a.supports(vvbench.problem("req3"))
    assert not a.supports(vvbench.problem("req2/grid72"))


def test_the_plot_hook_draws_a_run_of_its_own(tmp_path):
    toy = BiproperToy(2.0)
    r = Fine().run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=60, seed=1))
    path = vvbench_plot_result(problem=toy, analyzer=ProbMu.name, result=r, path=tmp_path / "boxes.png")
    assert path == tmp_path / "boxes.png" and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


LOOP2 = "req2:loop2:band=11-12@initial"


@pytest.fixture(scope="module")
def loop2_run():
    """The run on loop 2, with the folded problem it ran on and its certificate unwrapped (the
    boxes are the folded problem's: theta on one period)."""
    p = vvbench.problem(LOOP2)
    # bounded by evaluations, in one process: the interval reached is the same on any machine
    r = ProbMu().run(p, Budget(time_limit_s=GUARD_S, max_evaluations=LOOP2_EVALUATIONS, seed=0, workers=1))
    assert r.certificate["kind"] == "folded" and r.certificate["problem"] == p.folded.id
    r.certificate = r.certificate["certificate"]
    return p.folded, r


@pytest.mark.slow
def test_req2_loop2_interval_meets_monte_carlo_and_no_good_box_holds_a_violation(loop2_run):
    p, r = loop2_run
    pr = r.probability
    assert pr.confidence is None and 0.0 <= pr.lower <= pr.upper <= 1.0
    run = MonteCarlo().run(p, Budget(time_limit_s=GUARD_S, max_evaluations=2000, seed=3))
    mc = run.probability
    assert pr.lower <= mc.upper and mc.lower <= pr.upper
    # no good box holds a verified violation: random points, and the worst Monte Carlo witnesses
    names = r.certificate["parameters"]
    good = [(np.array(lo), np.array(hi)) for lo, hi, s, *_ in r.certificate["boxes"] if s == "good"]
    rng = np.random.default_rng(7)
    points = [np.array([q.low + rng.random() * (q.high - q.low) for q in p.parameters]) for _ in range(300)]
    points.append(np.array([run.witness["parameters"][n] for n in names]))  # the worst sample
    assert run.lower_bound > p.bound
    for x in points:
        value, _ = p.hinfnorm({n: float(v) for n, v in zip(names, x)})
        if value > p.bound:
            assert not any(np.all(lo <= x) and np.all(x <= hi) for lo, hi in good)


@pytest.mark.slow
def test_req2_loop2_inside_the_paper_interval(loop2_run):
    """docs/benchmark.md, section 8 (STOWAT): loop 2 of the initial gains on [11, 12] rad/s in [0.5 %, 3.7 %].

    Measured at 12 000 evaluations (one process, on the folded realization, 24 points a box by the
    response sweep, the default here): [1.038 %, 3.137 %] (11 825 points, 184 D-G solves); by the
    modal sweep [0.977 %, 3.125 %] (182 solves); with 12 certified points a box
    [0.751 %, 3.021 %] (11 778 points, 234 D-G solves; [0.751 %, 3.015 %] with 252 solves when a band cover
    went on past a frequency above the bound, within 8 solves); on the whole circle folded inside the run, as before,
    [0.916 %, 3.088 %] (11 726 points, 283 solves), and at 6 000 [0.525 %, 3.223 %].  At equal
    evaluations the folded realization is not tighter: it makes each solve cheaper, not fewer."""
    _, r = loop2_run
    assert 0.005 <= r.probability.lower and r.probability.upper <= 0.037, r.messages


@pytest.mark.slow
def test_req2_loop2_bad_boxes_hold_no_satisfying_point(loop2_run):
    """Every box claimed bad violates the requirement at random points of it (exact band norms,
    not the proof's D-G bound), and the leaves of the certificate tile the box (probability 1)."""
    p, r = loop2_run
    cert = r.certificate
    assert abs(sum(math.prod(np.array(hi) - np.array(lo)) for lo, hi, *_ in cert["boxes"])
               - math.prod(np.array(cert["ranges"])[:, 1] - np.array(cert["ranges"])[:, 0])) < 1e-9 * math.prod(
        np.array(cert["ranges"])[:, 1] - np.array(cert["ranges"])[:, 0])
    bad = [(np.array(lo), np.array(hi)) for lo, hi, s, *_ in cert["boxes"] if s == "bad"]
    assert bad and r.probability.lower > 0
    names = cert["parameters"]
    rng = np.random.default_rng(11)
    for lo, hi in [bad[i] for i in rng.choice(len(bad), min(40, len(bad)), replace=False)]:
        x = lo + rng.random(len(lo)) * (hi - lo)
        value, _ = p.hinfnorm({n: float(v) for n, v in zip(names, x)})
        assert value > p.bound


@pytest.mark.slow
def test_a_cover_stops_at_its_solve_budget():
    """``max_solves``: a stability cover of a 45-degree piece of Req2 (31 solves when complete,
    measured) stops, incomplete, before its fourth solve, and says why."""
    lfr = vvbench.problem(LOOP2).lft.restrict({"theta": (0.0, np.pi / 4)})
    cover = cover_band(Sweeper(lfr, stability=True), (0.0, np.inf), 0.999, max_solves=3)
    assert not cover.complete and cover.solves == 3 and cover.value == np.inf
    assert "gave up after 3 D-G solves" in cover.message


def test_a_cover_stopped_part_way_leaves_its_start_to_the_parts():
    """The high-pass toy with covers of one solve (``band_solves=1``): a box's first cover stops
    after its first interval, and its parts cover only the rest of the band; a part proved good
    names both band proofs, whose bands join at the frequency the first reached, each about a box
    that contains it.  The interval contains the closed form and probcheck re-verifies every
    proof.  Without the kept start (covers from the band's lower end, as a run with the default
    budget of solves does on this toy) no box names two band proofs."""
    from vvbench_plugins.probcheck import check

    toy = HighPassToy(2.0)
    r = ProbMu(target_width=1e-4, band_solves=1).run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=300,
                                                                 seed=1))
    assert r.probability.lower <= toy.truth() <= r.probability.upper
    c = r.certificate
    chains = [b for b in c["boxes"] if b[2] == "good" and isinstance(b[3]["band"], list)]
    assert chains
    for lo, hi, _, refs in chains:
        bands = [c["proofs"][i]["certificate"]["band"] for i in refs["band"]]
        assert bands[0][0] == toy.band[0] and bands[-1][1] == toy.band[1]
        assert all(a[1] == b[0] for a, b in zip(bands, bands[1:]))
        for i in refs["band"]:
            assert c["proofs"][i]["lo"][0] <= lo[0] and hi[0] <= c["proofs"][i]["hi"][0]
    verdict, why = check(toy, r)
    assert verdict is True, why
    default = ProbMu(target_width=1e-4).run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=300, seed=1))
    assert not any(isinstance(b[3].get("band"), list) for b in default.certificate["boxes"] if len(b) > 3)


def test_bad_split_follows_the_axis_that_moves_the_frequency():
    """Two frequencies, the dip below the bound at the vertex (1, 0) at the first and at (1, 1) at
    the second (the peak frequency moves with the second axis): no half along axis 0 is above the
    bound at one frequency (score 1), both halves along axis 1 are (score 2)."""
    box = ProbBox(("a", "b"), np.zeros(2), np.ones(2), 1.0)
    X = np.array([[0, 0], [1, 0], [0, 1], [1, 1], [0.5, 0.5]], float)
    G = np.array([[2, 1, 2, 2, 2], [2, 2, 2, 1, 2]], float)
    assert bad_split(box, X, G) == 1
    assert bad_split(box, X, G[:, [0, 2, 1, 3, 4]]) == 0  # the roles of the axes swapped


@pytest.mark.slow
def test_bad_proof_reuses_a_neighbours_scalings_and_only_where_they_hold():
    """Req2 loop 2: a box of the violation region (theta 83-84.4 deg, w1 6.58-6.65, JByy 40-44, the
    others full; found by a 300 s run) proved bad by one D-G solve; its neighbour in theta by those
    scalings (no solve); a box at w1 5.0-5.07 (outside the region: a point there is below the bound
    at the frequency, checked exactly) is not, whatever the scalings kept."""
    p = vvbench.problem(LOOP2)
    run = BranchAndBound(ProbMu(), p, Clock(Budget(time_limit_s=GUARD_S)), np.random.default_rng(0), None)
    prover = run.prover
    lo = np.array([800.0, 60.0, 40.0, 64.0, 6.58, 15.44, 28.32, 1.44807786])
    hi = np.array([1200.0, 90.0, 44.0, 96.0, 6.65, 23.16, 42.48, 1.47262156])

    def box(lo, hi):
        b = ProbBox(run.names, lo, hi)
        run.sample(b)
        return b, b.restrict(p.lft)

    b1, s1 = box(lo, hi)
    assert prover.prove_bad(b1, s1) and prover.solves == 1 and len(prover.bad_hints) == 1
    shift = np.where(np.arange(8) == 7, hi - lo, 0.0)
    b2, s2 = box(lo + shift, hi + shift)
    assert prover.prove_bad(b2, s2) and prover.solves == 1
    assert prover.counts["bad proofs by reused scalings"] == 1
    assert np.all(b2.vals > p.bound)  # its points do violate (exact band norms)
    b3, s3 = box(np.where(np.arange(8) == 4, 5.0, lo), np.where(np.arange(8) == 4, 5.07, hi))
    inv = s3.inv()
    for w0 in (11.0, 11.2, 11.5):
        M = inv.frequency_lft([w0])[1][0]
        centre = run.normalized(b3.centre[None, :])[0]
        assert prover.smallest_gains(b3.X, [w0]).min() <= p.bound  # a witness: "bad" would be false
        assert not prover.reused_bad(inv, M, centre)


def test_a_direction_proof_is_solved_only_where_every_vertex_clears_the_bound():
    """The 2x2 toy: a box whose points all violate (``k1 > 2`` at each) but whose lower vertices
    have ``k1 = 1.999``, below the bound, fails its direction proof's pre-check without a solve;
    the same box with ``k1 >= 2.001`` is proved bad by one solve."""
    toy = MimoToy(2.0)
    run = BranchAndBound(ProbMu(), toy, Clock(Budget(time_limit_s=GUARD_S)), np.random.default_rng(0), None)
    prover = run.prover

    def box(k1):
        b = ProbBox(run.names, np.array([k1, 0.5]), np.array([3.0, 1.0]))
        run.sample(b)
        return b, b.restrict(toy.lft)

    b, sub = box(1.999)
    assert np.all(b.vals > toy.bound)  # its points violate: only a vertex shows the proof impossible
    assert not prover.prove_bad(b, sub) and prover.solves == 0
    assert prover.counts["direction failed at vertices"] == 1
    b, sub = box(2.001)
    assert prover.prove_bad(b, sub) and prover.solves == 1
    assert prover.counts["bad proofs by direction"] == 1


@pytest.mark.slow
def test_a_declared_period_is_checked_before_the_range_is_folded():
    """The feedback toy is not periodic in k: a declared period (the range is two of them) is
    refused, with a message, and the interval still contains the closed form; Req2's theta (period
    pi, docs/benchmark.md, section 2) is folded: 4 pieces of 45 degrees on [-pi, 0], each standing for
    itself and its image, their probabilities adding to 1."""
    toy = FeedbackToy(1.0, period=1.0)
    r = ProbMu().run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=400, seed=0))
    assert any("k not folded" in m and "not confirmed" in m for m in r.messages)
    assert r.probability.lower <= toy.truth() <= r.probability.upper
    run = BranchAndBound(ProbMu(), vvbench.problem(LOOP2), Clock(Budget(time_limit_s=GUARD_S)),
                         np.random.default_rng(0), None)
    assert list(run.folding.periods) == [7] and "theta folded" in run.fold_messages[0]
    roots = run.roots()
    assert len(roots) == 4 and all(b.hi[7] <= 1e-15 for b in roots)
    rows = run.leaf_rows(roots)
    assert len(rows) == 8 and abs(sum(r[3] for r in rows) - 1.0) < 1e-12
    edges = sorted((r[0][7], r[1][7]) for r in rows)
    assert edges[0][0] == -np.pi and edges[-1][1] == np.pi
    assert all(abs(a[1] - b[0]) < 1e-12 for a, b in zip(edges, edges[1:]))  # the images tile the circle


def test_a_problem_with_a_folded_form_runs_on_it_when_its_angle_is_uniform():
    """The rotated toy (theta uniform, period pi; P = 1/2 in closed form) runs on its folded form,
    4 channels instead of 8, with its angle cut into pieces as wide as on the circle; the harness
    checks the fold and probcheck the boxes.  A normal marginal on theta keeps the internal
    folding: the image of a truncated normal on the circle is not the normal on one period, and a
    folded certificate that states one is refused."""
    import copy

    from vvbench.harness import certificates as hc
    from vvbench.harness.registry import load_registry

    toy = RotatedGainToy()
    r = ProbMu().run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=600, seed=0))
    assert r.certificate["kind"] == "folded" and r.certificate["problem"] == "rotated-gain-toy#folded"
    assert r.messages[0].startswith("run on one period: rotated-gain-toy#folded (4 parameter channels, 8 unfolded; "
                                    "4 angle pieces)")
    assert r.probability.lower <= toy.truth() <= r.probability.upper < 1
    hook = load_registry(extra=["vvbench_plugins.probcheck"], entry_points=False).hook
    status, msgs, _, _ = hc.check_certificates(hook, toy, r, 120.0)
    assert status == hc.CERTIFIED, msgs
    bad = copy.deepcopy(r)
    bad.certificate["certificate"]["distribution"] = {"theta": ["normal", 1.0, 0.0]}
    status, msgs, _, _ = hc.check_certificates(hook, toy, bad, 120.0)
    assert status == hc.REJECTED and any("needs its periodic parameters ['theta'] uniform" in m for m in msgs), msgs
    normal = ProbMu(marginals={"theta": ["normal", 1.0]}).run(toy, Budget(time_limit_s=GUARD_S, max_evaluations=300,
                                                                          seed=0))
    assert normal.certificate["kind"] == "prob-boxes"
