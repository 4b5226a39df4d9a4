"""Checking the certificates of upper bounds through the ``vvbench_check_certificate`` hook.

The checkers are plugins (see :func:`vvbench.hookspecs.vvbench_check_certificate`);
this module only asks them, in an isolated process, so that a checker that
crashes or hangs costs one row's certificate status and nothing else.
"""

from __future__ import annotations

from vvbench.harness.isolation import run_isolated
from vvbench.harness.result import Result

# Status of an upper bound, as the ``upper_bound_status`` column says it.
NONE = "none"            # no upper bound
CLAIMED = "claimed"      # an upper bound that no checker could check
CERTIFIED = "certified"  # every certificate checked and held
REJECTED = "rejected"    # a certificate was checked and did not hold: scores nothing
PARTIAL = "checked-partially"  # every checker found nothing wrong, some could not check all of the claim
UNSOUND = "unsound"      # below the best verified lower bound known: scores nothing


def check_certificates(hook, problem, result: Result, kill_after_s: float) -> tuple[str, list[str]]:
    """Status of the upper bound of ``result`` and the checkers' messages.

    Checks the result's own certificate and those of its members, and that
    of a probability claim.  A checker answering ``"partial"`` (it checked
    what the certificate shows, not the whole claim) makes the status
    :data:`PARTIAL` at best, never :data:`CERTIFIED`.
    """
    tasks = {"": result} if _checkable(result) else {}
    tasks.update({key: sub for key, sub in result.members.items() if _checkable(sub)})
    has_ub = result.upper_bound is not None or any(s.upper_bound is not None for s in result.members.values())
    if not has_ub and not tasks:
        return NONE, []
    if not tasks:
        return CLAIMED, []
    outcome = run_isolated(_check_all, (hook, problem, tasks), kill_after_s)
    if outcome.kind != "ok":
        return CLAIMED, [f"certificate check {outcome.kind}: {outcome.message.splitlines()[0] if outcome.message else ''}"]
    answers = outcome.value
    messages = [f"certificate{' of ' + key if key else ''}: {answer[1]}"
                for key, answer in answers.items() if answer]
    verdicts = [answer[0] for answer in answers.values() if answer]
    if any(v is False for v in verdicts):
        return REJECTED, messages
    if verdicts and len(verdicts) == len(tasks) and all(verdicts):
        return (PARTIAL if PARTIAL_ANSWER in verdicts else CERTIFIED), messages
    return CLAIMED, messages


#: What a checker's verdict is when it found nothing wrong but could not check the whole claim.
PARTIAL_ANSWER = "partial"


def _checkable(result: Result) -> bool:
    claim = result.upper_bound is not None or result.probability is not None
    return claim and result.certificate is not None


def _check_all(hook, problem, tasks):  # runs in the isolated child
    from vvbench.harness.verification import members_by_id

    members = members_by_id(problem)
    answers = {}
    for key, result in tasks.items():
        answer = hook.vvbench_check_certificate(problem=members.get(key, problem) if key else problem,
                                                result=result)
        if answer is not None:
            verdict = PARTIAL_ANSWER if answer[0] == PARTIAL_ANSWER else bool(answer[0])
            answer = [verdict, str(answer[1])]
        answers[key] = answer
    return answers
