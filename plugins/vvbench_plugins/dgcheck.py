"""``dgcheck``: an independent checker of D-G certificates: ``"dg-intervals"`` (scalings on frequency intervals), their split trees ``"dg-boxes"``, and the worst-case H2 bounds ``"h2-cover"`` (:func:`check_h2`) and ``"h2-dissipation"`` (:func:`check_dissipation`).

It knows nothing of the analyzer that produced the certificate; from the
problem alone it rebuilds ``M(s)`` (:meth:`vvbench.LFR.interconnection`) and
checks that:

1. the structure and channels are the problem's, the intervals cover its
   band without gaps, and the result's upper bound is at least every
   interval's value;
2. on each interval (:func:`vvbench.mu.check_interval`, the checkers' kernel), the scalings ``(D, G)`` (in the balanced coordinates
   ``T_l M T_r^-1`` named by ``scaling``, one positive number per block or
   per repetition of a repeated scalar: an exact similarity commuting
   with Delta) are admissible and make the LMI negative definite, by an
   eigenvalue test (:func:`vvbench.mu.check_certificate`), at the
   interval's centre and interior points;
3. the whole interval is certified: :func:`vvbench.mu.certified_interval`,
   recomputed from the scalings at the centre, contains it (the LMI matrix
   is a Popov function of ``w``; it cannot become singular inside without a
   crossing of the Hamiltonian pencil).  The crossings are computed from the
   ``2n`` Hamiltonian matrix (``method="hamiltonian"``; the QZ pencil where
   the LMI at infinity is ill conditioned): on the full set of Req1 the
   ``(2n + m)`` QZ pencil was measured to miss a crossing (no crossing found
   between 0.034 and 309 rad/s where the LMI's largest eigenvalue is 2.7e3
   at 154 rad/s) and to misplace another (0.254469 rad/s where the LMI is
   still negative definite up to the Hamiltonian's 0.254490), so the
   Hamiltonian form is the more reliable one here.

An interval whose frequency is a repeated real parameter (its record has
``frequency``: Ferreres & Biannic, ACC 1998) is checked instead by one
eigenvalue test of a constant matrix: from ``A, B, C, D``, the interval's
middle ``w0`` and half-width ``h`` and the record's state basis ``T``, this
checker builds ``M_w = [[-jh T^-1 R T, T^-1 R B], [-jh C R T, D + C R B]]``,
``R = (j w0 I - A)^-1`` (whose upper LFT with ``delta I``, ``delta`` in
``[-1, 1]``, is ``M(j(w0 + h delta))``), and tests the scalings of the
augmented structure (the frequency blocks first) at it
(:func:`vvbench.mu.frequency_matrix`; ``dg-validate`` builds it with its own
code).

Fan, Tits & Doyle (IEEE TAC 36(1), 1991) for the bound; Ferreres & Biannic
(IJRNC 11, 2001) for the frequency intervals.
"""

from __future__ import annotations

import math

import numpy as np

from vvbench import hookimpl
from vvbench.certificates import DGBoxes, DGIntervals, H2Cover, H2Dissipation
from vvbench.mu import CertificateRejected, answered, check_band_cover, check_interval

KIND = DGIntervals.kind


Rejected = CertificateRejected


def _structure(cert: DGIntervals, problem):
    if cert.structure != problem.lft.structure:
        raise Rejected(f"structure {cert.structure!r} is not the problem's {problem.lft.structure!r}")
    if (cert.n_out, cert.n_in) != problem.lft.shape:
        raise Rejected(f"channels {(cert.n_out, cert.n_in)} are not the problem's {problem.lft.shape}")
    return cert.structure


