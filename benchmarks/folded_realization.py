"""What the realization on one period of theta buys: D-G solves and storage solves, minimal against folded.

Run (about 1 minute on the project's 2-core machine; ``--h2`` adds the storage solves of Req3,
about 4 more)::

    python benchmarks/folded_realization.py [PROBLEM] [--w W] [--half DEG] [--repeat N] [--h2]

``PROBLEM`` defaults to ``req2:loop2:band=11-12@initial``, ``W`` to 11.7 rad/s (its peak).  For
the realizations ``minimal`` (theta 16 repetitions, ``sigma4 = tan(theta/4)``) and ``folded``
(theta on ``[-90, 90]`` deg, 8 repetitions, ``tan(theta/2)``; docs/benchmark.md, section 4), on
the box with theta within ``DEG`` of 0 (default 10) and on the whole box: the certified D-G
upper bound of the worst-case gain at ``W``
(:func:`vvbench.mu.worst_case_gain_upper_bound`: Fan, Tits & Doyle, IEEE TAC 36(1), 1991) and
the median time of ``N`` solves (default 3).  With ``--h2``, the storage bound of
``req3@optimal`` on the box with theta within 5 deg of 0 (:func:`vvbench.mu.h2_dissipation`,
one solve each, both threads).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import vvbench
from vvbench.mu import h2_dissipation, worst_case_gain_upper_bound


def _problems(pid):
    p = vvbench.problem(pid)
    if p.folded is None:
        raise SystemExit(f"{pid} has no folded form (theta must be free)")
    return [("minimal", p), ("folded", p.folded)]


def _dg_rows(pid, w, half, repeat):
    rows = []
    for real, p in _problems(pid):
        for label, ranges in ((f"theta within {half:g} deg", {"theta": (-math.radians(half), math.radians(half))}),
                              ("whole box", {})):
            lfr = p.lft.restrict(ranges) if ranges else p.lft
            _, Mw = lfr.frequency_lft([w])
            times, value = [], math.inf
            for _ in range(repeat):
                t0 = time.perf_counter()
                value = float(worst_case_gain_upper_bound(Mw[0], lfr.structure, *lfr.shape).value)
                times.append(time.perf_counter() - t0)
            rows.append((real, label, lfr.structure.rows, value, float(np.median(times))))
    return rows


def _h2_rows():
    rows = []
    for real, p in _problems("req3@optimal"):
        lfr = p.lft.restrict({"theta": (-math.radians(5), math.radians(5))})
        t0 = time.perf_counter()
        got = h2_dissipation(lfr, threads=2)
        rows.append((real, "theta within 5 deg", lfr.structure.rows, got.value, time.perf_counter() - t0))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problem", nargs="?", default="req2:loop2:band=11-12@initial")
    ap.add_argument("--w", type=float, default=11.7, help="frequency of the D-G solves, rad/s")
    ap.add_argument("--half", type=float, default=10.0, help="theta's half-range about 0, deg")
    ap.add_argument("--repeat", type=int, default=3, help="solves per row (the median time is shown)")
    ap.add_argument("--h2", action="store_true", help="add Req3's storage solves")
    args = ap.parse_args(argv)
    if not 0 < args.half < 90:
        ap.error(f"--half {args.half:g}: theta's half-range must lie in (0, 90) deg (the folded box is [-90, 90])")
    print(f"D-G upper bound of {args.problem} at {args.w:g} rad/s (median of {args.repeat} solves)\n")
    print("| realization | box | channels | bound | s per solve |\n|---|---|---|---|---|")
    for real, label, rows, value, t in _dg_rows(args.problem, args.w, args.half, args.repeat):
        print(f"| {real} | {label} | {rows} | {value:.6g} | {t:.3f} |")
    if args.h2:
        print("\nStorage bound of req3@optimal (one solve)\n")
        print("| realization | box | channels | bound | s |\n|---|---|---|---|---|")
        for real, label, rows, value, t in _h2_rows():
            print(f"| {real} | {label} | {rows} | {value:.6g} | {t:.1f} |")


if __name__ == "__main__":
    main()
