"""An interrupted campaign keeps its finished rows; resuming redoes none of them."""

import json

import pytest

from vvbench.harness import CampaignError, load_results, run


@pytest.fixture
def slow_log(tmp_path, monkeypatch):
    log = tmp_path / "started.txt"
    monkeypatch.setenv("VVBENCH_TEST_LOG", str(log))
    monkeypatch.setenv("VVBENCH_TEST_SLEEP", "0.1")
    return log


def test_interrupt_then_resume(tmp_path, slow_log, problems, registry):
    out = tmp_path / "campaign"
    kwargs = dict(problems=problems, analyzers=["test-slow"], repetitions=3, jobs=1,
                  registry=registry, out=out)
    seen = []

    def interrupt(row):
        seen.append(row)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(**kwargs, on_row=interrupt)
    kept = load_results(out)
    assert len(kept) == 2 and set(kept["status"]) == {"ok"}
    assert (out / "results.parquet").exists() and (out / "results.csv").exists()

    with pytest.raises(CampaignError, match="--resume"):
        run(**kwargs)
    df = run(**kwargs, resume=True)
    assert len(df) == 6 and set(df["status"]) == {"ok"}
    assert not df.duplicated(["problem", "analyzer", "repetition"]).any()
    started = slow_log.read_text().splitlines()
    # Two runs finished before the interrupt; at most the one running then is redone.
    assert len(started) in (6, 7) and len(set(started)) == 6
    finished_first = {(r["problem"], r["seed"]) for r in seen}
    assert all(started.count(f"{p} {s}") == 1 for p, s in finished_first)
    # The first rows are kept as they were, not redone.
    again = df.set_index(["problem", "repetition"])
    for r in seen:
        assert again.loc[(r["problem"], r["repetition"]), "finished_at"] == r["finished_at"]


def test_force_starts_over(tmp_path, slow_log, problems, registry):
    out = tmp_path / "c"
    run(problems[:1], ["test-slow"], registry=registry, out=out)
    df = run(problems[:1], ["test-sampler"], registry=registry, out=out, force=True)
    assert list(df["analyzer"]) == ["test-sampler"]


def test_same_seed_same_row(problems, registry):
    a = run(problems, ["test-sampler"], repetitions=2, registry=registry)
    b = run(problems, ["test-sampler"], repetitions=2, registry=registry, jobs=1)
    cols = ["problem", "repetition", "seed", "lower_bound", "witness", "members"]
    assert a.sort_values(cols[:2])[cols].reset_index(drop=True).equals(
        b.sort_values(cols[:2])[cols].reset_index(drop=True))
    assert a["seed"].nunique() == 4


def test_resume_alone_goes_on_with_the_stored_plan(tmp_path, registry):
    # Neither problems nor analyzers given: the campaign goes on as planned (problems, both settings,
    # repetitions, time limit), not as the default suite.
    out = tmp_path / "c"
    plan = dict(problems=["req1"], analyzers=["test-sampler:points=5", "test-sampler:points=3"], repetitions=2,
                time_limit_s=40.0, jobs=1, registry=registry, out=out)
    seen = []

    def interrupt(row):
        seen.append(row)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(**plan, on_row=interrupt)
    meta = json.loads((out / "campaign.json").read_text())
    df = run(registry=registry, out=out, resume=True, jobs=1)
    assert len(df) == 4 and set(df["status"]) == {"ok"} and set(df["problem"]) == {"req1@optimal"}
    assert sorted(df["evaluations"]) == [3, 3, 5, 5]
    assert sorted(df["repetition"]) == [0, 0, 1, 1]
    first = df[(df["settings"] == seen[0]["settings"]) & (df["repetition"] == seen[0]["repetition"])]
    assert list(first["finished_at"]) == [seen[0]["finished_at"]]  # not redone
    assert json.loads((out / "campaign.json").read_text()) == meta
    assert meta["time_limit_s"] == 40.0 and meta["default_suite"] is False


def test_resume_of_a_directory_without_a_campaign_is_refused(tmp_path, registry):
    with pytest.raises(CampaignError, match="holds no campaign to resume"):
        run(registry=registry, out=tmp_path / "typo", resume=True)
    assert not (tmp_path / "typo").exists()
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "campaign.json").write_text("[1, 2]")
    with pytest.raises(CampaignError, match="not a campaign's plan"):
        run(registry=registry, out=tmp_path / "bad", resume=True)


def test_a_plan_stored_before_it_named_the_suite_is_the_suite_by_its_time_limits(tmp_path):
    from vvbench.harness.campaign import _stored_plan

    (tmp_path / "campaign.json").write_text(json.dumps({
        "problems": ["req1"], "analyzers": ["vertex"], "settings": {"vertex": ["{}"]},
        "repetitions": 1, "time_limit_s": "suite", "max_evaluations": None}))
    stored = _stored_plan(tmp_path)
    assert stored["problems"] is None and stored["time_limit_s"] is None
    assert stored["analyzers"] == [("vertex", {})]
