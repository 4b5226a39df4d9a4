"""A certificate at one frequency extended to a frequency interval.

With the scalings fixed, the LMI matrix ``L(w) = [M(jw); I]^H Pi [M(jw); I]``
is a Popov function of ``w``; it stays negative definite on the largest
interval around ``w0`` in which ``det L(w)`` has no zero.  Those zeros are the
imaginary-axis eigenvalues of a Hamiltonian pencil (the frequency-domain side
of the KYP lemma, e.g. Scherer & Weiland, *Linear Matrix Inequalities in
Control*, 2000, ch. 3), which is how SMAC guarantees mu bounds between
frequencies (Ferreres & Biannic, "Reliable computation of the robustness
margin for uncertain systems", IJRNC 11, 2001; Roos & Biannic, "Efficient
computation of a guaranteed stability domain for a high-order parameter
dependent plant", ACC 2010).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from vvbench.numerics import freqresp

from ._core import check_matrix
from .certificate import Certificate, _dr, _lmi_terms, _passes, scaling_matrices


@dataclass(frozen=True)
class FrequencyInterval:
    """``[lo, hi]``: on it, ``certificate`` proves the bound ``value``."""

    lo: float
    hi: float
    value: float
    certificate: Certificate


def _realization(sys):
    """``(A, B, C, D)`` of a real realization: a ``control.StateSpace`` or a tuple."""
    if hasattr(sys, "A") and hasattr(sys, "B"):
        A, B, C, D = sys.A, sys.B, sys.C, sys.D
    else:
        try:
            A, B, C, D = sys
        except (TypeError, ValueError):
            raise ValueError("sys must be a control.StateSpace or a tuple (A, B, C, D)") from None
    A, B, C, D = (np.atleast_2d(np.asarray(X)) for X in (A, B, C, D))
    for name, X in zip("ABCD", (A, B, C, D)):
        if np.iscomplexobj(X) and np.any(X.imag != 0):
            raise ValueError(f"sys must be a real realization; {name} has complex entries")
    A, B, C, D = (X.real.astype(float) for X in (A, B, C, D))
    n = A.shape[0]
    if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n or D.shape != (C.shape[0], B.shape[1]):
        raise ValueError(
            f"inconsistent state-space shapes A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape}"
        )
    return A, B, C, D


def certified_interval(sys, w0: float, cert: Certificate, value: float | None = None,
                       rtol: float = 1e-6, method: str = "pencil", poles=None) -> FrequencyInterval:
    """Largest interval around ``w0`` on which fixed scalings certify a bound.

    Parameters
    ----------
    sys : control.StateSpace or tuple (A, B, C, D)
        Real realization of ``M(s)``; its output/input split is the one of
        ``cert`` (block inputs then performance outputs; block outputs then
        performance inputs).
    w0 : float
        The frequency (rad/s) at which ``cert`` was computed.
    cert : Certificate
        Must pass :func:`~vvbench.mu.check_certificate` at ``w0``.
    value : float, optional
        The bound to guarantee, ``>= cert.value``; a slightly larger value
        than the certified one gives a wider interval.
    rtol : float
        A generalized eigenvalue ``s`` counts as imaginary when
        ``|Re s| <= rtol (1 + |s|)``; a larger ``rtol`` only shrinks the
        interval (spurious crossings), so it errs on the safe side.
    method : {"pencil", "hamiltonian"}
        ``"pencil"``: the QZ algorithm on the ``(2n + m)`` pencil below;
        ``"hamiltonian"``: its ``m`` algebraic equations eliminated first,
        leaving the eigenvalues of a ``2n`` Hamiltonian matrix (the
        reduction of Boyd, Balakrishnan & Kabamba, MCSS 2, 1989, for the
        H-infinity norm), about 2.5 times faster on the benchmark.  The
        elimination needs ``Rc`` (the LMI at ``w = inf``) well conditioned;
        where it is not (reciprocal condition number below 1e-8) the pencil
        is used.  The two are computations of the same crossings; on this
        benchmark's full set the pencil was measured to miss one that the
        Hamiltonian form finds (``dgcheck``'s docstring), so the cover engine
        and the checker use the Hamiltonian form.
    poles : array_like, optional
        The eigenvalues of ``A``, when the caller has them (a sweep calls
        this many times with one ``A``).

    Returns
    -------
    FrequencyInterval
        ``lo < w0 < hi`` (``-inf``/``inf`` when no crossing exists).

    Notes
    -----
    With ``z = C x + D v`` and the multiplier ``Pi = [[Dl, -j G^H], [j G,
    -Dr]]``, ``det L(jw) = 0`` iff ``s = jw`` is a finite eigenvalue of the
    pencil ``[[A, 0, B], [-Qc, -A^H, -Sc], [Sc^H, B^H, Rc]] - s blkdiag(I, I,
    0)``, ``Qc = C^H Dl C``, ``Sc = C^H (Dl D - j G^H)``, ``Rc = [D; I]^H Pi
    [D; I]``.  Poles of ``M`` on the imaginary axis also end an interval.
    """
    A, B, C, D = _realization(sys)
    if not np.isfinite(cert.value):
        raise ValueError("the certificate proves no finite bound (value inf)")
    v = cert.value if value is None else float(value)
    if not v >= cert.value:
        raise ValueError(f"value {v} is below the certified value {cert.value}")
    M0 = freqresp(A, B, C, D, [float(w0)])[0]
    M0 = check_matrix(M0, cert.structure, cert.n_out, cert.n_in, stack=False)
    A0, Dr0, size, _ = _lmi_terms(M0, cert.structure, cert.D, cert.G, cert.kind, cert.n_out, cert.n_in)
    Dr = _dr(Dr0, v, cert.kind, cert.n_in)
    if not _passes(A0, Dr, size):
        raise ValueError(f"the certificate does not certify {v} at w0 = {w0}")
    Dz, _, Gh = scaling_matrices(cert.structure, cert.D, cert.G)
    if cert.kind == "gain":
        Dl = sla.block_diag(Dz, np.eye(cert.n_out))
        Gh = sla.block_diag(Gh, np.zeros((cert.n_in, cert.n_out)))
    else:
        Dl = Dz
    S = -1j * Gh.conj().T
    n = A.shape[0]
    Qc = C.conj().T @ Dl @ C
    Sc = C.conj().T @ (Dl @ D + S)
    Rc = D.conj().T @ Dl @ D + D.conj().T @ S + S.conj().T @ D - Dr
    if method not in ("pencil", "hamiltonian"):
        raise ValueError(f"method must be 'pencil' or 'hamiltonian', got {method!r}")
    s = _hamiltonian_eigenvalues(A, B, Qc, Sc, Rc) if method == "hamiltonian" else None
    if s is None:
        s = _pencil_eigenvalues(A, B, Qc, Sc, Rc)
    poles = (np.linalg.eigvals(A) if n else np.zeros(0)) if poles is None else np.asarray(poles)
    cand = np.concatenate([s, poles])
    cross = cand[np.abs(cand.real) <= rtol * (1 + np.abs(cand))].imag
    above, below = cross[cross > w0], cross[cross < w0]
    hi = float(above.min()) if above.size else np.inf
    lo = float(below.max()) if below.size else -np.inf
    return FrequencyInterval(lo, hi, v, cert)


def _pencil_eigenvalues(A, B, Qc, Sc, Rc):
    """Finite eigenvalues of the ``(2n + m)`` pencil of :func:`certified_interval` (QZ)."""
    n, m = A.shape[0], B.shape[1]
    P = np.block([[A, np.zeros((n, n)), B], [-Qc, -A.conj().T, -Sc], [Sc.conj().T, B.conj().T, Rc]])
    E = sla.block_diag(np.eye(2 * n), np.zeros((m, m)))
    s = sla.eig(P, E, right=False)
    return s[np.isfinite(s)]


def _hamiltonian_eigenvalues(A, B, Qc, Sc, Rc):
    """The same eigenvalues from the ``2n`` Hamiltonian matrix, or None if ``Rc`` is ill conditioned.

    The last block row of the pencil gives ``u = -Rc^-1 (Sc^H x + B^H y)``;
    substituted in the first two, ``s [x; y] = H [x; y]`` with
    ``H = [[F, -B Rc^-1 B^H], [-Qc + Sc Rc^-1 Sc^H, -F^H]]``,
    ``F = A - B Rc^-1 Sc^H`` (Hermitian off-diagonal blocks: ``H`` is
    Hamiltonian, its spectrum symmetric about the imaginary axis).
    """
    n = A.shape[0]
    if n == 0:
        return np.zeros(0, complex)
    with np.errstate(all="ignore"):
        if not np.all(np.isfinite(Rc)) or 1.0 / np.linalg.cond(Rc) < 1e-8:
            return None
        X = np.linalg.solve(Rc, np.hstack([Sc.conj().T, B.conj().T]))
        H = np.block([[A - B @ X[:, :n], -B @ X[:, n:]], [-Qc + Sc @ X[:, :n], -A.conj().T + Sc @ X[:, n:]]])
    if not np.all(np.isfinite(H)):
        return None
    return np.linalg.eigvals(H)
