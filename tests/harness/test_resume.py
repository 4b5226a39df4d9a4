"""An interrupted campaign keeps its finished rows; resuming redoes none of them."""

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
