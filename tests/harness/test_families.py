"""A family's members run one by one, rolled up into the family's row (vvbench.harness.families)."""

import json
from pathlib import Path

import pandas as pd
import pytest

import vvbench
from vvbench.harness.families import MEMBER_RUNS, MEMBER_STATUSES, roll_up
from vvbench.harness.scoring import flag_unsound
from vvbench.harness.leaderboard import write_leaderboard
from vvbench.harness.store import frame

FAMILY = "req3/grid72@optimal"
MEMBERS = vvbench.problem(FAMILY).member_ids
RESULTS = Path(__file__).resolve().parents[2] / "results"


#: Per member, bounds whose largest members differ (the lower bound's is member 41, the upper
#: bound's member 13), neither the first nor the last.
LB = [0.12 + 1e-5 * ((7 * i) % 72) for i in range(72)]
UB = [0.125 + 1e-5 * ((11 * i) % 72) for i in range(72)]
LB_MAX, UB_MAX = max(range(72), key=LB.__getitem__), max(range(72), key=UB.__getitem__)


def _rows(lb=LB.__getitem__, ub=UB.__getitem__, status="certified"):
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
    assert 0 < LB_MAX != UB_MAX < n - 1
    assert row[MEMBER_RUNS] == n and row[MEMBER_STATUSES] == f"ok {n}" and row["status"] == "ok"
    # the family's bounds are the largest member's, each of its own member
    assert row["upper_bound"] == UB[UB_MAX] and row["lower_bound"] == LB[LB_MAX]
    assert row["upper_bound_status"] == "certified" and row["lower_bound_verified"]
    assert json.loads(row["witness"])["member"] == MEMBERS[LB_MAX]
    # the columns keep their types
    assert df["upper_bound"].dtype == "float64" and df["lower_bound"].dtype == "float64"
    assert str(df["lower_bound_verified"].dtype) == "boolean"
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
                   upper_bound_status="none", witness=None, wall_s=None)
    rows[LB_MAX].update(witness=None)  # verified, says the row, but with nothing to show for it
    row = _family(roll_up(frame(rows)))
    assert pd.isna(row["upper_bound"]) and row["upper_bound_status"] == "none"
    assert row["lower_bound"] == max(v for i, v in enumerate(LB) if i not in (1, LB_MAX))
    assert f"member {MEMBERS[1]}: timeout" in row["message"]
    assert row[MEMBER_STATUSES] == f"ok {len(MEMBERS) - 1}, timeout 1" and row["status"] == "ok"
    assert pd.isna(row["wall_s"])  # a member's time unknown: the total is


def test_a_family_whose_members_all_failed_is_not_ok():
    rows = [dict(r, status="timeout", lower_bound=None, lower_bound_verified=None, upper_bound=None,
                 upper_bound_status="none") for r in _rows()[:-1]]
    row = _family(roll_up(frame(rows)))
    assert row["status"] == "timeout" and pd.isna(row["lower_bound"]) and pd.isna(row["upper_bound"])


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
    assert f"## {FAMILY}" in md and f"ok 1 (of {len(MEMBERS)} member runs: ok {len(MEMBERS)})" in md
    assert f"## {MEMBERS[0]}" not in md


def test_a_member_bound_below_another_analyzer_s_lower_bound_of_that_member_is_unsound():
    """Judged on the member's own row, before the roll-up: the family's row meets only its own
    members' lower bounds."""
    from vvbench.harness.scoring import ranking

    rows = _rows()[:-1]
    witness = rows[5]["witness"]
    rows.append({"problem": MEMBERS[5], "analyzer": "wcsearch", "settings": "{}", "repetition": 0, "seed": 0,
                 "status": "ok", "lower_bound": 0.2, "lower_bound_verified": True, "lower_bound_value": 0.2,
                 "witness": witness, "upper_bound_status": "none", "wall_s": 1.0, "cpu_s": 1.0, "evaluations": 1})
    df = roll_up(flag_unsound(frame(rows)))
    assert _family(df)["upper_bound_status"] == "unsound"
    table = ranking(df)
    assert table.loc[table["problem"] == FAMILY, "upper_bound"].isna().all()


def test_a_run_met_twice_counts_once_and_two_repetitions_are_two_rows():
    rows = _rows()[:-1]
    again = [dict(r, finished_at="2026-12-02T00:00:00+00:00", upper_bound=r["upper_bound"] * 1.1) for r in rows[:3]]
    rep = [dict(r, repetition=1) for r in rows]
    df = roll_up(frame(rows + again + rep))
    fam = df[df["problem"] == FAMILY].sort_values("repetition")
    assert list(fam["repetition"]) == [0, 1] and len(df) == 2
    first = fam.iloc[0]
    assert "3 member rows of a run met twice: the later of each kept" in first["message"]
    assert json.loads(first["members"])[MEMBERS[0]]["upper_bound"] == pytest.approx(UB[0] * 1.1)
    assert first[MEMBER_RUNS] == len(MEMBERS) and first["wall_s"] == 2.0 * len(MEMBERS)


def test_a_family_run_beside_its_members_runs_is_ranked_with_them():
    from vvbench.harness.scoring import ranking

    rows = _rows()[:-1]
    rows.append(dict(rows[0], problem=FAMILY, lower_bound=0.1, upper_bound=0.2, witness=None,
                     lower_bound_verified=False))
    table = ranking(roll_up(frame(rows)))
    line = table[table["problem"] == FAMILY].iloc[0]
    assert line["statuses"] == f"ok 2 (of {len(MEMBERS)} member runs: ok {len(MEMBERS)})"
    assert line["upper_bound"] == UB[UB_MAX]


def test_the_committed_grid_campaign_rolls_up_to_its_largest_member():
    """results/h2-dissipation-grid72: every member of req3/grid72@optimal run on its own; the family's
    bound is the largest member's, read from the rows independently of the roll-up."""
    df = pd.read_parquet(RESULTS / "h2-dissipation-grid72" / "results.parquet")
    assert set(df["problem"]) == set(MEMBERS)
    row = _family(roll_up(df))
    assert row["upper_bound"] == df["upper_bound"].max() and row["upper_bound_status"] == "certified"
    assert row["lower_bound"] == df["lower_bound"].max() and row["lower_bound_verified"]
    assert row[MEMBER_RUNS] == 72 and row["wall_s"] == pytest.approx(df["wall_s"].sum())
