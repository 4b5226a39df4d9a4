"""prob-mu's guaranteed interval over a run, read back from stored campaigns: how to compare changes.

Run (no analysis is run: it reads what ``vvbench run`` stored)::

    python benchmarks/probmu_history.py results/a results/b
    python benchmarks/probmu_history.py results/a --window 100 250 --at 60 100 150 200 250

A single width at the end of a run is a noisy measure of a change to the
method.  The queue takes the most probable box first, so the undecided boxes
at any time sit at one or two depths of the tree (each worker's frontier;
on ``req2:loop2:band=11-12@initial`` at 300 s, boxes of ``2^-20`` and
``2^-21`` of the box): the width falls in steps as a depth completes, and
where the deadline falls in a step moves the end width.  The machine's speed
varies between sessions too (the same code did 29 % fewer points in 300 s in
one session than in another).  The ``prob-boxes`` certificate keeps the
interval's history (``[seconds, lower, upper, boxes]`` rows, the workers'
decided probabilities summed at each event), so this prints, per prob-mu
row, the width at given times and its time-weighted geometric mean over a
window.  Two versions run one after the other still compare the machine's
hours as much as the codes (its speed moved by 40 % within an hour):
``benchmarks/probmu_ab.py`` runs both at once.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

import vvbench
from vvbench.certificates import ProbBoxes


def history(certificate) -> np.ndarray:
    """The ``(seconds, lower, upper, boxes)`` rows of a prob-mu certificate (inside a ``"folded"`` one)."""
    cert = json.loads(certificate) if isinstance(certificate, str) else certificate
    if isinstance(cert, dict) and cert.get("kind") == "folded":
        cert = cert.get("certificate")
    return np.array(ProbBoxes.from_json(cert).history, float).reshape(-1, 4)


def width_at(h: np.ndarray, t: float) -> float:
    """The interval's width at ``t`` seconds: that of the last event at or before it (nan before the first)."""
    k = int(np.searchsorted(h[:, 0], t, side="right")) - 1
    return float(h[k, 2] - h[k, 1]) if k >= 0 else math.nan


def mean_width(h: np.ndarray, lo: float, hi: float) -> float:
    """Time-weighted geometric mean of the width over ``[lo, hi]`` seconds (the width is a step
    function of time, constant between events); nan where the run ended before ``hi``."""
    if not len(h) or h[-1, 0] < hi or h[0, 0] > lo:
        return math.nan
    cuts = np.unique(np.clip(np.r_[lo, h[:, 0], hi], lo, hi))
    w = np.array([width_at(h, t) for t in cuts[:-1]])
    dt = np.diff(cuts)
    return float(np.exp(np.sum(np.log(np.maximum(w, 1e-12)) * dt) / dt.sum()))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaigns", nargs="+", help="campaign directories (or result files) of vvbench run")
    ap.add_argument("--window", nargs=2, type=float, default=(100.0, 250.0), metavar=("FROM", "TO"),
                    help="seconds over which the mean width is taken (default 100 250)")
    ap.add_argument("--at", nargs="+", type=float, default=(60.0, 100.0, 150.0, 200.0, 250.0),
                    help="seconds at which the width is printed")
    args = ap.parse_args(argv)
    lo, hi = args.window
    if not 0 <= lo < hi:
        ap.error(f"--window needs 0 <= FROM < TO, got {lo} {hi}")
    tables = []
    for path in args.campaigns:
        try:
            tables.append((path, vvbench.load_results(path)))
        except FileNotFoundError as e:
            print(f"probmu_history: nothing stored at {path!r} ({e})", file=sys.stderr)
            return 2
    head = ["campaign", "problem", "settings"] + [f"{t:g} s" for t in args.at] + [f"mean {lo:g}-{hi:g} s", "end"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for path, df in tables:
        for _, r in df[df["analyzer"] == "prob-mu"].iterrows():
            h = history(r["certificate"])
            pct = lambda x: "" if math.isnan(x) else f"{100 * x:.3f}"  # noqa: E731
            end = f"[{100 * r['probability_lower']:.3f} %, {100 * r['probability_upper']:.3f} %]"
            cells = [str(path), r["problem"], _changed(r["settings"])] + [pct(width_at(h, t)) for t in args.at]
            print("| " + " | ".join(cells + [pct(mean_width(h, lo, hi)), end]) + " |")
    return 0


def _changed(settings) -> str:
    """The settings that differ from prob-mu's defaults, or that it no longer has (``default`` when
    none)."""
    from vvbench_plugins.probmu import ProbMu

    given = json.loads(settings) if isinstance(settings, str) else dict(settings or {})
    default = ProbMu().__dict__
    diff = {k: v for k, v in given.items() if k not in default or default[k] != v}
    return ", ".join(f"{k}={v}" for k, v in sorted(diff.items())) or "default"


if __name__ == "__main__":
    sys.exit(main())
