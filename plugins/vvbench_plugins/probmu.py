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

Each box is first evaluated exactly at its centre and a few random points
(:class:`vvbench_plugins._exact.Evaluator`): a violating point rules out
"good", a satisfying one rules out "bad", and the impossible proof is
skipped.

Folding
    A parameter that declares a period (``Parameter.period``: Req2's theta,
    pi, SPEC section 8) and whose range is a whole number of periods is
    folded (:attr:`ProbMu.fold`): the branch and bound runs on the first
    period and each box stands for its images, whose probabilities add to
    its own (for any marginal); every image is a leaf of the certificate.
    The period is checked first, on the frequency responses at random
    points (:meth:`_Run._folds`): a wrong declaration is refused, with a
    message.

Start
    Each angle parameter (theta) is cut into :attr:`ProbMu.angle_boxes`
    equal pieces over its range, the share of them in its first period when
    folded (the restricted LFRs of the whole circle give no usable D-G bound
    at low frequency, as in ``mu-lmi``); with ``budget.workers >
    1`` the pieces are dealt round-robin to forked workers, each running its
    own branch and bound, and the decided probabilities are summed.

Robust stability (once per piece, inherited by every part of it)
    :func:`vvbench_plugins._mu_sweep.cover_band` of a *stability* sweeper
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
    robustly stable, and :func:`~vvbench_plugins._mu_sweep.cover_band` of
    ``lfr.restrict(box)`` on the band at the bound is complete: certified
    D-G intervals without gaps, ``||F(box)||_band <= bound`` at every
    stable point of the box.  A band bound is inherited too: a box whose
    stability failed keeps it when split.  A cover that needs more than
    :attr:`ProbMu.band_solves` solves gives up (the box is split: its parts
    lie further from the bound).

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
    D-G solve (:meth:`vvbench.mu.DGProblem.upper_bound`).

Branching: the undecided box carrying the most probability first, split at
its midpoint along the axis along which the exact values of its points
(its own and those its parent had inside it) vary most, by least squares
in the box's normalized coordinates (:attr:`ProbMu.split`; on Req2 loop 2
that finds w1, theta and JByy: mB, JBxx, JBzz and w2 have no effect on
``S22`` there).  After a failed bad attempt the fit is on ``sigma_min`` at
that attempt's frequency, or, once it reached the vertices, along the axis
whose worse half comes nearest a proof at one frequency
(:meth:`_Run._bad_split`); a mixed box is split along a relevant axis whose
half holds no violating point.  A failed single-frequency D-G bound leaves
its excess over the points' values to the children, shrunk by ``2^(-1/n)``
per split (``n`` axes the values depend on): a child tries again once its
own points plus that excess would pass.
Stops at the target width :attr:`ProbMu.target_width` or at the budget
(85 % of the time limit).

The leaf boxes and the history of the interval travel in
``Result.certificate``::

    {"kind": "prob-boxes", "version": 1, "parameters": [names],
     "ranges": [[low, high] per parameter],
     "boxes": [[[lo per parameter], [hi per parameter], "good" | "bad" | "undecided"], ...],
     "history": [[seconds, lower, upper, boxes], ...]}

from which :func:`vvbench_plot_result` draws the picture (the leaderboard asks it
for every prob-mu row).
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from vvbench import Analyzer, ProbabilityBounds, Result, hookimpl
from vvbench.harness.isolation import start
from vvbench.lft.distributions import Distribution
from vvbench.mu import DGProblem
from vvbench.mu.certificate import make_certificate

from ._exact import Best, Clock, Evaluator
from ._mu_sweep import Sweeper, cover_band

GOOD, BAD, UNDECIDED = "good", "bad", "undecided"
#: Boxes at least this probable get the slow Clarabel fallback of the D-G solves (see ``_Run._dg``).
FALLBACK_PROB = 1.0 / 256
#: Vertices of a box checked before a bad proof is attempted (all of them up to this many).
MAX_CORNERS = 256
#: Scalings of the last bad proofs kept, and how many of them (the nearest boxes first) a bad
#: proof tries before a D-G solve: 6 ms each against 0.6 s for a solve on Req2, and those of a box
#: next to it in theta often prove a box (measured: 2 of 4).
BAD_HINTS, BAD_HINTS_TRIED = 32, 4


