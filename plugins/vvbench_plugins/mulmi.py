"""``mu-lmi``: certified upper bound of the worst-case gain on the full uncertainty set.

All eight parameters uncertain, the angle included (``sigma4 = tan(theta/4)``,
16 repetitions in the minimal realization, 34 in all): D-G scalings with
full ``D`` and ``G`` blocks for the repeated real scalars
(:class:`vvbench.mu.DGProblem`), covering the band without gaps
(:func:`vvbench.mu.cover_band`).  Lower bound: the worst-case search
(:func:`vvbench.analysis.worst_case_search`), raised by the mu lower bound where the D-G
bound exceeds it.  This is the problem on which the paper's tools gave
1.2092 for Req1 (SMAC) and nothing for Req2.

One LMI over the whole circle of angles is not solvable in practice: at low
frequency the D-G problem of the full box is numerically infeasible for the
solvers (``sigma4`` spans [-1, 1], a 360 deg rotation).  So the range of each
angle parameter (map ``tan4`` or ``tan2``) is cut into :attr:`MuLMI.angle_boxes` equal
sub-ranges, each an exact LFR (:meth:`vvbench.LFR.restrict`) covered on its
own; the union of the boxes is the full set, so the largest of their bounds
bounds the worst case on it, without a gap in the angle either.  That is a
fixed partition, not a branch and bound (:mod:`.mubnb` refines adaptively).

With ``budget.workers > 1`` that many forked workers
(:func:`vvbench.analysis.run_in_workers`) take the boxes one at a time, in
the order of the angle, from a shared counter (a worker's previous box, a
neighbour, gives its hints).

A problem with a folded form (:attr:`vvbench.Problem.folded`: the benchmark's full box, whose
theta has period pi) is bounded on it by default (``fold``): theta on one period, ``tan(theta/2)``
repeated 8 times instead of ``tan(theta/4)`` 16 times, so each D-G solve is about five times
cheaper (``benchmarks/folded_realization.py``), and the same number of angle boxes is half as wide.

Certificate: kind ``"dg-boxes"`` (the split tree of :class:`vvbench.lft.Box`, checked by
``dgcheck``) when the angle is partitioned, ``"dg-intervals"`` otherwise; wrapped as
``"folded"`` (:class:`vvbench.certificates.Folded`, its fold checked by the harness from the
problem alone) when the bound is of the folded problem.
"""

from __future__ import annotations

import math
import multiprocessing
import time

from vvbench import Analyzer, Result, hookimpl
from vvbench.analysis import (certify, check_flag, check_number, check_power_of_two, on_one_period, run_in_workers,
                              search_first, solves_left)
from vvbench.certificates import DGBoxes
from vvbench.lft import Box
from vvbench.mu import DGProblem

#: Share of the time budget given to the worst-case search before the certificates.
SEARCH_SHARE = 0.15


