"""``probcheck``: an independent checker of ``"prob-boxes"`` certificates.

A ``"prob-boxes"`` certificate (:class:`vvbench.certificates.ProbBoxes`)
lists boxes of the parameter box classified good, bad or undecided; the
guaranteed interval of probabilistic mu-analysis (Thai, Roos & Biannic, ACC
2019) is ``[P(bad boxes), 1 - P(good boxes)]``.  From the problem alone,
knowing nothing of the analyzer that wrote it, this checker verifies:

1. its parameters and ranges are the problem's (and, from version 2, its bound
   and band);
2. the boxes tile the box exactly: after merging coordinates that differ by
   rounding only (:data:`SNAP_RTOL` of the range, so that an image of a
   folded period meets its neighbour), the boxes must form a binary
   partition tree of the box (a guillotine partition, which is what a
   branch and bound of cuts and midpoint splits and its images under a
   period produce): each region is either exactly one box or cut by a
   coordinate that no box straddles, so no two boxes overlap and no point
   is left out;
3. the probabilities of the good and bad boxes, recomputed with
   :class:`vvbench.lft.Distribution` from the distribution the certificate
   states (from version 2; the row's stated distribution must be the same), give
   exactly the claimed ``ProbabilityBounds`` (to :data:`PROB_ATOL`);
4. (from version 2) every decided box lies in the box of each proof it names,
   or in that box shifted by whole periods of a parameter whose period the
   problem declares (:attr:`vvbench.Parameter.period`), and the proofs are
   re-verified on the LFR restricted to their box
   (:meth:`vvbench.LFR.restrict`), their D-G records re-tested by
   :func:`vvbench.mu.check_band_cover`:

   - a *band* proof covers its band (the requirement's, or a part of it)
     at values at most the bound: ``||F(jw)|| <= bound`` at every point of
     the box and frequency of that band; a good box's band proofs (one, or,
     version 3, several, each on a box that contains it) must together
     cover the requirement's band;
   - a *stability* proof covers ``[0, inf]`` with mu records of the
     uncertainty loop ``M11`` below 1, and the centre of its box is stable
     (computed here): every point of the box is stable (zero exclusion;
     Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, thm. 11.8);
   - a *bad* proof bounds the inverse ``F(jw0)^-1`` (:meth:`vvbench.LFR.inv`)
     at one frequency ``w0`` of the band by ``g`` with ``g * bound < 1``:
     ``sigma_min(F(jw0)) > bound`` at every point, a violation everywhere
     (unstable points violate the requirement too);
   - a *direction* proof (a MIMO violation) bounds, with its vectors ``u``
     and ``v``, the inverse of the scalar ``u^H F(jw0) v``, built here as a
     constant LFR from ``M(jw0)`` (Zhou, Doyle & Glover, 1996, sec. 10.2),
     by ``g`` with ``g |u| |v| bound < 1``: ``sigma_max(F(jw0)) >= |u^H F
     v| / (|u| |v|) > bound`` at every point;
   - a *column* proof (a MIMO violation, in the certificates prob-mu makes
     now) holds, with its vector ``v``, D-G multipliers whose S-procedure
     matrix, rebuilt here from ``M(jw0)``, is positive definite beyond a
     rounding allowance: ``sigma_max(F(jw0)) >= ||F v|| / |v| > bound`` at
     every point (:func:`_column`).

   So a good box needs a band and a stability proof, a bad box a bad
   proof.  Every bad proof is re-verified; of the good boxes' proofs, all
   with ``full=True`` (``--full-check``), else all up to
   :data:`GOOD_PROOFS_CHECKED` and beyond that a seeded random sample of
   that many (the answer is then ``"partial"``, and says so);
5. a few points of each decided box (the centre and seeded random points,
   at most :data:`MAX_POINTS` in all, the most probable boxes first),
   evaluated exactly on the LFR (stability, then the band norm of
   :func:`vvbench.numerics.hinf_norm_batch`), agree with its status.

A version-1 certificate carries no per-box proofs: one that passes 1 to 3
and 5 is *checked partially* (``"partial"``), never certified.
"""

from __future__ import annotations

import math

import numpy as np

from vvbench import hookimpl
from vvbench.certificates import ProbBoxes
from vvbench.lft import Distribution
from vvbench.mu import CertificateRejected, answered, check_band_cover, check_record_at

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
#: Proofs of good boxes re-verified without ``full``: all of them up to this many, else a seeded
#: sample of this many.  Measured on Req2 loop 2's run of 300 s (two workers): all its 2847 proofs
#: (998 of good boxes, most of one interval) in 13.6 s, so a run of that length is checked whole.
GOOD_PROOFS_CHECKED = 4000

