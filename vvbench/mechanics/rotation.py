"""Rotations: numeric matrices and their exact LFT in ``sigma = tan(theta / 4)`` or ``tan(theta / 2)``.

A rotation by ``phi`` about a unit axis ``u`` is the Cayley transform
``(I - t K)^-1 (I + t K)`` with ``K = skew(u)`` and ``t = tan(phi / 2)``
(Cayley, 1846; see Shuster, "A survey of attitude representations", J.
Astronaut. Sci. 41(4), 1993).  With ``t = tan(theta / 4)`` this is the
rotation by ``theta / 2``; its square is the rotation by ``theta``, rational in
``t`` for the whole circle ``theta in [-pi, pi]``, ``t in [-1, 1]``
(Dubanchet, 2016; the ``6x6 v-u_rotation`` block of SDTlib).  On half the
circle, ``theta in [-pi/2, pi/2]``, ``t = tan(theta / 2)`` lies in
``[-1, 1]`` and the rotation is one Cayley form, half the repetitions.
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


def _cayley_lft(axis, sigma: Parameter) -> LFR:
    """``(I - t K)^-1 (I + t K)``, ``K = skew(axis)``, with ``t`` the normalized value of ``sigma``.

    ``= I + 2 U t (I - t V U)^-1 V`` with the rank-2 factorization ``K = U V``
    (push-through identity), so that the block is ``t I2`` instead of ``t I3``.
    """
    u = _vec3(axis, "axis")
    u = u / np.linalg.norm(u)
    Uk, S, Vt = np.linalg.svd(skew(u))
    U = Uk[:, :2] * S[:2]
    V = Vt[:2]
    M = np.block([[V @ U, V], [2.0 * U, np.eye(3)]])
    return LFR(M, [(sigma.name, 2)], {sigma.name: sigma})


def _unit_range(sigma: Parameter, maps) -> bool:
    return sigma.map in maps and sigma._affine == (0.0, 1.0)


def half_rotation_lft(axis, sigma: Parameter) -> LFR:
    """Rotation by ``theta / 2`` about ``axis`` as an LFT in ``sigma = tan(theta / 4)``, ``sigma I2``."""
    if not _unit_range(sigma, ("tan4",)):
        raise ValueError(
            f"the rotation parameter must be a 'tan4' angle on [-pi, pi] (restrict the LFR afterwards), "
            f"{sigma.name!r} has map {sigma.map!r} on [{sigma.low}, {sigma.high}]"
        )
    return _cayley_lft(axis, sigma)


def rotation_lft(axis, sigma: Parameter) -> LFR:
    """Rotation by ``theta`` about ``axis``.

    For a ``'tan4'`` angle on ``[-pi, pi]``, the square of
    :func:`half_rotation_lft` (``sigma I4``); for a ``'tan2'`` angle on
    ``[-pi/2, pi/2]``, the Cayley form in ``tan(theta / 2)`` itself (``sigma I2``).
    """
    if _unit_range(sigma, ("tan2",)):
        return _cayley_lft(axis, sigma)
    if not _unit_range(sigma, ("tan4",)):
        raise ValueError(
            f"the rotation parameter must be a 'tan4' angle on [-pi, pi] or a 'tan2' angle on [-pi/2, pi/2] "
            f"(restrict the LFR afterwards), {sigma.name!r} has map {sigma.map!r} on [{sigma.low}, {sigma.high}]"
        )
    h = half_rotation_lft(axis, sigma)
    return h @ h


def rotation6_lft(axis, sigma: Parameter) -> LFR:
    """The 6x6 DCM ``blkdiag(R, R)`` of a rotation by ``theta`` about ``axis`` (``sigma I8``; ``I4`` in ``'tan2'``)."""
    r = rotation_lft(axis, sigma)
    return block_diag(r, rotation_lft(axis, sigma))
