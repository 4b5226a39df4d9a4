"""The problem catalog: ids, families, options, values, and clear errors on bad input."""

import math

import numpy as np
import pytest

import vvbench
from vvbench.benchmark.problems import problem_ids

from .points import W_EXACT, random_points


def test_grid_families():
    g72 = vvbench.problem("req2/grid72")
    assert g72.is_family and len(g72.members) == 72
    thetas = [m.fixed["theta"] for m in g72.members]
    np.testing.assert_allclose(np.degrees(thetas), np.arange(-175, 181, 5), atol=1e-12)
    m = g72.members[32]
    assert m.id == "req2/theta=-15deg@optimal"
    assert "theta" not in m.parameter_names and len(m.parameters) == 7
    assert vvbench.problem(m.id) == m
    v = dict(mB=820.0, w1=6.0)
    np.testing.assert_allclose(
        m.freqresp(v, W_EXACT), g72.freqresp({**v, "theta": m.fixed["theta"]}, W_EXACT), rtol=1e-10, atol=1e-13
    )
    g1001 = vvbench.problem("req2/grid1001@initial")
    sig = [math.tan(mm.fixed["theta"] / 4) for mm in g1001.members]
    np.testing.assert_allclose(sig, np.linspace(-1, 1, 1001), atol=1e-12)


def test_value_of_a_witness():
    p = vvbench.problem("req2")
    v = dict(mB=800, JBxx=60, JByy=32, JBzz=67.22, w1=6.720, w2=22.383, w3=42.480, theta=math.radians(-15))
    assert p.value(v, 11.7155) == pytest.approx(float(p.gain(v, [11.7155])[0]), rel=1e-14)
    assert vvbench.problem("req3").value({}) == pytest.approx(vvbench.problem("req3").h2norm({}), rel=1e-14)


def test_catalog_ids_all_parse():
    ids = problem_ids()
    assert len(ids) == 2 * 3 * 3 + len(vvbench.PROBABILISTIC_PROBLEMS)
    for i in ids:
        assert vvbench.problem(i).id == i


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: vvbench.problem("req4"), "unknown problem id 'req4'"),
        (lambda: vvbench.problem("req2@best"), "unknown controller 'best'"),
        (lambda: vvbench.problem("req2#tiny"), "unknown realization 'tiny'"),
        (lambda: vvbench.problem("req2").freqresp({"mass": 1.0}, [1.0]), "unknown parameter.*'mass'"),
        (lambda: vvbench.problem("req2").freqresp({"mB": 1300.0}, [1.0]), "'mB': value 1300.0 is outside"),
        (lambda: vvbench.problem("req2").freqresp({"theta": 4.0}, [1.0]), "'theta': value 4.0 is outside"),
        (lambda: vvbench.problem("req2").freqresp({}, [[1.0, 2.0]]), "1-D array"),
        (lambda: vvbench.problem("req2").freqresp({}, [1.0, float("nan")]), "finite rad/s values, got nan"),
        (lambda: vvbench.problem("req2").hinfnorm([1, 2, 3]), "a sequence of dicts .*got \\[1, 2, 3\\]"),
        (lambda: vvbench.problem("req2").lft.freqresp([1, 2], [1.0]), "the sequence holds 1"),
        (lambda: vvbench.problem("req2").freqresp({"mB": [800.0, 900.0], "w1": [6.0]}, [1.0]), "one length"),
        (lambda: vvbench.problem("req2/theta=-15deg").freqresp({"theta": 0.1}, [1.0]), "fixed at"),
        (lambda: vvbench.problem("req2").value({}, 20.0), "outside the band"),
        (lambda: vvbench.problem("req2").value({}), "needs a frequency"),
        (lambda: vvbench.problem("req2/sigma4=1.5"), "outside"),
        (lambda: vvbench.problem("req2:loop4"), "loop K in 1..3"),
        (lambda: vvbench.problem("req3:loop1"), "loop K in 1..3"),
        (lambda: vvbench.problem("req3:band=1-2"), "H-infinity requirements only"),
        (lambda: vvbench.problem("req2:band=3-1"), "0 <= LO < HI"),
        (lambda: vvbench.problem("req2:bandwidth"), "unknown option 'bandwidth'"),
        (lambda: vvbench.problem("req2:band=11-12").value({}, 5.0), "outside the band"),
    ],
)
def test_bad_input_is_a_clear_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_loop_at_a_time_problems():
    """docs/benchmark.md, section 7: the probabilistic analyses use the SISO input sensitivity
    of one axis, S[k, k] with the other loops closed, on [0, 12] or [11, 12] rad/s."""
    full = vvbench.problem("req2@initial")
    pts = random_points(5, seed=8)
    w = np.linspace(11.0, 12.0, 7)
    for k in (1, 2, 3):
        p = vvbench.problem(f"req2:loop{k}:band=11-12@initial")
        assert p.shape == (1, 1) and p.band == (11.0, 12.0) and p.loop == k
        np.testing.assert_allclose(p.freqresp(pts, w)[..., 0, 0], full.freqresp(pts, w)[..., k - 1, k - 1], rtol=1e-12)
        assert p.lft.repetitions == full.lft.repetitions
    g = vvbench.problem("req2/grid72:loop2:band=11-12@initial")
    m = g.members[32]
    assert m.id == "req2/theta=-15deg:loop2:band=11-12@initial" and m.band == (11.0, 12.0) and m.loop == 2
    for pid in vvbench.PROBABILISTIC_PROBLEMS:
        assert vvbench.problem(pid).id == pid
