"""Rotations: numeric matrices and their exact LFT in ``sigma = tan(theta / 4)``.

A rotation by ``phi`` about a unit axis ``u`` is the Cayley transform
``(I - t K)^-1 (I + t K)`` with ``K = skew(u)`` and ``t = tan(phi / 2)``
(Cayley, 1846; see Shuster, "A survey of attitude representations", J.
Astronaut. Sci. 41(4), 1993).  With ``t = tan(theta / 4)`` this is the
rotation by ``theta / 2``; its square is the rotation by ``theta``, rational in
``t`` for the whole circle ``theta in [-pi, pi]``, ``t in [-1, 1]``
(Dubanchet, 2016; the ``6x6 v-u_rotation`` block of SDTlib).
"""

from __future__ import annotations

import numpy as np

from ..lft import LFR, Parameter, block_diag
from .kinematics import _vec3, skew


def axis_rotation(axis, angle: float) -> np.ndarray:
    """Rotation matrix by ``angle`` (rad) about ``axis`` (Rodrigues' formula)."""
    u = _vec3(axis, "axis")
    n = np.linalg.norm(u)
    if n == 0:
        raise ValueError("the rotation axis must be non-zero")
    K = skew(u / n)
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


def rx(angle: float) -> np.ndarray:
    """``[[1, 0, 0], [0, cos, -sin], [0, sin, cos]]``."""
    return axis_rotation((1.0, 0.0, 0.0), angle)


def half_rotation_lft(axis, sigma: Parameter) -> LFR:
    """Rotation by ``theta / 2`` about ``axis`` as an LFT in ``sigma = tan(theta / 4)``, ``sigma I2``.

    ``(I - s K)^-1 (I + s K) = I + 2 U s (I - s V U)^-1 V`` with the rank-2
    factorization ``K = U V`` (push-through identity), so that the block is
    ``s I2`` instead of ``s I3``.
    """
    if sigma.map != "tan4" or sigma._affine != (0.0, 1.0):
        raise ValueError(
            f"the rotation parameter must be a 'tan4' angle on [-pi, pi] (restrict the LFR afterwards), "
            f"{sigma.name!r} has map {sigma.map!r} on [{sigma.low}, {sigma.high}]"
        )
    u = _vec3(axis, "axis")
    u = u / np.linalg.norm(u)
    Uk, S, Vt = np.linalg.svd(skew(u))
    U = Uk[:, :2] * S[:2]
    V = Vt[:2]
    M = np.block([[V @ U, V], [2.0 * U, np.eye(3)]])
    return LFR(M, [(sigma.name, 2)], {sigma.name: sigma})


def rotation_lft(axis, sigma: Parameter) -> LFR:
    """Rotation by ``theta`` about ``axis``: the square of :func:`half_rotation_lft` (``sigma I4``)."""
    h = half_rotation_lft(axis, sigma)
    return h @ h


def rotation6_lft(axis, sigma: Parameter) -> LFR:
    """The 6x6 DCM ``blkdiag(R, R)`` of a rotation by ``theta`` about ``axis`` (``sigma I8``)."""
    r = rotation_lft(axis, sigma)
    return block_diag(r, rotation_lft(axis, sigma))
