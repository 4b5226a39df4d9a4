"""The three requirements of docs/benchmark.md, section 6, as channel selections of the closed loop."""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ..lft import LFR
from . import data
from .loop import INPUTS, OUTPUTS, Gains, closed_loop


@dataclass(frozen=True)
class Requirement:
    """One requirement: a transfer of the closed loop, a norm and a bound.

    Attributes
    ----------
    id : str
        ``"req1"``, ``"req2"`` or ``"req3"``.
    title : str
    norm : {"hinf", "h2"}
    bound : float or None
        The bound the norm must not exceed over the box; ``None`` for Req3,
        which is minimized and reported as a value.
    band : (float, float) or None
        Frequency band (rad/s) of the paper's analyses; ``None``: all frequencies.
    inputs, outputs : str
        Names of the channels (see :data:`vvbench.benchmark.loop.INPUTS`).
    """

    id: str
    title: str
    norm: str
    bound: float | None
    band: tuple[float, float] | None
    outputs: str
    inputs: tuple[str, ...]
    input_scale: tuple[float, ...] | None = None
    description: str = ""

    def lft(self, gains: Gains, realization: str = "minimal") -> LFR:
        """The requirement's transfer as an LFR over the eight parameters."""
        CL = closed_loop(gains, realization)
        rows = np.arange(6)[OUTPUTS[self.outputs]]
        cols = np.concatenate([np.arange(9)[INPUTS[i]] for i in self.inputs])
        H = CL[rows, cols]
        if self.input_scale is not None:
            H = H @ LFR.constant(np.diag(1.0 / np.asarray(self.input_scale)))
        return H


REQUIREMENTS = MappingProxyType(
    {
        "req1": Requirement(
            "req1",
            "pointing",
            "hinf",
            1.0,
            (0.0, 2.0),
            "Theta~",
            ("T_ext~",),
            description="H-infinity norm of T~_ext -> Theta~ (normalized pointing error) <= 1",
        ),
        "req2": Requirement(
            "req2",
            "stability margins",
            "hinf",
            1.5,
            (0.0, 12.0),
            "T",
            ("T_ext~",),
            input_scale=tuple(data.T_EXT),
            description="H-infinity norm of the input sensitivity T_ext -> T <= 1.5 "
            "(disk margin > 0.667, gain margin > 3, phase margin > 38.9 deg per axis)",
        ),
        "req3": Requirement(
            "req3",
            "variance",
            "h2",
            None,
            None,
            "T",
            ("n_GYRO~", "n_SST~"),
            description="H2 norm of [n~_GYRO; n~_SST] -> T (wheel torque from sensor noise), minimized",
        ),
    }
)
