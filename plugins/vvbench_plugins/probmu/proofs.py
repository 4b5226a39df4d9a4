"""The proofs of prob-mu: a box is good (band cover and robust stability) or bad (the inverse's bound).

Good proof
    The box's points all satisfy the requirement, its piece (or the box) is
    robustly stable, and :func:`vvbench.mu.cover_band` of ``lfr.restrict(box)``
    on the band at the bound is complete: certified D-G intervals without
    gaps, ``||F(box)||_band <= bound`` at every stable point of the box.

Robust stability
    :func:`vvbench.mu.cover_band` of a *stability* sweeper (mu of the
    uncertainty loop ``M11(jw)`` alone) on ``[0, inf]`` at a level ``< 1``:
    with one stable point, no closed-loop pole crosses the imaginary axis over
    the box, so the whole box is stable (the zero-exclusion argument; Zhou,
    Doyle & Glover, *Robust and Optimal Control*, 1996, thm. 11.8).

Bad proof (sufficient)
    At a frequency ``w0`` in the band, a certified worst-case gain bound ``g``
    of the inverse ``lfr.restrict(box).inv()`` (a biproper requirement: Req2's
    input sensitivity, ``S(inf) = I``) with ``g < 1 / bound`` gives
    ``sigma_min(S(jw0)) > bound`` at every point of the box, so the
    requirement is violated everywhere (unstable points violate it too).
    For a MIMO requirement, ``||S(jw0) v|| > bound`` by the S-procedure of
    :func:`vvbench.mu.column_lower_bound`, or the inverse's bound of the
    scalar ``u^H S(jw0) v`` (:meth:`Prover.bad_by_direction`).  Where no
    single frequency serves the whole box, :meth:`Prover.bad_cover` proves
    pieces of it at frequencies of their own.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from vvbench.certificates import BoxProof, DGInterval, DGIntervals
from vvbench.mu import DGProblem, FrequencyInterval, Sweeper, column_lower_bound, cover_band, make_certificate

from .splitting import bad_split

#: Boxes at least this probable get the slow Clarabel fallback of the D-G solves (see :meth:`Prover.dg`).
FALLBACK_PROB = 1.0 / 256
#: Vertices of a box checked before a bad proof is attempted (all of them up to this many).
MAX_CORNERS = 256
#: Scalings of the last bad proofs kept, and how many of them (the nearest boxes first) a bad
#: proof tries before a D-G solve: 6 ms each against 0.6 s for a solve on Req2, and those of a box
#: next to it in theta often prove a box (measured: 2 of 4).
BAD_HINTS, BAD_HINTS_TRIED = 32, 4
#: Candidate frequencies of a bad cover's pieces (:meth:`Prover.bad_cover`).
COVER_FREQUENCIES = 12
#: Vertices evaluated at a time by a direction proof's pre-check, which stops at the first one at
#: or below the bound (most failed attempts fail there).
CORNER_CHUNK = 32
#: Candidate frequencies a direction proof's pre-check tries its vertices at, the points' best
#: first: where a vertex fails at one the next may hold them all (the peak moves across the box).
VERTEX_TRIES = 3
#: The MIMO violation proofs (:attr:`ProbMu.mimo_proof`): the scalar ``|u^H F v|`` through its
#: inverse, or the column ``||F v||`` by the S-procedure.
MIMO_PROOFS = ("scalar", "column")


def _smallest(F) -> np.ndarray:
    """``sigma_min`` of responses ``F`` of shape ``(points, frequencies, p, m)``: ``(frequencies, points)``."""
    return np.linalg.svd(F, compute_uv=False).min(axis=-1).T


def _along(us, vs, F, column: bool) -> np.ndarray:
    """``|u_k^H F_n(jw_k) v_k|``, or with ``column`` ``||F_n(jw_k) v_k||``, for responses ``F`` of
    shape ``(points, frequencies, p, m)`` and directions ``us, vs`` (a row per frequency):
    ``(frequencies, points)``."""
    if column:
        return np.linalg.norm(np.einsum("nkpm,km->knp", F, vs), axis=-1)
    return np.abs(np.einsum("kp,nkpm,km->kn", us.conj(), F, vs))


@dataclasses.dataclass(eq=False)
class BandPart:
    """The part of the band (``certificate.band``: from the band's start, or from where an
    ancestor's part ends) covered on ``box`` by a cover that stopped part-way: it holds on every
    part of the box, and its proof is recorded (``index``) once it is needed."""

    box: object
    certificate: DGIntervals
    index: int | None = None


class Prover:
    """The D-G proofs of one branch and bound, with their budget and counters.

    Parameters
    ----------
    cfg : ProbMu
        The analyzer's settings (``band_solves``, ``stability_level``).
    problem : vvbench.Problem
    clock : vvbench.analysis.Clock
        The run's deadline.
    rng : numpy.random.Generator
    normalize : callable
        Physical points (rows) to normalized ones.
    spent : callable
        Evaluations spent so far besides the solves (for ``max_evaluations``).
    max_evaluations : int or None
    """

    def __init__(self, cfg, problem, clock, rng, normalize, spent, max_evaluations):
        self.cfg, self.problem, self.clock, self.rng = cfg, problem, clock, rng
        self.lfr = problem.lft
        self.normalize, self.spent, self.max_evaluations = normalize, spent, max_evaluations
        #: a MIMO violation proved on the column ``||F v||`` rather than the scalar ``|u^H F v|``
        self.column = cfg.mimo_proof == "column"
        self.solves = 0
        self.solve_times: list[float] = []  # seconds per D-G solve, as measured
        self.counts = {"good proofs": 0, "bad proofs": 0, "band bounds": 0, "stability proofs": 0,
                       "failed band bounds": 0, "failed stability": 0, "failed bad": 0,
                       "bad proofs by reused scalings": 0, "bad proofs by direction": 0,
                       "direction failed at points": 0, "direction failed at vertices": 0,
                       "direction failed in its solve": 0, "bad covers": 0, "bad pieces": 0,
                       "bad pieces failed at their vertices": 0, "bad pieces failed in their solve": 0,
                       "band starts kept": 0, "direction passed its vertices at a later frequency": 0}
        self.last_stability: list = []  # the certificates of the last stability cover that succeeded
        self.bad_hints: list = []  # (normalized centre, certificate) of the last bad proofs
        #: every proof made, as ``prob-boxes`` proof records (JSON); boxes refer to them by index
        self.proofs: list[dict] = []
        self._dg: dict = {}

    # ------------------------------------------------------------ budget
    def dg(self, structure, n_out, n_in, box=None) -> DGProblem:
        """The compiled D-G problem; with the Clarabel fallback for a box of probability >= FALLBACK_PROB.

        Where the IPM breaks down, Clarabel solves the same SDP ten times
        slower (15 to 18 s on Req2): worth it for a large box (measured: the
        theta piece [-45, 0] deg of Req2 loop 2 is proved good only with it),
        not for a small one, which is split instead.
        """
        fallback = box is not None and box.prob >= FALLBACK_PROB
        key = (structure, n_out, n_in, fallback)
        if key not in self._dg:
            self._dg[key] = DGProblem(structure, n_out, n_in, fallback=fallback)
        return self._dg[key]

    def affordable(self, solves: float) -> bool:
        """Whether ``solves`` D-G solves of the usual length fit in the budget left.

        The usual length is the median measured (a few solves fall back to a
        slower solver: the longest would stop every proof long before the
        deadline); a cover guards each solve against the deadline itself.
        """
        if self.max_evaluations is not None and self.spent() + self.solves + solves > self.max_evaluations:
            return False
        if self.solve_times:
            typical = float(np.median(self.solve_times[-50:]))
        else:  # a guess from the size of the LMI, until one is measured
            n = self.lfr.structure.cols + max(self.lfr.shape)
            typical = 5e-5 * n**3  # 2 s for Req2's 34 repetitions (measured 1 to 2 s)
        return time.monotonic() + solves * typical < self.clock.deadline

    def _proof(self, kind, box, cert: DGIntervals, u=None, v=None) -> int:
        """Record the proof ``cert`` about every point of ``box`` (:class:`vvbench.certificates.BoxProof`,
        as JSON); its index."""
        self.proofs.append(BoxProof(kind, tuple(box.lo.tolist()), tuple(box.hi.tolist()), cert, u, v).to_json())
        return len(self.proofs) - 1

    def _timed(self, t0, solves):
        self.solves += solves
        if solves:
            self.solve_times.append((time.monotonic() - t0) / solves)

    # ------------------------------------------------------------ good
    def prove_good(self, box, sub) -> bool:
        """The band bound (unless inherited), then robust stability (unless inherited)."""
        if not box.perf:
            if box.vals.max() + box.excess_good > self.problem.bound or not self.affordable(4):
                return False
            box.perf = self.band_bound(box, sub)
            self.counts["band bounds" if box.perf else "failed band bounds"] += 1
        if box.perf and not box.stable and self.affordable(8):
            self.robustly_stable(box, sub)
        return box.perf and box.stable

    def band_bound(self, box, sub) -> bool:
        """:func:`cover_band` of the band at the bound: ``||F||_band <= bound`` wherever the box is stable.

        The band from :attr:`.boxes.ProbBox.band_from` on: below it the
        covers of the box's ancestors hold (:attr:`.boxes.ProbBox.band_parts`),
        and the box's proof is theirs and its own together.  A cover that
        stops part-way (above the bound at some frequency, or out of solves)
        leaves to the box's parts the start of the band it covered at values
        within the bound (:meth:`_keep_start`): on ``req2@optimal``'s
        ``[0, 12]`` rad/s the covers that fail stop near the worst case's
        11.7 rad/s, after crossing the flexible modes, which the parts then
        need not cross again.
        """
        p = self.problem
        start, end = (p.band[0] if box.band_from is None else box.band_from), p.band[1]
        k = int(np.argmax(box.vals))
        w0, top = float(box.freqs[k]), float(box.vals[k])
        t0 = time.monotonic()
        sweeper = Sweeper(sub, self.dg(sub.structure, *sub.shape, box))
        if math.isfinite(w0) and w0 >= start:  # one solve at the worst point's peak first: a cover cannot beat it
            try:
                pre = sweeper.solve(sweeper.matrix(w0), w0)
                self._timed(t0, 1)
                if not pre.value <= p.bound:
                    box.excess_good = pre.value - top
                    return False
                box.hints = [pre] + box.hints
            except (ValueError, np.linalg.LinAlgError):
                pass
        t0 = time.monotonic()
        # stopped at the first frequency above the bound: the rest of the band cannot make it a proof
        # (on req2@optimal, 100 s, a quarter of the covers' solves came after it)
        # past a kept start (an ancestor's cover stopped there) the box's own bound is near the bound:
        # an inflated box's solve would fail first (on req2@optimal, 146 covers of a 120 s run failed
        # at 1.5001 after three solves each: 1.1, 1.0125, then the box itself)
        cover = cover_band(sweeper, (start, end), p.bound, self.clock.deadline, hints=box.hints, max_failures=2,
                           max_solves=self.cfg.band_solves,
                           frequency="fallback" if self.cfg.band_frequency else False, stop_above=True,
                           inflation=None if box.band_from is None else 1.0)
        self._timed(t0, cover.solves)
        box.hints = [iv.certificate for iv in cover.intervals][-8:]
        if math.isfinite(cover.above):  # as for the solve at the peak: the parts wait until they are nearer
            box.excess_good = max(box.excess_good, cover.above - top)
        if not (cover.complete and cover.value <= p.bound):
            self._keep_start(box, sub, cover, start)
            return False
        own = self._proof("band", box, DGIntervals.from_intervals((start, end), cover.intervals,
                                                                  sub.structure, *sub.shape))
        box.band_proof = [self.record_part(part) for part in box.band_parts] + [own] if box.band_parts else own
        return True

    def _keep_start(self, box, sub, cover, start):
        """Keep the start ``[start, w]`` of the band that ``cover`` (incomplete) covered without a gap
        at values within the bound as a :class:`BandPart` of ``box`` for its parts."""
        bound, reach, kept = self.problem.bound, start, []
        for iv in sorted(cover.intervals, key=lambda iv: iv.lo):
            if iv.lo > reach:
                break
            if iv.value <= bound and iv.hi > reach:
                kept.append(iv)
                reach = iv.hi
        reach = min(reach, self.problem.band[1])
        if not kept or not reach > start or reach >= self.problem.band[1]:
            return
        box.band_parts = box.band_parts + [BandPart(box, DGIntervals.from_intervals((start, reach), kept,
                                                                                    sub.structure, *sub.shape))]
        box.band_from = reach
        self.counts["band starts kept"] += 1

    def record_part(self, part) -> int:
        """The index of the proof of a :class:`BandPart`, recorded the first time it is needed."""
        if part.index is None:
            part.index = self._proof("band", part.box, part.certificate)
        return part.index

    def robustly_stable(self, box, sub) -> bool:
        """``mu(M11(jw)) < 1`` over the box for every ``w`` in ``[0, inf]`` (a stability cover).

        With one stable point of the box (its centre, whose closed-loop
        eigenvalues are computed here: the points' values need not test
        stability, :attr:`ProbMu.point_sweep`) and no pole crossing the
        imaginary axis, every point of the (connected) box is stable.  Sets
        ``box.stable``; a box without scalings of its own starts from those
        of the last piece proved.
        """
        A = self.lfr.statespace_batch(self.normalize(box.centre[None, :]))[0][0]
        if not np.linalg.eigvals(A).real.max(initial=-np.inf) < 0:
            return False
        sweeper = Sweeper(sub, self.dg(sub.structure, 0, 0), stability=True)
        t0 = time.monotonic()
        cover = cover_band(sweeper, (0.0, math.inf), self.cfg.stability_level, self.clock.deadline,
                           hints=box.stab_hints or self.last_stability, max_failures=4)
        self._timed(t0, cover.solves)
        box.stab_hints = [iv.certificate for iv in cover.intervals]
        box.stable = cover.complete and cover.value < 1.0
        if box.stable:
            self.last_stability = box.stab_hints
            box.stab_proof = self._proof("stability", box, DGIntervals.from_intervals(
                (0.0, math.inf), cover.intervals, sub.structure, 0, 0))
        self.counts["stability proofs" if box.stable else "failed stability"] += 1
        return box.stable

    # ------------------------------------------------------------ bad
    def smallest_gains(self, X, ws):
        """``sigma_min(F(jw))`` at the physical points ``X`` (rows), exactly: shape ``(len(ws), len(X))``.

        Through ``M(jw)`` (:meth:`vvbench.lft.LFR.frequency_response`): on Req2 loop 2, 256 vertices
        at 8 frequencies are solves with the 26 parameter channels instead of the 39 states: 11.7 ms
        against 29 to 34 ms."""
        return _smallest(self.responses(X, ws))

    def responses(self, X, ws) -> np.ndarray:
        """``F(jw)`` at the physical points ``X`` (rows) and frequencies ``ws``: shape ``(len(X),
        len(ws), p, m)``."""
        return self.lfr.frequency_response(self.normalize(X), ws)

    def bad_frequencies(self, box, count: int = 8) -> np.ndarray:
        """Candidate frequencies of a single-frequency bad proof: the points' own peak frequencies
        in the band (at most ``count``, by quantiles).

        A single-frequency bad proof needs every point of the box above the
        bound at one ``w0``; the peak frequency moves across a box (on Req2
        loop 2, JByy moves it by 0.2 rad/s), so the centre's peak is often not
        the right one: :meth:`prove_bad` takes the candidate at which
        ``min_k sigma_min(F_k(jw))`` is largest.
        """
        lo, hi = self.problem.band
        cands = np.unique(np.round(np.clip(box.freqs[np.isfinite(box.freqs)], lo, hi), 6))
        if cands.size > count:
            cands = np.unique(np.quantile(cands, np.linspace(0, 1, count)))
        return cands

    def bad_cover(self, box, pieces: int) -> tuple[list, list]:
        """Pieces of a violating box, each proved bad at a frequency of its own: ``(proved, left)``.

        A box violates where at each of its points some frequency of the band
        does; when no single frequency keeps the whole box above the bound
        (the peak moves with the parameters: on Req2 loop 2, w1, theta and
        JByy move it), the box is cut into pieces each proved bad at its own
        frequency by the single-frequency proof of :meth:`prove_bad` (the
        inverse's bound, or the direction proof for a MIMO requirement).
        Without evaluating the pieces exactly: a piece's points are the
        box's points inside it and its vertices, its frequency the candidate
        (:meth:`bad_frequencies` of the box, :data:`COVER_FREQUENCIES` of
        them) at which they are the most uniformly above the bound; a piece
        that fails its pre-check or its solve is halved along
        :func:`.splitting.bad_split` (where its worse half comes nearest a
        proof at one frequency), depth first, until ``pieces`` pieces were
        tried (the box counts as one: just tried by :meth:`prove_bad`, it is
        only split).  A piece with a point (or vertex) below the bound at
        every candidate frequency is left to the branch and bound, unsplit:
        it may hold satisfying points.  A piece's solve is skipped where an
        ancestor's failed by more than the piece's margin
        (:attr:`.boxes.ProbBox.excess_bad`).
        The pieces proved and those left (never tried, or not proved)
        partition the box, each inheriting what the box knew
        (:meth:`.boxes.ProbBox.child`); ``([], [box])`` when the box is not
        split (no candidate frequency, or the box itself left).
        """
        bound, mimo = self.problem.bound, min(self.lfr.shape) > 1
        cands = self.bad_frequencies(box, COVER_FREQUENCIES)
        proved, left, todo, tried = [], [], [box], 0
        if not cands.size:
            return proved, todo
        while todo:
            piece = todo.pop()
            if tried >= pieces or not self.affordable(1):
                left.append(piece)
                continue
            tried += 1
            X = np.concatenate([piece.X, piece.vertices(MAX_CORNERS, self.rng)])
            if mimo:
                F = self.responses(X, cands)
                us, vs = self.directions(piece.centre, cands, F[:len(piece.X)])
                G = _along(us, vs, F, self.column)
            else:
                G = self.smallest_gains(X, cands)
            k = int(np.argmax(G.min(axis=1)))
            low = G[k].min()
            # the box itself was just tried; a piece whose ancestor's solve failed by more than its
            # points' margin (the excess, shrunk for the piece) is split without a solve
            if low > bound and 1.0 / low + piece.excess_bad < 1.0 / bound and piece is not box:
                sub = piece.restrict(self.lfr)
                w0 = float(cands[k])
                if mimo:
                    proof, value = self._certify_direction(piece, sub, w0, us[k][:, None], vs[k][:, None])
                else:
                    try:
                        proof, value = self._certify_inverse(piece, sub.inv(), w0)
                    except ValueError:  # not biproper: no inverse, no proof of this kind
                        return proved, left + todo + [piece]
                if proof is not None:
                    piece.bad_proof = proof
                    proved.append(piece)
                    self.counts["bad pieces"] += 1
                    continue
                if math.isfinite(value):
                    piece.excess_bad = value - 1.0 / low
                self.counts["bad pieces failed in their solve"] += 1
            elif piece is not box:
                self.counts["bad pieces failed at their vertices"] += 1
            if not G.max(axis=0).min() > bound:
                # a point below the bound at every candidate: the piece may hold satisfying points,
                # which no cover at these frequencies can take (the branch and bound samples it)
                left.append(piece)
                continue
            axis = bad_split(piece, X, G)
            if axis is None:
                left.append(piece)
                continue
            todo += piece.halve(axis)[::-1]  # the lower half first
        self.counts["bad covers"] += 1
        return proved, left

    def prove_bad(self, box, sub) -> bool:
        """The requirement violated at every point of the box: :meth:`bad_by_inverse`, then, for a
        MIMO requirement whose ``sigma_min`` stays below the bound, :meth:`bad_by_direction`."""
        try:
            inv = sub.inv()
        except ValueError:  # not biproper: no inverse, no proof of this kind
            inv = None
        mimo = min(sub.shape) > 1
        cands = self.bad_frequencies(box)
        if not cands.size or (inv is None and not mimo):
            return False
        F = self.responses(box.X, cands)  # the points' responses, which both proofs test first
        if inv is not None and self.bad_by_inverse(box, inv, cands, F):
            return True
        return mimo and self.bad_by_direction(box, sub, cands, F)

    def bad_by_inverse(self, box, inv, cands, F) -> bool:
        """``sigma_min(F(jw0)) > bound`` over the box, by a D-G bound of the inverse at one frequency.

        ``w0`` among :meth:`bad_frequencies`; where one of the box's points, or
        then one of its vertices (where the inverse's worst case lies: on Req2
        loop 2 its D-G bound on a box equals the smallest vertex value to 1e-4),
        is not above the bound at ``w0`` the proof cannot succeed and no solve
        is made.  The inverse ``inv`` of the restricted LFR exists for a
        biproper requirement; unstable points violate the requirement too, so
        no stability proof is needed.  ``cands`` are :meth:`bad_frequencies`,
        ``F`` the responses of the box's points there (:meth:`responses`).
        """
        G = _smallest(F)  # (frequencies, points)
        gains = G[int(np.argmax(G.min(axis=1)))]
        box.gains = gains
        bound = self.problem.bound
        if not gains.min() > bound:
            return False
        if 1.0 / gains.min() + box.excess_bad >= 1.0 / bound:
            return False  # an ancestor's bound, shrunk for this box, would still fail
        # the vertices too (the frequency chosen again with them): a vertex below the bound at every
        # candidate frequency rules the solve out, and what it shows is left to the children
        corners = box.vertices(MAX_CORNERS, self.rng)
        XC = np.concatenate([box.X, corners])
        G = np.hstack([G, self.smallest_gains(corners, cands)])
        k = int(np.argmax(G.min(axis=1)))
        w0, allg = float(cands[k]), G[k]
        box.bad_axis = bad_split(box, XC, G)  # where to split if this attempt fails
        if not allg.min() > bound:
            box.excess_bad = max(box.excess_bad, 1.0 / max(allg.min(), 1e-300) - 1.0 / gains.min())
            return False
        proof, value = self._certify_inverse(box, inv, w0)
        if proof is not None:
            box.bad_proof = proof
            return True
        if math.isfinite(value):
            box.excess_bad = value - 1.0 / allg.min()
        return False

    def _certify_inverse(self, box, inv, w0) -> tuple[int | None, float]:
        """A bad proof of ``box`` at ``w0`` by a D-G bound of the inverse ``inv`` (its restricted LFR's):
        ``(proof index or None, the bound's value)``, the value ``nan`` when no solve was made.

        The scalings of the nearest earlier bad proofs are tried first
        (:meth:`reused_bad`), then one single-frequency solve.
        """
        st, M = inv.frequency_lft([w0])
        if not np.all(np.isfinite(M[0])):
            return None, math.nan
        centre = self.normalize(box.centre[None, :])[0]
        reused = self.reused_bad(inv, M[0], centre)
        if reused is not None:
            self.counts["bad proofs by reused scalings"] += 1
            return self._bad_proof(box, inv.structure, inv.shape, w0, reused), reused.value
        if not self.affordable(1):
            return None, math.nan
        t0 = time.monotonic()
        try:
            ub = self.dg(inv.structure, *inv.shape).upper_bound(M[0])
        except (ValueError, np.linalg.LinAlgError):
            return None, math.nan
        self._timed(t0, 1)
        if ub.value * self.problem.bound < 1.0:
            self.bad_hints = (self.bad_hints + [(centre, ub.certificate)])[-BAD_HINTS:]
            return self._bad_proof(box, inv.structure, inv.shape, w0, ub.certificate), ub.value
        return None, ub.value

    def _bad_proof(self, box, structure, shape, w0, cert, kind="bad", u=None, v=None) -> int:
        """Record the single-frequency bound ``cert`` (scalings of the matrix itself: no balancing)
        of a system of ``structure`` and channels ``shape`` at ``w0`` as a ``kind`` proof of ``box``."""
        ones = [np.ones(1)] * len(structure)
        cert = dataclasses.replace(cert, info={**cert.info, "scaling": ones, "w0": w0})
        rec = DGIntervals(cert.value, (w0, w0), *shape, structure,
                          (DGInterval.from_interval(FrequencyInterval(w0, w0, cert.value, cert)),))
        return self._proof(kind, box, rec, u, v)

    def bad_by_direction(self, box, sub, cands, F) -> bool:
        """``|u^H F(jw0) v| > bound`` over the box for fixed unit vectors ``u, v``, or ``||F(jw0) v||
        > bound`` for ``v`` alone (:attr:`ProbMu.mimo_proof` ``"column"``, the default): a MIMO
        violation.

        ``sigma_min > bound`` (:meth:`bad_by_inverse`) is far stronger than
        the violation ``sigma_max > bound`` of a MIMO gain.  With ``u, v``
        the top singular vectors of ``F(jw0)`` at the box's centre or at one
        of its points (:meth:`directions`),
        ``sigma_max(F) >= ||F v|| >= |u^H F v|`` at every point.  The scalar
        ``u^H F(jw0) v`` is an LFR of the uncertainty at the fixed frequency:
        with ``M = [[M11, M12], [M21, M22]]`` its constant matrix, the
        scalar's is ``[[M11, M12 v], [u^H M21, u^H M22 v]]``, whose inverse
        (Zhou, Doyle & Glover, 1996, sec. 10.2, with ``d = u^H M22 v``
        nonzero) is ``[[M11 - M12 v u^H M21 / d, M12 v / d], [-u^H M21 / d,
        1 / d]]``; a D-G bound ``g`` of its gain with ``g * bound < 1``
        proves ``|u^H F v| >= 1 / g > bound`` wherever ``F`` is defined
        (where it is not, ``F`` has a pole at ``jw0``: unstable, a violation
        too).  The column ``||F v|| > bound`` is proved instead by the
        S-procedure of :func:`vvbench.mu.column_lower_bound` (D-G multipliers
        on the parameter channels of ``M(jw0)``).  It holds wherever the
        scalar's proof does, and the output direction may turn across the
        box: on 120 undecided boxes of a 300 s run of
        ``req2:band=11-12@initial`` whose points all violate at a common
        frequency, ``||F v||`` stayed above the bound at the points and 256
        vertices of 47 against 36 for ``|u^H F v|``, and the S-procedure
        proved 46 of those 47 where the scalar's proved 33.
        ``w0`` is among :meth:`bad_frequencies` (``cands``; ``F`` the
        responses of the box's points there, :meth:`responses`): the first, in
        decreasing order of the points' smallest value of the test and among
        the first :data:`VERTEX_TRIES` of that order above the bound, at which
        the box's vertices are all above the bound too (the solve cannot
        succeed otherwise).  The vertices are evaluated at one frequency at a
        time, :data:`CORNER_CHUNK` of them at a time, up to the first one at
        or below the bound: where a vertex fails at the points' best
        frequency, the next may hold them all (the peak moves across the box).
        """
        bound = self.problem.bound
        us, vs = self.directions(box.centre, cands, F)
        G = _along(us, vs, F, self.column)
        low = G.min(axis=1)
        k = int(np.argmax(low))
        # the split axes are fitted to these values (splitting._regression_axis): the scalar's even
        # for a column proof, since the column's norm varies less over a box and points the split
        # less well at what keeps the box from a proof (measured: wider MIMO intervals)
        box.gains = _along(us, vs, F, False)[k] if self.column else G[k]
        if not low[k] > bound:
            self.counts["direction failed at points"] += 1
            return False
        corners = box.vertices(MAX_CORNERS, self.rng)
        tried = [j for j in np.argsort(-low, kind="stable")[:VERTEX_TRIES] if low[j] > bound]
        k = next((j for j in tried if self._vertices_above(us[[j]], vs[[j]], corners, cands[[j]])), None)
        if k is None:
            self.counts["direction failed at vertices"] += 1
            return False
        if k != tried[0]:
            self.counts["direction passed its vertices at a later frequency"] += 1
        proof, _ = self._certify_direction(box, sub, float(cands[k]), us[k][:, None], vs[k][:, None])
        if proof is None:
            return False
        box.bad_proof = proof
        return True

    def _vertices_above(self, u, v, corners, w) -> bool:
        """:func:`_along` with the one pair ``u, v`` above the bound at every vertex in ``corners`` at
        the one frequency ``w``, evaluated :data:`CORNER_CHUNK` vertices at a time up to the first
        at or below it."""
        bound = self.problem.bound
        return all(_along(u, v, self.responses(chunk, w), self.column).min() > bound
                   for chunk in np.array_split(corners, -(-len(corners) // CORNER_CHUNK)))

    def directions(self, centre, cands, F):
        """``(us, vs)``: unit vectors ``u_k, v_k`` for each candidate frequency ``w_k`` (rows, shapes
        ``(frequencies, p)`` and ``(frequencies, m)``) with which :func:`_along` (``|u_k^H
        F(jw_k) v_k|``, or ``||F(jw_k) v_k||``) is largest in its smallest value over the box's
        points.

        The candidates are the top singular vectors of ``F(jw_k)`` at the
        physical point ``centre`` and at each of the points whose responses
        are ``F`` (shape ``(points, frequencies, p, m)``), scored over the
        centre and those points: where the directions turn across the box,
        a point's pair may keep every point above the bound where the
        centre's does not.  Against the centre's pair alone, both at once,
        300 s, one worker each, on ``req2:band=11-12@initial``: seeds 1, 3, 5,
        7 from 6.62, 6.24, 6.67, 5.35 points to 6.16, 5.60, 6.51, 5.36.
        """
        F = np.concatenate([self.responses(centre[None, :], cands), F])
        U, _, Vh = np.linalg.svd(F)
        Us, Vs = U[..., 0], Vh[..., 0, :].conj()  # (candidates, frequencies, p), (..., m)
        low = np.array([_along(u, v, F, self.column).min(axis=1) for u, v in zip(Us, Vs)])
        best, k = low.argmax(axis=0), np.arange(len(cands))
        return Us[best, k], Vs[best, k]

    def _certify_direction(self, box, sub, w0, u, v) -> tuple[int | None, float]:
        """A direction proof of ``box`` at ``w0`` with the unit columns ``u, v`` (:meth:`bad_by_direction`),
        from ``M(jw0)`` of the restricted LFR ``sub``: a D-G bound of the inverse of the scalar
        ``u^H F(jw0) v``, or (:attr:`ProbMu.mimo_proof` ``"column"``) the S-procedure of
        :func:`vvbench.mu.column_lower_bound` proving ``||F(jw0) v|| > bound``; ``(proof index or
        None, the inverse's bound)``, the value ``nan`` when no solve was made or for a column."""
        if not self.affordable(1):
            return None, math.nan
        st, M = sub.frequency_lft([w0])
        M = M[0]
        if self.column:
            return self._certify_column(box, st, M, w0, v)
        c, r = st.cols, st.rows
        d = (u.conj().T @ M[c:, r:] @ v)[0, 0]
        if not (np.all(np.isfinite(M)) and abs(d) > 0):
            return None, math.nan
        m12, m21 = M[:c, r:] @ v, u.conj().T @ M[c:, :r]
        Minv = np.block([[M[:c, :r] - m12 @ m21 / d, m12 / d], [-m21 / d, np.array([[1.0 / d]])]])
        t0 = time.monotonic()
        try:
            ub = self.dg(st, 1, 1).upper_bound(Minv)
        except (ValueError, np.linalg.LinAlgError):
            return None, math.nan
        self._timed(t0, 1)
        if not ub.value * self.problem.bound < 1.0:
            self.counts["direction failed in its solve"] += 1
            return None, ub.value
        self.counts["bad proofs by direction"] += 1
        return self._bad_proof(box, st, (1, 1), w0, ub.certificate, "direction", u, v), ub.value

    def _certify_column(self, box, st, M, w0, v) -> tuple[int | None, float]:
        """The column proof of :meth:`_certify_direction`: ``(proof index or None, nan)`` (it
        bounds no gain whose excess a child could inherit)."""
        if not np.all(np.isfinite(M)):
            return None, math.nan
        t0 = time.monotonic()
        try:
            cert = column_lower_bound(M, st, v[:, 0], self.problem.bound)
        except (ValueError, np.linalg.LinAlgError):
            return None, math.nan
        self._timed(t0, 1)
        if cert is None:
            self.counts["direction failed in its solve"] += 1
            return None, math.nan
        self.counts["bad proofs by direction"] += 1
        return self._bad_proof(box, st, (0, 0), w0, cert, "column", None, v), math.nan

    def reused_bad(self, inv, M, centre):
        """The certificate, if any, by which the scalings of one of the nearest earlier bad proofs
        certify ``M`` (the box's inverse at its frequency) below ``1 / bound``: the value of given
        scalings is certified like a solver's (:func:`vvbench.mu.make_certificate`, with its
        rounding margin); ``None`` if none does."""
        near = sorted(self.bad_hints, key=lambda h: float(np.abs(h[0] - centre).max()))[:BAD_HINTS_TRIED]
        for _, cert in near:
            try:
                with np.errstate(all="ignore"):
                    c = make_certificate(M, inv.structure, cert.D, cert.G, "gain", *inv.shape)
            except (ValueError, np.linalg.LinAlgError):
                continue
            if c.value * self.problem.bound < 1.0:
                return c
        return None

