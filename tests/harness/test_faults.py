"""Faulty analyzers become rows with a status and a message; the campaign goes on."""

import os
import time

import pytest

from vvbench.harness import run

FAULTS = {
    "fault-false-lb": "refuted",
    "fault-raise": "error",
    "fault-hang": "timeout",
    "fault-garbage": "error",
    "fault-exit": "error",
    "fault-segfault": "error",
    "fault-grandchild": "ok",  # it answered; what it left behind is killed with its run
    "fault-memory": "error",
    "fault-flood": "ok",
}


@pytest.fixture(scope="module")
def campaign(tmp_path_factory, monkeypatch_module):
    from fakes import FakeProblem
    import vvbench_testplugins
    from vvbench.harness import load_registry

    log = tmp_path_factory.mktemp("faults") / "log"
    monkeypatch_module.setenv("VVBENCH_TEST_LOG", str(log))
    registry = load_registry(extra=[vvbench_testplugins], entry_points=False)
    t0 = time.monotonic()
    df = run([FakeProblem()], ["test-sampler", *FAULTS, "test-bounder"], time_limit_s=0.3,
             jobs=2, registry=registry, memory_limit_mb=512)
    df.attrs["campaign_wall_s"] = time.monotonic() - t0
    df.attrs["grandchildren"] = [int(line.split()[1]) for line in log.read_text().splitlines()
                                 if line.startswith("grandchild")]
    return df


@pytest.fixture(scope="module")
def monkeypatch_module():
    mp = pytest.MonkeyPatch()
    yield mp
    mp.undo()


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
    assert "memory limit" in messages["fault-memory"] and "512 MB" in messages["fault-memory"]


def test_a_segfault_keeps_its_traceback_not_the_module_list(campaign):
    message = campaign.set_index("analyzer").loc["fault-segfault", "message"]
    assert "Fatal Python error" in message and "File " in message and "vvbench_testplugins.py" in message
    assert "Extension modules" not in message


def test_a_flood_of_messages_is_cut_and_says_so(campaign):
    from vvbench.harness.runner import MAX_MESSAGE_CHARS

    message = campaign.set_index("analyzer").loc["fault-flood", "message"]
    assert len(message) < MAX_MESSAGE_CHARS + 100
    assert "message 0:" in message and "message 9999:" in message  # the head and the tail kept
    assert "characters cut ...]" in message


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


def test_a_grandchild_neither_stalls_the_campaign_nor_outlives_its_run(campaign):
    # it sleeps 600 s holding the answer's pipe: the campaign ends with the hang's time limit
    # plus its kill, and the process is gone
    assert campaign.attrs["campaign_wall_s"] < 10.0
    (pid,) = campaign.attrs["grandchildren"]
    try:  # gone, or a zombie waiting for init to reap it: not running
        state = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        state = "gone"
    assert state in ("gone", "Z", "X")
    row = campaign.set_index("analyzer").loc["fault-grandchild"]
    assert row["status"] == "ok" and row["lower_bound_verified"]


def _big_answer():
    return "x" * 3_000_000  # far more than a pipe holds (64 KB)


def _slow_checker():
    time.sleep(4.0)
    return "checked"


def test_a_finished_run_is_not_killed_while_the_harness_waits_on_a_checker():
    """A run that finished writes its answer into a pipe of 64 KB; while the harness waits on a
    slow certificate checker (another child), that pipe is drained, so the run ends on time and
    its answer is whole, not a timeout."""
    from vvbench.harness.isolation import start

    run = start(_big_answer, (), kill_after_s=2.0)
    checker = start(_slow_checker, (), kill_after_s=30.0)
    assert checker.wait().kind == "ok"
    outcome = run.wait()
    assert outcome.kind == "ok" and len(outcome.value) == 3_000_000, outcome.kind
    assert outcome.wall_s < 2.0