@dataclass
class Box:
    """A sub-box in physical units (theta in angle) and what is known of it.

    ``perf`` and ``stable`` are inherited by the children: a band bound or a
    robust stability proof of a box holds on each of its parts.
    """

    lo: np.ndarray
    hi: np.ndarray
    prob: float
    status: str = UNDECIDED
    perf: bool = False  # the band bound is proved on this box (D-G band cover), stability aside
    stable: bool = False  # no closed-loop pole crosses the imaginary axis over the box
    hints: list = field(default_factory=list)  # gain certificates of the parent's band cover
    stab_hints: list = field(default_factory=list)  # mu certificates of the parent's stability cover
    # How far the last single-frequency D-G bound of an ancestor was above its points' worst value
    # (good) or the inverse's bound above its points' (bad), shrunk by each split since: a proof
    # is attempted when the box's own points plus that excess would pass (_prove_good, _prove_bad).
    excess_good: float = 0.0
    excess_bad: float = 0.0
    root: bool = False  # one of the pieces the branch and bound starts from
    active: int = 0  # axes along which the values vary (regression): how fast an excess shrinks
    gains: np.ndarray | None = None  # sigma_min at the last bad attempt's frequency, at the points
    bad_axis: int | None = None  # the split a failed bad attempt chose (_bad_split)
    axis: int | None = None  # the axis to split along (set when the box is evaluated)
    X: np.ndarray | None = None  # points known in the box (physical), their values and peak frequencies
    vals: np.ndarray | None = None
    freqs: np.ndarray | None = None

    def ranges(self, names) -> dict:
        return {n: (float(a), float(b)) for n, a, b in zip(names, self.lo, self.hi)}


