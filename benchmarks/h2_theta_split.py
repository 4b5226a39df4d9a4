"""How far theta's part of Req3 is from negligible: ``||G(theta) - G(theta0)||_2`` at sampled points.

Run (under a minute on the project's 2-core machine)::

    python benchmarks/h2_theta_split.py [PROBLEM] [--points N] [--seed S]

``PROBLEM`` defaults to ``req3@optimal``.  The triangle inequality of the H2
norm, ``||G(theta)||_2 <= ||G(theta0)||_2 + ||G(theta) - G(theta0)||_2`` at
every point of the physical box, would bound a slab of theta about
``theta0`` by the worst case at ``theta0`` plus a bound of the difference,
a system with no theta left in its first part.  This prints, for ``theta0``
= 0, 45 and 90 deg and slabs of +-5, 15, 45 and 90 deg, the largest and
median of ``||G(theta) - G(theta0)||_2 / ||G(theta0)||_2`` over ``N``
seeded points (the physical parameters uniform on their ranges, theta
uniform on the slab, the same physical values at both angles): the exact
values, which any certified bound of the difference can only exceed.  The
difference is the LFRs' (``LFR.fix`` at both angles, subtracted: the two
realizations in parallel), its H2 norm by the Gramian
(:func:`vvbench.numerics.h2_norm`).
"""

from __future__ import annotations

import argparse

import numpy as np

import vvbench
from vvbench.numerics import h2_norm


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problem", nargs="?", default="req3@optimal")
    ap.add_argument("--points", type=int, default=12, help="points per setting (default 12)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    problem = vvbench.problem(args.problem)
    if "theta" not in [p.name for p in problem.parameters]:
        raise SystemExit(f"h2_theta_split: {args.problem!r} has no parameter theta")
    rng = np.random.default_rng(args.seed)
    lfr = problem.lft

    print(f"{args.problem}: ||G(theta) - G(theta0)||_2 / ||G(theta0)||_2, {args.points} points a setting\n")
    print("| theta0 | slab | largest | median |\n|---|---|---|---|")
    for theta0 in (0.0, 45.0, 90.0):
        for half in (5, 15, 45, 90):
            ratios = []
            for _ in range(args.points):
                v = {p.name: float(p.low + rng.random() * (p.high - p.low)) for p in problem.parameters
                     if p.name != "theta"}
                g0 = lfr.fix(**v, theta=np.radians(theta0))
                g = lfr.fix(**v, theta=np.radians(theta0 + half * (2.0 * rng.random() - 1.0)))
                ratios.append(h2_norm((g - g0).statespace()) / h2_norm(g0.statespace()))
            print(f"| {theta0:.0f} deg | +-{half} deg | {max(ratios):.4f} | {np.median(ratios):.4f} |")


if __name__ == "__main__":
    main()
