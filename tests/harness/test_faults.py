"""Faulty analyzers become rows with a status and a message; the campaign goes on."""

import pytest

from vvbench.harness import run

FAULTS = {
    "fault-false-lb": "refuted",
    "fault-raise": "error",
    "fault-hang": "timeout",
    "fault-garbage": "error",
    "fault-exit": "error",
    "fault-segfault": "error",
}


@pytest.fixture(scope="module")
def campaign():
    from fakes import FakeProblem
    import vvbench_testplugins
    from vvbench.harness import load_registry

    registry = load_registry(extra=[vvbench_testplugins], entry_points=False)
    return run([FakeProblem()], ["test-sampler", *FAULTS, "test-bounder"], time_limit_s=0.3,
               jobs=2, registry=registry)


def test_each_fault_gets_its_status(campaign):
    status = dict(zip(campaign["analyzer"], campaign["status"]))
    assert {name: status[name] for name in FAULTS} == FAULTS
    messages = dict(zip(campaign["analyzer"], campaign["message"]))
    assert "refuted" in messages["fault-false-lb"]
    assert "always fails" in messages["fault-raise"]
    assert "killed after" in messages["fault-hang"]
    assert "not a vvbench.Result" in messages["fault-garbage"]
    assert "exited with code 3" in messages["fault-exit"]
    assert "SIGSEGV" in messages["fault-segfault"]


def test_refuted_claims_score_nothing(campaign):
    row = campaign.set_index("analyzer").loc["fault-false-lb"]
    assert row["lower_bound_verified"] is False or not row["lower_bound_verified"]
    assert row["lower_bound_value"] < row["lower_bound"]


def test_the_other_rows_are_complete(campaign):
    good = campaign.set_index("analyzer").loc[["test-sampler", "test-bounder"]]
    assert (good["status"] == "ok").all()
    assert good.loc["test-sampler", "lower_bound_verified"]
    assert good.loc["test-bounder", "upper_bound_status"] == "certified"
    assert good[["wall_s", "cpu_s"]].notna().all().all()
    assert len(campaign) == len(FAULTS) + 2


def test_hang_is_killed_on_time(campaign):
    wall = campaign.set_index("analyzer").loc["fault-hang", "wall_s"]
    assert 1.1 * 0.3 + 1.0 <= wall < 3.0
