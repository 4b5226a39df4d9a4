"""The initial controller tuning of the paper (section "Problem statement").

Each axis is taken as a rigid, decoupled inertia ``J_i / s^2`` with ``J`` the
rotational block of the spacecraft's DC mass ``D_SC(0)`` (the inverse of the
model's DC gain), and tuned for:

- a static pointing error ``T_ext,i / Kp_i`` within ``APE_i``:
  ``w_r,i = sqrt(T_ext,i / (J_ii APE_i))``;
- a closed-loop damping ``xi = 0.7`` at that bandwidth:
  ``Kp_i = J_ii w_r,i^2``, ``Kv_i = 2 xi J_ii w_r,i``;
- a filter at ``w_i = 20 w_r,i``.
"""

from __future__ import annotations

import numpy as np

from . import data
from .loop import Gains
from .spacecraft import direct_model


def spacecraft_inertia(realization: str = "minimal", values: dict | None = None) -> np.ndarray:
    """``J_SC``: the rotational block of ``D_SC(0)`` at the given (default nominal) parameters."""
    D = direct_model(realization)
    D0 = D.freqresp(values or {}, [0.0])[0].real
    return D0[3:, 3:]


def initial_tuning(
    inertia: np.ndarray | None = None,
    *,
    damping: float = data.TUNING_DAMPING,
    filter_ratio: float = data.TUNING_FILTER_RATIO,
) -> Gains:
    """The paper's initial gains, derived from the model.

    Parameters
    ----------
    inertia : (3, 3) array, optional
        Spacecraft inertia at B; default :func:`spacecraft_inertia` (nominal).
    damping : float
        Closed-loop damping ratio ``xi``.
    filter_ratio : float
        Filter frequency over the bandwidth.

    Returns
    -------
    Gains
    """
    J = spacecraft_inertia() if inertia is None else np.asarray(inertia, dtype=float)
    if J.shape != (3, 3):
        raise ValueError(f"inertia must be 3x3, got shape {J.shape}")
    Jd = np.diag(J)
    wr = np.sqrt(data.T_EXT / (Jd * data.APE))
    return Gains(Kp=tuple(Jd * wr**2), Kv=tuple(2 * damping * Jd * wr), w=tuple(filter_ratio * wr))
