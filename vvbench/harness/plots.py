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


def _prob_certificate(obj) -> dict:
    cert = getattr(obj, "certificate", obj)
    if isinstance(cert, dict) and "certificate" in cert and "kind" not in cert:
        cert = cert["certificate"]
    if not isinstance(cert, dict) or cert.get("kind") != "prob-boxes":
        raise ValueError("need a prob-mu Result or its 'prob-boxes' certificate")
    return cert


def probability_boxes(result_or_certificate, path, params=None):
    """The picture of a ``prob-mu`` run from its ``"prob-boxes"`` certificate alone.

    Left: the leaf boxes projected on two parameters (good green, bad red,
    undecided grey; the projections overlap, so the colours are translucent).
    Right: the guaranteed interval ``[P(bad), 1 - P(good)]`` against time.
    Writes the PNG at ``path``; ``params`` are the two parameters of the projection.

    Returns ``path``.  Default projection: the two parameters the boxes were
    split along the most (theta in degrees).
    """
    from matplotlib.patches import Rectangle

    cert = _prob_certificate(result_or_certificate)
    names = cert["parameters"]
    if not params:
        full = [hi - lo for lo, hi in cert["ranges"]]
        # splits along a parameter halve it: log2 of the full width over the box's, summed
        splits = [sum(math.log2(full[j] / max(b[1][j] - b[0][j], 1e-300)) for b in cert["boxes"])
                  for j in range(len(names))]
        params = [names[j] for j in sorted(range(len(names)), key=lambda j: -splits[j])[:2]]
    params = tuple(params)
    idx = [names.index(p) for p in params]
    colours = {"good": "tab:green", "bad": "tab:red", "undecided": "0.6"}
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.5))
    scale = [180 / math.pi if p == "theta" else 1.0 for p in params]
    for lo, hi, status in sorted(cert["boxes"], key=lambda b: b[2] == "undecided"):
        if len(idx) == 1:
            x0, x1 = lo[idx[0]] * scale[0], hi[idx[0]] * scale[0]
            y0, y1 = 0.0, 1.0
        else:
            x0, x1 = lo[idx[0]] * scale[0], hi[idx[0]] * scale[0]
            y0, y1 = lo[idx[1]] * scale[1], hi[idx[1]] * scale[1]
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor=colours[status], alpha=0.35,
                               edgecolor="k", linewidth=0.2))
    rng = cert["ranges"]
    ax.set_xlim(rng[idx[0]][0] * scale[0], rng[idx[0]][1] * scale[0])
    ax.set_xlabel(params[0] + (" (deg)" if params[0] == "theta" else ""))
    if len(idx) > 1:
        ax.set_ylim(rng[idx[1]][0] * scale[1], rng[idx[1]][1] * scale[1])
        ax.set_ylabel(params[1] + (" (deg)" if params[1] == "theta" else ""))
    ax.set_title(f"{len(cert['boxes'])} leaf boxes: good green, bad red, undecided grey")
    h = cert["history"]
    t = [x[0] for x in h]
    bx.fill_between(t, [100 * x[1] for x in h], [100 * x[2] for x in h], step="post", alpha=0.3)
    bx.step(t, [100 * x[1] for x in h], where="post", label="lower: P(bad boxes)")
    bx.step(t, [100 * x[2] for x in h], where="post", label="upper: 1 - P(good boxes)")
    bx.set_yscale("symlog", linthresh=1.0)
    bx.set_xlabel("time (s)")
    bx.set_ylabel("P(violation) (%)")
    bx.legend()
    bx.set_title(f"guaranteed interval [{100 * h[-1][1]:.3g} %, {100 * h[-1][2]:.3g} %]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
