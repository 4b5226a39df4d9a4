"""prob-mu's branch and bound: the queue of boxes, the most probable undecided box first."""

from __future__ import annotations

import heapq
import math
import time

import numpy as np

from vvbench.analysis import Best, Evaluator
from vvbench.lft import Distribution

from .boxes import BAD, GOOD, UNDECIDED, ProbBox
from .folding import Folding
from .proofs import Prover
from .splitting import split_axis


#: ``point_sweep="auto"``: a pole is lightly damped below this damping ratio, and the box is
#: sampled at its centre and this many seeded points for such poles.
AUTO_DAMPING, AUTO_POINTS = 0.05, 16

#: :meth:`BranchAndBound.deal` happens at the latest once the dealing run has spent this share of
#: its time or of its evaluations.
DEAL_BY = 0.1

#: :func:`deal_in_pieces` deals whole pieces where no worker then holds more than this many
#: times an equal share of the queue's probability.
PIECE_BALANCE = 1.5


def point_sweep(cfg, problem) -> str:
    """How a run evaluates its points: ``"certified"`` (:attr:`ProbMu.certified_points`), else
    :attr:`ProbMu.point_sweep`, the response sweep only on a finite band (``"modal"`` otherwise);
    ``"auto"`` is the response sweep where :func:`damped_poles_in_band` finds none."""
    if cfg.certified_points:
        return "certified"
    if cfg.point_sweep != "modal" and not math.isfinite(problem.band[1]):
        return "modal"
    if cfg.point_sweep == "auto":
        return "modal" if damped_poles_in_band(problem) else "response"
    return cfg.point_sweep


def damped_poles_in_band(problem, damping: float = AUTO_DAMPING, points: int = AUTO_POINTS) -> bool:
    """Whether a closed-loop pole of damping ratio below ``damping`` has its natural frequency in
    the band (widened by a fifteenth of it each side: the response sweep's grid spacing) at the
    box's centre or at one of ``points`` seeded uniform points of the normalized box.

    Such a mode's peak is ``2 damping`` of its frequency wide or less, narrower than the response
    sweep's grid can be trusted to find; the modal sweep finds it from the pole.  A search
    heuristic, not a proof: the points only guide prob-mu (every decided box has its own proof).
    """
    lo, hi = problem.band
    pad = (hi - lo) / 15.0
    n = len(problem.parameters)
    deltas = np.vstack([np.zeros((1, n)), np.random.default_rng(0).uniform(-1.0, 1.0, (points, n))])
    A = problem.lft.statespace_batch(deltas)[0]
    lam = np.linalg.eigvals(A).ravel()
    wn = np.abs(lam)
    light = (lam.imag > 0) & (-lam.real < damping * wn)
    return bool(np.any(light & (wn >= lo - pad) & (wn <= hi + pad)))


