"""``probcheck``: an independent, partial checker of ``"prob-boxes"`` certificates.

A ``"prob-boxes"`` certificate (:class:`vvbench.certificates.ProbBoxes`)
lists boxes of the parameter box classified good, bad or undecided; the
guaranteed interval of probabilistic mu-analysis (Thai, Roos & Biannic, ACC
2019) is ``[P(bad boxes), 1 - P(good boxes)]``.  From the problem alone this
checker verifies what the certificate can show:

1. its parameters and ranges are the problem's;
2. the boxes tile the box exactly: after merging coordinates that differ by
   rounding only (:data:`SNAP_RTOL` of the range, so that an image of a
   folded period meets its neighbour), the boxes must form a binary
   partition tree of the box (a guillotine partition, which is what a
   branch and bound of cuts and midpoint splits and its images under a
   period produce): each region is either exactly one box or cut by a
   coordinate that no box straddles, so no two boxes overlap and no point
   is left out;
3. the probabilities of the good and bad boxes, recomputed with
   :class:`vvbench.lft.Distribution` (uniform, the default marginals), give
   an interval contained in the claimed ``ProbabilityBounds``;
4. a few points of each decided box (the centre and seeded random points,
   at most :data:`MAX_POINTS` in all, the most probable boxes first),
   evaluated exactly on the LFR (stability, then the band norm of
   :func:`vvbench.numerics.hinf_norm_batch`), agree with its status: no
   violating point in a good box, no satisfying one in a bad box.

It cannot re-prove that every point of a good box satisfies the
requirement, nor that every point of a bad one violates it: the certificate
carries no per-box proof.  A certificate that passes is therefore
*checked partially* (the hook returns ``"partial"``), never certified.
"""

from __future__ import annotations

import math

import numpy as np

from vvbench import hookimpl
from vvbench.certificates import CertificateError, ProbBoxes
from vvbench.lft import Distribution

KIND = ProbBoxes.kind
#: Coordinates closer than this fraction of their parameter's range are one coordinate (rounding of
#: ``lo + m * period`` when images are listed; far below any split a branch and bound makes).
SNAP_RTOL = 1e-12
#: Absolute slack of the probability comparison: the rounding of a few thousand products and sums.
PROB_ATOL = 1e-9
#: Relative slack of a sampled value against the bound: the band norm's tolerance (1e-9) with margin.
VALUE_RTOL = 1e-7
#: Points evaluated per decided box (its centre first) and in all.
POINTS_PER_BOX, MAX_POINTS = 2, 64


class Rejected(Exception):
    pass


def _snap(values: np.ndarray, low: float, high: float) -> tuple[np.ndarray, np.ndarray]:
    """``(ranks, grid)``: each value's rank among the distinct coordinates after merging those
    closer than ``SNAP_RTOL * (high - low)``; the range's ends are coordinates of their own."""
    tol = SNAP_RTOL * (high - low)
    points = np.unique(np.concatenate([values.ravel(), [low, high]]))
    starts = np.concatenate([[True], np.diff(points) > tol])
    cluster = np.cumsum(starts) - 1
    grid = points[starts]
    for end in (low, high):  # a cluster holding a range end stands at that end
        grid[cluster[np.searchsorted(points, end)]] = end
    ranks = cluster[np.searchsorted(points, values)]
    return ranks, grid


def _cut(L, H, idx, j):
    """A coordinate along axis ``j`` that no box of ``idx`` straddles, splitting them in two, or None."""
    order = idx[np.argsort(L[idx, j], kind="stable")]
    reach = np.maximum.accumulate(H[order, j])
    ok = np.flatnonzero(L[order[1:], j] >= reach[:-1])
    if not ok.size:
        return None
    i = ok[0] + 1
    return L[order[i], j], order[:i], order[i:]


