"""A small duck-typed problem with a known worst case, for harness tests.

It honours the part of the ``vvbench.problem`` interface the harness uses
(id, parameters, fixed, norm, band, bound, is_family, members, value) and
is cheap: the harness is tested, not the spacecraft.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vvbench.lft import Parameter


@dataclass(frozen=True)
class Param:
    name: str
    nominal: float
    low: float
    high: float
    unit: str = ""
    repetitions: int = 1


PARAMS = (Param("a", 1.0, 0.5, 2.0), Param("b", 1.0, 0.8, 1.2))
# a real Parameter: the leaderboard shows it in its display unit
THETA = Parameter("theta", 0.0, -math.pi, math.pi, "rad", display_unit="deg", display_scale=180 / math.pi)
ZETA = 0.1


@dataclass
class FakeProblem:
    """``sigma(w) = b (1 + 0.1 cos theta) / |1 - (w/a)^2 + 2 j zeta w/a|`` on the band [0, 3]."""

    id: str = "fake@optimal"
    requirement: str = "req2"
    controller: str = "optimal"
    fixed: dict = field(default_factory=dict)
    grid: int = 0
    bound: float | None = 1.5
    norm: str = "hinf"
    band: tuple | None = (0.0, 3.0)

    @property
    def parameters(self):
        return PARAMS if self.fixed else PARAMS + (THETA,)

    @property
    def is_family(self):
        return self.grid > 0

    @property
    def members(self):
        if not self.grid:
            return ()
        base = self.id.split("@")[0]
        return tuple(FakeProblem(id=f"{base}/theta={k}@optimal", fixed={"theta": float(t)})
                     for k, t in enumerate(np.linspace(-math.pi, math.pi, self.grid, endpoint=False)))

    def _values(self, values):
        names = {p.name: p for p in self.parameters}
        for name, v in values.items():
            if name not in names:
                raise ValueError(f"unknown parameter {name!r}")
            if not names[name].low - 1e-12 <= v <= names[name].high + 1e-12:
                raise ValueError(f"{name}={v} outside the box")
        out = {p.name: p.nominal for p in self.parameters}
        out.update(self.fixed)
        out.update(values)
        return out

    def value(self, values, frequency=None):
        x = self._values(values)
        r = frequency / x["a"]
        return float(x["b"] * (1 + 0.1 * math.cos(x["theta"])) / abs(1 - r * r + 2j * ZETA * r))

    def worst_case(self):
        """Exact worst case: b, theta at their maximum gain, at the resonance peak."""
        gain = 1.1 if "theta" not in self.fixed else 1 + 0.1 * math.cos(self.fixed["theta"])
        peak = 1 / (2 * ZETA * math.sqrt(1 - ZETA**2))
        return 1.2 * gain * peak


def fake_problems():
    return [FakeProblem(), FakeProblem(id="fake/grid4@optimal", grid=4)]
