"""Kinematic models of rigid bodies: the 6x6 transport and the 6x6 DCM.

Conventions of docs/benchmark.md, section 1 (Alazard et al., "Two-input two-output port
model for mechanical systems", AIAA GNC 2015): a motion is ``[v; w]``, a
wrench ``[F; T]``; ``tau(r)`` with ``r = P - Q`` carries the motion of point
Q of a rigid body to its point P, its transpose carries a wrench from P back
to Q.
"""

from __future__ import annotations

import numpy as np


def _vec3(r, name: str = "vector") -> np.ndarray:
    r = np.asarray(r, dtype=float)
    if r.shape != (3,) or not np.all(np.isfinite(r)):
        raise ValueError(f"{name} must be 3 finite numbers, got {r!r}")
    return r


def skew(r) -> np.ndarray:
    """Cross-product matrix: ``skew(r) @ x == cross(r, x)``."""
    x, y, z = _vec3(r)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def tau(r) -> np.ndarray:
    """Kinematic model ``[[I3, -skew(r)], [0, I3]]`` between two points, ``r = P - Q``.

    ``a_P = tau(P - Q) @ a_Q``; ``tau(a) @ tau(b) == tau(a + b)``.
    """
    T = np.eye(6)
    T[:3, 3:] = -skew(r)
    return T


def dcm6(P) -> np.ndarray:
    """The 6x6 DCM ``blkdiag(P, P)`` of a 3x3 DCM (checked orthonormal)."""
    P = np.asarray(P, dtype=float)
    if P.shape != (3, 3) or not np.allclose(P @ P.T, np.eye(3), atol=1e-9):
        raise ValueError(f"a DCM must be a 3x3 orthonormal matrix, got {P!r}")
    return np.kron(np.eye(2), P)


def rigid_mass(mass: float, inertia, com=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Direct dynamic model of a rigid body at a point Q: ``tau(C-Q)^T blkdiag(m I, J_C) tau(C-Q)``.

    Parameters
    ----------
    mass : float
    inertia : (3, 3) array
        Inertia at the centre of mass C.
    com : (3,) array
        ``C - Q``: the centre of mass seen from the reference point Q.
    """
    J = np.asarray(inertia, dtype=float)
    if J.shape != (3, 3) or not np.allclose(J, J.T):
        raise ValueError(f"inertia must be a symmetric 3x3 matrix, got {J!r}")
    if not mass > 0:
        raise ValueError(f"mass must be positive, got {mass!r}")
    T = tau(_vec3(com, "com"))
    D = np.zeros((6, 6))
    D[:3, :3] = mass * np.eye(3)
    D[3:, 3:] = J
    return T.T @ D @ T
