"""Analyzer settings: constructor parameters, recorded in every row, set from the command line."""

import json

import pandas as pd
import pytest

from vvbench import Analyzer, Result, check_analyzer
from vvbench.cli import main
from vvbench.harness import CampaignError, load_results, run
from vvbench.harness.leaderboard import write_leaderboard
from vvbench.harness.runner import parse_analyzer_spec, plan
from vvbench.harness.scoring import method_labels, ranking
from vvbench.harness.store import RunStore


class Tuned(Analyzer):
    name = "tuned"

    def __init__(self, tol=1e-3, starts=8, refine=False, rule="widest", grid=(0.5, 1.0), cap=None, marginals=None):
        self.tol = tol
        self.starts = starts
        self.refine = refine
        self.rule = rule
        self.grid = grid
        self.cap = cap
        self.marginals = {} if marginals is None else marginals

    def run(self, problem, budget):
        return Result()


DEFAULTS = {"tol": 1e-3, "starts": 8, "refine": False, "rule": "widest", "grid": (0.5, 1.0), "cap": None,
            "marginals": {}}


def test_get_params_reads_the_constructor_and_set_params_changes_it():
    a = Tuned()
    assert a.get_params() == DEFAULTS
    assert Tuned(**a.get_params()).get_params() == DEFAULTS
    assert a.set_params(tol=0.5, cap=3) is a
    assert a.get_params() == dict(DEFAULTS, tol=0.5, cap=3)
    assert Analyzer().get_params() == {}
    with pytest.raises(ValueError, match="unknown setting 'tolerance'; known settings: cap, grid, marginals"):
        a.set_params(tolerance=1)


@pytest.mark.parametrize("key, text, value", [
    ("tol", "0.005", 0.005),
    ("tol", "2", 2.0),
    ("starts", "3", 3),
    ("refine", "true", True),
    ("refine", "off", False),
    ("rule", "regression", "regression"),
    ("grid", "1,2.5,4", (1.0, 2.5, 4.0)),
    ("grid", "[3, 4]", (3.0, 4.0)),
    ("cap", "12", 12),
    ("cap", "none", None),
    ("marginals", '{"k": ["normal", 0.1]}', {"k": ["normal", 0.1]}),
])
def test_strings_become_the_type_of_the_default(key, text, value):
    got = Tuned.from_settings({key: text}).get_params()[key]
    assert got == value and type(got) is type(value)


def test_values_are_kept_as_given():
    assert Tuned.from_settings({"tol": 0.25, "grid": [1.0]}).get_params()["grid"] == [1.0]


@pytest.mark.parametrize("settings, says", [
    ({"tolerance": "1"}, "tuned: unknown setting 'tolerance'; known settings: cap, grid, marginals, refine, "
                         "rule, starts, tol"),
    ({"tol": "small"}, "tuned: setting tol='small' is not a number (the default is 0.001)"),
    ({"tol": "nan"}, "tuned: setting tol='nan' is not a finite number"),
    ({"starts": "2.5"}, "tuned: setting starts='2.5' is not an integer (the default is 8)"),
    ({"refine": "maybe"}, "tuned: setting refine='maybe' is not a bool (true/false)"),
    ({"grid": "1,x"}, "tuned: setting grid='1,x' is not a comma-separated list of numbers"),
    ({"cap": object()}, "tuned: setting cap=<object object"),
])
def test_a_bad_setting_is_one_line_naming_it(settings, says):
    with pytest.raises(ValueError) as info:
        Tuned.from_settings(settings)
    text = str(info.value)
    assert "\n" not in text and text.startswith(says)


@pytest.mark.parametrize("spec, parsed", [
    ("mu-lmi", ("mu-lmi", {})),
    ("mu-lmi:tol=0.005,angle_boxes=4", ("mu-lmi", {"tol": "0.005", "angle_boxes": "4"})),
    ("x:grid=1,2,3,tol=1e-3", ("x", {"grid": "1,2,3", "tol": "1e-3"})),
    ("x: a = 1 ", ("x", {"a": "1"})),
])
def test_analyzer_spec(spec, parsed):
    assert parse_analyzer_spec(spec) == parsed


@pytest.mark.parametrize("spec, says", [
    ("mu-lmi:", "no settings after ':'"),
    ("mu-lmi:tol", "setting 'tol' is not key=value"),
    ("mu-lmi:=3", "setting '=3' is not key=value"),
    (":tol=1", "no name before ':'"),
    ("x:a=1,a=2", "setting 'a' given twice"),
])
def test_bad_analyzer_spec(spec, says):
    with pytest.raises(CampaignError, match=says):
        parse_analyzer_spec(spec)


