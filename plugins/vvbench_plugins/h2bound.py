"""``h2-bound``: certified upper bound of the worst-case H2 norm over the box (Req3).

The bound is the frequency-domain one of :mod:`vvbench.mu.h2`: every input
column's worst-case gain bounded on ``[0, inf]`` by D-G pieces
(:func:`vvbench.mu.h2_cover`), integrated (Parseval).  Its conservatism is
that of a supremum taken frequency by frequency (Paganini, IEEE TAC 44(2),
1999): the envelope over the box of a mode whose frequency is uncertain is
wider than any one peak.  A branch and bound on the box reduces it: the box
with the largest bound is halved along the parameter whose envelope is the
widest there (sampled on the nominal frequency grid, the other parameters
at the box's centre), and both halves are covered; the bound of the set is
the largest of its leaves'.  It stops when the bound is within ``tol`` of
the lower bound, at ``max_boxes`` leaves, or at the deadline.

A half's pieces need not be computed from scratch: its parent's bound it as
well (a smaller box has a smaller envelope), so a half keeps them and covers
anew only the frequencies where its own sampled envelope falls clearly below
its parent's, or where a parent's piece stands out over the envelope
(:func:`_windows`), keeping on each such window the better of the two
(:func:`vvbench.mu.h2_cover`'s ``inherited``).  Halving w1 on the benchmark
(``req3/theta=0deg``), the halves cover anew 212 and 271 of the box's 1509
pieces.

With ``route="dissipation"`` each box is bounded instead by one storage
function with multipliers (:func:`vvbench.mu.h2_dissipation`: Feron, SIAM J.
Control Optim. 35(1), 1997), one SDP per box, which bounds the H2 norm
itself rather than the integral of a frequency-wise supremum: on a small box
it is close to the worst member, but on a large one it may be infeasible.
The branch and bound then halves the box of the largest bound, an infeasible
one first, along the widest parameter relative to the box (ties: the widest
envelope) while it has no bound and, once it has, along the parameter whose
range costs the bound most, to first order (the SDP's dual sensitivity,
:attr:`vvbench.mu.h2_lmi.DissipationResult.sensitivity`; on the member
``req3/theta=0deg`` it ranks JBzz first and mB, JByy last, as halving each
in turn does (it ranks w2, second by halving, fourth), where the widest
envelope picks w1 again and again);
``split_first`` names parameters along which the box is halved before, and
the two halves of a box are solved at once by two workers.  Its certificate
is ``"h2-dissipation"``, or ``"dg-boxes"`` with such leaves.

A problem with a folded form (:attr:`vvbench.Problem.folded`: Req3's full box, whose theta has
period pi) is bounded on it, theta on one period with 8 repetitions instead of 16 (``fold``); the
certificate is then ``"folded"``, its fold checked by the harness from the problem alone.

Lower bound: the worst-case search (:func:`vvbench.analysis.worst_case_search`)
on :data:`SEARCH_SHARE` of the budget, its witness re-evaluated by the harness.

Certificate: ``"h2-cover"`` for the box itself, ``"dg-boxes"`` with
``"h2-cover"`` leaves after splits, each split box's own pieces shared with
the leaves below it (``"shared"``); ``dgcheck`` re-verifies either from the
problem alone, every shared piece on its own box.  On a family (``req3/grid72``) the members are bounded one
after the other, each with its share of the time left.  With
``budget.workers > 1`` the input columns of each cover are shared among as
many forked workers (:func:`vvbench.analysis.run_in_workers`).
"""

from __future__ import annotations

import heapq
import math
import time

import numpy as np

from vvbench import Analyzer, Budget, Result, hookimpl
from vvbench.analysis import (Clock, check_choice, check_count, check_flag, check_number, family_result,
                              folded_result, run_in_workers, worst_case_search)
