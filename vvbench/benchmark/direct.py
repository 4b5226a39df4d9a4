"""Direct evaluation of the three requirements, frequency by frequency, without any LFT.

This is the independent reference of the LFR: ``D_SC(jw)`` from docs/benchmark.md, section 3
with trigonometric DCMs (:func:`~vvbench.benchmark.spacecraft.direct_dsc`),
inverted numerically, and the loop of docs/benchmark.md, section 5 written as transfer
functions (the Pade approximation written out, not taken from ``control``).
"""

from __future__ import annotations

import numpy as np

from . import data
from .loop import Gains
from .spacecraft import direct_dsc


def _pade2(s, T):
    """The [2/2] Pade approximant of ``exp(-s T)`` (Baker and Graves-Morris, *Pade Approximants*, 2nd ed., 1996)."""
    x = s * T
    return (1 - x / 2 + x * x / 12) / (1 + x / 2 + x * x / 12)


def direct_responses(gains: Gains, values: dict[str, float] | None, w) -> dict[str, np.ndarray]:
    """The transfers of Req1, Req2 and Req3 at one parameter point.

    Returns
    -------
    dict
        ``"req1"`` (K, 3, 3): ``T~_ext -> Theta~``; ``"req2"`` (K, 3, 3): input
        sensitivity ``T_ext -> T``; ``"req3"`` (K, 3, 6): ``[n~_GYRO; n~_SST] -> T``.
    """
    w = np.atleast_1d(np.asarray(w, dtype=float))
    s = 1j * w
    G = np.linalg.inv(direct_dsc(s, values))[:, 3:, 3:]
    wn, z = data.RW_OMEGA, data.RW_DAMPING
    rw = wn**2 / (s * s + 2 * z * wn * s + wn**2)
    act = rw * _pade2(s, data.DELAY)
    sst = data.SST_OMEGA / (s + data.SST_OMEGA)
    gy = data.GYRO_OMEGA / (s + data.GYRO_OMEGA)
    Kp, Kv, wf = (np.asarray(x) for x in (gains.Kp, gains.Kv, gains.w))
    F = wf[None, :] / (s[:, None] + wf[None, :])  # (K, 3)
    # u = -F (Kp theta_m + Kv omega_m): per-axis controller on theta_m and omega_m
    Cth = F * Kp[None, :]
    Com = F * Kv[None, :]
    Pth = G / (s * s)[:, None, None]
    Pom = G / s[:, None, None]
    # loop gain at the torque input: L = act * (Cth SST Pth + Com GYRO Pom)
    Lg = act[:, None, None] * (
        Cth[:, :, None] * sst[:, None, None] * Pth + Com[:, :, None] * gy[:, None, None] * Pom
    )
    S = np.linalg.inv(np.eye(3)[None] + Lg)
    Wt = np.diag(data.T_EXT)
    req1 = (np.diag(1 / data.APE)[None] @ Pth @ S) @ Wt[None]
    # T from the noises: T = S act u_n with u_n = -(Com n_GYRO + Cth n_SST)
    Tg = -S * (act[:, None] * Com * data.NOISE_GYRO)[:, None, :]
    Ts = -S * (act[:, None] * Cth * data.NOISE_SST)[:, None, :]
    req3 = np.concatenate([Tg, Ts], axis=2)
    return {"req1": req1, "req2": S, "req3": req3}
