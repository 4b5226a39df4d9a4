"""Covering a frequency band with D-G certificates, without gaps.

The kernel of every certified mu bound in vvbench, public so that any
analyzer can certify a band the way the shipped ones do::

    from vvbench.mu import Sweeper, cover_band, cover_certificate

    sweeper = Sweeper(problem.lft)                    # or an exact sub-box: lfr.restrict(...)
    cover = cover_band(sweeper, problem.band, target=1.001 * lower_bound)
    if cover.complete:                                # cover.value bounds the gain on the band
        certificate = cover_certificate(cover, sweeper.structure, sweeper.n_out, sweeper.n_in)

The harness re-verifies such a certificate from the problem alone (the
``dgcheck`` checker).

A D-G certificate computed at one frequency ``w0`` stays valid on the
largest interval around ``w0`` on which its LMI stays negative definite
(:func:`vvbench.mu.certified_interval`: a Hamiltonian-pencil test, as in
ONERA's SMAC; Ferreres & Biannic, IJRNC 11, 2001; Roos & Biannic, ACC 2010).
:func:`cover_band` walks the band from its lower end: at each frequency it
takes scalings (the previous ones, rescaled, when they still certify the
target value there; else the Osborne scalings; else a D-G solve), extends
them to the largest interval certifying ``max(target, local bound)``, and
continues from that interval's end.  The union of the intervals is the band,
so the largest value certified is an upper bound of the worst-case gain on
the whole band, not only at grid points.

The target is a verified lower bound times ``1 + tol``: the wider the
slack, the wider the intervals and the fewer the solves.

A complete cover's certificate is a ``"dg-intervals"`` record
(:func:`cover_certificate`; the format: :class:`vvbench.certificates.DGIntervals`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from vvbench.mu import (Certificate, DGProblem, FrequencyInterval, certificate_holds_at, certified_interval,
                        channel_scaling, make_certificate, osborne_scaling, scaling_vectors)
from vvbench.numerics import freqresp
from vvbench.certificates import DGIntervals

from .frequency import frequency_basis, frequency_matrix

#: Smallest step, relative to the band width, that a reused certificate must win before a solve.
MIN_REUSE_STEP = 0.02
#: Inflation of the box for the scalings (first try, bounds, see :meth:`Sweeper.solve`).
INFLATION_START, INFLATION_MIN, INFLATION_MAX = 1.1, 1.01, 1.2
#: Inflations of the box tried by a stability cover (mu of ``M11`` at the level ``1/k``), largest first.
STABILITY_INFLATIONS = (2.0, 1.25, 1.05)
#: Channel-wise balancing is used where it shrinks the balanced matrix's norm this many times.
CHANNEL_GAIN = 2.0
#: Hints (scalings of a neighbouring problem) tried per frequency before a solve, the nearest first.
MAX_HINTS = 3
#: Share of the last interval's reach above its frequency by which the next one is computed beyond
#: the covered part: the first, and the largest after successes (x 1.5 each; a miss divides it by 4).
#: Measured on three req2 grid members: 57 -> 41 D-G solves (1.0), 39 (1.5).
LOOK_AHEAD, MAX_LOOK_AHEAD = 1.0, 1.5
#: Share of its length by which an interval's end is kept inside the crossing that ends it.
CROSSING_MARGIN = 1e-4
#: Maximum number of intervals of one cover (a guard against stalling at a crossing).
MAX_INTERVALS = 2000
#: Frequency-parameter covers (``cover_band(frequency=True)``): the first interval tried is the band
#: divided by FIRST_PIECES; an interval proved lets the next be GROWTH times longer, one not proved is
#: halved, down to MIN_PIECE of the band, below which one step of the Hamiltonian walk is taken.
#: Measured on Req2 loop 1, optimal gains, a box of 1/16 of every range: the whole band [0, 12]
#: fails in the solver (60 to 90 s), its halves are proved (1.1017, 1.3987) in 8 to 10 s each.
FIRST_PIECES, GROWTH, MIN_PIECE = 2, 2.0, 1.0 / 64
#: Margins of a frequency-parameter interval's LMI, for a checker that bounds its own rounding
#: errors (on Req2 about 3e-4 of the LMI's terms, where the scalings of the optimum leave 1e-7):
#: the scalings are solved for the box and the interval inflated by 1 + FREQUENCY_INFLATION (a
#: margin in the uncertainty channels, as Sweeper.solve), and the value is the smallest they
#: prove times 1 + FREQUENCY_SLACK (a margin in the performance channels).
FREQUENCY_INFLATION, FREQUENCY_SLACK = 1e-3, 1e-3


@dataclass
class Cover:
    """The outcome of :func:`cover_band`.

    ``complete`` is True when the intervals cover the whole band; then
    ``value`` (the largest value certified) bounds the worst-case gain on it.
    """

    band: tuple[float, float]
    intervals: list[FrequencyInterval] = field(default_factory=list)
    complete: bool = False
    solves: int = 0
    reused: int = 0
    message: str = ""
    #: where a cover with ``stop_above`` stopped: the local bound that exceeded the target (else nan)
    above: float = math.nan

    @property
    def value(self) -> float:
        return max((iv.value for iv in self.intervals), default=math.inf) if self.complete else math.inf

    def peak(self) -> float:
        """Frequency at which the largest value was certified."""
        return max(self.intervals, key=lambda iv: iv.value).certificate.info.get("w0", math.nan)


class Sweeper:
    """D-G certificates of one LFR's worst-case gain, frequency by frequency.

    Parameters
    ----------
    lfr : vvbench.LFR
        The uncertain system (parameter blocks only: theta closed for a grid
        member, or present for the full set).
    dg : DGProblem, optional
        A compiled D-G problem of the same structure to share (e.g. between
        the members of a grid).
    stability : bool
        Certify robust stability instead of a gain: mu of the uncertainty
        loop ``M11(jw)`` alone (certificates of kind ``"mu"``, the
        performance channels dropped).  ``mu(M11(jw)) < 1`` on the whole
        box and at every ``w`` in ``[0, inf]`` means that no closed-loop
        pole crosses the imaginary axis (nor escapes through infinity) over
        the box (the zero-exclusion argument of Packard & Doyle, Automatica
        29(1), 1993, sec. 9; Zhou, Doyle & Glover, *Robust and Optimal
        Control*, 1996, thm. 11.8).  A solve with the box inflated by ``k``
        is the LMI at the level ``1/k``
        (:meth:`vvbench.mu.DGProblem.at_level`).
    """

    def __init__(self, lfr, dg: DGProblem | None = None, stability: bool = False):
        self.lfr = lfr
        self.structure = lfr.structure
        self.kind = "mu" if stability else "gain"
        self.n_out, self.n_in = (0, 0) if stability else lfr.shape
        self.ss = lfr.interconnection()
        if stability:
            # M11 is (structure.cols x structure.rows), as check_matrix expects
            r, c, (A, B, C, D) = self.structure.rows, self.structure.cols, self.ss
            self.ss = (A, B[:, :r], C[:c], D[:c, :r])
        #: the poles of M(s), which end every interval (computed once for all of them)
        self.poles = np.linalg.eigvals(self.ss[0]) if self.ss[0].size else np.zeros(0)
        if dg is None or (dg.structure, dg.n_out, dg.n_in) != (self.structure, self.n_out, self.n_in):
            dg = DGProblem(self.structure, self.n_out, self.n_in)
        self.dg = dg
        #: no D-G solve starts unless the longest one so far still fits before it
        self.deadline = math.inf
        self._longest_solve = 0.0
        self._longest_frequency_solve = 0.0
        #: compiled D-G problems of the augmented structures, by their frequency blocks
        self._frequency_dg = {}

    def matrix(self, w: float) -> np.ndarray:
        M = self.lfr.frequency_lft([w])[1][0]
        return M[: self.structure.cols, : self.structure.rows] if self.kind == "mu" else M

    def channel_scales(self, d):
        """Row and column scale vectors of ``T_l M T_r^-1`` for the per-block scalings ``d``."""
        return scaling_vectors(self.structure, d, self.n_out, self.n_in)

    def scaled(self, M, d):
        """``T_l M T_r^-1`` with ``T = blkdiag(d_i I)``: an exact similarity commuting with Delta."""
        return _scaled(M, d, self.structure, self.n_out, self.n_in)

    def scaled_ss(self, d):
        A, B, C, D = self.ss
        r, c = self.channel_scales(d)
        return A, B / c[None, :], r[:, None] * C, r[:, None] * D / c[None, :]

    def rescaled(self, M, cert, w):
        """The scalings of ``cert`` with their best common factor at ``M`` (cheap: no solver)."""
        d = cert.info["scaling"]
        try:
            with np.errstate(all="ignore"):
                c = make_certificate(self.scaled(M, d), self.structure, cert.D, cert.G, self.kind, self.n_out,
                                     self.n_in, method="reused", w0=w, scaling=d)
        except (ValueError, np.linalg.LinAlgError):
            return None
        return c if math.isfinite(c.value) else None

    def solve(self, M, w, inflation: float = 1.0, balance=None):
        """D-G scalings at ``w`` solved for the box inflated by ``inflation``.

        ``balance``: the scalings of :func:`_balance` at ``M`` when the
        caller has them already (None: computed here).

        The scalings are those of the balanced matrix ``T_l M T_r^-1``
        (channel-wise Osborne scales ``d`` in ``info["scaling"]``, kept with
        the certificate): the entries of this problem's ``M`` span ten
        decades (Req1: ``M12 ~ 1e-8``, ``M21 ~ 1e3``), and scalings of ``M``
        itself would be too large for the eigenvalue test to certify them.

        The optimal scalings of the box itself leave the LMI singular in the
        uncertainty channels (only the performance level gets the slack of a
        target above the optimum), so their interval is often tiny.  Scalings
        ``(D, G)`` proving a bound for the box inflated by ``k`` (the rows of
        ``z`` times ``k``) give ``(k^2 D, k G)`` for the box itself, with the
        margin ``(k^2 - 1) D`` in those channels.
        """
        if time.monotonic() + 1.2 * self._longest_solve > self.deadline:
            raise _OutOfTime
        t0 = time.monotonic()
        d = _balance(M, self.structure, self.n_out, self.n_in) if balance is None else balance
        if d is None:
            d = [np.ones(1)] * len(self.structure)
        Ms = self.scaled(M, d)
        if self.kind == "mu":  # mu <= 1/k for the box is mu <= 1 for the box inflated by k
            c = self.dg.at_level(Ms, 1.0 / inflation).certificate
            self._longest_solve = max(self._longest_solve, time.monotonic() - t0)
            return Certificate(c.structure, c.D, c.G, c.value, "mu", 0, 0,
                               {**c.info, "w0": w, "inflation": inflation, "scaling": d})
        Mk = Ms.copy()
        Mk[: self.structure.cols] *= inflation
        ub = self.dg.upper_bound(Mk)
        self._longest_solve = max(self._longest_solve, time.monotonic() - t0)
        c = ub.certificate
        D = [inflation**2 * x for x in c.D]
        G = [None if g is None else inflation * g for g in c.G]
        with np.errstate(all="ignore"):
            return make_certificate(Ms, self.structure, D, G, "gain", self.n_out, self.n_in,
                                    method=c.info.get("method"), w0=w, status=ub.status,
                                    inflation=inflation, scaling=d)

    def solve_on(self, lo: float, hi: float) -> FrequencyInterval:
        """D-G scalings that bound the gain on the whole of ``[lo, hi]`` at once.

        The frequency is a repeated real parameter of the interval
        (:mod:`vvbench.mu.frequency`: Ferreres & Biannic, ACC 1998): one
        solve of the augmented structure, in the modal basis with the states
        the interval moves most in one full block.  The certificate's
        structure is the augmented one; its ``info`` holds the basis
        (``"frequency"``: a :class:`~vvbench.certificates.FrequencyBlocks`),
        the balancing (``"scaling"``) and ``"w0"``, the interval's middle.

        Raises
        ------
        ValueError
            The solver found no usable scalings (or, for a stability
            sweeper, the interval is not finite: not supported).
        """
        if self.kind != "gain":
            raise ValueError("frequency-parameter intervals certify a gain; this sweeper certifies stability")
        if time.monotonic() + 1.2 * self._longest_frequency_solve > self.deadline:
            raise _OutOfTime
        t0 = time.monotonic()
        fb = frequency_basis(self.ss[0], lo, hi)
        aug = fb.structure(self.structure)
        dg = self._frequency_dg.get(fb.groups)
        if dg is None:  # no fallback solver: a failed interval is split, not solved again 10x slower
            dg = self._frequency_dg[fb.groups] = DGProblem(aug, self.n_out, self.n_in, fallback=False)
        M = frequency_matrix(self.ss, lo, hi, fb.basis)
        d = _balance(M, aug, self.n_out, self.n_in)
        if d is None:
            d = [np.ones(1)] * len(aug)
        Ms = _scaled(M, d, aug, self.n_out, self.n_in)
        k = 1 + FREQUENCY_INFLATION
        Mk = Ms.copy()
        Mk[: aug.cols] *= k
        try:
            ub = dg.upper_bound(Mk)
        finally:
            self._longest_frequency_solve = max(self._longest_frequency_solve, time.monotonic() - t0)
        c = ub.certificate
        if c is None or not math.isfinite(c.value):
            raise ValueError(f"no usable scalings on [{lo:.9g}, {hi:.9g}] rad/s ({ub.status})")
        with np.errstate(all="ignore"):
            cert = make_certificate(Ms, aug, [k**2 * x for x in c.D], [None if g is None else k * g for g in c.G],
                                    "gain", self.n_out, self.n_in,
                                    method="frequency-parameter", w0=0.5 * (lo + hi), status=ub.status,
                                    scaling=d, frequency=fb)
        if not math.isfinite(cert.value):
            raise ValueError(f"the scalings on [{lo:.9g}, {hi:.9g}] rad/s prove no finite value")
        cert = dataclasses.replace(cert, value=cert.value * (1 + FREQUENCY_SLACK))
        return FrequencyInterval(float(lo), float(hi), cert.value, cert)

    def interval(self, w, cert, target, band) -> FrequencyInterval:
        """The interval of ``cert`` around ``w``, clipped to ``band`` and to where a checker can confirm it.

        Between the crossings of :func:`~vvbench.mu.certified_interval` the
        LMI is negative definite in exact arithmetic, but far from ``w`` (in
        coordinates balanced at ``w``) it can come too close to singular for
        an eigenvalue test with a rounding margin; the interval is shrunk
        towards ``w`` (a sub-interval is as true) until the test passes at
        its sample points.
        """
        ss = self.scaled_ss(cert.info["scaling"])
        iv = certified_interval(ss, w, cert, max(target, cert.value), method="hamiltonian", poles=self.poles)
        # At a crossing the LMI is singular, and a crossing is located only to the accuracy of an
        # eigenvalue (measured: 2e-6 rad/s at 10 rad/s between the Hamiltonian and the QZ pencil):
        # the ends are kept inside the crossings and tested.
        lo = max(iv.lo + CROSSING_MARGIN * (w - iv.lo) if math.isfinite(iv.lo) else iv.lo, band[0])
        hi = min(iv.hi - CROSSING_MARGIN * (iv.hi - w) if math.isfinite(iv.hi) else iv.hi, band[1])
        at = Certificate(cert.structure, cert.D, cert.G, iv.value, self.kind, self.n_out, self.n_in)
        for _ in range(30):
            # The ends are tested too: an end of the band may itself be a crossing (w = 0 for a
            # real parameter whose G term vanishes there), and the other ends are near one.
            ends = [x for x in (lo, hi) if math.isfinite(x)]
            if math.isinf(hi):  # up to infinity: decades above w, and M(j inf) = D itself
                xs = [lo + t * (w - lo) for t in DGIntervals.samples] + ends + list(
                    np.geomspace(max(w, 1e-3), 1e8 * max(w, 1.0), 17))
                Ms = list(freqresp(*ss, xs)) + [np.asarray(ss[3], complex)]
                xs = xs + [math.inf]
            else:
                xs = [0.5 * (lo + hi)] + [lo + t * (hi - lo) for t in DGIntervals.samples] + ends
                Ms = freqresp(*ss, xs)
            holds = certificate_holds_at(np.asarray(Ms), self.structure, at)
            bad = [x for x, ok in zip(xs, holds) if not ok]
            if not bad:
                return FrequencyInterval(lo, hi, iv.value, cert)
            # an end alone too close to its crossing moves in by 1 %, a failure inside halves the side
            above, below = [x for x in bad if x > w], [x for x in bad if x <= w]
            if above:
                hi = w + (0.99 if above == [hi] else 0.5) * ((hi if math.isfinite(hi) else min(above)) - w)
            if below:
                lo = w - (0.99 if below == [lo] else 0.5) * (w - lo)
        raise ValueError(f"the LMI has no margin near {w:.9g} rad/s")


def cover_band(sweeper: Sweeper, band, target: float, deadline: float = math.inf,
               hints=(), on_excess=None, max_failures: int | None = None,
               max_solves: int | None = None, frequency: bool | str = False,
               stop_above: bool = False, inflation: float | None = None) -> Cover:
    """Cover ``band`` with certified intervals of value ``max(target, local bound)``.

    Each interval is a D-G certificate extended around its frequency by the
    Hamiltonian-pencil test (Ferreres and Biannic, IJRNC 11, 2001; Roos and
    Biannic, ACC 2010), the band walked from its lower end (module docstring).

    Parameters
    ----------
    sweeper : Sweeper
    band : (wmin, wmax)
        ``wmax`` may be ``inf`` (a stability cover reaches it with an
        interval whose Hamiltonian test finds no crossing above its start).
    target : float
        The value to certify everywhere (a lower bound times ``1 + tol``;
        for a stability sweeper, a mu level below 1).
    deadline : float
        ``time.monotonic()`` after which the cover stops, incomplete.
    hints : iterable of Certificate
        Scalings to try before solving (e.g. a neighbouring grid member's,
        or a parent box's in a branch and bound).
    on_excess : callable, optional
        ``on_excess(w, M, value) -> new target or None``, called when the
        local bound at ``w`` exceeds the target: a chance to raise the lower
        bound there (a local worst-case search) and with it the target.
    max_failures : int, optional
        Give up (incomplete) after this many D-G solves that gave no usable
        scalings: in a branch and bound, a box whose cover fails is split
        anyway, and retries on a large box cost seconds each.
    max_solves : int, optional
        Give up (incomplete) before the D-G solve that would exceed this
        many: where the worst case of a box lies just below the target the
        intervals shrink without end (measured on Req2 loop 2: one box's cover
        took 139 solves, 113 s, and failed); its parts are easier.
    frequency : {False, True, "fallback"}
        False: the pointwise walk alone.  True: cover with frequency-parameter
        intervals (:meth:`Sweeper.solve_on`:
        one solve certifies a whole interval, through lightly damped modes
        too), from the band's lower end: an interval proved below the
        target is kept and the next one tried :data:`GROWTH` times longer;
        one that is not is halved, down to :data:`MIN_PIECE` of the band,
        below which one interval of the pointwise walk is taken (so the
        cover always advances, at the local bound where that exceeds the
        target).  A solve here costs about twenty pointwise ones on Req2 (the
        LMI is twice as large), so this pays where pointwise intervals are
        short: near a resonance, with a target close to the local peak.
        ``"fallback"``: the pointwise walk first (within ``max_solves``);
        if it stops incomplete, the parts of the band it left uncovered by
        frequency-parameter intervals, within ``max_solves`` more solves.
    stop_above : bool
        Give up (incomplete) at the first frequency whose local bound, the
        solve of the box itself (not of an inflated box), exceeds the
        target, and record that bound in
        :attr:`Cover.above`.  For a caller that needs the target on the whole
        band (a proof that a box satisfies a requirement), the rest of the
        walk cannot help: no interval through that frequency certifies less
        than its D-G bound there.  Without it the walk goes on at the local
        bound (the cover's value then bounds the worst-case gain).
    inflation : float, optional
        The inflation of the box the first solve of a gain cover tries
        (default :data:`INFLATION_START`; ``1``: the box itself).  The
        inflated boxes' scalings hold on longer intervals, but where the
        box's own bound is within their excess of the target each inflated
        rung is a solve that fails: a box whose parent's cover failed just
        above the target is better started at the box itself.

    Notes
    -----
    Poles of ``M(s)`` on the imaginary axis end an interval
    (:func:`~vvbench.mu.certified_interval`); the next frequency is then the
    pole itself, where ``M`` is not finite: the cover stops there,
    incomplete, with a message naming the pole (the gain is unbounded).
    """
    wmin, wmax = float(band[0]), float(band[1])
    if not (0 <= wmin < wmax):  # NaN fails too
        raise ValueError(f"band must satisfy 0 <= wmin < wmax (wmax may be inf), got [{band[0]!r}, {band[1]!r}]")
    out = Cover((wmin, wmax))
    hints = list(hints)
    # the scale of the steps; on [wmin, inf) (a stability cover) that of the frequencies near wmin
    width = max(wmax - wmin, 1e-12) if math.isfinite(wmax) else max(1.0, wmin)
    if inflation is not None and not (isinstance(inflation, (int, float)) and math.isfinite(inflation) and inflation >= 1.0):
        raise ValueError(f"inflation must be a finite number >= 1 (1: the box itself), got {inflation!r}")
    start = (STABILITY_INFLATIONS[0] if sweeper.kind == "mu"
             else INFLATION_START if inflation is None else float(inflation))
    state = {"target": target, "prev": None, "inflation": start, "failures": 0}

    def step(w):
        """The interval at ``w``, or a message why there is none."""
        M = sweeper.matrix(w)
        if (pole := unbounded(M, w)):
            return pole
        prev = state["prev"]
        balance = _balance(M, sweeper.structure, sweeper.n_out, sweeper.n_in)  # once per frequency: for the reuse and for every solve
        iv = _reuse(sweeper, M, w, prev, hints, state["target"], width, band, balance)
        if iv is not None:
            out.reused += 1
            return iv
        best, tried, own = None, [], None  # own: the interval of the ladder's last rung (the box itself)
        ladder = (_inflations(state["inflation"]) if sweeper.kind == "gain"
                  else [x for x in STABILITY_INFLATIONS if x <= state["inflation"]])
        for k in ladder:
            if max_failures is not None and state["failures"] >= max_failures:
                tried.append(f"gave up after {max_failures} failed D-G solves")
                break
            if max_solves is not None and out.solves >= max_solves:
                tried.append(f"gave up after {max_solves} D-G solves")
                break
            try:
                c = sweeper.solve(M, w, k, balance)
            except (ValueError, np.linalg.LinAlgError) as exc:
                tried.append(f"x{k:.4g}: {type(exc).__name__}: {exc}")
                state["failures"] += 1
                continue
            out.solves += 1
            if not math.isfinite(c.value):
                tried.append(f"x{k:.4g}: no finite bound ({c.info.get('status')})")
                state["failures"] += 1
                continue
            if c.value > state["target"] and on_excess is not None:
                new = on_excess(w, M, c.value)
                if new is not None and new > state["target"]:
                    state["target"] = new
            try:
                iv = sweeper.interval(w, c, state["target"], band)
            except ValueError as exc:
                tried.append(f"x{k:.4g}: {exc}")
                continue
            if best is None or iv.value < best.value:
                best = iv
            if k == ladder[-1]:
                own = iv
            if c.value <= state["target"]:
                if sweeper.kind == "mu":  # next time one rung higher: the widest intervals
                    state["inflation"] = max([x for x in STABILITY_INFLATIONS if x <= 1.3 * k] or [k])
                else:
                    state["inflation"] = min(INFLATION_MAX, 1 + 2 * (k - 1)) if k > 1 else INFLATION_MIN
                break
        if best is None:
            return f"D-G kernel found no usable bound at {w:.9g} rad/s ({'; '.join(tried)})"
        # only the box's own solve shows the local bound: an inflated rung's may exceed the target where
        # the box's would not (the ladder can give up before reaching it)
        if stop_above and own is not None and own.value > state["target"]:
            raise _Above(w, own.value)
        return best


    sweeper.deadline = deadline
    try:
        if frequency not in (False, True, "fallback"):
            raise ValueError(f"frequency must be False, True or 'fallback', got {frequency!r}")
        if frequency and not math.isfinite(wmax):
            raise ValueError(f"a frequency-parameter cover needs a finite band, got [{wmin:.6g}, {wmax}]")
        if frequency is True:
            gaps = [(wmin, wmax)]
        else:
            out = _walk(out, step, wmin, wmax, width, state, deadline)
            if out.complete or not frequency or out.message.startswith("pole"):
                return out
            gaps = _gaps(out.intervals, wmin, wmax)
        cap = None if max_solves is None else out.solves + max_solves
        why = out.message
        for a, b in gaps:
            if not _frequency_walk(out, sweeper, step, a, b, width, state, deadline, cap):
                out.message = f"{why}; then frequency intervals: {out.message}" if why else out.message
                return out
        out.intervals.sort(key=lambda iv: iv.lo)
        out.complete, out.message = True, ""
        return out
    except _OutOfTime:
        out.message = "deadline: no time left for another D-G solve"
        return out
    except _Above as exc:
        w, out.above = exc.args
        out.message = f"the local bound {out.above:.9g} at {w:.9g} rad/s exceeds the target {state['target']:.9g}"
        return out
    finally:
        sweeper.deadline = math.inf  # the guard belongs to this cover only


class _OutOfTime(Exception):
    """A D-G solve (not interruptible) would end after the deadline."""


class _Above(Exception):
    """``(w, value)``: the local bound at ``w`` exceeds the target of a cover with ``stop_above``."""


def _walk(out, step, wmin, wmax, width, state, deadline):
    # The first point just above wmin, where the D-G kernel is better conditioned (at
    # w = 0 the Osborne scalings of M(0) can overflow); then walk up, and down if needed.
    iv = step(wmin + 1e-2 * width)
    if not isinstance(iv, FrequencyInterval):
        out.message = iv
        return out
    out.intervals.append(iv)
    for up in (True, False):
        state["prev"] = iv.certificate
        last = iv
        reach = iv.hi if up else iv.lo  # the band is covered from the first interval to here
        ahead = LOOK_AHEAD
        while (reach < wmax) if up else (reach > wmin):
            if time.monotonic() > deadline or len(out.intervals) >= MAX_INTERVALS:
                out.message = f"deadline or {MAX_INTERVALS} intervals: stopped at {reach:.6g} rad/s"
                return out
            nxt = None
            if up and ahead > 0:
                # Scalings are best near the frequency they are computed at, and an interval
                # reaches about as far below it as above: computed beyond the covered part (by a
                # share of the last interval's reach above its own frequency), the next interval
                # overlaps the covered part less.  It must still reach back to it.
                x = min(reach + ahead * max(last.hi - _w0(last), 0.0), wmax)
                if x > reach:
                    got = step(x)
                    if isinstance(got, FrequencyInterval) and got.lo <= reach < got.hi:
                        nxt, ahead = got, min(MAX_LOOK_AHEAD, 1.5 * ahead)
                    else:
                        if isinstance(got, FrequencyInterval):
                            out.intervals.append(got)  # certified all the same: it may close the gap later
                        ahead = ahead / 4 if ahead > LOOK_AHEAD / 16 else 0.0
            if nxt is None:
                nxt = _take(out, _advance(step, reach, up, width), state)
                if nxt is None:
                    return out
            else:
                _take(out, nxt, state)
            last = nxt
            reach = _reach(out.intervals, reach, up)
    out.intervals.sort(key=lambda iv: iv.lo)
    out.complete = True
    return out


def unbounded(M, w) -> str:
    """Why ``M = M(jw)`` has no bound (a pole of ``M(s)`` on the imaginary axis), or ``""``."""
    if not np.all(np.isfinite(M)) or np.abs(M).max() > 1e12:
        return f"pole of M(s) on the imaginary axis at {w:.9g} rad/s: unbounded gain"
    return ""


def _take(out, got, state):
    """Append the interval ``got`` to the cover and keep its scalings for the next step; where
    ``got`` is a message instead (no interval), set it as the cover's and return None."""
    if not isinstance(got, FrequencyInterval):
        out.message = got
        return None
    out.intervals.append(got)
    state["prev"] = got.certificate
    return got


def _gaps(intervals, wmin, wmax):
    """The parts of ``[wmin, wmax]`` that no interval covers, in order."""
    out, reach = [], wmin
    for iv in sorted(intervals, key=lambda iv: iv.lo):
        if iv.lo > reach:
            out.append((reach, min(iv.lo, wmax)))
        reach = max(reach, iv.hi)
        if reach >= wmax:
            break
    if reach < wmax:
        out.append((reach, wmax))
    return [(a, b) for a, b in out if b > a]


def _frequency_walk(out, sweeper, step, wmin, wmax, width, state, deadline, max_solves):
    """The walk of ``cover_band(frequency=...)`` on ``[wmin, wmax]`` (see there): True when it is
    covered (the intervals appended to ``out``), else False with ``out.message`` saying why.
    ``max_solves`` caps ``out.solves``; steps are relative to ``width``, the whole band's."""
    reach, span = wmin, min(wmax - wmin, width / FIRST_PIECES)
    while reach < wmax:
        if time.monotonic() > deadline or len(out.intervals) >= MAX_INTERVALS:
            out.message = f"deadline or {MAX_INTERVALS} intervals: stopped at {reach:.6g} rad/s"
            return False
        if span >= MIN_PIECE * width:
            if max_solves is not None and out.solves >= max_solves:
                out.message = f"gave up after {out.solves} D-G solves at {reach:.6g} rad/s"
                return False
            hi = reach + span
            if hi > wmax - 0.25 * span:  # no sliver left for a last interval
                hi = wmax
            try:
                iv = sweeper.solve_on(reach, hi)
            except (ValueError, np.linalg.LinAlgError):
                iv = None
            out.solves += 1
            if iv is not None and iv.value <= state["target"]:
                out.intervals.append(iv)
                reach, span = hi, GROWTH * (hi - reach)
            else:
                span = 0.5 * (hi - reach)
            continue
        # too short for a frequency interval here: one pointwise interval from the covered end
        nxt = _take(out, _advance(step, reach, True, width), state)
        if nxt is None:
            return False
        # frequency intervals again once pointwise ones grow past their shortest
        reach, span = min(nxt.hi, wmax), 2 * (min(nxt.hi, wmax) - reach)
    return True


def _w0(iv):
    """The frequency an interval's certificate was computed at (its middle if unknown)."""
    w0 = iv.certificate.info.get("w0")
    return 0.5 * (iv.lo + iv.hi) if w0 is None or not math.isfinite(w0) else float(w0)


def _reach(intervals, reach, up):
    """How far the intervals cover the band contiguously from ``reach`` (upwards if ``up``)."""
    moved = True
    while moved:
        moved = False
        for iv in intervals:
            if up and iv.lo <= reach < iv.hi:
                reach, moved = iv.hi, True
            elif not up and iv.lo < reach <= iv.hi:
                reach, moved = iv.lo, True
    return reach


def _advance(step, w, up, width):
    """An interval that contains ``w`` and goes beyond it (upwards if ``up``).

    Solved at ``w`` first; where the D-G kernel finds no usable scalings
    there (near a lightly damped mode, say), at points a little inside the
    part already covered, whose intervals may reach past ``w``.
    """
    why = []
    for shift in (0.0, 1e-4, 1e-3, 1e-2):
        x = w - shift * width if up else w + shift * width
        iv = step(x)
        if not isinstance(iv, FrequencyInterval):
            why.append(iv)
            continue
        if (iv.lo <= w < iv.hi) if up else (iv.lo < w <= iv.hi):
            return iv
        why.append(f"the interval at {x:.9g} rad/s does not pass {w:.9g} rad/s")
    return "; ".join(why)


def _inflations(start):
    """Inflations of the box to try, from ``start`` down to 1 (the box itself)."""
    out, k = [], start
    while k > INFLATION_MIN:
        out.append(k)
        k = 1 + (k - 1) / 8
    return out + [1.0]


def _scaled(M, d, structure, n_out, n_in):
    """``T_l M T_r^-1`` for the per-block (or per-channel) scalings ``d``."""
    r, c = scaling_vectors(structure, d, n_out, n_in)
    return r[:, None] * M / c[None, :]


def _balance(M, structure, n_out, n_in):
    """Osborne scalings of ``M``, one per block or per channel, None if degenerate.

    Channel-wise balancing (:func:`vvbench.mu.channel_scaling`) where it
    makes the balanced matrix at least :data:`CHANNEL_GAIN` times smaller in
    norm (the full set's rotation block: 35 -> 0.2 at 0.12 rad/s), else one
    scale per block: on a grid member both are as well conditioned, and the
    block-wise coordinates were measured to need fewer D-G solves per band
    (req2/grid72: 271 against 370).
    """
    def ok(d):
        return all(np.all(np.isfinite(x)) and np.all(x > 0) for x in d)

    with np.errstate(all="ignore"):
        blockwise = [np.atleast_1d(x) for x in osborne_scaling(M, structure, n_out, n_in)][:len(structure)]
        channelwise = channel_scaling(M, structure, n_out, n_in)
        cands = [d for d in (blockwise, channelwise) if ok(d)]
        if not cands:
            return None
        norms = [np.linalg.norm(_scaled(M, d, structure, n_out, n_in), 2) for d in cands]
    if len(cands) == 2 and norms[1] * CHANNEL_GAIN < norms[0]:
        return channelwise
    return cands[0]


def _reuse(sweeper: Sweeper, M, w, prev, hints, target, width, band, d):
    """An interval from known scalings that certify ``target`` at ``w`` and win a useful step.

    ``prev`` is the previous interval's certificate (or None), ``hints``
    those of a neighbouring member's or the parent box's cover: of these the
    :data:`MAX_HINTS` computed nearest to ``w`` are tried, since scalings
    follow the frequency and each try costs an eigenvalue test and a
    Hamiltonian pencil, about half a D-G solve.  ``d``: :func:`_balance` at
    ``M`` (or None).
    """
    # frequency-parameter scalings belong to another (augmented) structure
    hints = [c for c in hints if c.structure == sweeper.structure]
    near = sorted(hints, key=lambda c: abs(c.info.get("w0", math.inf) - w))[:MAX_HINTS]
    candidates = ([prev] if prev is not None and prev.structure == sweeper.structure else []) + near
    if d is not None:  # the balanced matrix with unit D, G = 0
        candidates.append(Certificate(sweeper.structure, tuple(np.eye(b.rows, dtype=complex) for b in sweeper.structure),
                                      (None,) * len(sweeper.structure), math.inf, sweeper.kind, sweeper.n_out,
                                      sweeper.n_in, {"scaling": d}))
    best = None
    for cert in candidates:
        c = sweeper.rescaled(M, cert, w)
        if c is None or not c.value <= target:
            continue
        try:
            iv = sweeper.interval(w, c, target, band)
        except ValueError:
            continue
        if best is None or iv.hi > best.hi:
            best = iv
        if best.hi - w >= MIN_REUSE_STEP * width:
            return best
    return None


# ---------------------------------------------------------------- JSON form ----

def cover_certificate(cover: Cover, structure, n_out: int, n_in: int) -> dict:
    """The ``"dg-intervals"`` certificate (:class:`vvbench.certificates.DGIntervals`) of a complete
    cover, as JSON, its intervals clipped to the band.

    Parameters
    ----------
    cover : Cover
        A result of :func:`cover_band` whose intervals cover its band (``cover.complete``).
    structure : BlockStructure
        The uncertainty blocks the scalings are for.
    n_out, n_in : int
        Outputs and inputs of the performance channels (``0, 0`` for mu).

    Returns
    -------
    dict
        The certificate's JSON, which a checker re-verifies from the problem alone.

    Raises
    ------
    ValueError
        The cover is incomplete: it certifies nothing.
    """
    if not cover.complete:
        raise ValueError(f"the cover of [{cover.band[0]:.6g}, {cover.band[1]:.6g}] rad/s is incomplete "
                         f"({cover.message or 'stopped'}): it certifies nothing")
    return DGIntervals.from_intervals(cover.band, cover.intervals, structure, n_out, n_in).to_json()
