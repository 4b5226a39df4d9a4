"""The default suite: the paper's analysis problems (docs/benchmark.md, section 7) and each run's time.

The suite is data: the problems (the benchmark core's list) and, per
analyzer, the seconds a run gets (:data:`TIME_LIMITS`), by problem where
the need differs.  ``vvbench run`` without problems and without ``-t`` runs
it; an analyzer the table does not name (a third-party one) gets
:data:`DEFAULT_TIME_LIMIT_S` on every problem it supports.

The times are what each result needs on the project's 2-core machine, the
suite run two at a time (``vvbench run --force``, README): the certified
bounds their covers (measured, with the commands, in the README), the
searches what they use before they stop by themselves, the Monte Carlo
variants enough samples for their estimates, so that the whole suite ends in
about 15 minutes.
"""

from __future__ import annotations

from collections.abc import Mapping

#: Seconds per run of an analyzer that :data:`TIME_LIMITS` does not name.
DEFAULT_TIME_LIMIT_S = 60.0

#: Seconds per run: an analyzer's time on every problem, or a mapping problem id -> seconds
#: (with ``"*"`` for the problems it does not list).
TIME_LIMITS: dict[str, float | Mapping[str, float]] = {
    # stop by themselves before (one core: req1 9 s, the 72-member grids 27 s)
    "wcsearch": 40.0,
    "vertex": 30.0,
    # sampling only: an interval narrows as 1/sqrt(n); 5 s give about 1500 samples
    "montecarlo": 5.0,
    "montecarlo-lhs": 5.0,
    "montecarlo-normal": 5.0,
    # the certified bounds, about twice what each needs in the suite (two cores, -j 1, alone:
    # req1/grid72 11 s, req2/grid72 23 s, req2/grid1001 228 s; req1 10 s and req2 22 s on the folded
    # problem, beside another campaign; in the suite
    # a run has about one core, req2/grid72 less: it runs beside req2/grid1001's two workers, and
    # at 120 s it certified 63 of its 72 members)
    "mu-grid": {"req1/grid72@optimal": 60.0, "req2/grid72@optimal": 240.0, "req2/grid1001@optimal": 720.0,
                "*": 30.0},
    "mu-lmi": {"req1@optimal": 60.0, "req2@optimal": 120.0, "*": 120.0},
    # no certified bound within minutes on the full sets: their lower bounds and what they reach
    "mu-bnb": 15.0,
    "prob-mu": 15.0,
}

#: Runs the default suite leaves out, by analyzer: the problems it would take too long on for the
#: suite's 15 minutes.  mu-grid on req2/grid1001: 518 s of the run's two workers and 320 s of its
#: certificate checks (both checkers at once) of a 1026 s suite (measured on 2026-12-17, on a
#: machine where vertex took 21.2 s alone against 16.6 s two days before), and its bound is only
#: checked partially (dg-validate cannot decide 4 of the 1001 members).  Run it alone:
#: ``vvbench run req2/grid1001 -a mu-grid -j 1 -t 720`` (README).
LEFT_OUT: dict[str, tuple[str, ...]] = {
    "mu-grid": ("req2/grid1001@optimal",),
    # The suite's one H2 problem is the full set, theta free. Its first certified bound (the storage
    # route on the folded box, theta cut into 32 slabs first) took 2380 s of two cores: each slab is an
    # SDP of 60 to 100 s, and the folded box whole has none (its solve fails after 402 s); the cover
    # route found no D-G bound at 6.12 rad/s after 949 s. Within the suite h2-bound would only repeat
    # wcsearch's lower bound (README: the full-set command, or a member alone).
    "h2-bound": ("req3@optimal",),
}

#: Processes a run may keep busy (``Budget.workers``) where the campaign's share of the cores
#: (``cores // jobs``) is not enough: the longest runs, started first, share the cores with the
#: others and have them to themselves once those are done.  Not more than the cores: with four
#: workers in one run the runs beside it got a third of a core and did not finish (measured).
WORKERS: dict[str, Mapping[str, int]] = {
    "mu-grid": {"req2/grid1001@optimal": 2},
    "mu-lmi": {"req2@optimal": 2},
}


def default_suite() -> list[str]:
    """The problems of the paper's analyses (``vvbench.PAPER_PROBLEMS``), in its order.

    Req1 on the full Delta and on the 72-point grid; Req2 on the 72- and
    1001-point grids and on the full Delta; Req3.  The benchmark core owns
    the list, so the suite follows the catalog.
    """
    from vvbench.benchmark import PAPER_PROBLEMS

    return list(PAPER_PROBLEMS)


def in_suite(problem_id: str, analyzer: str) -> bool:
    """Whether the default suite runs ``analyzer`` on ``problem_id`` (not in :data:`LEFT_OUT`)."""
    return problem_id not in LEFT_OUT.get(analyzer, ())


def suite_workers(problem_id: str, analyzer: str, share: int) -> int:
    """Workers a run of the default suite is lent: :data:`WORKERS`' number, else ``share``."""
    return max(int(share), int(WORKERS.get(analyzer, {}).get(problem_id, 1)))


def suite_time_limit(problem_id: str, analyzer: str, table: Mapping | None = None) -> float:
    """Seconds a run of ``analyzer`` on ``problem_id`` gets in the default suite.

    Parameters
    ----------
    problem_id : str
        The problem's canonical id (``"req2/grid72@optimal"``).
    analyzer : str
        The analyzer's name.
    table : mapping, optional
        A table of the form of :data:`TIME_LIMITS` (default: that one).
    """
    table = TIME_LIMITS if table is None else table
    entry = table.get(analyzer, DEFAULT_TIME_LIMIT_S)
    if isinstance(entry, Mapping):
        entry = entry.get(problem_id, entry.get("*", DEFAULT_TIME_LIMIT_S))
    seconds = float(entry)
    if not seconds > 0:
        raise ValueError(f"the suite's time limit of {analyzer} on {problem_id} must be > 0 s, got {entry!r}")
    return seconds
