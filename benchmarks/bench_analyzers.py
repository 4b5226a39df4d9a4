"""Speed of the analyzers montecarlo, vertex and wcsearch (pytest-benchmark).

    python -m pytest benchmarks/bench_analyzers.py --benchmark-only -n 0 -s

``-s`` shows a summary line per benchmark (also in ``extra_info`` of
``--benchmark-json``).  The machine has 2 cores shared with other work:
timings are noisy, so the Monte Carlo comparison interleaves the two methods
on the same samples (5 rounds) and reports the ratio of their medians and of
their best rounds.

- ``test_montecarlo_vs_naive``: samples per second of the Monte Carlo exact
  band norm on ``req2`` (:class:`vvbench.analysis.Evaluator`) against
  the naive reference, a Python loop over samples calling
  ``p.statespace(v)``, ``control.frequency_response`` on 2000 points of the
  band and the largest singular value; also the naive sweep's largest
  relative shortfall below the exact norm (it misses sharp peaks).
- ``test_hinf_kernel``: the same samples through
  :func:`vvbench.numerics.hinf_norm_batch` from each start (``"modal"``, the
  default, and ``"poles"``), for the gain of the modal start.
- ``test_montecarlo_run``: a whole ``montecarlo`` run on ``req2`` (samples
  per second as the analyzer reports it).
- ``test_vertex_grid72``: ``vertex`` on ``req2/grid72`` (9216 vertices).
- ``test_wcsearch_time_to_target``: wall time until ``wcsearch`` (default
  budget) first holds a value within 0.1 % of the best known worst case
  (``baselines/best_known.json``) on ``req2`` and ``req2/grid72``.
"""

import json
import time
from pathlib import Path
from unittest import mock

import control
import numpy as np
import pytest

import vvbench
from vvbench import Budget
from vvbench.analysis import Evaluator
from vvbench.numerics import hinf_norm_batch
from vvbench_plugins import wcsearch
from vvbench_plugins.montecarlo import CHUNK, MonteCarlo, Sampler
from vvbench_plugins.vertex import Vertex

N_FAST = 200
N_NAIVE = 20
NAIVE_POINTS = 2000
BEST_KNOWN = json.loads((Path(__file__).parents[1] / "baselines" / "best_known.json").read_text())["problems"]


@pytest.fixture(scope="module")
def req2():
    p = vvbench.problem("req2")
    d = Sampler(p, "uniform", "random", np.random.default_rng(0))(N_FAST)
    Evaluator(p)(d[:4])  # warm caches (LFT build)
    return p, d


def _naive(p, points):
    w = np.linspace(*p.band, NAIVE_POINTS)
    out = []
    for v in points:
        H = control.frequency_response(p.statespace(v), w).frdata  # (p, m, len(w))
        out.append(np.linalg.svd(np.moveaxis(H, -1, 0), compute_uv=False)[:, 0].max())
    return np.array(out)


def _report(benchmark, **info):
    benchmark.extra_info.update(info)
    print("\n  " + ", ".join(f"{k} = {v:.7g}" if isinstance(v, float) else f"{k} = {v}" for k, v in info.items()))


def test_montecarlo_vs_naive(benchmark, req2):
    p, d = req2
    points = p.denormalize(d[:N_NAIVE])
    fast_t, naive_t = [], []

    def both():
        t = time.perf_counter()
        evaluate = Evaluator(p)
        vals = np.concatenate([evaluate(d[i:i + CHUNK])[0] for i in range(0, len(d), CHUNK)])
        fast_t.append((time.perf_counter() - t) / len(d))
        t = time.perf_counter()
        naive = _naive(p, points)
        naive_t.append((time.perf_counter() - t) / len(points))
        return vals, naive

    vals, naive = benchmark.pedantic(both, rounds=5, iterations=1)
    fast, slow = float(np.median(fast_t)), float(np.median(naive_t))
    shortfall = float(np.max((vals[:N_NAIVE] - naive) / vals[:N_NAIVE]))
    _report(benchmark, exact_samples_per_s=1 / fast, naive_samples_per_s=1 / slow,
            speedup_median=slow / fast, speedup_best=min(naive_t) / min(fast_t),
            naive_max_rel_shortfall=shortfall)
    assert shortfall >= -1e-9  # a sweep never exceeds the band norm


@pytest.mark.parametrize("start", ["modal", "poles"])
def test_hinf_kernel(benchmark, req2, start):
    p, d = req2

    def kernel():
        return hinf_norm_batch(*p.lft.statespace_batch(d), band=p.band, start=start)

    benchmark.pedantic(kernel, rounds=3, iterations=1)
    _report(benchmark, samples_per_s=len(d) / benchmark.stats.stats.median)


def test_montecarlo_run(benchmark, req2):
    p, _ = req2
    r = benchmark.pedantic(MonteCarlo().run, (p, Budget(time_limit_s=20.0, seed=1)), rounds=1, iterations=1)
    _report(benchmark, samples=r.evaluations, samples_per_s=r.evaluations / benchmark.stats.stats.median,
            lower_bound=r.lower_bound, p_upper=r.probability.upper)


def test_vertex_grid72(benchmark):
    p = vvbench.problem("req2/grid72")
    r = benchmark.pedantic(Vertex().run, (p, Budget(time_limit_s=240.0, seed=0)), rounds=1, iterations=1)
    _report(benchmark, vertices=r.evaluations, vertices_per_s=r.evaluations / benchmark.stats.stats.median,
            lower_bound=r.lower_bound, member=r.witness["member"])


@pytest.mark.parametrize("pid", ["req2@optimal", "req2/grid72@optimal"])
def test_wcsearch_time_to_target(benchmark, pid):
    p = vvbench.problem(pid)
    target = (1 - 1e-3) * BEST_KNOWN[pid]["value"]
    reached = []
    exact = Evaluator.__call__

    def timed(evaluator, d):  # every exact value of the search goes through an Evaluator
        vals, freqs = exact(evaluator, d)
        if not reached and np.any(np.isfinite(vals) & (vals >= target)):
            reached.append(time.perf_counter() - t0)
        return vals, freqs

    def run():
        global t0
        reached.clear()
        t0 = time.perf_counter()
        with mock.patch.object(Evaluator, "__call__", timed):
            return wcsearch.WorstCaseSearch().run(p, Budget(time_limit_s=60.0, seed=7))

    t0 = time.perf_counter()
    r = benchmark.pedantic(run, rounds=1, iterations=1)
    _report(benchmark, target=target, time_to_target_s=reached[0] if reached else float("nan"),
            total_s=benchmark.stats.stats.median, lower_bound=r.lower_bound,
            best_known=BEST_KNOWN[pid]["value"])
    assert reached, f"wcsearch did not come within 0.1 % of {BEST_KNOWN[pid]['value']} on {pid}"
