"""The leaderboard's figures, drawn with matplotlib from the result rows alone."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display on a benchmark machine or in CI
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from vvbench.harness.scoring import sound_upper_bound  # noqa: E402


def member_bounds(df: pd.DataFrame) -> pd.DataFrame:
    """Per-member bounds of the ``ok`` rows: problem, analyzer, member, theta_deg, lower, upper."""
    lines = []
    ok = df[df["status"] == "ok"]
    sound = sound_upper_bound(df)
    for i, row in ok.iterrows():
        if pd.isna(row["members"]):
            continue
        for key, m in json.loads(row["members"]).items():
            theta = m.get("fixed", {}).get("theta")
            lines.append({
                "problem": row["problem"], "analyzer": row["analyzer"], "member": key,
                "theta_deg": math.degrees(theta) if theta is not None else math.nan,
                "lower": m["lower_bound"] if m.get("lower_bound_verified") else math.nan,
                "upper": m["upper_bound"] if m.get("upper_bound") is not None and not pd.isna(sound[i]) else math.nan,
            })
    return pd.DataFrame(lines, columns=["problem", "analyzer", "member", "theta_deg", "lower", "upper"])


def bounds_vs_theta(df: pd.DataFrame, problem: str, path: Path, bound: float | None = None) -> Path | None:
    """Lower and upper bounds against theta on a grid problem (the paper's mu-bound figures)."""
    m = member_bounds(df)
    m = m[(m["problem"] == problem) & m["theta_deg"].notna()]
    if m.empty:
        return None
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for k, (name, g) in enumerate(m.groupby("analyzer")):
        # Best over repetitions at each theta: max lower bound, min upper bound.
        g = g.groupby("theta_deg").agg(lower=("lower", "max"), upper=("upper", "min")).reset_index()
        color = f"C{k}"
        if g["lower"].notna().any():
            ax.plot(g["theta_deg"], g["lower"], "o-", ms=3, color=color, label=f"{name} lower")
        if g["upper"].notna().any():
            ax.plot(g["theta_deg"], g["upper"], "s--", ms=3, color=color, label=f"{name} upper")
    if bound is not None:
        ax.axhline(bound, color="k", lw=0.8, ls=":", label="requirement")
    ax.set_xlabel("theta [deg]")
    ax.set_ylabel("worst-case gain")
    ax.set_title(problem)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def time_vs_tightness(ranking: pd.DataFrame, path: Path) -> Path | None:
    """Median wall time against tightness (ub / best lb) or gap (lower-bound methods)."""
    r = ranking[ranking["wall_s"].notna() & (ranking["tightness"].notna() | ranking["gap"].notna())]
    if r.empty:
        return None
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for k, (name, g) in enumerate(r.groupby("analyzer")):
        tight = g["tightness"].notna()
        ax.scatter(g.loc[tight, "wall_s"], g.loc[tight, "tightness"], marker="s", color=f"C{k}",
                   label=f"{name}: upper / best lower")
        ax.scatter(g.loc[~tight, "wall_s"], 1 - g.loc[~tight, "gap"], marker="o", color=f"C{k}",
                   label=f"{name}: lower / best lower")
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_xlabel("median wall time per run [s]")
    ax.set_ylabel("bound / best verified worst case")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
