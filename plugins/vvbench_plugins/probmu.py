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

Good proof (both needed)
    1. *performance*: :func:`vvbench_plugins._mu_sweep.cover_band` of
       ``lfr.restrict(box)`` on the band, complete, with value ``<= bound``:
       certified D-G intervals without gaps, so ``||F(box)||_band <= bound``
       for every stable point of the box;
    2. *stability*: the centre is stable (it was evaluated) and no closed-loop
       pole crosses the imaginary axis over the box (a homotopy from the
       centre).  A crossing at ``jw`` makes the gain unbounded at ``w``, so a
       complete cover of ``[0, W]`` at any finite target excludes crossings
       there (the band is already covered; the rest of ``[0, W]`` is covered
       at the loose target :attr:`ProbMu.stability_target`).  Above ``W`` no
       pole can lie: with ``A(Delta) = A + B1 Delta (I - D11 Delta)^-1 C1``
       (the interconnection :meth:`LFR.interconnection`, ``|Delta| <= 1``),
       ``|lambda| <= ||A|| + ||B1|| ||C1|| / (1 - ||D11||)`` when
       ``||D11|| < 1``, in coordinates balanced by a diagonal state
       similarity and the per-block Osborne scalars (both leave the poles
       and the structure unchanged): :func:`pole_radius`.  When that bound
       is infinite (Req2: ``||D11|| > 1`` even scaled), one D-G certificate
       at a high frequency ``wH`` whose Hamiltonian-pencil interval
       (:func:`vvbench.mu.certified_interval`) reaches ``inf`` covers
       ``[W, inf)``, ``W`` its lower end (:meth:`_Run._tail`).

