"""Certified bounds against their targets: the cover engine's cases, run as a user runs them.

Run (every case, about 55 minutes on the project's 2-core machine)::

    python benchmarks/cover_engine.py
    python benchmarks/cover_engine.py req2/grid72 req1     # some cases only

Each case is one ``vvbench run PROBLEM -a ANALYZER -t LIMIT -j 1`` campaign
(the run lent both cores), through the harness, so the certificate is
checked by ``dgcheck`` as on the leaderboard (``h2-bound``'s ``h2-cover`` too).  The table gives the wall and
CPU time of the run (the check excluded), the bounds, their ratio, the
certificate's status and the target of each case (wall seconds, ub/lb), with
the paper's SMAC times where it reports them (a 2 GHz laptop, MATLAB).
"""

from __future__ import annotations

import sys
import tempfile
import time

#: problem, analyzer, time limit (s), target wall time (s), target ub/lb, the paper's time (s)
CASES = [
    ("req1/grid72", "mu-grid", 120, 15, 1.001, "SMAC 233"),
    ("req2/grid72", "mu-grid", 120, 30, 1.001, "SMAC 392"),
    ("req1", "mu-lmi", 300, 60, 1.01, "SMAC 8 (ub 1.2092)"),
    ("req2/grid1001", "mu-grid", 600, 300, 1.001, ""),
    ("req2", "mu-lmi", 900, 600, 1.01, "no upper bound"),
    # the worst-case H2 norm (Req3): no tool of the paper bounds it from above (systune: 0.1223 below)
    ("req3/theta=0deg", "h2-bound", 600, 300, 1.02, "no upper bound"),
    ("req3", "h2-bound", 900, 300, 1.05, "no upper bound"),
    ("req3/grid72", "h2-bound", 300, 300, 1.02, "no upper bound"),
]


def main(argv):
    from vvbench.harness import run

    wanted = set(argv)
    rows = []
    for pid, analyzer, limit, target_s, target_ratio, paper in CASES:
        if wanted and pid not in wanted:
            continue
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            df = run([pid], [analyzer], time_limit_s=limit, jobs=1, out=out)
            total = time.perf_counter() - t0
        r = df.iloc[0]
        ratio = r.upper_bound / r.lower_bound if r.upper_bound == r.upper_bound and r.lower_bound else float("nan")
        rows.append((pid, analyzer, r.wall_s, r.cpu_s, total, r.lower_bound, r.upper_bound, ratio,
                     r.upper_bound_status, target_s, target_ratio, paper))
        print(_line(rows[-1]), flush=True)
    print()
    print("| problem | analyzer | wall s | cpu s | with check s | lower bound | upper bound | ub/lb | status "
          "| target wall s | target ub/lb | paper |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(_cells(row)) + " |")


def _cells(row):
    pid, analyzer, wall, cpu, total, lb, ub, ratio, status, ts, tr, paper = row
    return [pid, analyzer, f"{wall:.1f}", f"{cpu:.1f}", f"{total:.1f}", f"{lb:.6f}",
            "" if ub != ub else f"{ub:.6f}", "" if ratio != ratio else f"{ratio:.5f}", status,
            f"<= {ts}", f"<= {tr}", paper]


def _line(row):
    return "  ".join(_cells(row))


if __name__ == "__main__":
    main(sys.argv[1:])