def test_two_settings_of_one_analyzer_are_two_rows(problems, registry):
    df = run(problems[:1], ["test-sampler:points=5", ("test-sampler", {"points": 40}), "test-sampler"],
             registry=registry, jobs=1)
    assert len(df) == 3
    by = {json.loads(s)["points"]: row for s, (_, row) in zip(df["settings"], df.iterrows())}
    assert set(by) == {5, 40, 50}
    # The run's process built the sampler with the setting: it drew that many points.
    assert {k: int(r["evaluations"]) for k, r in by.items()} == {5: 5, 40: 40, 50: 50}
    assert set(df["status"]) == {"ok"}
    assert df["settings"].is_unique and all(s == json.dumps(json.loads(s), sort_keys=True) for s in df["settings"])
    # Same seed for the three (paired): more points never find a lower maximum of the same stream.
    assert by[5]["seed"] == by[40]["seed"] and by[5]["lower_bound"] <= by[40]["lower_bound"]


def test_the_same_settings_twice_are_one_method(problems, registry):
    runs, _ = plan(problems[:1], ["test-sampler", "test-sampler:points=50"], registry=registry)
    assert len(runs) == 1 and runs[0].default_settings


def test_a_bad_setting_stops_the_campaign_before_any_run(tmp_path, problems, registry):
    with pytest.raises(CampaignError, match="test-sampler: setting points='many' is not an integer"):
        run(problems, ["test-sampler", "test-sampler:points=many"], registry=registry, out=tmp_path / "c")
    assert not (tmp_path / "c").exists()
    with pytest.raises(CampaignError, match="known settings: points"):
        run(problems, ["test-sampler:n=3"], registry=registry)
    with pytest.raises(CampaignError, match="known settings: none"):
        run(problems, ["test-bounder:n=3"], registry=registry)


def test_resume_keys_on_settings(tmp_path, problems, registry):
    out = tmp_path / "c"
    first = run(problems[:1], ["test-sampler:points=5"], registry=registry, out=out)
    df = run(problems[:1], ["test-sampler:points=5", "test-sampler:points=9"], registry=registry, out=out,
             resume=True)
    assert sorted(df["evaluations"]) == [5, 9]
    kept = df[df["evaluations"] == 5]
    assert list(kept["finished_at"]) == list(first["finished_at"])  # not redone
    assert json.loads((out / "campaign.json").read_text())["settings"] == {
        "test-sampler": ['{"points": 5}', '{"points": 9}']}


def test_rows_stored_without_settings_read_as_the_defaults(tmp_path, problems, registry):
    out = tmp_path / "c"
    run(problems[:1], ["test-sampler"], registry=registry, out=out)
    old = json.loads(RunStore(out).rows_path.read_text())
    del old["settings"]
    RunStore(out).rows_path.write_text(json.dumps(old) + "\n")
    assert list(load_results(out)["settings"]) == ["{}"]
    pd.DataFrame([old]).to_csv(tmp_path / "old.csv", index=False)
    assert list(load_results(tmp_path / "old.csv")["settings"]) == ["{}"]
    # Resuming with the defaults redoes nothing; another setting is a new run.
    df = run(problems[:1], ["test-sampler", "test-sampler:points=3"], registry=registry, out=out, resume=True)
    assert sorted(df["settings"]) == ['{"points": 3}', "{}"]
    assert df.loc[df["settings"] == "{}", "finished_at"].item() == old["finished_at"]


def test_labels_show_the_settings_that_differ():
    df = pd.DataFrame({"analyzer": ["mu-lmi", "mu-lmi", "mu-lmi", "other", "other"],
                       "settings": ['{"angle_boxes": 8, "tol": 0.005}', '{"angle_boxes": 8, "tol": 0.02}', "{}",
                                    '{"a": 1, "b": [1, 2]}', '{"a": 1, "b": [1, 3]}']})
    labels = method_labels(df, {"mu-lmi": {"tol": 0.02, "angle_boxes": 8}})
    # "other" is not installed: its label shows what varies among its rows
    assert list(labels) == ["mu-lmi[tol=0.005]", "mu-lmi", "mu-lmi", "other[b=[1,2]]", "other[b=[1,3]]"]


