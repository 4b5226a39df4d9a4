"""The ``prob-boxes`` certificate: a partition of the box into good, bad and undecided boxes.

Version 2 carries the proof of every decided box (:class:`BoxProof`), the
requirement's bound and band, and the distribution of the parameters (in the
JSON of :meth:`vvbench.lft.Distribution.to_json`), so that a checker can
re-prove each status and recompute the probabilities from the problem
alone.  Version 3 lets a good box name several band proofs, each covering a
part of the band on a box that contains it (:data:`CHAINED`): a box's cover
that stopped part-way still bounds its parts below the frequency it reached.
Versions 1 (boxes and statuses only) and 2 are still read.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Mapping, Sequence

from .base import (BOX_STATUSES, CertificateError, CertificateRecord, _complex_json, _complex_matrix, _count,
                   _field, _header, _join, _list, _number, _string)
from .dg import DGIntervals

#: What a proof proves of every point of its box (:class:`BoxProof`).
PROOF_KINDS = ("band", "stability", "bad", "direction", "column")
#: The proofs a box of each status refers to, by the key of its row.
PROOFS_OF = {"good": ("band", "stability"), "bad": ("bad",), "undecided": ()}
#: The kinds of proof each key of a row may name.
KINDS_OF = {"band": ("band",), "stability": ("stability",), "bad": ("bad", "direction", "column")}
#: The keys of a row that may name a list of proofs (version 3): band proofs whose bands together
#: cover the requirement's band.
CHAINED = ("band",)


@dataclass(frozen=True, eq=False)
class BoxProof:
    """A proof about every point of the box ``[lo, hi]`` (physical values), as D-G scalings.

    Attributes
    ----------
    kind : {"band", "stability", "bad", "direction", "column"}
        ``"band"``: ``certificate`` covers its band (``certificate.band``:
        the requirement's band, or a part of it) for the LFR restricted to
        the box, every interval's value at most the bound (``||F(jw)|| <=
        bound`` at every point of the box and frequency of that band).
        ``"stability"``: it covers ``[0, inf]`` with mu records (no
        performance channels) of the uncertainty loop below 1 (no pole crosses
        the imaginary axis over the box; with one stable point, every point
        is stable).  ``"bad"``: one record at a single frequency ``w0`` of the
        band bounds the restricted LFR's *inverse*, ``||F(jw0)^-1|| <= g``
        with ``g * bound < 1`` (so ``sigma_min(F(jw0)) > bound``: the
        requirement is violated at every point).  ``"direction"``: with the
        fixed vectors ``u`` and ``v``, one record at ``w0`` bounds the
        inverse of the scalar ``u^H F(jw0) v`` (a constant LFR of the
        uncertainty: no performance state) by ``g`` with ``g |u| |v| bound
        < 1``, so ``sigma_max(F(jw0)) >= |u^H F v| / (|u| |v|) > bound`` at
        every point (a violation of a MIMO gain that ``sigma_min`` cannot
        show).  ``"column"``: with the fixed vector ``v``, one record at
        ``w0`` holds D-G scalings (no performance channels) of the S-procedure
        of :mod:`vvbench.mu.column` whose matrix is positive definite, so
        ``sigma_max(F(jw0)) >= ||F v|| / |v| > bound`` at every point.
    lo, hi : tuple of float
    certificate : DGIntervals
    u, v : ndarray or None
        ``(p, 1)`` and ``(m, 1)`` complex, for ``"direction"``; ``v`` alone for ``"column"``.
    """

    kind: str
    lo: tuple
    hi: tuple
    certificate: DGIntervals
    u: object = None
    v: object = None

    def to_json(self) -> dict:
        out = {"kind": self.kind, "lo": list(self.lo), "hi": list(self.hi),
               "certificate": self.certificate.to_json()}
        if self.kind == "direction":
            out.update(u=_complex_json(self.u), v=_complex_json(self.v))
        elif self.kind == "column":
            out.update(v=_complex_json(self.v))
        return out

    @classmethod
    def from_json(cls, obj, n: int, where: str = "proof") -> "BoxProof":
        kind = _string(_field(obj, "kind", where), _join(where, "kind"))
        if kind not in PROOF_KINDS:
            raise CertificateError(f"{_join(where, 'kind')}: expected one of {PROOF_KINDS}, got {kind!r}")
        lo = tuple(_number(x, f"{_join(where, 'lo')}") for x in _list(_field(obj, "lo", where), _join(where, "lo"), n))
        hi = tuple(_number(x, f"{_join(where, 'hi')}") for x in _list(_field(obj, "hi", where), _join(where, "hi"), n))
        if not all(a < b for a, b in zip(lo, hi)):
            raise CertificateError(f"{where}: expected lo < hi along every parameter, got {list(lo)}, {list(hi)}")
        try:
            cert = DGIntervals.from_json(_field(obj, "certificate", where))
        except CertificateError as exc:
            raise CertificateError(f"{_join(where, 'certificate')}: {exc}") from None
        u = v = None
        if kind == "direction":
            u, v = (_vector(_field(obj, name, where), _join(where, name)) for name in ("u", "v"))
        elif kind == "column":
            v = _vector(_field(obj, "v", where), _join(where, "v"))
        return cls(kind, lo, hi, cert, u, v)


def _refs(x, where, chained: bool):
    """A row's proof index, or (``chained``) a non-empty list of them, as a tuple."""
    if not chained or not isinstance(x, (list, tuple)):
        return _count(x, where)
    if not x:
        raise CertificateError(f"{where}: expected a proof index or a non-empty list of them, got []")
    return tuple(_count(i, f"{where}[{j}]") for j, i in enumerate(x))


