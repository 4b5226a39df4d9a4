"""``mu-grid``: bounds of the worst-case gain per value of theta (the paper's gridded mu analysis).

For each member of a theta grid (``req1/grid72``, ``req2/grid72``, or one
member such as ``req2/theta=-15deg``), with the other seven parameters
uncertain:

- lower bound: the worst-case search of :mod:`vvbench_plugins.wcsearch`
  (screening shared by the members, then local searches), raised by the mu
  lower bound (:func:`vvbench.mu.worst_case_gain_lower_bound`) at the
  frequencies where the D-G bound exceeds it; every one has a witness;
- upper bound: D-G scalings covering the whole band without gaps
  (:func:`vvbench.mu.cover_band`), certified on each interval, the
  scalings of the previous member tried first.

With ``budget.workers > 1`` the members are cut into that many contiguous
runs, each covered in a forked worker process (the harness's isolation:
a worker that fails costs its members' upper bounds, never the run).

The family's bounds are the largest over the members (its upper bound only
when every member is covered).  docs/benchmark.md, sections 7 and 8; the
paper's tools (wcgain, SMAC) do the same on a frequency grid.
"""

from __future__ import annotations

import time

from vvbench import Analyzer, Result, hookimpl
from vvbench.analysis import DEFAULT_TOL, certify, check_number, run_in_workers, search_first, solves_left
from vvbench.mu import DGProblem

#: Share of the time budget given to the worst-case search before the certificates.
SEARCH_SHARE = 0.25


class MuGrid(Analyzer):
    """Per-member lower and certified upper bounds of the worst-case gain on a theta grid.

    Parameters
    ----------
    tol : float
        Relative slack of each member's certified level over its lower
        bound: wider means fewer D-G solves.
    """

    name = "mu-grid"
    description = ("gridded mu: per theta, worst-case search + mu lower bound (witness) and D-G "
                   "scalings covering the band without gaps (certified upper bound)")

    def __init__(self, tol=DEFAULT_TOL):
        self.tol = tol
        check_number("tol", tol, low=0.0, note=" (the slack of the certified level over the lower bound)")

    def supports(self, problem) -> bool:
        return problem.norm == "hinf" and (problem.is_family or "theta" in problem.fixed)

    def run(self, problem, budget) -> Result:
        deadline, search = search_first(problem, budget, SEARCH_SHARE)
        members = problem.members or (problem,)
        lower = search.members if problem.is_family else {problem.id: search}
        # Contiguous runs of members, one per worker: the scalings of a member are the
        # hints of the next, so a run keeps its neighbours together.
        k = max(1, min(budget.workers, len(members)))
        chunks = [members[i * len(members) // k:(i + 1) * len(members) // k] for i in range(k)]
        # what the search left of max_evaluations, shared by the members
        left = solves_left(budget, search.evaluations)
        caps = [None if left is None else left * len(c) // len(members) for c in chunks]
        outcomes = run_in_workers(_cover_json, [(self, chunk, lower, deadline, budget.seed, cap)
                                                for chunk, cap in zip(chunks, caps)],
                                  deadline - time.monotonic() + 30)
        results, covered, msgs = {}, 0, []
        for chunk, outcome in zip(chunks, outcomes):
            if outcome.kind != "ok":  # that worker's members keep the search's lower bounds
                msgs.append(f"worker for {chunk[0].id} .. {chunk[-1].id}: {outcome.kind} {outcome.message[:300]}")
                for m in chunk:
                    if lower.get(m.id) is not None and lower[m.id].lower_bound is not None:
                        results[m.id] = lower[m.id]
                continue
            results.update({key: Result.from_dict(d) for key, d in outcome.value["results"].items()})
            covered += outcome.value["covered"]
        msgs = search.messages + [f"upper bounds certified on {covered} of {len(members)} members"
                                  + (f" ({k} workers)" if k > 1 else "")] + msgs
        if not problem.is_family:
            r = results.get(problem.id, Result())
            return Result(lower_bound=r.lower_bound, witness=r.witness, upper_bound=r.upper_bound,
                          certificate=r.certificate, evaluations=r.evaluations,
                          messages=msgs + r.messages)
        lbs = {k: r for k, r in results.items() if r.lower_bound is not None}
        out = Result(members=results, evaluations=sum(r.evaluations for r in results.values()),
                     messages=msgs + [m for r in results.values() for m in r.messages])
        if lbs:
            k = max(lbs, key=lambda k: lbs[k].lower_bound)
            out.lower_bound, out.witness = lbs[k].lower_bound, dict(lbs[k].witness, member=k)
        if covered == len(members):
            out.upper_bound = max(r.upper_bound for r in results.values())
        return out

    def _cover(self, members, lower, deadline, seed, cap=None):
        """Bounds of ``members`` in order, each cover starting from the previous one's scalings;
        ``cap``: D-G solves the covers may make in all (None: the deadline alone)."""
        results, hints, covered, solves = {}, [], 0, 0
        dg = DGProblem(members[0].structure, *members[0].shape)  # one compiled SDP for every member
        for m in members:
            if time.monotonic() > deadline or (cap is not None and solves >= cap):
                # past it, keep the search's lower bounds of the rest
                if lower.get(m.id) is not None and lower[m.id].lower_bound is not None:
                    results[m.id] = lower[m.id]
                continue
            res, cover = certify(m, lower.get(m.id, Result()), deadline, self.tol, dg, hints, seed=seed,
                                 max_solves=None if cap is None else cap - solves)
            solves += cover.solves + cover.reused
            hints = [iv.certificate for iv in cover.intervals]
            covered += cover.complete
            if res.lower_bound is not None or res.upper_bound is not None:
                results[m.id] = res
        return results, covered


def _cover_json(analyzer, members, lower, deadline, seed, cap):
    """:meth:`MuGrid._cover` in a worker process (forked: it inherits the members built), as JSON."""
    results, covered = analyzer._cover(members, lower, deadline, seed, cap)
    return {"results": {k: r.to_dict() for k, r in results.items()}, "covered": covered}


@hookimpl
def vvbench_analyzers():
    return [MuGrid]