class ProbMu(Analyzer):
    """Guaranteed bounds on P(violation) by branch and bound with mu certificates."""

    name = "prob-mu"
    description = ("probabilistic mu (STOWAT): branch and bound on the box, boxes proved good by "
                   "D-G band covers + a robust stability cover of [0, inf], bad by a D-G bound of "
                   "the inverse; guaranteed P(violation) interval")
    #: stop once ``upper - lower`` is at most this
    target_width = 0.005
    #: fold each parameter with a ``period`` (:class:`vvbench.Parameter`) whose range is a whole number
    #: of periods: the branch and bound runs on one period and every box stands for its images too
    #: (Req2's theta, period pi: half the work); the period is checked first (:meth:`_Run._folds`)
    fold = True
    #: marginals of the parameters (see :class:`vvbench.lft.Distribution`); ``{}`` is uniform
    marginals: dict = {}
    #: random points evaluated exactly per box, besides its centre (the parent's points in it are kept)
    points_per_box = 12
    #: equal pieces each angle parameter is cut into before the branch and bound (as mu-lmi: the
    #: restricted LFRs of a whole circle give no usable D-G bound at low frequency)
    angle_boxes = 8
    #: D-G solves a band cover of a box may take before the box is split instead (successful covers
    #: took 1 to 4 on Req2 loop 2; one that failed took 139)
    band_solves = 8
    #: the mu level a stability cover certifies (any level below 1 proves it)
    stability_level = 0.999
    #: splitting rule: "regression" (the axis along which the exact values of the box's points vary
    #: most, by least squares in the box's normalized coordinates, a widest-side term breaking ties),
    #: "widest" (normalized units) or "sensitivity" (first-order change of the gain at the centre's
    #: peak, :func:`vvbench.lft.gain_gradient`)
    split = "regression"

    def supports(self, problem) -> bool:
        return problem.norm == "hinf" and problem.bound is not None and not problem.is_family

    # ----------------------------------------------------------------- run
    def run(self, problem, budget) -> Result:
        clock = Clock(budget)
        k = max(1, budget.workers)
        cap = None if budget.max_evaluations is None else max(1, budget.max_evaluations // k)
        run = _Run(self, problem, clock, np.random.default_rng(budget.seed), cap)
        roots = run.roots()
        k = min(k, len(roots))
        # Round-robin: each worker gets pieces from all around the circle (a similar mix of easy
        # and hard ones); the children fork with the problem built and run on their own seeds.
        chunks = [roots[i::k] for i in range(k)]
        # A child stops at the deadline by itself; the slack covers its last solve and the parent's
        # (a child whose answer outgrows the pipe waits for the parent to read it).
        children = [start(_go_json, (self, problem, clock, budget.seed + 7919 * i, cap, chunk),
                          clock.deadline - time.monotonic() + 120)
                    for i, chunk in enumerate(chunks[1:], start=1)]
        run.go(chunks[0])
        parts, msgs = [run.state()], []
        for i, child in enumerate(children, start=1):
            outcome = child.wait()
            if outcome.kind == "ok":
                parts.append(outcome.value)
            else:  # its pieces stay undecided: the interval stays guaranteed, only wider
                msgs.append(f"worker {i}: {outcome.kind} {outcome.message[:300]}")
                parts.append(run.undecided_state(chunks[i], clock))
        return _result(self, problem, clock, parts, msgs + run.fold_messages + ([f"{k} workers"] if k > 1 else []))


class _Run:
    """One branch and bound."""

    def __init__(self, cfg: ProbMu, problem, clock: Clock, rng, max_evaluations):
        self.cfg, self.problem, self.clock, self.rng = cfg, problem, clock, rng
        self.max_evaluations = max_evaluations
        self.lfr = problem.lft
        self.params = tuple(problem.parameters)
        self.names = tuple(p.name for p in self.params)
        self.dist = Distribution(self.params, dict(cfg.marginals))
        self.evaluate = Evaluator(problem)
        self.best = Best()
        self.dg = {}
        self.solves = 0
        self.solve_times = []  # seconds per D-G solve, as measured
        self.good = self.bad = 0.0
        self.leaves: list[Box] = []
        self.queue: list = []
        self.pushed = 0
        self.last_stability = []  # the certificates of the last stability cover that succeeded
        self.history = []
        self.counts = {"good proofs": 0, "bad proofs": 0, "band bounds": 0, "stability proofs": 0,
                       "failed band bounds": 0, "failed stability": 0, "failed bad": 0,
                       "bad proofs by reused scalings": 0}
        self.bad_hints = []  # (normalized centre, certificate) of the last bad proofs
        self.full = np.array([[p.low, p.high] for p in self.params], float).reshape(-1, 2)
        self.fold, self.fold_messages = self._folds() if cfg.fold else ({}, [])

    # ------------------------------------------------------------ points
    def _normalized(self, X):
        """Normalized points of the problem's box from physical ones (rows)."""
        return np.stack([np.atleast_1d(p.normalize(X[:, j])) for j, p in enumerate(self.params)], axis=1) \
            if self.params else np.zeros((len(X), 0))

    def _points(self, box: Box):
        """Exact values at the centre and random points of ``box``, added to those it inherited."""
        c = 0.5 * (box.lo + box.hi)
        X = np.array([c] + [box.lo + self.rng.random(len(c)) * (box.hi - box.lo)
                            for _ in range(self.cfg.points_per_box)], float).reshape(-1, len(c))
        d = self._normalized(X)
        vals, freqs = self.evaluate(d)
        # the worst point, ties at rounding level broken by order (Req1's value at w = 0 is the same
        # at every point: its last bits must not pick the witness)
        q = np.where(np.isfinite(vals), np.round(vals, 10), -np.inf)
        k = int(np.argmax(q))
        if q[k] > (round(self.best.value, 10) if math.isfinite(self.best.value) else -math.inf):
            self.best.update(d[k:k + 1], vals[k:k + 1], freqs[k:k + 1])
        if box.X is not None and len(box.X):
            X, vals, freqs = (np.concatenate([a, b]) for a, b in
                              ((X, box.X), (vals, box.vals), (freqs, box.freqs)))
        box.X, box.vals, box.freqs = X, vals, freqs

    # ------------------------------------------------------------ proofs
    def _dg(self, structure, n_out, n_in, box: Box | None = None):
        """The compiled D-G problem; with the Clarabel fallback for a box of probability >= FALLBACK_PROB.

        Where the IPM breaks down, Clarabel solves the same SDP ten times
        slower (15 to 18 s on Req2): worth it for a large box (measured: the
        theta piece [-45, 0] deg of Req2 loop 2 is proved good only with it),
        not for a small one, which is split instead.
        """
        fallback = box is not None and box.prob >= FALLBACK_PROB
        key = (structure, n_out, n_in, fallback)
        if key not in self.dg:
            self.dg[key] = DGProblem(structure, n_out, n_in, fallback=fallback)
        return self.dg[key]

    def _affordable(self, solves: float) -> bool:
        """Whether ``solves`` D-G solves of the usual length fit in the time left.

        The usual length is the median measured (a few solves fall back to a
        slower solver: the longest would stop every proof long before the
        deadline); a cover guards each solve against the deadline itself.
        """
        if self.max_evaluations is not None and (self.evaluate.evaluations + self.solves + solves
                                                 > self.max_evaluations):
            return False
        if self.solve_times:
            typical = float(np.median(self.solve_times[-50:]))
        else:  # a guess from the size of the LMI, until one is measured
            n = self.lfr.structure.cols + max(self.lfr.shape)
            typical = 5e-5 * n**3  # 2 s for Req2's 34 repetitions (measured 1 to 2 s)
        return time.monotonic() + solves * typical < self.clock.deadline

    def _timed(self, t0, solves):
        if solves:
            self.solve_times.append((time.monotonic() - t0) / solves)

    @staticmethod
    def _shrunk(excess: float, box: Box) -> float:
        """An ancestor's excess for a child: the D-G bound's excess over the points' values is taken
        to fall linearly with the box's radius, which halving the box along one of its ``n`` active
        axes shrinks by ``2^(-1/n)``."""
        return excess * 2.0 ** (-1.0 / max(1, box.active or 1))

    def _prove_good(self, box: Box, sub) -> bool:
        """The band bound (unless inherited), then robust stability (unless inherited)."""
        if not box.perf:
            if box.vals.max() + box.excess_good > self.problem.bound or not self._affordable(4):
                return False
            box.perf = self._band_bound(box, sub)
            self.counts["band bounds" if box.perf else "failed band bounds"] += 1
        if box.perf and not box.stable and self._affordable(8):
            self._robustly_stable(box, sub)
        return box.perf and box.stable

    def _band_bound(self, box: Box, sub) -> bool:
        """:func:`cover_band` of the band at the bound: ``||F||_band <= bound`` wherever the box is stable."""
        p = self.problem
        k = int(np.argmax(box.vals))
        w0, top = float(box.freqs[k]), float(box.vals[k])
        t0 = time.monotonic()
        sweeper = Sweeper(sub, self._dg(sub.structure, *sub.shape, box))
        if math.isfinite(w0):  # one solve at the worst point's peak first: a cover cannot beat it
            try:
                pre = sweeper.solve(sweeper.matrix(w0), w0)
                self.solves += 1
                self._timed(t0, 1)
                if not pre.value <= p.bound:
                    box.excess_good = pre.value - top
                    return False
                box.hints = [pre] + box.hints
            except (ValueError, np.linalg.LinAlgError):
                pass
        t0 = time.monotonic()
        cover = cover_band(sweeper, p.band, p.bound, self.clock.deadline, hints=box.hints, max_failures=2,
                           max_solves=self.cfg.band_solves)
        self.solves += cover.solves
        self._timed(t0, cover.solves)
        box.hints = [iv.certificate for iv in cover.intervals][-8:]
        return cover.complete and cover.value <= p.bound

    def _robustly_stable(self, box: Box, sub) -> bool:
        """``mu(M11(jw)) < 1`` over the box for every ``w`` in ``[0, inf]`` (a stability cover).

        With one stable point of the box (a finite value among its points)
        and no pole crossing the imaginary axis, every point of the
        (connected) box is stable.  Sets ``box.stable``; a box without
        scalings of its own starts from those of the last piece proved.
        """
        if not np.any(np.isfinite(box.vals)):
            return False
        sweeper = Sweeper(sub, self._dg(sub.structure, 0, 0), stability=True)
        t0 = time.monotonic()
        cover = cover_band(sweeper, (0.0, math.inf), self.cfg.stability_level, self.clock.deadline,
                           hints=box.stab_hints or self.last_stability, max_failures=4)
        self.solves += cover.solves
        self._timed(t0, cover.solves)
        box.stab_hints = [iv.certificate for iv in cover.intervals]
        box.stable = cover.complete and cover.value < 1.0
        if box.stable:
            self.last_stability = box.stab_hints
        self.counts["stability proofs" if box.stable else "failed stability"] += 1
        return box.stable

    def _smallest_gains(self, X, ws):
        """``sigma_min(F(jw))`` at the physical points ``X`` (rows), exactly: shape ``(len(ws), len(X))``."""
        from vvbench.numerics import freqresp_batch

        F = freqresp_batch(*self.lfr.statespace_batch(self._normalized(X)), ws)
        return np.linalg.svd(F, compute_uv=False).min(axis=-1).T

    def _bad_frequencies(self, box: Box) -> np.ndarray:
        """Candidate frequencies of a single-frequency bad proof: the points' own peak frequencies
        in the band (at most 8, by quantiles).

        A single-frequency bad proof needs every point of the box above the
        bound at one ``w0``; the peak frequency moves across a box (on Req2
        loop 2, JByy moves it by 0.2 rad/s), so the centre's peak is often not
        the right one: :meth:`_prove_bad` takes the candidate at which
        ``min_k sigma_min(F_k(jw))`` is largest.
        """
        lo, hi = self.problem.band
        cands = np.unique(np.round(np.clip(box.freqs[np.isfinite(box.freqs)], lo, hi), 6))
        if cands.size > 8:
            cands = np.unique(np.quantile(cands, np.linspace(0, 1, 8)))
        return cands

    def _bad_split(self, box: Box, X, G) -> int | None:
        """The axis whose halves come nearest to a single-frequency bad proof each.

        For each axis, the points and vertices ``X`` in each half, and
        ``max_w min_k sigma_min(F_k(jw))`` over them (``G``: the gains at the
        candidate frequencies); the axis whose worse half scores highest.  The
        frequency-shifting axes win: the half without the worst vertex of such
        an axis is above the bound at one frequency.
        """
        mid = 0.5 * (box.lo + box.hi)
        best, top = None, -math.inf
        for j in range(len(box.lo)):
            if not box.hi[j] > box.lo[j]:
                continue
            halves = (X[:, j] <= mid[j], X[:, j] >= mid[j])
            score = min(G[:, h].min(axis=1).max() if h.any() else math.inf for h in halves)
            if score > top:
                best, top = j, score
        return best

    def _corners(self, box: Box) -> np.ndarray:
        """The vertices of the box (physical, rows): all of them up to :data:`MAX_CORNERS`, else that
        many drawn at random."""
        n = len(box.lo)
        if 2**n <= MAX_CORNERS:
            U = ((np.arange(2**n)[:, None] >> np.arange(n)) & 1).astype(float)
        else:
            U = self.rng.integers(0, 2, size=(MAX_CORNERS, n)).astype(float)
        return box.lo + U * (box.hi - box.lo)

    def _prove_bad(self, box: Box, sub) -> bool:
        """``sigma_min(F(jw0)) > bound`` over the box, by a D-G bound of the inverse at one frequency.

        ``w0`` among :meth:`_bad_frequencies`; where one of the box's points, or
        then one of its vertices (where the inverse's worst case lies: on Req2
        loop 2 its D-G bound on a box equals the smallest vertex value to 1e-4),
        is not above the bound at ``w0`` the proof cannot succeed and no solve
        is made.  The inverse ``sub.inv()`` exists for a biproper requirement
        (Req2's input sensitivity, ``S(inf) = I``); unstable points violate the
        requirement too, so no stability proof is needed.
        """
        try:
            inv = sub.inv()
        except ValueError:  # not biproper: no inverse, no proof of this kind
            return False
        cands = self._bad_frequencies(box)
        if not cands.size:
            return False
        G = self._smallest_gains(box.X, cands)  # (frequencies, points)
        gains = G[int(np.argmax(G.min(axis=1)))]
        box.gains = gains
        bound = self.problem.bound
        if not gains.min() > bound:
            return False
        if 1.0 / gains.min() + box.excess_bad >= 1.0 / bound:
            return False  # an ancestor's bound, shrunk for this box, would still fail
        # the vertices too (the frequency chosen again with them): a vertex below the bound at every
        # candidate frequency rules the solve out, and what it shows is left to the children
        corners = self._corners(box)
        XC = np.concatenate([box.X, corners])
        G = np.hstack([G, self._smallest_gains(corners, cands)])
        k = int(np.argmax(G.min(axis=1)))
        w0, allg = float(cands[k]), G[k]
        box.bad_axis = self._bad_split(box, XC, G)  # where to split if this attempt fails
        if not allg.min() > bound:
            box.excess_bad = max(box.excess_bad, 1.0 / max(allg.min(), 1e-300) - 1.0 / gains.min())
            return False
        st, M = inv.frequency_lft([w0])
        if not np.all(np.isfinite(M[0])):
            return False
        centre = self._normalized(0.5 * (box.lo + box.hi)[None, :])[0]
        if self._reused_bad(inv, M[0], centre):
            self.counts["bad proofs by reused scalings"] += 1
            return True
        if not self._affordable(1):
            return False
        t0 = time.monotonic()
        try:
            ub = self._dg(inv.structure, *inv.shape).upper_bound(M[0])
        except (ValueError, np.linalg.LinAlgError):
            return False
        self.solves += 1
        self._timed(t0, 1)
        if ub.value * bound < 1.0:
            self.bad_hints = (self.bad_hints + [(centre, ub.certificate)])[-BAD_HINTS:]
            return True
        box.excess_bad = ub.value - 1.0 / allg.min()
        return False

    def _reused_bad(self, inv, M, centre) -> bool:
        """Whether the scalings of one of the nearest earlier bad proofs certify ``M`` (the box's
        inverse at its frequency) below ``1 / bound``: the value of given scalings is certified
        like a solver's (:func:`vvbench.mu.certificate.make_certificate`, with its rounding margin)."""
        near = sorted(self.bad_hints, key=lambda h: float(np.abs(h[0] - centre).max()))[:BAD_HINTS_TRIED]
        for _, cert in near:
            try:
                with np.errstate(all="ignore"):
                    c = make_certificate(M, inv.structure, cert.D, cert.G, "gain", *inv.shape)
            except (ValueError, np.linalg.LinAlgError):
                continue
            if c.value * self.problem.bound < 1.0:
                return True
        return False

    # ------------------------------------------------------------ loop
    def _push(self, box: Box):
        self.pushed += 1  # ties in probability by order of creation (not id(): runs must repeat)
        heapq.heappush(self.queue, (-box.prob, self.pushed, box))

    def _record(self):
        # absolute times: the histories of the workers are merged on one clock (fork keeps it)
        self.history.append([time.monotonic(), self.bad, self.good, len(self.leaves) + len(self.queue)])

    def _out_of_budget(self) -> bool:
        if time.monotonic() > self.clock.deadline:
            return True
        spent = self.evaluate.evaluations + self.solves
        return self.max_evaluations is not None and spent >= self.max_evaluations

    def _folds(self, points: int = 8, tol: float = 1e-9):
        """``({column: (period, images)}, messages)``: the parameters the run folds.

        A parameter is folded when it declares a ``period``, its range is a
        whole number ``k >= 2`` of periods, and the frequency responses at
        ``points`` random points of the first period equal those ``m``
        periods on (``m < k``) to ``tol`` (relative) at frequencies in and
        around the band: the declaration is the model's (SPEC for Req2's
        theta), the check guards against a wrong one.
        """
        from vvbench.numerics import freqresp_batch

        out, msgs = {}, []
        rng = np.random.default_rng(12345)
        lo_b, hi_b = self.problem.band
        ws = np.array([0.1, 1.0, 10.0, 100.0, lo_b, 0.5 * (lo_b + hi_b), hi_b], float)
        ws = np.unique(ws[np.isfinite(ws) & (ws > 0)])
        for j, p in enumerate(self.params):
            if not p.period:
                continue
            width = p.high - p.low
            k = int(round(width / p.period))
            if k < 2 or abs(k * p.period - width) > 1e-9 * width:
                msgs.append(f"{p.name} not folded: its range [{p.low:.6g}, {p.high:.6g}] is not a whole "
                            f"number of periods {p.period:.6g}")
                continue
            X = self.full[:, 0] + rng.random((points, len(self.params))) * (self.full[:, 1] - self.full[:, 0])
            X[:, j] = p.low + rng.random(points) * p.period
            F0 = freqresp_batch(*self.lfr.statespace_batch(self._normalized(X)), ws)
            err = 0.0
            for m in range(1, k):
                Xm = X.copy()
                Xm[:, j] = np.minimum(Xm[:, j] + m * p.period, p.high)
                Fm = freqresp_batch(*self.lfr.statespace_batch(self._normalized(Xm)), ws)
                err = max(err, float(np.abs(Fm - F0).max() / max(np.abs(F0).max(), 1e-300)))
            if err <= tol:
                out[j] = (float(p.period), k)
                msgs.append(f"{p.name} folded on its period {p.period:.6g} ({k} images; checked at {points} "
                            f"points: relative difference {err:.1e})")
            else:
                msgs.append(f"{p.name} not folded: the system at {p.name} and {p.name} + {p.period:.6g} differs "
                            f"(relative difference {err:.2e} > {tol:g}): its period is not confirmed")
        return out, msgs

    def _images(self, lo, hi):
        """``[(lo, hi, probability)]``: the box and its images under the folded periods."""
        shifts = [[(j, m * period) for m in range(k)] for j, (period, k) in self.fold.items()]
        out = []
        for combo in itertools.product(*shifts):
            a, b = np.array(lo, float), np.array(hi, float)
            for j, d in combo:
                a[j] += d
                b[j] += d
            b = np.minimum(b, self.full[:, 1])  # the last image ends at the range's end, exactly
            prob = self.dist.box_probability({n: (x, y) for n, x, y in zip(self.names, a, b)}) \
                if self.params else 1.0
            out.append((a, b, prob))
        return out

    def _prob(self, lo, hi) -> float:
        return math.fsum(p for _, _, p in self._images(lo, hi))

    def roots(self) -> list[Box]:
        """The box cut into :attr:`ProbMu.angle_boxes` equal pieces along each angle parameter.

        Along a folded parameter, only its first period is cut (into the share
        of the pieces it holds); each box then stands for its images.
        """
        boxes = [Box(self.full[:, 0].copy(), self.full[:, 1].copy(), 1.0)]
        for j, (period, _) in self.fold.items():
            boxes[0].hi[j] = boxes[0].lo[j] + period
        for j, p in enumerate(self.params):
            n = self.cfg.angle_boxes if p.map != "affine" else 1
            if j in self.fold:
                n = max(1, int(round(n / self.fold[j][1])))
            if n <= 1:
                continue
            cuts = np.linspace(boxes[0].lo[j], boxes[0].hi[j], n + 1)
            out = []
            for b in boxes:
                for a, c in zip(cuts[:-1], cuts[1:]):
                    lo, hi = b.lo.copy(), b.hi.copy()
                    lo[j], hi[j] = a, c
                    out.append(Box(lo, hi, 0.0))
            boxes = out
        for b in boxes:
            b.prob = self._prob(b.lo, b.hi)
        return boxes

    def go(self, roots):
        """Branch and bound on ``roots`` (pieces of the box) until decided, the target width or the budget.

        Each root is first proved robustly stable, whatever its points
        (violating the requirement is not instability): its parts inherit
        the proof, so a good proof below it is a band cover alone.
        """
        for root in roots:
            root.root = True
            self._push(root)
        self.share = sum(b.prob for b in roots)  # the probability of this run's pieces
        self._record()
        bound = self.problem.bound
        while self.queue and not self._out_of_budget():
            if self.share - self.good - self.bad <= self.cfg.target_width * self.share:
                break
            _, _, box = heapq.heappop(self.queue)
            self._points(box)
            sub = self.lfr.restrict(box.ranges(self.names)) if self.params else self.lfr
            if box.root and not box.stable and self._affordable(1):
                self._robustly_stable(box, sub)
            if np.all(box.vals <= bound):
                box.status = GOOD if self._prove_good(box, sub) else UNDECIDED
            elif np.all(box.vals > bound):
                box.status = BAD if self._prove_bad(box, sub) else UNDECIDED
                self.counts["failed bad"] += box.status != BAD
            key = {GOOD: "good proofs", BAD: "bad proofs"}.get(box.status)
            if key:
                self.counts[key] += 1
                self.good += box.prob if box.status == GOOD else 0.0
                self.bad += box.prob if box.status == BAD else 0.0
                self.leaves.append(box)
            elif self._out_of_budget():
                self.leaves.append(box)
            else:
                box.axis = self._axis(box, sub)
                for child in self._children(box):
                    self._push(child)
            self._record()
        self.leaves.extend(b for _, _, b in self.queue)
        self.queue = []

    def _span(self, box: Box) -> np.ndarray:
        return (box.hi - box.lo) / (self.full[:, 1] - self.full[:, 0])

    def _axis(self, box: Box, sub) -> int:
        span = self._span(box)
        if not self.params:
            return 0
        if box.bad_axis is not None and np.all(box.vals > self.problem.bound):
            return box.bad_axis
        if self.cfg.split == "regression" and len(box.X) > len(self.params) + 1:
            # After a bad attempt, what must rise above the bound is sigma_min at its one frequency
            # (the peak moves across the box); else the band values.  Clipped at twice the bound:
            # an unstable point (inf) must not swamp the fit.
            v = box.gains if box.gains is not None and len(box.gains) == len(box.X) else box.vals
            v = np.minimum(np.where(np.isfinite(v), v, np.inf), 2.0 * self.problem.bound)
            U = 2.0 * (box.X - box.lo) / np.where(box.hi > box.lo, box.hi - box.lo, 1.0) - 1.0
            coef, *_ = np.linalg.lstsq(np.column_stack([np.ones(len(U)), U]), v, rcond=None)
            slope = np.abs(coef[1:])
            if np.all(np.isfinite(slope)) and slope.max() > 0:
                box.active = int(np.sum(slope > 0.2 * slope.max()))
                score = slope + 1e-2 * span / span.max() * slope.max()
                viol = box.vals > self.problem.bound
                if viol.any() and not viol.all():
                    # A mixed box: among the axes the values depend on, one whose split leaves a
                    # half without a violating point (that half may be proved good).  With a dozen
                    # points an axis of no influence has such a half by chance: hence the slope.
                    mid = 0.5 * (box.lo + box.hi)
                    clean = [j for j in range(len(self.params)) if slope[j] >= 0.25 * slope.max() and any(
                        h.any() and not viol[h].any() for h in (box.X[:, j] <= mid[j], box.X[:, j] > mid[j]))]
                    if clean:
                        return max(clean, key=lambda j: score[j])
                return int(np.argmax(score))
        if self.cfg.split == "sensitivity":
            from vvbench.lft import gain_gradient

            w0 = float(box.freqs[0])
            try:
                if not math.isfinite(w0):
                    raise ValueError("no peak frequency")
                g = gain_gradient(sub, np.zeros(len(sub.parameter_blocks)), w0).d_delta
                by = dict(zip((n for n, _ in sub.parameter_blocks), np.abs(g)))
                score = np.array([by.get(n, 0.0) for n in self.names]) + 1e-3 * span * np.max(np.abs(g))
                if np.all(np.isfinite(score)) and score.max() > 0:
                    return int(np.argmax(score))
            except (ValueError, np.linalg.LinAlgError):
                pass
        return int(np.argmax(span))

    def _children(self, box: Box):
        j = box.axis if box.axis is not None else int(np.argmax(self._span(box)))
        mid = 0.5 * (box.lo[j] + box.hi[j])
        out = []
        for a, b in ((box.lo[j], mid), (mid, box.hi[j])):
            lo, hi = box.lo.copy(), box.hi.copy()
            lo[j], hi[j] = a, b
            prob = self._prob(lo, hi)
            inside = np.all((box.X >= lo) & (box.X <= hi), axis=1)
            out.append(Box(lo, hi, prob, perf=box.perf, stable=box.stable, hints=list(box.hints), active=box.active,
                           stab_hints=list(box.stab_hints),
                           excess_good=self._shrunk(box.excess_good, box), excess_bad=self._shrunk(box.excess_bad, box),
                           X=box.X[inside], vals=box.vals[inside], freqs=box.freqs[inside]))
        return out

    # ------------------------------------------------------------ result
    def state(self) -> dict:
        """What the run decided, as JSON (what a worker sends back)."""
        self._record()
        self.leaves.extend(b for _, _, b in self.queue)
        self.queue = []
        best = None
        if self.best.delta is not None:
            best = [self.best.value, self.best.delta.tolist(), self.best.frequency]
        return {"boxes": self._leaf_rows(self.leaves), "history": self.history, "counts": self.counts,
                "points": self.evaluate.evaluations, "solves": self.solves, "best": best}

    def _leaf_rows(self, boxes, status=None) -> list:
        """``[lo, hi, status, probability]`` of the boxes and of their images (folded parameters)."""
        return [[a.tolist(), c.tolist(), status or b.status, p]
                for b in boxes for a, c, p in self._images(b.lo, b.hi)]

    def undecided_state(self, roots, clock) -> dict:
        """The state of a worker that returned nothing: its pieces undecided."""
        return {"boxes": self._leaf_rows(roots, UNDECIDED),
                "history": [[clock.t0, 0.0, 0.0, len(roots)]], "counts": {}, "points": 0, "solves": 0,
                "best": None}


def _go_json(cfg, problem, clock, seed, cap, roots):
    """One worker's branch and bound (forked: the problem and the pieces are inherited), as JSON."""
    run = _Run(cfg, problem, clock, np.random.default_rng(seed), cap)
    run.go(roots)
    return run.state()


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


def _result(cfg, problem, clock, parts, msgs) -> Result:
    """The run's :class:`Result` from the states of its workers."""
    boxes = [b for part in parts for b in part["boxes"]]
    good = math.fsum(b[3] for b in boxes if b[2] == GOOD)
    bad = math.fsum(b[3] for b in boxes if b[2] == BAD)
    lower, upper = bad, min(1.0, max(bad, 1.0 - good))
    counts = {}
    for part in parts:
        for key, v in part["counts"].items():
            counts[key] = counts.get(key, 0) + v
    points, solves = sum(p["points"] for p in parts), sum(p["solves"] for p in parts)
    label = "uniform" if not cfg.marginals else f"independent marginals {sorted(cfg.marginals)}"
    msgs = [f"{len(boxes)} leaf boxes: {sum(b[2] == GOOD for b in boxes)} good, "
            f"{sum(b[2] == BAD for b in boxes)} bad, {sum(b[2] == UNDECIDED for b in boxes)} undecided",
            f"P(violation) in [{lower:.4%}, {upper:.4%}] (guaranteed); probability left undecided "
            f"{upper - lower:.4%}",
            f"{points} exact points, {solves} D-G solves; " + ", ".join(f"{k} {v}" for k, v in counts.items()),
            clock.rate(points, "points")] + msgs
    names = [p.name for p in problem.parameters]
    cert = {"kind": "prob-boxes", "version": 1, "parameters": names,
            "ranges": [[p.low, p.high] for p in problem.parameters],
            "boxes": [b[:3] for b in boxes], "history": _history(parts, clock.t0)}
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

    Drawn from the ``prob-boxes`` certificate (:mod:`._probmu_plot`), the
    axes in the display units of the problem's parameters; ``None`` for the
    results of other analyzers and for a prob-mu result without boxes.
    """
    cert = result.certificate
    if analyzer != ProbMu.name or not isinstance(cert, dict) or cert.get("kind") != "prob-boxes":
        return None
    from ._probmu_plot import probability_boxes  # matplotlib only where a picture is drawn

    return probability_boxes(cert, path, getattr(problem, "parameters", ()))
