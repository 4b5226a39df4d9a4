"""Checking the certificates of upper bounds through the ``vvbench_check_certificate`` hook.

The checkers are plugins (see :func:`vvbench.hookspecs.vvbench_check_certificate`);
this module only asks them, in an isolated process, so that a checker that
crashes or hangs costs one row's certificate status and nothing else.
"""

from __future__ import annotations

import time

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


def _check_all(check, problem, members, tasks, extra):  # runs in the isolated child
    answers = {}
    for key, result in tasks.items():
        answer = check(problem=members.get(key, problem) if key else problem, result=result, **extra)
        if answer is not None:
            verdict = PARTIAL_ANSWER if answer[0] == PARTIAL_ANSWER else bool(answer[0])
            answer = [verdict, str(answer[1])]
        answers[key] = answer
    return answers
