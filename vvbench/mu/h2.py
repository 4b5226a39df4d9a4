"""Certified upper bounds of the worst-case H2 norm over a box of parameters.

For ``G(s, delta)`` stable and strictly proper, Parseval's identity (Zhou,
Doyle & Glover, *Robust and Optimal Control*, 1996, sec. 4.4) gives, column
by column,

    ||G(., delta)||_2^2 = (1/pi) sum_j int_0^inf |G(jw, delta) e_j|^2 dw,

so that, the supremum over the box taken frequency by frequency and column
by column,

    sup_delta ||G||_2^2 <= (1/pi) sum_j int_0^inf sup_delta |G(jw, delta) e_j|^2 dw.

This is the frequency-domain bound whose conservatism Paganini discusses
("Convex methods for robust H2 analysis of continuous-time systems", IEEE
TAC 44(2), 1999): the worst parameters change with the frequency (a lightly
damped mode whose frequency is uncertain has an envelope much wider than any
one of its peaks) and with the column.  A branch and bound on the box reduces
it: the smaller the box, the closer its envelope to its worst member.

Each column's worst-case gain is bounded piecewise (:func:`cover_column`).
On a piece ``[lo, hi]`` of power ``m``, D-G scalings computed at one
frequency (Fan, Tits & Doyle, IEEE TAC 36(1), 1991) and extended by the
Hamiltonian test (:func:`vvbench.mu.certified_interval`; Ferreres & Biannic,
IJRNC 11, 2001) certify ``|w^m G(jw) e_j| <= L`` for every ``w`` in it, on
the system ``s^m G e_j`` (:meth:`vvbench.LFR.differentiated`, proper up to
the outputs' relative degree).  The bound ``L w^-m`` follows the roll-off
(``m`` from the slope of the nominal response), and the last piece, of
power ``m >= 1``, reaches infinity with the finite integral
``L^2 lo^(1 - 2m) / (2m - 1)``.

A gain certificate at a frequency also bounds ``mu(M11(jw)) < 1`` (the LMI's
principal block over the parameter channels, less the positive
semi-definite ``M21^H M21``), so pieces covering ``[0, inf]`` and a stable
nominal system make the box robustly stable (zero exclusion: Zhou et al.,
thm. 11.8), which the integral presumes.

The certificate is an ``"h2-cover"`` record
(:class:`vvbench.certificates.H2Cover`), checked by ``dgcheck`` from the
problem alone.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from vvbench.certificates import H2Cover, piece_integral
from vvbench.numerics import freqresp

from .certificate import Certificate, certificate_holds_at
from .checking import sample_points
from .cover import Sweeper, _OutOfTime, unbounded
from .upper import DGProblem

#: Relative slack of a piece's level over the D-G bound where it was computed: the margin that
#: lets the Hamiltonian test extend it (the bound's own looseness is rel, twice in the square).
REL = 0.01
#: The floor of the levels: the squared levels are raised by a density of |G|^2 whose integral is
#: FLOOR_SHARE of the estimated one (per column, decaying past the median frequency as 1/w^2), so
#: that parts of the axis that hardly count take few pieces.
FLOOR_SHARE = 1e-3
#: Highest power of s used.  Req3's outputs have relative degree 3, but the D-G problems of s^3 G
#: (whose output rows are C A^3, 1e11 times C's) were measured to have no finite solution above
#: 477 rad/s; s^2 G, falling as 1/w there, reaches infinity as well.
MAX_POWER = 2
#: Guard against a walk that stalls.
MAX_PIECES = 4000
#: ``(inflation of the box, slack of the level in units of rel)`` tried per frequency, first to last:
#: margins in the parameter channels and in the performance level for the Hamiltonian test.
LADDER = ((1.1, 1.0), (1.02, 1.0), (1.0, 4.0))
#: Pieces per column over which the excess budget ``rel x (estimated integral)`` is spread: each
#: piece may add ``rel x integral / (PIECES x columns)`` beyond its relative slack.
PIECES = 50
#: Messages of :func:`cover_column`'s steps after which the walk stops rather than shortens a piece.
STOPS = ("gave up", "deadline", "pole")


@dataclass(frozen=True)
class Piece:
    """``|w^power G(jw) e_j| <= level`` on ``[lo, hi]``, proved by ``certificate`` (of ``s^power G e_j``)."""

    lo: float
    hi: float
    power: int
    level: float
    certificate: Certificate

    @property
    def integral(self) -> float:
        """``int_lo^hi (level w^-power)^2 dw``."""
        return piece_integral(self.lo, self.hi, self.level, self.power)


@dataclass
class ColumnCover:
    """The pieces of one input column, from 0 to infinity when ``complete``."""

    column: int
    pieces: list[Piece] = field(default_factory=list)
    complete: bool = False
    solves: int = 0
    reused: int = 0
    message: str = ""
    #: Pieces ``(lo, hi, level, power)`` proved on a larger box and kept here (:func:`h2_cover`'s
    #: ``inherited``): with ``pieces`` they cover ``[0, inf]``.
    kept: list[tuple] = field(default_factory=list)
    #: Windows covered anew on a sub-box, and those whose new pieces were kept.
    windows: int = 0
    improved: int = 0
    #: Why the windows of a sub-box stopped early (the deadline, the solve cap), keeping the
    #: inherited pieces on those left: the cover is complete, its bound looser.
    stopped: str = ""

    @property
    def integral(self) -> float:
        if not self.complete:
            return math.inf
        return sum(p.integral for p in self.pieces) + sum(piece_integral(*k) for k in self.kept)

    def effective(self) -> list[tuple]:
        """Every piece bounding the column, ``(lo, hi, level, power)``, in order: what a sub-box
        inherits."""
        return sorted(self.kept + [(p.lo, p.hi, p.level, p.power) for p in self.pieces])


@dataclass
class H2Result:
    """The outcome of :func:`h2_cover`: ``value`` bounds the H2 norm over the box when ``complete``."""

    columns: list[ColumnCover] = field(default_factory=list)
    complete: bool = False
    message: str = ""

    @property
    def solves(self) -> int:
        return sum(c.solves for c in self.columns)

    @property
    def reused(self) -> int:
        """Steps that reused the previous scalings, rescaled (an eigenvalue test, no solve)."""
        return sum(c.reused for c in self.columns)

    @property
    def value(self) -> float:
        if not self.complete:
            return math.inf
        return math.sqrt(sum(c.integral for c in self.columns) / math.pi)

    def certificate(self, structure, n_out: int, n_in: int) -> dict:
        """The ``"h2-cover"`` certificate (:class:`vvbench.certificates.H2Cover`) as JSON."""
        if not self.complete:
            raise ValueError(f"the H2 cover is incomplete ({self.message or 'stopped'}): it certifies nothing")
        return H2Cover.from_pieces(self.value, [c.pieces for c in self.columns], structure, n_out, n_in).to_json()


def strictly_proper_degree(lfr) -> int:
    """The outputs' relative degree (:meth:`vvbench.LFR.relative_degree`), capped at :data:`MAX_POWER`.

    Raises
    ------
    ValueError
        Zero: the feedthrough of the outputs does not vanish, so the H2 norm
        is infinite wherever ``G(inf, delta) != 0`` (at the nominal point
        when its own feedthrough is nonzero).
    """
    k = lfr.relative_degree(MAX_POWER)
    if k < 1:
        A, B, C, D = lfr.interconnection()
        r = lfr.structure.cols
        nominal = np.abs(D[r:, lfr.structure.rows:]).max(initial=0.0)
        why = (f"its nominal feedthrough is nonzero (largest entry {nominal:.3g}): infinite H2 norm" if nominal
               else "its outputs have a feedthrough through the parameter channels: not proper for every value")
        raise ValueError(f"the system is not strictly proper over the box; {why}")
    return k


def h2_cover(lfr, estimate: float, rel: float = REL, deadline: float = math.inf, max_solves: int | None = None,
             dg: DGProblem | None = None, floor_share: float = FLOOR_SHARE, columns=None, inherited=None,
             windows=None) -> H2Result:
    """Certified upper bound of ``sup_delta ||G(., delta)||_2`` over the box of ``lfr``.

    Parameters
    ----------
    lfr : vvbench.LFR
        ``G``: parameter blocks only (a sub-box: ``lfr.restrict(...)``),
        strictly proper for every value (:func:`strictly_proper_degree`).
    estimate : float
        A positive estimate of the norm (the nominal's, or a lower bound):
        the scale of the levels' floor (:data:`FLOOR_SHARE`).
    rel : float
        Relative slack of the levels (:data:`REL`).
    deadline : float
        ``time.monotonic()`` after which the cover stops, incomplete.
    max_solves : int, optional
        D-G solves after which it stops, incomplete.
    dg : DGProblem, optional
        Compiled D-G problem of ``lfr``'s structure with one input column
        (default: one without fallback solver).
    columns : sequence of int, optional
        The input columns to cover (all by default): a part of the work, for
        a worker; the result's ``value`` then bounds only their share of the
        squared norm.
    inherited : mapping of int to list of tuple, optional
        Per input column, pieces ``(lo, hi, level, power)`` proved on a box
        that contains ``lfr``'s (a parent's :meth:`ColumnCover.effective`),
        in order and covering ``[0, inf]``: a sub-box of a branch and bound.
        The column is then covered anew only on its ``windows`` and keeps
        the inherited pieces elsewhere (:attr:`ColumnCover.kept`); the
        result's certificate holds the new pieces only, and is checked with
        the parent's.
    windows : mapping of int to list of tuple, optional
        With ``inherited``: per column, the finite intervals ``(a, b)`` to
        cover anew, each a run of whole inherited pieces (a column not named
        keeps all of its own).  The new pieces of a window replace the
        inherited ones when their integral is smaller; a window whose walk
        fails keeps the inherited ones, and at the deadline or the solve cap
        so do all the windows left (the cover stays complete; the columns'
        :attr:`ColumnCover.stopped` say why).

    Returns
    -------
    H2Result
    """
    if not (estimate > 0 and math.isfinite(estimate)):
        raise ValueError(f"estimate must be a positive finite number, got {estimate!r}")
    if not rel > 0:
        raise ValueError(f"rel must be positive, got {rel!r}")
    k = strictly_proper_degree(lfr)
    n_out, n_in = lfr.shape
    if dg is None or (dg.structure, dg.n_out, dg.n_in) != (lfr.structure, n_out, 1):
        # no fallback solver: where the IPM breaks down the next rung of LADDER is tried, rather
        # than a solve ten times longer that may overrun the deadline
        dg = DGProblem(lfr.structure, n_out, 1, fallback=False)
    w_ref = _reference_frequency(lfr)
    out = H2Result()
    for j in (range(n_in) if columns is None else columns):
        left = None if max_solves is None else max_solves - out.solves
        if inherited is None:
            col = cover_column(lfr[:, j], estimate, k, rel, deadline, left, dg, floor_share, w_ref, n_in)
        else:
            col = _recover_column(lfr[:, j], inherited[j], (windows or {}).get(j, ()), estimate, k, rel,
                                  deadline, left, dg, floor_share, w_ref, n_in)
        col.column = j
        out.columns.append(col)
        if not col.complete:
            out.message = f"column {j + 1}: {col.message}"
            return out
    out.complete = True
    return out


def _recover_column(col, pieces, windows, estimate, k, rel, deadline, max_solves, dg, floor_share, w_ref,
                    n_in) -> ColumnCover:
    """A column of :func:`h2_cover` on a sub-box: the inherited ``pieces``, the ``windows`` covered anew
    where that lowers their integral."""
    pieces = [tuple(float(x) for x in p[:3]) + (int(p[3]),) for p in pieces]
    ends = {p[0] for p in pieces} | {p[1] for p in pieces}
    if not pieces or pieces[0][0] != 0.0 or not math.isinf(pieces[-1][1]) \
            or any(p[1] != q[0] for p, q in zip(pieces, pieces[1:])):
        raise ValueError("the inherited pieces must cover [0, inf] in order, end to start")
    out = ColumnCover(0)
    runs, seen = [], set()
    for a, b in sorted(windows):
        if not (a in ends and b in ends and a < b and math.isfinite(b)):
            raise ValueError(f"window ({a!r}, {b!r}) is not a finite run of whole inherited pieces")
        inside = [i for i, p in enumerate(pieces) if a <= p[0] and p[1] <= b]
        if seen.intersection(inside):
            raise ValueError(f"window ({a!r}, {b!r}) overlaps another")
        seen.update(inside)
        runs.append((a, b, inside))
    replaced = set()
    for a, b, inside in runs:
        left = None if max_solves is None else max_solves - out.solves
        c = cover_column(col, estimate, k, rel, deadline, left, dg, floor_share, w_ref, n_in, window=(a, b))
        out.solves, out.reused, out.windows = out.solves + c.solves, out.reused + c.reused, out.windows + 1
        if not c.complete and c.message.startswith(STOPS):
            # the inherited pieces still bound the sub-box: the windows left keep them
            out.stopped = c.message
            break
        if c.complete and sum(p.integral for p in c.pieces) < sum(piece_integral(*pieces[i]) for i in inside):
            out.pieces += c.pieces
            out.improved += 1
            replaced.update(inside)
    out.kept = [p for i, p in enumerate(pieces) if i not in replaced]
    out.complete = True
    return out


def cover_column(col, estimate, k, rel, deadline, max_solves, dg, floor_share, w_ref, n_in=1,
                 window=None) -> ColumnCover:
    """Pieces bounding ``sup_delta |G(jw, delta)|`` of the one-column LFR ``col`` on ``[0, inf]``.

    From ``x0 = w_ref / 100`` (``w_ref``: the median frequency of the
    nominal ``||G||_F^2``) the walk goes up.  At each end ``e`` it bounds
    ``s^m col`` at ``e`` (``m`` from the nominal slope over the next half
    octave, so that the weighted gain does not rise): with the last
    scalings rescaled where their bound follows the nominal gain's trend
    within ``rel / 2``, else a D-G solve.  The level is
    ``L = sqrt(((1 + rel) a v)^2 + floor(e) e^(2m))`` over that bound ``v``
    (``a`` >= 1: the rise of the nominal gain over the span, at most 2;
    ``floor``: a density of ``|G|^2`` integrating to ``floor_share`` of the
    estimated integral), and its interval comes from the Hamiltonian test;
    the next end is at most ``span`` further.  A piece is kept when its
    excess over the bound at its end, beyond ``(1 + rel)^4`` in the square
    and the floor, is within the budget per piece ``rel x integral /
    (PIECES x columns)``; else the span is divided by 4.  A kept piece lets
    the next span double; one cut short by its own interval's end shrinks
    it by 4 at most.  Every piece must also pass the eigenvalue test at the
    points where a checker samples it (:func:`vvbench.mu.sample_points`).  Below ``x0`` the first interval (or a few more,
    downwards) reaches 0.  The last piece, of power ``m >= 1``, reaches
    infinity once its integral is below the floor's share (or ``rel``) of
    the column's so far.  With ``window = (a, b)``, finite, only ``[a, b]``
    is covered, from ``a`` up (:func:`h2_cover`'s ``windows``).
    """
    cover = ColumnCover(0)
    last = {}  # power -> (frequency, bound, certificate) of the last scalings kept
    sweepers = {m: Sweeper(col.differentiated(m), dg=dg) for m in range(k + 1)}
    total = estimate**2 * math.pi  # the squared norm's integral, all columns
    tau = rel * total / (n_in * PIECES)

    def floor(x):
        """A density of |G|^2 whose integral over [0, inf) is floor_share x total / n_in x pi / 2."""
        return floor_share * total / (n_in * w_ref * (1 + (x / w_ref) ** 2))
    at_centre = _nominal(col)

    def nominal(x):
        return float(np.linalg.norm(freqresp(*at_centre, [x])[0]))

    def power(x):
        # the power whose weighted gain does not rise over the next half octave (a rising weighted
        # gain ends the Hamiltonian intervals early; a falling one lets them run)
        g0, g1 = nominal(x), nominal(1.5 * x)
        if not (g0 > 0 and g1 > 0):
            return min(k, 1) if x > w_ref else 0
        slope = math.log(g1 / g0) / math.log(1.5)
        return int(min(k, max(0, math.floor(-slope + 0.05))))  # 0.05: a slope of -0.99 is -1

    def step(x, m, span):
        """The D-G bound of ``s^m col`` at ``x`` and its interval at the level for ``span``, or why not."""
        sw = sweepers[m]
        if max_solves is not None and cover.solves >= max_solves:
            return f"gave up after {cover.solves} D-G solves at {x:.6g} rad/s"
        if time.monotonic() > deadline:
            return f"deadline: stopped at {x:.6g} rad/s"
        M = sw.matrix(x)
        if (pole := unbounded(M, x)):
            return pole
        why = []
        # ahead: where the nominal gain rises over the span, so may the bound (at most twice);
        # the floor of the squared levels is the density floor(x) of |G|^2, in the units of s^m G
        g = nominal(x)
        ahead = min(2.0, max(1.0, nominal(x + span) / g)) if g > 0 else 1.0
        for c, slack in certificates(sw, M, x, m, why):
            if isinstance(c, str):
                return c
            level = math.sqrt(((1 + slack * rel) * ahead * c.value) ** 2 + floor(x) * x ** (2 * m))
            try:
                iv = sw.interval(x, c, level, (0.0, math.inf))
            except ValueError as exc:
                why.append(f"{c.info.get('method')}: {exc}")
                continue
            last[m] = (x, c.value, c)
            return x, m, c.value, iv
        return f"D-G kernel found no usable bound at {x:.9g} rad/s ({'; '.join(why)})"

    def holds(m, c, lo, hi, level):
        """Whether ``c`` proves ``level`` at the points where a checker tests the piece ``[lo, hi]``
        (:func:`vvbench.mu.sample_points`).  The interval's own test sampled the certificate's
        interval, and a piece is only a part of it: between the samples the LMI is negative
        definite in exact arithmetic, but near a crossing its margin can fall below rounding."""
        sw = sweepers[m]
        pts = sample_points(lo, hi)[1]
        ss = sw.scaled_ss(c.info["scaling"])
        Ms = list(freqresp(*ss, [w for w in pts if math.isfinite(w)]))
        if math.isinf(hi):
            Ms.append(np.asarray(ss[3], complex))
        if not all(np.all(np.isfinite(M)) for M in Ms):
            return False
        at = Certificate(c.structure, c.D, c.G, level, c.kind, c.n_out, c.n_in)
        return bool(np.all(certificate_holds_at(np.asarray(Ms), c.structure, at)))

    def certificates(sw, M, x, m, why):
        """Scalings at ``x`` to try, with their level slack (in units of ``rel``): the last ones of
        power ``m`` rescaled, where their bound follows the nominal gain's trend within rel / 2 (so
        a solve would hardly be lower), then D-G solves (:data:`LADDER`); a string stops."""
        prev = last.get(m)
        if prev is not None:
            px, pv, pc = prev
            c = sw.rescaled(M, pc, x)
            g0, g1 = nominal(px), nominal(x)
            if c is not None and g0 > 0 and g1 > 0 and c.value <= (1 + 0.5 * rel) * pv * (g1 / g0) * (x / px) ** m:
                cover.reused += 1
                yield c, 1.0
        for infl, slack in LADDER:
            sw.deadline = deadline
            try:
                c = sw.solve(M, x, infl)
            except _OutOfTime:
                yield f"deadline: stopped at {x:.6g} rad/s", 0.0
                return
            except (ValueError, np.linalg.LinAlgError) as exc:
                why.append(f"x{infl}: {exc}")
                continue
            finally:
                sw.deadline = math.inf
            cover.solves += 1
            if not math.isfinite(c.value):
                why.append(f"x{infl}: no finite bound")
                continue
            yield c, slack

    def advance(e, reach, span):
        """A bound whose interval contains ``e``: solved at ``e``, else a little below it (inside the
        piece that ends there, as near a lightly damped mode the LMI at ``e`` may have no margin)."""
        why = []
        for back in (0.0, 1e-3, 1e-2, 0.1, 0.5):
            x = e - back * (e - reach)
            q = step(x, power(x), span)
            if isinstance(q, str):
                why.append(q)
                if q.startswith(STOPS):
                    break
                continue
            if q[3].lo <= e < q[3].hi:
                return q
            why.append(f"the interval at {x:.9g} rad/s does not reach {e:.9g} rad/s")
        return why[0] if len(why) == 1 else "; ".join(why[:2])

    def up(reach, p, span, end):
        """Pieces from ``reach`` (``p``: a bound whose interval contains it) to ``end`` (``inf``:
        until the tail reaches infinity)."""
        so_far = sum(pc.integral for pc in cover.pieces)
        while len(cover.pieces) < MAX_PIECES:
            _, m, v, iv = p
            if math.isinf(end) and math.isinf(iv.hi) and m >= 1:
                tail = piece_integral(reach, math.inf, iv.value, m)
                if tail <= max(floor_share * total / n_in, rel * so_far) \
                        and holds(m, iv.certificate, reach, math.inf, iv.value):
                    cover.pieces.append(Piece(reach, math.inf, m, iv.value, iv.certificate))
                    cover.complete = True
                    return
            e = min(iv.hi, reach + span, end)
            q = advance(e, reach, 2 * span)
            if isinstance(q, str):
                if q.startswith(STOPS) or span < 1e-9 * max(reach, 1.0):
                    cover.message = q
                    return
                span /= 4
                continue
            here = iv.value * e**-m
            there = q[2] * e**-q[1]
            # kept when its excess over the bound at its end is within the relative slack, the floor
            # and the budget per piece, a piece that ends at its own interval's end as well: that
            # end need not be where the gain reaches the level
            excess = (here**2 - ((1 + rel) ** 4 * there**2 + 2 * floor(e))) * (e - reach)
            if excess <= tau and holds(m, iv.certificate, reach, e, iv.value):
                piece = Piece(reach, e, m, iv.value, iv.certificate)
                cover.pieces.append(piece)
                so_far += piece.integral
                # a piece cut short by its certificate's own interval says little of the next span
                # (on the benchmark the next certificate's interval often ends 1e-8 rad/s further):
                # a span that followed it would take some twenty doublings to grow back, so it
                # shrinks by 4 at most
                span = 2 * (e - reach) if e < iv.hi else max(span / 4, 2 * (e - reach))
                reach, p = e, q
                if reach >= end:
                    cover.complete = True
                    return
            elif span < 1e-9 * max(reach, 1.0):
                cover.message = f"no piece from {reach:.9g} rad/s passes the checker's sample points"
                return
            else:
                span = (e - reach) / 4
        cover.message = f"{MAX_PIECES} pieces: stopped at {reach:.6g} rad/s"

    def down(x0, p):
        """Pieces from ``x0`` (``p``: its bound) down to 0, in order; whether they reach it."""
        low, q = x0, p
        for _ in range(50):
            _, m, _, iv = q
            lo = max(iv.lo, 0.0)
            # the interval of scalings computed at half the frequency need not reach the piece above
            if iv.hi < low or not holds(m, iv.certificate, lo, low, iv.value):
                # scalings computed nearer the piece above, where this piece must join it
                for f in (0.25, 0.05, 0.01):
                    x = low - f * (low - lo)
                    r = step(x, 0, low - x)
                    if isinstance(r, str):
                        continue
                    lo2 = max(r[3].lo, 0.0)
                    if r[3].hi >= low and holds(r[1], r[3].certificate, lo2, low, r[3].value):
                        q, lo = r, lo2
                        break
                else:
                    cover.message = f"no piece below {low:.9g} rad/s passes the checker's sample points"
                    return False
                _, m, _, iv = q
            cover.pieces.append(Piece(lo, low, m, iv.value, iv.certificate))
            low = lo
            if low <= 0:
                cover.pieces.reverse()
                return True
            q = step(0.5 * low, 0, low)
            if isinstance(q, str):
                cover.message = q
                return False
        cover.message = f"the walk down from {x0:.6g} rad/s did not reach 0"
        return False

    a, b = (0.0, math.inf) if window is None else window
    if a > 0:
        # at the window's start there is no piece below to step back into (advance's retries)
        p = step(a, power(a), (b - a) / 4)
        if isinstance(p, str):
            cover.message = p
        elif not p[3].lo <= a < p[3].hi:
            cover.message = f"the interval at {a:.9g} rad/s does not contain it"
        else:
            up(a, p, (b - a) / 8, b)
        return cover
    # from 0: the D-G problem at 0 rad/s may have no solution; the walk starts above it
    x0 = min(1e-2 * w_ref, 0.5 * b)
    p = step(x0, power(x0), x0)
    if isinstance(p, str):
        cover.message = p
    elif down(x0, p):
        up(x0, p, x0, b)
    return cover


def _nominal(lfr):
    """``(A, B, C, D)`` of ``G`` at the centre of the box (every parameter channel open: delta = 0)."""
    A, B, C, D = lfr.interconnection()
    r, c = lfr.structure.cols, lfr.structure.rows
    return A, B[:, c:], C[r:], D[r:, c:]


def _reference_frequency(lfr) -> float:
    """The median frequency of the nominal ``||G(jw)||_F^2`` (half its integral lies below): the
    scale of the frequencies that matter, from 400 points on a log grid around the nominal poles."""
    ss = _nominal(lfr)
    if not ss[0].size:
        return 1.0
    top = float(max(np.abs(np.linalg.eigvals(ss[0])).max(), 1e-6))
    w = np.geomspace(1e-5 * top, 1e2 * top, 400)
    f = (np.abs(freqresp(*ss, w)) ** 2).sum(axis=(1, 2))
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(w))])
    if not (cum[-1] > 0 and np.isfinite(cum[-1])):
        return top
    return float(w[np.searchsorted(cum, 0.5 * cum[-1])])
