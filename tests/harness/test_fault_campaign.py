"""A campaign of faulty analyzers on the real benchmark: every row gets its status, in bounded time."""

import time

import pytest

import vvbench_testplugins
from vvbench.harness import load_registry, run

#: analyzer -> (status, upper_bound_status) it must get on req2 with -t 6
EXPECTED = {
    "test-sampler": ("ok", "none"),
    "fault-false-lb": ("refuted", "none"),
    "fault-raise": ("error", "none"),
    "fault-hang": ("timeout", "none"),
    "fault-sigterm": ("timeout", "none"),
    "fault-garbage": ("error", "none"),
    "fault-exit": ("error", "none"),
    "fault-segfault": ("error", "none"),
    "fault-grandchild": ("ok", "none"),
    "fault-memory": ("error", "none"),
    "fault-flood": ("ok", "none"),
    "fault-nan": ("error", "none"),
    "fault-outside": ("refuted", "none"),
    "fault-low-ub": ("ok", "unsound"),
    "fault-forged": ("ok", "rejected"),
}


@pytest.mark.slow
def test_fifteen_faulty_runs_on_req2_end_in_a_minute_with_their_statuses(tmp_path):
    registry = load_registry(extra=[vvbench_testplugins])  # dgcheck among the installed checkers
    t0 = time.monotonic()
    df = run(["req2"], list(EXPECTED), time_limit_s=6, jobs=2, registry=registry, memory_limit_mb=1024,
             out=tmp_path / "faults")
    wall = time.monotonic() - t0
    got = {a: (s, u) for a, s, u in zip(df["analyzer"], df["status"], df["upper_bound_status"])}
    assert got == EXPECTED
    # two hangs of 6 s killed at 1.1 x 6 + 1 s, the other runs in a few seconds: far below a minute
    assert wall < 60.0
    assert len(df) == len(EXPECTED) and df["message"].str.len().max() < 70_000
    # resumed, the campaign redoes nothing and loses nothing: every finished row once
    again = run(["req2"], list(EXPECTED), time_limit_s=6, jobs=2, registry=registry, memory_limit_mb=1024,
                out=tmp_path / "faults", resume=True)
    assert sorted(again["analyzer"]) == sorted(EXPECTED) and len(again) == len(EXPECTED)
    assert list(again.sort_values("analyzer")["finished_at"]) == list(df.sort_values("analyzer")["finished_at"])


@pytest.mark.slow
def test_a_fault_campaign_interrupted_and_resumed_has_every_row_once(tmp_path):
    registry = load_registry(extra=[vvbench_testplugins])
    out = tmp_path / "faults"
    seen = []

    def interrupt_after_five(row):  # Ctrl-C arrives while the sixth row is recorded
        seen.append(row["analyzer"])
        if len(seen) == 6:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(["req2"], list(EXPECTED), time_limit_s=6, jobs=2, registry=registry, memory_limit_mb=1024,
            out=out, on_row=interrupt_after_five)
    df = run(["req2"], list(EXPECTED), time_limit_s=6, jobs=2, registry=registry, memory_limit_mb=1024,
             out=out, resume=True)
    assert sorted(df["analyzer"]) == sorted(EXPECTED)  # each once: none lost, none twice
    got = {a: (s, u) for a, s, u in zip(df["analyzer"], df["status"], df["upper_bound_status"])}
    assert got == EXPECTED
