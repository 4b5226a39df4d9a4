"""Lower bound of the worst-case gain, with the perturbation that achieves it.

A local search over the unit ball of the structure: projected gradient ascent
of ``sigma_max(F_u(M, Delta))`` from the nominal point, vertices of the real
deltas and random points (the "gain-based" search of Seiler, Packard & Balas,
"A gain-based lower bound algorithm for real and mixed mu problems",
Automatica 46(3), 2010).  The value returned is the gain at the returned
``Delta``, recomputed.
"""

from __future__ import annotations

import numpy as np

from ._core import assemble_delta, block_slices, check_matrix, check_structure, upper_lft
from .lower import _TINY, LowerBound


def _project_unit(structure, vals):
    """The nearest point of the unit ball: real deltas clipped, complex and full blocks shrunk."""
    out = []
    for b, v in zip(structure, vals):
        if b.kind == "real":
            out.append(float(np.clip(v, -1, 1)))
        elif b.kind == "complex":
            out.append(v / max(abs(v), 1.0))
        else:
            U, s, Vh = np.linalg.svd(v, full_matrices=False)
            out.append((U * np.minimum(s, 1.0)) @ Vh)
    return out


def _gain_and_grad(M, structure, vals, nz, nw):
    """sigma_max(F_u) and its gradient per block (Re tr(K^H dDelta) form)."""
    D = assemble_delta(structure, vals)
    M11, M12, M21 = M[:nz, :nw], M[:nz, nw:], M[nz:, :nw]
    try:
        R = np.linalg.solve(np.eye(nz) - M11 @ D, M12)
        L = np.linalg.solve((np.eye(nw) - D @ M11).T, M21.T).T
    except np.linalg.LinAlgError:
        return np.inf, None
    F = M[nz:, nw:] + M21 @ D @ R
    U, s, Vh = np.linalg.svd(F)
    u, v = U[:, 0], Vh[0].conj()
    lu, rv = L.conj().T @ u, R @ v
    grads = []
    for b, rs, cs in block_slices(structure):
        K = np.outer(lu[rs], rv[cs].conj())
        grads.append(np.trace(K).real if b.kind == "real" else
                     np.trace(K) if b.kind == "complex" else K)
    return float(s[0]), grads


def _starts(structure, rng, n_random, max_vertices):
    """The start points: the nominal one, the vertices of the real deltas (all of them if
    at most ``max_vertices``, else ``max_vertices`` random ones), then ``n_random`` points
    drawn in the ball; the other blocks of a vertex are random points of their sphere."""
    kr = [i for i, b in enumerate(structure) if b.kind == "real"]

    def rand_vals(vertex):
        out = []
        for b in structure:
            if b.kind == "real":
                out.append(float(rng.choice([-1.0, 1.0])) if vertex else float(rng.uniform(-1, 1)))
            elif b.kind == "complex":
                out.append(np.exp(2j * np.pi * rng.uniform()))
            else:
                X = rng.standard_normal((b.rows, b.cols)) + 1j * rng.standard_normal((b.rows, b.cols))
                out.append(X / np.linalg.norm(X, 2))
        return out

    starts = [[0.0 if b.is_scalar else np.zeros((b.rows, b.cols), complex) for b in structure]]
    if kr and 2 ** len(kr) <= max_vertices:
        for signs in np.array(np.meshgrid(*[[-1.0, 1.0]] * len(kr), indexing="ij")).reshape(len(kr), -1).T:
            v = rand_vals(True)
            for i, sgn in zip(kr, signs):
                v[i] = float(sgn)
            starts.append(v)
    else:
        starts.extend(rand_vals(True) for _ in range(max_vertices))
    starts.extend(rand_vals(False) for _ in range(n_random))
    return starts


def _ascend(M, structure, vals, iters, nz, nw):
    """Projected gradient ascent of the gain from ``vals``, step doubled on success and
    halved until the gain increases: ``(gain, point)``, gain None if the start is not well posed."""
    f, g = _gain_and_grad(M, structure, vals, nz, nw)
    if not np.isfinite(f):
        return None, vals
    step = 1.0
    for _ in range(iters):
        gn = np.sqrt(sum(np.sum(np.abs(gi) ** 2) for gi in g))
        if gn < 1e-12 * max(f, _TINY):
            break
        improved = False
        while step > 1e-10:
            new = _project_unit(structure, [v + step * gi / gn for v, gi in zip(vals, g)])
            fn, gnew = _gain_and_grad(M, structure, new, nz, nw)
            if fn > f:
                vals, f, g, improved = new, fn, gnew, True
                step *= 2
                break
            step /= 2
        if not improved or not np.isfinite(f):
            break
    return f, vals


def worst_case_gain_lower_bound(M, structure, n_out: int, n_in: int, n_random: int = 10,
                                max_vertices: int = 64, iters: int = 100, seed: int = 0) -> LowerBound:
    """Lower bound of ``max sigma_max(F_u(M, Delta))`` over the unit ball.

    Projected gradient ascent of the largest singular value (its gradient
    ``Re(u^H dF v)`` with ``dF = M21 (I - Delta M11)^-1 dDelta (I - M11
    Delta)^-1 M12``, e.g. Packard, Balas et al., the ``wcgain`` local search),
    with backtracking, from the nominal point, vertices of the real deltas
    and random points; the "gain-based" search of Seiler, Packard & Balas
    (2010).  Real deltas stay in ``[-1, 1]``, complex scalars in the unit
    disc, full blocks in the unit spectral-norm ball.

    Parameters
    ----------
    M : (n, m) array_like
        ``n = structure.cols + n_out``, ``m = structure.rows + n_in``.
    structure : BlockStructure
    n_out, n_in : int
    n_random, max_vertices, iters, seed : int

    Returns
    -------
    LowerBound
        ``value == sigma_max(F_u(M, structure.delta(values)))``.  If the
        search meets a singular ``I - M11 Delta``, the value is ``inf`` (the
        LFT is not well posed on the ball).
    """
    structure = check_structure(structure)
    if not (n_out > 0 and n_in > 0):
        raise ValueError(f"n_out and n_in must be positive, got {n_out} and {n_in}")
    M = check_matrix(M, structure, n_out, n_in, stack=False)
    nz, nw = structure.cols, structure.rows
    starts = _starts(structure, np.random.default_rng(seed), n_random, max_vertices)

    best_val, best = -1.0, None
    for vals in starts:
        f, vals = _ascend(M, structure, vals, iters, nz, nw)
        if f is None:
            return LowerBound(np.inf, tuple(vals), assemble_delta(structure, vals), 0.0, "gain-search")
        if f > best_val:
            best_val, best = f, vals
        if not np.isfinite(best_val):
            break
    vals = tuple(best)
    D = assemble_delta(structure, vals)
    value = np.linalg.svd(upper_lft(M, D, nz, nw), compute_uv=False)[0] if np.isfinite(best_val) else np.inf
    return LowerBound(float(value), vals, D, 0.0, "gain-search")
