"""The leaderboard holds the ranking, the paper's rows and the figures."""

import json

import pandas as pd
import pytest

from vvbench.harness import run
from vvbench.harness.leaderboard import write_leaderboard
from vvbench.harness.scoring import flag_unsound
from vvbench.lft import Parameter


def test_leaderboard_of_a_fake_campaign(tmp_path, problems, registry):
    df = run(problems, ["test-sampler", "test-bounder", "fault-raise"], registry=registry, repetitions=2)
    paths = write_leaderboard(df, tmp_path)
    md = paths["markdown"].read_text()
    page = paths["html"].read_text()
    for text in ("fake@optimal", "fake/grid4@optimal", "test-sampler", "test-bounder", "gap to best",
                 "ub / best lb", "Runs that did not end ok", "this analyzer always fails"):
        assert text in md and text in page
    assert (tmp_path / "figures" / "fake_grid4_optimal_theta.png").stat().st_size > 1000
    for pid in ("fake_optimal", "fake_grid4_optimal"):  # one time-against-tightness figure per problem
        assert (tmp_path / "figures" / f"{pid}_time.png").exists()
    assert page.count("data:image/png;base64,") == 3


def test_upper_bound_below_best_known_is_unsound(problems, registry, tmp_path):
    df = run(problems[:1], ["test-bounder"], registry=registry)
    ub = float(df["upper_bound"].iloc[0])
    scored = flag_unsound(df, {"fake@optimal": {"value": ub * 1.01}})
    assert scored["upper_bound_status"].iloc[0] == "unsound"
    assert "below the best verified lower bound" in scored["message"].iloc[0]
    assert flag_unsound(df, {"fake@optimal": {"value": ub * 0.99}})["upper_bound_status"].iloc[0] == "certified"
    json.loads(df["certificate"].iloc[0])


def test_a_bound_nobody_checked_is_shown_apart_and_never_ranked(tmp_path, problems, registry):
    from vvbench.harness.scoring import ranking

    df = run(problems[:1], ["test-sampler", "test-bounder", "test-claims"], registry=registry)
    status = dict(zip(df["analyzer"], df["upper_bound_status"]))
    assert status["test-claims"] == "claimed" and status["test-bounder"] == "certified"
    table = ranking(df).set_index("analyzer")
    # tighter than the certified bound (1.00007 against 1.01 of the worst case), yet not ranked
    assert table.loc["test-claims", "claimed_upper_bound"] < table.loc["test-bounder", "upper_bound"]
    assert table["upper_bound"].isna()["test-claims"] and table.loc["test-claims", "claimed_why"] == "no certificate"
    assert table.loc["test-bounder", "rank"] < table.loc["test-claims", "rank"]
    paths = write_leaderboard(df, tmp_path)
    claimed = f"{df.set_index('analyzer').loc['test-claims', 'upper_bound']:.7g} (no certificate)"
    for text in (paths["markdown"].read_text(), paths["html"].read_text()):
        assert "claimed ub (not checked)" in text and "certified ub" in text
        assert claimed in text


def test_required_certificates_drop_a_claimed_bound(problems, registry):
    df = run(problems[:1], ["test-bounder", "test-claims"], registry=registry, require_certificates=True)
    rows = df.set_index("analyzer")
    assert rows.loc["test-claims", "upper_bound_status"] == "none" and pd.isna(rows.loc["test-claims", "upper_bound"])
    assert "not counted" in rows.loc["test-claims", "message"]
    assert rows.loc["test-bounder", "upper_bound_status"] == "certified"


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
    # a guaranteed interval whose certificate a checker rejected is compared with nothing
    df = _prob_rows(("prob-mu", 0.005, 0.02, None), ("montecarlo", 0.0212, 0.0261, 0.95))
    df.loc[df["analyzer"] == "prob-mu", "upper_bound_status"] = "rejected"
    t = probability_table(df).set_index("analyzer")
    assert t.loc["prob-mu", "checked"] == "rejected" and t.loc["prob-mu", "agreement"].startswith("certificate rejected")
    assert t.loc["montecarlo", "agreement"] == ""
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


def _plots_registry(*plugins):
    import vvbench_testplugins

    from vvbench.harness import load_registry

    return load_registry(extra=[vvbench_testplugins, *plugins], entry_points=False)


