"""Scoring: soundness of upper bounds, and the ranking of analyzers per problem.

Works on the tidy rows alone (plus the best known worst cases of the
baselines), so a stored campaign can be re-scored when a better worst case
becomes known.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd

from vvbench.harness import certificates
from vvbench.harness.families import MEMBER_RUNS, MEMBER_STATUSES
from vvbench.harness.verification import REL_TOL


def _verified(df: pd.DataFrame) -> pd.DataFrame:
    return df[(df["status"] == "ok") & (df["lower_bound_verified"].fillna(False).astype(bool))]


def best_lower_bounds(df: pd.DataFrame, best_known: dict | None = None) -> dict[str, float]:
    """Best verified lower bound per problem: the campaign's rows and the baselines."""
    best = {pid: float(entry["value"]) for pid, entry in (best_known or {}).items()}
    for pid, value in _verified(df).groupby("problem")["lower_bound"].max().items():
        best[pid] = max(best.get(pid, -math.inf), float(value))
    return best


def best_member_lower_bounds(df: pd.DataFrame) -> dict[tuple[str, str], float]:
    """Best verified lower bound per (family, member) over the campaign's rows."""
    best = {}
    for _, row in _verified(df).iterrows():
        for key, member in _members(row).items():
            if member.get("lower_bound_verified"):
                k = (row["problem"], key)
                best[k] = max(best.get(k, -math.inf), member["lower_bound"])
    return best


def flag_unsound(df: pd.DataFrame, best_known: dict | None = None) -> pd.DataFrame:
    """Mark ``unsound`` every upper bound below a verified lower bound known.

    An upper bound (of the problem, or of one of its members) below the best
    verified lower bound of the baselines and the campaign, by more than
    the verification tolerance, cannot be right: its row keeps its other
    claims but its upper bound scores nothing.

    Returns
    -------
    pandas.DataFrame
        A copy of ``df`` with ``upper_bound_status`` and ``message`` updated.
    """
    df = df.copy()
    best = best_lower_bounds(df, best_known)
    best_member = best_member_lower_bounds(df)
    for i, row in df.iterrows():
        if row["status"] != "ok" or row["upper_bound_status"] == certificates.NONE:
            continue
        why = None
        lb = best.get(row["problem"])
        ub = row["upper_bound"]
        if lb is not None and not pd.isna(ub) and ub < lb * (1 - REL_TOL):
            why = f"upper bound {ub:.9g} below the best verified lower bound {lb:.9g}"
        for key, member in _members(row).items():
            mlb = best_member.get((row["problem"], key))
            if why is None and member.get("upper_bound") is not None and mlb is not None \
                    and member["upper_bound"] < mlb * (1 - REL_TOL):
                why = f"member {key}: upper bound {member['upper_bound']:.9g} below the best " \
                      f"verified lower bound {mlb:.9g}"
        if why:
            df.at[i, "upper_bound_status"] = certificates.UNSOUND
            msg = row["message"]
            df.at[i, "message"] = why if pd.isna(msg) or not msg else f"{msg}\n{why}"
    return df


def _members(row) -> dict:
    text = row["members"]
    return {} if pd.isna(text) or not text else json.loads(text)


def sound_upper_bound(df: pd.DataFrame) -> pd.Series:
    """Upper bounds that count: from ``ok`` rows whose certificates were checked and held.

    A bound that no checker verified (``claimed``, ``checked-partially``)
    is not among them: see :func:`claimed_upper_bound`.
    """
    counts = (df["status"] == "ok") & (df["upper_bound_status"] == certificates.CERTIFIED)
    return df["upper_bound"].where(counts)


def claimed_upper_bound(df: pd.DataFrame) -> pd.Series:
    """Upper bounds of ``ok`` rows that nobody proved nor refuted (``claimed``, ``checked-partially``)."""
    claimed = (df["status"] == "ok") & df["upper_bound_status"].isin([certificates.CLAIMED, certificates.PARTIAL])
    return df["upper_bound"].where(claimed)


def unchecked_reason(row) -> str:
    """Why the upper bound of ``row`` is not certified, in a few words.

    From the row's ``checks`` (each checker's verdict); rows stored before
    that column existed are read from the message the harness wrote.
    """
    status = row["upper_bound_status"]
    cert = row.get("certificate")
    checks = row.get("checks")
    if isinstance(checks, str) and checks:
        verdicts = {name: c.get("verdict") for name, c in json.loads(checks).items()}
        for what, why in (("timeout", "checker timed out"), ("error", "checker failed"),
                          ("partial", "checked partially")):
            names = [n for n, v in verdicts.items() if v == what]
            if names:
                return f"{why}: {', '.join(sorted(names))}"
    if status == certificates.PARTIAL:
        return "checked partially"
    if not isinstance(cert, str) or not cert:
        return "no certificate"
    message = row["message"] if isinstance(row["message"], str) else ""
    if "certificate check timeout" in message:
        return "checker timed out"
    if "certificate check" in message:
        return "checker failed"
    return "no checker for its kind"


