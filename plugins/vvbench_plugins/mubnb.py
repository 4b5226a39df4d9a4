"""``mu-bnb``: branch and bound on the parameter box, theta included, with certified D-G bounds per box.

Each box is a sub-range of every parameter; :meth:`vvbench.LFR.restrict`
gives the exact LFR over it (its normalized values span the sub-ranges), on
which :func:`vvbench.analysis.certify` covers the band with D-G
certificates.  The box with the largest upper bound (the one that sets the
global bound, hence the largest gap to the global lower bound) is split in
two at the middle of its widest parameter (relative to the full range, times
its repetitions in the LFR: the D-G bound's conservatism grows with both, so
the angle, ``sigma4 I16``, is cut first; the angle in theta itself), until ``upper / lower <= 1 + tol`` or the
budget ends.  The global upper bound is the largest over the leaves, the
lower bound the best verified point found in any box.  A smaller box gives
a smaller D-G bound (Balas, Packard et al.; Ferreres, *A practical approach
to robustness analysis with aeronautical applications*, 1999, ch. 6).

Certificate (kind ``"dg-boxes"``): the split tree, ``{"split": name, "at":
value, "children": [low, high]}`` down to ``{"leaf": <dg-intervals
certificate of the restricted LFR>}``, so that a checker rebuilds every box
itself from the full box and the split points.  A problem with a folded form
(:attr:`vvbench.Problem.folded`: theta on one period, 8 repetitions instead of 16)
is bounded on it by default (``fold``), the tree then wrapped as ``"folded"``.
"""

from __future__ import annotations

import heapq
import math
import time

from vvbench import Analyzer, Result, hookimpl
from vvbench.analysis import (DEFAULT_TOL, certify, check_count, check_flag, check_number, check_power_of_two,
                              on_one_period, search_first, solves_left)
from vvbench.certificates import DGBoxes
from vvbench.lft import Box
from vvbench.mu import DGProblem

SEARCH_SHARE = 0.2
#: A box whose cover meets this many failed D-G solves is split rather than retried.
MAX_FAILURES = 2


class MuBnB(Analyzer):
    """Branch and bound over the parameter box with certified D-G bounds per box.

    Parameters
    ----------
    tol : float
        Splitting stops once the largest box bound is within ``1 + tol`` of
        the best lower bound.
    angle_boxes : int
        Equal sub-ranges of each angle parameter at the start (a power of
        two, as mu-lmi's ``angle_boxes``).
    max_boxes : int or None
        Stop splitting before more boxes than this have been bounded
        (None: the budget decides).
    fold : bool
        Bound the problem's folded form where it has one; ``False``: the box as given.
    """

    name = "mu-bnb"
    description = ("branch and bound on the parameter box (theta included): D-G band covers per box "
                   "(LFR.restrict), the box with the largest bound split until upper/lower <= 1 + tol")

    def __init__(self, tol=DEFAULT_TOL, angle_boxes=8, max_boxes=None, fold=True):
        self.tol = tol
        self.angle_boxes = angle_boxes
        self.max_boxes = max_boxes
        self.fold = fold
        check_number("tol", tol, low=0.0, note=" (the slack of the certified level over the lower bound)")
        check_power_of_two("angle_boxes", angle_boxes)
        check_count("max_boxes", max_boxes, 1, none="the budget decides")
        check_flag("fold", fold)

    def supports(self, problem) -> bool:
        return problem.norm == "hinf" and not problem.is_family

    def run(self, problem, budget) -> Result:
        return on_one_period(problem, self.fold, lambda p: self._bound(p, budget))

    def _bound(self, problem, budget) -> Result:
        deadline, search = search_first(problem, budget, SEARCH_SHARE)
        dg = DGProblem(problem.structure, *problem.shape)
        reps = {b.name: b.rows for b in problem.structure}
        best = search if search.lower_bound is not None else Result()
        # Start from mu-lmi's partition of the angles (the full circle is beyond the
        # D-G solvers at low frequency), then refine where the bound is largest.
        root = Box.from_parameters(problem.parameters).partition(
            [p.name for p in problem.parameters if p.map != "affine"], int(math.log2(self.angle_boxes)))
        full = root.widths
        heap, explored, evaluations = [], 0, search.evaluations

        def bound(node, lower, hints=()):
            nonlocal best, explored, evaluations
            lfr = node.restrict(problem.lft) if node is not root else problem.lft
            res, cover = certify(problem, lower, deadline, self.tol, dg, hints, lfr=lfr, seed=budget.seed,
                                 max_failures=MAX_FAILURES, max_solves=solves_left(budget, evaluations))
            explored += 1
            # res.evaluations also counts the evaluations of `lower` (the search's, for the
            # first boxes): only this box's own go in
            evaluations += cover.solves + cover.reused
            if res.lower_bound is not None and (best.lower_bound is None or res.lower_bound > best.lower_bound):
                best = Result(lower_bound=res.lower_bound, witness=res.witness)
            node.data["upper"] = res.upper_bound if res.upper_bound is not None else math.inf
            node.data["certificate"] = res.certificate
            node.data["hints"] = [iv.certificate for iv in cover.intervals]
            heapq.heappush(heap, (-node.data["upper"], explored, node))

        def spent():  # the deadline passed, or the evaluations
            return time.monotonic() > deadline or solves_left(budget, evaluations) == 0

        for leaf in list(root.leaves()):
            if spent():
                break
            bound(leaf, best)
        while heap and not spent():
            top = -heap[0][0]
            if best.lower_bound and top <= best.lower_bound * (1 + self.tol) * (1 + 1e-9):
                break
            if self.max_boxes is not None and explored + 2 > self.max_boxes:
                break
            _, _, node = heapq.heappop(heap)
            j = max(range(len(node.names)), key=lambda j: reps.get(node.names[j], 1) * node.widths[j] / full[j])
            for child in node.halve(j):
                if spent():
                    break
                # The best point anywhere sets the level to certify (a bound of the box at
                # max(level, local bound) is what the global upper bound needs).
                bound(child, best, node.data["hints"])
        boxes = list(root.leaves())
        # Sound only if every leaf of the tree was bounded (a deadline may cut a split).
        upper = max((n.data.get("upper", math.inf) for n in boxes), default=math.inf)
        msgs = search.messages + [f"{explored} boxes explored, {len(boxes)} leaves"]
        out = Result(lower_bound=best.lower_bound, witness=best.witness, evaluations=evaluations, messages=msgs)
        if math.isfinite(upper):
            out.upper_bound = upper
            out.certificate = DGBoxes.from_split_tree(upper, root).to_json()
        return out


@hookimpl
def vvbench_analyzers():
    return [MuBnB]
