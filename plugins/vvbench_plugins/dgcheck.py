"""``dgcheck``: an independent checker of ``"dg-intervals"`` certificates (D-G scalings on frequency intervals).

It knows nothing of the analyzer that produced the certificate; from the
problem alone it rebuilds ``M(s)`` (:meth:`vvbench.LFR.interconnection`) and
checks that:

1. the structure and channels are the problem's, the intervals cover its
   band without gaps, and the result's upper bound is at least every
   interval's value;
2. on each interval, the scalings ``(D, G)`` (in the balanced coordinates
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

import numpy as np

from vvbench import hookimpl
from vvbench.certificates import CertificateError, DGBoxes, DGIntervals
from vvbench.mu import Certificate, certified_interval, check_certificate, frequency_matrix, scaling_vectors
from vvbench.numerics import freqresp

KIND = DGIntervals.kind


class Rejected(Exception):
    pass


def _structure(cert: DGIntervals, problem):
    if cert.structure != problem.lft.structure:
        raise Rejected(f"structure {cert.structure!r} is not the problem's {problem.lft.structure!r}")
    if (cert.n_out, cert.n_in) != problem.lft.shape:
        raise Rejected(f"channels {(cert.n_out, cert.n_in)} are not the problem's {problem.lft.shape}")
    return cert.structure


def _scaled(problem, d, structure):
    A, B, C, D = problem.lft.interconnection()
    rows, cols = scaling_vectors(structure, d, *problem.lft.shape)
    return A, B / cols[None, :], rows[:, None] * C, rows[:, None] * D / cols[None, :]


#: Largest condition number of a frequency interval's state basis that the check accepts.
MAX_BASIS_COND = 1e10


def _frequency_matrix(problem, iv, k):
    """The constant ``M_w`` of a frequency-parameter interval (module docstring) from the problem's state space."""
    ss = problem.lft.interconnection()
    n = ss[0].shape[0]
    T = np.asarray(iv.frequency.basis, complex)
    if T.shape != (n, n):
        raise Rejected(f"interval {k}: its state basis is {T.shape}, the problem has {n} states")
    cond = np.linalg.cond(T)
    if not cond < MAX_BASIS_COND:
        raise Rejected(f"interval {k}: its state basis is singular or nearly (condition {cond:.3g})")
    return frequency_matrix(ss, iv.lo, iv.hi, T)


def _check_frequency_interval(problem, structure, iv, k):
    n_out, n_in = problem.lft.shape
    aug = iv.frequency.structure(structure)
    rows, cols = scaling_vectors(aug, iv.scaling, n_out, n_in)
    M = rows[:, None] * _frequency_matrix(problem, iv, k) / cols[None, :]
    cert = Certificate(aug, iv.D, iv.G, iv.value, "gain", n_out, n_in)
    try:
        ok, _ = check_certificate(M, aug, cert)
    except ValueError as exc:
        raise Rejected(f"interval {k}: {exc}") from None
    if not ok:
        raise Rejected(f"interval {k} [{iv.lo:.9g}, {iv.hi:.9g}] (frequency as a parameter): the LMI fails "
                       f"for value {iv.value:.12g}")
    return iv.lo, iv.hi, iv.value


def _check_interval(problem, structure, iv, k):
    if iv.frequency is not None:
        return _check_frequency_interval(problem, structure, iv, k)
    lo, hi, value = iv.lo, iv.hi, iv.value
    n_out, n_in = problem.lft.shape
    cert = Certificate(structure, iv.D, iv.G, iv.value, "gain", n_out, n_in, {"w0": iv.w0, "scaling": list(iv.scaling)})
    ss = _scaled(problem, iv.scaling, structure)
    mid = 0.5 * (lo + hi)
    for w in [mid] + [lo + t * (hi - lo) for t in DGIntervals.samples]:
        try:
            ok, _ = check_certificate(freqresp(*ss, [w])[0], structure, cert)
        except ValueError as exc:
            raise Rejected(f"interval {k}: {exc}") from None
        if not ok:
            raise Rejected(f"interval {k} [{lo:.9g}, {hi:.9g}]: the LMI fails at {w:.9g} rad/s for value {value:.12g}")
    got = certified_interval(ss, mid, cert, value, method="hamiltonian")
    if not (got.lo <= lo and got.hi >= hi):
        raise Rejected(f"interval {k}: claimed [{lo:.9g}, {hi:.9g}] but the scalings certify {value:.12g} "
                       f"only on [{got.lo:.9g}, {got.hi:.9g}]")
    return lo, hi, value