def _vector(x, where):
    """A complex column ``{"re": [[..], ..], "im": [[..], ..]}`` of any length."""
    rows = len(_list(_field(x, "re", where), _join(where, "re")))
    if rows < 1:
        raise CertificateError(f"{where}: expected a non-empty column")
    return _complex_matrix(x, where, (rows, 1), hermitian=False)

# ----------------------------------------------------------------- prob-boxes ----

@dataclass(frozen=True, eq=False)
class ProbBox:
    """A box ``[lo, hi]`` (physical values, in the certificate's parameter order) and its status."""

    lo: tuple
    hi: tuple
    status: str
    #: ``{proof kind: index in ProbBoxes.proofs}`` (version 2): the proofs of its status; from
    #: version 3 a list of indices for a key of :data:`CHAINED` (band proofs of parts of the band).
    proofs: Mapping = field(default_factory=dict)

    def indices(self, kind: str) -> tuple:
        """The indices of the proofs of ``kind`` this box names (``()``: none)."""
        i = self.proofs.get(kind)
        return () if i is None else tuple(i) if isinstance(i, (list, tuple)) else (i,)

    def to_json(self) -> list:
        row = [list(self.lo), list(self.hi), self.status]
        refs = {k: list(v) if isinstance(v, (list, tuple)) else v for k, v in self.proofs.items()}
        return row + [refs] if refs else row


