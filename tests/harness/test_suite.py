"""The default suite as data: each analyzer's time per problem, longest runs first."""

import pytest

from vvbench.harness import campaign, run, suite
from vvbench.harness.suite import DEFAULT_TIME_LIMIT_S, TIME_LIMITS, suite_time_limit


def test_time_limits_by_analyzer_and_problem():
    table = {"a": 5.0, "b": {"p@optimal": 7.0, "*": 2.0}, "c": {"p@optimal": 3.0}}
    assert suite_time_limit("p@optimal", "a", table) == 5.0
    assert suite_time_limit("p@optimal", "b", table) == 7.0
    assert suite_time_limit("q@optimal", "b", table) == 2.0
    assert suite_time_limit("q@optimal", "c", table) == DEFAULT_TIME_LIMIT_S
    assert suite_time_limit("p@optimal", "third-party", table) == DEFAULT_TIME_LIMIT_S


def test_a_bad_time_in_the_table_is_a_one_line_error():
    with pytest.raises(ValueError, match="time limit of a on p@optimal must be > 0 s, got 0"):
        suite_time_limit("p@optimal", "a", {"a": 0})


def test_the_shipped_table_names_the_paper_problems_and_fits_the_readme():
    from vvbench.benchmark import PAPER_PROBLEMS

    for name, entry in TIME_LIMITS.items():
        if isinstance(entry, dict):
            assert set(entry) - {"*"} <= set(PAPER_PROBLEMS), name
        for pid in PAPER_PROBLEMS:
            assert suite_time_limit(pid, name) > 0
    # the longest run is killed, at the latest, within the README's 15 minutes
    from vvbench import Budget

    longest = max(suite_time_limit(p, a) for p in PAPER_PROBLEMS for a in TIME_LIMITS)
    assert Budget(time_limit_s=longest).kill_after_s <= 15 * 60


def test_the_default_suite_runs_with_its_times_longest_first(monkeypatch, problems, registry):
    monkeypatch.setattr(campaign, "default_suite", lambda: problems)
    monkeypatch.setattr(suite, "TIME_LIMITS", {"test-sampler": {problems[1].id: 9.0, "*": 4.0}})
    started = []
    df = run(None, ["test-sampler", "test-bounder"], registry=registry, jobs=1,
             on_row=lambda row: started.append((row["problem"], row["analyzer"], row["time_limit_s"])))
    limits = {(p, a): t for p, a, t in started}
    assert limits[(problems[0].id, "test-sampler")] == 4.0
    assert limits[(problems[1].id, "test-sampler")] == 9.0
    assert limits[(problems[0].id, "test-bounder")] == DEFAULT_TIME_LIMIT_S
    assert [t for _, _, t in started] == sorted((t for _, _, t in started), reverse=True)
    # named problems, no time given: every run the default time, not the suite's
    df = run(problems, ["test-sampler"], registry=registry, jobs=1)
    assert set(df["time_limit_s"]) == {DEFAULT_TIME_LIMIT_S}


def test_the_longest_runs_are_lent_more_workers_than_their_share():
    from vvbench.harness.suite import WORKERS, suite_workers

    assert WORKERS
    for analyzer, by_problem in WORKERS.items():
        for pid, n in by_problem.items():
            assert suite_workers(pid, analyzer, 1) == n
            assert suite_workers(pid, analyzer, n + 1) == n + 1  # never fewer than the campaign's share
        assert suite_workers("req3@optimal", analyzer, 1) == 1


def test_the_default_suite_leaves_out_what_suite_left_out_names_and_says_so(monkeypatch, problems, registry):
    monkeypatch.setattr(campaign, "default_suite", lambda: problems)
    monkeypatch.setattr(suite, "LEFT_OUT", {"test-bounder": (problems[1].id,)})
    said = []
    df = run(None, ["test-sampler", "test-bounder"], registry=registry, jobs=1, time_limit_s=5.0, log=said.append)
    ran = set(zip(df["problem"], df["analyzer"]))
    assert (problems[1].id, "test-bounder") not in ran and (problems[0].id, "test-bounder") in ran
    assert (problems[1].id, "test-sampler") in ran
    assert any("left out of the default suite" in line and problems[1].id in line for line in said)
    # a problem named on the command line runs whatever the suite leaves out
    df = run([problems[1]], ["test-bounder"], registry=registry, jobs=1, time_limit_s=5.0)
    assert list(df["analyzer"]) == ["test-bounder"]


def test_the_shipped_exclusions_name_paper_problems():
    from vvbench.benchmark import PAPER_PROBLEMS

    assert suite.LEFT_OUT and all(set(pids) <= set(PAPER_PROBLEMS) for pids in suite.LEFT_OUT.values())
