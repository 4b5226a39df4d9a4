"""Baselines: the paper's published results and the best verified worst case known.

The directory ``baselines/`` (at the root of the vvbench source tree, or
``$VVBENCH_BASELINES``) holds

``paper.csv``
    The results published in the paper (docs/benchmark.md, section 8), one row per claim,
    with its provenance: which table or figure, which tool, which machine.
    They are shown beside ours; they are not verified (the paper gives
    rounded witnesses) and do not take part in scoring.
``best_known.json``
    Per problem, the best *verified* worst case known: its value, its
    witness, and which run found it.  It is what the gap of a lower bound is
    measured against, and what an upper bound must not fall below.
    :func:`update_best_known` (``vvbench baseline update``) raises it when a
    campaign verifies a better one, re-evaluating the witness first.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
from pathlib import Path

import pandas as pd

ENV = "VVBENCH_BASELINES"
PAPER = "paper.csv"
BEST = "best_known.json"


def baselines_dir(path=None) -> Path:
    """The baselines directory: ``path``, else ``$VVBENCH_BASELINES``, else the source tree's."""
    if path is not None:
        return Path(path)
    if os.environ.get(ENV):
        return Path(os.environ[ENV])
    return Path(__file__).resolve().parents[2] / "baselines"


def load_paper(path=None) -> pd.DataFrame:
    """The paper's published results (empty table if the file is missing)."""
    file = baselines_dir(path) / PAPER
    if not file.exists():
        return pd.DataFrame(columns=["problem", "quantity", "value", "tool", "time_s", "table", "machine", "note"])
    return pd.read_csv(file, comment="#")


def load_best_known(path=None) -> dict:
    """Problem id -> ``{"value", "witness", "analyzer", "source", "date", ...}``."""
    file = baselines_dir(path) / BEST
    if not file.exists():
        return {}
    return json.loads(file.read_text())["problems"]


def save_best_known(best: dict, path=None):
    file = baselines_dir(path) / BEST
    file.parent.mkdir(parents=True, exist_ok=True)
    doc = {
        "about": "Best verified worst case known per problem: value = problem.value at the witness. "
                 "Updated by `vvbench baseline update RESULTS`.",
        "problems": dict(sorted(best.items())),
    }
    file.write_text(json.dumps(doc, indent=2) + "\n")


def update_best_known(df: pd.DataFrame, path=None, resolve=None, source: str = "") -> list[str]:
    """Raise the best known worst cases to the best verified lower bounds of ``df``.

    Each candidate witness is evaluated again (``resolve(problem_id).value``)
    before it is written: a stored row is not trusted either.

    Parameters
    ----------
    df : pandas.DataFrame
        Result rows (:func:`vvbench.load_results`).
    path : path-like, optional
        The baselines directory.
    resolve : callable, optional
        Problem id -> problem; default :func:`vvbench.problem`.
    source : str
        Where the rows come from (a results directory), recorded with each update.

    Returns
    -------
    list of str
        One line per problem whose best known worst case was raised.
    """
    from vvbench.harness.verification import evaluate_witness, reproduces

    if resolve is None:
        from vvbench.benchmark import problem as resolve
    best = load_best_known(path)
    changes = []
    ok = df[(df["status"] == "ok") & df["lower_bound_verified"].fillna(False).astype(bool)]
    for pid, group in ok.groupby("problem"):
        row = group.loc[group["lower_bound"].idxmax()]
        current = best.get(pid, {}).get("value", float("-inf"))
        if not row["lower_bound"] > current:
            continue
        witness = json.loads(row["witness"])
        value = evaluate_witness(resolve(pid), witness)
        if not reproduces(row["lower_bound"], value) or not value > current:
            continue
        best[pid] = {
            "value": value,
            "witness": witness,
            "analyzer": row["analyzer"],
            "plugin_version": None if pd.isna(row["plugin_version"]) else row["plugin_version"],
            "seed": int(row["seed"]),
            "source": source,
            "vvbench_version": row["vvbench_version"],
            "date": _dt.date.today().isoformat(),
        }
        changes.append(f"{pid}: {current:.9g} -> {value:.9g} ({row['analyzer']})")
    if changes:
        save_best_known(best, path)
    return changes
