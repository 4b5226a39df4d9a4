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


def _prob_rows(*claims):
    """Result rows with only what :func:`probability_table` reads: (analyzer, lower, upper, confidence)."""
    from vvbench.harness.store import frame

    rows = [{"problem": "req2:loop2:band=11-12@initial", "analyzer": a, "repetition": 0, "seed": 0, "status": "ok",
             "probability_lower": lo, "probability_upper": hi, "probability_confidence": c, "wall_s": 1.0,
             "evaluations": 1, "upper_bound_status": "none", "lower_bound_verified": False}
            for a, lo, hi, c in claims]
    return frame(rows)


def test_a_guaranteed_interval_that_misses_the_monte_carlo_interval_is_flagged(tmp_path):
    from vvbench.harness.scoring import probability_table

    # the paper's loop-2 interval against a Clopper-Pearson interval inside it, then one outside it
    t = probability_table(_prob_rows(("prob-mu", 0.005, 0.037, None), ("montecarlo", 0.0212, 0.0261, 0.95)))
    assert list(t["agreement"]) == ["agrees", "agrees"] and list(t["kind"]) == ["95% CI", "guaranteed"]
    t = probability_table(_prob_rows(("prob-mu", 0.005, 0.02, None), ("montecarlo", 0.0212, 0.0261, 0.95)))
    flagged = t.set_index("analyzer")["agreement"]
    assert flagged["prob-mu"].startswith("DISAGREES with montecarlo") and flagged["montecarlo"].startswith("DISAGREES")
    # two confidence intervals alone are not compared (they may miss by chance)
    t = probability_table(_prob_rows(("montecarlo", 0.0, 0.01, 0.95), ("mc2", 0.02, 0.03, 0.95)))
    assert list(t["agreement"]) == ["", ""]
    df = _prob_rows(("prob-mu", 0.005, 0.02, None), ("montecarlo", 0.0212, 0.0261, 0.95))
    cert = {"kind": "prob-boxes", "version": 1, "parameters": ["a", "b", "c"], "ranges": [[0, 1]] * 3,
            "boxes": [[[0, 0, 0], [1, 0.5, 1], "good"], [[0, 0.5, 0], [0.5, 1, 1], "bad"],
                      [[0.5, 0.5, 0], [1, 1, 0.5], "undecided"], [[0.5, 0.5, 0.5], [1, 1, 1], "good"]],
            "history": [[0.0, 0.0, 1.0, 1], [1.0, 0.25, 0.375, 4]]}
    df.loc[df["analyzer"] == "prob-mu", "certificate"] = json.dumps(cert)
    md = write_leaderboard(df, tmp_path)["markdown"].read_text()
    assert "Probability of violation" in md and "DISAGREES with montecarlo" in md
    # the picture of the boxes, projected on the two parameters split the most (b, then a)
    png = tmp_path / "figures" / "req2_loop2_band=11-12_initial_prob-mu_0.png"
    assert png.stat().st_size > 1000 and png.name in md