@answered
def check(problem, result) -> tuple[bool, str]:
    """``(ok, why)`` for a ``"dg-intervals"`` certificate of ``result.upper_bound`` on ``problem``.

    ``result.certificate`` is a :class:`vvbench.certificates.DGIntervals` or its JSON.
    """
    cert = result.certificate
    cert = cert if isinstance(cert, DGIntervals) else DGIntervals.from_json(cert)
    if problem.norm != "hinf" or problem.band is None:
        raise Rejected(f"{problem.id} is not an H-infinity problem on a band")
    structure = _structure(cert, problem)
    top = check_band_cover(problem.lft.interconnection(), structure, problem.lft.shape, cert.intervals,
                           problem.band)
    wmin, wmax = problem.band
    if result.upper_bound is None or result.upper_bound < top:
        raise Rejected(f"upper bound {result.upper_bound} is below the certified value {top:.12g}")
    return True, f"D-G scalings certify {top:.9g} on {len(cert.intervals)} intervals covering [{wmin:.6g}, {wmax:.6g}] rad/s"


def _differentiated(ss, structure, j, power):
    """``M(s)`` of ``s^power G e_j`` (the parameter channels and input ``j``), built from the problem's
    ``ss``: each differentiation of the outputs ``y = C2 x + D2 v`` needs ``D2 = 0`` and gives rows
    ``[C2 A, C2 B]``."""
    A, B, C, D = ss
    r, c = structure.cols, structure.rows
    keep = list(range(c)) + [c + j]
    B, D = B[:, keep], D[:, keep]
    C2, D2 = C[r:], D[r:]
    for _ in range(power):
        if np.any(D2):
            raise Rejected(f"s^{power} G e_{j + 1} is not proper: the outputs have a feedthrough")
        C2, D2 = C2 @ A, C2 @ B
    return A, B, np.vstack([C[:r], C2]), np.vstack([D[:r], D2])


def _integral(lo, hi, level, power):
    """``int_lo^hi (level w^-power)^2 dw``, ``inf`` where it diverges."""
    if hi <= lo:
        return 0.0
    if power == 0:
        return math.inf if math.isinf(hi) else level**2 * (hi - lo)
    if lo <= 0:
        return math.inf
    a = 2 * power - 1
    return level**2 * (lo**-a - (0.0 if math.isinf(hi) else hi**-a)) / a


def _column_integral(pieces, j):
    """The integral of the least of the pieces' bounds over ``[0, inf]``: on each interval between
    consecutive ends, the smallest integral of a piece covering it.  ``pieces``: ``(lo, hi, level,
    power)``."""
    ends = sorted({0.0, math.inf} | {x for lo, hi, _, _ in pieces for x in (lo, hi)})
    lo, hi = np.array([p[0] for p in pieces]), np.array([p[1] for p in pieces])
    total = 0.0
    for u, v in zip(ends[:-1], ends[1:]):
        if u < 0:
            raise Rejected(f"column {j + 1}: a piece starts below 0 rad/s ({u!r})")
        cover = np.flatnonzero((lo <= u) & (hi >= v))
        if not cover.size:
            raise Rejected(f"column {j + 1}: gap: [{u:.9g}, {v:.9g}] rad/s is not covered")
        best = min(_integral(u, v, pieces[i][2], pieces[i][3]) for i in cover)
        if math.isinf(best):
            raise Rejected(f"column {j + 1}: the bound's integral diverges on [{u:.9g}, {v:.9g}] rad/s")
        total += best
    return total


@answered
def check_h2(problem, result) -> tuple[bool, str]:
    """``(ok, why)`` for an ``"h2-cover"`` certificate of ``result.upper_bound`` on the H2 ``problem``.

    Rebuilt from the problem alone: the nominal system is stable (the
    centre of the box); every piece's scalings certify ``|w^power G(jw)
    e_j| <= value`` on its interval for the system ``s^power G e_j`` built
    here (:func:`_differentiated`), as the intervals of ``"dg-intervals"``
    are checked (and up to infinity, ``M(j inf)`` included); each column's
    pieces cover ``[0, inf]``; and ``sqrt((1/pi) sum_j int min_pieces
    (value w^-power)^2)``, computed here, is at most the claimed value and
    the result's upper bound.  The gain certificates at every frequency
    also bound ``mu(M11(jw)) < 1``, which with the stable centre proves the
    box robustly stable (Zhou, Doyle & Glover, 1996, thm. 11.8).
    """
    return _check_h2(problem, result.upper_bound, result.certificate, ())


