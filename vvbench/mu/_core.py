"""Shared plumbing of the mu kernels: input checks, block indexing, the LFT.

Shapes follow :mod:`vvbench.lft.structure`: ``Delta`` is
``(structure.rows, structure.cols)``, so the uncertainty part ``M11`` of the
matrix is ``(structure.cols, structure.rows)`` (rows are the block inputs
``z``, columns the block outputs ``w``).  A worst-case-gain problem appends
``n_out`` performance outputs (rows) and ``n_in`` performance inputs
(columns).
"""

from __future__ import annotations

import numpy as np

from vvbench.lft.structure import BlockStructure


def check_structure(structure) -> BlockStructure:
    if not isinstance(structure, BlockStructure):
        raise ValueError(
            f"structure must be a vvbench.lft.BlockStructure, got {type(structure).__name__}"
        )
    if len(structure) == 0:
        raise ValueError("structure has no block; expected at least one uncertainty block")
    return structure


def check_matrix(M, structure: BlockStructure, n_out: int = 0, n_in: int = 0,
                 stack: bool = True) -> np.ndarray:
    """Return ``M`` as a complex array of shape ``(nw, rows, cols)`` (or 2-D).

    Raises ValueError naming the shape found and the one the structure
    implies, so that a caller who swapped ``rows`` and ``cols`` sees it.
    """
    structure = check_structure(structure)
    for name, v in (("n_out", n_out), ("n_in", n_in)):
        if int(v) != v or v < 0:
            raise ValueError(f"{name} must be a non-negative integer, got {v!r}")
    M = np.asarray(M)
    if not np.issubdtype(M.dtype, np.number):
        raise ValueError(f"M must be a numeric array, got dtype {M.dtype}")
    M = M.astype(complex)
    expected = (structure.cols + int(n_out), structure.rows + int(n_in))
    ndim_ok = (2, 3) if stack else (2,)
    if M.ndim not in ndim_ok or M.shape[-2:] != expected:
        what = "(n, m) or (nw, n, m)" if stack else "(n, m)"
        raise ValueError(
            f"M has shape {M.shape}; expected {what} with (n, m) = {expected} "
            f"(structure.cols + n_out, structure.rows + n_in) for {structure!r}"
        )
    if not np.all(np.isfinite(M)):
        raise ValueError("M has non-finite entries (a pole on the frequency grid?)")
    return M


def herm(X) -> np.ndarray:
    """The Hermitian part ``(X + X^H) / 2`` of a square matrix, as a complex array.

    Solvers and rounding leave scalings and slack matrices Hermitian only to
    working precision; eigenvalue tests and Cholesky factors need them exactly so.
    """
    X = np.asarray(X, complex)
    return (X + X.conj().T) / 2


def block_slices(structure: BlockStructure):
    """Per block: (block, slice of w = rows of Delta, slice of z = cols of Delta)."""
    return list(zip(structure, structure.slices("rows"), structure.slices("cols")))


def real_indices(structure: BlockStructure) -> list[int]:
    return [i for i, b in enumerate(structure) if b.kind == "real"]


def assemble_delta(structure: BlockStructure, values) -> np.ndarray:
    """``Delta`` from one value per block (complex dtype always)."""
    D = np.zeros((structure.rows, structure.cols), dtype=complex)
    for (b, rs, cs), v in zip(block_slices(structure), values):
        D[rs, cs] = v * np.eye(b.rows) if b.is_scalar else v
    return D


def upper_lft(M: np.ndarray, Delta: np.ndarray, n_z: int, n_w: int) -> np.ndarray:
    """F_u(M, Delta) = M22 + M21 Delta (I - M11 Delta)^-1 M12 (Zhou, Doyle, Glover 1996)."""
    M11, M12 = M[:n_z, :n_w], M[:n_z, n_w:]
    M21, M22 = M[n_z:, :n_w], M[n_z:, n_w:]
    X = np.linalg.solve(np.eye(n_z) - M11 @ Delta, M12)
    return M22 + M21 @ Delta @ X


def structured_norm(structure: BlockStructure, values) -> float:
    """max_i ||Delta_i||_2: the size of a structured perturbation."""
    out = 0.0
    for b, v in zip(structure, values):
        out = max(out, abs(v) if b.is_scalar else np.linalg.norm(v, 2))
    return float(out)
