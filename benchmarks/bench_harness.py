"""Timing runs of the harness (pytest-benchmark): what the harness itself costs per run.

    python -m pytest benchmarks/bench_harness.py --benchmark-only -n 0 --benchmark-json=results/bench.json
    vvbench leaderboard --benchmark-json results/bench.json

The shipped analyzers add their own benchmarks beside this file.
"""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "harness"))

import vvbench_testplugins  # noqa: E402
from fakes import FakeProblem  # noqa: E402

import vvbench  # noqa: E402
from vvbench.harness import Budget, Result, load_registry  # noqa: E402
from vvbench.harness.isolation import run_isolated  # noqa: E402
from vvbench.harness.runner import analyze  # noqa: E402
from vvbench.harness.verification import verify  # noqa: E402

REGISTRY = load_registry(extra=[vvbench_testplugins], entry_points=False)


def _noop():
    return None


def test_fork_and_answer(benchmark):
    """Overhead of isolating one run: fork, answer through the pipe, reap."""
    benchmark(run_isolated, _noop, (), 10.0)


def test_one_isolated_run(benchmark):
    """A trivial analyzer run end to end in its own process (fake problem)."""
    budget = Budget(time_limit_s=10, max_evaluations=5)
    benchmark(run_isolated, analyze, (vvbench_testplugins.Sampler, FakeProblem(), budget), 10.0)


@pytest.mark.parametrize("jobs", [1, 2])
def test_campaign_of_40_runs(benchmark, jobs):
    """Throughput: 40 trivial runs, rows verified and kept in memory."""
    problems = [FakeProblem()]
    benchmark.pedantic(vvbench.run, args=(problems, ["test-sampler"]),
                       kwargs=dict(repetitions=40, jobs=jobs, registry=REGISTRY), rounds=3)


def test_verify_req2_grid72_member_witness(benchmark):
    """Verifying a lower bound on the real problem: one exact evaluation at the witness."""
    family = vvbench.problem("req2/grid72")
    member = family.members[20]
    values = {p.name: p.nominal for p in member.parameters}
    lb = member.value(values, frequency=11.7)
    result = Result(lower_bound=lb, witness={"parameters": values, "frequency": 11.7, "member": member.id})
    benchmark(verify, family, result)
