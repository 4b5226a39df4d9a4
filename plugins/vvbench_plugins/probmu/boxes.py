"""prob-mu's boxes: the core box tree with what the branch and bound knows of each box."""

from __future__ import annotations

import numpy as np

from vvbench.lft import Box

GOOD, BAD, UNDECIDED = "good", "bad", "undecided"


class ProbBox(Box):
    """A sub-box in physical units (angles in radians) and what is known of it.

    ``perf`` and ``stable`` are inherited by the parts (:meth:`child`): a band
    bound or a robust stability proof of a box holds on each of its parts, and
    so do the scalings that proved it (``hints``, ``stab_hints``: tried first
    on the parts).

    Attributes
    ----------
    prob : float
        Probability of the box and its images (folded parameters).
    status : {"good", "bad", "undecided"}
    perf : bool
        The band bound is proved on this box (a D-G band cover), stability aside.
    stable : bool
        No closed-loop pole crosses the imaginary axis over the box.
    excess_good, excess_bad : float
        How far the last single-frequency D-G bound of an ancestor (at its
        worst point's peak, or where its band cover stopped above the bound)
        was above its points' worst value (good) or the inverse's bound above its
        points' (bad), shrunk by each split since: a proof is attempted when
        the box's own points plus that excess would pass.
    band_proof, stab_proof, bad_proof : int, list of int, or None
        Indices of the proofs (:attr:`.proofs.Prover.proofs`) of the band
        bound, the robust stability and the violation: the first two are
        inherited, made on this box or an ancestor.  The band bound is a
        list when it is made of parts: the ancestors' covers of the band's
        start (:attr:`band_parts`) and this box's of the rest.
    band_from : float or None
        Where the part of the band still to cover starts: the band's lower
        end (``None``), or how far the covers of this box's ancestors got
        (their certificates, :attr:`band_parts`, hold on every part of them).
    band_parts : list of .proofs.BandPart
        Those covers, in the band's order, shared with the ancestors' other parts.
    root : bool
        One of the pieces the branch and bound starts from.
    active : int
        Axes along which the values vary (regression): how fast an excess shrinks.
    gains : array or None
        ``sigma_min`` at the last bad attempt's frequency, at the points.
    bad_axis, axis : int or None
        The split a failed bad attempt chose; the axis to split along.
    X, vals, freqs : arrays or None
        Points known in the box (physical), their values and peak frequencies.
    """

    def __init__(self, names, lo, hi, prob: float = 0.0):
        super().__init__(names, lo, hi)
        self.prob = prob
        self.status = UNDECIDED
        self.perf = False
        self.stable = False
        self.hints: list = []
        self.stab_hints: list = []
        self.excess_good = 0.0
        self.excess_bad = 0.0
        self.band_proof: int | list | None = None
        self.band_from: float | None = None
        self.band_parts: list = []
        self.stab_proof: int | None = None
        self.bad_proof: int | None = None
        self.root = False
        self.active = 0
        self.gains: np.ndarray | None = None
        self.bad_axis: int | None = None
        self.axis: int | None = None
        self.X: np.ndarray | None = None
        self.vals: np.ndarray | None = None
        self.freqs: np.ndarray | None = None

    def child(self, lo, hi) -> ProbBox:
        """A part: the proofs, their scalings, the shrunk excesses and the points inside it are inherited."""
        c = ProbBox(self.names, lo, hi)
        c.perf, c.stable, c.active = self.perf, self.stable, self.active
        c.band_proof, c.stab_proof = self.band_proof, self.stab_proof
        c.band_from, c.band_parts = self.band_from, list(self.band_parts)
        c.hints, c.stab_hints = list(self.hints), list(self.stab_hints)
        c.excess_good, c.excess_bad = self.shrunk(self.excess_good), self.shrunk(self.excess_bad)
        if self.X is not None:
            inside = c.contains(self.X)
            c.X, c.vals, c.freqs = self.X[inside], self.vals[inside], self.freqs[inside]
        return c

    def proof_refs(self) -> dict:
        """``{proof kind: index}`` of the proofs of this box's status (what its certificate row names)."""
        if self.status == GOOD:
            return {"band": self.band_proof, "stability": self.stab_proof}
        return {"bad": self.bad_proof} if self.status == BAD else {}

    def shrunk(self, excess: float) -> float:
        """An excess of this box for one of its parts: the D-G bound's excess over the points' values
        is taken to fall linearly with the box's radius, which halving the box along one of its
        ``n`` active axes shrinks by ``2^(-1/n)``."""
        return excess * 2.0 ** (-1.0 / max(1, self.active or 1))