class BranchAndBound:
    """One branch and bound over pieces of the box (a worker runs one on its share of the pieces).

    Parameters
    ----------
    cfg : ProbMu
        The analyzer's settings.
    problem : vvbench.Problem
    clock : vvbench.analysis.Clock
    rng : numpy.random.Generator
    max_evaluations : int or None
        Exact points plus D-G solves this run may spend.
    sweep : str or None
        How the points are evaluated (:func:`point_sweep`), when the run already chose it (its
        other workers); ``None``: chosen here.
    """

    def __init__(self, cfg, problem, clock, rng, max_evaluations, sweep: str | None = None):
        self.cfg, self.problem, self.clock, self.rng = cfg, problem, clock, rng
        self.max_evaluations = max_evaluations
        self.lfr = problem.lft
        self.params = tuple(problem.parameters)
        self.names = tuple(p.name for p in self.params)
        self.dist = Distribution(self.params, dict(cfg.marginals))
        #: how the points are evaluated: "certified", "modal" or "response" (:func:`point_sweep`)
        self.sweep = point_sweep(cfg, problem) if sweep is None else sweep
        self.evaluate = Evaluator(problem, certified=self.sweep == "certified",
                                  sweep="response" if self.sweep == "response" else "modal")
        self.best = Best()
        self.good = self.bad = 0.0
        self.leaves: list[ProbBox] = []
        self.queue: list = []
        self.pushed = 0
        self.history: list = []
        #: random points a box gets besides its centre (:attr:`ProbMu.points_per_box`)
        self.points = cfg.points_per_box or max(6, 3 * len(self.params))
        self.full = np.array([[p.low, p.high] for p in self.params], float).reshape(-1, 2)
        self.folding = Folding(problem, self.dist, cfg.fold, self.normalized)
        self.prover = Prover(cfg, problem, clock, rng, self.normalized, lambda: self.evaluate.evaluations,
                             max_evaluations)
        #: the first proofs, which another run made and sends back (:meth:`part`)
        self.shared_proofs = 0
        #: the pieces it started from (:meth:`roots`), which :meth:`deal` keeps whole where it can
        self.pieces: list[ProbBox] = []

    @property
    def fold_messages(self) -> list[str]:
        return self.folding.messages

    # ------------------------------------------------------------ points
    def normalized(self, X):
        """Normalized points of the problem's box from physical ones (rows)."""
        return np.stack([np.atleast_1d(p.normalize(X[:, j])) for j, p in enumerate(self.params)], axis=1) \
            if self.params else np.zeros((len(X), 0))

    def sample(self, box: ProbBox):
        """Values at the centre and random points of ``box`` (:attr:`ProbMu.certified_points`,
        :attr:`ProbMu.point_sweep`), added to those it inherited."""
        c = box.centre
        X = np.array([c] + [box.lo + self.rng.random(len(c)) * (box.hi - box.lo)
                            for _ in range(self.points)], float).reshape(-1, len(c))
        d = self.normalized(X)
        known = ()  # the worst inherited point's peak, for the response sweep to sample too
        if self.evaluate.sweep == "response" and box.vals is not None and np.any(np.isfinite(box.vals)):
            known = box.freqs[[np.argmax(np.where(np.isfinite(box.vals), box.vals, -np.inf))]]
        vals, freqs = self.evaluate(d, known)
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

    # ------------------------------------------------------------ pieces
    def roots(self) -> list[ProbBox]:
        """The box cut into ``cfg.angle_boxes`` equal pieces along each angle parameter.

        Along a folded parameter, only its first period is cut (into the share
        of the pieces it holds); each box then stands for its images.
        """
        lo, hi = self.folding.first_period()
        boxes = [ProbBox(self.names, lo, hi, 1.0)]
        for j, p in enumerate(self.params):
            n = self.cfg.angle_boxes if p.map != "affine" else 1
            if j in self.folding.periods:
                n = max(1, int(round(n / self.folding.periods[j][1])))
            if n <= 1:
                continue
            cuts = np.linspace(boxes[0].lo[j], boxes[0].hi[j], n + 1)
            out = []
            for b in boxes:
                for a, c in zip(cuts[:-1], cuts[1:]):
                    lo, hi = b.lo.copy(), b.hi.copy()
                    lo[j], hi[j] = a, c
                    out.append(ProbBox(self.names, lo, hi))
            boxes = out
        for b in boxes:
            b.prob = self.folding.probability(b.lo, b.hi)
        return boxes

    # ------------------------------------------------------------ loop
    def _push(self, box: ProbBox):
        self.pushed += 1  # ties in probability by order of creation (not id(): runs must repeat)
        heapq.heappush(self.queue, (-box.prob, self.pushed, box))

    def _record(self):
        # absolute times: the histories of the workers are merged on one clock (fork keeps it)
        self.history.append([time.monotonic(), self.bad, self.good, len(self.leaves) + len(self.queue)])

    def _spent(self) -> int:
        """Evaluations spent: sampled points and D-G solves (what ``max_evaluations`` counts)."""
        return self.evaluate.evaluations + self.prover.solves

    def _out_of_budget(self) -> bool:
        if time.monotonic() > self.clock.deadline:
            return True
        return self.max_evaluations is not None and self._spent() >= self.max_evaluations

    def go(self, roots, deal_to: int | None = None, pieces: bool = True):
        """Branch and bound on ``roots`` until decided, the target width or the budget.

        With ``pieces`` (the box's pieces, :meth:`roots`) each root is first
        proved robustly stable, whatever its points (violating the
        requirement is not instability): its parts inherit the proof, so a
        good proof below it is a band cover alone; without, ``roots`` are
        boxes dealt from another run's queue (:meth:`deal`), which inherit
        what their ancestors proved.  ``deal_to``: stop, the boxes left
        queued, once they can be dealt to that many workers
        (:meth:`_ready_to_deal`).
        """
        if pieces:
            self.pieces = list(roots)
        for root in roots:
            root.root = root.root or pieces
            self._push(root)
        # the probability this run answers for: its boxes and what it decided before
        share = sum(b.prob for b in roots) + self.good + self.bad
        self._record()
        bound, prover, counts = self.problem.bound, self.prover, self.prover.counts
        while self.queue and not self._out_of_budget():
            if share - self.good - self.bad <= self.cfg.target_width * share:
                break
            if deal_to and self._ready_to_deal(deal_to):
                return
            _, _, box = heapq.heappop(self.queue)
            self.sample(box)
            sub = box.restrict(self.lfr) if self.params else self.lfr
            if box.root and not box.stable and prover.affordable(1):
                prover.robustly_stable(box, sub)
            if np.all(box.vals <= bound):
                box.status = GOOD if prover.prove_good(box, sub) else UNDECIDED
            elif np.all(box.vals > bound):
                box.status = BAD if prover.prove_bad(box, sub) else UNDECIDED
                counts["failed bad"] += box.status != BAD
                if box.status != BAD and self.cfg.bad_cover and not self._out_of_budget():
                    proved, left = prover.bad_cover(box, self.cfg.bad_cover)
                    if box.children:  # the cover split the box: its pieces replace the split below
                        for piece in proved:  # new boxes: never queued, so not yet priced
                            piece.status = BAD
                            piece.prob = self.folding.probability(piece.lo, piece.hi)
                            self._decided(piece)
                        for piece in left:
                            self._queued(piece)
                        self._record()
                        continue
            if box.status in (GOOD, BAD):
                self._decided(box)
            elif self._out_of_budget():
                self.leaves.append(box)
            else:
                box.axis = split_axis(box, sub, self.cfg.split, bound, self.full)
                for child in box.halve(box.axis):
                    self._queued(child)
            self._record()
        self.leaves.extend(b for _, _, b in self.queue)
        self.queue = []

    def _ready_to_deal(self, k: int) -> bool:
        """Whether the queue holds :attr:`ProbMu.deal_after` boxes per worker (``k`` of them), or
        this run has spent :data:`DEAL_BY` of its time or of its evaluations (where decisions keep
        pace with the splits, the queue may never grow that long)."""
        if len(self.queue) >= self.cfg.deal_after * k:
            return True
        t0, deadline = self.clock.t0, self.clock.deadline
        if time.monotonic() >= t0 + DEAL_BY * (deadline - t0):
            return True
        return self.max_evaluations is not None and self._spent() >= DEAL_BY * self.max_evaluations

    def deal(self, k: int) -> list[list[ProbBox]]:
        """The queued boxes dealt to ``k`` workers (:func:`deal_boxes`); the queue is emptied.

        The kept band starts the boxes name are recorded as proofs first: a
        worker that needs one then finds its index among the proofs it shares,
        instead of recording it again in each worker.
        """
        boxes = [b for _, _, b in sorted(self.queue, key=lambda t: t[:2])]
        self.queue = []
        for b in boxes:
            for kept in b.band_parts:
                self.prover.record_part(kept)
        return deal_boxes(boxes, self.pieces, k)

    def part(self, seed: int):
        """Make this run (in a forked worker, a copy of the run that dealt the boxes) a worker's own:
        its own random streams, nothing decided, counted or recorded yet.  The proofs made so far
        stay, since its boxes name some of them, and :meth:`state` does not send them back (the
        dealing run does): ``shared_proofs`` says how many."""
        self.rng = self.prover.rng = np.random.default_rng(seed)
        self.good = self.bad = 0.0
        self.leaves, self.history = [], []
        self.evaluate.evaluations = self.prover.solves = 0
        self.prover.counts = dict.fromkeys(self.prover.counts, 0)
        self.shared_proofs = len(self.prover.proofs)

    def _decided(self, box: ProbBox):
        """A good or bad box (its probability known): a leaf, its probability decided."""
        self.prover.counts["good proofs" if box.status == GOOD else "bad proofs"] += 1
        if box.status == GOOD:
            self.good += box.prob
        else:
            self.bad += box.prob
        self.leaves.append(box)

    def _queued(self, box: ProbBox):
        """A part of a box, its probability (with its images) computed, into the queue."""
        box.prob = self.folding.probability(box.lo, box.hi)
        self._push(box)

    # ------------------------------------------------------------ result
    def state(self) -> dict:
        """What the run decided, as JSON (what a worker sends back)."""
        self._record()
        self.leaves.extend(b for _, _, b in self.queue)
        self.queue = []
        best = None
        if self.best.delta is not None:
            best = [self.best.value, self.best.delta.tolist(), self.best.frequency]
        return {"boxes": self.leaf_rows(self.leaves), "history": self.history, "counts": self.prover.counts,
                "points": self.evaluate.evaluations, "solves": self.prover.solves, "best": best,
                "proofs": self.prover.proofs[self.shared_proofs:], "shared_proofs": self.shared_proofs}

    def leaf_rows(self, boxes, status=None) -> list:
        """``[lo, hi, status, probability, {proof kind: index}]`` of the boxes and of their images
        (folded parameters: an image refers to the proofs of its box)."""
        return [[a.tolist(), c.tolist(), status or b.status, p, {} if status else b.proof_refs()]
                for b in boxes for a, c, p in self.folding.images(b.lo, b.hi)]

    def undecided_state(self, roots, clock) -> dict:
        """The state of a worker that returned nothing: its pieces undecided."""
        return {"boxes": self.leaf_rows(roots, UNDECIDED),
                "history": [[clock.t0, 0.0, 0.0, len(roots)]], "counts": {}, "points": 0, "solves": 0,
                "best": None, "proofs": []}


