"""A family's members run one by one, shown as the family.

A grid family (``req3/grid72``: theta fixed at each of 72 values) can be run
as one problem, its time shared by the members, or member by member, each
with a time of its own (the only way some analyzers reach every member:
``vvbench run req3/theta=-175deg ... req3/theta=180deg``).  The second kind
of campaign holds one row per member; :func:`roll_up` turns the rows of
every complete set of members into the one row a run of the family would
have made, so a leaderboard ranks the family, draws its bounds against the
swept parameter and compares them with the family's runs.

The rules are a family run's (:func:`vvbench.harness.verification.verify`):
the lower bound is the best verified member's, with its witness naming the
member; the upper bound is the largest member's, and exists only where every
member has one; a refuted member refutes the row.  The certificates stay in
the members' rows, each checked when its run ended: the family's bound counts
as certified only where every member's was, and a rejected member's
certificate rejects it.  Times, evaluations and budgets add up.
"""

from __future__ import annotations

import json
import math

import pandas as pd

from vvbench.harness import certificates
from vvbench.harness.verification import Verdict, best_member_lower_bound, family_upper_bound

#: Column of a rolled-up row: how many member runs it stands for (missing on the other rows).
MEMBER_RUNS = "member_runs"
#: The checkers' verdicts, the one that outweighs the others first.
_VERDICTS = ("rejected", "error", "timeout", "partial", "accepted")
_PROVENANCE = ("host", "plugin", "plugin_version", "vvbench_version", "python", "numpy", "machine", "git_commit")


def _families(problem_ids, family_ids=None) -> dict[str, tuple[str, ...]]:
    """``{family id: member ids}`` of the families some of whose members are among ``problem_ids``."""
    import vvbench

    if family_ids is None:
        family_ids = [pid for pid in vvbench.problem_ids() if vvbench.problem(pid).is_family]
    ids = set(problem_ids)
    out = {}
    for fid in family_ids:
        members = vvbench.problem(fid).member_ids
        if ids.intersection(members):
            out[fid] = tuple(members)
    return out


def _upper_bound_status(statuses) -> str:
    statuses = set(statuses)
    for worst in (certificates.REJECTED, certificates.UNSOUND):
        if worst in statuses:
            return worst
    if statuses == {certificates.CERTIFIED}:
        return certificates.CERTIFIED
    if statuses <= {certificates.CERTIFIED, certificates.PARTIAL}:
        return certificates.PARTIAL
    return certificates.CLAIMED


def _weight(verdict) -> int:
    """Where ``verdict`` stands in :data:`_VERDICTS` (0 outweighs the others); one it does not list
    outweighs them all."""
    return _VERDICTS.index(verdict) if verdict in _VERDICTS else -1


def _checks(rows) -> tuple[str | None, str | None]:
    """The members' ``checks`` and ``check_s`` summed per checker, each checker's verdict the worst
    of its members'."""
    checks, seconds = {}, {}
    for text in rows["checks"].dropna():
        for name, c in json.loads(text).items():
            agg = checks.setdefault(name, {"verdict": "accepted"})
            for key, value in c.items():
                if key == "verdict":
                    if _weight(value) < _weight(agg["verdict"]):
                        agg["verdict"] = value
                elif isinstance(value, (int, float)):
                    agg[key] = agg.get(key, 0) + value
    for text in rows["check_s"].dropna():
        for name, s in json.loads(text).items():
            seconds[name] = round(seconds.get(name, 0.0) + float(s), 3)
    return (json.dumps(checks, sort_keys=True) if checks else None,
            json.dumps(seconds, sort_keys=True) if seconds else None)


def _joined(values) -> str | None:
    vals = sorted({str(v) for v in values if not pd.isna(v)})
    return ", ".join(vals) if vals else None