def _h2_pieces(problem, cert: H2Cover) -> list[list[tuple]]:
    """Per input column, the ``(lo, hi, value, power)`` of ``cert``'s pieces, each checked on
    ``problem``'s box (:func:`vvbench.mu.check_interval` on ``s^power G e_j``)."""
    if problem.norm != "h2":
        raise Rejected(f"{problem.id} is not an H2 problem")
    structure = _structure(cert, problem)
    ss = problem.lft.interconnection()
    out = []
    for j, pieces in enumerate(cert.columns):
        systems, checked = {}, []
        for i, pc in enumerate(pieces):
            if pc.power not in systems:
                systems[pc.power] = _differentiated(ss, structure, j, pc.power)
            lo, hi, v = check_interval(systems[pc.power], structure, (cert.n_out, 1), pc.interval,
                                       f"{i} of column {j + 1}")
            checked.append((lo, hi, v, pc.power))
        out.append(checked)
    return out


def _stable_centre(problem):
    """Raise unless the nominal system (the centre of the box) is stable."""
    A = problem.lft.interconnection()[0]
    if A.size and not np.linalg.eigvals(A).real.max() < 0:
        raise Rejected("the nominal system (the centre of the box) is not stable")


def _claims_hold(bound, claimed, upper_bound, what):
    """Raise unless the certificate's ``claimed`` value and the result's ``upper_bound`` are at least
    the ``bound`` recomputed here (``what`` names what bounds it, in the message)."""
    if not bound <= claimed * (1 + 1e-12):
        raise Rejected(f"{what} the H2 norm by {bound:.12g}, above the claimed {claimed:.12g}")
    if upper_bound is None or not upper_bound >= bound:
        raise Rejected(f"upper bound {upper_bound} is below the certified value {bound:.12g}")


def _check_h2(problem, upper_bound, cert, inherited) -> tuple[bool, str]:
    """:func:`check_h2`, the pieces of each column joined by those of ``inherited`` (per
    ancestor, the checked pieces of :func:`_h2_pieces` on a box containing ``problem``'s)."""
    cert = cert if isinstance(cert, H2Cover) else H2Cover.from_json(cert)
    own = _h2_pieces(problem, cert)
    _stable_centre(problem)
    total, count = 0.0, 0
    for j, checked in enumerate(own):
        joined = checked + [p for above in inherited for p in above[j]]
        total += _column_integral(joined, j)
        count += len(checked)
    bound = math.sqrt(total / math.pi)
    _claims_hold(bound, cert.value, upper_bound, "the pieces bound")
    shared = f" and {sum(len(c) for above in inherited for c in above)} shared" if inherited else ""
    return True, f"D-G scalings of {count} pieces{shared} on {len(cert.columns)} columns certify H2 <= {bound:.9g}"


_EPS = np.finfo(float).eps


def _sym(K):
    return K + K.T


def _powers_of_two(v) -> bool:
    return bool(np.all((v > 0) & (np.frexp(v)[0] == 0.5)))


def _exactly_scaled(pairs, what):
    """Raise unless no entry of the ``(scaled, original)`` matrices of ``pairs`` under- or overflowed,
    so that every product by a power of two in them was exact."""
    tiny = np.finfo(float).tiny
    for M, M0 in pairs:
        if np.any((M0 != 0) & ~(np.abs(M) >= tiny)) or not np.all(np.isfinite(M)):
            raise Rejected(f"{what} underflows or overflows the system's entries")