def test_the_analyzers_draw_their_own_figures_through_the_hook(tmp_path, problems):
    import base64

    from vvbench_testplots import Draws

    draws = Draws()
    registry = _plots_registry(draws)
    df = run(problems, ["test-sampler", "test-bounder", "fault-raise"], registry=registry, repetitions=2)
    paths = write_leaderboard(df, tmp_path, registry=registry, problems=problems)
    md, page = paths["markdown"].read_text(), paths["html"].read_text()
    ok = df[df["status"] == "ok"]
    # asked once per ok row (2 problems x 2 analyzers x 2 repetitions), with the problem and a Result
    assert len(draws.calls) == len(ok) == 8
    assert {c[0] for c in draws.calls} == {"fake@optimal", "fake/grid4@optimal"}
    assert {c[2] for c in draws.calls} == {"Result"}
    assert "fault-raise" not in {c[1] for c in draws.calls}
    # the sampler's 4 figures are embedded byte for byte, besides the grid figure and the two
    # problems' timing figures
    fig = tmp_path / "figures" / "fake_grid4_optimal_test-sampler_1.png"
    assert base64.b64encode(fig.read_bytes()).decode() in page and fig.name in md
    assert page.count("data:image/png;base64,") == 3 + 4
    assert "test-sampler on fake@optimal, repetition 0 (drawn by plugin Draws)" in md
    assert "No figure" not in md


def test_a_plugin_that_raises_or_lies_costs_only_its_own_figure(tmp_path, problems):
    from vvbench_testplots import Draws, Lies, Raises

    registry = _plots_registry(Raises(), Draws(), Lies())
    df = run(problems, ["test-sampler", "test-bounder"], registry=registry)
    md = write_leaderboard(df, tmp_path, registry=registry, problems=problems)["markdown"].read_text()
    for pid in ("fake@optimal", "fake/grid4@optimal"):
        assert (f"No figure of test-bounder on {pid}, repetition 0: plugin Raises raised "
                f"RuntimeError: this plugin cannot draw\n") in md
        assert f"No figure of test-sampler on {pid}, repetition 0: plugin Lies returned" in md
        assert f"test-sampler on {pid}, repetition 0 (drawn by plugin Draws)" in md
    assert "second line" not in md
    assert (tmp_path / "figures" / "fake_grid4_optimal_theta.png").exists()


def test_the_grid_figure_shows_the_swept_parameter_in_its_display_unit(problems, registry):
    from vvbench.harness import plots

    df = run(problems[1:], ["test-sampler", "test-bounder"], registry=registry)
    m = plots.member_bounds(df, problems)
    assert set(m["parameter"]) == {"theta"} and set(m["label"]) == {"theta [deg]"}
    fig = plots.bounds_figure(m, "fake/grid4@optimal", 1.5)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "theta [deg]"
    # the 4 members sit at theta = -pi, -pi/2, 0, pi/2 (fakes.py): -180, -90, 0, 90 deg
    for line in ax.get_lines()[:-1]:
        assert list(line.get_xdata()) == pytest.approx([-180.0, -90.0, 0.0, 90.0], abs=1e-12)
    assert list(ax.get_lines()[-1].get_ydata()) == [1.5, 1.5]  # the requirement line


def test_the_grid_caption_counts_each_method_s_members_out_of_the_family(problems, registry):
    """A method with a result for 2 members of a family of 4 reads "2 of 4", not "2 of 2"."""
    from vvbench.harness import plots

    df = run(problems[1:], ["test-sampler"], registry=registry)
    m = plots.member_bounds(df, problems)
    some = m[m["member"].isin(sorted(set(m["member"]))[:2])]
    text = plots.bounds_caption(some, "fake/grid4@optimal", ["test-sampler"], "theta", size=4)
    assert "test-sampler (2 of 4 members finished)" in text and "not drawn" in text
    assert "(4 of 4 members finished)" in plots.bounds_caption(m, "fake/grid4@optimal", ["test-sampler"], "theta")


class _Swept:
    """A family swept along ``phi`` (rad, shown in mrad): no name the harness could know."""

    id, bound = "toy/phi-grid", 2.0
    parameters = (Parameter("phi", 0.0, -0.01, 0.01, "rad", display_unit="mrad", display_scale=1000.0),
                  Parameter("k", 1.0, 0.5, 1.5))


