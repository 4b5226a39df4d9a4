"""Kernels of structured singular value (mu) analysis at one frequency.

Lower bounds return the perturbation that achieves them; upper bounds return
scalings that certify them (:func:`check_certificate` re-verifies them without
a solver); :func:`certified_interval` extends a certificate to a frequency
interval, and :func:`cover_band` covers a whole band with such intervals,
without gaps (the kernel of every certified bound).  Structures are
:class:`vvbench.lft.BlockStructure`.

Modules: :mod:`~vvbench.mu.lower` and :mod:`~vvbench.mu.lower_gain` (lower
bounds), :mod:`~vvbench.mu.balance` (Osborne balancing),
:mod:`~vvbench.mu.upper` (:class:`DGProblem` and the upper bounds), on the
affine LMI of :mod:`~vvbench.mu.lmi_basis` solved by :mod:`~vvbench.mu.ipm`
or :mod:`~vvbench.mu.clarabel_sdp`, tested against the cvxpy formulation of
:mod:`~vvbench.mu.reference`; :mod:`~vvbench.mu.certificate` and
:mod:`~vvbench.mu.interval` (certificates at a frequency and on an interval);
:mod:`~vvbench.mu.frequency` (the frequency as a repeated real parameter of
an interval: one D-G bound for all of it); :mod:`~vvbench.mu.cover` (band
covers); :mod:`~vvbench.mu.h2` (bounds of the worst-case H2 norm from
covers of every input column on ``[0, inf]``); :mod:`~vvbench.mu.h2_lmi` (the
same bound by one storage function with multipliers, one SDP per box);
:mod:`~vvbench.mu.column` (a certified lower bound of a column's norm over the
box, by the S-procedure with D-G multipliers); :mod:`~vvbench.mu.checking`
(the re-verification of interval records from a state space alone, for the
checkers).
"""

from .certificate import (Certificate, certificate_holds, certificate_holds_at, certified_value,
                          check_certificate, lmi_matrix, make_certificate)
from .interval import FrequencyInterval, certified_interval
from .frequency import frequency_basis, frequency_matrix, frequency_structure
from .lower import LowerBound, lower_bound, mu_from_delta, power_iteration, real_lower_bound
from .lower_gain import worst_case_gain_lower_bound
from .balance import channel_scaling, osborne_scaling, scaling_vectors
from .upper import DGProblem, UpperBound, refine_certificate, upper_bound, worst_case_gain_upper_bound
# last: the cover kernel is built on the names above
from .cover import Cover, Sweeper, cover_band, cover_certificate  # noqa: E402
from .h2 import ColumnCover, H2Result, Piece, h2_cover, strictly_proper_degree  # noqa: E402
from .h2_lmi import DissipationResult, h2_dissipation  # noqa: E402
from .column import column_lower_bound, column_matrix  # noqa: E402
from .h2_lmi import applicable as dissipation_applicable  # noqa: E402
from .checking import (CertificateRejected, answered, check_band_cover, check_interval,  # noqa: E402
                       check_record_at, sample_points, scaled_system)

__all__ = [
    "FrequencyInterval", "certified_interval",
    "frequency_basis", "frequency_matrix", "frequency_structure",
    "LowerBound", "lower_bound", "mu_from_delta", "power_iteration", "real_lower_bound",
    "worst_case_gain_lower_bound",
    "Certificate", "certificate_holds", "certificate_holds_at", "certified_value", "check_certificate",
    "lmi_matrix", "make_certificate",
    "Cover", "Sweeper", "cover_band", "cover_certificate",
    "ColumnCover", "H2Result", "Piece", "h2_cover", "strictly_proper_degree",
    "DissipationResult", "h2_dissipation", "dissipation_applicable", "column_lower_bound", "column_matrix",
    "CertificateRejected", "answered", "check_band_cover", "check_interval", "check_record_at", "sample_points",
    "scaled_system",
    "DGProblem", "UpperBound", "channel_scaling", "osborne_scaling", "refine_certificate", "scaling_vectors",
    "upper_bound", "worst_case_gain_upper_bound",
]