def _dissipation_value(lfr, cert: H2Dissipation) -> float:
    """The H2 bound that the storage and multipliers of ``cert`` prove on ``lfr``, recomputed here.

    From ``lfr.interconnection()``, its states and its parameter channels scaled by the
    certificate's powers of two (exact similarities: every product by a power of two is exact in
    floating point, which is checked by the absence of underflow; a diagonal channel scaling
    commutes with every ``delta_i I``, so the scaled loop has the same uncertainty): no input feeds a parameter channel or an output
    directly (``C1 B2 = 0`` and no feedthrough, exactly), and,
    writing every signal as a matrix acting on ``v = (x, p, pdot)``, with ``u = (x, p)`` and
    ``udot = (xdot, pdot)``, the dissipation matrix ``2 sym(u' P udot) + z'z + sum_i [s_i' X_i
    s_i - t_i' X_i t_i + 2 sym(s_i' Y_i t_i)]`` (version 1: ``2 sym(x' P xdot) + 2 sym(p' H
    qdot)`` for the storage's term) is negative definite, the storage matrix positive definite,
    and every ``X_i, Xs_i`` positive definite, each by an eigenvalue test with a margin of ``1e3
    eps`` times its size and its terms' norms.  ``Y`` and ``Ys`` are taken by their skew parts,
    ``P``, ``H``, ``X`` and ``Xs`` by their symmetric parts (exactly so in floating point).  The
    value is ``sqrt(trace(B2' Px B2))``, ``Px`` the states' block of ``P``, rounded up.

    The loop's well-posedness on the box needs no test of its own: were ``D11 Delta g = g`` with
    ``g != 0`` for a ``Delta`` of the box, the direction ``v = (0, 0, Delta g)`` (no state, no
    parameter output, ``qdot = g``, ``pdot = Delta qdot``) would give the dissipation matrix the
    value ``sum_i (1 - delta_i^2) g_i' X_i^{22} g_i >= 0``, which its negative definiteness
    excludes.
    """
    if cert.structure != lfr.structure:
        raise Rejected(f"structure {cert.structure!r} is not the problem's {lfr.structure!r}")
    if (cert.n_out, cert.n_in) != lfr.shape:
        raise Rejected(f"channels {(cert.n_out, cert.n_in)} are not the problem's {lfr.shape}")
    A, B, C, D = lfr.interconnection()
    n, R = A.shape[0], cert.structure.rows
    if np.any(D[:R, R:]) or np.any(D[R:, :]):
        raise Rejected("the system has a feedthrough from its inputs; a storage bound does not apply")
    if np.any(C[:R] @ B[:, R:]):
        raise Rejected("an input feeds a parameter channel directly (C1 B2 is not 0); a storage bound does not apply")
    D11 = D[:R, :R]
    t = np.asarray(cert.scaling, float)
    if t.shape != (n,):
        raise Rejected(f"the storage's state scaling has {t.size} entries, the system has {n} states")
    if not _powers_of_two(t):
        raise Rejected("the storage's state scaling is not made of positive powers of two")
    with np.errstate(all="ignore"):  # an overflow or underflow is refused just below
        Ab, Bb, Cb = A * (t[None, :] / t[:, None]), B / t[:, None], C * t[None, :]
    _exactly_scaled(((Ab, A), (Bb, B), (Cb, C)), "the storage's state scaling")
    B1, B2, C1, C2 = Bb[:, :R], Bb[:, R:], Cb[:R], Cb[R:]
    if cert.channel_scaling is not None:
        c = np.asarray(cert.channel_scaling, float)
        if c.shape != (R,) or not _powers_of_two(c):
            raise Rejected(f"the channel scaling is not {R} positive powers of two")
        if any(blk.kind != "real" for blk in cert.structure):
            raise Rejected("a channel scaling needs repeated real scalar blocks only")
        with np.errstate(all="ignore"):
            B1s, C1s, D11s = B1 * c[None, :], C1 / c[:, None], D11 * (c[None, :] / c[:, None])
        _exactly_scaled(((B1s, B1), (C1s, C1), (D11s, D11)), "the channel scaling")
        B1, C1, D11 = B1s, C1s, D11s
    O = np.zeros
    x = np.hstack([np.eye(n), O((n, 2 * R))])
    p = np.hstack([O((R, n)), np.eye(R), O((R, R))])
    pd = np.hstack([O((R, n + R)), np.eye(R)])
    xd = np.hstack([Ab, B1, O((n, R))])
    q = np.hstack([C1, D11, O((R, R))])
    qd = np.hstack([C1 @ Ab, C1 @ B1, D11])
    z = np.hstack([C2, O((C2.shape[0], 2 * R))])
    offsets = np.cumsum([0] + [b.rows for b in cert.structure])
    # the storage u' S u on u = (x, p); a version 1 certificate's x' P x + q' H p is the same with
    # S = blkdiag(P, 0) and its Popov terms added apart (no product is formed for them)
    if cert.P.shape not in ((n, n), (n + R, n + R)):
        raise Rejected(f"the storage P is {cert.P.shape[0]}x{cert.P.shape[1]}: expected {n + R}x{n + R} "
                       f"(the states and the parameter channels) or {n}x{n} (version 1, the states)")
    S = np.zeros((n + R, n + R))
    S[:len(cert.P), :len(cert.P)] = (cert.P + cert.P.T) / 2
    H = np.zeros((R, R))
    for b, (i, j) in zip(cert.blocks, zip(offsets[:-1], offsets[1:])):
        if b.H is not None:
            H[i:j, i:j] = (b.H + b.H.T) / 2
    u, ud = np.vstack([x, p]), np.vstack([xd, pd])
    terms = [_sym(u.T @ S @ ud), z.T @ z, _sym(p.T @ H @ qd)]
    # the storage's lower bound acts on (x, p): the first n + R columns
    up, uq = p[:, :n + R], q[:, :n + R]
    sterms = [S, (_sym(uq.T @ H @ up)) / 2]
    names = [blk.name for blk in cert.structure]
    for k, (b, (i, j)) in enumerate(zip(cert.blocks, zip(offsets[:-1], offsets[1:]))):
        X, Y = (b.X + b.X.T) / 2, (b.Y - b.Y.T) / 2
        Xs, Ys = (b.Xs + b.Xs.T) / 2, (b.Ys - b.Ys.T) / 2
        for name, M in (("X", X), ("Xs", Xs)):
            low = np.linalg.eigvalsh(M)[0]
            if not low > 1e3 * _EPS * len(M) * np.linalg.norm(M, 2):
                raise Rejected(f"block {k} ({names[k]}): {name} is not positive definite "
                               f"(smallest eigenvalue {low:.3g})")
        sv, tv = np.vstack([q[i:j], qd[i:j]]), np.vstack([p[i:j], pd[i:j]])
        terms += [sv.T @ X @ sv, -(tv.T @ X @ tv), _sym(sv.T @ Y @ tv)]
        sq, sp = uq[i:j], up[i:j]
        sterms += [-(sq.T @ Xs @ sq), sp.T @ Xs @ sp, -_sym(sq.T @ Ys @ sp)]
    for label, parts, sign in (("the dissipation inequality", terms, -1.0), ("the storage's lower bound", sterms, 1.0)):
        M = sum(parts)
        M = (M + M.T) / 2
        tol = 1e3 * _EPS * len(M) * sum(np.linalg.norm(term, 2) for term in parts)
        ev = np.linalg.eigvalsh(sign * M)[0]
        if not ev > tol:
            raise Rejected(f"{label} fails: its {'largest' if sign < 0 else 'smallest'} eigenvalue is "
                           f"{sign * ev:.3g}, the rounding margin {tol:.3g}")
    Px = S[:n, :n]
    sq = float(np.trace(B2.T @ Px @ B2))
    sq += 1e3 * _EPS * n * np.linalg.norm(B2, 2) ** 2 * np.linalg.norm(Px, 2)
    return math.sqrt(max(sq, 0.0))