def deal_boxes(boxes: list[ProbBox], pieces: list[ProbBox], k: int) -> list[list[ProbBox]]:
    """``boxes`` (the most probable first), each in one of ``pieces``, dealt to ``k`` workers: in
    whole pieces where they balance (:func:`deal_in_pieces`), else in regions of about equal
    probability (:func:`bisect_regions`), which split the piece that holds the undecided
    probability when one does."""
    return deal_in_pieces(boxes, pieces, k) or bisect_regions(boxes, k)


def deal_in_pieces(boxes: list[ProbBox], pieces: list[ProbBox], k: int) -> list[list[ProbBox]] | None:
    """``boxes`` dealt to ``k`` workers in whole pieces, or None where those do not balance.

    The boxes of each piece are grouped, the most probable piece to the
    least loaded worker (Graham's longest-processing-time rule, "Bounds on
    multiprocessing timing anomalies", SIAM J. Appl. Math. 17(2), 1969);
    None where a worker would hold no piece, no probability or more than
    :data:`PIECE_BALANCE` times an equal share of the boxes' probability.
    A worker that holds its pieces whole reuses the scalings of its own
    proofs there.
    """
    groups: dict[int, list[ProbBox]] = {}
    for b in boxes:
        piece = next((i for i, r in enumerate(pieces) if r.contains(b.centre)[0]), -1)
        groups.setdefault(piece, []).append(b)
    loads, dealt = [0.0] * k, [[] for _ in range(k)]
    for group in sorted(groups.values(), key=lambda g: -sum(b.prob for b in g)):
        w = int(np.argmin(loads))
        loads[w] += sum(b.prob for b in group)
        dealt[w] += group
    if all(dealt) and min(loads) > 0 and max(loads) <= PIECE_BALANCE * sum(loads) / k:
        return dealt
    return None