def method_labels(df: pd.DataFrame, defaults: dict | None = None) -> pd.Series:
    """The method of each row: its analyzer's name, with the settings that differ from the defaults.

    ``mu-lmi`` with its defaults, ``mu-lmi[tol=0.005]`` with ``tol`` changed.

    Parameters
    ----------
    df : pandas.DataFrame
        Result rows (a missing or empty ``settings`` means the defaults).
    defaults : dict, optional
        ``{analyzer name: get_params() of its default instance}``.  For an
        analyzer not in it, the label shows the settings whose values vary
        among that analyzer's rows.

    Returns
    -------
    pandas.Series
        One label per row, on ``df``'s index.
    """
    def parse(text):
        return json.loads(text) if isinstance(text, str) and text else {}

    def canon(v):  # tuples and lists alike, as stored
        return json.dumps(v, sort_keys=True)

    settings = [parse(t) for t in (df["settings"] if "settings" in df else [None] * len(df))]
    names = list(df["analyzer"])
    shown = {}
    for name in set(names):
        ref = (defaults or {}).get(name)
        if ref is not None:
            shown[name] = {k: canon(v) for k, v in ref.items()}
            continue
        values = {}
        for n, s in zip(names, settings):
            if n == name:
                for k, v in s.items():
                    values.setdefault(k, set()).add(canon(v))
        shown[name] = {k for k, vs in values.items() if len(vs) > 1}
    labels = []
    for name, s in zip(names, settings):
        ref = shown[name]
        if isinstance(ref, dict):  # the installed defaults: what differs, or is no longer a setting
            diff = {k: v for k, v in s.items() if ref.get(k) != canon(v)}
        else:
            diff = {k: v for k, v in s.items() if k in ref}
        labels.append(name if not diff else name + "[" + ",".join(
            f"{k}={v if isinstance(v, str) else json.dumps(v, separators=(',', ':'))}" for k, v in sorted(diff.items())) + "]")
    return pd.Series(labels, index=df.index, dtype="object")


def ranking(df: pd.DataFrame, best_known: dict | None = None, defaults: dict | None = None) -> pd.DataFrame:
    """One line per problem x method (analyzer and settings): what its runs achieved, ranked per problem.

    ``analyzer`` is the method's label (:func:`method_labels` with
    ``defaults``).  Columns: ``runs``, ``ok`` (runs with status ok), ``statuses``,
    ``lower_bound`` (best verified), ``gap`` (relative distance of that lower
    bound to the best known worst case: 0 is the best known),
    ``upper_bound`` (best certified), ``tightness`` (upper bound over the best
    verified lower bound known: 1 is exact), ``claimed_upper_bound`` (best
    bound that no checker verified: not ranked) and ``claimed_why`` (why not), ``wall_s`` and ``cpu_s``
    (medians), ``evaluations`` (median), ``rank``.
    """
    df = flag_unsound(df, best_known)
    best = best_lower_bounds(df, best_known)
    df = df.assign(
        analyzer=method_labels(df, defaults),
        _lb=df["lower_bound"].where((df["status"] == "ok") & df["lower_bound_verified"].fillna(False).astype(bool)),
        _ub=sound_upper_bound(df),
        _claimed=claimed_upper_bound(df),
    )
    lines = []
    for (pid, name), g in df.groupby(["problem", "analyzer"], sort=True):
        # a family's row rolled up from its members' runs (vvbench.harness.families) says so
        rolled = int(g[MEMBER_RUNS].fillna(0).sum()) if MEMBER_RUNS in g else 0
        members_text = f" (of {rolled} member runs: {'; '.join(g[MEMBER_STATUSES].dropna())})" if rolled else ""
        lb = g["_lb"].max()
        ub = g["_ub"].min()
        claimed = g["_claimed"].min()
        why = ", ".join(sorted({unchecked_reason(r) for _, r in g[g["_claimed"].notna()].iterrows()}))
        ref = best.get(pid)
        lines.append({
            "problem": pid,
            "analyzer": name,
            "runs": len(g),
            "ok": int((g["status"] == "ok").sum()),
            "statuses": ", ".join(f"{k} {v}" for k, v in g["status"].value_counts().sort_index().items())
            + members_text,
            "lower_bound": lb,
            "gap": (ref - lb) / abs(ref) if ref and not pd.isna(lb) else np.nan,
            "upper_bound": ub,
            "tightness": ub / ref if ref and not pd.isna(ub) else np.nan,
            "claimed_upper_bound": claimed,
            "claimed_why": why,
            "best_known": ref if ref is not None else np.nan,
            "wall_s": g["wall_s"].median(),
            "cpu_s": g["cpu_s"].median(),
            "evaluations": g["evaluations"].median(),
        })
    table = pd.DataFrame(lines, columns=["problem", "analyzer", "runs", "ok", "statuses", "lower_bound",
                                         "gap", "upper_bound", "tightness", "claimed_upper_bound",
                                         "claimed_why", "best_known", "wall_s",
                                         "cpu_s", "evaluations"])
    # Best first: the smallest gap, then the tightest upper bound, then the fastest.
    table = table.sort_values(["problem", "gap", "tightness", "wall_s"], na_position="last")
    table["rank"] = table.groupby("problem").cumcount() + 1
    return table.reset_index(drop=True)