def _check_dissipation(problem, upper_bound, cert) -> tuple[bool, str]:
    cert = cert if isinstance(cert, H2Dissipation) else H2Dissipation.from_json(cert)
    if problem.norm != "h2":
        raise Rejected(f"{problem.id} is not an H2 problem")
    _stable_centre(problem)
    bound = _dissipation_value(problem.lft, cert)
    _claims_hold(bound, cert.value, upper_bound, "the storage bounds")
    return True, f"a storage with multipliers on {len(cert.blocks)} blocks certifies H2 <= {bound:.9g}"


@answered
def check_dissipation(problem, result) -> tuple[bool, str]:
    """``(ok, why)`` for an ``"h2-dissipation"`` certificate of ``result.upper_bound`` on the H2
    ``problem``: the inequalities of :func:`_dissipation_value`, rebuilt from the problem alone,
    hold, the nominal system is stable, and the recomputed bound is at most the claimed one and
    the result's.  (Why they bound the H2 norm: :mod:`vvbench.mu.h2_lmi`.)"""
    return _check_dissipation(problem, result.upper_bound, result.certificate)


def _box(ranges) -> str:
    """``mB [800, 1000], theta [-0.785398, 0]``: a box as a reader wants it in a message."""
    return ", ".join(f"{name} [{float(lo):.6g}, {float(hi):.6g}]" for name, (lo, hi) in ranges.items())