Rejected = CertificateRejected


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


def _distribution(cert: ProbBoxes, problem, claimed):
    """The distribution the probabilities are recomputed with, or ``(None, why not)``."""
    params = tuple(problem.parameters)
    if cert.distribution is None:  # version 1: uniform is the only one it can mean
        if claimed.distribution != "uniform":
            return None, f"the certificate does not name the distribution {claimed.distribution!r}"
        return Distribution(params), ""
    try:
        dist = Distribution(params, cert.distribution)
    except ValueError as exc:
        return None, f"its distribution cannot be rebuilt ({exc})"
    if claimed.distribution != dist.label:
        raise Rejected(f"the row states the distribution {claimed.distribution!r}, the certificate "
                       f"{dist.label!r}")
    return dist, ""


def _probabilities(cert: ProbBoxes, problem, claimed) -> tuple[str, bool]:
    """``(message, recomputed)``."""
    if claimed is None:
        raise Rejected("the result claims no probability bounds")
    dist, why = _distribution(cert, problem, claimed)
    if dist is None:
        return f"probabilities not recomputed ({why})", False
    bad = math.fsum(dist.box_probability(cert.box_ranges(b)) for b in cert.boxes if b.status == "bad")
    good = math.fsum(dist.box_probability(cert.box_ranges(b)) for b in cert.boxes if b.status == "good")
    lower, upper = bad, min(1.0, max(bad, 1.0 - good))
    if abs(claimed.lower - lower) > PROB_ATOL or abs(claimed.upper - upper) > PROB_ATOL:
        raise Rejected(f"claimed P(violation) in [{claimed.lower:.9g}, {claimed.upper:.9g}] but the boxes give "
                       f"[{lower:.9g}, {upper:.9g}] (bad, 1 - good) with {dist.label}")
    return f"the boxes give P(violation) in [{lower:.6%}, {upper:.6%}] ({dist.label})", True


# ----------------------------------------------------------------- the proofs ----

def _inside(proof, box, periods) -> bool:
    """Whether ``box`` lies in ``proof``'s box, or in it shifted by whole periods (rounding of
    ``lo + m * period`` allowed: :data:`SNAP_RTOL` of the proof box's widest end)."""
    for a, b, lo, hi, period in zip(proof.lo, proof.hi, box.lo, box.hi, periods):
        tol = SNAP_RTOL * max(abs(a), abs(b), b - a)
        shifts = [0.0]
        if period:
            m = round((lo - a) / period)
            shifts = [k * period for k in (m - 1, m, m + 1)]
        if not any(lo - d >= a - tol and hi - d <= b + tol for d in shifts):
            return False
    return True


def _stable_at_centre(problem, proof) -> bool:
    centre = 0.5 * (np.array(proof.lo, float) + np.array(proof.hi, float))
    return bool(_statespaces(problem, centre[None, :])[1][0])


def _same_channels(cert, structure, shape, what):
    if cert.structure != structure:
        raise Rejected(f"{what}: its structure is not that of the restricted LFR")
    if (cert.n_out, cert.n_in) != tuple(shape):
        raise Rejected(f"{what}: channels {(cert.n_out, cert.n_in)}, expected {tuple(shape)}")


def _single_frequency(cert, band, what) -> float:
    """The frequency of a proof's one record at a single frequency, which must lie in ``band``."""
    if len(cert.intervals) != 1 or cert.intervals[0].lo != cert.intervals[0].hi or cert.intervals[0].frequency:
        raise Rejected(f"{what}: expected one record at a single frequency")
    w0, (lo, hi) = cert.intervals[0].lo, band
    if not lo <= w0 <= hi:
        raise Rejected(f"{what}: its frequency {w0:.9g} rad/s is outside the band [{lo:.6g}, {hi:.6g}]")
    return w0


