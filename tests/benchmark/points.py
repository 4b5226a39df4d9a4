"""Shared inputs of the benchmark tests: seeded random parameter points, a frequency grid, a refined peak."""

import numpy as np

from vvbench.benchmark import data

RNG_SEED = 20261212
W_EXACT = np.logspace(-3, 3, 61)


def random_points(n, seed=RNG_SEED):
    """n points drawn uniformly in the benchmark's parameter box (a fixed seed: the same points every run)."""
    rng = np.random.default_rng(seed)
    return [{p.name: float(rng.uniform(p.low, p.high)) for p in data.PARAMETERS} for _ in range(n)]


def refined_peak(p, values, lo, hi):
    """The largest gain on [lo, hi]: a 4001-point sweep, then 401 points around its maximum."""
    w = np.linspace(lo, hi, 4001)
    g = p.gain(values, w)
    k = int(g.argmax())
    wf = np.linspace(w[max(k - 1, 0)], w[min(k + 1, len(w) - 1)], 401)
    gf = p.gain(values, wf)
    return gf.max(), wf[gf.argmax()]