Bad proof (sufficient)
    At the centre's peak frequency ``w0`` in the band, a certified
    worst-case gain bound ``g`` of the inverse ``lfr.restrict(box).inv()``
    (a biproper requirement: Req2's input sensitivity, ``S(inf) = I``) with
    ``g < 1 / bound`` gives ``sigma_min(S(jw0)) > bound`` at every point of
    the box, so the requirement is violated everywhere (unstable points
    violate it too: no stability proof is needed).  One single-frequency
    D-G solve (:meth:`vvbench.mu.DGProblem.upper_bound`).

Branching: the undecided box carrying the most probability first, split at
its midpoint along its widest side in normalized units (the fraction of
the parameter's whole range; theta in angle), or along the parameter of
largest sensitivity (:attr:`ProbMu.split`).  Stops at the target width
:attr:`ProbMu.target_width` or at the budget (85 % of the time limit).

Limits measured on Req2 (34 repetitions, theta 16): a D-G solve takes 3 to
30 s, so a 5-min run decides few boxes of the 8-D box; the band cover of a
box 3 % wide around the centre succeeds (2 solves), the certificate to
infinity too, but the stability cover of ``[0, 11]`` rad/s fails at
0.11 rad/s (no usable D-G bound there); a bad proof succeeds on a box 1 %
wide around the worst point (``g = 0.623 < 1/1.5``), not 5 % wide.

The leaf boxes and the history of the interval travel in
``Result.certificate``::

    {"kind": "prob-boxes", "version": 1, "parameters": [names],
     "ranges": [[low, high] per parameter],
     "boxes": [[[lo per parameter], [hi per parameter], "good" | "bad" | "undecided"], ...],
     "history": [[seconds, lower, upper, boxes], ...]}

from which :func:`vvbench_plugins._probmu_plot.plot` draws the picture.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field

import numpy as np

from vvbench import Analyzer, ProbabilityBounds, Result, hookimpl
from vvbench.lft.distributions import Distribution
from vvbench.mu import Certificate, DGProblem, certified_interval, check_certificate, frequency_response
from vvbench.mu.upper import osborne_scaling

from ._exact import Best, Clock, Evaluator
from ._mu_sweep import Sweeper, cover_band

GOOD, BAD, UNDECIDED = "good", "bad", "undecided"


@dataclass
class Box:
    """A sub-box in physical units (theta in angle) and what is known of it."""

    lo: np.ndarray
    hi: np.ndarray
    prob: float
    status: str = UNDECIDED
    hints: list = field(default_factory=list)  # certificates of the parent's cover
    skip: int = 0  # generations left without a good proof attempt (the parent's failed by far)
    axis: int | None = None  # the axis to split along (set when the box is evaluated)

    def ranges(self, names) -> dict:
        return {n: (float(a), float(b)) for n, a, b in zip(names, self.lo, self.hi)}


def pole_radius(lfr) -> float:
    """A certified bound on the modulus of the closed-loop poles over ``lfr``'s box (module docstring).

    ``inf`` when the bound does not apply (``||D11|| >= 1`` after scaling).
    """
    from scipy.linalg import matrix_balance

    A, B, C, D = lfr.interconnection()
    R = lfr.structure.cols
    if R == 0:
        return float(np.max(np.abs(np.linalg.eigvals(A)), initial=0.0))
    Ab, (s, _) = matrix_balance(A, permute=False, separate=True)
    B1, C1, D11 = B[:, :R] / s[:, None], C[:R] * s[None, :], D[:R, :R]
    with np.errstate(all="ignore"):
        d = osborne_scaling(D11, lfr.structure, 0, 0)
    d = np.asarray(d, float)[: len(lfr.structure)]
    if not (np.all(np.isfinite(d)) and np.all(d > 0)):
        d = np.ones(len(lfr.structure))
    t = np.concatenate([np.full(b.rows, x) for b, x in zip(lfr.structure, d)])
    B1, C1, D11 = B1 / t[None, :], t[:, None] * C1, t[:, None] * D11 / t[None, :]
    c = np.linalg.norm(D11, 2)
    if not c < 1:
        return math.inf
    return float(np.linalg.norm(Ab, 2) + np.linalg.norm(B1, 2) * np.linalg.norm(C1, 2) / (1 - c))


class ProbMu(Analyzer):
    """Guaranteed bounds on P(violation) by branch and bound with mu certificates."""

    name = "prob-mu"
    description = ("probabilistic mu (STOWAT): branch and bound on the box, boxes proved good by "
                   "D-G band covers + robust stability, bad by a D-G bound of the inverse; "
                   "guaranteed P(violation) interval")
    #: stop once ``upper - lower`` is at most this
    target_width = 0.005
    #: marginals of the parameters (see :class:`vvbench.lft.Distribution`); ``{}`` is uniform
    marginals: dict = {}
    #: random points evaluated exactly per box, besides its centre
    points_per_box = 16
    #: target of the stability covers outside the band (any finite value proves no crossing)
    stability_target = 1e3
    #: splitting rule: "widest" (normalized units) or "sensitivity" (largest first-order change of
    #: the gain across the box at the centre's peak, :func:`vvbench.lft.gain_gradient`; on Req2 it
    #: slices theta alone into ~1000 strips in 5 min: not the default)
    split = "widest"

    def supports(self, problem) -> bool:
        return problem.norm == "hinf" and problem.bound is not None and not problem.is_family

    # ----------------------------------------------------------------- run
    def run(self, problem, budget) -> Result:
        clock = Clock(budget)
        run = _Run(self, problem, clock, np.random.default_rng(budget.seed), budget.max_evaluations)
        run.go()
        return run.result()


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
        self.dg = None
        self.solves = 0
        self.solve_time = None  # seconds per D-G solve, the largest measured
        self.good = self.bad = 0.0
        self.leaves: list[Box] = []
        self.queue: list = []
        self.history = []
        self.counts = {"good proofs": 0, "bad proofs": 0, "failed good": 0, "failed bad": 0, "no high-frequency proof": 0}
        self.full = np.array([[p.low, p.high] for p in self.params], float).reshape(-1, 2)

    # ------------------------------------------------------------ points
    def _normalized(self, X):
        """Normalized points of the problem's box from physical ones (rows)."""
        return np.stack([np.atleast_1d(p.normalize(X[:, j])) for j, p in enumerate(self.params)], axis=1) \
            if self.params else np.zeros((len(X), 0))

    def _points(self, box: Box):
        """Exact values at the centre and random points of ``box``: ``(values, frequencies)``."""
        c = 0.5 * (box.lo + box.hi)
        X = [c] + [box.lo + self.rng.random(len(c)) * (box.hi - box.lo) for _ in range(self.cfg.points_per_box)]
        d = self._normalized(np.array(X, float).reshape(len(X), -1))
        vals, freqs = self.evaluate(d)
        # the worst point, ties at rounding level broken by order (Req1's value at w = 0 is the same
        # at every point: its last bits must not pick the witness)
        q = np.where(np.isfinite(vals), np.round(vals, 10), -np.inf)
        k = int(np.argmax(q))
        if q[k] > (round(self.best.value, 10) if math.isfinite(self.best.value) else -math.inf):
            self.best.update(d[k:k + 1], vals[k:k + 1], freqs[k:k + 1])
        return vals, freqs

    # ------------------------------------------------------------ proofs
    def _dg(self, lfr):
        if self.dg is None:
            self.dg = DGProblem(lfr.structure, *lfr.shape)
        return self.dg

    def _affordable(self, solves: float) -> bool:
        """Whether ``solves`` D-G solves fit in the time left (a solve cannot be interrupted)."""
        if self.max_evaluations is not None and (self.evaluate.evaluations + self.solves + solves
                                                 > self.max_evaluations):
            return False
        if self.solve_time is None:  # a guess from the size of the LMI, until one is measured
            n = self.lfr.structure.cols + max(self.lfr.shape)
            self.solve_time = 3e-4 * n**3
        return time.monotonic() + solves * self.solve_time < self.clock.deadline

    def _timed(self, t0, solves):
        if solves:
            self.solve_time = max(self.solve_time or 0.0, (time.monotonic() - t0) / solves)

    def _generations(self, value, centre) -> int:
        """Splits before the next attempt, if the bound falls linearly with the box's radius.

        Halving every side once halves the radius: ``len(params) * log2((value - c) / (bound - c))``
        splits for the single-frequency bound ``value`` to reach the bound, ``c`` the centre's value.
        """
        n, b = max(1, len(self.params)), self.problem.bound
        if not (math.isfinite(value) and centre < b):
            return n
        return int(min(3 * n, max(0, math.ceil(n * math.log2((value - centre) / (b - centre))) - 1)))

    def _prove_good(self, box: Box, sub, w0, centre) -> bool:
        p = self.problem
        if box.skip > 0:
            return False
        if not self._affordable(4):
            return False
        t0 = time.monotonic()
        sweeper = Sweeper(sub, self._dg(sub))
        if math.isfinite(w0):  # one solve at the centre's peak first: a cover cannot beat it
            try:
                pre = sweeper.solve(sweeper.matrix(w0), w0)
                self.solves += 1
                self._timed(t0, 1)
                if not pre.value <= p.bound:
                    box.skip = self._generations(pre.value, centre)
                    return False
                box.hints = [pre] + box.hints
            except (ValueError, np.linalg.LinAlgError):
                pass
        t0 = time.monotonic()
        cover = cover_band(sweeper, p.band, p.bound, self.clock.deadline, hints=box.hints)
        self.solves += cover.solves
        self._timed(t0, cover.solves)
        box.hints = [iv.certificate for iv in cover.intervals][-8:]
        if not (cover.complete and cover.value <= p.bound):
            return False
        W = pole_radius(sub)  # no pole above W; else a certificate valid up to infinity
        W = 1.01 * W if math.isfinite(W) else self._tail(sweeper, p.band[1])
        if not math.isfinite(W):
            self.counts["no high-frequency proof"] += 1
            return False
        for band in ((0.0, p.band[0]), (p.band[1], W)):
            if band[1] - band[0] <= 1e-12 * max(1.0, W):
                continue
            rest = cover_band(sweeper, band, self.cfg.stability_target, self.clock.deadline)
            self.solves += rest.solves
            if not (rest.complete and math.isfinite(rest.value)):
                return False
        return True

    def _tail(self, sweeper, w_from) -> float:
        """``lo >= w_from`` with a finite gain certificate on ``[lo, inf)``, or ``inf``.

        One solve at a high frequency ``wH``; :func:`vvbench.mu.certified_interval`
        (a Hamiltonian-pencil test) returns ``hi = inf`` when no crossing lies
        above ``wH``; the LMI is also checked with its rounding margin at
        frequencies from ``lo`` to ``1e6 wH``, as :meth:`Sweeper.interval` does.
        """
        A = sweeper.ss[0]
        rho = float(np.max(np.abs(np.linalg.eigvals(A)), initial=1.0)) if A.size else 1.0
        wH = max(10.0 * w_from, 10.0 * rho)
        if not self._affordable(1):
            return math.inf
        t0 = time.monotonic()
        try:
            c = sweeper.solve(sweeper.matrix(wH), wH)
            self.solves += 1
            self._timed(t0, 1)
            if not math.isfinite(c.value):
                return math.inf
            ss = sweeper.scaled_ss(c.info["scaling"])
            iv = certified_interval(ss, wH, c, max(self.cfg.stability_target, c.value))
        except (ValueError, np.linalg.LinAlgError):
            return math.inf
        if not (iv.hi == math.inf and iv.lo < wH):
            return math.inf
        lo = max(iv.lo, w_from, 1e-9) * 1.001
        at = Certificate(c.structure, c.D, c.G, iv.value, "gain", sweeper.n_out, sweeper.n_in)
        for _ in range(20):  # near lo (a crossing) the LMI is singular: shrink towards wH
            bad = [x for x in np.geomspace(lo, 1e6 * wH, 25)
                   if not check_certificate(frequency_response(ss, [x])[0], sweeper.structure, at)[0]]
            if not bad:
                return max(lo, w_from + 1e-9)
            if max(bad) >= wH:
                return math.inf
            lo = math.sqrt(max(bad) * wH)
        return math.inf

    def _prove_bad(self, sub, w0) -> bool:
        if not (math.isfinite(w0) and self.problem.band[0] <= w0 <= self.problem.band[1]):
            return False
        try:
            inv = sub.inv()
        except ValueError:  # not biproper: no inverse, no proof of this kind
            return False
        st, M = inv.frequency_lft([w0])
        if not np.all(np.isfinite(M[0])):
            return False
        if not self._affordable(1):
            return False
        t0 = time.monotonic()
        try:
            ub = self._dg(inv).upper_bound(M[0])
        except (ValueError, np.linalg.LinAlgError):
            return False
        self.solves += 1
        self._timed(t0, 1)
        return ub.value * self.problem.bound < 1.0

    # ------------------------------------------------------------ loop
    def _push(self, box: Box):
        heapq.heappush(self.queue, (-box.prob, id(box), box))

    def _undecided(self) -> float:
        return max(0.0, 1.0 - self.good - self.bad)

    def _record(self):
        self.history.append([round(self.clock.elapsed(), 4), self.bad, min(1.0, 1.0 - self.good),
                             len(self.leaves) + len(self.queue)])

    def _out_of_budget(self) -> bool:
        if time.monotonic() > self.clock.deadline:
            return True
        spent = self.evaluate.evaluations + self.solves
        return self.max_evaluations is not None and spent >= self.max_evaluations

    def go(self):
        root = Box(self.full[:, 0].copy(), self.full[:, 1].copy(), 1.0)
        self._push(root)
        self._record()
        bound = self.problem.bound
        while self.queue and not self._out_of_budget():
            if 1.0 - self.good - self.bad <= self.cfg.target_width:
                break
            _, _, box = heapq.heappop(self.queue)
            vals, freqs = self._points(box)
            sub = self.lfr.restrict(box.ranges(self.names)) if self.params else self.lfr
            box.axis = self._axis(box, sub, float(freqs[0]))
            if np.all(vals <= bound):
                box.status = GOOD if self._prove_good(box, sub, float(freqs[0]), float(vals[0])) else UNDECIDED
                self.counts["failed good"] += box.status != GOOD
            elif np.all(vals > bound):
                box.status = BAD if self._prove_bad(sub, float(freqs[0])) else UNDECIDED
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
                for child in self._children(box):
                    self._push(child)
            self._record()
        self.leaves.extend(b for _, _, b in self.queue)
        self.queue = []

    def _axis(self, box: Box, sub, w0) -> int:
        span = (box.hi - box.lo) / (self.full[:, 1] - self.full[:, 0])
        if self.cfg.split == "sensitivity" and math.isfinite(w0) and self.params:
            from vvbench.lft import gain_gradient

            try:
                g = gain_gradient(sub, np.zeros(len(sub.parameter_blocks)), w0).d_delta
                by = dict(zip((n for n, _ in sub.parameter_blocks), np.abs(g)))
                score = np.array([by.get(n, 0.0) for n in self.names]) + 1e-3 * span * np.max(np.abs(g))
                if np.all(np.isfinite(score)) and score.max() > 0:
                    return int(np.argmax(score))
            except (ValueError, np.linalg.LinAlgError):
                pass
        return int(np.argmax(span))

    def _children(self, box: Box):
        j = box.axis if box.axis is not None else int(np.argmax((box.hi - box.lo) / (self.full[:, 1] - self.full[:, 0])))
        mid = 0.5 * (box.lo[j] + box.hi[j])
        out = []
        for a, b in ((box.lo[j], mid), (mid, box.hi[j])):
            lo, hi = box.lo.copy(), box.hi.copy()
            lo[j], hi[j] = a, b
            prob = self.dist.box_probability({n: (x, y) for n, x, y in zip(self.names, lo, hi)})
            out.append(Box(lo, hi, prob, hints=list(box.hints), skip=max(0, box.skip - 1)))
        return out

    # ------------------------------------------------------------ result
    def result(self) -> Result:
        self._record()
        lower, upper = self.bad, min(1.0, max(self.bad, 1.0 - self.good))
        label = "uniform" if not self.cfg.marginals else f"independent marginals {sorted(self.cfg.marginals)}"
        n = len(self.leaves)
        msgs = [f"{n} leaf boxes: {sum(b.status == GOOD for b in self.leaves)} good, "
                f"{sum(b.status == BAD for b in self.leaves)} bad, "
                f"{sum(b.status == UNDECIDED for b in self.leaves)} undecided",
                f"P(violation) in [{lower:.4%}, {upper:.4%}] (guaranteed); probability left undecided "
                f"{upper - lower:.4%}",
                f"{self.evaluate.evaluations} exact points, {self.solves} D-G solves; "
                + ", ".join(f"{k} {v}" for k, v in self.counts.items()),
                self.clock.rate(self.evaluate.evaluations, "points")]
        if self.counts["no high-frequency proof"]:
            msgs.append(f"{self.counts['no high-frequency proof']} boxes could not be proved good: no "
                        "stability proof above the band (no pole-radius bound, no certificate to infinity)")
        cert = {"kind": "prob-boxes", "version": 1, "parameters": list(self.names),
                "ranges": self.full.tolist(),
                "boxes": [[b.lo.tolist(), b.hi.tolist(), b.status] for b in self.leaves],
                "history": self.history}
        return self.best.result(self.problem, probability=ProbabilityBounds(lower, upper, None, label),
                                certificate=cert, evaluations=self.evaluate.evaluations + self.solves,
                                messages=msgs)


def plot(result_or_certificate, path, params=None):
    """Write the picture of a run (box partition on two parameters, interval against time) as a PNG."""
    from ._probmu_plot import plot as _plot

    return _plot(result_or_certificate, path, params)


@hookimpl
def vvbench_analyzers():
    return [ProbMu]
