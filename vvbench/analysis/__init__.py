"""The toolkit for writing analyzers: exact evaluation, budgets, corner grids, worst-case search.

The shipped analyzers (``montecarlo``, ``vertex``, ``wcsearch`` and the mu
analyzers that start from the worst-case search) are written with these;
a third-party analyzer can use them the same way::

    from vvbench import Analyzer, hookimpl
    from vvbench.analysis import Best, Clock, Evaluator, vertex_points

    class Corners(Analyzer):
        name = "corners"

        def run(self, problem, budget):
            clock, best, evaluate = Clock(budget), Best(), Evaluator(problem)
            points = vertex_points(problem)
            n = int(min(len(points), clock.left(0)))
            best.update(points[:n], *evaluate(points[:n]))
            return best.result(problem, evaluations=n)

:class:`Evaluator`
    Exact values of a requirement at batches of normalized points.
:class:`Best`
    The worst value seen so far, its witness and its :class:`vvbench.Result`.
:class:`Clock`
    A run's budget: the time left (with a margin) and the evaluations left.
:func:`family_result`
    A family problem's result from its members' results.
:func:`folded_result`, :func:`on_one_period`
    A result found on a problem's folded form (one period of theta), stated for the problem.
:func:`vertex_points`, :func:`angle_values`
    The corners of the box times a grid of the angle parameters.
:func:`worst_case_search`
    Screening and multi-start local optimization: a verified lower bound.
:func:`certify`, :func:`search_first`, :func:`local_witness`
    Certified band bounds from a verified lower bound, on the cover kernel
    :func:`vvbench.mu.cover_band` (the mu analyzers).
:func:`run_in_workers`
    The first task here, the others in forked workers (``budget.workers``).
:func:`check_count`, :func:`check_number`, :func:`check_flag`, :func:`check_choice`, :func:`check_power_of_two`
    Checks of an analyzer's settings in its ``__init__``: a bad one refused in one line, at planning time.
"""

from .evaluation import SWEEPS, Best, Clock, Evaluator, family_result, folded_result, on_one_period, response_peaks
from .grids import angle_values, vertex_points
from .search import worst_case_search
from .bands import DEFAULT_TOL, certify, local_witness, search_first, solves_left
from .workers import Outcome, run_in_workers
from ..harness.checks import check_choice, check_count, check_flag, check_number, check_power_of_two

__all__ = [
    "DEFAULT_TOL", "SWEEPS", "Best", "Clock", "Evaluator", "Outcome", "angle_values", "certify",
    "check_choice", "check_count", "check_flag", "check_number", "check_power_of_two", "family_result",
    "folded_result", "local_witness", "on_one_period", "response_peaks", "run_in_workers", "search_first",
    "solves_left",
    "vertex_points", "worst_case_search",
]
