"""``montecarlo``: random sampling of the parameter box, with exact norms per sample.

Each sample's value is the exact norm of the requirement there
(:class:`vvbench.analysis.Evaluator`: Bruinsma-Steinbuch band norm for H-infinity,
Gramian H2 norm), so the worst sample is a verified lower bound of the worst
case.  The probability that the requirement is violated (value > bound) gets
the Clopper-Pearson interval (Clopper and Pearson, "The use of confidence or
fiducial limits illustrated in the case of the binomial", Biometrika 26(4),
1934): with ``k`` violations in ``n`` samples and ``alpha = 1 - confidence``,

    lower = Beta^-1(alpha / 2; k, n - k + 1)    (0 if k = 0)
    upper = Beta^-1(1 - alpha / 2; k + 1, n - k)    (1 if k = n).

An unstable sample is a violation with value ``inf`` (never a bound).

Variants (the harness builds analyzers with no arguments, so a variant is a
subclass setting class attributes):

``montecarlo``
    independent uniform samples of the physical parameters on the box
    (theta uniform in angle, not in ``sigma4 = tan(theta / 4)``);
``montecarlo-lhs``
    Latin hypercube samples (McKay, Beckman and Conover, Technometrics 21(2),
    1979; :class:`scipy.stats.qmc.LatinHypercube`) of the same distribution,
    one design per chunk of samples.  The interval treats them as
    independent; LHS never has more than ``n / (n - 1)`` times the variance of
    independent sampling (Owen, "Monte Carlo variance of scrambled net
    quadrature", SIAM J. Numer. Anal. 34(5), 1997), so it stays honest;
``montecarlo-normal``
    independent normals centred on the nominal values with standard
    deviation a sixth of the range, truncated to the box.

Another variant is a subclass with its own ``name`` and the class attributes
``distribution`` (``"uniform"`` or ``"normal"``) and ``design`` (``"random"``
or ``"lhs"``).  The probability is that of violating the whole requirement
(e.g. ``||S||_inf > 1.5`` for the 3x3 input sensitivity), not the paper's
loop-at-a-time probabilities (docs/benchmark.md, section 7).

On a family (a theta grid) every member is sampled in turn, a chunk each,
until the budget ends; each member gets its own result and interval, and the
family an interval for theta uniform over the grid, pooled over the rounds
in which every member drew a full chunk.
"""

from __future__ import annotations

import json

import numpy as np
from scipy import stats
from scipy.stats import qmc

from vvbench import Analyzer, ProbabilityBounds, Result, hookimpl
from vvbench.analysis import Best, Clock, Evaluator, check_choice, family_result
from vvbench.lft import Distribution, check_marginals

CONFIDENCE = 0.95
CHUNK = 64  # samples per evaluation batch of a problem
FAMILY_CHUNK = 8  # samples per member and round on a family