def test_a_family_swept_along_any_parameter_gets_its_figure_named_after_it(tmp_path):
    from vvbench.harness import plots
    from vvbench.harness.store import frame

    values = [-0.01, 0.0, 0.005]
    members = {f"toy/phi={v}": {"fixed": {"phi": v, "k": 1.0}, "lower_bound": 1.0 + v, "lower_bound_verified": True,
                                "witness": {"parameters": {}, "frequency": 1.0}, "upper_bound": 1.1 + v}
               for v in values}
    df = frame([{"problem": "toy/phi-grid", "analyzer": "grid", "repetition": 0, "seed": 0, "status": "ok",
                 "upper_bound": 1.105, "upper_bound_status": "claimed", "members": json.dumps(members),
                 "evaluations": 3, "wall_s": 1.0}])
    m = plots.member_bounds(df, [_Swept()])
    # k is fixed too, but at one value: phi is the swept parameter
    assert list(m["parameter"]) == ["phi"] * 3 and list(m["label"]) == ["phi [mrad]"] * 3
    assert list(m["shown"]) == pytest.approx([-10.0, 0.0, 5.0], rel=1e-12)
    md = write_leaderboard(df, tmp_path, registry=_plots_registry(), problems=[_Swept()])["markdown"].read_text()
    assert "Bounds against phi on toy/phi-grid" in md and "theta" not in md
    assert (tmp_path / "figures" / "toy_phi-grid_phi.png").stat().st_size > 1000


def _prob_rows_with(*claims):
    """As :func:`_prob_rows`, each claim with the settings that state its distribution."""
    df = _prob_rows(*[c[:4] for c in claims])
    df["settings"] = [json.dumps(c[4]) for c in claims]
    return df


def test_intervals_of_different_distributions_are_not_compared():
    from vvbench.harness.scoring import distribution_of, probability_table

    # a truncated-normal Monte Carlo interval far below a uniform guaranteed one: another probability
    t = probability_table(_prob_rows_with(("prob-mu", 0.005, 0.037, None, {"marginals": {}}),
                                          ("montecarlo-normal", 0.0, 0.001, 0.95, {"distribution": "normal"}),
                                          ("montecarlo", 0.0212, 0.0261, 0.95, {"distribution": "uniform"})))
    t = t.set_index("analyzer")
    assert t.loc["prob-mu", "distribution"] == "uniform" and t.loc["prob-mu", "agreement"] == "agrees"
    assert t.loc["montecarlo-normal", "distribution"] == "truncated normal"
    assert t.loc["montecarlo-normal", "agreement"] == ""
    # the same distribution is compared, and flagged where it misses
    t = probability_table(_prob_rows_with(("prob-mu", 0.005, 0.02, None, {}),
                                          ("montecarlo", 0.0212, 0.0261, 0.95, {"distribution": "uniform"})))
    assert t.set_index("analyzer").loc["prob-mu", "agreement"].startswith("DISAGREES")
    assert distribution_of('{"marginals": {"mB": "normal"}}') == 'marginals {"mB": "normal"}'
    assert distribution_of(None) == distribution_of("not json") == "uniform"
    # montecarlo given prob-mu's marginals (its distribution setting stays "uniform"): compared
    normal = {"JBxx": ["normal", 5.0]}
    t = probability_table(_prob_rows_with(("prob-mu", 0.005, 0.02, None, {"marginals": normal}),
                                          ("montecarlo", 0.0212, 0.0261, 0.95,
                                           {"distribution": "uniform", "marginals": normal})))
    t = t.set_index("analyzer")
    assert t.loc["montecarlo", "distribution"] == t.loc["prob-mu", "distribution"] != "uniform"
    assert t.loc["prob-mu", "agreement"].startswith("DISAGREES")


def test_numbers_are_printed_with_the_digits_that_tell_them_apart():
    from vvbench.harness.leaderboard import _percent, _seconds, _sig

    assert (_sig(1.000197), _sig(0.9999), _sig(1.0002)) == ("1.000197", "0.9999", "1.0002")
    assert (_seconds(26.4619), _seconds(0.000194523), _seconds(2886.0)) == ("26.5", "0.000195", "2886")
    assert (_percent(3.19339e-06, 3), _percent(0.0), _percent(0.0195)) == ("0.000319 %", "0 %", "1.95 %")
    assert _sig(float("nan")) == _seconds(None) == _percent(float("nan")) == ""


def test_the_summary_credits_the_fastest_of_the_methods_that_found_the_same_bound():
    from vvbench.harness.leaderboard import _fastest_best

    g = pd.DataFrame({"analyzer": ["mu-grid", "wcsearch", "vertex", "montecarlo"],
                      "lower_bound": [1.50049, 1.50049, 1.50049 * (1 - 1e-15), 1.4],
                      "upper_bound": [1.501991, None, None, None], "wall_s": [102.0, 22.1, 23.1, 4.0]})
    assert _fastest_best(g, "lower_bound", largest=True)["analyzer"] == "wcsearch"
    assert _fastest_best(g, "upper_bound", largest=False)["analyzer"] == "mu-grid"
    assert _fastest_best(g.assign(upper_bound=None), "upper_bound", largest=False) is None


