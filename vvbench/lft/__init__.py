"""Uncertain-system algebra: named real parameters and exact upper LFTs.

>>> from vvbench.lft import LFR, Parameter
>>> k = Parameter.relative("k", 2.0, 0.5)       # k in [1, 3]
>>> H = (LFR.constant(1.0) + LFR.parameter(k)).inv()   # 1 / (1 + k)
>>> H.repetitions
{'k': 1}
>>> round(float(H.freqresp({"k": 3.0}, [0.0])[0, 0, 0].real), 12)
0.25
"""

from .boxes import Box
from .distributions import Distribution, Marginal, check_marginals
from .lfr import INTEGRATOR, LFR, append, block_diag
from .wiring import hstack, interconnect, vstack
from .parameters import Parameter
from .sensitivity import GainGradient, gain_gradient
from .structure import Block, BlockStructure

__all__ = [
    "INTEGRATOR",
    "LFR",
    "Marginal",
    "Block",
    "Box",
    "GainGradient",
    "BlockStructure",
    "Distribution",
    "Parameter",
    "append",
    "block_diag",
    "check_marginals",
    "gain_gradient",
    "hstack",
    "interconnect",
    "vstack",
]