def tiles(L, H, rlo, rhi, names, grids) -> None:
    """Raise :class:`Rejected` unless the integer boxes ``[L[k], H[k]]`` form a binary partition
    tree of ``[rlo, rhi]`` (each region one box, or cut where no box straddles)."""
    stack = [(np.arange(len(L)), np.array(rlo), np.array(rhi))]

    def region(lo, hi):
        return "{" + ", ".join(f"{n}: [{g[a]:.9g}, {g[b]:.9g}]" for n, g, a, b in zip(names, grids, lo, hi)) + "}"

    while stack:
        idx, lo, hi = stack.pop()
        if not idx.size:
            raise Rejected(f"the boxes leave a gap: no box in {region(lo, hi)}")
        if idx.size == 1:
            k = idx[0]
            if not (np.array_equal(L[k], lo) and np.array_equal(H[k], hi)):
                raise Rejected(f"the boxes leave a gap: box {k} is alone in {region(lo, hi)} but does not fill it")
            continue
        for j in range(L.shape[1]):
            found = _cut(L, H, idx, j)
            if found is not None:
                c, left, right = found
                hl, lr = hi.copy(), lo.copy()
                hl[j], lr[j] = c, c
                stack += [(left, lo, hl), (right, lr, hi)]
                break
        else:
            raise Rejected(f"boxes {sorted(idx.tolist())[:4]}{'...' if idx.size > 4 else ''} overlap "
                           f"(or do not form a binary partition) in {region(lo, hi)}")


def _partition(cert: ProbBoxes, problem) -> None:
    params = tuple(problem.parameters)
    names = tuple(p.name for p in params)
    if cert.parameters != names:
        raise Rejected(f"parameters {list(cert.parameters)} are not the problem's {list(names)}")
    ranges = tuple((float(p.low), float(p.high)) for p in params)
    if cert.ranges != ranges:
        raise Rejected(f"ranges {[list(r) for r in cert.ranges]} are not the problem's {[list(r) for r in ranges]}")
    if not cert.boxes:
        raise Rejected("no boxes")
    lo = np.array([b.lo for b in cert.boxes], float).reshape(len(cert.boxes), len(params))
    hi = np.array([b.hi for b in cert.boxes], float).reshape(len(cert.boxes), len(params))
    L, H, grids = np.empty(lo.shape, int), np.empty(hi.shape, int), []
    for j, (a, b) in enumerate(ranges):
        out = np.flatnonzero((lo[:, j] < a - SNAP_RTOL * (b - a)) | (hi[:, j] > b + SNAP_RTOL * (b - a)))
        if out.size:
            k = out[0]
            raise Rejected(f"box {k} leaves the range of {names[j]} [{a:.9g}, {b:.9g}]: "
                           f"[{lo[k, j]:.9g}, {hi[k, j]:.9g}]")
        ranks, grid = _snap(np.stack([lo[:, j], hi[:, j]]), a, b)
        L[:, j], H[:, j] = ranks
        grids.append(grid)
        thin = np.flatnonzero(L[:, j] >= H[:, j])
        if thin.size:
            raise Rejected(f"box {thin[0]} is narrower than rounding along {names[j]}")
    tiles(L, H, np.zeros(len(params), int), np.array([len(g) - 1 for g in grids]), names, grids)


def _probabilities(cert: ProbBoxes, problem, claimed) -> str:
    if claimed is None:
        raise Rejected("the result claims no probability bounds")
    if claimed.distribution != "uniform":
        return f"probabilities not recomputed (the certificate does not name the distribution {claimed.distribution!r})"
    dist = Distribution(tuple(problem.parameters))
    bad = math.fsum(dist.box_probability(cert.box_ranges(b)) for b in cert.boxes if b.status == "bad")
    good = math.fsum(dist.box_probability(cert.box_ranges(b)) for b in cert.boxes if b.status == "good")
    lower, upper = bad, 1.0 - good
    if claimed.lower > lower + PROB_ATOL or claimed.upper < upper - PROB_ATOL:
        raise Rejected(f"claimed P(violation) in [{claimed.lower:.9g}, {claimed.upper:.9g}] but the boxes give "
                       f"[{lower:.9g}, {upper:.9g}] (bad, 1 - good), which it does not contain")
    return f"the boxes give P(violation) in [{lower:.6%}, {upper:.6%}]"


