"""A worst-case H2 bound by one storage function with multipliers: one SDP per box.

The frequency-domain bound of :mod:`vvbench.mu.h2` takes the supremum over
the box frequency by frequency; this one bounds the H2 norm itself, by a
dissipation inequality valid for every constant parameter of the box, in
the multiplier approach to robust H2 performance of Feron ("Analysis of
robust H2 performance using multiplier theory", SIAM J. Control Optim.
35(1), 1997).  The storage is a quadratic form in the state and the
parameter channels' inputs, ``V = u' P u`` with ``u = (x, p)``: on a
trajectory of constant ``Delta``, ``p = Delta (I - D11 Delta)^-1 C1 x``, so
``V = x' P(Delta) x`` is a Lyapunov function rational in the parameters (the
parameter-dependent Lyapunov functions of LFR systems of Iwasaki & Shibata,
"LPV system analysis via quadratic separator for uncertain implicit systems",
IEEE TAC 46(8), 2001, and Dettori & Scherer, "New robust stability and
performance conditions based on parameter dependent multipliers", IEEE CDC
2000).  The Popov term ``q' H p`` of Haddad & Bernstein ("Parameter-dependent
Lyapunov functions and the Popov criterion in robust analysis and synthesis",
IEEE TAC 40(3), 1995) is the special case ``P = [[Px, C1' H / 2], [H C1 / 2,
sym(D11' H)]]``; the full form is much tighter on the benchmark (on a member
of Req3 one box of the whole set is bounded within 1.8 % of the worst member,
where the Popov storage needs 128 boxes for 0.5 %).  The parameter channels
and their derivatives carry D-G multipliers (the basis ``[1, s]`` of the
integral quadratic constraints of Megretski & Rantzer, "System analysis via
integral quadratic constraints", IEEE TAC 42(6), 1997).

On the system seen by the parameters, normalized to ``[-1, 1]``
(:meth:`vvbench.LFR.interconnection`): ``xdot = A x + B1 p + B2 w``,
``q = C1 x + D11 p``, ``z = C2 x``, ``p = Delta q``, ``Delta =
blkdiag(delta_i I_ri)``.  Find a symmetric ``P`` (``n + R`` square), per block
``X_i >= 0`` and skew ``Y_i`` (``2 r_i x 2 r_i``), ``Xs_i >= 0`` and skew
``Ys_i`` (``r_i x r_i``), such that for every ``v = (x, p, pdot)``::

    2 u' P udot + z' z + sum_i [s_i' X_i s_i - t_i' X_i t_i + 2 s_i' Y_i t_i]  <=  -m |v|^2

with ``udot = (xdot, pdot)``, ``s_i = (q_i, qdot_i)``, ``t_i = (p_i, pdot_i)``,
``qdot = C1 xdot + D11 pdot``, and for every ``u = (x, p)``::

    u' P u - sum_i [q_i' Xs_i q_i - p_i' Xs_i p_i + 2 q_i' Ys_i p_i]  >=  m |u|^2.

Along a trajectory with constant ``Delta`` of the box, ``t_i = delta_i
s_i`` makes each bracket ``(1 - delta_i^2) s_i' X_i s_i >= 0`` (the skew
terms vanish), and ``V = u' P u`` has ``dV/dt = 2 u' P udot``: so ``dV/dt <=
-z'z`` and ``V >= 0``, and ``int z'z <= V(0)``.  After an impulse at input
``j``, ``x(0) = B2 e_j`` and, with ``C1 B2 = 0``, ``p(0) = Delta (I - D11
Delta)^-1 C1 B2 e_j = 0``: ``||G||_2^2 <= trace(B2' Px B2)`` (``Px`` the
states' block of ``P``), which the SDP minimizes.  The first inequality also
makes every constant ``Delta`` of the box stable (``dV/dt <= -m |x|^2`` with
``V >= m |x|^2``).

The first inequality proves the loop well posed as well (``I - D11 Delta``
invertible on the box), so no test of ``D11`` is needed: if ``D11 Delta g = g``
for some ``g != 0``, the direction ``v = (0, 0, Delta g)`` has ``x = p = 0``,
``qdot = g`` and ``pdot = Delta qdot``, so every term but the brackets
vanishes and the brackets sum to ``(1 - delta_i^2) g_i' X_i^{22} g_i >= 0``,
against ``<= -m |v|^2 < 0``.  The small-gain test ``||D11|| < 1`` is only
sufficient: on Req3's full set theta's rotation gives ``||D11|| = 219``
(and eigenvalues of modulus up to 1.71, none of them real) although every
real theta gives a well-posed loop, and a repeated or multiplied parameter
(``a^3``) makes strictly triangular terms of any size.

It needs ``C1 B2 = 0`` (no parameter channel fed at once by the inputs) and no
feedthrough from the inputs (to the channels or the outputs); Req3's LFRs
have both.  The SDP is
solved in states and parameter channels scaled by powers of two
(:func:`state_scaling`, :func:`channel_scaling`), by
Clarabel through cvxpy (compiling takes 0.3 s of a 30 s solve on a
benchmark member).  The returned value is the one the multipliers give,
recomputed from them; :mod:`vvbench_plugins.dgcheck` re-verifies it from the
problem alone.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from vvbench.certificates import DissipationBlock, H2Dissipation

from .balance import channel_scaling as _balance

#: Strictness of both inequalities, relative to the nominal ``||G||_2^2``: ``m`` above.  A checker
#: needs the largest eigenvalue of the first below minus its rounding margin: about 1e-5 of the
#: squared norm on a benchmark member (1.5e-7 against 0.0149), a hundred times below this.
MARGIN = 1e-3
#: Clarabel's equilibration makes these SDPs fail at their first iteration (measured on
#: benchmark members: a NumericalError at step 0 with it; without it, the same boxes solve).
SOLVER_SETTINGS = {"equilibrate_enable": False}


@dataclass
class DissipationResult:
    """What :func:`h2_dissipation` found.

    Attributes
    ----------
    value : float
        The certified bound of the worst-case H2 norm, ``inf`` if none.
    certificate : H2Dissipation or None
    status : str
        The solver's status, or why there is no bound.
    seconds : float
        Time of the solve.
    sensitivity : dict
        Per parameter (block name), the first-order fall of the bound when the parameter's range
        shrinks about the box's centre, per unit of relative shrink (:func:`_sensitivity`), as a
        fraction of the bound; empty without a bound.  A branch and bound splits where it is
        largest.
    """

    value: float
    certificate: H2Dissipation | None
    status: str
    seconds: float
    sensitivity: dict = field(default_factory=dict)


def applicable(lfr) -> str:
    """Why :func:`h2_dissipation` cannot bound ``lfr``, or ``""`` if it can."""
    A, B, C, D = lfr.interconnection()
    R = sum(r for _, r in lfr.parameter_blocks)
    if np.abs(D[:R, R:]).max(initial=0.0) or np.abs(D[R:, :]).max(initial=0.0):
        return "a feedthrough from the inputs (to the parameter channels or the outputs)"
    if np.abs(C[:R] @ B[:, R:]).max(initial=0.0):
        return "a parameter channel fed at once by the inputs (C1 B2 is not 0)"
    return ""


def state_scaling(A, B, C) -> np.ndarray:
    """Powers of two ``t`` such that ``x = diag(t) xb`` balances the diagonals of the Gramians of
    ``(A, B, C)`` (all channels): ``t_i`` nearest ``(Wc_ii / Wo_ii)^(1/4)`` in the log.

    The SDP needs the states scaled (in the LFR's own coordinates Clarabel fails: the Gramians'
    condition numbers are 1e15 and 6e10 on a benchmark member); a square-root balanced
    realization works too, but only a power-of-two scaling is an exact similarity in floating
    point, which the checker can then apply without error.
    """
    Wc = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    Wo = scipy.linalg.solve_continuous_lyapunov(A.T, -C.T @ C)
    d = np.abs(np.diag(Wc)) / np.maximum(np.abs(np.diag(Wo)), 1e-300)
    return 2.0 ** np.clip(np.round(np.log2(np.maximum(d, 1e-300)) / 4), -60, 60)


def channel_scaling(A, B1, C1, D11, structure) -> np.ndarray:
    """Powers of two ``c`` such that ``p = diag(c) pb``, ``qb = diag(c)^-1 q`` balances the
    parameter loop: the channel-wise Osborne balancing of :func:`vvbench.mu.channel_scaling`
    (Osborne, "On pre-conditioning of matrices", J. ACM 7(4), 1960) of ``[[D11, C1], [B1, A]]``
    over ``structure``, the states its performance block (held fixed), each scale rounded to
    the nearest power of two in the log.

    Every ``delta_i I`` commutes with a diagonal matrix, so the scaled loop has the same
    ``Delta`` and the same set of multipliers (each changes by a congruence): the bound is the
    same, only the SDP's conditioning changes.  On Req3's full set theta's nested rotations give
    ``||D11||`` of 49 on a sub-box 10 deg wide (and strictly triangular terms, whose spectral
    radius is 0.11); balanced, below 1, where Clarabel otherwise stops on a numerical error.
    Only a power of two is an exact similarity in floating point, which the checker can then
    apply without error.
    """
    R, n = D11.shape[0], A.shape[0]
    if R == 0:
        return np.ones(0)
    d = np.concatenate(_balance(np.block([[D11, C1], [B1, A]]), structure, n, n))
    return 2.0 ** np.clip(np.round(-np.log2(d)), -60, 60)


def _skew(cp, m):
    if m == 1:
        return np.zeros((1, 1))
    iu = np.triu_indices(m, 1)
    E = np.zeros((m * m, len(iu[0])))
    for k, (i, j) in enumerate(zip(*iu)):
        E[i * m + j, k], E[j * m + i, k] = 1.0, -1.0
    return cp.reshape(E @ cp.Variable(len(iu[0])), (m, m), order="C")


def h2_dissipation(lfr, *, margin: float = MARGIN, threads: int = 1, time_limit: float | None = None) -> DissipationResult:
    """A certified upper bound of ``sup ||G||_2`` over the box of ``lfr``, by the module's SDP.

    Parameters
    ----------
    lfr : LFR
        Stable at its centre, strictly proper, with the structure the module needs
        (:func:`applicable`).
    margin : float
        Strictness of the inequalities, relative to the nominal squared norm.
    threads : int
        Clarabel's threads.
    time_limit : float, optional
        Seconds for the solve.

    Returns
    -------
    DissipationResult
        ``value = inf`` (and no certificate) where the SDP is infeasible, the solver fails, or
        its answer does not satisfy the inequalities once recomputed.
    """
    import cvxpy as cp

    why = applicable(lfr)
    if why:
        raise ValueError(f"h2_dissipation cannot bound this system: {why}")
    A, B, C, D = lfr.interconnection()
    sizes = [r for _, r in lfr.parameter_blocks]
    R, n = sum(sizes), A.shape[0]
    if n and not np.linalg.eigvals(A).real.max() < 0:
        return DissipationResult(math.inf, None, "the centre of the box is not stable", 0.0)
    t = state_scaling(A, B, C)
    A, B, C = A * (t[None, :] / t[:, None]), B / t[:, None], C * t[None, :]
    B1, B2, C1, C2, D11 = B[:, :R], B[:, R:], C[:R], C[R:], D[:R, :R]
    c = channel_scaling(A, B1, C1, D11, lfr.structure)
    B1, C1, D11 = B1 * c[None, :], C1 / c[:, None], D11 * (c[None, :] / c[:, None])
    nominal = float(np.trace(B2.T @ scipy.linalg.solve_continuous_lyapunov(A.T, -C2.T @ C2) @ B2))
    m = margin * (nominal if nominal > 0 else 1.0)
    Z = np.zeros
    # v = (x, p, pdot) for the dissipation, u = (x, p) for the storage
    Ex, Ep, Ed = (np.hstack([Z((k, o)), np.eye(k), Z((k, n + 2 * R - o - k))])
                  for k, o in ((n, 0), (R, n), (R, n + R)))
    xd = A @ Ex + B1 @ Ep
    q, qd = C1 @ Ex + D11 @ Ep, C1 @ xd + D11 @ Ed
    Fx, Fp = Ex[:, :n + R], Ep[:, :n + R]
    qs = C1 @ Fx + D11 @ Fp

    P = cp.Variable((n + R, n + R), symmetric=True)
    U, Ud = np.vstack([Ex, Ep]), np.vstack([xd, Ed])
    L = U.T @ P @ Ud
    L = L + L.T + (C2 @ Ex).T @ (C2 @ Ex)
    W = P + 0
    mult, psd, channel_terms = [], [], []
    k = 0
    for r in sizes:
        s = slice(k, k + r)
        k += r
        S, Tt = np.vstack([q[s], qd[s]]), np.vstack([Ep[s], Ed[s]])
        X, Y = cp.Variable((2 * r, 2 * r), symmetric=True), _skew(cp, 2 * r)
        cross = S.T @ Y @ Tt
        L = L + S.T @ X @ S - Tt.T @ X @ Tt + cross + cross.T
        Xs, Ys = cp.Variable((r, r), symmetric=True), _skew(cp, r)
        cross = qs[s].T @ Ys @ Fp[s]
        W = W - (qs[s].T @ Xs @ qs[s] - Fp[s].T @ Xs @ Fp[s] + cross + cross.T)
        mult.append((X, Y, Xs, Ys))
        psd += [X, Xs]
        channel_terms.append((S, Tt, qs[s], Fp[s]))
    L, W = (L + L.T) / 2, (W + W.T) / 2
    cons = [L << -m * np.eye(n + 2 * R), W >> m * np.eye(n + R)] + [X >> m * np.eye(X.shape[0]) for X in psd]
    prob = cp.Problem(cp.Minimize(cp.trace(B2.T @ P[:n, :n] @ B2)), cons)
    settings = dict(SOLVER_SETTINGS, max_threads=int(threads))
    if time_limit is not None:
        settings["time_limit"] = max(1.0, float(time_limit))
    t0 = time.perf_counter()
    try:
        prob.solve(solver="CLARABEL", **settings)
    except cp.error.SolverError as exc:
        return DissipationResult(math.inf, None, f"solver failed ({str(exc)[:120]})", time.perf_counter() - t0)
    seconds = time.perf_counter() - t0
    if prob.status not in ("optimal", "optimal_inaccurate") or P.value is None:
        return DissipationResult(math.inf, None, str(prob.status), seconds)
    worst = max(np.linalg.eigvalsh(L.value)[-1] / m, -np.linalg.eigvalsh(W.value)[0] / m,
                *(-np.linalg.eigvalsh(X.value)[0] / m for X in psd))
    if not worst < -0.5:  # each inequality holds with at least half its margin
        return DissipationResult(math.inf, None, f"{prob.status}: the inequalities fail at the answer "
                                 f"(margin {-worst:.3g} of the one asked)", seconds)
    Pv = (P.value + P.value.T) / 2
    Px = Pv[:n, :n]
    # rounded up by ten times the allowance a checker makes for the trace's rounding
    sq = float(np.trace(B2.T @ Px @ B2)) + 1e4 * np.finfo(float).eps * n * np.linalg.norm(B2, 2) ** 2 * np.linalg.norm(Px, 2)
    value = math.sqrt(max(sq, 0.0)) * (1 + 1e-9)
    # a 1 x 1 skew part is the constant 0
    blocks = tuple(DissipationBlock(*(np.asarray(v.value if hasattr(v, "value") else v, float)
                                      for v in group)) for group in mult)
    cert = H2Dissipation(value, lfr.shape[0], lfr.shape[1], lfr.structure, t, Pv, blocks, c)
    sens = _sensitivity(cons[0].dual_value, cons[1].dual_value, channel_terms, blocks, value ** 2)
    return DissipationResult(value, cert, str(prob.status), seconds,
                             {name: g for (name, _), g in zip(lfr.parameter_blocks, sens)})


def _sensitivity(ZL, ZW, channel_terms, blocks, square) -> list[float]:
    """Per block, ``-d(bound)/d(eps) / bound`` for the block's range shrunk to ``1 - eps`` of itself
    about the box's centre, to first order, from the SDP's dual (the sensitivity of an optimal value
    to its data: Boyd & Vandenberghe, "Convex Optimization", 2004, sec. 5.6).

    Shrinking ``delta_i`` to ``[-(1 - eps), 1 - eps]`` is ``q_i`` scaled by ``1 - eps``; the
    storage does not see ``q``, so only the block's multiplier terms change, by ``-eps (2 s' X s +
    2 sym(s' Y t))`` in the dissipation matrix ``L`` and ``+eps (2 q' Xs q + 2 sym(q' Ys p))`` in
    the storage's ``W``.  With the duals ``ZL`` of ``L <= -m I`` and ``ZW`` of ``W >= m I``, the
    optimal squared bound moves by ``eps (<ZL, dL> - <ZW, dW>)``; halved by the square root.
    ``channel_terms`` holds per block its ``(s, t, q, p)`` as matrices on the inequalities'
    vectors, ``blocks`` its multipliers' values (:class:`~vvbench.certificates.DissipationBlock`).
    """
    if ZL is None or ZW is None or not square > 0:
        return [0.0] * len(channel_terms)
    out = []
    for (S, T, q, p), b in zip(channel_terms, blocks):
        cross = S.T @ b.Y @ T
        dL = -(2 * S.T @ b.X @ S + cross + cross.T)
        cross = q.T @ b.Ys @ p
        dW = 2 * q.T @ b.Xs @ q + cross + cross.T
        d_square = float(np.sum(ZL * dL) - np.sum(ZW * dW))
        out.append(max(0.0, -d_square / (2 * square)))
    return out
