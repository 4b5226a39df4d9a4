"""A certificate about the problem folded on a period: kind ``"folded"``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from .base import CertificateError, CertificateRecord, _field, _header, _number, _string


@dataclass(frozen=True, eq=False)
class Folded(CertificateRecord):
    """Kind ``"folded"``: a certificate of the same bound about the problem on one period.

    A parameter that declares a period (:attr:`vvbench.Parameter.period`) and
    spans a whole number of them takes every value of the system on any one
    period already, so a bound that holds over the box with that parameter on
    one period holds over the whole box.  ``problem`` names that one-period
    problem (:attr:`vvbench.Problem.folded`: the benchmark's realization
    ``"folded"``, theta on ``[-pi/2, pi/2]`` with 26 repetitions instead of
    34) and ``certificate`` is any certificate of the bound about it::

        {"kind": "folded", "version": 1, "value": .., "problem": "req3@optimal#folded",
         "certificate": {a certificate of another kind about that problem}}

    The harness checks the fold itself, from the problem alone
    (:func:`vvbench.harness.certificates.check_fold`), and hands the inner
    certificate with the folded problem to the checkers.
    """

    kind: ClassVar[str] = "folded"

    value: float
    problem: str
    certificate: Any

    def to_json(self) -> dict:
        return {"kind": self.kind, "version": self.version, "value": self.value, "problem": self.problem,
                "certificate": self.certificate.to_json()}

    @staticmethod
    def claim(result):
        """What a folded certificate's ``value`` states of ``result``: its upper bound, else the
        upper end of its probability (None if it claims neither)."""
        if result.upper_bound is not None:
            return result.upper_bound
        return getattr(result.probability, "upper", None)

    @classmethod
    def around(cls, result, problem: str) -> dict:
        """The JSON of ``result``'s certificate (any kind, about the problem ``problem`` on one
        period) wrapped as ``"folded"``, its value the result's claim (:meth:`claim`)."""
        from . import load_certificate

        return cls(cls.claim(result), problem, load_certificate(result.certificate)).to_json()

    @classmethod
    def from_json(cls, obj) -> "Folded":
        from . import load_certificate

        _header(cls, obj)
        value = _number(_field(obj, "value", ""), "value")
        problem = _string(_field(obj, "problem", ""), "problem")
        inner = _field(obj, "certificate", "")
        if isinstance(inner, dict) and inner.get("kind") == cls.kind:
            raise CertificateError("certificate: a fold inside a fold (fold the problem once)")
        try:
            record = load_certificate(inner)
        except CertificateError as exc:
            raise CertificateError(f"certificate.{exc}") from None
        return cls(value, problem, record)