def test_the_summary_puts_each_problem_s_best_bounds_beside_the_paper(tmp_path, problems, registry):
    df = run(problems, ["test-sampler", "test-bounder"], registry=registry)
    paths = write_leaderboard(df, tmp_path)
    md = paths["markdown"].read_text()
    assert md.index("## Summary") < md.index("## Per problem")
    summary = md[md.index("## Summary"):md.index("## Per problem")]
    for pid in sorted(set(df["problem"])):
        assert f"| {pid} |" in summary
    # the best certified bound with its method and time, and its gap to the best verified lower bound
    assert "(test-bounder, " in summary and " s) |" in summary and " % |" in summary
    assert '<table class="summary">' in paths["html"].read_text()


def test_a_label_with_settings_may_break_at_its_commas_in_the_page(tmp_path, problems, registry):
    """An analyzer's label with settings has no space; in the HTML it gets a break opportunity after
    each comma and ``[`` inside it (else it sets its column's width and squeezes the sentences beside
    it into rows a word wide), and the Markdown and the sentences' own commas stay as they are."""
    from vvbench.harness.leaderboard import _breakable

    assert _breakable("h2-bound[max_boxes=256,route=dissipation] (2380 s)") == \
        "h2-bound[<wbr>max_boxes=256,<wbr>route=dissipation] (2380 s)"
    assert _breakable("wcgain: in 302 s, lower bound 1.5003") == "wcgain: in 302 s, lower bound 1.5003"
    df = run(problems[:1], ["test-sampler:points=20", "test-sampler:points=30"], registry=registry, jobs=1)
    paths = write_leaderboard(df, tmp_path)
    assert "test-sampler[<wbr>points=20]" in paths["html"].read_text()
    assert "test-sampler[points=20]" in paths["markdown"].read_text()
    assert "<wbr>" not in paths["markdown"].read_text()


def test_the_published_rows_read_as_sentences():
    from vvbench.harness.baselines import load_paper
    from vvbench.harness.leaderboard import _paper_sentence

    paper = load_paper()
    row = paper[(paper["problem"] == "req1@optimal") & (paper["tool"] == "SMAC muub")].iloc[0]
    assert _paper_sentence(row) == "SMAC muub: upper bound 1.2092 in 5.54 s (mu analysis of Req1, full Delta, [0, 2] rad/s)."
    note = paper[(paper["problem"] == "req2@optimal") & (paper["quantity"] == "note")].iloc[0]
    assert _paper_sentence(note) == "wcgain / SMAC: neither tool gave an upper bound (Req2 on the full Delta)."


def test_the_report_is_written_for_thin_and_old_campaigns(tmp_path, problems, registry):
    df = run(problems, ["test-sampler"], registry=registry)
    # rows of an older vvbench: columns missing
    old = df.drop(columns=[c for c in ("checks", "check_s", "settings", "members") if c in df])
    paths = write_leaderboard(old, tmp_path / "old")
    assert "## Summary" in paths["markdown"].read_text()
    # no ok row at all
    failed = run(problems[:1], ["fault-raise"], registry=registry)
    md = write_leaderboard(failed, tmp_path / "failed")["markdown"].read_text()
    assert "## Summary" in md and "Runs that did not end ok" in md


def test_a_family_of_one_member_still_gets_its_report(tmp_path, registry):
    from fakes import FakeProblem

    one = FakeProblem(id="fake/grid1@optimal", grid=1)
    df = run([one], ["test-sampler", "test-bounder"], registry=registry)
    md = write_leaderboard(df, tmp_path, problems=[one])["markdown"].read_text()
    assert "| fake/grid1@optimal |" in md and "## fake/grid1@optimal" in md


def test_the_time_axis_of_runs_of_equal_budgets_spans_enough_to_label_apart(tmp_path, monkeypatch):
    """Two runs of 270 s and 272 s: a log axis spanning only them puts its minor labels 1 s apart
    (on top of each other); the axis is widened to a factor of more than 3."""
    import matplotlib.pyplot as plt

    from vvbench.harness import plots

    spans = []
    save = plt.Figure.savefig

    def record(fig, *args, **kwargs):
        lo, hi = fig.axes[0].get_xlim()
        spans.append(hi / lo)
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(plt.Figure, "savefig", record)
    ranking = pd.DataFrame({"analyzer": ["a", "b"], "wall_s": [270.0, 272.0], "tightness": [None, None],
                            "gap": [0.0, 1e-4]})
    assert plots.time_vs_tightness(ranking, tmp_path / "t.png") is not None
    assert spans and spans[0] > 3
