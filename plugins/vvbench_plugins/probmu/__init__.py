"""``prob-mu``: guaranteed bounds on the probability of violation, by branch and bound on the box.

The method of ONERA's STOWAT (Thai, Roos and Biannic, "Probabilistic
mu-analysis for stability and H-infinity performance", ACC 2019; Biannic et
al., "Advanced probabilistic mu-analysis techniques for AOCS validation",
European Journal of Control 62, 2021).  The parameter box (theta included,
split in angle) is partitioned into sub-boxes, each

- **good**: the requirement holds at every point of the box;
- **bad**: it is violated at every point of the box;
- **undecided**.

With the exact box probabilities of :class:`vvbench.lft.Distribution`,
``P(bad boxes) <= P(violation) <= 1 - P(good boxes)``: guaranteed bounds
(``ProbabilityBounds(confidence=None)``).

Each box is first evaluated at its centre and a few random points
(:class:`vvbench.analysis.Evaluator`: the frequency response, or the modal
sweep where a lightly damped mode lies in the band, :attr:`ProbMu.point_sweep`): a violating point rules out
"good", a satisfying one rules out "bad", and the impossible proof is
skipped.

Folding
    A parameter that declares a period (``Parameter.period``: Req2's theta,
    pi, docs/benchmark.md, section 2) and whose range is a whole number of periods is
    folded (:attr:`ProbMu.fold`): the branch and bound runs on the first
    period and each box stands for its images, whose probabilities add to
    its own (for any marginal); every image is a leaf of the certificate.
    The period is checked first, on the frequency responses at random
    points (:class:`.folding.Folding`): a wrong declaration is refused, with a
    message.

Start
    Each angle parameter (theta) is cut into :attr:`ProbMu.angle_boxes`
    equal pieces over its range, the share of them in its first period when
    folded (the restricted LFRs of the whole circle give no usable D-G bound
    at low frequency, as in ``mu-lmi``).  With ``budget.workers = k > 1``
    the pieces are dealt to ``k`` forked workers (this process one of
    them), each running its own branch and bound on its share, and the
    decided probabilities are summed; with :attr:`ProbMu.deal_after` one
    branch and bound runs first, and its queue is dealt instead
    (:func:`.search.deal_boxes`).

Robust stability (once per piece, inherited by every part of it)
    :func:`vvbench.mu.cover_band` of a *stability* sweeper
    (mu of the uncertainty loop ``M11(jw)`` alone, certificates of kind
    ``"mu"``) on ``[0, inf]`` at the level :attr:`ProbMu.stability_level`
    ``< 1``: with one stable point, no closed-loop pole crosses the
    imaginary axis over the piece, so the whole piece is stable (the
    zero-exclusion argument; Zhou, Doyle & Glover, *Robust and Optimal
    Control*, 1996, thm. 11.8).  The last interval reaches infinity by the
    Hamiltonian test (no crossing above its start) and is checked at
    ``M(j inf) = D11``.  A violating point is not an unstable one: the proof
    is attempted on every piece, whatever its points.

Good proof
    The box's points all satisfy the requirement, its piece (or the box) is
    robustly stable, and :func:`vvbench.mu.cover_band` of
    ``lfr.restrict(box)`` on the band at the bound is complete: certified
    D-G intervals without gaps, ``||F(box)||_band <= bound`` at every
    stable point of the box.  A band bound is inherited too: a box whose
    stability failed keeps it when split.  A cover that needs more than
    :attr:`ProbMu.band_solves` solves gives up (the box is split: its parts
    lie further from the bound), and so does one that meets a frequency
    whose local D-G bound exceeds the bound (``stop_above`` of
    :func:`vvbench.mu.cover_band`); its parts then wait, as after a failed
    solve at the peak, until their points lie that far below the bound
    (the excess shrunk with the box).  What such a cover did certify is kept:
    its intervals within the bound that reach without a gap from where the
    cover started (the band's lower end, or where an ancestor's kept part
    ends) hold on every part of the box, so the parts cover only
    the rest of the band, and a part proved good names those proofs and its
    own (a ``prob-boxes`` certificate of version 3 and later).

Bad proof (sufficient)
    At a frequency ``w0`` in the band, a certified worst-case gain bound
    ``g`` of the inverse ``lfr.restrict(box).inv()`` (a biproper
    requirement: Req2's input sensitivity, ``S(inf) = I``) with ``g < 1 /
    bound`` gives ``sigma_min(S(jw0)) > bound`` at every point of the box, so
    the requirement is violated everywhere (unstable points violate it too:
    no stability proof is needed).  ``w0`` is the points' peak frequency at
    which the box's points and then its vertices are the most uniformly
    above the bound (none may be below: then no proof is possible and none
    is tried); the scalings of the nearest earlier bad proofs are tried
    first (:data:`BAD_HINTS_TRIED`, a few ms each), then one single-frequency
    D-G solve (:meth:`vvbench.mu.DGProblem.upper_bound`).  For a MIMO
    requirement, whose violation ``sigma_max > bound`` the inverse cannot
    show, ``||F(jw0) v|| > bound`` over the box (``sigma_max >= ||F v||``,
    ``v`` the top right singular vector at the box's centre or at one of
    its points) by the
    S-procedure with D-G multipliers of :func:`vvbench.mu.column_lower_bound`,
    which the output direction may turn across, or with
    :attr:`ProbMu.mimo_proof` ``"scalar"`` a D-G bound at one frequency of
    the inverse of the scalar ``u^H F(jw0) v`` (``u`` the top left singular
    vector there).

Bad cover (several frequencies)
    A box violates where each of its points violates at *some* frequency of
    the band; when no single frequency holds the whole box above the bound
    (the peak moves across it), the box is cut into pieces, each proved bad
    at a frequency of its own by the single-frequency proof (the box's
    points inside the piece and its vertices choose the frequency and rule
    a solve in or out, without exact evaluations), halved along
    :func:`.splitting.bad_split` where a piece fails, up to
    :attr:`ProbMu.bad_cover` pieces tried.  The pieces proved are bad boxes
    (each with its own proof in the certificate); the others go back to the
    queue in place of the box's halves.

Branching: the undecided box carrying the most probability first, split at
its midpoint along the axis along which the values of its points
(its own and those its parent had inside it) vary most, by least squares
in the box's normalized coordinates (:attr:`ProbMu.split`; on Req2 loop 2
that finds w1, theta and JByy: mB, JBxx, JBzz and w2 have no effect on
``S22`` there).  After a failed bad attempt the fit is on ``sigma_min`` at
that attempt's frequency, or, once it reached the vertices, along the axis
whose worse half comes nearest a proof at one frequency
(:func:`.splitting.bad_split`); a mixed box is split along a relevant axis whose
half holds no violating point.  A failed single-frequency D-G bound leaves
its excess over the points' values to the children, shrunk by ``2^(-1/n)``
per split (``n`` axes the values depend on): a child tries again once its
own points plus that excess would pass.
Stops at the target width :attr:`ProbMu.target_width` or at the budget
(85 % of the time limit).

The leaf boxes, the proof of every decided box and the history of the
interval travel in ``Result.certificate`` (a version-4 ``prob-boxes``
certificate, :class:`vvbench.certificates.ProbBoxes`)::

    {"kind": "prob-boxes", "version": 4, "parameters": [names],
     "ranges": [[low, high] per parameter], "bound": .., "band": [..], "distribution": {..},
     "boxes": [[[lo per parameter], [hi per parameter], "good" | "bad" | "undecided",
                {"band": i or [i, ...], "stability": j} | {"bad": k} | {}], ...],
     "proofs": [{"kind": .., "lo": [..], "hi": [..], "certificate": dg-intervals}, ...],
     "history": [[seconds, lower, upper, boxes], ...]}

Each proof is recorded where it is made, on its own box: a band cover on
the box (or the ancestor) whose cover succeeded, the start of the band on
each ancestor whose cover stopped part-way, a stability cover on the
angle piece (or the box), a bad proof's single-frequency scalings of the
inverse on the box; the images of a folded box name the proofs of their
box.  ``probcheck`` re-verifies them from the problem alone.

from which prob-mu draws its picture (:mod:`.plot`, through the
``vvbench_plot_result`` hook: the leaderboard shows it for every prob-mu row).

The parts: :mod:`.boxes` (what is known of a box), :mod:`.folding`,
:mod:`.proofs` (good, bad, robust stability), :mod:`.splitting` (the split
rules), :mod:`.search` (the queue).
"""

