"""The attitude control loop of docs/benchmark.md, section 5, closed around the uncertain plant.

Signals (all 3-vectors, one component per body axis):

    T      = RW(s) Delay(s) u + T_ext                     torque on the spacecraft at B
    Theta  = G_rot(s) T / s^2,   Omega = G_rot(s) T / s    attitude and rate
    theta_m = SST(s) Theta + n_SST,  omega_m = GYRO(s) Omega + n_GYRO
    u_i    = -(w_i / (s + w_i)) (Kp_i theta_m,i + Kv_i omega_m,i)

with the normalized inputs ``T_ext = diag(T_EXT) T~_ext``,
``n_SST = 1e-4 n~_SST``, ``n_GYRO = 1e-5 n~_GYRO`` and the normalized output
``Theta~ = diag(1 / APE) Theta``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from types import MappingProxyType

import control
import numpy as np

from ..lft import LFR, interconnect
from . import data
from .spacecraft import plant


@dataclass(frozen=True)
class Gains:
    """Gains of the decentralized PD controller with a first-order filter, per axis (x, y, z)."""

    Kp: tuple[float, float, float]
    Kv: tuple[float, float, float]
    w: tuple[float, float, float]

    def __post_init__(self) -> None:
        for name in ("Kp", "Kv", "w"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)) or not np.all(v > 0):
                raise ValueError(f"gain {name} must be 3 positive numbers (x, y, z), got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(x) for x in v))

    @classmethod
    def named(cls, name: str) -> "Gains":
        """The paper's ``"initial"`` or ``"optimal"`` (systune) gains."""
        if name not in data.GAINS:
            raise ValueError(f"unknown controller {name!r}; expected one of {sorted(data.GAINS)}")
        return cls(**data.GAINS[name])


def _diag_tf(num, den) -> control.StateSpace:
    """``I3 num(s) / den(s)`` as a state-space system (3 decoupled copies)."""
    g = control.ss(control.tf(num, den))
    return control.append(g, g, g)


def reaction_wheels() -> control.StateSpace:
    wn, z = data.RW_OMEGA, data.RW_DAMPING
    return _diag_tf([wn**2], [1.0, 2 * z * wn, wn**2])


def star_tracker() -> control.StateSpace:
    return _diag_tf([data.SST_OMEGA], [1.0, data.SST_OMEGA])


def gyro() -> control.StateSpace:
    return _diag_tf([data.GYRO_OMEGA], [1.0, data.GYRO_OMEGA])


def delay() -> control.StateSpace:
    """10 ms delay, Pade approximation of order 2 (``control.pade``)."""
    num, den = control.pade(data.DELAY, data.PADE_ORDER)
    return _diag_tf(num, den)


def controller(gains: Gains) -> control.StateSpace:
    """``u = -diag(w_i / (s + w_i)) [diag(Kp) diag(Kv)] [theta_m; omega_m]``: 3x6."""
    parts = []
    for kp, kv, w in zip(gains.Kp, gains.Kv, gains.w):
        f = control.ss(control.tf([w], [1.0, w]))
        parts.append(control.ss(f.A, f.B @ np.array([[kp, kv]]), -f.C, -f.D @ np.array([[kp, kv]])))
    K = control.append(*parts)  # inputs ordered (th_x, om_x, th_y, om_y, ...)
    # new input j is old input perm[j]: (th_x, th_y, th_z, om_x, om_y, om_z)
    perm = np.array([0, 2, 4, 1, 3, 5])
    return control.ss(K.A, K.B[:, perm], K.C, K.D[:, perm])


def _rigid_integrators() -> LFR:
    """``[Theta; Omega] = [I/s^2; I/s] acc``: states [Theta, Omega]."""
    Z, I = np.zeros((3, 3)), np.eye(3)
    return LFR.from_statespace(A=np.block([[Z, I], [Z, Z]]), B=np.vstack([Z, I]), C=np.eye(6), D=np.zeros((6, 3)))


#: Input and output channels of :func:`closed_loop`.
INPUTS = MappingProxyType({"T_ext~": slice(0, 3), "n_GYRO~": slice(3, 6), "n_SST~": slice(6, 9)})
OUTPUTS = MappingProxyType({"Theta~": slice(0, 3), "T": slice(3, 6)})


@lru_cache(maxsize=None)
def closed_loop(gains: Gains, realization: str = "minimal") -> LFR:
    """The uncertain closed loop: inputs ``[T~_ext; n~_GYRO; n~_SST]`` (9), outputs ``[Theta~; T]`` (6).

    Each block (the uncertain plant in particular) appears once in the
    interconnection, so the LFR has exactly the repetitions of the plant.
    """
    G = plant(realization)
    P = _rigid_integrators() @ G[3:6, 3:6]
    act = LFR.from_statespace(reaction_wheels()) @ LFR.from_statespace(delay())
    W_text = np.diag(data.T_EXT)
    return interconnect(
        systems=[
            (P, [("P.T", 3)], [("Theta", 3), ("Omega", 3)]),
            (act, [("act.u", 3)], [("Tc", 3)]),
            (star_tracker(), [("sst.in", 3)], [("theta_m0", 3)]),
            (gyro(), [("gyro.in", 3)], [("omega_m0", 3)]),
            (controller(gains), [("K.theta_m", 3), ("K.omega_m", 3)], [("u", 3)]),
        ],
        connections={
            "P.T": [("Tc", 1.0), ("T_ext~", W_text)],
            "act.u": [("u", 1.0)],
            "sst.in": [("Theta", 1.0)],
            "gyro.in": [("Omega", 1.0)],
            "K.theta_m": [("theta_m0", 1.0), ("n_SST~", data.NOISE_SST)],
            "K.omega_m": [("omega_m0", 1.0), ("n_GYRO~", data.NOISE_GYRO)],
        },
        inputs=[("T_ext~", 3), ("n_GYRO~", 3), ("n_SST~", 3)],
        outputs=[
            ("Theta~", [("Theta", np.diag(1.0 / data.APE))]),
            ("T", [("Tc", 1.0), ("T_ext~", W_text)]),
        ],
    )