def verify_proof(problem, proof, what="proof") -> None:
    """Re-verify one proof on ``problem.lft`` restricted to its box (module docstring, item 4).

    Raises
    ------
    CertificateRejected
        With one line naming the proof and what fails.
    """
    names = [p.name for p in problem.parameters]
    sub = problem.lft.restrict({n: (a, b) for n, a, b in zip(names, proof.lo, proof.hi)})
    cert, bound = proof.certificate, problem.bound
    if proof.kind == "band":
        _same_channels(cert, sub.structure, sub.shape, what)
        (lo, hi), (a, b) = problem.band, cert.band
        if not lo <= a < b <= hi:
            raise Rejected(f"{what}: its band [{a:.9g}, {b:.9g}] rad/s is not a part of the requirement's "
                           f"[{lo:.9g}, {hi:.9g}]")
        value = check_band_cover(sub.interconnection(), sub.structure, sub.shape, cert.intervals, cert.band, what)
        if not value <= bound:
            raise Rejected(f"{what}: the band cover certifies {value:.12g}, above the bound {bound:.12g}")
    elif proof.kind == "stability":
        _same_channels(cert, sub.structure, (0, 0), what)
        r, c, (A, B, C, D) = sub.structure.rows, sub.structure.cols, sub.interconnection()
        value = check_band_cover((A, B[:, :r], C[:c], D[:c, :r]), sub.structure, (0, 0), cert.intervals,
                                 (0.0, math.inf), what)
        if not value < 1.0:
            raise Rejected(f"{what}: the stability cover certifies mu <= {value:.12g}, not below 1")
        if not _stable_at_centre(problem, proof):
            raise Rejected(f"{what}: the centre of its box is not stable")
    elif proof.kind == "direction":
        _direction(sub, proof, bound, _single_frequency(cert, problem.band, what), what)
    elif proof.kind == "column":
        _column(sub, proof, bound, _single_frequency(cert, problem.band, what), what)
    else:  # bad
        try:
            inv = sub.inv()
        except ValueError as exc:
            raise Rejected(f"{what}: the restricted LFR has no inverse ({exc})") from None
        _same_channels(cert, inv.structure, inv.shape, what)
        w0 = _single_frequency(cert, problem.band, what)
        g = check_band_cover(inv.interconnection(), inv.structure, inv.shape, cert.intervals, (w0, w0), what)
        if not g * bound < 1.0:
            raise Rejected(f"{what}: the inverse's bound {g:.12g} at {w0:.9g} rad/s is not below 1 / bound "
                           f"= {1.0 / bound:.12g}")


def _direction(sub, proof, bound, w0, what):
    """A ``direction`` proof at ``w0``: the inverse of the scalar ``u^H F(jw0) v``, as a constant
    LFR built here from ``M(jw0)`` of the restricted LFR, is bounded by ``g`` with ``g |u| |v| bound < 1``."""
    from vvbench.numerics import freqresp

    cert = proof.certificate
    u, v = np.asarray(proof.u, complex), np.asarray(proof.v, complex)
    p, m = sub.shape
    if u.shape != (p, 1) or v.shape != (m, 1):
        raise Rejected(f"{what}: directions of sizes {u.shape[0]} and {v.shape[0]}, the system is {p}x{m}")
    _same_channels(cert, sub.structure, (1, 1), what)
    iv = cert.intervals[0]
    M = freqresp(*sub.interconnection(), [w0])[0]
    c, r = sub.structure.cols, sub.structure.rows
    d = (u.conj().T @ M[c:, r:] @ v)[0, 0]
    if not (np.all(np.isfinite(M)) and abs(d) > 0):
        raise Rejected(f"{what}: u^H F v has no inverse at {w0:.9g} rad/s")
    m12, m21 = M[:c, r:] @ v, u.conj().T @ M[c:, :r]
    Minv = np.block([[M[:c, :r] - m12 @ m21 / d, m12 / d], [-m21 / d, np.array([[1.0 / d]])]])
    check_record_at(Minv, sub.structure, (1, 1), iv, f"of {what}",
                    f": the LMI fails at {w0:.9g} rad/s for value {iv.value:.12g}")
    g = iv.value * np.linalg.norm(u) * np.linalg.norm(v)  # of u^H F v / (|u| |v|)'s inverse
    if not g * bound < 1.0:
        raise Rejected(f"{what}: |u^H F v| / (|u| |v|) is proved above {1.0 / g:.12g} only, not above the "
                       f"bound {bound:.12g}")


