"""The contract every analysis method honours: :class:`Analyzer` and its :class:`Budget`.

One contract for every method, built-in or third-party (the scikit-learn
model): a new method is a new subclass, never a new calling convention.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar


@dataclass(frozen=True)
class Budget:
    """What one run may spend.

    Parameters
    ----------
    time_limit_s : float
        Wall-clock seconds the run may take.  An analyzer should return its
        best result before then; the harness kills the run's process a little
        later (``kill_after_s``) and records it as ``timeout``.
    max_evaluations : int or None
        Maximum number of evaluations of the problem (frequency-response
        points, H2 norms) the analyzer should make; ``None`` for no limit.
        Honouring it is the analyzer's job; the count it reports goes into
        the ``evaluations`` column.
    seed : int
        Seed of the run, derived by the harness from the problem, the
        analyzer and the repetition (:func:`vvbench.harness.seeds.derive_seed`),
        so that one run is reproducible alone.  The harness also seeds
        :mod:`random` and NumPy's legacy global generator with it.
    workers : int
        Processes the run may keep busy at once (itself included).  A local
        campaign gives each run the cores that its parallel runs leave
        (``cpu_count // min(jobs, runs)``), so ``-j 1`` lends a lone run
        the whole machine; an analyzer may ignore it.
    """

    time_limit_s: float = 60.0
    max_evaluations: int | None = None
    seed: int = 0
    workers: int = 1

    def __post_init__(self):
        if not self.time_limit_s > 0:
            raise ValueError(f"time limit must be > 0 s, got {self.time_limit_s}")
        if self.max_evaluations is not None and self.max_evaluations < 1:
            raise ValueError(f"max evaluations must be >= 1, got {self.max_evaluations}")
        if not (isinstance(self.workers, int) and self.workers >= 1):
            raise ValueError(f"workers must be an integer >= 1, got {self.workers!r}")

    @property
    def kill_after_s(self) -> float:
        """Seconds after which the harness kills the run: 10 % and 1 s of slack.

        The slack covers process start-up and the return of the result, so an
        analyzer that stops at ``time_limit_s`` is never killed.
        """
        return 1.1 * self.time_limit_s + 1.0


class Analyzer:
    """Base class of an analysis method (Monte Carlo, worst-case search, mu bounds, ...).

    Subclass it, set :attr:`name`, and implement :meth:`run` (and
    :meth:`supports` if the method does not apply to every problem)::

        from vvbench import Analyzer, Result, hookimpl

        class MyMethod(Analyzer):
            name = "my-method"

            def supports(self, problem):
                return problem.norm == "hinf"

            def run(self, problem, budget):
                ...
                return Result(lower_bound=v, witness={"parameters": x, "frequency": w})

        @hookimpl
        def vvbench_analyzers():
            return [MyMethod]

    The harness instantiates the class with no arguments, in a fresh process
    for every run; an analyzer keeps no state between runs.  Check a new
    analyzer with :func:`vvbench.harness.check_analyzer` or
    ``vvbench check-plugin NAME``.
    """

    #: Unique name of the method, as it appears in the result rows.
    name: ClassVar[str] = ""
    #: Version of the method; defaults to the version of the plugin's distribution.
    version: ClassVar[str | None] = None
    #: One line saying what the method does, shown by ``vvbench list``.
    description: ClassVar[str] = ""

    def supports(self, problem) -> bool:
        """Whether the method applies to ``problem`` (default: every problem).

        Must be cheap and must not raise: it is called in the harness's own
        process while a campaign is planned.
        """
        return True

    def run(self, problem, budget: Budget):
        """Analyse ``problem`` within ``budget`` and return a :class:`vvbench.Result`."""
        raise NotImplementedError(f"{type(self).__name__}.run is not implemented")
