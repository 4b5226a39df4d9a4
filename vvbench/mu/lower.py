"""Lower bounds of mixed mu and of the worst-case gain, with their perturbations.

The worst-case gain's search is in :mod:`vvbench.mu.lower_gain`.

Every lower bound is *achieved* by the perturbation it returns: for mu, a
structured ``Delta`` with ``det(I - M Delta) = 0`` (up to rounding, reported as
``residual``) and ``value = 1 / max_i ||Delta_i||``; for the worst-case gain, a
``Delta`` in the unit ball with ``value = sigma_max(F_u(M, Delta))``.  The
caller can re-check either exactly with :func:`vvbench.mu.lower.mu_from_delta`
or :func:`vvbench.mu._core.upper_lft`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._core import assemble_delta, block_slices, check_matrix, check_structure, structured_norm

_TINY = 1e-300


@dataclass(frozen=True)
class LowerBound:
    """A lower bound and the perturbation that achieves it.

    Attributes
    ----------
    value : float
        ``mu(M) >= value`` (or worst-case gain ``>= value``).
    values : tuple
        One value per block: a real or complex scalar, or a matrix for a full
        block.  For mu they form the destabilizing ``Delta`` (of size
        ``1 / value``); for the gain, the worst ``Delta`` (size ``<= 1``).
    delta : ndarray
        ``structure.delta(values)``, assembled.
    residual : float
        For mu, ``sigma_min(I - M11 Delta)`` (0 in exact arithmetic); for the
        gain, 0.
    method : str
    """

    value: float
    values: tuple
    delta: np.ndarray
    residual: float
    method: str


def _empty(structure, method):
    vals = tuple(0.0 if b.is_scalar else np.zeros((b.rows, b.cols)) for b in structure)
    return LowerBound(0.0, vals, assemble_delta(structure, vals), 0.0, method)


def _split(structure, Delta):
    """Block values of an assembled Delta."""
    out = []
    for b, rs, cs in block_slices(structure):
        blk = Delta[rs, cs]
        if b.kind == "real":
            out.append(float(blk[0, 0].real))
        elif b.kind == "complex":
            out.append(complex(blk[0, 0]))
        else:
            out.append(blk.copy())
    return tuple(out)


def mu_from_delta(M, structure, Delta, real_tol: float = 1e-9):
    """The mu lower bound a unit-size structured ``Delta`` proves.

    If ``lam`` is an eigenvalue of ``M Delta`` then ``I - M Delta / lam`` is
    singular, so ``mu >= |lam| / ||Delta||``; with real blocks ``Delta / lam``
    must stay real there, so ``lam`` must be real (to ``real_tol``, its
    imaginary part is then dropped).  Returns ``(value, Delta_star)`` with
    ``Delta_star`` destabilizing, or ``(0, None)``.
    """
    size = structured_norm(structure, _split(structure, Delta))
    if size == 0:
        return 0.0, None
    lam = np.linalg.eigvals(M @ Delta)
    has_real = any(b.kind == "real" for b in structure)
    if has_real:
        ok = np.abs(lam.imag) <= real_tol * np.abs(lam)
        lam = lam[ok].real
    lam = lam[np.abs(lam) > 0]
    if lam.size == 0:
        return 0.0, None
    l = lam[np.argmax(np.abs(lam))]
    return float(abs(l) / size), Delta / l


def _result(M, structure, value, Dstar, method):
    nz = structure.cols
    res = float(np.linalg.svd(np.eye(nz) - M @ Dstar, compute_uv=False)[-1])
    vals = _split(structure, Dstar)
    return LowerBound(float(value), vals, assemble_delta(structure, vals), res, method)


# ------------------------------------------------------ power iteration ----

def _unit_block(structure, i):
    """Delta with the identity in scalar block i, zero elsewhere."""
    return assemble_delta(structure, [1.0 if j == i else 0.0 for j in range(len(structure))])


def _align(structure, a, w, q):
    """Young & Doyle's choice of each block from the right (a) and left (w)
    vectors: the unit-size Delta_i that maximizes Re(w_i^H Delta_i a_i),
    moved gradually for real scalars to avoid the sign chattering of a
    bang-bang choice."""
    D = np.zeros((structure.rows, structure.cols), complex)
    for i, (b, rs, cs) in enumerate(block_slices(structure)):
        ai, wi = a[cs], w[rs]
        na, nw_ = np.linalg.norm(ai), np.linalg.norm(wi)
        if b.kind == "full":
            D[rs, cs] = np.outer(wi, ai.conj()) / max(na * nw_, _TINY)
        else:
            s = np.vdot(ai, wi)
            if b.kind == "complex":
                d = s / abs(s) if abs(s) > _TINY else 1.0
            else:
                q[i] = float(np.clip(q[i] + s.real / max(na * nw_, _TINY), -1.0, 1.0))
                d = q[i]
            D[rs, cs] = d * np.eye(b.rows)
    return D


def power_iteration(M, structure, iters: int = 200, restarts: int = 5, seed: int = 0) -> LowerBound:
    """Mixed-mu lower bound by power iteration.

    Implements the power algorithm of Young & Doyle ("Computation of mu with
    real and complex uncertainties", CDC 1990; "A lower bound for the mixed
    mu problem", IEEE TAC 42(1), 1997): iterate the right eigenvector ``a`` of
    ``M Delta`` and the left one, choosing each ``Delta_i`` of unit size that
    aligns them, whose fixed points are the local maxima of the real spectral
    radius over the structure.  Random restarts.

    Parameters
    ----------
    M : (n, m) array_like
    structure : BlockStructure
    iters, restarts : int
    seed : int
        Seed of the random starting vectors (the result is reproducible).

    Returns
    -------
    LowerBound
        ``values`` destabilize ``M``: ``det(I - M structure.delta(values)) = 0``
        to ``residual``.
    """
    structure = check_structure(structure)
    M = check_matrix(M, structure, stack=False)
    rng = np.random.default_rng(seed)
    nz, nw = M.shape
    best = (0.0, None)
    for r in range(restarts):
        b = rng.standard_normal(nw) + 1j * rng.standard_normal(nw)
        w = rng.standard_normal(nw) + 1j * rng.standard_normal(nw)
        if r == 0:  # the dominant singular pair is the classical start
            U, _, Vh = np.linalg.svd(M)
            b, w = Vh[0].conj(), M.conj().T @ U[:, 0]
        q = np.zeros(len(structure))
        for _ in range(iters):
            a = M @ b
            a /= max(np.linalg.norm(a), _TINY)
            # the phase of w is free; fix it so that w^H b > 0, which makes
            # Re(w^H dDelta a) the first-order growth of the eigenvalue.
            ph = np.vdot(w, b)
            w = w * (ph / abs(ph) if abs(ph) > _TINY else 1.0)
            D = _align(structure, a, w, q)
            b = D @ a
            z = D.conj().T @ w
            w = M.conj().T @ z
            w /= max(np.linalg.norm(w), _TINY)
            if np.linalg.norm(b) == 0:
                break
            b = b / np.linalg.norm(b)
        cands = [mu_from_delta(M, structure, D)]
        kr = [i for i, b in enumerate(structure) if b.kind == "real"]
        if kr and len(kr) < len(structure):
            # with complex M a real eigenvalue of M Delta is not generic: move
            # the real deltas onto one, complex blocks fixed.
            E = [_unit_block(structure, i) for i in kr]
            C = D - sum(q[i] * Ei for i, Ei in zip(kr, E))
            R = sum(q[i] * Ei for i, Ei in zip(kr, E))
            C = _phase_polish(M, R, C)
            cands.append(mu_from_delta(M, structure, R + C))
            qr = _real_eig_ascent(M, q[kr], E, C)
            cands.append(mu_from_delta(M, structure, C + sum(x * Ei for x, Ei in zip(qr, E))))
        for cand in cands:
            if cand[0] > best[0]:
                best = cand
    if best[1] is None:
        return _empty(structure, "power")
    return _result(M, structure, best[0], best[1], "power")


def _phase_polish(M, R, C, iters=30):
    """Rotate the complex blocks C by a common phase so that the dominant
    eigenvalue of M (R + e^{j phi} C) becomes real (secant on Im lam(phi));
    at a fixed point of the mixed power iteration it is real already, this
    finishes an iteration stopped near one."""
    lam = np.linalg.eigvals(M @ (R + C))
    l0 = lam[np.argmax(np.abs(lam))]

    def f(phi, prev):
        lam = np.linalg.eigvals(M @ (R + np.exp(1j * phi) * C))
        l = lam[np.argmin(np.abs(lam - prev))]
        return l.imag, l

    p0, p1 = 0.0, -np.angle(l0) if abs(np.angle(l0)) < np.pi / 2 else np.pi - np.angle(l0)
    f0, l = f(p0, l0)
    f1, l = f(p1, l)
    for _ in range(iters):
        if abs(f1) <= 1e-14 * abs(l) or f1 == f0:
            break
        p0, p1, f0 = p1, p1 - f1 * (p1 - p0) / (f1 - f0), f1
        f1, l = f(p1, l)
    return np.exp(1j * p1) * C


# ------------------------------------------------ real local search --------

def _eig_track(M, Q, prev):
    """Eigenvalue of M Q nearest to prev (or the most nearly real dominant one),
    with its first-order sensitivities to the real deltas (Wilkinson 1965)."""
    lam, X = np.linalg.eig(M @ Q)
    if prev is None:
        score = np.abs(lam) / (1 + 1e3 * np.abs(lam.imag) / np.maximum(np.abs(lam), _TINY))
        j = int(np.argmax(score))
    else:
        j = int(np.argmin(np.abs(lam - prev)))
    return lam[j], X[:, j]


def _real_eig_ascent(M, q, E, C=0.0, steps=40):
    """Local search of a real eigenvalue of largest modulus of M (C + Q(q)),
    q in the box (C: fixed complex blocks): damped Newton steps onto
    {Im lam = 0} alternate with gradient steps of |Re lam| along it."""
    def at(q):
        return C + sum(qi * Ei for qi, Ei in zip(q, E))

    def grad(q, prev):
        Q = at(q)
        l, x = _eig_track(M, Q, prev)
        yl, Y = np.linalg.eig((M @ Q).conj().T)
        y = Y[:, int(np.argmin(np.abs(yl - np.conj(l))))]
        yx = np.vdot(y, x)
        if abs(yx) < 1e-10 * np.linalg.norm(x) * np.linalg.norm(y):
            return l, None  # defective: first-order formula does not apply
        return l, np.array([np.vdot(y, M @ (Ei @ x)) / yx for Ei in E])

    def project(q, l):
        for _ in range(30):
            l, g = grad(q, l)
            if g is None or abs(l.imag) <= 1e-14 * abs(l):
                return q, l
            push = -l.imag * g.imag
            gc = np.where(~(((q >= 1) & (push > 0)) | ((q <= -1) & (push < 0))), g.imag, 0.0)
            if gc @ gc <= _TINY:
                return q, l
            dq, t = -l.imag * gc / (gc @ gc), 1.0
            while t > 1e-6:
                qn = np.clip(q + t * dq, -1, 1)
                ln, _ = grad(qn, l)
                if abs(ln.imag) < abs(l.imag):
                    q, l = qn, ln
                    break
                t /= 2
            else:
                return q, l
        return q, l

    q, l = project(q.copy(), None)
    step = 0.1
    for _ in range(steps):
        l, g = grad(q, l)
        if g is None:
            break
        sgn = 1.0 if l.real >= 0 else -1.0
        gr, gi = sgn * g.real, g.imag
        free = ~(((q >= 1) & (gr > 0)) | ((q <= -1) & (gr < 0)))
        gr, gi = np.where(free, gr, 0.0), np.where(free, gi, 0.0)
        tan = gr - (gr @ gi) / (gi @ gi) * gi if gi @ gi > _TINY else gr
        if np.linalg.norm(tan) <= 1e-12 * max(abs(l), _TINY):
            break
        while step > 1e-8:
            qn, ln = project(np.clip(q + step * tan / np.linalg.norm(tan), -1, 1), l)
            if abs(ln.imag) <= 1e-12 * abs(ln) and abs(ln.real) > abs(l.real):
                q, l = qn, ln
                step *= 2
                break
            step /= 2
        else:
            break
    return q


def real_lower_bound(M, structure, n_random: int = 20, max_vertices: int = 256,
                     polish: int = 8, seed: int = 0) -> LowerBound:
    """Real-mu lower bound by local search on the real deltas.

    For a direction ``q`` in the box ``[-1, 1]^k``, any real eigenvalue
    ``lam`` of ``M Q(q)`` gives the destabilizing ``Q / lam``, so
    ``mu >= |lam| / ||q||_inf``.  The search evaluates the vertices (all if
    ``2^k <= max_vertices``, else a random sample), random interior points and
    the power-iteration point, then polishes the best ones by a projected
    ascent of a real eigenvalue (for complex ``M`` real eigenvalues are not
    generic: the ascent keeps ``Im lam = 0`` by Newton steps).  This is the
    vertex/local-search strategy of the real-mu lower bounds compared by
    Seiler, Packard & Balas ("A gain-based lower bound algorithm for real and
    mixed mu problems", Automatica 46(3), 2010).

    Parameters
    ----------
    M : (n, m) array_like
    structure : BlockStructure
        Repeated real scalars only.
    n_random, max_vertices, polish : int
        Random interior starts, vertex budget, number of starts polished.
    seed : int

    Returns
    -------
    LowerBound
    """
    structure = check_structure(structure)
    bad = [b.name for b in structure if b.kind != "real"]
    if bad:
        raise ValueError(f"real_lower_bound needs real blocks only; blocks {bad} are not real")
    M = check_matrix(M, structure, stack=False)
    k = len(structure)
    E = [_unit_block(structure, i) for i in range(k)]
    rng = np.random.default_rng(seed)
    starts = []
    if 2**k <= max_vertices:
        grid = np.array(np.meshgrid(*[[-1.0, 1.0]] * k, indexing="ij")).reshape(k, -1).T
        starts.extend(grid)
    else:
        starts.extend(rng.choice([-1.0, 1.0], size=(max_vertices, k)))
    starts.extend(rng.uniform(-1, 1, size=(n_random, k)))
    pw = power_iteration(M, structure, restarts=2, seed=seed)
    if pw.value > 0:
        qp = np.array([v for v in pw.values], float)
        starts.append(qp / np.max(np.abs(qp)))

    def score(q):
        lam = np.linalg.eigvals(M @ sum(qi * Ei for qi, Ei in zip(q, E)))
        return float(np.max(np.abs(lam) / (1 + 1e3 * np.abs(lam.imag)
                                            / np.maximum(np.abs(lam), _TINY))))

    starts = sorted(starts, key=score, reverse=True)
    best = (pw.value, None)
    for q0 in starts[:polish] + starts[polish:]:
        for q in ([q0, _real_eig_ascent(M, q0, E)] if polish > 0 else [q0]):
            Q = sum(qi * Ei for qi, Ei in zip(q, E))
            cand = mu_from_delta(M, structure, Q)
            if cand[0] > best[0]:
                best = cand
        polish -= 1
    if best[1] is None:
        return pw if pw.value > 0 else _empty(structure, "real-search")
    return _result(M, structure, best[0], best[1], "real-search")


def lower_bound(M, structure, method: str = "auto", **kwargs):
    """Mixed-mu lower bound; stacks of frequencies give a list.

    Parameters
    ----------
    M : (n, m) or (nw, n, m) array_like
    structure : BlockStructure
    method : {"auto", "power", "real"}
        ``"auto"``: both for purely real structures (keeping the larger),
        power iteration otherwise.
    **kwargs
        Passed to :func:`power_iteration` or :func:`real_lower_bound`.
    """
    structure = check_structure(structure)
    Ms = check_matrix(M, structure)
    if method not in ("auto", "power", "real"):
        raise ValueError(f"method must be 'auto', 'power' or 'real', got {method!r}")
    all_real = all(b.kind == "real" for b in structure)
    if method == "real" and not all_real:
        raise ValueError("method='real' needs a structure of real blocks only")

    def one(Mk):
        if method == "power" or (method == "auto" and not all_real):
            return power_iteration(Mk, structure, **kwargs)
        return real_lower_bound(Mk, structure, **kwargs)

    return [one(Mk) for Mk in Ms] if Ms.ndim == 3 else one(Ms)
