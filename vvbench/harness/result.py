"""What a method can claim about a problem: :class:`Result`.

A result is a claim, not a fact: the harness re-evaluates every lower bound
at its witness (:mod:`vvbench.harness.verification`) and checks certificates
through the ``vvbench_check_certificate`` hook.  Results travel between
processes as plain JSON-able dicts (:meth:`Result.to_dict`,
:meth:`Result.from_dict`), and ``from_dict`` is where a malformed result is
caught.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any


class MalformedResult(ValueError):
    """A result that breaks the :class:`Result` contract."""


@dataclass
class ProbabilityBounds:
    """Bounds on the probability that the requirement is violated.

    Parameters
    ----------
    lower, upper : float
        ``lower <= P(violation) <= upper``, each in [0, 1] (``lower`` may be 0).
    confidence : float or None
        Confidence level of the bounds when they are statistical (e.g. 0.99),
        ``None`` when they are guaranteed.
    distribution : str
        The distribution of the parameters they refer to (``"uniform"``: uniform on the box).
    """

    lower: float = 0.0
    upper: float = 1.0
    confidence: float | None = None
    distribution: str = "uniform"


@dataclass
class Result:
    """The outcome of one run of an analyzer on one problem.

    Parameters
    ----------
    lower_bound : float or None
        A value of the requirement's worst case that the method reached: the
        worst case is at least this.  Needs a ``witness``.
    witness : dict or None
        Where the lower bound is achieved:
        ``{"parameters": {name: physical value}, "frequency": w_or_None}``
        (``frequency`` in rad/s for an H-infinity requirement, ``None`` for
        H2).  On a family problem (a theta grid) add ``"member": member_id``.
        Parameters left out take their nominal value.
    upper_bound : float or None
        A value the worst case cannot exceed, as the method claims it.
    certificate : JSON-able or None
        Whatever proves the upper bound (e.g. ``{"kind": "dg-scalings",
        ...}``); checked by the ``vvbench_check_certificate`` hook when a
        checker knows its kind.
    probability : ProbabilityBounds or None
        Bounds on the probability of violating the requirement.
    evaluations : int
        Number of evaluations of the problem the method made.
    messages : list of str
        Anything the method wants the reader of the results to know.
    members : dict of str to Result
        Per-member results of a family problem (e.g. gridded mu: bounds per
        theta), keyed by member id.  When the family's own bounds are left
        out, the harness takes the largest verified member lower bound and,
        if every member has one, the largest member upper bound.
    """

    lower_bound: float | None = None
    witness: dict | None = None
    upper_bound: float | None = None
    certificate: Any = None
    probability: ProbabilityBounds | None = None
    evaluations: int = 0
    messages: list[str] = field(default_factory=list)
    members: dict[str, "Result"] = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The result as a JSON-able dict, validated (raises :class:`MalformedResult`)."""
        out = {
            "lower_bound": self.lower_bound,
            "witness": self.witness,
            "upper_bound": self.upper_bound,
            "certificate": self.certificate,
            "probability": None if self.probability is None else vars(self.probability).copy(),
            "evaluations": self.evaluations,
            "messages": list(self.messages) if isinstance(self.messages, (list, tuple)) else self.messages,
            "members": {k: _member_dict(k, v) for k, v in dict(self.members).items()},
        }
        Result.from_dict(out)  # validates: a bad field fails here, in the analyzer's process
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "Result":
        """Build and validate a result from :meth:`to_dict`'s form.

        Raises
        ------
        MalformedResult
            Naming the first field that breaks the contract.
        """
        if not isinstance(data, dict):
            raise MalformedResult(f"a result must be a dict, got {type(data).__name__}")
        unknown = set(data) - _FIELDS
        if unknown:
            raise MalformedResult(f"unknown result fields {sorted(unknown)}")
        lb = _bound(data.get("lower_bound"), "lower_bound")
        ub = _bound(data.get("upper_bound"), "upper_bound")
        witness = data.get("witness")
        if lb is not None and witness is None:
            raise MalformedResult("a lower bound needs a witness")
        if witness is not None:
            witness = _witness(witness)
        evaluations = data.get("evaluations", 0)
        if isinstance(evaluations, bool) or not isinstance(evaluations, int) or evaluations < 0:
            raise MalformedResult(f"evaluations must be an int >= 0, got {evaluations!r}")
        messages = data.get("messages", [])
        if not isinstance(messages, list) or not all(isinstance(m, str) for m in messages):
            raise MalformedResult("messages must be a list of str")
        probability = data.get("probability")
        if probability is not None:
            probability = _probability(probability)
        members = data.get("members", {}) or {}
        if not isinstance(members, dict):
            raise MalformedResult("members must be a dict of member id -> result")
        parsed = {}
        for key, member in members.items():
            if not isinstance(key, str):
                raise MalformedResult(f"member ids must be str, got {key!r}")
            try:
                parsed[key] = cls.from_dict(member)
            except MalformedResult as exc:
                raise MalformedResult(f"member {key}: {exc}") from None
        return cls(
            lower_bound=lb,
            witness=witness,
            upper_bound=ub,
            certificate=data.get("certificate"),
            probability=probability,
            evaluations=evaluations,
            messages=messages,
            members=parsed,
        )


