"""The base of the certificate records and the readers that validate their JSON fields."""

from __future__ import annotations

import math
from typing import ClassVar, Mapping

import numpy as np

from vvbench.lft.structure import Block

#: The statuses of a box of a ``"prob-boxes"`` certificate.
BOX_STATUSES = ("good", "bad", "undecided")
#: Relative asymmetry up to which a scaling matrix counts as Hermitian (rounding of a solver's output).
HERMITIAN_RTOL = 1e-9


class CertificateError(ValueError):
    """A certificate that does not have the format its kind defines (one line: field and expectation)."""


# ----------------------------------------------------------------- field readers ----

_PER_BLOCK = " (one per block of the structure)"

def _field(obj, key, where):
    if not isinstance(obj, Mapping):
        raise CertificateError(f"{where or 'certificate'}: expected a JSON object, got {type(obj).__name__}")
    if key not in obj:
        raise CertificateError(f"{_join(where, key)}: missing")
    return obj[key]


def _join(where, key):
    if isinstance(key, int):
        return f"{where}[{key}]"
    return f"{where}.{key}" if where else key


def _number(x, where, finite=True) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise CertificateError(f"{where}: expected a number, got {x!r}")
    x = float(x)
    if finite and not math.isfinite(x):
        raise CertificateError(f"{where}: expected a finite number, got {x!r}")
    return x


def _count(x, where) -> int:
    if isinstance(x, bool) or not isinstance(x, int) or x < 0:
        raise CertificateError(f"{where}: expected a non-negative integer, got {x!r}")
    return x


def _list(x, where, length=None, per="") -> list:
    if not isinstance(x, (list, tuple)):
        raise CertificateError(f"{where}: expected a list, got {type(x).__name__}")
    if length is not None and len(x) != length:
        raise CertificateError(f"{where}: expected {length} entries{per}, got {len(x)}")
    return list(x)


def _string(x, where) -> str:
    if not isinstance(x, str):
        raise CertificateError(f"{where}: expected a string, got {x!r}")
    return x


def _header(cls, obj) -> int:
    """Check ``obj``'s kind and version against the record type ``cls``; the version read
    (one of ``cls.versions``)."""
    kind = _field(obj, "kind", "")
    if kind != cls.kind:
        raise CertificateError(f"kind: expected {cls.kind!r}, got {kind!r}")
    version = _field(obj, "version", "")
    if version not in cls.versions:
        expected = cls.version if len(cls.versions) == 1 else f"one of {cls.versions}"
        raise CertificateError(f"version: expected {expected} for kind {cls.kind!r}, got {version!r}")
    return version


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def _complex_matrix(x, where, shape, hermitian: bool = True) -> np.ndarray:
    re, im = _field(x, "re", where), _field(x, "im", where)
    try:
        m = np.asarray(re, float) + 1j * np.asarray(im, float)
    except (TypeError, ValueError):
        raise CertificateError(f"{where}: expected 're' and 'im' as {shape[0]}x{shape[1]} lists of numbers") from None
    if m.shape != shape:
        raise CertificateError(f"{where}: expected a {shape[0]}x{shape[1]} matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise CertificateError(f"{where}: expected finite entries")
    if hermitian and np.abs(m - m.conj().T).max(initial=0.0) > HERMITIAN_RTOL * max(np.abs(m).max(initial=0.0), 1e-300):
        raise CertificateError(f"{where}: expected a Hermitian matrix")
    return _frozen(m)


def _real_matrix(x, where, shape, symmetry: str = "") -> np.ndarray:
    """A real ``shape`` matrix from nested lists; ``symmetry`` ``"symmetric"`` or ``"skew"`` checks it
    up to :data:`HERMITIAN_RTOL` (a checker takes the exact symmetric or skew part)."""
    try:
        m = np.asarray(x, float)
    except (TypeError, ValueError):
        raise CertificateError(f"{where}: expected a {shape[0]}x{shape[1]} list of numbers") from None
    if m.shape != tuple(shape):
        raise CertificateError(f"{where}: expected a {shape[0]}x{shape[1]} matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise CertificateError(f"{where}: expected finite entries")
    if symmetry:
        sign = 1.0 if symmetry == "symmetric" else -1.0
        if np.abs(m - sign * m.T).max(initial=0.0) > HERMITIAN_RTOL * max(np.abs(m).max(initial=0.0), 1e-300):
            raise CertificateError(f"{where}: expected a {symmetry} matrix")
    return _frozen(m)


def _complex_json(m) -> dict:
    return {"re": m.real.tolist(), "im": m.imag.tolist()}


def _block(x, where) -> Block:
    name = _string(_field(x, "name", where), _join(where, "name"))
    kind = _string(_field(x, "kind", where), _join(where, "kind"))
    rows = _count(_field(x, "rows", where), _join(where, "rows"))
    cols = x.get("cols")
    if cols is not None:
        cols = _count(cols, _join(where, "cols"))
    try:
        return Block(name, kind, rows, cols)
    except ValueError as exc:
        raise CertificateError(f"{where}: {exc}") from None


# ----------------------------------------------------------------- the base ----

class CertificateRecord:
    """What every certificate type has: a ``kind``, a ``version`` and a JSON round trip.

    Two records are equal when their JSON is.
    """

    kind: ClassVar[str]
    version: ClassVar[int] = 1
    #: The versions ``from_json`` reads (the one it writes, unless older ones are still read).
    versions: ClassVar[tuple] = (1,)

    def to_json(self) -> dict:  # pragma: no cover - every concrete type defines it
        raise NotImplementedError

    @classmethod
    def from_json(cls, obj) -> "CertificateRecord":  # pragma: no cover - every concrete type defines it
        raise NotImplementedError

    def __eq__(self, other):
        if not isinstance(other, CertificateRecord) or type(self) is not type(other):
            return NotImplemented
        return self.to_json() == other.to_json()

    __hash__ = None