def test_ranking_separates_settings(problems, registry):
    df = run(problems[:1], ["test-sampler:points=5", "test-sampler"], registry=registry, jobs=1)
    table = ranking(df, defaults={"test-sampler": {"points": 50}})
    assert sorted(table["analyzer"]) == ["test-sampler", "test-sampler[points=5]"]
    assert sorted(table["evaluations"]) == [5, 50]


def test_leaderboard_labels_the_method_with_settings(tmp_path, problems, registry):
    df = run(problems[:1], ["test-sampler:points=5", "test-sampler"], registry=registry, jobs=1)
    md = write_leaderboard(df, tmp_path, defaults={"test-sampler": {"points": 50}})["markdown"].read_text()
    assert "| test-sampler[points=5] |" in md and "| test-sampler |" in md


class Doubles(Analyzer):
    name = "doubles"

    def __init__(self, tol=0.1):
        self.tol = 2 * tol

    def run(self, problem, budget):
        return Result()


class Hidden(Analyzer):
    name = "hidden"

    def __init__(self, tol=0.1):
        self._tol = tol

    def run(self, problem, budget):
        return Result()


class Opaque(Analyzer):
    name = "opaque"

    def __init__(self, rule=len):
        self.rule = rule

    def run(self, problem, budget):
        return Result()


@pytest.mark.parametrize("cls, failing, says", [
    (Doubles, "settings round-trip", "gives {'tol': 0.4}"),
    (Hidden, "get_params() answers", "does not store its setting 'tol'"),
    (Opaque, "settings are JSON-able", "not JSON serializable"),
])
def test_conformance_checks_the_settings(cls, failing, says):
    checks = {c.name: c for c in check_analyzer(cls, problems=[], raise_on_failure=False)}
    assert not checks[failing].passed and says in checks[failing].message


def test_conformance_passes_good_settings():
    checks = {c.name: c for c in check_analyzer(Tuned, problems=[], raise_on_failure=False)}
    assert checks["settings are JSON-able"].passed and checks["settings round-trip"].passed


@pytest.fixture
def test_plugins(monkeypatch):
    monkeypatch.setenv("VVBENCH_PLUGINS", "vvbench_testplugins")


@pytest.mark.parametrize("spec, says", [
    ("test-sampler:points=many", "test-sampler: setting points='many' is not an integer (the default is 50)"),
    ("test-sampler:n=3", "test-sampler: unknown setting 'n'; known settings: points"),
    ("test-sampler:points", "setting 'points' is not key=value"),
    ("nobody:points=3", "unknown analyzer 'nobody'"),
])
def test_cli_bad_setting_is_exit_2_and_runs_nothing(spec, says, tmp_path, capsys, test_plugins):
    out = tmp_path / "c"
    assert main(["run", "req1", "-a", "test-sampler", "-a", spec, "-o", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("vvbench: error: ") and says in err
    assert not out.exists()


def test_cli_runs_an_analyzer_with_settings(tmp_path, capsys, test_plugins):
    out = tmp_path / "c"
    assert main(["run", "req1", "-a", "test-sampler:points=3", "-a", "test-sampler", "-t", "20", "-j", "1",
                 "-o", str(out), "--no-progress"]) == 0
    df = load_results(out)
    assert sorted(zip(df["settings"], df["evaluations"])) == [('{"points": 3}', 3), ('{"points": 50}', 50)]


class _NeedsAParameter(Analyzer):
    """Refuses, in ``check``, a problem without the parameter its setting names."""

    name = "test-needs"

    def __init__(self, parameter="k"):
        self.parameter = parameter

    def check(self, problem):
        if self.parameter not in {p.name for p in problem.parameters}:
            raise ValueError(f"parameter {self.parameter!r} is not one of {problem.id}'s")

    def run(self, problem, budget):
        return Result(evaluations=0)


def test_a_setting_that_does_not_fit_a_problem_stops_the_campaign_at_planning(tmp_path, problems, registry):
    """Analyzer.check runs while the campaign is planned: one line naming the method and the problem,
    no run started, nothing written."""
    assert Analyzer().check(problems[0]) is None  # the default checks nothing
    names = {p.name for p in problems[0].parameters}
    fits = next(iter(names))
    plan(problems[:1], [(_NeedsAParameter, {"parameter": fits})], registry=registry)
    with pytest.raises(CampaignError, match=f"on {problems[0].id}: parameter 'nosuch' is not one of"):
        run(problems[:1], [(_NeedsAParameter, {"parameter": "nosuch"})], registry=registry, out=tmp_path / "c")
    assert not (tmp_path / "c").exists()
