"""``mu-bnb``: branch and bound on the parameter box, theta included, with certified D-G bounds per box.

Each box is a sub-range of every parameter; :meth:`vvbench.LFR.restrict`
gives the exact LFR over it (its normalized values span the sub-ranges), on
which :func:`vvbench_plugins._mu_sweep.certify` covers the band with D-G
certificates.  The box with the largest upper bound (the one that sets the
global bound, hence the largest gap to the global lower bound) is split in
two at the middle of its widest parameter (relative to the full range; the
angle theta in theta itself), until ``upper / lower <= 1 + tol`` or the
budget ends.  The global upper bound is the largest over the leaves, the
lower bound the best verified point found in any box.  A smaller box gives
a smaller D-G bound (Balas, Packard et al.; Ferreres, *A practical approach
to robustness analysis with aeronautical applications*, 1999, ch. 6).

Certificate (kind ``"dg-boxes"``): the split tree, ``{"split": name, "at":
value, "children": [low, high]}`` down to ``{"leaf": <dg-intervals
certificate of the restricted LFR>}``, so that a checker rebuilds every box
itself from the full box and the split points.
"""

from __future__ import annotations

import heapq
import math
import time

from vvbench import Analyzer, Result, hookimpl
from vvbench.mu import DGProblem

from ._mu_sweep import DEFAULT_TOL, certify, search_first

SEARCH_SHARE = 0.2


def _inside(witness, ranges) -> bool:
    p = witness["parameters"]
    return all(lo - 1e-12 <= p.get(k, lo) <= hi + 1e-12 for k, (lo, hi) in ranges.items())


class MuBnB(Analyzer):
    """Branch and bound over the parameter box with certified D-G bounds per box."""

    name = "mu-bnb"
    description = ("branch and bound on the parameter box (theta included): D-G band covers per box "
                   "(LFR.restrict), the box with the largest bound split until upper/lower <= 1 + tol")
    tol = DEFAULT_TOL

    def supports(self, problem) -> bool:
        return problem.norm == "hinf" and not problem.is_family

    def run(self, problem, budget) -> Result:
        deadline, search = search_first(problem, budget, SEARCH_SHARE)
        full = {p.name: (p.low, p.high) for p in problem.parameters}
        dg = DGProblem(problem.structure, *problem.shape)
        best = search if search.lower_bound is not None else Result()
        root = {"ranges": full}
        heap, explored, evaluations = [], 0, search.evaluations

        def bound(node, lower, hints=()):
            nonlocal best, explored, evaluations
            lfr = problem.lft.restrict(node["ranges"]) if node["ranges"] != full else problem.lft
            res, cover = certify(problem, lower, deadline, self.tol, dg, hints, lfr=lfr, seed=budget.seed)
            explored += 1
            evaluations += res.evaluations
            if res.lower_bound is not None and (best.lower_bound is None or res.lower_bound > best.lower_bound):
                best = Result(lower_bound=res.lower_bound, witness=res.witness)
            node["upper"] = res.upper_bound if res.upper_bound is not None else math.inf
            node["certificate"] = res.certificate
            node["hints"] = [iv.certificate for iv in cover.intervals]
            heapq.heappush(heap, (-node["upper"], explored, node))

        bound(root, best)
        while heap and time.monotonic() < deadline:
            top = -heap[0][0]
            if best.lower_bound and top <= best.lower_bound * (1 + self.tol) * (1 + 1e-9):
                break
            _, _, node = heapq.heappop(heap)
            name = max(node["ranges"], key=lambda k: (node["ranges"][k][1] - node["ranges"][k][0])
                       / (full[k][1] - full[k][0]))
            lo, hi = node["ranges"][name]
            at = 0.5 * (lo + hi)
            node["split"], node["at"], node["children"] = name, at, []
            for part in ((lo, at), (at, hi)):
                child = {"ranges": dict(node["ranges"], **{name: part})}
                node["children"].append(child)
                inherited = best if best.witness and _inside(best.witness, child["ranges"]) else Result()
                bound(child, inherited, node["hints"])
                if time.monotonic() > deadline:
                    break
            if len(node["children"]) < 2:
                break
        leaves = [n for _, _, n in heap]
        upper = max((n["upper"] for n in leaves), default=math.inf)
        done = bool(leaves) and math.isfinite(upper) and not any("children" in n and len(n["children"]) < 2
                                                                  for n in _walk(root))
        msgs = search.messages + [f"{explored} boxes explored, {len(leaves)} leaves"]
        out = Result(lower_bound=best.lower_bound, witness=best.witness, evaluations=evaluations, messages=msgs)
        if done:
            out.upper_bound = upper
            out.certificate = {"kind": "dg-boxes", "version": 1, "value": upper, "tree": _tree(root)}
        return out


def _walk(node):
    yield node
    for c in node.get("children", ()):
        yield from _walk(c)


def _tree(node):
    if "split" in node:
        return {"split": node["split"], "at": node["at"], "children": [_tree(c) for c in node["children"]]}
    return {"leaf": node["certificate"]}


@hookimpl
def vvbench_analyzers():
    return [MuBnB]