class MuLMI(Analyzer):
    """D-G (LMI) upper bound on the full set, with a verified lower bound.

    Parameters
    ----------
    tol : float
        Relative slack of the certified level over the lower bound: wider
        means fewer D-G solves.  On the folded problem 0.1 % costs little
        more than 0.9 % (D-G solves, measured beside another campaign: Req1 33
        against 15, Req2 174 against 130, 16 boxes each).  Measured alone
        (-j 1): Req1 1.001197 in 4.3 s (35 solves), Req2 1.501996 in 14.5 s
        (177 solves); unfolded at 0.1 %, 17.4 s (85) and 81.1 s (238).
    angle_boxes : int
        Number of equal sub-ranges of each angle parameter (a power of two:
        a binary split tree).  Smaller boxes, smaller D-G bounds: on Req1 at
        0.9 %, 8 boxes of the whole circle fail near w = 0 where 16 are certified.
    fold : bool
        Bound the problem's folded form where it has one (:attr:`vvbench.Problem.folded`),
        the angle boxes then cutting one period; ``False``: the box as given.
    """

    name = "mu-lmi"
    description = ("D-G scalings (full D, G on repeated reals) covering the band without gaps on the full set, "
                   "the angle cut in equal sub-ranges: certified upper bound, worst-case search lower bound")

    def __init__(self, tol=1e-3, angle_boxes=16, fold=True):
        self.tol = tol
        self.angle_boxes = angle_boxes
        self.fold = fold
        check_number("tol", tol, low=0.0, note=" (the slack of the certified level over the lower bound)")
        check_power_of_two("angle_boxes", angle_boxes)
        check_flag("fold", fold)

    def supports(self, problem) -> bool:
        return problem.norm == "hinf" and not problem.is_family

    def run(self, problem, budget) -> Result:
        return on_one_period(problem, self.fold, lambda p: self._bound(p, budget))

    def _bound(self, problem, budget) -> Result:
        deadline, search = search_first(problem, budget, SEARCH_SHARE)
        angles = [p.name for p in problem.parameters if p.map != "affine"]
        root = Box.from_parameters(problem.parameters).partition(angles, int(math.log2(self.angle_boxes)))
        boxes = list(root.leaves())
        # The boxes are handed out one at a time, in the order of the angle, from a counter the
        # forked workers share: a worker's next box is near its last one (whose scalings are its
        # hints), and no worker idles while boxes are left (with fixed runs of boxes, measured on
        # req2: one worker done early, the other 1 box short at the deadline).
        k = max(1, min(budget.workers, len(boxes)))
        queue = multiprocessing.get_context("fork").Value("i", 0)
        left = solves_left(budget, search.evaluations)
        cap = None if left is None else left // k
        whole = boxes == [root]  # no cut: the problem's own LFR
        outcomes = run_in_workers(_cover_boxes, [(self, problem, boxes, whole, queue, search, deadline,
                                                  budget.seed, cap)] * k, deadline - time.monotonic() + 30)
        best, evaluations, solves, done = search, search.evaluations, 0, 0
        for j, outcome in enumerate(outcomes):
            if outcome.kind != "ok":  # the box it was covering is left without a bound
                search.messages.append(f"worker {j + 1}: {outcome.kind} {outcome.message[:300]}")
                continue
            for got in outcome.value:
                i = got["index"]
                evaluations += got["evaluations"]
                solves += got["solves"]
                if got["message"]:
                    search.messages.append(f"box {i + 1}: {got['message']}")
                res = Result.from_dict(got["result"])
                if res.lower_bound is not None and (best.lower_bound is None or res.lower_bound > best.lower_bound):
                    best = Result(lower_bound=res.lower_bound, witness=res.witness)
                boxes[i].data["upper"], boxes[i].data["certificate"] = res.upper_bound, res.certificate
                done += res.upper_bound is not None
        msgs = search.messages + [f"{done} of {len(boxes)} boxes certified ({len(angles)} angle(s) cut in "
                                  f"{self.angle_boxes}), {solves} D-G solves"]
        out = Result(lower_bound=best.lower_bound, witness=best.witness, evaluations=evaluations, messages=msgs)
        if done == len(boxes):
            out.upper_bound = max(n.data["upper"] for n in boxes)
            if len(boxes) == 1:
                out.certificate = boxes[0].data["certificate"]
            else:
                out.certificate = DGBoxes.from_split_tree(out.upper_bound, root).to_json()
        return out


def _cover_boxes(analyzer, problem, boxes, whole, queue, lower, deadline, seed, cap):
    """Certified bounds of the boxes this worker takes from ``queue``, as JSON.

    Run in a worker process (forked: it inherits the problem built) or in
    the run's own.  ``queue`` is the shared index of the next box not taken;
    each box's cover starts from the scalings of this worker's previous box.
    A worker stops at the first box it cannot certify (the set's bound then
    needs no more of them), at the deadline, or after ``cap`` D-G solves.
    ``whole``: the one box is the problem's (its own LFR).
    """
    dg = DGProblem(problem.structure, *problem.shape)
    out, hints, best, spent = [], [], lower, 0
    while time.monotonic() <= deadline and (cap is None or spent < cap):
        with queue.get_lock():
            i = queue.value
            if i >= len(boxes):
                break
            queue.value = i + 1
        lfr = problem.lft if whole else boxes[i].restrict(problem.lft)
        # The best point anywhere sets the level to certify: a bound of every box at
        # max(level, local bound) bounds the whole set, whichever box holds the point.
        res, cover = certify(problem, best, deadline, analyzer.tol, dg, hints, lfr=lfr, seed=seed,
                             max_solves=None if cap is None else cap - spent)
        hints = [iv.certificate for iv in cover.intervals]
        spent += cover.solves + cover.reused
        if res.lower_bound is not None and (best.lower_bound is None or res.lower_bound > best.lower_bound):
            best = Result(lower_bound=res.lower_bound, witness=res.witness)
        out.append({"index": i, "result": res.to_dict(), "solves": cover.solves,
                    "evaluations": cover.solves + cover.reused,
                    "message": "" if res.upper_bound is not None else cover.message})
        if res.upper_bound is None:
            break
    return out


@hookimpl
def vvbench_analyzers():
    return [MuLMI]