def bisect_regions(boxes: list[ProbBox], k: int) -> list[list[ProbBox]]:
    """``boxes`` in ``k`` groups, each a region of the box, of about equal probability.

    Recursive coordinate bisection (M. J. Berger and S. H. Bokhari, "A
    partitioning strategy for nonuniform problems on multiprocessors", IEEE
    Trans. Computers C-36(5), 1987): the boxes are sorted by their centres
    along the axis where those centres spread most (relative to the boxes'
    hull; ties along the next) and cut where the cumulative probability
    reaches the share of the first ``ceil(k / 2)`` groups, each side then
    cut again.  A worker's boxes
    are then neighbours, whose proofs' scalings it can reuse (dealt
    round-robin, each worker would have every other box).  Each group holds
    at least one box while there are boxes to give; groups beyond the boxes
    are empty.
    """
    if k <= 1 or len(boxes) <= 1:
        return [list(boxes)] + [[] for _ in range(k - 1)]
    lo = np.min([b.lo for b in boxes], axis=0)
    span = np.max([b.hi for b in boxes], axis=0) - lo
    centres = np.array([b.centre for b in boxes])
    spread = np.ptp(centres, axis=0) / np.where(span > 0, span, 1.0)
    # ties (boxes of one slab) in the order of the next axes of most spread: a staircase cut
    order = np.lexsort(centres[:, np.argsort(spread, kind="stable")].T)
    first, n = (k + 1) // 2, len(boxes)
    probs = np.array([boxes[i].prob for i in order])
    target = probs.sum() * first / k
    cum = np.concatenate([[0.0], np.cumsum(probs)])
    cut = int(np.argmin(np.abs(cum - target))) if target > 0 else n * first // k
    # each side at least one box per worker where there are enough boxes, else one box
    cut = min(max(cut, first if n >= k else 1), n - (k - first) if n >= k else n - 1)
    left, right = [boxes[i] for i in order[:cut]], [boxes[i] for i in order[cut:]]
    return bisect_regions(left, first) + bisect_regions(right, k - first)