def _column(sub, proof, bound, w0, what):
    """A ``column`` proof at ``w0``: with ``M(jw0)`` of the restricted LFR built here, ``x = (p,
    e)``, ``q = M11 p + M12 v e`` and ``y = M21 p + M22 v e``, the record's ``D_i`` are positive
    definite and ``|y|^2 / (b |v|)^2 - |e|^2 - sum_i [q_i' D_i q_i - p_i' D_i p_i + j (p_i' G_i q_i -
    q_i' G_i p_i)]`` is a positive definite form in ``x``: at every point of the box ``||F v|| >
    b |v|`` (the bracket is ``(1 - delta_i^2) q_i' D_i q_i >= 0`` there), or ``F`` has a pole at
    ``w0``.  Its smallest eigenvalue must exceed a bound on the rounding of the products (Higham,
    *Accuracy and Stability of Numerical Algorithms*, 2002, sec. 3.5)."""
    from vvbench.numerics import freqresp

    cert = proof.certificate
    v = np.asarray(proof.v, complex)
    p, m = sub.shape
    if v.shape != (m, 1) or not np.linalg.norm(v) > 0:
        raise Rejected(f"{what}: a direction of size {v.shape[0]}, the system has {m} inputs")
    _same_channels(cert, sub.structure, (0, 0), what)
    iv = cert.intervals[0]
    M = freqresp(*sub.interconnection(), [w0])[0]
    if not np.all(np.isfinite(M)):
        raise Rejected(f"{what}: M(jw) is not finite at {w0:.9g} rad/s")
    c, r = sub.structure.cols, sub.structure.rows
    n = r + 1
    Q = np.hstack([M[:c, :r], M[:c, r:] @ v])
    P = np.hstack([np.eye(r), np.zeros((r, 1))])
    Y = np.hstack([M[c:, :r], M[c:, r:] @ v]) / (bound * np.linalg.norm(v))
    Phi = Y.conj().T @ Y
    Phi[-1, -1] -= 1.0
    size = np.linalg.norm(Y, 2) ** 2 + 1.0
    st = sub.structure
    for k, (blk, rs, cs) in enumerate(zip(st, st.slices("rows"), st.slices("cols"))):
        D = np.asarray(iv.D[k], complex)
        q, pp = Q[cs], P[rs]
        if blk.is_scalar:
            if D.shape != (blk.rows, blk.rows) or not np.allclose(D, D.conj().T, rtol=0, atol=0):
                raise Rejected(f"{what}: D of block {k} is not a Hermitian {blk.rows} x {blk.rows} matrix")
            term = q.conj().T @ D @ q - pp.conj().T @ D @ pp
        else:  # a full block: one scalar d on both sides
            term = D.real.item() * (q.conj().T @ q - pp.conj().T @ pp)
        if not np.linalg.eigvalsh(np.atleast_2d(D))[0] > 1e-12 * np.abs(D).max(initial=0.0):
            raise Rejected(f"{what}: D of block {k} is not positive definite")
        size += np.linalg.norm(D, 2) * (np.linalg.norm(q, 2) ** 2 + 1.0)
        Gk = iv.G[k] if iv.G is not None and k < len(iv.G) else None
        if Gk is not None:
            Gk = np.asarray(Gk, complex)
            if blk.kind != "real" or not np.allclose(Gk, Gk.conj().T, rtol=0, atol=0):
                raise Rejected(f"{what}: G of block {k} is not a Hermitian matrix of a real block")
            cross = 1j * (pp.conj().T @ Gk @ q)
            term = term + cross + cross.conj().T
            size += 2 * np.linalg.norm(Gk, 2) * np.linalg.norm(q, 2)
        Phi = Phi - term
    Phi = (Phi + Phi.conj().T) / 2
    low = float(np.linalg.eigvalsh(Phi)[0])
    slack = 100 * n * np.finfo(float).eps * size
    if not low > slack:
        raise Rejected(f"{what}: the S-procedure's matrix at {w0:.9g} rad/s has smallest eigenvalue "
                       f"{low:.3g}, not above its rounding allowance {slack:.3g}")


def _covers(bands, band, what) -> None:
    """The bands ``[a, b]`` of a box's band proofs cover ``band`` without a gap (each proof checks
    that its own records cover its band)."""
    reach = band[0]
    for a, b in sorted(bands):
        if a > reach:
            break
        reach = max(reach, b)
    if reach < band[1]:
        raise Rejected(f"{what}: its band proofs cover the band [{band[0]:.9g}, {band[1]:.9g}] rad/s only "
                       f"up to {reach:.9g}")


