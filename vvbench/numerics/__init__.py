"""Numerical kernels for the analyzers: frequency responses and system norms.

All kernels take plain state-space matrices ``(A, B, C, D)`` of a
continuous-time system (or a ``control.StateSpace``), and have a ``_batch``
twin for N systems of the same dimensions stacked on a leading axis.
"""

from ._validate import is_stable
from .frequency_response import freqresp, freqresp_batch
from .h2 import h2_norm, h2_norm_batch
from .hinf import hinf_norm, hinf_norm_batch

__all__ = [
    "freqresp", "freqresp_batch", "h2_norm", "h2_norm_batch",
    "hinf_norm", "hinf_norm_batch", "is_stable",
]
