"""One band cover through the lightly damped solar-array mode: pointwise walk against frequency intervals.

Run (about 1 minute on the project's 2-core machine)::

    python benchmarks/damped_cover.py

The box: ``req2:loop1@optimal`` (Req2, loop 1, the optimal gains), every
physical parameter on 1/16 of its range around its nominal value, theta
within 22.5 degrees of 0 (one 45-degree piece), each an exact sub-box
(:meth:`vvbench.LFR.restrict`); the band ``[0, 12]`` rad/s at the
requirement's bound 1.5.  Each cover is :func:`vvbench.mu.cover_band` of the
same sweeper kind, pointwise (``frequency=False``, intervals from the
Hamiltonian test) and with frequency-parameter intervals
(``frequency=True``); its certificate is then checked by both D-G checkers.
The table gives the D-G solves, the intervals, the bound certified and the
wall time of the cover and of each check.
"""

from __future__ import annotations

import math
import time
import types


def box():
    import vvbench

    p = vvbench.problem("req2:loop1@optimal")
    ranges = {q.name: ((-math.pi / 8, math.pi / 8) if q.name == "theta" else
                       (q.nominal - (q.high - q.low) / 32, q.nominal + (q.high - q.low) / 32)) for q in p.parameters}
    return p, types.SimpleNamespace(id="req2:loop1@optimal on the box", norm=p.norm, band=p.band,
                                    lft=p.lft.restrict(ranges), parameters=p.parameters)


def main():
    from vvbench import Result
    from vvbench.mu import Sweeper, cover_band, cover_certificate
    from vvbench_plugins import dgcheck, dgvalidate

    p, sub = box()
    print("| cover | solves | reused | intervals | bound | cover s | dgcheck | dg-validate |")
    print("|---|---|---|---|---|---|---|---|")
    for frequency in (False, True):
        sweeper = Sweeper(sub.lft)
        t0 = time.perf_counter()
        cover = cover_band(sweeper, p.band, p.bound, frequency=frequency)
        wall = time.perf_counter() - t0
        result = Result(upper_bound=cover.value,
                        certificate=cover_certificate(cover, sweeper.structure, sweeper.n_out, sweeper.n_in))
        checks = []
        for check in (dgcheck.check, dgvalidate.check):
            t0 = time.perf_counter()
            ok, _ = check(sub, result)
            checks.append(f"{ok} in {time.perf_counter() - t0:.2f} s")
        name = "frequency intervals" if frequency else "pointwise walk"
        print(f"| {name} | {cover.solves} | {cover.reused} | {len(cover.intervals)} | {cover.value:.6f} "
              f"| {wall:.1f} | {checks[0]} | {checks[1]} |", flush=True)


if __name__ == "__main__":
    main()
