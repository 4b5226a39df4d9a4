"""Re-verification of D-G interval records from a state space alone: the kernel of the checkers.

A checker of a certificate (``dgcheck`` for the worst-case gain and H2
bounds, ``probcheck`` for the per-box proofs of probabilistic mu) rebuilds
``M(s)`` from the problem and re-tests the scalings of each
:class:`vvbench.certificates.DGInterval` record; nothing of the method that
wrote them is used.  On an interval ``[lo, hi]``:

1. the scalings ``(D, G)`` (in the balanced coordinates ``T_l M T_r^-1``
   named by the record's ``scaling``: an exact similarity commuting with
   Delta) are admissible and make the LMI of Fan, Tits & Doyle (IEEE TAC
   36(1), 1991) negative definite, by an eigenvalue test with a rounding
   margin (:func:`vvbench.mu.check_certificate`), at the interval's centre
   and the sample points :attr:`vvbench.certificates.DGIntervals.samples`
   (up to infinity: decades above ``lo`` and ``M(j inf) = D`` itself);
2. the whole interval is certified: :func:`vvbench.mu.certified_interval`,
   recomputed from the scalings at the centre by the ``2n`` Hamiltonian
   matrix, contains it (the LMI matrix is a Popov function of ``w``; it
   cannot become singular inside without a crossing).  A single frequency
   (``lo == hi``) needs only the test at it.

An interval whose frequency is a repeated real parameter (Ferreres &
Biannic, ACC 1998) is checked by one eigenvalue test of the constant matrix
``M_w`` of :func:`vvbench.mu.frequency_matrix` instead; a record of a
constant LFR built by the checker (:func:`check_record_at`) by one test at
that matrix.

With no performance channels (``shape == (0, 0)``) the records bound mu of
the uncertainty loop (a robust stability cover: Zhou, Doyle & Glover,
*Robust and Optimal Control*, 1996, thm. 11.8); otherwise the worst-case
gain (Fan & Tits, IEEE TAC 37(1), 1992).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .balance import scaling_vectors
from .certificate import Certificate, check_certificate
from .frequency import frequency_matrix
from .interval import certified_interval

#: Largest condition number of a frequency interval's state basis that a check accepts.
MAX_BASIS_COND = 1e10


class CertificateRejected(Exception):
    """A certificate record that does not hold; the message (one line) says where and why."""


def answered(check_fn):
    """A checker's ``check_fn(problem, result, ...) -> (verdict, why)`` whose rejections
    (:class:`CertificateRejected`) and malformed certificates (``CertificateError``, or a
    ``ValueError`` / ``LinAlgError`` raised while reading them) are answered ``(False, why)``,
    one line each: what the ``vvbench_check_certificate`` hook returns."""
    from vvbench.certificates import CertificateError

    @functools.wraps(check_fn)
    def answer(*args, **kwargs):
        try:
            return check_fn(*args, **kwargs)
        except CertificateRejected as exc:
            return False, str(exc)
        except CertificateError as exc:
            return False, f"malformed certificate: {exc}"
        except (ValueError, np.linalg.LinAlgError) as exc:
            return False, f"malformed certificate ({type(exc).__name__}: {exc})"
    return answer


def scaled_system(ss, scaling, structure, shape):
    """``T_l M(s) T_r^-1`` as a state space, ``T`` the per-block (or per-repetition) ``scaling``.

    A constant diagonal similarity of the uncertainty channels leaves mu unchanged and conditions
    the D-G problems (Osborne, "On pre-conditioning of matrices", J. ACM 7(4), 1960; the scaling of
    :func:`vvbench.mu.channel_scaling`); only ``B``, ``C`` and ``D`` change.

    Parameters
    ----------
    ss : tuple of arrays
        ``(A, B, C, D)`` of ``M(s)``, its inputs ``[w_Delta; u]`` and outputs ``[z_Delta; y]``.
    scaling : sequence
        Per block of ``structure``: one positive number, or (a repeated scalar block) one per
        repetition.
    structure : BlockStructure
    shape : (int, int)
        ``(outputs, inputs)`` of the performance channels (``(0, 0)`` for mu); they get scale 1.

    Returns
    -------
    tuple of arrays
        ``(A, B T_r^-1, T_l C, T_l D T_r^-1)``.
    """
    A, B, C, D = ss
    rows, cols = scaling_vectors(structure, scaling, *shape)
    return A, B / cols[None, :], rows[:, None] * C, rows[:, None] * D / cols[None, :]


def _kind(shape) -> str:
    return "mu" if tuple(shape) == (0, 0) else "gain"


def _holds(M, structure, cert, where, failure):
    """Raise unless ``cert`` makes the LMI at the (scaled) constant matrix ``M`` negative definite."""
    try:
        ok, _ = check_certificate(M, structure, cert)
    except ValueError as exc:
        raise CertificateRejected(f"interval {where}: {exc}") from None
    if not ok:
        raise CertificateRejected(f"interval {where}{failure}")


def check_record_at(M, structure, shape, iv, where="", failure="") -> float:
    """The value of the record ``iv`` once its scalings are re-tested at the constant matrix ``M``
    (unscaled: the record's ``scaling`` is applied here), of ``structure`` and channels ``shape``.

    Raises
    ------
    CertificateRejected
        The LMI is not negative definite (``failure`` ends the message).
    """
    rows, cols = scaling_vectors(structure, iv.scaling, *shape)
    cert = Certificate(structure, iv.D, iv.G, iv.value, _kind(shape), *shape)
    _holds(rows[:, None] * np.asarray(M, complex) / cols[None, :], structure, cert, where,
           failure or f": the LMI fails for value {iv.value:.12g}")
    return iv.value


def _check_frequency_interval(ss, structure, shape, iv, where):
    n = ss[0].shape[0]
    T = np.asarray(iv.frequency.basis, complex)
    if T.shape != (n, n):
        raise CertificateRejected(f"interval {where}: its state basis is {T.shape}, the system has {n} states")
    cond = np.linalg.cond(T)
    if not cond < MAX_BASIS_COND:
        raise CertificateRejected(f"interval {where}: its state basis is singular or nearly (condition {cond:.3g})")
    check_record_at(frequency_matrix(ss, iv.lo, iv.hi, T), iv.frequency.structure(structure), shape, iv, where,
                    f" [{iv.lo:.9g}, {iv.hi:.9g}] (frequency as a parameter): the LMI fails for value {iv.value:.12g}")
    return iv.lo, iv.hi, iv.value


def sample_points(lo: float, hi: float) -> tuple[float, list[float]]:
    """``(mid, points)``: where :func:`check_interval` tests a record on ``[lo, hi]``: its centre
    and :attr:`vvbench.certificates.DGIntervals.samples`; up to infinity, decades above ``lo`` and
    ``inf`` itself (``M(j inf) = D``) last."""
    from vvbench.certificates import DGIntervals

    if math.isinf(hi):
        mid = 2 * lo if lo > 0 else 1.0
        return mid, [mid] + list(np.geomspace(max(lo, 1e-6), 1e8 * max(mid, 1.0), 17)) + [math.inf]
    if hi == lo:
        return lo, [lo]
    mid = 0.5 * (lo + hi)
    return mid, [mid] + [lo + t * (hi - lo) for t in DGIntervals.samples]


def check_interval(ss, structure, shape, iv, where="") -> tuple[float, float, float]:
    """``(lo, hi, value)`` of the record ``iv`` once re-verified on the system ``ss`` (module docstring).

    Parameters
    ----------
    ss : (A, B, C, D)
        ``M(s)``: the uncertainty channels first, then ``shape`` performance channels.
    structure : vvbench.lft.BlockStructure
    shape : (int, int)
        Performance outputs and inputs; ``(0, 0)`` for a mu (stability) record.
    iv : vvbench.certificates.DGInterval
    where : str
        How the messages name the interval.

    Raises
    ------
    CertificateRejected
        The scalings do not hold somewhere on the interval.
    """
    if iv.frequency is not None:
        return _check_frequency_interval(ss, structure, shape, iv, where)
    from vvbench.numerics import freqresp

    lo, hi, value = iv.lo, iv.hi, iv.value
    cert = Certificate(structure, iv.D, iv.G, value, _kind(shape), *shape,
                       {"w0": iv.w0, "scaling": list(iv.scaling)})
    ss = scaled_system(ss, iv.scaling, structure, shape)
    mid, points = sample_points(lo, hi)
    Ms = list(freqresp(*ss, [w for w in points if math.isfinite(w)]))
    if math.isinf(hi):
        Ms.append(np.asarray(ss[3], complex))
    for w, M in zip(points, Ms):
        if not np.all(np.isfinite(M)):
            raise CertificateRejected(f"interval {where}: M(s) has a pole at {w:.9g} rad/s")
        _holds(M, structure, cert, where, f" [{lo:.9g}, {hi:.9g}]: the LMI fails at {w:.9g} rad/s for value {value:.12g}")
    if hi > lo:
        got = certified_interval(ss, mid, cert, value, method="hamiltonian")
        if not (got.lo <= lo and got.hi >= hi):
            raise CertificateRejected(f"interval {where}: claimed [{lo:.9g}, {hi:.9g}] but the scalings certify "
                                      f"{value:.12g} only on [{got.lo:.9g}, {got.hi:.9g}]")
    return lo, hi, value


def check_band_cover(ss, structure, shape, intervals, band, where="") -> float:
    """The largest value of the records ``intervals`` once each is re-verified
    (:func:`check_interval`) and they cover ``band`` (``hi`` may be ``inf``) without gaps.

    Raises
    ------
    CertificateRejected
        A record does not hold, or the band is not covered.
    """
    prefix = f"{where}: " if where else ""
    done = sorted((check_interval(ss, structure, shape, iv, f"{k}" + (f" of {where}" if where else ""))
                   for k, iv in enumerate(intervals)), key=lambda t: t[0])
    wmin, wmax = band
    reach = wmin
    for lo, hi, _ in done:
        if lo > reach:
            raise CertificateRejected(f"{prefix}gap in the band: [{reach:.9g}, {lo:.9g}] rad/s is not covered")
        reach = max(reach, hi)
    if not done or reach < wmax:
        raise CertificateRejected(f"{prefix}the band is covered only up to {reach:.9g} of {wmax:.9g} rad/s")
    return max(v for _, _, v in done)
