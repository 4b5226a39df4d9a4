"""vertex: conformance, the vertex set, the paper's grid72 vertex worst case, budget."""

import math

import numpy as np
import pytest

import vvbench
from vvbench import Budget, check_analyzer
from vvbench.harness.verification import verify
from vvbench_plugins.vertex import Vertex, vertices

# Every run here is bounded by its vertex count or max_evaluations; the time limit only guards
# against a hang, so that a verdict does not depend on the machine's load.
HANG_GUARD_S = 600


def test_conformance():
    check_analyzer(Vertex)


def test_vertex_sets():
    full = vertices(vvbench.problem("req2"))
    assert full.shape == (128 * 72, 8)
    assert np.all(np.abs(full[:, :7]) == 1)
    thetas = np.unique(np.degrees(4 * np.arctan(full[:, 7])).round(9))
    np.testing.assert_allclose(thetas, np.arange(-175, 181, 5))  # the grid72 values
    member = vertices(vvbench.problem("req2/theta=-15deg"))
    assert member.shape == (128, 7) and len({tuple(r) for r in member}) == 128


def test_member_worst_vertex_is_the_papers():
    p = vvbench.problem("req2/theta=-15deg")
    r = Vertex().run(p, Budget(time_limit_s=HANG_GUARD_S, seed=0))
    assert r.evaluations == 128 and r.lower_bound >= 1.5003
    params = r.witness["parameters"]
    assert params["mB"] == pytest.approx(800) and params["w1"] == pytest.approx(6.72)
    assert 11.6 < r.witness["frequency"] < 11.8
    assert verify(p, r).lower_bound_verified


def test_budget_stops_early_with_the_best_so_far():
    p = vvbench.problem("req2/grid72")
    r = Vertex().run(p, Budget(time_limit_s=HANG_GUARD_S, max_evaluations=200, seed=0))
    assert r.evaluations == 200 and len(r.members) == 2
    assert [m.evaluations for m in r.members.values()] == [128, 72]
    assert any("1 of 72 members complete" in m for m in r.messages)
    v = verify(p, r)
    assert v.lower_bound_verified and not v.refuted


def test_h2_vertices():
    p = vvbench.problem("req3/theta=180deg")
    r = Vertex().run(p, Budget(time_limit_s=HANG_GUARD_S, seed=0))
    assert r.lower_bound == pytest.approx(0.12232, abs=5e-6)  # docs/benchmark.md, section 8.2: 0.12232 at theta = 180 deg
    assert r.witness["frequency"] is None and verify(p, r).lower_bound_verified


@pytest.mark.slow
def test_grid72_finds_the_papers_worst_case():
    """docs/benchmark.md, sections 8.1 and 8.2: 128 vertices x 72 thetas give 1.5003 at theta -15 and 165 deg."""
    p = vvbench.problem("req2/grid72")
    r = Vertex().run(p, Budget(time_limit_s=HANG_GUARD_S, max_evaluations=128 * 72, seed=0))
    assert r.lower_bound >= 1.5003
    assert r.witness["member"] in ("req2/theta=-15deg@optimal", "req2/theta=165deg@optimal")
    assert len(r.members) == 72 and all(m.evaluations == 128 for m in r.members.values())
    worst = sorted(r.members, key=lambda k: -r.members[k].lower_bound)[:2]
    assert set(worst) == {"req2/theta=-15deg@optimal", "req2/theta=165deg@optimal"}
    assert math.isclose(r.members[worst[0]].lower_bound, r.members[worst[1]].lower_bound, rel_tol=1e-6)
    v = verify(p, r)
    assert v.lower_bound_verified and not v.refuted