def _values(problem, X: np.ndarray) -> np.ndarray:
    """The requirement's exact value at physical points (rows): the band norm, ``inf`` where unstable."""
    from vvbench.numerics import hinf_norm_batch

    params = tuple(problem.parameters)
    d = np.stack([np.atleast_1d(p.normalize(X[:, j])) for j, p in enumerate(params)], axis=1) \
        if params else np.zeros((len(X), 0))
    A, B, C, D = problem.lft.statespace_batch(d)
    vals = np.full(len(X), np.inf)
    stable = np.linalg.eigvals(A).real.max(axis=1) < 0 if A.shape[1] else np.ones(len(X), bool)
    if stable.any():
        vals[stable] = hinf_norm_batch(A[stable], B[stable], C[stable], D[stable], band=problem.band)[0]
    return vals


def _sample(cert: ProbBoxes, problem, points_per_box: int, max_points: int, seed: int) -> str:
    if problem.norm != "hinf" or problem.band is None:
        return "no points evaluated (not an H-infinity problem on a band)"
    dist = Distribution(tuple(problem.parameters))
    decided = [(k, b) for k, b in enumerate(cert.boxes) if b.status != "undecided"]
    decided.sort(key=lambda kb: -dist.box_probability(cert.box_ranges(kb[1])))
    rng = np.random.default_rng(seed)
    rows, owners = [], []
    for k, b in decided[:max(0, max_points // max(points_per_box, 1))]:
        lo, hi = np.array(b.lo), np.array(b.hi)
        pts = [0.5 * (lo + hi)] + [lo + rng.random(len(lo)) * (hi - lo) for _ in range(points_per_box - 1)]
        rows += pts
        owners += [k] * len(pts)
    if not rows:
        return "no points evaluated" + ("" if decided else " (no decided box)")
    vals = _values(problem, np.array(rows, float))
    bound = problem.bound
    for x, k, v in zip(rows, owners, vals):
        status = cert.boxes[k].status
        if status == "good" and not v <= bound * (1 + VALUE_RTOL):
            raise Rejected(f"good box {k} holds a violating point: value {v:.9g} > bound {bound:.9g} at "
                           f"{dict(zip(cert.parameters, np.round(x, 9).tolist()))}")
        if status == "bad" and v < bound * (1 - VALUE_RTOL):
            raise Rejected(f"bad box {k} holds a satisfying point: value {v:.9g} < bound {bound:.9g} at "
                           f"{dict(zip(cert.parameters, np.round(x, 9).tolist()))}")
    return f"{len(rows)} points of {len(set(owners))} decided boxes agree with their status"


def check(problem, result, points_per_box: int = POINTS_PER_BOX, max_points: int = MAX_POINTS,
          seed: int = 0) -> tuple[bool | str, str]:
    """``("partial", why)`` if the ``"prob-boxes"`` certificate of ``result`` passes every check
    this module can make (module docstring), ``(False, why)`` otherwise.

    Parameters
    ----------
    problem : vvbench problem
        Its ``parameters``, ``lft``, ``band``, ``bound`` and ``norm`` are read.
    result : vvbench.Result
        ``certificate`` a :class:`~vvbench.certificates.ProbBoxes` or its JSON, ``probability``
        the claimed :class:`~vvbench.ProbabilityBounds`.
    points_per_box, max_points : int
        Points evaluated per decided box (its centre first) and in all; ``max_points=0`` skips them.
    seed : int
        Of the random points.
    """
    try:
        cert = result.certificate
        cert = cert if isinstance(cert, ProbBoxes) else ProbBoxes.from_json(cert)
        _partition(cert, problem)
        prob = _probabilities(cert, problem, result.probability)
        points = _sample(cert, problem, points_per_box, max_points, seed)
    except Rejected as exc:
        return False, str(exc)
    except CertificateError as exc:
        return False, f"malformed certificate: {exc}"
    counts = {s: sum(b.status == s for b in cert.boxes) for s in ("good", "bad", "undecided")}
    return "partial", (f"{len(cert.boxes)} boxes tile the box ({counts['good']} good, {counts['bad']} bad, "
                       f"{counts['undecided']} undecided); {prob}; {points}; the good and bad statuses are not "
                       f"re-proved (the certificate carries no per-box proof)")


@hookimpl
def vvbench_check_certificate(problem, result):
    cert = result.certificate
    kind = cert.get("kind") if isinstance(cert, dict) else getattr(cert, "kind", None)
    return check(problem, result) if kind == KIND else None
