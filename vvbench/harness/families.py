"""A family's members run one by one, shown as the family.

A grid family (``req3/grid72``: theta fixed at each of 72 values) can be run
as one problem, its time shared by the members, or member by member, each
with a time of its own (the only way some analyzers reach every member:
``vvbench run req3/theta=-175deg ... req3/theta=180deg``).  The second kind
of campaign holds one row per member; :func:`roll_up` turns the rows of
every complete set of members into the one row a run of the family would
have made, so a leaderboard ranks the family, draws its bounds against the
swept parameter and compares them with the family's runs.  Roll up scored rows: a member's
upper bound is judged (:func:`vvbench.harness.scoring.flag_unsound`) against every lower bound known
of that member, which only its own row can meet.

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

#: Columns of a rolled-up row: how many member runs it stands for, and their statuses counted
#: (``"ok 70, timeout 2"``); missing on the other rows.
MEMBER_RUNS = "member_runs"
MEMBER_STATUSES = "member_statuses"
#: The checkers' verdicts, the one that outweighs the others first.
_VERDICTS = ("rejected", "error", "timeout", "partial", "accepted")
_PROVENANCE = ("host", "plugin", "plugin_version", "vvbench_version", "python", "numpy", "machine", "git_commit")


def _families(problem_ids, family_ids=None) -> dict[str, tuple[str, ...]]:
    """``{family id: member ids}`` of the families some of whose members are among ``problem_ids``."""
    import vvbench

    ids = set(problem_ids)
    out = {}
    for fid in vvbench.problem_ids() if family_ids is None else family_ids:
        members = vvbench.problem(fid).member_ids  # () for a problem that is not a family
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


def _value(x):
    """``x``, or ``None`` for a missing value (``None``, ``NaN``, ``pd.NA``)."""
    if x is None or x is pd.NA:
        return None
    if isinstance(x, float) and math.isnan(x):
        return None
    return x


def _total(col: pd.Series) -> float:
    """The sum, missing where one of the members' values is."""
    return math.nan if col.isna().any() else float(col.sum())


def _joined(values) -> str | None:
    vals = sorted({str(v) for v in values if not pd.isna(v)})
    return ", ".join(vals) if vals else None


def _family_row(fid: str, members: tuple[str, ...], rows: pd.DataFrame, note: str = "") -> dict:
    """The row of family ``fid`` from ``rows``, one per member (in any order)."""
    import vvbench

    by_id = {r["problem"]: r for _, r in rows.iterrows()}
    verdict = Verdict()
    statuses, notes, counts = [], [], {}
    for key in members:
        r = by_id[key]
        status = _value(r["status"]) or "error"
        counts[status] = counts.get(status, 0) + 1
        ok = status == "ok"
        if not ok:
            notes.append(f"member {key}: {status}")
        verdict.refuted |= status == "refuted"
        lb, witness = _value(r["lower_bound"]), _value(r["witness"])
        verified = bool(ok and _value(r["lower_bound_verified"]) and lb is not None and witness)
        ub_status = _value(r["upper_bound_status"]) or certificates.NONE
        has_ub = ok and _value(r["upper_bound"]) is not None and ub_status != certificates.NONE
        verdict.members[key] = {
            "fixed": dict(getattr(vvbench.problem(key), "fixed", {}) or {}),
            "lower_bound": None if lb is None else float(lb),
            "lower_bound_verified": verified,
            "lower_bound_value": None if _value(r["lower_bound_value"]) is None else float(r["lower_bound_value"]),
            "witness": json.loads(witness) if verified else None,
            "upper_bound": float(r["upper_bound"]) if has_ub else None,
        }
        if has_ub:
            statuses.append(ub_status)
    best_member_lower_bound(verdict)
    ub = family_upper_bound(verdict.members, members)
    first = by_id[members[0]]
    checks, check_s = _checks(rows)
    certified = sum(s == certificates.CERTIFIED for s in statuses)
    summary = (f"the family's {len(members)} members, each run on its own and shown as the family "
               f"(times and evaluations summed): {certified} of them certified")
    if verdict.refuted:
        status = "refuted"
    elif counts.get("ok"):
        status = "ok"  # a member that failed leaves the family without an upper bound, not without the others'
    else:
        status = "error" if counts.get("error") else max(counts, key=counts.get)
    row = {
        "problem": fid, "analyzer": first["analyzer"], "settings": first["settings"],
        "repetition": int(first["repetition"]), "seed": int(first["seed"]),
        "status": status,
        "message": "\n".join([summary] + ([note] if note else []) + notes),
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
        "wall_s": _total(rows["wall_s"]), "cpu_s": _total(rows["cpu_s"]),
        "time_limit_s": _total(rows["time_limit_s"]), "max_evaluations": _total(rows["max_evaluations"]),
        "finished_at": rows["finished_at"].max(),
    }
    row.update({c: _joined(rows[c]) for c in _PROVENANCE if c in rows})
    row[MEMBER_STATUSES] = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    return row


def roll_up(df: pd.DataFrame, family_ids=None) -> pd.DataFrame:
    """``df`` with the rows of every complete set of a family's members replaced by the family's row.

    Parameters
    ----------
    df : pandas.DataFrame
        Result rows, already scored (:func:`vvbench.harness.scoring.flag_unsound`: a member's bound
        is judged against the lower bounds known of that member, which the family's row no longer
        shows).
    family_ids : iterable of str, optional
        The families to look for (default: every family of the catalog, :func:`vvbench.problem_ids`).

    Returns
    -------
    pandas.DataFrame
        The rows not rolled up, then one row per family x analyzer x settings x repetition whose
        every member has a row (with no probability: a family's probability is not its members'),
        with the columns :data:`MEMBER_RUNS` and :data:`MEMBER_STATUSES` (missing on the other
        rows).  Where a member has two rows of one run (two campaigns read together), the later
        one counts, and the message says so.  A set with a member missing stays as it is.
    """
    from vvbench.harness.store import frame

    if df.empty:
        return df
    families = _families(df["problem"].unique(), family_ids)
    if not families:
        return df
    used, rows, counts = set(), [], []
    for fid, members in families.items():
        mine = df[df["problem"].isin(members)]
        for _, g in mine.groupby(["analyzer", "settings", "repetition"], sort=True):
            if g["problem"].nunique() != len(members) or g["probability_lower"].notna().any():
                continue
            latest = g.sort_values("finished_at", na_position="first").groupby("problem").tail(1)
            extra = len(g) - len(latest)
            note = f"{extra} member rows of a run met twice: the later of each kept" if extra else ""
            row = _family_row(fid, members, latest, note)
            counts.append((len(members), row.pop(MEMBER_STATUSES)))
            rows.append(row)
            used.update(g.index)
    if not rows:
        return df
    new = frame(rows).assign(**{MEMBER_RUNS: [n for n, _ in counts], MEMBER_STATUSES: [t for _, t in counts]})
    return pd.concat([df.drop(index=list(used)), new], ignore_index=True)
