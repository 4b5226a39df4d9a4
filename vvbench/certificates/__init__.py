"""Certificate formats as types: what an analyzer's ``Result.certificate`` may hold.

Each kind of certificate is a frozen dataclass with a JSON round trip:
``to_json()`` gives the dict stored in ``Result.certificate`` (and in the
``certificate`` column of a result table), ``from_json(obj)`` reads one back
and validates it, raising :class:`CertificateError` (a one-line message
naming the field and what was expected).  :func:`load_certificate`
dispatches on ``obj["kind"]``.  Each format names its version:

``"dg-intervals"`` (:class:`DGIntervals`)
    D-G scalings of a worst-case-gain upper bound on frequency intervals
    covering a band (Fan, Tits & Doyle, IEEE TAC 36(1), 1991, for the bound;
    Ferreres & Biannic, IJRNC 11, 2001, for the intervals)::

        {"kind": "dg-intervals", "version": 1, "value": max of the interval values,
         "band": [wmin, wmax], "n_out": p, "n_in": m,
         "structure": [{"name": .., "kind": "real", "rows": r, "cols": r}, ...],
         "intervals": [{"lo": .., "hi": .., "w0": .., "value": ..,
                        "scaling": [per block: d_i, or the r channel scales of a repeated scalar],
                        "D": [{"re": [[..]], "im": [[..]]} per block],
                        "G": [{"re": .., "im": ..} or null per block],
                        "frequency": null or {"groups": [sizes], "basis": {"re": .., "im": ..}}}, ...]}

    ``D`` and ``G`` are given in the balanced coordinates ``T_l M T_r^-1``,
    ``T = blkdiag(d_i I or diag(t_i))`` named by ``scaling``.  An interval
    without ``frequency`` holds scalings of ``M(jw)``, extended to the
    interval through the Hamiltonian test; one with it treats the frequency
    as a repeated real parameter of the interval (:mod:`vvbench.mu.frequency`):
    its ``scaling``, ``D`` and ``G`` list the frequency blocks first (real,
    sizes ``groups``, on the states in the basis ``basis``), then the
    structure's blocks, and they make the LMI of the constant matrix ``M_w``
    negative definite (:class:`FrequencyBlocks`).

``"dg-boxes"`` (:class:`DGBoxes`)
    A split tree of the parameter box with a ``"dg-intervals"`` certificate
    on every leaf box::

        {"kind": "dg-boxes", "version": 1, "value": ..,
         "tree": {"split": name, "at": x, "children": [node, node]} | {"leaf": dg-intervals}}

``"h2-cover"`` (:class:`H2Cover`)
    An upper bound of the worst-case H2 norm: per input column, pieces of
    D-G scalings (as the intervals of ``"dg-intervals"``, of the system
    ``s^power G e_j``) bounding ``|G(jw) e_j| <= value w^-power`` on
    intervals covering ``[0, inf]``; the bound is the square root of
    ``1/pi`` times the sum of their integrals (:func:`piece_integral`)::

        {"kind": "h2-cover", "version": 1, "value": .., "n_out": p, "n_in": m, "structure": [..],
         "columns": [[{"power": k, "lo": .., "hi": .., "w0": .., "value": .., "scaling": .., "D": .., "G": ..},
                      ...], ...]}

    A ``"dg-boxes"`` tree may have ``"h2-cover"`` leaves (a branch and bound).

``"h2-dissipation"`` (:class:`H2Dissipation`)
    An upper bound of the worst-case H2 norm by one storage function with
    multipliers for the parameters (:mod:`vvbench.mu.h2_lmi`): the storage's
    ``P`` (a quadratic form in the states and the parameter channels'
    inputs), and per block the multipliers ``X, Y`` (dissipation) and
    ``Xs, Ys`` (the storage's lower bound), the states scaled by the powers
    of two ``scaling`` and the parameter channels by those of
    ``channel_scaling`` (optional: all ones where absent); the bound is
    ``sqrt(trace(B2' Px B2))``, ``Px`` the states' block of ``P``::

        {"kind": "h2-dissipation", "version": 2, "value": .., "n_out": p, "n_in": m, "structure": [..],
         "scaling": [..], "P": [[..]], "blocks": [{"X": .., "Y": .., "Xs": .., "Ys": ..}, ...],
         "channel_scaling": [..]}

    Version 1 (still read) has a storage ``x' P x`` on the states alone and
    a Popov term ``"H"`` in every block.

    A ``"dg-boxes"`` tree may have ``"h2-dissipation"`` leaves too.

``"prob-boxes"`` (:class:`ProbBoxes`)
    A partition of the parameter box into boxes classified good (the
    requirement holds everywhere in it), bad (violated everywhere) or
    undecided, as in probabilistic mu-analysis (Thai, Roos & Biannic, ACC
    2019), with the history of the probability interval::

        {"kind": "prob-boxes", "version": 4, "parameters": [names],
         "ranges": [[low, high] per parameter],
         "boxes": [[[lo per parameter], [hi per parameter], "good" | "bad" | "undecided",
                    {"band": i | [i, ...], "stability": j} | {"bad": k} | {}], ...],
         "history": [[seconds, lower, upper, boxes], ...],
         "bound": .., "band": [wmin, wmax], "distribution": {name: marginal, ...},
         "proofs": [{"kind": "band" | "stability" | "bad" | "direction", "lo": [..], "hi": [..],
                     "certificate": dg-intervals[, "u": column, "v": column]}, ...]}

    From version 2: every decided box names its proofs (:class:`BoxProof`),
    each a ``"dg-intervals"`` certificate about every point of its box (which
    contains the decided box, or contains it shifted by whole periods): a good
    box has a band cover at the bound and a robust stability cover of
    ``[0, inf]``; a bad box a bound of the inverse at one frequency below
    ``1 / bound``, of the whole system (``"bad"``) or of ``u^H F v`` for fixed
    directions ``u, v`` (``"direction"``: a MIMO gain above the bound).
    Version 3 (above) lets a good box name a list of band proofs, each
    covering a part of the band (its certificate's ``band``) on a box that
    contains the good box, together the whole band.  Version 2 names one
    proof per key; version 1 has the boxes and the history only.

``"folded"`` (:class:`Folded`)
    A certificate of another kind about the problem on one period of a
    periodic parameter (:attr:`vvbench.Problem.folded`), the same bound over
    the whole box::

        {"kind": "folded", "version": 1, "value": .., "problem": "req3@optimal#folded",
         "certificate": {..}}

    The harness checks the fold from the problem alone and gives the inner
    certificate, with the folded problem, to the checkers.

The single-frequency scalings of :class:`vvbench.mu.Certificate` are the
solver's object; :meth:`DGInterval.from_interval` reads one into a record; a checker rebuilds
the solver's object from a record's fields (``D``, ``G``, ``value``,
``scaling``).
"""
from .base import BOX_STATUSES, CertificateError, CertificateRecord, _field
from .dg import DGBoxes, DGInterval, DGIntervals, DGSplit, FrequencyBlocks, frequency_structure
from .fold import Folded
from .h2 import DissipationBlock, H2Cover, H2Dissipation, H2Piece, piece_integral
from .prob import KINDS_OF, PROOF_KINDS, PROOFS_OF, BoxProof, ProbBox, ProbBoxes

__all__ = [
    "CertificateError", "CertificateRecord", "DGInterval", "DGIntervals", "DGSplit", "DGBoxes", "FrequencyBlocks", "frequency_structure",
    "H2Cover", "H2Piece", "piece_integral", "H2Dissipation", "DissipationBlock", "BoxProof", "ProbBox", "ProbBoxes", "PROOF_KINDS", "PROOFS_OF", "KINDS_OF", "load_certificate", "KINDS", "BOX_STATUSES", "Folded",
]

KINDS = {c.kind: c for c in (DGIntervals, DGBoxes, H2Cover, H2Dissipation, ProbBoxes, Folded)}


def load_certificate(obj) -> CertificateRecord:
    """The typed certificate of ``obj`` (a certificate's JSON dict), by its ``"kind"``.

    Raises
    ------
    CertificateError
        ``obj`` is not a dict with a known ``kind``, or not of that kind's format.
    """
    if isinstance(obj, CertificateRecord):
        return obj
    kind = _field(obj, "kind", "")
    if kind not in KINDS:
        raise CertificateError(f"kind: expected one of {sorted(KINDS)}, got {kind!r}")
    return KINDS[kind].from_json(obj)