@dataclass(frozen=True, eq=False)
class ProbBoxes(CertificateRecord):
    """Kind ``"prob-boxes"``: a partition of the parameter box into good, bad and undecided boxes.

    Attributes
    ----------
    parameters : tuple of str
    ranges : tuple of (float, float)
        The box, per parameter.
    boxes : tuple of ProbBox
        Each decided box names its proofs (version 2; version 3: a good box
        may name several band proofs, whose bands together cover the band; version 4: bad
        boxes may name ``"column"`` proofs).
    history : tuple of (float, float, float, int)
        ``(seconds, lower, upper, boxes)``: the probability interval over the run.
    proofs : tuple of BoxProof
        Version 2; a proof's box contains every box that refers to it, or
        contains it shifted by whole periods of parameters that declare one
        (:attr:`vvbench.Parameter.period`: a folded branch and bound).
    bound : float or None
        The requirement's bound the statuses refer to (version 2).
    band : (float, float) or None
        Its band (version 2).
    distribution : dict or None
        The non-uniform marginals (:meth:`vvbench.lft.Distribution.to_json`; ``{}``: uniform),
        ``None`` when not stated (version 1).
    """

    kind: ClassVar[str] = "prob-boxes"
    version: ClassVar[int] = 4
    #: The versions read: 1 carries no proofs, no bound and no distribution; 2 one proof per key;
    #: 3 no ``"column"`` proofs.
    versions: ClassVar[tuple] = (1, 2, 3, 4)

    parameters: tuple
    ranges: tuple
    boxes: tuple
    history: tuple
    proofs: tuple = ()
    bound: float | None = None
    band: tuple | None = None
    distribution: dict | None = None
    source_version: int = 4

    def to_json(self) -> dict:
        out = {"kind": self.kind, "version": self.source_version, "parameters": list(self.parameters),
               "ranges": [list(r) for r in self.ranges], "boxes": [b.to_json() for b in self.boxes],
               "history": [list(h) for h in self.history]}
        if self.source_version >= 2:
            out.update({"bound": self.bound, "band": list(self.band), "distribution": self.distribution,
                        "proofs": [p.to_json() for p in self.proofs]})
        return out

    @classmethod
    def from_json(cls, obj) -> "ProbBoxes":
        version = _header(cls, obj)
        names = tuple(_string(x, f"parameters[{i}]")
                      for i, x in enumerate(_list(_field(obj, "parameters", ""), "parameters")))
        if len(set(names)) != len(names):
            raise CertificateError(f"parameters: expected distinct names, got {list(names)}")
        n = len(names)
        ranges = []
        for i, r in enumerate(_list(_field(obj, "ranges", ""), "ranges", n)):
            a, b = (_number(x, f"ranges[{i}]") for x in _list(r, f"ranges[{i}]", 2))
            if not a < b:
                raise CertificateError(f"ranges[{i}]: expected low < high, got [{a!r}, {b!r}]")
            ranges.append((a, b))
        boxes = []
        for k, row in enumerate(_list(_field(obj, "boxes", ""), "boxes")):
            where = f"boxes[{k}]"
            row = _list(row, where)
            if len(row) not in ((3,) if version == 1 else (3, 4)):
                raise CertificateError(f"{where}: expected [lo, hi, status{'' if version == 1 else '(, proofs)'}], "
                                       f"got {len(row)} entries")
            lo_, hi_, status = row[:3]
            refs = row[3] if len(row) == 4 else {}
            if not isinstance(refs, Mapping):
                raise CertificateError(f"{where}[3]: expected {{proof kind: index}}, got {refs!r}")
            lo = tuple(_number(x, f"{where}[0]") for x in _list(lo_, f"{where}[0]", n))
            hi = tuple(_number(x, f"{where}[1]") for x in _list(hi_, f"{where}[1]", n))
            bad = [j for j in range(n) if not lo[j] < hi[j]]
            if bad:
                j = bad[0]
                raise CertificateError(f"{where}: expected lo < hi along {names[j]}, got [{lo[j]!r}, {hi[j]!r}]")
            if status not in BOX_STATUSES:
                raise CertificateError(f"{where}[2]: expected one of {BOX_STATUSES}, got {status!r}")
            refs = {str(k): _refs(v, f"{where}[3][{k!r}]", version >= 3 and str(k) in CHAINED)
                    for k, v in refs.items()}
            unknown = sorted(set(refs) - set(PROOFS_OF[status]))
            if unknown:
                raise CertificateError(f"{where}[3]: a {status} box has no proofs of kind {unknown}")
            boxes.append(ProbBox(lo, hi, status, refs))
        history = []
        for k, row in enumerate(_list(_field(obj, "history", ""), "history")):
            where = f"history[{k}]"
            t, lower, upper, count = _list(row, where, 4)
            t = _number(t, f"{where}[0]")
            lower, upper = _number(lower, f"{where}[1]"), _number(upper, f"{where}[2]")
            if not 0.0 <= lower <= upper <= 1.0:
                raise CertificateError(f"{where}: expected 0 <= lower <= upper <= 1, got [{lower!r}, {upper!r}]")
            history.append((t, lower, upper, _count(count, f"{where}[3]")))
        if version == 1:
            return cls(names, tuple(ranges), tuple(boxes), tuple(history), source_version=1)
        bound = _number(_field(obj, "bound", ""), "bound")
        band = _list(_field(obj, "band", ""), "band", 2)
        band = (_number(band[0], "band[0]"), _number(band[1], "band[1]", finite=False))
        if not 0 <= band[0] <= band[1]:
            raise CertificateError(f"band: expected 0 <= wmin <= wmax, got {list(band)}")
        dist = _field(obj, "distribution", "")
        if not isinstance(dist, Mapping) or not set(dist) <= set(names):
            raise CertificateError(f"distribution: expected {{parameter: marginal}} of parameters {list(names)}, "
                                   f"got {dist!r}")
        proofs = tuple(BoxProof.from_json(p, n, f"proofs[{k}]")
                       for k, p in enumerate(_list(_field(obj, "proofs", ""), "proofs")))
        late = [k for k, p in enumerate(proofs) if p.kind == "column"]
        if late and version < 4:
            raise CertificateError(f"proofs[{late[0]}]: a column proof needs version 4, the certificate is "
                                   f"version {version}")
        for k, b in enumerate(boxes):
            for kind in b.proofs:
                for i in b.indices(kind):
                    if i >= len(proofs) or proofs[i].kind not in KINDS_OF[kind]:
                        raise CertificateError(f"boxes[{k}][3]: proof {i} is not of a kind {KINDS_OF[kind]} "
                                               f"(there are {len(proofs)} proofs)")
        return cls(names, tuple(ranges), tuple(boxes), tuple(history), proofs, bound, band, dict(dist),
                   source_version=version)

    @classmethod
    def from_rows(cls, parameters: Sequence, rows, history=(), proofs=(), bound=None, band=None,
                  distribution=None) -> "ProbBoxes":
        """From ``parameters`` (:class:`vvbench.Parameter`, their ranges the box), box rows
        ``[lo, hi, status, probability, {proof kind: index}]`` (the probability is dropped),
        history rows, and the proofs as :class:`BoxProof` or their JSON."""
        proofs = tuple(p if isinstance(p, BoxProof) else BoxProof.from_json(p, len(parameters), f"proofs[{k}]")
                       for k, p in enumerate(proofs))
        return cls(tuple(p.name for p in parameters), tuple((float(p.low), float(p.high)) for p in parameters),
                   tuple(ProbBox(tuple(map(float, r[0])), tuple(map(float, r[1])), str(r[2]),
                                 dict(r[4]) if len(r) > 4 else {}) for r in rows),
                   tuple((float(h[0]), float(h[1]), float(h[2]), int(h[3])) for h in history),
                   proofs, None if bound is None else float(bound),
                   None if band is None else (float(band[0]), float(band[1])),
                   {} if distribution is None else dict(distribution))

    def box_ranges(self, box: ProbBox) -> dict:
        """``{name: (lo, hi)}`` of one box, as :meth:`vvbench.lft.Distribution.box_probability` reads it."""
        return {n: (a, b) for n, a, b in zip(self.parameters, box.lo, box.hi)}