from __future__ import annotations

import math
import time

import numpy as np

from vvbench import Analyzer, ProbabilityBounds, Result, hookimpl
from vvbench.analysis import (SWEEPS, Best, Clock, check_choice, check_count, check_flag, check_number,
                              folded_result, run_in_workers)
from vvbench.certificates import ProbBoxes
from vvbench.lft import Distribution, check_marginals

from .boxes import BAD, GOOD, UNDECIDED, ProbBox
from .proofs import MIMO_PROOFS
from .search import BranchAndBound
from .splitting import RULES

__all__ = ["BAD", "GOOD", "UNDECIDED", "BranchAndBound", "ProbBox", "ProbMu", "vvbench_plot_result"]


class ProbMu(Analyzer):
    """Guaranteed bounds on P(violation) by branch and bound with mu certificates.

    Parameters
    ----------
    target_width : float
        Stop once ``upper - lower`` is at most this.
    fold : bool
        Run on the problem's folded form where it has one
        (:attr:`vvbench.Problem.folded`: the benchmark's full box, theta on
        one period with 8 repetitions instead of 16) and the folded
        parameters are uniform, the certificate wrapped as ``"folded"``;
        otherwise fold each parameter with a ``period`` (:class:`vvbench.Parameter`)
        whose range is a whole number of periods: the branch and bound runs
        on one period and every box stands for its images too (Req2's theta,
        period pi: half the work); the period is checked first.
    marginals : dict or None
        Marginals of the parameters in the JSON of
        :class:`vvbench.lft.Distribution`, e.g. ``{"JBxx": ["normal", 5.0]}``
        (a normal of sd 5 around the nominal value, truncated to the range)
        or ``{"mB": ["scipy", "beta", {"a": 2, "b": 2, "loc": 800, "scale":
        200}]}``; missing names, ``None`` or ``{}`` are uniform.  The
        certificate states them, the row's probability names them
        (:attr:`vvbench.lft.Distribution.label`), and ``montecarlo`` given
        the same ``marginals`` samples the same distribution.
    points_per_box : int or None
        Random points evaluated per box, besides its centre (the parent's
        points in it are kept); ``None`` (default): three per parameter, at
        least six (24 on the benchmark's eight).  The split's least-squares
        fit needs more points than parameters.  Measured at 150 s on one core (one run
        each, the modal points): on ``req2:loop2:band=11-12@initial`` 6, 12,
        24 and 36 points left 2.48, 1.23, 1.11 and 1.13 points of
        probability undecided; 24 against 12 gave 10.10 against 10.51 on the
        MIMO ``req2:band=11-12@initial`` and 10.35 against 10.55 on
        ``req2@optimal``.  Fewer points let more boxes that cannot be proved
        reach a solve, which fails; more cost more than they save.
    certified_points : bool
        Evaluate the points with the certified band norm (the Hamiltonian
        test of :class:`vvbench.analysis.Evaluator`).  Off by default: a
        point's value is then the gain at the modal sweep's best frequency
        (``Evaluator(certified=False)``), a lower bound of its band norm,
        exact where evaluated.  The points only choose what to try and where
        to split (every decided box has a D-G proof) and give the run's
        witness, which the harness re-evaluates, so a value found a little
        low costs at most a failed proof.  On Req2 loop 2's band ``[11,
        12]`` rad/s the two agree to the last bit, and a point costs 0.27 of
        the certified one.
    point_sweep : {"auto", "modal", "response"}
        How the uncertified points are evaluated (``certified_points``
        false).  ``"modal"``: by the modal sweep, which finds the peaks of
        lightly damped modes from the poles.  ``"response"``: by the
        frequency response through ``M(jw)`` refined about its peaks
        (``Evaluator(sweep="response")``,
        :func:`vvbench.analysis.response_peaks`), sampled also at the peak
        frequency of the worst point the box inherited: cheaper, but a grid
        of 16 may miss the narrow peak of a lightly damped mode inside the
        band.  Those points test no stability: a stability proof tests the
        centre of its box itself.  ``"auto"`` (default): the response sweep
        unless a pole of damping ratio below 0.05 has its frequency in the
        band at the box's centre or one of 16 seeded points
        (:func:`.search.damped_poles_in_band`): Req2's ``[11, 12]`` rad/s
        and Req1's ``[0, 2]`` take the response sweep, ``req2@optimal``'s
        ``[0, 12]`` (the arrays' first mode near 5.7 rad/s) the modal one.
        A band that reaches infinity always takes the modal sweep.  Run at
        the same time as the modal sweep, one worker each, 300 s
        (``benchmarks/probmu_ab.py``, seeds 1 and 7), the response sweep
        narrowed ``req2:loop2:band=11-12@initial`` from 0.788 to 0.744 and
        from 0.769 to 0.753 points, and the MIMO ``req2:band=11-12@initial``
        from 7.199 to 6.647 and from 5.222 to 4.924 (4 to 24 % more points
        in the same time); on ``req2@optimal`` a form of it that also ran
        the modal sweep at each box's centre gave ``[0 %, 11.04 %]`` against
        ``[0 %, 7.81 %]``.
    angle_boxes : int
        Equal pieces each angle parameter is cut into before the branch and
        bound (as mu-lmi: the restricted LFRs of a whole circle give no
        usable D-G bound at low frequency).
    band_solves : int
        D-G solves a band cover of a box may take before the box is split
        instead.  Successful covers took 1 to 4 on Req2 loop 2's band
        ``[11, 12]`` rad/s (one that failed took 139), 19 to 32 on the whole
        band ``[0, 12]`` of ``req2@optimal``, where a cover crosses the
        flexible modes.  Measured at 300 s (two workers, one run each):
        ``req2@optimal`` reached ``[0 %, 24.2 %]`` with 8, ``[0 %, 17.3 %]``
        with 16, ``[0 %, 3.42 %]`` with 32, ``[0 %, 5.08 %]`` with 48 and 96;
        loop 2 ``[1.752 %, 2.679 %]`` with 8 and ``[1.772 %, 2.665 %]`` with
        32 (a failed cover there costs more, but is rare).
    stability_level : float
        The mu level a stability cover certifies (any level below 1 proves it).
    band_frequency : bool
        Where a box's pointwise band cover stops within its ``band_solves``,
        cover what it left with frequency-parameter intervals (one D-G solve
        certifies a whole interval, through the lightly damped modes:
        :func:`vvbench.mu.cover_band` with ``frequency="fallback"``), within
        ``band_solves`` more solves.  Off by default: on ``req2:loop1@optimal``
        (300 s, both cores) it gave ``[0 %, 0.78 %]`` in 270 s against
        ``[0 %, 0 %]`` in 125 s without (a frequency solve costs about twenty
        pointwise ones there, and a box whose cover fails is split anyway).
    split : {"regression", "widest", "sensitivity"}
        The splitting rule (:mod:`.splitting`).
    bad_cover : int
        Pieces a *bad cover* may try (0: none, the default).  A box whose
        points all violate but that no single frequency proves bad is cut
        into pieces, each proved bad at a frequency of its own
        (:meth:`.proofs.Prover.bad_cover`), instead of being halved once; the
        pieces proved are bad boxes, the others go back to the queue.  Off
        by default: at 300 s with 2 workers, on ``req2:loop2:band=11-12@initial``
        4 pieces gave ``[1.400 %, 2.919 %]`` and 16 ``[1.363 %, 3.040 %]``
        against ``[1.213 %, 2.869 %]`` without (a higher lower bound, at the
        cost of good proofs: 95 and 60 against 113), and on the MIMO
        ``req2:band=11-12@initial`` ``[0.281 %, 13.062 %]`` and ``[0.245 %,
        13.452 %]`` against ``[0.500 %, 12.561 %]`` (most pieces fail their
        vertex pre-check).  Where the peak moves across boxes that the
        branch and bound would otherwise split many times (the moving-peak
        toy of the tests), it proves far more at the same evaluations.
    deal_after : int
        With ``budget.workers = k > 1``, the boxes per worker that one
        branch and bound's queue holds before it is dealt to the workers (or
        once that run has spent a tenth of its time or of its evaluations):
        in whole pieces where those balance its probability (no worker
        above 1.5 times an equal share), else in regions of about equal
        probability (:func:`.search.deal_boxes`).  0 (default): the pieces
        themselves, dealt round-robin at once.  Where the undecided
        probability ends in one piece, the others proved whole
        (``req2@optimal``: about its worst case, theta near -15 deg),
        dealing the pieces leaves one worker with all the work; 8 splits
        that piece between them.  Run at the same time as
        the default (2 workers each, 300 s, ``benchmarks/probmu_ab.py
        --workers 2``), 8 narrowed ``req2@optimal`` from 5.35 to 4.77 points
        (seed 1) but widened the MIMO ``req2:band=11-12@initial`` from 6.19
        to 7.05 (seed 7), and dealing the queue after each piece's first
        split widened it to 8.36: there, where every piece keeps undecided
        probability, the workers lose by starting from one run's queue,
        for reasons not found (each worker still reuses its own pieces'
        proofs; dealing the pieces through the same mechanism at once gave
        6.24).
    mimo_proof : {"column", "scalar"}
        How a MIMO violation is proved at one frequency (:meth:`.proofs.Prover.bad_by_direction`):
        ``"column"`` (default), ``||F v|| > bound`` by the S-procedure of
        :func:`vvbench.mu.column_lower_bound` (a ``"column"`` proof of a version-4 certificate),
        which holds wherever the scalar's does and lets the output direction turn across the box;
        ``"scalar"``, ``|u^H F v| > bound`` for the top singular vectors at the centre or a point,
        by a D-G bound of the scalar's inverse (a ``"direction"`` proof).  Either way the split axes are fitted
        to the scalar's values.  Run at the same time (``req2:band=11-12@initial``, 300 s, one
        worker each), the column proof took seeds 1, 3, 5, 7 from 7.06, 7.25, 5.69, 5.13 points
        to 6.31, 6.10, 6.01, 5.04, with 10 to 16 % fewer points.
    """

    name = "prob-mu"
    description = ("probabilistic mu (STOWAT): branch and bound on the box, boxes proved good by "
                   "D-G band covers + a robust stability cover of [0, inf], bad by a D-G bound of "
                   "the inverse; guaranteed P(violation) interval")

    def __init__(self, target_width: float = 0.005, fold: bool = True, marginals: dict | None = None,
                 points_per_box: int | None = None, angle_boxes: int = 8, band_solves: int = 32,
                 stability_level: float = 0.999, split: str = "regression", band_frequency: bool = False,
                 bad_cover: int = 0, certified_points: bool = False, point_sweep: str = "auto",
                 deal_after: int = 0, mimo_proof: str = "column"):
        self.target_width = target_width
        self.fold = fold
        self.marginals = {} if marginals is None else marginals
        self.points_per_box = points_per_box
        self.angle_boxes = angle_boxes
        self.band_solves = band_solves
        self.stability_level = stability_level
        self.split = split
        self.band_frequency = band_frequency
        self.bad_cover = bad_cover
        self.certified_points = certified_points
        self.point_sweep = point_sweep
        self.deal_after = deal_after
        self.mimo_proof = mimo_proof
        self._validate()

    def supports(self, problem) -> bool:
        return problem.norm == "hinf" and problem.bound is not None and not problem.is_family

    def check(self, problem) -> None:
        """The marginals name parameters of ``problem`` and put mass on their ranges."""
        Distribution(tuple(problem.parameters), dict(self.marginals))

    def _validate(self):
        check_number("target_width", self.target_width, low=0.0, high=1.0,
                     note=" (the width of the interval of P(violation) at which to stop)")
        check_flag("fold", self.fold)
        check_marginals(self.marginals)
        check_choice("split", self.split, RULES)
        for key in ("band_frequency", "certified_points"):
            check_flag(key, getattr(self, key))
        check_choice("point_sweep", self.point_sweep, SWEEPS + ("auto",))
        check_number("stability_level", self.stability_level, low=0.0, high=1.0, low_open=True, high_open=True)
        check_count("points_per_box", self.points_per_box, 1, none="three per parameter")
        for key in ("angle_boxes", "band_solves"):
            check_count(key, getattr(self, key), 1)
        check_count("bad_cover", self.bad_cover, 0, note=" (0: no bad covers)")
        check_choice("mimo_proof", self.mimo_proof, MIMO_PROOFS)
        check_count("deal_after", self.deal_after, 0, note=" (0: the pieces dealt at once)")

    def run(self, problem, budget) -> Result:
        folded = self._folded(problem)
        if folded is not None:
            return self._on_one_period(problem, folded, budget)
        clock = Clock(budget)
        k = max(1, budget.workers)
        cap = None if budget.max_evaluations is None else max(1, budget.max_evaluations // k)
        run = BranchAndBound(self, problem, clock, np.random.default_rng(budget.seed), cap)
        roots = run.roots()
        dealt = k > 1 and self.deal_after > 0
        if dealt:  # one run first, then its queue dealt (the pieces flagged as such in that run)
            run.go(roots, deal_to=k)
            chunks = [c for c in run.deal(k) if c] or [[]]
        else:  # round-robin: each worker gets pieces from all around the circle
            chunks = [roots[i::k] for i in range(min(k, len(roots)))] or [[]]
        k = len(chunks)

        def work(i, chunk):  # this process runs the first chunk on the run already built
            if i > 0:  # a forked worker: its copy of the run made its own (its seed, nothing decided)
                run.part(budget.seed + 7919 * i)
            run.go(chunk, pieces=not dealt)
            return run.state()

        # A worker stops at the deadline by itself; the slack covers its last solve and the parent's
        # (a worker whose answer outgrows the pipe waits for the parent to read it).
        outcomes = run_in_workers(work, list(enumerate(chunks)), clock.deadline - time.monotonic() + 120)
        parts, msgs = [], []
        for i, outcome in enumerate(outcomes):
            if outcome.kind == "ok":
                parts.append(outcome.value)
            else:  # its pieces stay undecided: the interval stays guaranteed, only wider
                msgs.append(f"worker {i}: {outcome.kind} {outcome.message[:300]}")
                parts.append(run.undecided_state(chunks[i], clock))
        return _result(self, problem, clock, parts, msgs + run.fold_messages + ([f"{k} workers"] if k > 1 else []),
                       run.sweep)


    def _folded(self, problem):
        """The problem's folded form (:attr:`vvbench.Problem.folded`) to run on instead, or None:
        only where every parameter it folds is uniform (the image of a uniform marginal on whole
        periods is uniform on one; another marginal's is not the marginal restricted)."""
        folded = getattr(problem, "folded", None) if self.fold else None
        if folded is None:
            return None
        periodic = [p.name for p in problem.parameters if p.period]
        shaped = Distribution(tuple(problem.parameters), dict(self.marginals)).to_json()  # the non-uniform ones
        return None if any(n in shaped for n in periodic) else folded

    def _on_one_period(self, problem, folded, budget) -> Result:
        """The run on ``folded``, its certificate wrapped as ``"folded"``; each angle cut into pieces
        as wide as on the full range (``angle_boxes`` scaled by the ranges' ratio)."""
        import copy

        def width(p, name):
            q = {x.name: x for x in p.parameters}[name]
            return q.high - q.low

        angles = [p.name for p in folded.parameters if p.map != "affine"]
        ratio = min((width(folded, n) / width(problem, n) for n in angles), default=1.0)
        inner = copy.copy(self)  # the same settings, validated already
        inner.angle_boxes = max(1, round(self.angle_boxes * ratio))
        return folded_result(problem, folded, inner.run(folded, budget), "run",
                             f"; {inner.angle_boxes} angle pieces")


def _history(parts, t0) -> list:
    """``[seconds, lower, upper, boxes]`` rows: the workers' decided probabilities summed at each event."""
    events = sorted({row[0] for part in parts for row in part["history"]})
    out, idx = [], [0] * len(parts)
    for t in events:
        bad = good = 0.0
        boxes = 0
        for k, part in enumerate(parts):
            h = part["history"]
            while idx[k] + 1 < len(h) and h[idx[k] + 1][0] <= t:
                idx[k] += 1
            if h[idx[k]][0] <= t:
                bad, good, boxes = bad + h[idx[k]][1], good + h[idx[k]][2], boxes + h[idx[k]][3]
            else:
                boxes += 1
        out.append([round(t - t0, 4), bad, min(1.0, max(bad, 1.0 - good)), boxes])
    if len(out) > 2000:  # the picture needs the shape, not every box
        keep = np.unique(np.linspace(0, len(out) - 1, 2000).round().astype(int))
        out = [out[i] for i in keep]
    return out


def _merged(parts):
    """The leaf rows and the proofs of all the workers, each row's proof indices into the merged list.

    A worker's first ``shared_proofs`` proofs are those of the run that dealt its boxes, the first
    part's (whose list starts with them), and are not sent again: an index below that count refers
    to the first part's list."""
    boxes, proofs = [], []
    for part in parts:
        base, shared = len(proofs), part.get("shared_proofs", 0)

        def index(j):
            return j if j < shared else base + j - shared

        boxes += [r[:4] + [{k: [index(j) for j in i] if isinstance(i, list) else index(i)
                            for k, i in r[4].items()}] for r in part["boxes"]]
        proofs += part["proofs"]
    return boxes, proofs


def _result(cfg, problem, clock, parts, msgs, sweep) -> Result:
    """The run's :class:`Result` from the states of its workers (their points evaluated by ``sweep``)."""
    boxes, proofs = _merged(parts)
    good = math.fsum(b[3] for b in boxes if b[2] == GOOD)
    bad = math.fsum(b[3] for b in boxes if b[2] == BAD)
    lower, upper = bad, min(1.0, max(bad, 1.0 - good))
    counts = {}
    for part in parts:
        for key, v in part["counts"].items():
            counts[key] = counts.get(key, 0) + v
    points, solves = sum(p["points"] for p in parts), sum(p["solves"] for p in parts)
    dist = Distribution(tuple(problem.parameters), dict(cfg.marginals))
    label = dist.label
    msgs = [f"{len(boxes)} leaf boxes: {sum(b[2] == GOOD for b in boxes)} good, "
            f"{sum(b[2] == BAD for b in boxes)} bad, {sum(b[2] == UNDECIDED for b in boxes)} undecided",
            f"P(violation) in [{lower:.4%}, {upper:.4%}] (guaranteed); probability left undecided "
            f"{upper - lower:.4%}",
            f"{points} {sweep} points, {solves} D-G solves; "
            + ", ".join(f"{k} {v}" for k, v in counts.items()),
            clock.rate(points, "points")] + msgs
    cert = ProbBoxes.from_rows(problem.parameters, boxes, _history(parts, clock.t0), proofs, problem.bound,
                               problem.band, dist.to_json()).to_json()
    best = Best()
    for part in parts:
        if part["best"] is not None:
            v, d, f = part["best"]
            best.update(np.array([d], float), np.array([v]), np.array([np.nan if f is None else f]))
    return best.result(problem, probability=ProbabilityBounds(lower, upper, None, label),
                       certificate=cert, evaluations=points + solves, messages=msgs)


@hookimpl
def vvbench_analyzers():
    return [ProbMu]


@hookimpl
def vvbench_plot_result(problem, analyzer, result, path):
    """The picture of a prob-mu result: its leaf boxes and its interval against time.

    Drawn from the ``prob-boxes`` certificate (:mod:`.plot`; inside a ``"folded"`` one, on the
    folded problem's period), the
    axes in the display units of the problem's parameters; ``None`` for the
    results of other analyzers and for a prob-mu result without boxes.
    """
    cert = result.certificate
    if isinstance(cert, dict) and cert.get("kind") == "folded":  # drawn on the period it was run on
        cert = cert.get("certificate")
        problem = getattr(problem, "folded", None) or problem
    if analyzer != ProbMu.name or not isinstance(cert, dict) or cert.get("kind") != "prob-boxes":
        return None
    from .plot import probability_boxes  # matplotlib only where a picture is drawn

    return probability_boxes(cert, path, getattr(problem, "parameters", ()))
