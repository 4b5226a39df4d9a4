"""A campaign on a Dask LocalCluster gives the same rows as a local one, times aside."""

import pytest

from vvbench.harness import run

distributed = pytest.importorskip("distributed")

TIMES = ["wall_s", "cpu_s", "check_s", "finished_at", "host", "message"]
# the test analyzers' work is bounded by evaluations; a run killed under load would differ
HANG_GUARD_S = 60


def test_local_cluster_same_rows(problems, registry):
    # Catalog problems travel to the workers by id, test problems as objects.
    problems = problems + ["req1"]
    analyzers = ["test-sampler", "test-sampler:points=7", "test-bounder", "fault-raise", "fault-false-lb"]
    local = run(problems, analyzers, repetitions=2, registry=registry, time_limit_s=HANG_GUARD_S)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = run(problems, analyzers, repetitions=2, registry=registry, time_limit_s=HANG_GUARD_S,
                     scheduler=cluster)
    key = ["problem", "analyzer", "settings", "repetition"]
    a = local.drop(columns=TIMES).sort_values(key).reset_index(drop=True)
    b = remote.drop(columns=TIMES).sort_values(key).reset_index(drop=True)
    # test-bounder supports only the fake problems.
    assert len(a) == (5 * 2 + 4) * 2 and a.equals(b)
    # The workers built the sampler with its setting: 7 points a run, not 50.
    assert set(remote.loc[remote["settings"] == '{"points": 7}', "evaluations"]) == {7, 7 * 4}
    assert (remote["wall_s"] > 0).all()
