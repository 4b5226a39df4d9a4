"""Seed best_known.json from the paper's published worst cases (docs/benchmark.md, section 8).

Each published witness is re-evaluated with the exact ``problem.value`` of
this benchmark (the paper's parameter values are rounded, so its published
numbers are not reused), the frequency refined on a fine grid around the
published one, and the best value stored with its witness.  Req3's worst
case is searched over the 128 vertices of the seven +-20 % parameters at
theta = 180 deg, where docs/benchmark.md, section 8.2 places it.  Run once; later improvements
come from campaigns through ``vvbench baseline update``.

    python baselines/seed_best_known.py
"""

import itertools
import math
from pathlib import Path

import numpy as np

import vvbench
from vvbench.harness.baselines import save_best_known

SOURCE = "paper (docs/benchmark.md, section 8), witness re-evaluated by baselines/seed_best_known.py"
# The two published Req2 worst cases (wcgain, SMAC), theta = -15 deg.
REQ2 = [(dict(mB=814.99, JBxx=60, JByy=32.82, JBzz=64, w1=6.720, w2=15.877, w3=42.480), 11.7146, "wcgain"),
        (dict(mB=800, JBxx=60, JByy=32, JBzz=67.22, w1=6.720, w2=22.383, w3=42.480), 11.7211, "SMAC")]


def refine(problem, values, w0):
    grid = np.linspace(w0 - 0.05, w0 + 0.05, 201)
    vals = [problem.value(values, frequency=float(w)) for w in grid]
    k = int(np.argmax(vals))
    return float(vals[k]), float(grid[k])


def entry(value, parameters, frequency, tool, member=None):
    witness = {"parameters": parameters, "frequency": frequency}
    if member:
        witness["member"] = member
    return {"value": value, "witness": witness, "analyzer": f"paper: {tool}", "source": SOURCE,
            "vvbench_version": vvbench.__version__}


def main():
    best = {}
    grid = vvbench.problem("req2/grid72")
    member = next(m for m in grid.members if m.fixed["theta"] == math.radians(-15))
    cands = [(*refine(member, v, w), v, tool) for v, w, tool in REQ2]
    value, w, values, tool = max(cands, key=lambda c: c[0])
    best["req2/grid72@optimal"] = entry(value, values, w, tool, member.id)
    full = dict(values, theta=math.radians(-15))
    best["req2@optimal"] = entry(vvbench.problem("req2").value(full, frequency=w), full, w, tool)
    # Req1 is seeded with its DC value, which no parameter changes (docs/benchmark.md, section 6); the
    # worst case over the box lies off DC and slightly higher, so campaigns raise it.
    best["req1@optimal"] = entry(vvbench.problem("req1").value({}, frequency=0.0), {}, 0.0, "SMAC mulb")
    r1 = vvbench.problem("req1/grid72")
    m1 = r1.members[0]
    best["req1/grid72@optimal"] = entry(m1.value({}, frequency=0.0), {}, 0.0, "SMAC mulb", m1.id)
    r3 = vvbench.problem("req3")
    names = ["mB", "JBxx", "JByy", "JBzz", "w1", "w2", "w3"]
    box = {p.name: (p.low, p.high) for p in r3.parameters}
    vertices = [dict(zip(names, (box[n][i] for n, i in zip(names, corner)), strict=True), theta=math.pi)
                for corner in itertools.product((0, 1), repeat=7)]
    v3, x3 = max(((r3.value(x), x) for x in vertices), key=lambda t: t[0])
    best["req3@optimal"] = entry(v3, x3, None, "systune (vertex search)")
    save_best_known(best, Path(__file__).parent)
    for pid, e in sorted(best.items()):
        print(f"{pid:<24} {e['value']:.9g}")


if __name__ == "__main__":
    main()
