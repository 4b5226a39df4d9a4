"""A family's members run one by one, rolled up into the family's row (vvbench.harness.families)."""

import json
from pathlib import Path

import pandas as pd
import pytest

import vvbench
from vvbench.harness.families import MEMBER_RUNS, roll_up
from vvbench.harness.leaderboard import write_leaderboard
from vvbench.harness.store import frame

FAMILY = "req3/grid72@optimal"
MEMBERS = vvbench.problem(FAMILY).member_ids
RESULTS = Path(__file__).resolve().parents[2] / "results"


def _rows(lb=lambda i: 0.12 + 1e-4 * i, ub=lambda i: 0.125 + 1e-4 * i, status="certified"):
    """One certified row per member of FAMILY (its witness the member's nominal point), and a row
    of another problem."""
    rows = []
    for i, pid in enumerate(MEMBERS):
        rows.append({"problem": pid, "analyzer": "h2-bound", "settings": "{}", "repetition": 0, "seed": i,
                     "status": "ok", "message": "", "lower_bound": lb(i), "lower_bound_verified": True,
                     "lower_bound_value": lb(i),
                     "witness": json.dumps({"parameters": {"theta": float(vvbench.problem(pid).fixed["theta"])}}),
                     "upper_bound": ub(i), "upper_bound_status": status,
                     "checks": json.dumps({"dgcheck": {"accepted": 1, "partial": 0, "rejected": 0,
                                                       "verdict": "accepted"}}),
                     "check_s": json.dumps({"dgcheck": 0.5}), "evaluations": 10, "wall_s": 2.0, "cpu_s": 3.0,
                     "time_limit_s": 300.0, "finished_at": f"2026-12-01T00:{i:02d}:00+00:00",
                     "git_commit": "abc"})
    rows.append({"problem": "req3@optimal", "analyzer": "wcsearch", "settings": "{}", "repetition": 0, "seed": 0,
                 "status": "ok", "lower_bound": 0.1, "lower_bound_verified": True, "upper_bound_status": "none",
                 "wall_s": 1.0, "cpu_s": 1.0, "evaluations": 5})
    return rows


def _family(df):
    got = df[df["problem"] == FAMILY]
    assert len(got) == 1, got
    return got.iloc[0]


def test_every_member_s_row_becomes_the_family_s_row():
    df = roll_up(frame(_rows()))
    assert set(df["problem"]) == {FAMILY, "req3@optimal"}
    row = _family(df)
    n = len(MEMBERS)
    assert row[MEMBER_RUNS] == n and row["status"] == "ok"
    # the family's bounds are the largest member's (the rows were made with the last largest)
    assert row["upper_bound"] == pytest.approx(0.125 + 1e-4 * (n - 1), rel=0, abs=1e-15)
    assert row["lower_bound"] == pytest.approx(0.12 + 1e-4 * (n - 1), rel=0, abs=1e-15)
    assert row["upper_bound_status"] == "certified" and row["lower_bound_verified"]
    assert json.loads(row["witness"])["member"] == MEMBERS[-1]
    assert row["wall_s"] == 2.0 * n and row["cpu_s"] == 3.0 * n and row["evaluations"] == 10 * n
    assert row["time_limit_s"] == 300.0 * n
    assert json.loads(row["checks"]) == {"dgcheck": {"accepted": n, "partial": 0, "rejected": 0,
                                                     "verdict": "accepted"}}
    assert json.loads(row["check_s"])["dgcheck"] == pytest.approx(0.5 * n)
    members = json.loads(row["members"])
    assert list(members) == list(MEMBERS)
    assert members[MEMBERS[0]]["fixed"] == dict(vvbench.problem(MEMBERS[0]).fixed)
    assert row["finished_at"] == max(r["finished_at"] for r in _rows()[:n])
    # the other problem's row is untouched and says nothing of members
    other = df[df["problem"] == "req3@optimal"].iloc[0]
    assert pd.isna(other[MEMBER_RUNS]) and other["lower_bound"] == 0.1


