"""Probability distributions of the uncertain parameters, and the probability of a box.

The parameters are independent; each has a marginal on its range
``[low, high]``: uniform (the default, uniform in the physical value: for the
angle theta, uniform in angle), a normal truncated to the range, or any
``scipy.stats`` continuous distribution truncated to the range.  The
probability of a sub-box is then the product of the marginal masses,
``prod_i (F_i(b_i) - F_i(a_i)) / (F_i(high_i) - F_i(low_i))``: exact, which
is what guaranteed bounds on a probability of violation need (Thai, Roos and
Biannic, "Probabilistic mu-analysis", ACC 2019).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from scipy import stats

from .parameters import Parameter


@dataclass(frozen=True)
class Marginal:
    """The distribution of one parameter, truncated to its range.

    Parameters
    ----------
    parameter : Parameter
    dist : scipy.stats frozen distribution or None
        ``None`` is uniform on ``[low, high]``.
    """

    parameter: Parameter
    dist: object | None = None

    def _cdf(self, x):
        p = self.parameter
        if self.dist is None:
            return (np.asarray(x, dtype=float) - p.low) / (p.high - p.low)
        return self.dist.cdf(x)

    @property
    def _mass(self) -> float:
        p = self.parameter
        m = float(self._cdf(p.high) - self._cdf(p.low))
        if not m > 0:
            raise ValueError(f"the distribution of {p.name!r} puts no mass on [{p.low}, {p.high}]")
        return m

    def probability(self, a, b) -> np.ndarray:
        """Mass of ``[a, b]`` (arrays), normalized to the range."""
        p = self.parameter
        a = np.clip(a, p.low, p.high)
        b = np.clip(b, p.low, p.high)
        return np.clip((self._cdf(b) - self._cdf(a)) / self._mass, 0.0, 1.0)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` draws, by inversion of the truncated cdf."""
        p = self.parameter
        u = rng.uniform(size=n)
        if self.dist is None:
            return p.low + (p.high - p.low) * u
        lo, hi = self._cdf(p.low), self._cdf(p.high)
        return np.clip(self.dist.ppf(lo + u * (hi - lo)), p.low, p.high)


class Distribution:
    """Independent marginals over a set of parameters.

    Parameters
    ----------
    parameters : sequence of Parameter
    marginals : mapping of name to ``"uniform"``, ``("normal", sd)`` (a normal
        centred on the nominal value, truncated to the range) or a
        ``scipy.stats`` frozen continuous distribution; missing names are
        uniform.

    Examples
    --------
    >>> k = Parameter("k", 0.0, -1.0, 1.0)
    >>> d = Distribution([k])
    >>> float(d.box_probability({"k": (0.0, 0.5)}))
    0.25
    """

    def __init__(self, parameters: Sequence[Parameter], marginals: Mapping[str, object] | None = None):
        self.parameters = tuple(parameters)
        names = [p.name for p in self.parameters]
        marginals = dict(marginals or {})
        unknown = [k for k in marginals if k not in names]
        if unknown:
            raise ValueError(f"marginals given for unknown parameters {unknown}; parameters are {names}")
        self.marginals = {p.name: Marginal(p, _frozen(p, marginals.get(p.name, "uniform"))) for p in self.parameters}
        for m in self.marginals.values():
            m._mass  # noqa: B018 - validates the mass on the range

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def box_probability(self, box: Mapping[str, tuple[float, float]]) -> float:
        """Probability of the box (physical ranges; missing names: the whole range)."""
        prob = 1.0
        for name, m in self.marginals.items():
            if name in box:
                a, b = box[name]
                prob *= float(m.probability(a, b))
        return prob

    def sample(self, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        return {name: m.sample(n, rng) for name, m in self.marginals.items()}


def _frozen(p: Parameter, spec):
    if spec is None or spec == "uniform":
        return None
    if isinstance(spec, tuple) and len(spec) == 2 and spec[0] == "normal":
        sd = float(spec[1])
        if not sd > 0:
            raise ValueError(f"parameter {p.name!r}: a normal needs sd > 0, got {sd}")
        return stats.norm(loc=p.nominal, scale=sd)
    if hasattr(spec, "cdf") and hasattr(spec, "ppf"):
        return spec
    raise ValueError(
        f"parameter {p.name!r}: marginal {spec!r} is not 'uniform', ('normal', sd) or a scipy.stats distribution"
    )