class _Box:
    """A problem restricted to a sub-box: what :func:`check` reads of a problem."""

    def __init__(self, problem, ranges):
        self.id = f"{problem.id} on {_box(ranges)}"
        self.norm, self.band = problem.norm, problem.band
        self.lft = problem.lft.restrict(ranges)


@answered
def check_boxes(problem, result) -> tuple[bool, str]:
    """``(ok, why)`` for a ``"dg-boxes"`` certificate: a split tree of the box, a
    ``"dg-intervals"`` certificate on every leaf.  The boxes are rebuilt here
    from the problem's box and the split points
    (:meth:`vvbench.certificates.DGBoxes.paths`), so they cover it by construction.

    For an H2 bound (``"h2-cover"`` leaves) a split node's ``"shared"`` pieces are
    checked once, on that node's box, and join the pieces of every leaf below it
    (:func:`_check_h2`): the box contains the leaf, so they bound its gains too.  An
    ``"h2-dissipation"`` leaf is checked on its box alone (:func:`_check_dissipation`)."""
    from vvbench import Result

    cert = result.certificate
    cert = cert if isinstance(cert, DGBoxes) else DGBoxes.from_json(cert)
    full = {p.name: (p.low, p.high) for p in problem.parameters}
    leaves, storages, shared = 0, 0, {}  # (shared cover, its box) -> its checked pieces, checked once
    for ranges, leaf, above in cert.paths(full):
        sub = _Box(problem, ranges) if ranges != full else problem
        if isinstance(leaf, H2Dissipation):
            if above:
                return False, f"box {_box(ranges)}: shared pieces above an \"h2-dissipation\" leaf"
            ok, why = check_dissipation(sub, Result(upper_bound=result.upper_bound, certificate=leaf))
            storages += 1
        elif not isinstance(leaf, H2Cover):
            if above:
                return False, f"box {_box(ranges)}: shared pieces above a \"dg-intervals\" leaf"
            ok, why = check(sub, Result(upper_bound=result.upper_bound, certificate=leaf))
        else:
            keys = [(id(cover), tuple(sorted(box.items()))) for box, cover in above]
            for key, (box, cover) in zip(keys, above):
                if key not in shared:
                    try:
                        shared[key] = _h2_pieces(_Box(problem, box) if box != full else problem, cover)
                    except Rejected as exc:
                        return False, f"box {_box(box)}, its shared pieces: {exc}"
            ok, why = answered(_check_h2)(sub, result.upper_bound, leaf, [shared[k] for k in keys])
        if not ok:
            return False, f"box {_box(ranges)}: {why}"
        leaves += 1
    what = "storages with multipliers" if storages == leaves else "D-G scalings" if not storages \
        else "D-G scalings and storages with multipliers"
    return True, f"{what} certify {result.upper_bound:.9g} on {leaves} boxes covering the box"


@hookimpl
def vvbench_check_certificate(problem, result):
    cert = result.certificate
    kind = cert.get("kind") if isinstance(cert, dict) else getattr(cert, "kind", None)
    if kind == KIND:
        return check(problem, result)
    if kind == DGBoxes.kind:
        return check_boxes(problem, result)
    if kind == H2Cover.kind:
        return check_h2(problem, result)
    if kind == H2Dissipation.kind:
        return check_dissipation(problem, result)
    return None