def test_a_set_with_a_member_missing_stays_as_it_is():
    rows = _rows()
    del rows[3]
    df = roll_up(frame(rows))
    assert FAMILY not in set(df["problem"]) and len(df) == len(rows)


@pytest.mark.parametrize("weakest, expected", [("claimed", "claimed"), ("checked-partially", "checked-partially"),
                                               ("rejected", "rejected")])
def test_the_family_s_bound_is_as_checked_as_its_least_checked_member(weakest, expected):
    rows = _rows()
    rows[5]["upper_bound_status"] = weakest
    rows[5]["checks"] = json.dumps({"dgcheck": {"accepted": 0, "partial": int(weakest == "checked-partially"),
                                                "rejected": int(weakest == "rejected"),
                                                "verdict": {"claimed": "timeout", "checked-partially": "partial",
                                                            "rejected": "rejected"}[weakest]}})
    row = _family(roll_up(frame(rows)))
    assert row["upper_bound_status"] == expected
    checks = json.loads(row["checks"])["dgcheck"]
    assert checks["verdict"] == {"claimed": "timeout", "checked-partially": "partial", "rejected": "rejected"}[weakest]


def test_a_member_without_a_bound_leaves_the_family_without_one_but_with_its_lower_bound():
    rows = _rows()
    rows[0].update(upper_bound=None, upper_bound_status="none")
    rows[1].update(status="timeout", lower_bound=None, lower_bound_verified=None, upper_bound=None,
                   upper_bound_status="none", witness=None)
    row = _family(roll_up(frame(rows)))
    assert pd.isna(row["upper_bound"]) and row["upper_bound_status"] == "none"
    assert row["lower_bound"] == pytest.approx(0.12 + 1e-4 * (len(MEMBERS) - 1))
    assert f"member {MEMBERS[1]}: timeout" in row["message"]


def test_a_refuted_member_refutes_the_family():
    rows = _rows()
    rows[7].update(status="refuted", lower_bound_verified=False)
    row = _family(roll_up(frame(rows)))
    assert row["status"] == "refuted" and not row["lower_bound_verified"]


def test_two_settings_are_two_families_and_probabilities_are_not_rolled_up():
    rows = _rows()[:-1]
    other = [dict(r, settings='{"tol": 0.1}') for r in rows]
    prob = [dict(r, analyzer="montecarlo", probability_lower=0.0, probability_upper=0.1,
                 probability_confidence=0.95) for r in rows]
    df = roll_up(frame(rows + other + prob))
    fam = df[df["problem"] == FAMILY]
    assert sorted(fam["settings"]) == ['{"tol": 0.1}', "{}"]
    assert (df["analyzer"] == "montecarlo").sum() == len(MEMBERS)


def test_the_leaderboard_ranks_the_family_and_counts_every_run(tmp_path):
    rows = _rows()
    md = write_leaderboard(frame(rows), tmp_path)["markdown"].read_text()
    assert md.startswith("# vvbench leaderboard") and f"{len(rows)} runs;" in md
    assert f"## {FAMILY}" in md and f"(of {len(MEMBERS)} member runs)" in md
    assert f"## {MEMBERS[0]}" not in md


def test_the_committed_grid_campaign_rolls_up_to_its_largest_member():
    """results/h2-dissipation-grid72: every member of req3/grid72@optimal run on its own; the family's
    bound is the largest member's, read from the rows independently of the roll-up."""
    df = pd.read_parquet(RESULTS / "h2-dissipation-grid72" / "results.parquet")
    assert set(df["problem"]) == set(MEMBERS)
    row = _family(roll_up(df))
    assert row["upper_bound"] == df["upper_bound"].max() and row["upper_bound_status"] == "certified"
    assert row["lower_bound"] == df["lower_bound"].max() and row["lower_bound_verified"]
    assert row[MEMBER_RUNS] == 72 and row["wall_s"] == pytest.approx(df["wall_s"].sum())
