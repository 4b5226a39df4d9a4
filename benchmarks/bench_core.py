"""Timing of the core kernels (pytest-benchmark).

Run: ``python -m pytest benchmarks/bench_core.py --benchmark-only -n 0``.
"""

import numpy as np
import pytest

import vvbench
from vvbench.benchmark import data


def _points(n, seed=0):
    rng = np.random.default_rng(seed)
    return {p.name: rng.uniform(p.low, p.high, n) for p in data.PARAMETERS}


@pytest.fixture(scope="module")
def req2():
    p = vvbench.problem("req2")
    p.lft  # build (cached) outside the timing
    return p


def test_freqresp_one_point_1000_frequencies(benchmark, req2):
    w = np.linspace(0.0, 12.0, 1000)
    H = benchmark(req2.freqresp, {}, w)
    assert H.shape == (1000, 3, 3)


@pytest.mark.parametrize("method", ["solve", "eig"])
def test_freqresp_1000_points_200_frequencies(benchmark, req2, method):
    pts = _points(1000)
    w = np.linspace(0.0, 12.0, 200)
    # max_cond 1e6: the loop's eigenvectors have cond ~4e3, above the numerics default guard
    H = benchmark.pedantic(
        req2.freqresp, args=(pts, w), kwargs={"method": method, "max_cond": 1e6}, rounds=3, iterations=1
    )
    assert H.shape == (1000, 200, 3, 3)


def test_build_closed_loop_lft(benchmark):
    from vvbench.benchmark import Gains
    from vvbench.benchmark.requirements import REQUIREMENTS
    from vvbench.benchmark.spacecraft import direct_model, plant
    from vvbench.benchmark.loop import closed_loop

    def build():
        for f in (direct_model, plant, closed_loop):
            f.cache_clear()
        return REQUIREMENTS["req2"].lft(Gains.named("optimal"))

    H = benchmark.pedantic(build, rounds=3, iterations=1)
    assert H.shape == (3, 3)