from vvbench.certificates import DGBoxes, H2Cover, piece_integral
from vvbench.lft import Box
from vvbench.mu import dissipation_applicable, h2_cover, h2_dissipation, strictly_proper_degree

#: Share of a problem's time given to the worst-case search before the covers.
SEARCH_SHARE = 0.1
#: Values per parameter and frequencies of the envelope that chooses the split.
SPLIT_SAMPLES, SPLIT_FREQUENCIES = 5, 240
#: Values of the split parameter, and random points of the other parameters (besides the box's
#: centre), of the envelopes that choose the frequencies a half of the box covers anew.
WINDOW_SAMPLES, WINDOW_POINTS = 32, 1
#: A piece is covered anew where the envelope over the half is below the box's by more than
#: ``WINDOW_RATIO x rel``, or where its level over the box's envelope is ``WINDOW_LOOSE`` times the
#: column's median ratio.  (On req3/theta=0deg, halving w1: 0.5 s for the windows and 9 s for the
#: cover, against 20 s from scratch, 0.2 % higher; marking pieces 1.03 times the median instead
#: covered twice as many for 0.1 %.)
WINDOW_RATIO, WINDOW_LOOSE = 3, 1.5


class H2Bound(Analyzer):
    """Worst-case H2 norm: certified upper bound (covers of every column on [0, inf], branch and
    bound on the box) and a verified lower bound.

    Parameters
    ----------
    rel : float
        Relative slack of each piece's level over its D-G bound
        (:data:`vvbench.mu.h2.REL`): smaller is tighter and takes more pieces.
    tol : float
        The branch and bound stops once the bound is within ``1 + tol`` of
        the lower bound.
    max_boxes : int
        Leaves of the branch and bound at most (1: the box alone).
    inherit : bool
        A half of a split box keeps its parent's pieces and covers anew only
        the frequencies where its sampled envelope falls below the parent's
        (:func:`_windows`); the certificate shares the parent's pieces with
        both halves (``"dg-boxes"`` ``"shared"`` pieces).  ``False``: every
        half is covered from scratch.
    route : {"cover", "dissipation"}
        How a box is bounded: covers of its columns (``rel``, ``inherit``), or
        one storage function with multipliers (:func:`vvbench.mu.h2_dissipation`).
    split_first : str or sequence of str
        ``route="dissipation"``: parameters (comma-separated) along which the
        box is halved before the branch and bound.
    fold : bool
        Bound the problem on one period of its periodic parameters instead
        (:attr:`vvbench.Problem.folded`, where the problem has that form: the
        full box's theta on ``[-pi/2, pi/2]``, 26 repetitions instead of 34),
        the certificate wrapped as ``"folded"``; ``False``: the box as given.
    """

    name = "h2-bound"
    description = ("worst-case H2 norm: D-G bounds of every input column on [0, inf] integrated (Parseval), "
                   "or one storage function with multipliers per box (route=dissipation), branch and bound "
                   "on the box; certified upper bound, worst-case search lower bound")

    def __init__(self, rel=0.01, tol=0.02, max_boxes=16, inherit=True, route="cover", split_first="", fold=True):
        self.rel, self.tol, self.max_boxes, self.inherit = rel, tol, max_boxes, inherit
        self.route, self.split_first, self.fold = route, split_first, fold
        check_number("rel", rel, low=0.0, high=1.0, low_open=True, high_open=True)
        check_number("tol", tol, low=0.0, note=" (the branch and bound stops within 1 + tol of the lower bound)")
        check_count("max_boxes", max_boxes, 1)
        check_flag("inherit", inherit)
        check_flag("fold", fold)
        check_choice("route", route, ROUTES)
        if not (isinstance(split_first, str) or (isinstance(split_first, (list, tuple))
                                                  and all(isinstance(n, str) for n in split_first))):
            raise ValueError(f"split_first must be parameter names (comma-separated, or a list), got {split_first!r}")

    def supports(self, problem) -> bool:
        return problem.norm == "h2"

    def check(self, problem) -> None:
        """``split_first`` names parameters of ``problem``, and only with ``route="dissipation"``."""
        first = _names(self.split_first)
        unknown = sorted(set(first) - {q.name for q in problem.parameters})
        if unknown:
            raise ValueError(f"split_first names {unknown}, not parameters of {problem.id} "
                             f"({', '.join(q.name for q in problem.parameters)})")
        if first and self.route != "dissipation":
            raise ValueError("split_first is a setting of route=dissipation")

    def run(self, problem, budget) -> Result:
        self.check(problem)
        first = _names(self.split_first)
        strictly_proper_degree(problem.lft)  # a clear message before any search
        if self.route == "dissipation":
            why = dissipation_applicable(problem.lft)
            if why:
                raise ValueError(f"route=dissipation cannot bound {problem.id}: {why}")
        clock = Clock(budget)
        targets = list(problem.members) if problem.is_family else [problem]
        results, solves = {}, 0
        for i, t in enumerate(targets):
            left = clock.deadline - time.monotonic()
            cap = None if budget.max_evaluations is None else (budget.max_evaluations - solves) // (len(targets) - i)
            if left <= 0 or (cap is not None and cap < 1):
                break
            res, s = self._bound(t, time.monotonic() + left / (len(targets) - i), budget.seed, budget.workers, cap)
            results[t.id], solves = res, solves + s
        if not problem.is_family:
            return results.get(problem.id) or Result(messages=["no time or evaluations left for a bound"])
        done = sum(r.upper_bound is not None for r in results.values())
        return family_result(problem, results, [f"{done} of {len(targets)} members certified, {solves} D-G solves"])

    def _bound(self, problem, deadline, seed, workers=1, cap=None) -> tuple[Result, int]:
        """The result of one problem by ``deadline`` and within ``cap`` D-G solves (and search
        evaluations), and its D-G solves."""
        folded = getattr(problem, "folded", None) if self.fold else None
        if folded is not None:
            res, solves = self._bound(folded, deadline, seed, workers, cap)
            return folded_result(problem, folded, res), solves
        share = SEARCH_SHARE * (deadline - time.monotonic())
        search = worst_case_search(problem, Budget(time_limit_s=max(share, 1.0), seed=seed,
                                                   max_evaluations=None if cap is None else max(1, cap // 10)))
        cap = None if cap is None else max(0, cap - search.evaluations)
        lower = search.lower_bound
        estimate = max(lower or 0.0, float(problem.h2norm()))
        if not (estimate > 0 and math.isfinite(estimate)):
            search.messages.append(f"no bound: the nominal H2 norm is {estimate!r}")
            return search, 0
        if self.route == "dissipation":
            return self._dissipation(problem, search, deadline, workers, cap)
        root = Box.from_parameters(problem.parameters)
        cover = _cover(problem.lft, estimate, self.rel, deadline, workers, cap)
        solves = cover["solves"]
        msgs = list(search.messages)
        if cover["message"]:
            msgs.append(f"no certified bound: {cover['message']}; {solves} D-G solves")
            return Result(lower_bound=lower, witness=search.witness, evaluations=search.evaluations + solves,
                          messages=msgs), solves
        root.data.update(upper=cover["value"], certificate=cover["certificate"], effective=cover["effective"])
        heap = [(-cover["value"], 0, root)]
        count, why = 1, ""
        while heap:
            ub, _, worst = heap[0]
            # (halves that keep their parents' pieces stay complete past the deadline or the cap)
            why = self._stop(-ub, lower, len(heap), deadline, cap, solves, 1, "D-G solves")
            if why:
                break
            name = _split_parameter(problem, worst)
            ranges = worst.ranges()
            lo, hi = ranges[name]
            parts, halves = [], ((lo, 0.5 * (lo + hi)), (0.5 * (lo + hi), hi))
            inherited = worst.data["effective"] if self.inherit else None
            windows = (_windows(problem, ranges, name, halves, inherited, self.rel, seed) if self.inherit
                       else [None, None])
            for r, win in zip(halves, windows):
                c = _cover(problem.lft.restrict(dict(ranges, **{name: r})), estimate, self.rel, deadline, workers,
                           None if cap is None else cap - solves, inherited, win)
                solves += c["solves"]
                if c["message"]:
                    why = f"a half of the worst box along {name} was not covered ({c['message']})"
                    break
                parts.append(c)
            if len(parts) < 2:
                break
            heapq.heappop(heap)
            if self.inherit:  # the box's pieces now serve both halves
                worst.data["shared"] = worst.data["certificate"]
            for child, c in zip(worst.halve(name, 0.5 * (lo + hi)), parts):
                child.data.update(upper=c["value"], certificate=c["certificate"], effective=c["effective"])
                count += 1
                heapq.heappush(heap, (-c["value"], count, child))
        upper = max(-u for u, _, _ in heap)
        leaves = list(root.leaves())
        cert = (root.data["certificate"] if len(leaves) == 1
                else DGBoxes.from_split_tree(upper, root).to_json())
        nodes = [n for n in _nodes(root) if "shared" in n.data or not n.children]
        msgs.append(f"{len(leaves)} boxes ({why or 'deadline'}), {solves} D-G solves, "
                    f"{sum(len(col) for n in nodes for col in n.data['certificate']['columns'])} pieces")
        return Result(lower_bound=lower, upper_bound=upper, witness=search.witness, certificate=cert,
                      evaluations=search.evaluations + solves, messages=msgs), solves

    def _stop(self, upper, lower, boxes, deadline, cap, solves, step, unit) -> str:
        """Why a branch and bound at ``upper`` over ``boxes`` leaves stops before its next split
        (which takes ``step`` solves of ``cap``), or ``""`` if it goes on."""
        if lower is not None and upper <= (1 + self.tol) * lower:
            return f"within {self.tol:.3g} of the lower bound"
        if time.monotonic() > deadline:
            return "deadline"
        if cap is not None and solves + step > cap:
            return f"{solves} {unit}"
        if boxes >= self.max_boxes:
            return f"{self.max_boxes} boxes"
        return ""

    def _dissipation(self, problem, search, deadline, workers, cap) -> tuple[Result, int]:
        """The branch and bound of ``route="dissipation"`` (the module's docstring): its result and
        its SDP solves.  A box is split only once both halves are solved (a half the deadline cut
        short leaves its parent whole)."""
        lower, msgs = search.lower_bound, list(search.messages)
        root = Box.from_parameters(problem.parameters)
        full = root.widths
        for name in _names(self.split_first):
            for leaf in list(root.leaves()):
                leaf.halve(name)
        start = list(root.leaves())
        got = _storage_bounds(problem.lft, [b.ranges() for b in start], deadline, workers)
        solves, heap = len(start), []
        for count, (b, (value, cert, status, sens)) in enumerate(zip(start, got)):
            b.data.update(upper=value, certificate=cert, status=status, sensitivity=sens)
            heap.append((-value, count, b))
        heapq.heapify(heap)
        count, why = len(heap), ""
        while True:
            ub, _, worst = heap[0]
            why = self._stop(-ub, lower, len(heap), deadline, cap, solves, 2, "SDP solves")
            if why:
                break
            if math.isfinite(-ub):
                name = _most_sensitive(worst.data["sensitivity"]) or _split_parameter(problem, worst)
            else:  # no bound yet: the widest relative to the box, ties by the envelope
                rel = np.round(worst.widths / np.where(full > 0, full, 1.0), 9)
                widest = [worst.names[i] for i in np.flatnonzero(rel == rel.max())]
                name = widest[0] if len(widest) == 1 else _split_parameter(problem, worst, widest)
            j = worst.index(name)
            mid = 0.5 * (worst.lo[j] + worst.hi[j])
            ranges = worst.ranges()
            halves = [dict(ranges, **{name: (ranges[name][0], mid)}), dict(ranges, **{name: (mid, ranges[name][1])})]
            got = _storage_bounds(problem.lft, halves, deadline, workers)
            solves += 2
            if time.monotonic() > deadline and any(not math.isfinite(v) for v, *_ in got):
                why = "deadline"
                break
            heapq.heappop(heap)
            for child, (value, cert, status, sens) in zip(worst.halve(name, mid), got):
                child.data.update(upper=value, certificate=cert, status=status, sensitivity=sens)
                count += 1
                heapq.heappush(heap, (-value, count, child))
        upper = max(-u for u, _, _ in heap)
        n_leaves = len(heap)
        if not math.isfinite(upper):
            open_ = [b for _, _, b in heap if not math.isfinite(b.data["upper"])]
            statuses = sorted({b.data["status"] for b in open_})
            msgs.append(f"no certified bound: {len(open_)} of {n_leaves} boxes without one ({why}; "
                        f"{', '.join(statuses)}), {solves} SDP solves")
            return Result(lower_bound=lower, witness=search.witness, evaluations=search.evaluations + solves,
                          messages=msgs), solves
        cert = root.data["certificate"] if n_leaves == 1 else DGBoxes.from_split_tree(upper, root).to_json()
        msgs.append(f"{n_leaves} boxes ({why}), {solves} SDP solves (storage with multipliers)")
        return Result(lower_bound=lower, upper_bound=upper, witness=search.witness, certificate=cert,
                      evaluations=search.evaluations + solves, messages=msgs), solves


#: How ``h2-bound`` bounds a box.
ROUTES = ("cover", "dissipation")


def _names(x) -> list[str]:
    if isinstance(x, str):
        return [n.strip() for n in x.split(",") if n.strip()]
    return [str(n) for n in x]


def _storage_bounds(lfr, boxes, deadline, workers) -> list[tuple]:
    """``(value, certificate JSON or None, status, sensitivity)`` of :func:`vvbench.mu.h2_dissipation` on each
    box (``ranges``), ``workers`` at a time in forked workers, each solve on one thread (a lone box
    gets every thread)."""
    out = []
    k = max(1, int(workers))
    for i in range(0, len(boxes), k):
        part = boxes[i:i + k]
        threads = k if len(part) == 1 else 1
        left = deadline - time.monotonic()
        if left <= 0:
            out += [(math.inf, None, "deadline", {})] * (len(boxes) - i)
            break
        tasks = [(lfr, r, threads, left) for r in part]
        for outcome in run_in_workers(_storage_bound, tasks, left + 5):
            if outcome.kind == "ok":
                out.append(tuple(outcome.value))
            else:
                out.append((math.inf, None, f"{outcome.kind}: {outcome.message[:200]}", {}))
    return out


def _storage_bound(lfr, ranges, threads, time_limit):
    """A worker's :func:`vvbench.mu.h2_dissipation` on the sub-box ``ranges``, as JSON."""
    got = h2_dissipation(lfr.restrict(ranges), threads=threads, time_limit=time_limit)
    return [got.value, None if got.certificate is None else got.certificate.to_json(), got.status, got.sensitivity]


def _most_sensitive(sensitivity) -> str | None:
    """The parameter whose range costs the storage bound most (its largest first-order fall when
    shrunk, :attr:`vvbench.mu.h2_lmi.DissipationResult.sensitivity`), or None if none is known."""
    live = {n: g for n, g in (sensitivity or {}).items() if g > 0}
    return max(live, key=live.get) if live else None


def _cover(lfr, estimate, rel, deadline, workers, max_solves=None, inherited=None, windows=None) -> dict:
    """The ``"h2-cover"`` of ``lfr`` as ``{"value", "certificate", "effective", "solves", "message"}``
    (a message where it is incomplete), its columns shared among ``workers`` processes
    (:func:`vvbench.analysis.run_in_workers`; the columns take about as long each), each with its
    share of ``max_solves`` D-G solves.  With ``inherited`` (a parent box's ``effective`` pieces per
    column) only the ``windows`` are covered anew (:func:`vvbench.mu.h2_cover`): the certificate
    holds the new pieces, ``effective`` all those that bound each column, ``value`` their bound."""
    n_in = lfr.shape[1]
    k = max(1, min(int(workers), n_in))
    cap = None if max_solves is None else max(0, int(max_solves)) // k
    tasks = [(lfr, estimate, rel, deadline, list(range(i, n_in, k)), cap, inherited, windows) for i in range(k)]
    # the workers stop by the deadline themselves; one that has not 5 s later is killed (its columns
    # count as not covered), so the run keeps the margin its Clock leaves before the time limit
    outcomes = run_in_workers(_cover_columns, tasks, max(1.0, deadline - time.monotonic() + 5))
    columns, effective, solves, why = [None] * n_in, [None] * n_in, 0, []
    for task, outcome in zip(tasks, outcomes):
        if outcome.kind != "ok":
            why.append(f"worker of columns {[j + 1 for j in task[4]]}: {outcome.kind} {outcome.message[:300]}")
            continue
        got = outcome.value
        solves += got["solves"]
        if got["message"]:
            why.append(got["message"])
        for j, col, eff in zip(task[4], got["certificate"]["columns"], got["effective"]):
            columns[j], effective[j] = col, eff
    if why or any(c is None for c in columns):
        return {"value": math.inf, "certificate": None, "effective": None, "solves": solves,
                "message": "; ".join(why) or "incomplete"}
    # rounded up: a checker sums the pieces in another order (and takes the least where they overlap)
    value = math.sqrt(sum(piece_integral(*p) for col in effective for p in col) / math.pi) * (1 + 1e-10)
    cert = dict(outcomes[0].value["certificate"], n_in=n_in, columns=columns, value=value)
    return {"value": value, "certificate": cert, "effective": effective, "solves": solves, "message": ""}


def _cover_columns(lfr, estimate, rel, deadline, columns, max_solves=None, inherited=None, windows=None) -> dict:
    """A worker's part of :func:`_cover`: the pieces of ``columns``, as JSON."""
    n_out = lfr.shape[0]
    got = h2_cover(lfr, estimate, rel, deadline=deadline, max_solves=max_solves, columns=columns,
                   inherited=inherited, windows=windows)
    part = H2Cover.from_pieces(0.0, [c.pieces for c in got.columns], lfr.structure, n_out, len(got.columns))
    return {"certificate": part.to_json(), "effective": [c.effective() for c in got.columns],
            "solves": got.solves, "message": got.message}


def _windows(problem, ranges, name, parts, effective, rel, seed) -> list[dict]:
    """For each of ``parts`` (ranges of ``name``), per column, the runs of the parent's ``effective``
    pieces worth covering anew on the part of the box ``ranges`` where ``name`` lies in the part,
    from one sampled response: where the gain's envelope over the part is
    below the box's by more than ``WINDOW_RATIO x rel``, which the parent's pieces cannot follow,
    and where a piece's level stands out over the box's envelope (:data:`WINDOW_LOOSE`).

    The envelopes are sampled along ``name`` (:data:`WINDOW_SAMPLES` values across the box), the
    other parameters at the box's centre and at :data:`WINDOW_POINTS` random points of it, at the
    middle of each finite piece; each run is widened by a piece on either side, as the modes move
    with the other parameters too.
    """
    rng = np.random.default_rng(seed)
    centre = {n: 0.5 * (a + b) for n, (a, b) in ranges.items()}
    others = [centre] + [{n: rng.uniform(a, b) for n, (a, b) in ranges.items()} for _ in range(WINDOW_POINTS)]
    lo, hi = ranges[name]
    xs = np.linspace(lo, hi, WINDOW_SAMPLES)
    pts = [dict(o, **{name: x}) for o in others for x in xs]
    mids = [np.array([0.5 * (p[0] + p[1]) for p in pieces if math.isfinite(p[1])]) for pieces in effective]
    grid = np.unique(np.concatenate(mids))
    # modal evaluation, its guard relaxed: the eigenvectors' condition numbers are about 4e3 on the
    # benchmark (the default guard falls back to a solve per frequency, 7 times slower), and these
    # values only choose the windows (measured: 3e-13 from the solves' relative to their peak)
    H = np.linalg.norm(problem.lft.freqresp(pts, grid, method="eig", max_cond=1e8), axis=-2)
    return [_part_windows(H, grid, mids, effective, (xs >= a) & (xs <= b), len(others), rel) for a, b in parts]


def _part_windows(H, grid, mids, effective, inside, n_others, rel) -> dict:
    """:func:`_windows` of one part, the samples of the split parameter in it marked ``inside``."""
    out = {}
    for j, pieces in enumerate(effective):
        finite = [i for i, p in enumerate(pieces) if math.isfinite(p[1])]
        w = mids[j]
        g = H[:, np.searchsorted(grid, w), j].reshape(n_others, inside.size, len(w))
        ratio = (g.max(axis=1) / np.maximum(g[:, inside].max(axis=1), 1e-300)).max(axis=0)
        # and where the parent's own level stands out over its sampled envelope (the pieces of a
        # walk that recovers from a failed step carry the slack of the ladder's last rungs)
        loose = np.array([pieces[i][2] * w[k] ** -pieces[i][3] for k, i in enumerate(finite)]) \
            / np.maximum(g.max(axis=(0, 1)), 1e-300)
        marked = set()
        for k in np.flatnonzero((ratio > 1 + WINDOW_RATIO * rel) | (loose > WINDOW_LOOSE * np.median(loose))):
            marked.update(range(max(0, k - 1), min(len(finite), k + 2)))
        runs = []
        for k in sorted(marked):
            i = finite[k]
            if runs and runs[-1][1] == pieces[i][0]:
                runs[-1][1] = pieces[i][1]
            else:
                runs.append([pieces[i][0], pieces[i][1]])
        if runs:
            out[j] = [tuple(r) for r in runs]
    return out


def _nodes(node):
    yield node
    for c in node.children:
        yield from _nodes(c)


def _split_parameter(problem, box, among=None) -> str:
    """The parameter (of ``among``, default all) whose values, the others at the box's centre, have
    the widest H2 envelope: ``int max_k ||G(jw, p_k)||_F^2`` over the integral of the worst
    sample, on a log grid."""
    full = box.ranges()
    ranges = full if among is None else {n: full[n] for n in among}
    centre = {n: 0.5 * (a + b) for n, (a, b) in full.items()}
    A = problem.lft.interconnection()[0]
    top = float(np.abs(np.linalg.eigvals(A)).max()) if A.size else 1.0
    w = np.geomspace(1e-4 * top, 10 * top, SPLIT_FREQUENCIES)
    best, name = -1.0, next(iter(ranges))
    for n, (a, b) in ranges.items():
        if not b > a:
            continue
        pts = [dict(centre, **{n: x}) for x in np.linspace(a, b, SPLIT_SAMPLES)]
        f = (np.abs(problem.freqresp(pts, w)) ** 2).sum(axis=(2, 3))  # (samples, frequencies)
        gap = np.trapezoid(f.max(axis=0), w) / max(np.trapezoid(f, w, axis=1).max(), 1e-300)
        if gap > best:
            best, name = gap, n
    return name


@hookimpl
def vvbench_analyzers():
    return [H2Bound]
