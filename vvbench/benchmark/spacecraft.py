"""The flexible spacecraft of docs/benchmark.md, section 3 as an exact LFR, in three realizations.

``D_SC(s) = blkdiag(mB I3, J_B) + sum_i tau(P_i - B)^T R6_i M_P(s) R6_i^T tau(P_i - B)``
and the plant ``G(s) = D_SC(s)^-1`` (wrench at B -> acceleration at B, in R_b).

``"paper"``
    Each array seen through its own 6x6 rotation on both sides (4 rotations,
    ``sigma4 I8`` each: 32), each mode as ``ss(A(w), B, C(w), 0)`` (``w I4``
    per array): the 62 repetitions of docs/benchmark.md, section 4.
``"minimal"``
    The same system with fewer repetitions, by two exact rewritings:

    1. Both arrays turn about the same body axis.  Array 1 turns by theta
       about ``x_a1 = P_a1(0) e_x``, array 2 by theta about
       ``-x_a2 = -P_a2(0) e_x``; both vectors are ``z_b``.  So
       ``R6_i(theta) = Rz6(theta) R6_i(0)``.  And ``P_1 - P_2`` is along
       ``z_b``, so ``tau(P_1 - P_2)`` commutes with ``Rz6``: the two
       contributions share one sandwich
       ``tau(P_2 - B)^T Rz6 [tau(P_1 - P_2)^T Y_1 tau(P_1 - P_2) + Y_2] Rz6^T tau(P_2 - B)``
       with ``Y_i = R6_i(0) M_P R6_i(0)^T``: ``sigma4 I16`` instead of ``I32``.
    2. Each mode in the states ``[w eta, eta']``, where ``w`` enters with
       rank 2 (``w I2`` per mode and array).

    Repetitions: mB 3, JBxx/JByy/JBzz 1 each, w1/w2/w3 4 each, theta 16: 34.
``"folded"``
    The minimal realization with theta on one period, ``[-pi/2, pi/2]``
    (:data:`vvbench.benchmark.data.THETA_ONE_PERIOD`).  The closed loop has
    period pi in theta (docs/benchmark.md, section 2), so this is the same
    set of systems as the whole circle; on it ``tan(theta / 2)`` lies in
    ``[-1, 1]`` and each rotation is one Cayley form instead of two
    (:func:`vvbench.mechanics.rotation_lft`): theta 8, 26 in all.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..lft import LFR
from ..mechanics import FlexibleAppendage, dcm6, rigid_body_lft, rotation6_lft, tau
from ..mechanics.rotation import axis_rotation
from . import data

REALIZATIONS = ("minimal", "paper", "folded")


def solar_array() -> FlexibleAppendage:
    """One solar array (both are identical), frequencies as the uncertain parameters w1, w2, w3."""
    p = data.PARAMETERS_BY_NAME
    return FlexibleAppendage(
        mass=data.MA,
        inertia=data.JA,
        com=data.OA_A,
        frequencies=(p["w1"], p["w2"], p["w3"]),
        damping=data.MODE_DAMPING,
        participation=data.L_P,
    )


def _main_body() -> LFR:
    p = data.PARAMETERS_BY_NAME
    J = data.JB_NOMINAL
    return rigid_body_lft(p["mB"], (p["JBxx"], p["JByy"], p["JBzz"]), (J[0, 1], J[0, 2], J[1, 2]))


def _array_axes_body() -> list[np.ndarray]:
    """The axis of rotation of each array, in R_b."""
    return [s * P[:, 0] for s, P in zip(data.ARRAY_AXIS_SIGN, (data.P_A1_0, data.P_A2_0))]


@lru_cache(maxsize=None)
def direct_model(realization: str = "minimal") -> LFR:
    """``D_SC(s)``: 6x6 LFR, acceleration at B -> wrench at B, in R_b."""
    if realization not in REALIZATIONS:
        raise ValueError(f"realization {realization!r} is not one of {REALIZATIONS}")
    theta = data.THETA_ONE_PERIOD if realization == "folded" else data.PARAMETERS_BY_NAME["theta"]
    arr = solar_array()
    body = _main_body()
    attach = (data.OB_P1, data.OB_P2)
    P0 = (data.P_A1_0, data.P_A2_0)
    if realization == "paper":
        D = body
        for P, r, sign in zip(P0, attach, data.ARRAY_AXIS_SIGN):
            R6 = LFR.constant(dcm6(P)) @ rotation6_lft(sign * np.array([1.0, 0.0, 0.0]), theta)
            R6T = rotation6_lft(sign * np.array([1.0, 0.0, 0.0]), theta).T @ LFR.constant(dcm6(P).T)
            T = tau(r - data.OB_B)
            D = D + LFR.constant(T.T) @ R6 @ arr.lft("paper") @ R6T @ LFR.constant(T)
        return D.reorder(data.PARAMETER_NAMES)
    axes = _array_axes_body()
    d12 = data.OB_P1 - data.OB_P2
    if not np.allclose(axes[0], axes[1]) or np.linalg.norm(np.cross(d12, axes[0])) > 1e-12:
        raise ValueError("the minimal realization needs both arrays to turn about one axis through P1 - P2")
    T12 = tau(d12)
    Y = [LFR.constant(dcm6(P)) @ arr.lft("minimal") @ LFR.constant(dcm6(P).T) for P in P0]
    Ysum = LFR.constant(T12.T) @ Y[0] @ LFR.constant(T12) + Y[1]
    T2 = tau(data.OB_P2 - data.OB_B)
    Rz = rotation6_lft(axes[0], theta)
    Rzt = rotation6_lft(axes[0], theta).T
    D = body + LFR.constant(T2.T) @ Rz @ Ysum @ Rzt @ LFR.constant(T2)
    return D.reorder(data.PARAMETER_NAMES)


@lru_cache(maxsize=None)
def plant(realization: str = "minimal") -> LFR:
    """``G(s) = D_SC(s)^-1``: 6x6 LFR, wrench at B -> acceleration at B, in R_b."""
    return direct_model(realization).inv()


# ----------------------------------------------------------------- direct
def direct_dsc(s, values: dict[str, float] | None = None) -> np.ndarray:
    """``D_SC(s)`` evaluated directly from docs/benchmark.md, section 3 (trigonometric DCMs, no LFT).

    Parameters
    ----------
    s : array of complex
    values : dict
        Physical parameter values; missing names are nominal.

    Returns
    -------
    (len(s), 6, 6) complex array
    """
    v = {p.name: p.nominal for p in data.PARAMETERS}
    v.update(values or {})
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    J = data.JB_NOMINAL.copy()
    J[0, 0], J[1, 1], J[2, 2] = v["JBxx"], v["JByy"], v["JBzz"]
    D = np.zeros((len(s), 6, 6), dtype=complex)
    D[:, :3, :3] = v["mB"] * np.eye(3)
    D[:, 3:, 3:] = J
    arr = solar_array()
    MP = arr.direct(s, (v["w1"], v["w2"], v["w3"]))
    for P0, r, sign in zip((data.P_A1_0, data.P_A2_0), (data.OB_P1, data.OB_P2), data.ARRAY_AXIS_SIGN):
        P = P0 @ axis_rotation((1.0, 0.0, 0.0), sign * v["theta"])
        R6 = dcm6(P)
        T = tau(r - data.OB_B)
        D = D + (T.T @ R6)[None] @ MP @ (R6.T @ T)[None]
    return D
