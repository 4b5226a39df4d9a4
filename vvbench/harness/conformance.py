"""Conformance checks of an analyzer, for plugin authors (cf. scikit-learn's ``check_estimator``).

``check_analyzer(MyMethod)`` in a plugin's own test suite, or
``vvbench check-plugin NAME`` on the command line, runs the analyzer through
the same runner as a campaign and says, check by check, what breaks the
contract.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

from vvbench.harness.analyzer import Analyzer, Budget
from vvbench.harness.isolation import run_isolated
from vvbench.harness.registry import load_registry
from vvbench.harness.runner import analyze, make_row, plan

#: Problems checked by default: one per requirement, the cheap full-Delta ones.
DEFAULT_PROBLEMS = ("req1@optimal", "req2@optimal", "req3@optimal")


@dataclass
class Check:
    """One conformance check: its name, whether it passed, and why not."""

    name: str
    passed: bool
    message: str = ""

    def __str__(self):
        return f"{'PASS' if self.passed else 'FAIL'} {self.name}" + (f": {self.message}" if self.message else "")


def check_analyzer(cls, problems=None, time_limit_s: float = 10.0, max_evaluations: int = 20,
                   raise_on_failure: bool = True) -> list[Check]:
    """Check that ``cls`` honours the :class:`~vvbench.Analyzer` contract.

    The checks: the class is an ``Analyzer`` with a ``name`` and a ``run``;
    it builds with no arguments; its settings (:meth:`~vvbench.Analyzer.get_params`)
    are JSON-able and round-trip (``cls(**cls().get_params())`` has the same
    settings); ``supports`` answers a bool on each
    problem; on the first problem it supports, a run in the harness's
    isolated process ends in time with status ``ok`` (a valid
    :class:`~vvbench.Result`, lower bound verified at its witness, upper
    bound not rejected) and a second run with the same seed gives the same
    bounds.

    Parameters
    ----------
    cls : type
        The analyzer class.
    problems : list of str or problem objects, optional
        Where to run it; default :data:`DEFAULT_PROBLEMS`.
    time_limit_s, max_evaluations :
        The budget of the check runs: keep them small.
    raise_on_failure : bool
        Raise ``AssertionError`` listing the failed checks (for test suites).

    Returns
    -------
    list of Check
    """
    checks: list[Check] = []

    def check(name, passed, message=""):
        checks.append(Check(name, bool(passed), "" if passed else message))
        return passed

    _checks(cls, problems, time_limit_s, max_evaluations, check)
    failed = [c for c in checks if not c.passed]
    if failed and raise_on_failure:
        raise AssertionError(f"{getattr(cls, '__name__', cls)} fails {len(failed)} conformance "
                             "check(s):\n" + "\n".join(map(str, failed)))
    return checks


def _check_settings(cls, check):
    """The settings of the default instance: JSON-able, and the same after a rebuild from them."""
    try:
        params = cls().get_params()
    except Exception as exc:  # noqa: BLE001
        check("get_params() answers", False, f"{type(exc).__name__}: {exc}")
        return
    try:
        json.dumps(params, allow_nan=False)
    except (TypeError, ValueError) as exc:
        check("settings are JSON-able", False, f"get_params() = {params!r}: {exc}")
        return
    check("settings are JSON-able", True)
    try:
        again = cls(**params).get_params()
    except Exception as exc:  # noqa: BLE001
        check("settings round-trip", False, f"cls(**{params!r}) raised {type(exc).__name__}: {exc}")
        return
    check("settings round-trip", again == params,
          f"cls(**{params!r}).get_params() gives {again!r}: store every __init__ parameter "
          "unchanged under its own name")


def _checks(cls, problems, time_limit_s, max_evaluations, check):
    if not check("is an Analyzer subclass", isinstance(cls, type) and issubclass(cls, Analyzer),
                 f"{cls!r} does not derive from vvbench.Analyzer"):
        return
    check("has a name", isinstance(cls.name, str) and cls.name.strip(), "set the class attribute `name`")
    if not check("implements run()", cls.run is not Analyzer.run, "override run(problem, budget)"):
        return
    try:
        cls()
    except Exception as exc:  # noqa: BLE001
        check("builds with no arguments", False, f"{type(exc).__name__}: {exc}")
        return
    check("builds with no arguments", True)
    _check_settings(cls, check)
    registry = load_registry(entry_points=False)
    if problems is None:
        from vvbench.benchmark import problem_ids

        catalog = set(problem_ids())
        problems = [p for p in DEFAULT_PROBLEMS if p in catalog]
    budget = Budget(time_limit_s=time_limit_s, max_evaluations=max_evaluations)
    supported = []
    for ref in problems:
        try:
            runs, skipped = plan([ref], [cls], 1, budget, registry)
        except Exception as exc:  # noqa: BLE001
            check(f"supports({ref}) answers", False, f"{type(exc).__name__}: {exc}")
            continue
        answer = cls().supports(runs[0].problem) if runs else None
        if runs:
            supported.append(runs[0])
        ok = not any("raised" in s for s in skipped) and (not runs or isinstance(answer, bool))
        check(f"supports({getattr(ref, 'id', ref)}) answers a bool", ok,
              "; ".join(skipped) or f"returned {answer!r}")
    if not check("supports at least one problem", supported, f"none of {list(problems)}"):
        return
    run = supported[0]
    rows = []
    for attempt in ("first", "second"):
        outcome = run_isolated(analyze, (run.analyzer.cls, run.problem, run.budget), run.budget.kill_after_s)
        rows.append(make_row(run, outcome, registry.hook))
    row = rows[0]
    check(f"run({run.problem_id}) ends within the time limit", row["status"] != "timeout",
          f"killed after {run.budget.kill_after_s:.3g} s")
    check(f"run({run.problem_id}) gives status ok", row["status"] == "ok",
          f"status {row['status']}: {row['message'].splitlines()[0] if row['message'] else ''}")
    check(f"run({run.problem_id}) claims a bound", row["lower_bound"] is not None or row["upper_bound"] is not None
          or row["probability_upper"] is not None, "the result holds no bound and no probability")
    check("upper bound certificate is not rejected", row["upper_bound_status"] != "rejected", row["message"])
    same = all(rows[0][k] == rows[1][k] for k in ("status", "lower_bound", "upper_bound", "witness"))
    check("same seed, same result", same, "two runs with one seed gave different bounds: "
          "draw every random number from budget.seed")