def distribution_of(settings) -> str:
    """The distribution a probability row refers to, from its ``settings`` (JSON or dict).

    An analyzer states it with a ``distribution`` setting (``montecarlo``:
    ``"uniform"`` or ``"normal"``) or with ``marginals`` (``prob-mu`` and
    ``montecarlo``: one per parameter, none meaning uniform; they take
    precedence); a row with neither refers to the
    benchmark's default, uniform on every range (docs/benchmark.md).
    """
    try:
        params = json.loads(settings) if isinstance(settings, str) else dict(settings or {})
    except (TypeError, ValueError):
        params = {}
    marginals = params.get("marginals")
    if marginals:  # before "distribution": montecarlo has both, its default distribution uniform
        return "marginals " + json.dumps(marginals, sort_keys=True)
    if params.get("distribution"):
        name = str(params["distribution"])
        return "truncated normal" if name == "normal" else name
    return "uniform"


def probability_table(df: pd.DataFrame) -> pd.DataFrame:
    """The probability-of-violation claims of ``ok`` runs, each checked against the others.

    A guaranteed interval (``probability_confidence`` missing: a branch and
    bound such as ``prob-mu``) must intersect every confidence interval of
    a sampling run on the same problem (``montecarlo``'s Clopper-Pearson
    interval), and two guaranteed intervals must intersect each other:
    otherwise at least one of the two is wrong, or the sample is one of the
    ``1 - confidence`` that miss.  Such a row is flagged in ``agreement``
    (two confidence intervals may miss each other by chance: not flagged).

    Only intervals of the same distribution (:func:`distribution_of`) are
    compared: a truncated-normal Monte Carlo interval and a uniform
    guaranteed one bound different probabilities.

    Columns: ``problem``, ``analyzer``, ``distribution``, ``repetition``, ``lower``, ``upper``,
    ``width``, ``kind`` ("guaranteed" or "95 % CI"), ``checked`` (what the
    certificate checkers said of the row: ``upper_bound_status``), ``wall_s``,
    ``agreement`` ("" when there is nothing to compare with, "agrees", or
    what it disagrees with).  A row whose certificate was rejected is
    shown with ``checked = "rejected"`` and is compared with nothing.
    """
    cols = ["problem", "analyzer", "distribution", "repetition", "lower", "upper", "width", "kind", "checked",
            "wall_s", "agreement"]
    ok = df[(df["status"] == "ok") & df["probability_lower"].notna() & df["probability_upper"].notna()]
    rows = []
    for _, r in ok.iterrows():
        conf = r["probability_confidence"]
        rows.append({"problem": r["problem"], "analyzer": r["analyzer"],
                     "distribution": distribution_of(r.get("settings")), "repetition": int(r["repetition"]),
                     "lower": float(r["probability_lower"]), "upper": float(r["probability_upper"]),
                     "width": float(r["probability_upper"] - r["probability_lower"]),
                     "kind": "guaranteed" if pd.isna(conf) else f"{float(conf):.0%} CI",
                     "checked": str(r.get("upper_bound_status") or "") if pd.isna(conf) else "",
                     "wall_s": r["wall_s"], "_guaranteed": pd.isna(conf)})
    for a in rows:
        if a["checked"] == "rejected":
            a["agreement"] = "certificate rejected: not compared"
            continue
        others = [b for b in rows if b is not a and b["problem"] == a["problem"] and b["checked"] != "rejected"
                  and b["distribution"] == a["distribution"] and (a["_guaranteed"] or b["_guaranteed"])]
        if not others:
            a["agreement"] = ""
            continue
        # a tolerance of rounding only: the intervals are probabilities in [0, 1]
        miss = [b for b in others if a["lower"] > b["upper"] + 1e-12 or b["lower"] > a["upper"] + 1e-12]
        a["agreement"] = "agrees" if not miss else "DISAGREES with " + ", ".join(
            f"{b['analyzer']} #{b['repetition']} [{b['lower']:.4%}, {b['upper']:.4%}]" for b in miss)
    out = pd.DataFrame(rows, columns=cols + ["_guaranteed"]).drop(columns="_guaranteed")
    return out.sort_values(["problem", "width", "analyzer", "repetition"]).reset_index(drop=True)