def clopper_pearson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Two-sided Clopper-Pearson interval of a binomial proportion (module docstring).

    >>> clopper_pearson(0, 10)[0], round(clopper_pearson(0, 10)[1], 4)
    (0.0, 0.3085)
    """
    if not 0 <= k <= n or n < 1:
        raise ValueError(f"need 0 <= k <= n and n >= 1, got k={k}, n={n}")
    alpha = 1.0 - confidence
    lo = 0.0 if k == 0 else float(stats.beta.ppf(alpha / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1 - alpha / 2, k + 1, n - k))
    return lo, hi


class Sampler:
    """Draws normalized points of a problem's box from a distribution of the physical values.

    Parameters
    ----------
    problem
        Has ``parameters`` (each with ``low``, ``high``, ``nominal``, ``normalize``).
    distribution : {"uniform", "normal"}
    design : {"random", "lhs"}
    rng : numpy.random.Generator
    marginals : dict or None
        In the JSON of :class:`vvbench.lft.Distribution` (overrides ``distribution``).
    shared : dict or None
        Distributions built already, by parameters and marginals: the members
        of a family, whose parameters are the same, build theirs once
        (freezing a ``scipy.stats`` distribution costs about a millisecond:
        seven per member of a 1001-member grid took more than the default
        suite's 5 s).
    """

    def __init__(self, problem, distribution: str, design: str, rng, marginals=None, shared=None):
        if distribution not in ("uniform", "normal") or design not in ("random", "lhs"):
            raise ValueError(f"unknown sampling {distribution!r}/{design!r}")
        self.params = problem.parameters
        self.distribution, self.design, self.rng = distribution, design, rng
        self.given = bool(marginals)
        if distribution == "normal":  # truncated normals around the nominal values, sd = range / 6
            marginals = {p.name: ["normal", (p.high - p.low) / 6.0] for p in self.params}
        key = (tuple(self.params), json.dumps(marginals, sort_keys=True, default=repr))
        shared = {} if shared is None else shared
        if key not in shared:
            shared[key] = Distribution(tuple(self.params), marginals)
        #: the marginals, in the JSON of vvbench.lft.Distribution (the same as prob-mu's)
        self.marginals = shared[key]

    @property
    def label(self) -> str:
        if self.given:
            what = self.marginals.label
        else:
            what = "uniform" if self.distribution == "uniform" else "truncated normal (sd = range / 6)"
        return what + (", Latin hypercube" if self.design == "lhs" else "")

    def __call__(self, n: int) -> np.ndarray:
        k = len(self.params)
        if self.design == "lhs" and k:
            u = qmc.LatinHypercube(d=k, seed=self.rng).random(n)
        else:
            u = self.rng.random((n, k))
        cols = []
        for j, p in enumerate(self.params):
            x = self.marginals.marginals[p.name].quantile(u[:, j])
            cols.append(np.atleast_1d(p.normalize(np.clip(x, p.low, p.high))))
        return np.stack(cols, axis=1) if cols else np.zeros((n, 0))


class Campaign:
    """Samples of one problem: counts, violations, unstable samples, the worst finite one."""

    def __init__(self, problem, sampler):
        self.problem, self.sampler = problem, sampler
        self.evaluate = Evaluator(problem)
        self.best = Best()
        self.n = self.violations = self.unstable = 0
        self.history = []  # (samples, violations) per chunk

    def run(self, m: int):
        """Draw and evaluate ``m`` samples."""
        d = self.sampler(m)
        vals, freqs = self.evaluate(d)
        self.n += m
        self.unstable += int(np.sum(~np.isfinite(vals)))
        k = 0 if self.problem.bound is None else int(np.sum(vals > self.problem.bound))
        self.violations += k
        self.history.append((m, k))
        self.best.update(d, vals, freqs)

    def probability(self) -> ProbabilityBounds | None:
        if self.problem.bound is None or self.n == 0:
            return None
        lo, hi = clopper_pearson(self.violations, self.n)
        return ProbabilityBounds(lo, hi, confidence=CONFIDENCE, distribution=self.sampler.label)

    def messages(self) -> list[str]:
        p = self.problem
        out = [f"{self.n} samples ({self.sampler.label}); {self.unstable} unstable "
               "(value inf, counted as violations)"]
        if p.bound is not None:
            pr = self.probability()
            out.append(f"{self.violations} violations (value > {p.bound}); P(violation) in "
                       f"[{pr.lower:.4g}, {pr.upper:.4g}] at {CONFIDENCE:.0%} (Clopper-Pearson)")
        else:
            out.append("no bound on this requirement: no probability of violation")
        return out

    def result(self, extra=()) -> Result:
        return self.best.result(self.problem, probability=self.probability(), evaluations=self.n,
                                messages=self.messages() + list(extra))


class MonteCarlo(Analyzer):
    """Monte Carlo sampling of the box with exact norms; worst sample and P(violation).

    Parameters
    ----------
    distribution : {"uniform", "normal"}
        Distribution of the physical parameters: uniform on the box, or
        truncated normals around the nominal values (sd = range / 6).
    design : {"random", "lhs"}
        Independent draws, or Latin hypercube designs (McKay, Beckman and
        Conover, *Technometrics* 21, 1979).
    marginals : dict or None
        Marginals of the parameters in the JSON of
        :class:`vvbench.lft.Distribution` (e.g. ``{"JBxx": ["normal", 5.0]}``,
        the others uniform), drawn by inversion of their truncated cdfs;
        given with the same value as ``prob-mu``'s, the two rows bound the
        same probability and are compared.  Exclusive with
        ``distribution="normal"``.
    """

    name = "montecarlo"
    description = ("Monte Carlo, uniform on the box: exact band / H2 norm per sample; worst sample "
                   "as lower bound, 95 % Clopper-Pearson interval of P(violation)")

    def __init__(self, distribution="uniform", design="random", marginals=None):
        check_choice("distribution", distribution, ("uniform", "normal"))
        check_choice("design", design, ("random", "lhs"))
        check_marginals(marginals)
        if marginals and distribution != "uniform":
            raise ValueError(f"give either distribution={distribution!r} or marginals, not both")
        self.distribution = distribution
        self.design = design
        self.marginals = {} if marginals is None else marginals

    def supports(self, problem) -> bool:
        return problem.norm in ("hinf", "h2")

    def check(self, problem) -> None:
        """The marginals name parameters of ``problem`` (of its members, on a family: they share their
        free parameters) and put mass on their ranges."""
        target = problem.members[0] if problem.is_family else problem
        Distribution(tuple(target.parameters), dict(self.marginals))

    def run(self, problem, budget) -> Result:
        clock = Clock(budget)
        rng = np.random.default_rng(budget.seed)
        targets = list(problem.members) if problem.is_family else [problem]
        shared = {}
        campaigns = [Campaign(t, Sampler(t, self.distribution, self.design, rng, self.marginals, shared))
                     for t in targets]
        chunk = FAMILY_CHUNK if problem.is_family else CHUNK
        spent, going = 0, True
        while going:
            for c in campaigns:
                m = int(min(chunk, clock.left(spent)))
                if m < 1:
                    going = False
                    break
                c.run(m)
                spent += m
        rate = clock.rate(spent, "samples")
        if not problem.is_family:
            return campaigns[0].result([rate])
        reached = [c for c in campaigns if c.n]
        members = {c.problem.id: c.result() for c in reached}
        msgs = [f"sampled {len(reached)} of {len(campaigns)} members", rate]
        probability = None
        rounds = _full_rounds(campaigns, chunk)
        if problem.bound is not None and rounds:
            n = sum(m for c in campaigns for m, _ in c.history[:rounds])
            k = sum(v for c in campaigns for _, v in c.history[:rounds])
            lo, hi = clopper_pearson(k, n)
            label = campaigns[0].sampler.label + f", theta uniform over the {len(campaigns)} grid values"
            probability = ProbabilityBounds(lo, hi, confidence=CONFIDENCE, distribution=label)
            msgs.append(f"{k} violations in the {n} samples of {rounds} full rounds; P(violation) "
                        f"in [{lo:.4g}, {hi:.4g}] at {CONFIDENCE:.0%} (Clopper-Pearson)")
        elif problem.bound is not None:
            msgs.append("no full round over the members: no family probability (see members)")
        return family_result(problem, members, msgs, probability=probability)


def _full_rounds(campaigns, chunk) -> int:
    """Leading rounds in which every member drew a full chunk (equal allocation over the grid).

    Pooled over such rounds the sample is stratified with equal allocation, whose
    proportion estimate has no more variance than independent sampling of the
    grid (Cochran, *Sampling Techniques*, 3rd ed., 1977, sec. 5.6).
    """
    full = [next((i for i, (m, _) in enumerate(c.history) if m != chunk), len(c.history))
            for c in campaigns]
    return min(full, default=0)


class MonteCarloLHS(MonteCarlo):
    """Monte Carlo with Latin hypercube designs of the uniform distribution (parameters as
    :class:`MonteCarlo`, another default design)."""

    name = "montecarlo-lhs"
    description = "Monte Carlo, Latin hypercube on the box (uniform), exact norms, Clopper-Pearson"

    def __init__(self, distribution="uniform", design="lhs"):
        super().__init__(distribution, design)


class MonteCarloNormal(MonteCarlo):
    """Monte Carlo with independent truncated normals around the nominal values (parameters
    as :class:`MonteCarlo`, another default distribution)."""

    name = "montecarlo-normal"
    description = ("Monte Carlo, truncated normals (nominal, sd = range / 6), exact norms, "
                   "Clopper-Pearson")

    def __init__(self, distribution="normal", design="random"):
        super().__init__(distribution, design)


@hookimpl
def vvbench_analyzers():
    return [MonteCarlo, MonteCarloLHS, MonteCarloNormal]