_FIELDS = {"lower_bound", "witness", "upper_bound", "certificate", "probability",
           "evaluations", "messages", "members"}


def _member_dict(key, member):
    if not isinstance(member, Result):
        raise MalformedResult(f"member {key!r} is a {type(member).__name__}, not a Result")
    return member.to_dict()


def _number(value, what) -> float:
    # bool is an int in Python; a bound of True is a bug, not 1.0.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            import numpy as np

            if isinstance(value, np.generic) and np.isrealobj(value):
                value = float(value)
            else:
                raise TypeError
        except TypeError:
            raise MalformedResult(f"{what} must be a real number, got {value!r}") from None
    value = float(value)
    if not math.isfinite(value):
        raise MalformedResult(f"{what} must be finite, got {value}")
    return value


def _bound(value, what):
    return None if value is None else _number(value, what)


def _witness(witness) -> dict:
    if not isinstance(witness, dict) or "parameters" not in witness:
        raise MalformedResult('a witness is {"parameters": {...}, "frequency": w_or_None}')
    unknown = set(witness) - {"parameters", "frequency", "member"}
    if unknown:
        raise MalformedResult(f"unknown witness fields {sorted(unknown)}")
    params = witness["parameters"]
    if not isinstance(params, dict):
        raise MalformedResult("witness parameters must be a dict name -> value")
    out = {"parameters": {}, "frequency": None}
    for name, value in params.items():
        if not isinstance(name, str):
            raise MalformedResult(f"parameter names must be str, got {name!r}")
        out["parameters"][name] = _number(value, f"witness parameter {name}")
    if witness.get("frequency") is not None:
        out["frequency"] = _number(witness["frequency"], "witness frequency")
        if out["frequency"] < 0:
            raise MalformedResult("witness frequency must be >= 0 rad/s")
    if witness.get("member") is not None:
        if not isinstance(witness["member"], str):
            raise MalformedResult("witness member must be a member id (str)")
        out["member"] = witness["member"]
    return out


def _probability(data) -> ProbabilityBounds:
    if isinstance(data, ProbabilityBounds):
        data = vars(data)
    if not isinstance(data, dict):
        raise MalformedResult("probability must be ProbabilityBounds or its dict")
    lower = _number(data.get("lower", 0.0), "probability lower")
    upper = _number(data.get("upper", 1.0), "probability upper")
    if not 0.0 <= lower <= upper <= 1.0:
        raise MalformedResult(f"probability bounds need 0 <= lower <= upper <= 1, got {lower}, {upper}")
    confidence = data.get("confidence")
    if confidence is not None:
        confidence = _number(confidence, "probability confidence")
    return ProbabilityBounds(lower, upper, confidence, str(data.get("distribution", "uniform")))
