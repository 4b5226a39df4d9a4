"""The toolkit for writing analyzers: the kernels the shipped analyzers are built on."""

from .bands import DEFAULT_TOL, certify, local_witness, search_first
from .workers import Outcome, run_in_workers

__all__ = ["DEFAULT_TOL", "Outcome", "certify", "local_witness", "run_in_workers", "search_first"]