def _family_row(fid: str, members: tuple[str, ...], rows: pd.DataFrame) -> dict:
    """The row of family ``fid`` from ``rows``, one per member (in any order)."""
    import vvbench

    by_id = {r["problem"]: r for _, r in rows.iterrows()}
    verdict = Verdict()
    statuses, notes = [], []
    for key in members:
        r = by_id[key]
        ok = r["status"] == "ok"
        if not ok:
            notes.append(f"member {key}: {r['status']}")
        verdict.refuted |= r["status"] == "refuted"
        verified = bool(ok and not pd.isna(r["lower_bound_verified"]) and r["lower_bound_verified"])
        has_ub = ok and not pd.isna(r["upper_bound"]) and r["upper_bound_status"] != certificates.NONE
        verdict.members[key] = {
            "fixed": dict(getattr(vvbench.problem(key), "fixed", {}) or {}),
            "lower_bound": None if pd.isna(r["lower_bound"]) else float(r["lower_bound"]),
            "lower_bound_verified": verified,
            "lower_bound_value": None if pd.isna(r["lower_bound_value"]) else float(r["lower_bound_value"]),
            "witness": json.loads(r["witness"]) if isinstance(r["witness"], str) and r["witness"] else None,
            "upper_bound": float(r["upper_bound"]) if has_ub else None,
        }
        if has_ub:
            statuses.append(r["upper_bound_status"])
    best_member_lower_bound(verdict)
    ub = family_upper_bound(verdict.members, members)
    first = by_id[members[0]]
    checks, check_s = _checks(rows)
    certified = sum(s == certificates.CERTIFIED for s in statuses)
    summary = (f"the family's {len(members)} members, each run on its own and shown as the family "
               f"(times and evaluations summed): {certified} of them certified")
    row = {
        "problem": fid, "analyzer": first["analyzer"], "settings": first["settings"],
        "repetition": int(first["repetition"]), "seed": int(first["seed"]),
        "status": "refuted" if verdict.refuted else "ok",
        "message": "\n".join([summary] + notes),
        "lower_bound": verdict.lower_bound,
        "lower_bound_verified": None if verdict.lower_bound is None
        else bool(verdict.lower_bound_verified) and not verdict.refuted,
        "lower_bound_value": verdict.lower_bound_value,
        "witness": None if verdict.witness is None else json.dumps(verdict.witness),
        "upper_bound": ub,
        "upper_bound_status": certificates.NONE if ub is None else _upper_bound_status(statuses),
        "checks": checks, "check_s": check_s, "certificate": None,
        "probability_lower": None, "probability_upper": None, "probability_confidence": None,
        "members": json.dumps(verdict.members),
        "evaluations": int(rows["evaluations"].fillna(0).sum()),
        "wall_s": float(rows["wall_s"].sum()), "cpu_s": float(rows["cpu_s"].sum()),
        "time_limit_s": float(rows["time_limit_s"].sum()),
        "max_evaluations": float(rows["max_evaluations"].sum()) if rows["max_evaluations"].notna().all()
        else math.nan,
        "finished_at": rows["finished_at"].max(),
        MEMBER_RUNS: len(members),
    }
    row.update({c: _joined(rows[c]) for c in _PROVENANCE if c in rows})
    return row


def roll_up(df: pd.DataFrame, family_ids=None) -> pd.DataFrame:
    """``df`` with the rows of every complete set of a family's members replaced by the family's row.

    Parameters
    ----------
    df : pandas.DataFrame
        Result rows.
    family_ids : iterable of str, optional
        The families to look for (default: every family of the catalog, :func:`vvbench.problem_ids`).

    Returns
    -------
    pandas.DataFrame
        The rows not rolled up, then one row per family x analyzer x settings x repetition whose
        every member has a row (with no probability: a family's probability is not its members'),
        with the column :data:`MEMBER_RUNS` (the number of member rows it replaces; missing on the
        other rows).  A set of members with one missing stays as it is.
    """
    if df.empty:
        return df
    families = _families(df["problem"].unique(), family_ids)
    if not families:
        return df
    used, rows = set(), []
    for fid, members in families.items():
        mine = df[df["problem"].isin(members)]
        for _, g in mine.groupby(["analyzer", "settings", "repetition"], sort=True):
            if g["problem"].nunique() != len(members) or len(g) != len(members):
                continue
            if g["probability_lower"].notna().any():
                continue
            rows.append(_family_row(fid, members, g))
            used.update(g.index)
    if not rows:
        return df
    rest = df.drop(index=list(used))
    return pd.concat([rest, pd.DataFrame(rows)], ignore_index=True)
