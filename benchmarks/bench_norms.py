"""Speed of the system-norm kernels (pytest-benchmark).

    python -m pytest benchmarks/bench_norms.py --benchmark-only -n 0

The system: 40 states, 3 inputs, 3 outputs, 12 modes of damping 0.005 with
frequencies log-uniform in [0.3, 40] rad/s and 16 real poles, in a dense basis
(the kind of closed loop the flexible-spacecraft requirements see).  Band
[0, 12] rad/s (Req2).  ``extra_info`` records each method's relative gap to
the Hamiltonian value.
"""

import control
import numpy as np
import pytest

from tests.numerics.systems import random_modal
from vvbench.numerics import h2_norm, h2_norm_batch, hinf_norm, hinf_norm_batch

BAND = (0.0, 12.0)
N_BATCH = 200
GRID = np.linspace(*BAND, 2000)


def _system(rng):
    return random_modal(rng, modes=12, reals=16, p=3, m=3, zeta=0.005)


@pytest.fixture(scope="module")
def one():
    return _system(np.random.default_rng(0))


@pytest.fixture(scope="module")
def batch():
    rng = np.random.default_rng(1)
    return tuple(np.stack(x) for x in zip(*[_system(rng) for _ in range(N_BATCH)]))


@pytest.fixture(scope="module")
def exact_one(one):
    return hinf_norm(*one, band=BAND)[0]


def _naive_loop(A, B, C, D):
    """One control.frequency_response call per grid frequency, in Python."""
    sys = control.ss(A, B, C, D)
    best = 0.0
    for w in GRID:
        H = control.frequency_response(sys, [w]).frdata[:, :, 0]
        best = max(best, np.linalg.svd(H, compute_uv=False)[0])
    return best


@pytest.mark.parametrize("method", ["hamiltonian", "sweep", "modal"])
def test_hinf_one(benchmark, one, exact_one, method):
    peak, _ = benchmark(hinf_norm, *one, band=BAND, method=method)
    benchmark.extra_info["rel_gap"] = float(abs(peak - exact_one) / exact_one)


def test_hinf_one_naive_control_loop(benchmark, one, exact_one):
    peak = benchmark.pedantic(_naive_loop, args=one, rounds=3, iterations=1)
    benchmark.extra_info["rel_gap"] = float(abs(peak - exact_one) / exact_one)


@pytest.mark.parametrize("method", ["hamiltonian", "sweep", "modal"])
def test_hinf_batch(benchmark, batch, method):
    peaks, _ = benchmark.pedantic(hinf_norm_batch, args=batch, kwargs=dict(band=BAND, method=method),
                                  rounds=3, iterations=1)
    exact, _ = hinf_norm_batch(*batch, band=BAND)
    benchmark.extra_info["max_rel_gap"] = float(np.max(np.abs(peaks - exact) / exact))
    benchmark.extra_info["systems_per_s"] = N_BATCH / benchmark.stats.stats.mean


def test_hinf_batch_loop_of_single(benchmark, batch):
    """The same 200 systems through the unbatched function, for the batching gain."""
    def loop():
        return [hinf_norm(*(x[k] for x in batch), band=BAND) for k in range(N_BATCH)]
    benchmark.pedantic(loop, rounds=2, iterations=1)
    benchmark.extra_info["systems_per_s"] = N_BATCH / benchmark.stats.stats.mean


def test_hinf_batch_control_grid(benchmark, batch):
    """python-control on the 2000-point grid, one vectorized call per system."""
    def loop():
        out = []
        for k in range(N_BATCH):
            H = control.frequency_response(control.ss(*(x[k] for x in batch)), GRID).frdata
            out.append(np.linalg.svd(np.moveaxis(H, -1, 0), compute_uv=False)[:, 0].max())
        return np.array(out)
    peaks = benchmark.pedantic(loop, rounds=1, iterations=1)
    exact, _ = hinf_norm_batch(*batch, band=BAND)
    benchmark.extra_info["max_rel_gap"] = float(np.max(np.abs(peaks - exact) / exact))
    benchmark.extra_info["systems_per_s"] = N_BATCH / benchmark.stats.stats.mean


def test_h2_one(benchmark, one):
    benchmark(h2_norm, *one[:3])


def test_h2_batch(benchmark, batch):
    benchmark.pedantic(h2_norm_batch, args=batch[:3], rounds=3, iterations=1)
    benchmark.extra_info["systems_per_s"] = N_BATCH / benchmark.stats.stats.mean


@pytest.fixture(scope="module")
def loop2_batch():
    """200 closed loops of ``req2:loop2:band=11-12@initial`` (39 states, SISO), with its band."""
    import vvbench

    p = vvbench.problem("req2:loop2:band=11-12@initial")
    d = np.random.default_rng(2).uniform(-1, 1, (N_BATCH, len(p.parameters)))
    return p.lft.statespace_batch(d), p.band


@pytest.mark.parametrize("method", ["hamiltonian", "modal"])
def test_hinf_batch_benchmark_loops(benchmark, loop2_batch, method):
    """What prob-mu's points cost: certified against the modal value alone (``max_rel_gap``: how far
    below the certified norm)."""
    sys, band = loop2_batch
    peaks, _ = benchmark.pedantic(hinf_norm_batch, args=sys, kwargs=dict(band=band, method=method),
                                  rounds=5, iterations=1)
    exact, _ = hinf_norm_batch(*sys, band=band)
    benchmark.extra_info["max_rel_gap"] = float(np.max(np.abs(peaks - exact) / exact))
    benchmark.extra_info["systems_per_s"] = N_BATCH / benchmark.stats.stats.mean


@pytest.fixture(scope="module", params=["req2:loop2:band=11-12@initial", "req2:band=11-12@initial"])
def box_points(request):
    """40 boxes of prob-mu's size at the frontier (half-width 0.03 of the normalized range) of 25
    points each, on the folded problem prob-mu runs on."""
    import vvbench

    p = vvbench.problem(request.param).folded
    rng = np.random.default_rng(4)
    centres = rng.uniform(-1, 1, (40, len(p.parameters)))
    return p, [np.clip(c + 0.03 * rng.uniform(-1, 1, (25, len(c))), -1, 1) for c in centres]


@pytest.mark.parametrize("sweep", ["modal", "response"])
def test_evaluator_sweeps_on_box_points(benchmark, box_points, sweep):
    """What a box's points cost prob-mu, by the modal sweep or the response sweep
    (``max_rel_gap``: how far the response values fall below the modal ones)."""
    from vvbench.analysis import Evaluator

    p, boxes = box_points
    ev = Evaluator(p, certified=False, sweep=sweep)
    out = benchmark.pedantic(lambda: [ev(X)[0] for X in boxes], rounds=3, iterations=1)
    modal = Evaluator(p, certified=False)
    ref = np.concatenate([modal(X)[0] for X in boxes])
    benchmark.extra_info["max_rel_gap"] = float(np.max((ref - np.concatenate(out)) / ref))
    benchmark.extra_info["ms_per_box"] = 1e3 * benchmark.stats.stats.mean / len(boxes)
