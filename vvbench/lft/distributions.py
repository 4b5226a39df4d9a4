"""Probability distributions of the uncertain parameters, and the probability of a box.

The parameters are independent; each has a marginal on its range
``[low, high]``: uniform (the default, uniform in the physical value: for the
angle theta, uniform in angle), a normal truncated to the range, any
``scipy.stats`` continuous distribution truncated to the range, or any
object with a cumulative distribution function ``cdf`` (and its inverse
``ppf`` for sampling).  Marginals given in JSON (``"uniform"``,
``["normal", sd]``, ``["normal", sd, mean]``, ``["scipy", name, {keywords}]``)
travel in certificates and settings (:meth:`Distribution.to_json`), so that
a checker recomputes the same probabilities.  The
probability of a sub-box is then the product of the marginal masses,
``prod_i (F_i(b_i) - F_i(a_i)) / (F_i(high_i) - F_i(low_i))``: exact, which
is what guaranteed bounds on a probability of violation need (Thai, Roos and
Biannic, "Probabilistic mu-analysis", ACC 2019).
"""

from __future__ import annotations

import json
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
    #: The marginal in JSON (module docstring), ``None`` where it has none (an object of the caller's).
    spec: object = "uniform"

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

    def quantile(self, u) -> np.ndarray:
        """The truncated marginal's quantiles at ``u`` in [0, 1] (the inverse of its cdf)."""
        p = self.parameter
        u = np.asarray(u, dtype=float)
        if self.dist is None:
            return p.low + (p.high - p.low) * u
        if not hasattr(self.dist, "ppf"):
            raise ValueError(f"the distribution of {p.name!r} has no ppf (inverse cdf): it cannot be sampled")
        lo, hi = self._cdf(p.low), self._cdf(p.high)
        return np.clip(self.dist.ppf(lo + u * (hi - lo)), p.low, p.high)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` draws, by inversion of the truncated cdf."""
        return self.quantile(rng.uniform(size=n))


class Distribution:
    """Independent marginals over a set of parameters.

    Parameters
    ----------
    parameters : sequence of Parameter
    marginals : mapping of name to a marginal; missing names are uniform.
        A marginal is ``"uniform"``; ``["normal", sd]`` or ``["normal", sd,
        mean]`` (a normal, centred on the nominal value unless ``mean`` is
        given, truncated to the range); ``["scipy", name, {keywords}]`` (the
        ``scipy.stats`` continuous distribution ``name`` with those shape,
        ``loc`` and ``scale`` keywords, truncated to the range); a frozen
        ``scipy.stats`` distribution; or any object with ``cdf`` (and
        ``ppf`` to sample).  Tuples and lists are the same.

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
        marginals = check_marginals(marginals)
        unknown = [k for k in marginals if k not in names]
        if unknown:
            raise ValueError(f"marginals given for unknown parameters {unknown}; parameters are {names}")
        self.marginals = {p.name: Marginal(p, *_frozen(p, marginals.get(p.name, "uniform"))) for p in self.parameters}
        for m in self.marginals.values():
            m._mass  # noqa: B018 - validates the mass on the range

    def to_json(self) -> dict:
        """``{name: marginal}`` in JSON for every parameter that is not uniform (``{}``: all uniform);
        ``None`` for a marginal given as an object that has no JSON form."""
        return {name: m.spec for name, m in self.marginals.items() if m.spec != "uniform"}

    @property
    def label(self) -> str:
        """``"uniform"``, or the non-uniform marginals in canonical JSON (what a result row states)."""
        spec = self.to_json()
        if not spec:
            return "uniform"
        return "marginals " + json.dumps({k: v if v is not None else "custom" for k, v in spec.items()},
                                         sort_keys=True)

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


def check_marginals(marginals) -> dict:
    """``marginals`` as a dict if it is ``None`` or a mapping of names to marginals of the forms
    :class:`Distribution` takes, checked as far as they can be without the parameters (whose ranges
    decide the rest: the mass on the range, the names).

    An analyzer's ``marginals`` setting is checked so when the analyzer is built, so that a bad one is
    refused before any run.

    Raises
    ------
    ValueError
        Not a mapping, a name that is not a string, or a marginal of no known form, named.
    """
    if marginals is None:
        return {}
    if not isinstance(marginals, Mapping):
        raise ValueError(f"marginals must be a mapping of parameter names to marginals (e.g. "
                         f"{{\"JBxx\": [\"normal\", 5.0]}}), got {marginals!r}")
    for name, spec in marginals.items():
        if not isinstance(name, str):
            raise ValueError(f"marginals: a parameter name must be a string, got {name!r}")
        _frozen(Parameter(name, 0.0, -1.0, 1.0), spec)  # the form alone: the range is a stand-in
    return dict(marginals)


def _number(p: Parameter, what: str, x) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        v = float("nan")
    if not np.isfinite(v):
        raise ValueError(f"parameter {p.name!r}: {what} must be a finite number, got {x!r}")
    return v


def _frozen(p: Parameter, spec):
    """``(distribution or None, JSON spec or None)`` of one marginal (see :class:`Distribution`)."""
    if spec is None:  # what to_json writes for an object of the caller's: not to be read as uniform
        raise ValueError(f"parameter {p.name!r}: its marginal has no JSON form (a distribution object given "
                         f"in Python), so it cannot be rebuilt")
    if spec == "uniform" or spec == ["uniform"] or spec == ("uniform",):
        return None, "uniform"
    if isinstance(spec, (list, tuple)) and len(spec) in (2, 3) and spec[0] == "normal":
        sd = _number(p, "a normal's sd", spec[1])
        mean = _number(p, "a normal's mean", spec[2]) if len(spec) == 3 else float(p.nominal)
        if not sd > 0:
            raise ValueError(f"parameter {p.name!r}: a normal needs sd > 0, got {sd}")
        return stats.norm(loc=mean, scale=sd), ["normal", sd, mean]
    if isinstance(spec, (list, tuple)) and len(spec) in (2, 3) and spec[0] == "scipy":
        name, kw = spec[1], (spec[2] if len(spec) == 3 else {})
        family = getattr(stats, str(name), None)
        if not isinstance(family, stats.rv_continuous):
            raise ValueError(f"parameter {p.name!r}: {name!r} is not a continuous distribution of scipy.stats")
        if not isinstance(kw, dict):
            raise ValueError(f"parameter {p.name!r}: the keywords of {name!r} must be a mapping, got {kw!r}")
        kw = {str(k): _number(p, f"{name}'s {k}", v) for k, v in kw.items()}
        try:
            dist = family(**kw)
            dist.cdf(p.nominal)
        except TypeError as exc:
            raise ValueError(f"parameter {p.name!r}: scipy.stats.{name}({kw}) is not a distribution ({exc})") from None
        return dist, ["scipy", str(name), kw]
    if hasattr(spec, "cdf"):
        return spec, _scipy_spec(spec)
    raise ValueError(
        f"parameter {p.name!r}: marginal {spec!r} is not 'uniform', ['normal', sd], ['normal', sd, mean], "
        f"['scipy', name, {{keywords}}] or a distribution with a cdf"
    )


def _scipy_spec(dist):
    """The JSON form of a frozen ``scipy.stats`` continuous distribution, ``None`` for another object."""
    family = getattr(dist, "dist", None)
    named = getattr(stats, getattr(family, "name", ""), None)
    if not isinstance(family, stats.rv_continuous) or type(named) is not type(family):
        return None
    names = [s.strip() for s in family.shapes.split(",")] if family.shapes else []
    args = list(getattr(dist, "args", ()))
    if len(args) > len(names) + 2:
        return None
    kw = dict(zip(names + ["loc", "scale"], args))
    kw.update(getattr(dist, "kwds", {}))
    try:
        return ["scipy", family.name, {k: float(v) for k, v in kw.items()}]
    except (TypeError, ValueError):
        return None
