"""Verification: no claim is taken on faith.

Every lower bound is re-evaluated at its witness with the problem's exact
evaluation ``problem.value`` (the ARCH-COMP practice of re-simulating every
falsifying input); a claim the witness does not reach (relative
:data:`REL_TOL`) is *refuted* and the whole row scores nothing.  This runs in
the harness's own process, on a problem object the analyzer never touched.
Upper bounds cannot be re-evaluated; their certificates go to the
``vvbench_check_certificate`` hook (:mod:`vvbench.harness.certificates`), and
their soundness against the best verified lower bound known is judged by
:mod:`vvbench.harness.scoring`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from vvbench.harness.result import MalformedResult, Result

#: Relative tolerance within which a witness must reproduce its lower bound.
REL_TOL = 1e-6


@dataclass
class Verdict:
    """What verification made of a result.

    ``lower_bound`` and ``witness`` are the result's own or, for a family
    without its own, those of its best verified member.
    """

    lower_bound: float | None = None
    witness: dict | None = None
    lower_bound_verified: bool | None = None
    lower_bound_value: float | None = None
    upper_bound: float | None = None
    refuted: bool = False
    messages: list[str] = field(default_factory=list)
    members: dict[str, dict] = field(default_factory=dict)


def evaluate_witness(problem, witness: dict) -> float:
    """The exact value the witness achieves on ``problem`` (a member's, if it names one).

    Raises
    ------
    ValueError
        The witness names an unknown member or parameter, lies outside the
        box, or lacks the frequency an H-infinity requirement needs.
    """
    target = problem
    if witness.get("member"):
        target = members_by_id(problem).get(witness["member"])
        if target is None:
            raise ValueError(f"{problem.id} has no member {witness['member']!r}")
    frequency = witness.get("frequency")
    if target.norm == "hinf" and frequency is None:
        raise ValueError("an H-infinity witness needs a frequency")
    return float(target.value(witness["parameters"], frequency=frequency if target.norm == "hinf" else None))


def reproduces(claimed: float, value: float, rel_tol: float = REL_TOL) -> bool:
    """Whether a witness achieving ``value`` supports the lower bound ``claimed``.

    A lower bound says "the worst case is at least ``claimed``"; a witness
    reaching more proves it just as well, so only a shortfall beyond the
    tolerance refutes it.
    """
    return math.isfinite(value) and value >= claimed - rel_tol * max(abs(claimed), abs(value))


def members_by_id(problem) -> dict:
    return {m.id: m for m in (getattr(problem, "members", ()) or ())}


def verify(problem, result: Result) -> Verdict:
    """Verify ``result`` on ``problem``: its lower bound and those of its members.

    Raises
    ------
    MalformedResult
        A per-member result keyed by an id that is not a member of ``problem``.
    """
    verdict = Verdict(upper_bound=result.upper_bound)
    members = members_by_id(problem)
    for key, member_result in result.members.items():
        if key not in members:
            raise MalformedResult(f"{problem.id} has no member {key!r}")
        sub = verify(members[key], member_result)
        verdict.refuted |= sub.refuted
        verdict.messages += [f"member {key}: {m}" for m in sub.messages]
        verdict.members[key] = {
            "fixed": dict(getattr(members[key], "fixed", {}) or {}),
            "lower_bound": sub.lower_bound,
            "lower_bound_verified": sub.lower_bound_verified,
            "lower_bound_value": sub.lower_bound_value,
            "witness": sub.witness,
            "upper_bound": sub.upper_bound,
        }
    if result.lower_bound is not None:
        verdict.lower_bound, verdict.witness = result.lower_bound, result.witness
        _check_lower_bound(problem, verdict)
    elif verdict.members:
        best_member_lower_bound(verdict)
    if verdict.upper_bound is None:
        verdict.upper_bound = family_upper_bound(verdict.members, members)
    if verdict.refuted:
        verdict.lower_bound_verified = False
    return verdict


def family_upper_bound(reached: dict, members) -> float | None:
    """The family's upper bound from its members' (``reached``: member id to its verdict's dict):
    the largest, where every one of ``members`` (ids) has one, else ``None``.

    The family's worst case is the largest of its members'; a member without a bound leaves it
    unbounded.
    """
    if not members or set(reached) != set(members):
        return None
    ubs = [m["upper_bound"] for m in reached.values()]
    return max(ubs) if all(u is not None for u in ubs) else None


def best_member_lower_bound(verdict: Verdict):
    """Give ``verdict`` (of a family without its own lower bound) its best verified member's
    lower bound, witness (naming the member) and value."""
    verified = [(m["lower_bound"], key, m) for key, m in verdict.members.items()
                if m["lower_bound_verified"]]
    if not verified:
        return
    lb, key, member = max(verified, key=lambda t: t[0])
    verdict.lower_bound = lb
    verdict.witness = dict(member["witness"], member=key)
    verdict.lower_bound_value = member["lower_bound_value"]
    verdict.lower_bound_verified = True


def _check_lower_bound(problem, verdict: Verdict):
    try:
        value = evaluate_witness(problem, verdict.witness)
    except Exception as exc:  # noqa: BLE001 - any failure to evaluate is a failed claim
        verdict.refuted, verdict.lower_bound_verified = True, False
        verdict.messages.append(f"lower bound {verdict.lower_bound:.9g} refuted: witness not evaluable "
                                f"({type(exc).__name__}: {exc})")
        return
    verdict.lower_bound_value = value
    if reproduces(verdict.lower_bound, value):
        verdict.lower_bound_verified = True
    else:
        verdict.refuted, verdict.lower_bound_verified = True, False
        verdict.messages.append(f"lower bound {verdict.lower_bound:.9g} refuted: its witness "
                                f"achieves {value:.9g}")
