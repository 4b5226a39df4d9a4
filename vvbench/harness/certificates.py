"""Checking the certificates of upper bounds through the ``vvbench_check_certificate`` hook.

The checkers are plugins (see :func:`vvbench.hookspecs.vvbench_check_certificate`);
this module only asks them, in an isolated process, so that a checker that
crashes or hangs costs one row's certificate status and nothing else.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from vvbench.harness.isolation import start
from vvbench.harness.result import Result

# Status of an upper bound, as the ``upper_bound_status`` column says it.
NONE = "none"            # no upper bound
CLAIMED = "claimed"      # an upper bound that no checker could check
CERTIFIED = "certified"  # every certificate checked and held
REJECTED = "rejected"    # a certificate was checked and did not hold: scores nothing
PARTIAL = "checked-partially"  # every checker found nothing wrong, some could not check all of the claim
UNSOUND = "unsound"      # below the best verified lower bound known: scores nothing


def check_certificates(hook, problem, result: Result, kill_after_s: float,
                       full: bool = False) -> tuple[str, list[str], dict, dict]:
    """Status of the upper bound of ``result``, the checkers' messages, and each checker's verdict.

    Checks the result's own certificate and those of its members, and that
    of a probability claim.  Every registered checker is asked (each in a
    process of its own, all at once), not only the first that answers: a
    certificate is :data:`CERTIFIED` only when every checker that knows its
    kind accepts it, so that two checkers written apart must agree.  A
    checker answering ``"partial"`` (it checked what the certificate shows,
    not the whole claim) makes the status :data:`PARTIAL` at best; one
    rejection makes it :data:`REJECTED`, and a rejection where another
    checker accepted is reported as a disagreement.  ``full`` is passed to
    the checkers that take it (``--full-check``: check every part of a
    certificate that a checker would otherwise sample).

    Returns
    -------
    status : str
    messages : list of str
    checks : dict
        ``{checker: {"verdict", "accepted", "rejected", "partial"[, "reason"]}}`` for the
        checkers that knew the certificate (or failed before saying): ``verdict`` is ``accepted``,
        ``rejected``, ``partial``, ``timeout`` or ``error``; ``reason`` the first rejection, partial
        answer or failure.
    seconds : dict
        ``{checker: wall-clock seconds}`` of those checkers (they run at once, each in its process).
    """
    tasks = {"": result} if _checkable(result) else {}
    tasks.update({key: sub for key, sub in result.members.items() if _checkable(sub)})
    has_ub = result.upper_bound is not None or any(s.upper_bound is not None for s in result.members.values())
    if not has_ub and not tasks:
        return NONE, [], {}, {}
    if not tasks:
        return CLAIMED, [], {}, {}
    from vvbench.harness.verification import members_by_id

    members = members_by_id(problem)
    children = {}
    for impl in reversed(hook.vvbench_check_certificate.get_hookimpls()):  # registration order
        name = impl.plugin_name.split("#")[0].rsplit(".", 1)[-1]
        extra = {"full": bool(full)} if "full" in impl.argnames else {}
        children[name] = (start(_check_all, (impl.function, problem, members, tasks, extra), kill_after_s),
                          time.monotonic())
    answers, checks, messages, seconds = {}, {}, [], {}
    for name, (child, t0) in children.items():
        outcome = child.wait()
        seconds[name] = round(time.monotonic() - t0, 3)
        if outcome.kind != "ok":
            first = outcome.message.splitlines()[0] if outcome.message else ""
            checks[name] = {"verdict": "timeout" if outcome.kind == "timeout" else "error", "accepted": 0,
                            "rejected": 0, "partial": 0, "reason": first}
            messages.append(f"certificate check {outcome.kind} ({name}): {first}")
            continue
        known = {key: answer for key, answer in outcome.value.items() if answer}
        if not known:
            del seconds[name]  # a checker that knows none of these kinds
            continue
        answers[name] = known
        count = {v: sum(1 for a in known.values() if a[0] == v) for v in (True, False, PARTIAL_ANSWER)}
        verdict = "rejected" if count[False] else "partial" if count[PARTIAL_ANSWER] else "accepted"
        checks[name] = {"verdict": verdict, "accepted": count[True], "rejected": count[False],
                        "partial": count[PARTIAL_ANSWER]}
        odd = [(key, a) for key, a in known.items() if a[0] is not True]
        if odd:
            key, answer = odd[0]
            checks[name]["reason"] = f"{key}: {answer[1]}" if key else answer[1]
        messages += _summary(name, known, odd)
    verdicts = {key: [a[key][0] for a in answers.values() if key in a] for key in tasks}
    for key, v in verdicts.items():
        if True in v and False in v:
            said = ", ".join(f"{n} {'accepts' if a[key][0] is True else 'rejects' if a[key][0] is False else 'checks partially'}"
                             for n, a in answers.items() if key in a)
            messages.insert(0, f"CHECKERS DISAGREE on the {_label(key)}: {said}")
    if any(False in v for v in verdicts.values()):
        return REJECTED, messages, checks, seconds
    if any(c["verdict"] in ("timeout", "error") for c in checks.values()):
        return CLAIMED, messages, checks, seconds
    if all(v for v in verdicts.values()):
        return (PARTIAL if any(PARTIAL_ANSWER in v for v in verdicts.values()) else CERTIFIED), messages, checks, seconds
    return CLAIMED, messages, checks, seconds


#: What a checker's verdict is when it found nothing wrong but could not check the whole claim.
PARTIAL_ANSWER = "partial"
#: Above this many certificates (a grid's members), a checker's acceptances are counted, not listed.
LISTED = 5


def _label(key: str) -> str:
    """``certificate`` of the result itself, ``certificate of KEY`` of a member."""
    return f"certificate of {key}" if key else "certificate"


def _summary(name, known, odd) -> list[str]:
    """The message lines of one checker: every rejection or partial answer, the acceptances
    listed for a few certificates and counted for many."""
    accepted = [(key, a) for key, a in known.items() if a[0] is True]
    listed = odd + (accepted if len(known) <= LISTED else [])
    lines = [f"{_label(key)} ({name}): {a[1]}" for key, a in listed]
    if len(known) > LISTED and accepted:
        key, a = accepted[0]
        lines.append(f"certificates ({name}): {len(accepted)} of {len(known)} accepted (e.g. {key}: {a[1]})")
    return lines


def _checkable(result: Result) -> bool:
    claim = result.upper_bound is not None or result.probability is not None
    return claim and result.certificate is not None


#: Random points of the box, and frequencies, at which :func:`check_fold` compares the problem
#: with its folded form, and the relative difference it allows (the realizations agree with the
#: direct evaluation to 1e-9, docs/benchmark.md, section 4).
FOLD_POINTS, FOLD_FREQUENCIES, FOLD_TOL = 8, np.geomspace(1e-2, 1e3, 11), 1e-7


def check_fold(problem, cert):
    """The one-period problem of a ``"folded"`` certificate about ``problem``, or why the fold fails.

    Checked from the problem alone, not from the method that folded it: the
    certificate names ``problem.folded`` (:attr:`vvbench.Problem.folded`); the
    two boxes have the same parameters and ranges but for those that declare
    a period (:attr:`vvbench.Parameter.period`), each of which spans a whole
    number of periods in ``problem`` and exactly one period within it in the
    folded problem; the requirement (norm, bound, band, channels) is the same;
    and the frequency responses at :data:`FOLD_POINTS` seeded random points of
    ``problem``'s box equal the folded problem's at the same points folded
    into its box, to :data:`FOLD_TOL` relative.  That last test confirms the
    declared period, a statement of the problem's own definition (the
    catalog's, tested against the direct evaluation); it samples, it does
    not prove.

    Returns
    -------
    (folded problem, "") or (None, why)
    """
    from vvbench.certificates import CertificateError, Folded

    try:  # read from its JSON even when given the record: the reader refuses a fold inside a fold
        cert = Folded.from_json(cert.to_json() if isinstance(cert, Folded) else cert)
    except CertificateError as exc:
        return None, f"not a \"folded\" certificate: {exc}"
    folded = getattr(problem, "folded", None)
    if folded is None:
        return None, f"{problem.id} has no folded form"
    if folded.id != cert.problem:
        return None, f"the certificate is about {cert.problem!r}, not {problem.id}'s folded form {folded.id!r}"
    for what in ("norm", "bound", "band"):
        if getattr(folded, what, None) != getattr(problem, what, None):
            return None, (f"{folded.id} has {what} {getattr(folded, what, None)!r}, {problem.id} "
                          f"{getattr(problem, what, None)!r}: not the same requirement")
    if folded.lft.shape != problem.lft.shape:
        return None, f"{folded.id} has channels {folded.lft.shape}, {problem.id} {problem.lft.shape}"
    full, one = {p.name: p for p in problem.parameters}, {p.name: p for p in folded.parameters}
    if list(full) != list(one):
        return None, f"{folded.id} has parameters {list(one)}, {problem.id} {list(full)}"
    periods = {}
    for name, p in full.items():
        q = one[name]
        if not p.period:
            if (p.low, p.high) != (q.low, q.high):
                return None, f"{name} ranges over [{q.low}, {q.high}] in {folded.id}, [{p.low}, {p.high}] in {problem.id}"
            continue
        k = (p.high - p.low) / p.period
        if round(k) < 1 or abs(k - round(k)) > 1e-9 or q.period != p.period \
                or abs(q.high - q.low - p.period) > 1e-12 * p.period or q.low < p.low or q.high > p.high:
            return None, (f"{name}: [{q.low}, {q.high}] in {folded.id} is not one period {p.period} within "
                          f"[{p.low}, {p.high}], a whole number of periods, in {problem.id}")
        periods[name] = q
    rng = np.random.default_rng(0)
    pts = [{n: float(rng.uniform(p.low, p.high)) for n, p in full.items()} for _ in range(FOLD_POINTS)]
    back = [{n: (v - periods[n].low) % periods[n].period + periods[n].low if n in periods else v
             for n, v in x.items()} for x in pts]
    a, b = problem.freqresp(pts, FOLD_FREQUENCIES), folded.freqresp(back, FOLD_FREQUENCIES)
    scale = np.maximum(np.abs(a).max(axis=(-2, -1), keepdims=True), 1e-300)
    err = float((np.abs(a - b) / scale).max())
    if not err <= FOLD_TOL:
        return None, f"{problem.id} and {folded.id} differ by {err:.2e} relative at the same angles (> {FOLD_TOL:g})"
    return folded, ""


def _unfolded(problem, result):
    """``(problem, result)`` a checker is given: for a ``"folded"`` certificate the folded problem
    and the inner certificate, or ``(None, why)`` if the fold fails."""
    cert = result.certificate
    kind = cert.get("kind") if isinstance(cert, dict) else getattr(cert, "kind", None)
    if kind != "folded":
        return problem, result
    folded, why = check_fold(problem, cert)
    if folded is None:
        return None, why
    from vvbench.certificates import Folded

    value = cert["value"] if isinstance(cert, dict) else cert.value
    claim = Folded.claim(result)
    if claim is not None and value != claim:
        return None, f"the certificate's value {value!r} is not the claim's {claim!r}"
    inner = cert["certificate"] if isinstance(cert, dict) else cert.certificate.to_json()
    if result.probability is not None:
        # a probability over one period is the whole box's only if the folded parameters are uniform
        # (the image of a uniform marginal on whole periods; the marginal restricted otherwise is not)
        stated = inner.get("distribution") if isinstance(inner, dict) else None
        periodic = [p.name for p in problem.parameters if p.period]
        if not isinstance(stated, dict) or any(n in stated for n in periodic):
            return None, (f"a probability over a fold needs its periodic parameters {periodic} uniform; "
                          f"the certificate states {stated!r}")
    return folded, dataclasses.replace(result, certificate=inner)


def _check_all(check, problem, members, tasks, extra):  # runs in the isolated child
    answers = {}
    for key, result in tasks.items():
        target, result = _unfolded(members.get(key, problem) if key else problem, result)
        if target is None:
            answers[key] = [False, f"the fold does not hold: {result}"]
            continue
        answer = check(problem=target, result=result, **extra)
        if answer is not None:
            verdict = PARTIAL_ANSWER if answer[0] == PARTIAL_ANSWER else bool(answer[0])
            answer = [verdict, str(answer[1])]
        answers[key] = answer
    return answers
