"""The leaderboard holds the ranking, the paper's rows and the figures."""

import json

from vvbench.harness import run
from vvbench.harness.leaderboard import write_leaderboard
from vvbench.harness.scoring import flag_unsound


def test_leaderboard_of_a_fake_campaign(tmp_path, problems, registry):
    df = run(problems, ["test-sampler", "test-bounder", "fault-raise"], registry=registry, repetitions=2)
    paths = write_leaderboard(df, tmp_path)
    md = paths["markdown"].read_text()
    page = paths["html"].read_text()
    for text in ("fake@optimal", "fake/grid4@optimal", "test-sampler", "test-bounder", "gap to best",
                 "ub / best lb", "Runs that did not end ok", "this analyzer always fails"):
        assert text in md and text in page
    assert (tmp_path / "figures" / "fake_grid4_optimal_theta.png").stat().st_size > 1000
    assert (tmp_path / "figures" / "time_vs_tightness.png").exists()
    assert page.count("data:image/png;base64,") == 2


def test_upper_bound_below_best_known_is_unsound(problems, registry, tmp_path):
    df = run(problems[:1], ["test-bounder"], registry=registry)
    ub = float(df["upper_bound"].iloc[0])
    scored = flag_unsound(df, {"fake@optimal": {"value": ub * 1.01}})
    assert scored["upper_bound_status"].iloc[0] == "unsound"
    assert "below the best verified lower bound" in scored["message"].iloc[0]
    assert flag_unsound(df, {"fake@optimal": {"value": ub * 0.99}})["upper_bound_status"].iloc[0] == "certified"
    json.loads(df["certificate"].iloc[0])