def _proofs(cert: ProbBoxes, problem, full: bool, seed: int) -> tuple[str, bool]:
    """Item 4 of the module docstring: ``(message, every proof re-verified)``."""
    from vvbench.certificates import PROOFS_OF

    if cert.bound is None:
        return "the statuses are not re-proved (a version-1 certificate carries no per-box proofs)", False
    if not (cert.bound == problem.bound and tuple(cert.band) == tuple(problem.band)):
        raise Rejected(f"the certificate's bound {cert.bound!r} and band {list(cert.band)} are not the "
                       f"problem's {problem.bound!r} and {list(problem.band)}")
    periods = [p.period for p in problem.parameters]
    used = {}  # proof index -> the statuses of the boxes that name it
    for k, b in enumerate(cert.boxes):
        for kind in PROOFS_OF[b.status]:
            idx = b.indices(kind)
            if not idx:
                raise Rejected(f"{b.status} box {k} names no {kind} proof")
            for i in idx:
                if not _inside(cert.proofs[i], b, periods):
                    raise Rejected(f"{b.status} box {k} is not inside the box of its {kind} proof {i}")
                used.setdefault(i, b.status)
            if kind == "band":
                _covers([cert.proofs[i].certificate.band for i in idx], problem.band, f"{b.status} box {k}")
    bad = sorted(i for i, s in used.items() if s == "bad")
    good = sorted(i for i, s in used.items() if s == "good")
    sampled = not full and len(good) > GOOD_PROOFS_CHECKED
    if sampled:
        good = sorted(np.random.default_rng(seed).choice(good, GOOD_PROOFS_CHECKED, replace=False).tolist())
    for i in bad + good:
        verify_proof(problem, cert.proofs[i], f"proof {i} ({cert.proofs[i].kind})")
    kinds = {k: sum(cert.proofs[i].kind == k for i in bad + good)
             for k in ("band", "stability", "bad", "direction", "column")}
    msg = (f"{len(bad) + len(good)} proofs re-verified ({kinds['bad']} bad, {kinds['direction'] + kinds['column']} bad by direction, "
           f"{kinds['band']} band covers, {kinds['stability']} stability covers)")
    if sampled:
        total = sum(1 for s in used.values() if s == "good")
        msg += (f"; of the good boxes' {total} proofs a seeded sample of {GOOD_PROOFS_CHECKED} "
                f"(every one with --full-check)")
    return msg, not sampled


def _statespaces(problem, X: np.ndarray):
    """``(A, B, C, D)`` batches of the problem's LFR at physical points (rows), and which are stable."""
    params = tuple(problem.parameters)
    d = np.stack([np.atleast_1d(p.normalize(X[:, j])) for j, p in enumerate(params)], axis=1) \
        if params else np.zeros((len(X), 0))
    A, B, C, D = problem.lft.statespace_batch(d)
    stable = np.linalg.eigvals(A).real.max(axis=1) < 0 if A.shape[1] else np.ones(len(X), bool)
    return (A, B, C, D), stable


def _values(problem, X: np.ndarray) -> np.ndarray:
    """The requirement's exact value at physical points (rows): the band norm, ``inf`` where unstable."""
    from vvbench.numerics import hinf_norm_batch

    (A, B, C, D), stable = _statespaces(problem, X)
    vals = np.full(len(X), np.inf)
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


@answered
def check(problem, result, full: bool = False, points_per_box: int = POINTS_PER_BOX,
          max_points: int = MAX_POINTS, seed: int = 0) -> tuple[bool | str, str]:
    """``(True, why)`` if the ``"prob-boxes"`` certificate of ``result`` passes every check of the
    module docstring with every proof re-verified, ``("partial", why)`` if it passes those it could
    make (a sample of the good boxes' proofs, or a certificate without proofs), ``(False, why)``
    otherwise.

    Parameters
    ----------
    problem : vvbench problem
        Its ``parameters``, ``lft``, ``band``, ``bound`` and ``norm`` are read.
    result : vvbench.Result
        ``certificate`` a :class:`~vvbench.certificates.ProbBoxes` or its JSON, ``probability``
        the claimed :class:`~vvbench.ProbabilityBounds`.
    full : bool
        Re-verify every proof of the good boxes, not a sample.
    points_per_box, max_points : int
        Points evaluated per decided box (its centre first) and in all; ``max_points=0`` skips them.
    seed : int
        Of the random points and of the sample of proofs.
    """
    cert = result.certificate
    cert = cert if isinstance(cert, ProbBoxes) else ProbBoxes.from_json(cert)
    _partition(cert, problem)
    prob, recomputed = _probabilities(cert, problem, result.probability)
    proofs, proved = _proofs(cert, problem, full, seed)
    points = _sample(cert, problem, points_per_box, max_points, seed)
    counts = {s: sum(b.status == s for b in cert.boxes) for s in ("good", "bad", "undecided")}
    return (True if recomputed and proved else "partial"), (
        f"{len(cert.boxes)} boxes tile the box ({counts['good']} good, {counts['bad']} bad, "
        f"{counts['undecided']} undecided); {prob}; {proofs}; {points}")


@hookimpl
def vvbench_check_certificate(problem, result, full):
    cert = result.certificate
    kind = cert.get("kind") if isinstance(cert, dict) else getattr(cert, "kind", None)
    return check(problem, result, full=full) if kind == KIND else None
