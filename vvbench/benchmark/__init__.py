"""The benchmark core (docs/benchmark.md): the uncertain flexible spacecraft, its loop and three requirements."""

from . import data
from .direct import direct_responses
from .loop import Gains, closed_loop
from .problems import PAPER_PROBLEMS, PROBABILISTIC_PROBLEMS, Problem, problem, problem_ids
from .requirements import REQUIREMENTS, Requirement
from .spacecraft import REALIZATIONS, direct_dsc, direct_model, plant
from .tuning import initial_tuning, spacecraft_inertia

__all__ = [
    "PAPER_PROBLEMS",
    "PROBABILISTIC_PROBLEMS",
    "REALIZATIONS",
    "REQUIREMENTS",
    "Gains",
    "Problem",
    "Requirement",
    "closed_loop",
    "data",
    "direct_dsc",
    "direct_model",
    "direct_responses",
    "initial_tuning",
    "plant",
    "problem",
    "problem_ids",
    "spacecraft_inertia",
]
