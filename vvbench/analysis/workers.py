"""Parallel workers for an analyzer: forked processes that share what the run has built.

A run may keep ``budget.workers`` processes busy (:class:`vvbench.Budget`).
:func:`run_in_workers` runs the first task in the calling process and the
others in forked children (they inherit the problem, the compiled solvers and
the analyzer as they are, with no start-up cost), each isolated as the
harness isolates a run: a child that raises, crashes or outlives its time
limit becomes an :class:`Outcome` of that kind, never the end of the run.
POSIX only (fork), like the harness itself.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from vvbench.harness.isolation import Outcome, start

__all__ = ["Outcome", "run_in_workers"]


def run_in_workers(fn: Callable, tasks: Sequence[tuple], timeout_s: float) -> list[Outcome]:
    """``fn(*task)`` for every task, the first here and the others in forked children, at once.

    Parameters
    ----------
    fn : callable
        Returns a JSON-able answer (it crosses a pipe from the children).
    tasks : sequence of tuples
        The arguments of each call.
    timeout_s : float
        Seconds after which a child still running is killed (its outcome is
        ``"timeout"``).  The task run here is not limited: ``fn`` must watch
        its own deadline.

    Returns
    -------
    list of Outcome
        In the order of ``tasks``: ``kind`` ``"ok"`` with ``value`` the
        answer, or ``"error"``, ``"crash"``, ``"timeout"`` with a
        ``message``.  An exception of the first task is raised here (the
        children are killed first).
    """
    tasks = list(tasks)
    if not tasks:
        return []
    if not timeout_s > 0:
        raise ValueError(f"timeout_s must be > 0 s, got {timeout_s!r}")
    children = [start(fn, tuple(args), timeout_s) for args in tasks[1:]]
    try:
        first = Outcome("ok", fn(*tasks[0]))
    except BaseException:
        for child in children:
            child.close()
        raise
    return [first] + [child.wait() for child in children]
