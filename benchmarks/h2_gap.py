"""Where a frequency-domain bound of the worst-case H2 norm loses: sampled envelopes of one problem.

Run (about 2 minutes on the project's 2-core machine, 2 more with ``--cover``)::

    python benchmarks/h2_gap.py [PROBLEM] [--points N] [--cover REL]

``PROBLEM`` defaults to ``req3/theta=0deg@optimal``.  Every bound of
:mod:`vvbench.mu.h2` is at least

    sqrt((1/pi) sum_j int_0^inf sup_delta |G(jw, delta) e_j|^2 dw),

the supremum taken frequency by frequency and column by column (Paganini,
"Convex methods for robust H2 analysis of continuous-time systems", IEEE TAC
44(2), 1999), and at most that plus the D-G bounds' own conservatism and the
pieces' slack.  This script estimates the first part from below, on the
box's corners and ``N`` uniform points (seeded) at 2400 frequencies per
decade from 1e-4 to 1e4 rad/s (the benchmark's modes have damping ratios of
0.005: half-widths of 0.5 %), the integrals by the trapezoid rule:

- ``worst sample``: the largest ``||G||_2`` of a sample, a lower bound of the
  worst case;
- ``frequency-wise``: ``sqrt((1/pi) int max_k ||G(jw, p_k)||_F^2 dw``;
- ``and column-wise``: the same with the maximum taken per input column.

With ``--cover REL`` the box's D-G cover (:func:`vvbench.mu.h2_cover`, one
process: about 2 minutes more) is compared with these, column by column:
what the D-G bounds and the pieces' slack add.

Then, per parameter, the frequency-wise value on each half of the box (the
same samples, split) and, fixing the parameters one after the other at the
worst sample's value (in the order of their worse halves, lowest first; new
samples each time), what a branch and bound that nails them down can reach
at best.  Each value is given over the worst sample's.
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np

#: Frequencies per decade, and the decades (rad/s) of the grid.
PER_DECADE, DECADES = 2400, (-4, 4)
#: Samples per frequency-response batch (memory: batch x frequencies x outputs x inputs).
BATCH = 64


def envelopes(problem, units, w):
    """Per sample the integrand ``||G(jw)||_F^2`` of its squared norm, and per frequency the
    maximum over samples of each column's ``|G e_j|^2``: ``(f (N, F), colenv (F, m))``."""
    pars = problem.parameters
    lo = np.array([q.low for q in pars], float)
    hi = np.array([q.high for q in pars], float)
    X = lo + units * (hi - lo)
    colenv, f = np.zeros((len(w), problem.shape[1])), []
    for k in range(0, len(X), BATCH):
        batch = {q.name: X[k:k + BATCH, i] for i, q in enumerate(pars)}
        H = problem.lft.freqresp(batch, w, method="eig", max_cond=1e8)  # (B, F, p, m)
        c = (np.abs(H) ** 2).sum(axis=2)
        colenv = np.maximum(colenv, c.max(axis=0))
        f.append(c.sum(axis=2))
    return np.vstack(f), colenv


def samples(rng, n_par, points, fixed=None):
    """The unit box's corners and ``points`` uniform points, ``fixed`` coordinates set."""
    u = np.vstack([np.array(list(itertools.product([0.0, 1.0], repeat=n_par))), rng.random((points, n_par))])
    for i, v in (fixed or {}).items():
        u[:, i] = v
    return np.unique(u, axis=0)


def main(argv=None):
    import vvbench

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problem", nargs="?", default="req3/theta=0deg@optimal")
    ap.add_argument("--points", type=int, default=500, help="uniform points besides the corners")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cover", type=float, metavar="REL", default=None,
                    help="also cover the box (vvbench.mu.h2_cover at this rel, one process) and compare")
    args = ap.parse_args(argv)
    p = vvbench.problem(args.problem)
    if p.norm != "h2" or p.is_family:
        raise SystemExit(f"h2_gap: needs one H2 problem (a member, not a family), got {args.problem!r}")
    names = [q.name for q in p.parameters]
    rng = np.random.default_rng(args.seed)
    w = np.geomspace(10.0 ** DECADES[0], 10.0 ** DECADES[1], PER_DECADE * (DECADES[1] - DECADES[0]) + 1)

    def value(env):
        return float(np.sqrt(np.trapezoid(env, w) / np.pi))

    t0 = time.perf_counter()
    u = samples(rng, len(names), args.points)
    f, colenv = envelopes(p, u, w)
    env = f.max(axis=0)
    norms = np.sqrt(np.trapezoid(f, w, axis=1) / np.pi)
    worst = float(norms.max())
    at = u[norms.argmax()]
    print(f"{args.problem}: {len(u)} samples, {len(w)} frequencies ({time.perf_counter() - t0:.0f} s)")
    print("worst sample: " + ", ".join(f"{q.name}={q.low + a * (q.high - q.low):.6g}"
                                       for q, a in zip(p.parameters, at)))
    print()
    print("| quantity | value | over the worst sample |")
    print("|---|---|---|")
    for label, v in (("worst sample ||G||_2", worst), ("frequency-wise supremum", value(env)),
                     ("and column-wise", value(colenv.sum(axis=1)))):
        print(f"| {label} | {v:.6f} | {v / worst:.4f} |")

    if args.cover is not None:
        from vvbench.mu import h2_cover

        t1 = time.perf_counter()
        got = h2_cover(p.lft, worst, rel=args.cover)
        if not got.complete:
            raise SystemExit(f"h2_gap: the cover of the box is incomplete: {got.message}")
        print(f"| D-G cover at rel {args.cover:g} ({got.solves} solves, {time.perf_counter() - t1:.0f} s) "
              f"| {got.value:.6f} | {got.value / worst:.4f} |")
        print()
        print("| column | cover over its sampled envelope (in the norm) | pieces |")
        print("|---|---|---|")
        for col in got.columns:
            sampled = np.trapezoid(colenv[:, col.column], w)
            print(f"| {col.column + 1} | {np.sqrt(col.integral / sampled):.4f} | {len(col.pieces)} |")

    # the halves along each parameter, from the same samples' responses (the corners sit in both
    # halves' ends)
    print()
    print("| parameter | lower half | upper half | fixed (cumulative) at the worst sample's value |")
    print("|---|---|---|---|")
    halves = {}
    for i, n in enumerate(names):
        vals = []
        for inside in (u[:, i] <= 0.5, u[:, i] >= 0.5):
            vals.append(value(f[inside].max(axis=0)))
        halves[n] = vals
    # fixed in the order of their worse halves, lowest first
    fixed, rows = {}, []
    for i in sorted(range(len(names)), key=lambda i: max(halves[names[i]])):
        fixed[i] = at[i]
        f_fixed, _ = envelopes(p, samples(rng, len(names), args.points // 2, fixed), w)
        rows.append((i, value(f_fixed.max(axis=0))))
    cumulative = {i: v for i, v in rows}
    order = {i: k + 1 for k, (i, _) in enumerate(rows)}
    for i, n in enumerate(names):
        a, b = halves[n]
        print(f"| {n} | {a / worst:.4f} | {b / worst:.4f} | {cumulative[i] / worst:.4f} (fixed {order[i]}.) |")
    print(f"\n{time.perf_counter() - t0:.0f} s in all")


if __name__ == "__main__":
    main()