def check(problem, result) -> tuple[bool, str]:
    """``(ok, why)`` for a ``"dg-intervals"`` certificate of ``result.upper_bound`` on ``problem``.

    ``result.certificate`` is a :class:`vvbench.certificates.DGIntervals` or its JSON.
    """
    try:
        cert = result.certificate
        cert = cert if isinstance(cert, DGIntervals) else DGIntervals.from_json(cert)
        if problem.norm != "hinf" or problem.band is None:
            raise Rejected(f"{problem.id} is not an H-infinity problem on a band")
        structure = _structure(cert, problem)
        intervals = sorted((_check_interval(problem, structure, iv, k) for k, iv in enumerate(cert.intervals)),
                           key=lambda t: t[0])
        wmin, wmax = problem.band
        reach = wmin
        for lo, hi, _ in intervals:
            if lo > reach:
                raise Rejected(f"gap in the band: [{reach:.9g}, {lo:.9g}] rad/s is not covered")
            reach = max(reach, hi)
        if not intervals or reach < wmax:
            raise Rejected(f"the band is covered only up to {reach:.9g} of {wmax:.9g} rad/s")
        top = max(v for _, _, v in intervals)
        if result.upper_bound is None or result.upper_bound < top:
            raise Rejected(f"upper bound {result.upper_bound} is below the certified value {top:.12g}")
    except Rejected as exc:
        return False, str(exc)
    except CertificateError as exc:
        return False, f"malformed certificate: {exc}"
    except (ValueError, np.linalg.LinAlgError) as exc:
        return False, f"malformed certificate ({type(exc).__name__}: {exc})"
    return True, f"D-G scalings certify {top:.9g} on {len(intervals)} intervals covering [{wmin:.6g}, {wmax:.6g}] rad/s"


def _box(ranges) -> str:
    """``mB [800, 1000], theta [-0.785398, 0]``: a box as a reader wants it in a message."""
    return ", ".join(f"{name} [{float(lo):.6g}, {float(hi):.6g}]" for name, (lo, hi) in ranges.items())


class _Box:
    """A problem restricted to a sub-box: what :func:`check` reads of a problem."""

    def __init__(self, problem, ranges):
        self.id = f"{problem.id} on {_box(ranges)}"
        self.norm, self.band = problem.norm, problem.band
        self.lft = problem.lft.restrict(ranges)


def check_boxes(problem, result) -> tuple[bool, str]:
    """``(ok, why)`` for a ``"dg-boxes"`` certificate: a split tree of the box, a
    ``"dg-intervals"`` certificate on every leaf.  The boxes are rebuilt here
    from the problem's box and the split points
    (:meth:`vvbench.certificates.DGBoxes.boxes`), so they cover it by construction."""
    from vvbench import Result

    try:
        cert = result.certificate
        cert = cert if isinstance(cert, DGBoxes) else DGBoxes.from_json(cert)
        full = {p.name: (p.low, p.high) for p in problem.parameters}
        leaves = 0
        for ranges, leaf in cert.boxes(full):
            sub = _Box(problem, ranges) if ranges != full else problem
            ok, why = check(sub, Result(upper_bound=result.upper_bound, certificate=leaf))
            if not ok:
                return False, f"box {_box(ranges)}: {why}"
            leaves += 1
    except CertificateError as exc:
        return False, f"malformed certificate: {exc}"
    except (ValueError, np.linalg.LinAlgError) as exc:
        return False, f"malformed certificate ({type(exc).__name__}: {exc})"
    return True, f"D-G scalings certify {result.upper_bound:.9g} on {leaves} boxes covering the box"


@hookimpl
def vvbench_check_certificate(problem, result):
    cert = result.certificate
    kind = cert.get("kind") if isinstance(cert, dict) else getattr(cert, "kind", None)
    if kind == KIND:
        return check(problem, result)
    if kind == DGBoxes.kind:
        return check_boxes(problem, result)
    return None
