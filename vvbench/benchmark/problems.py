"""The catalog of analysis problems (docs/benchmark.md, section 7) and the :class:`Problem` object.

A problem id is ``REQ[/VARIANT][@CONTROLLER][#REALIZATION]``:

``REQ``
    ``req1``, ``req2`` or ``req3`` (docs/benchmark.md, section 6).
``VARIANT``
    none (the full box, theta free); ``grid72`` (72 members, theta every 5 deg
    from -175 to 180 deg); ``grid1001`` (1001 members, sigma4 evenly spaced
    in [-1, 1]); ``theta=-15deg`` or ``theta=-0.2618`` (rad) or
    ``sigma4=0.5``: one problem with theta fixed (the members of the grids).
``CONTROLLER``
    ``optimal`` (default) or ``initial``.
``REALIZATION``
    ``minimal`` (default), ``paper`` (the 62 repetitions of docs/benchmark.md, section 4) or
    ``folded`` (theta on one period, ``[-pi/2, pi/2]``, 26 repetitions: the same set of systems as
    the whole circle by theta's period; theta free only, see :attr:`Problem.folded`).

Options, after the variant, each ``:OPTION``:

``:loopK``
    Loop at a time: the SISO channel ``(K, K)`` of the transfer (for Req2,
    the input sensitivity of axis K with the other loops closed), K in 1..3.
``:band=LO-HI``
    Another frequency band (rad/s) for an H-infinity requirement, e.g. the
    paper's probabilistic analysis on ``:band=11-12``.

For example ``req2:loop2:band=11-12@initial``.
"""

from __future__ import annotations

import math
import re
from functools import cached_property, lru_cache
from typing import Iterator, Mapping

import numpy as np

from ..lft import LFR, BlockStructure, Parameter
from . import data
from .loop import Gains
from .requirements import REQUIREMENTS
from .spacecraft import REALIZATIONS

CONTROLLERS = ("optimal", "initial")
FAMILIES = ("grid72", "grid1001")
DEFAULT_CONTROLLER = "optimal"
DEFAULT_REALIZATION = "minimal"

#: The analysis problems of the paper (docs/benchmark.md, section 7), optimal gains.
PAPER_PROBLEMS = (
    "req1@optimal",
    "req1/grid72@optimal",
    "req2/grid72@optimal",
    "req2/grid1001@optimal",
    "req2@optimal",
    "req3@optimal",
)

#: The probabilistic analyses of the paper (docs/benchmark.md, sections 7 and 8): Req2 loop at a time.
PROBABILISTIC_PROBLEMS = tuple(
    f"req2:loop{k}{band}@{ctrl}"
    for ctrl, bands in (("optimal", ("", ":band=11-12")), ("initial", (":band=11-12",)))
    for band in bands
    for k in (1, 2, 3)
)

_ID = re.compile(
    r"^(?P<req>req[123])"
    r"(?:/(?P<variant>grid72|grid1001|theta=(?P<theta>[-+]?[0-9.]+(?:e[-+]?[0-9]+)?)(?P<deg>deg)?"
    r"|sigma4=(?P<sigma>[-+]?[0-9.]+(?:e[-+]?[0-9]+)?)))?"
    r"(?P<opts>(?::[A-Za-z0-9=.+\-]+)*)"
    r"(?:@(?P<ctrl>[a-z]+))?"
    r"(?:#(?P<real>[a-z]+))?$"
)


def _grid_members(family: str) -> list[str]:
    if family == "grid72":
        return [f"theta={d}deg" for d in range(-175, 181, 5)]
    if family == "grid1001":
        return [f"sigma4={s:.3f}" for s in np.linspace(-1.0, 1.0, 1001)]
    raise ValueError(f"unknown family {family!r}; expected one of {FAMILIES}")


@lru_cache(maxsize=None)
def _requirement_lft(req: str, controller: str, realization: str, loop: int | None = None) -> LFR:
    L = REQUIREMENTS[req].lft(Gains.named(controller), realization)
    return L if loop is None else L[loop - 1 : loop, loop - 1 : loop]


@lru_cache(maxsize=None)
def _member_lft(req: str, controller: str, realization: str, theta: float, loop: int | None = None) -> LFR:
    return _requirement_lft(req, controller, realization, loop).fix(theta=theta)


def _parse_options(opts: str, req: str, pid: str) -> tuple[int | None, tuple[float, float] | None]:
    loop = band = None
    for opt in [o for o in opts.split(":") if o]:
        lm = re.fullmatch(r"loop([0-9]+)", opt)
        bm = re.fullmatch(r"band=([0-9.eE+]+)-([0-9.eE+]+)", opt)
        if lm:
            loop = int(lm[1])
            if not 1 <= loop <= 3 or REQUIREMENTS[req].inputs != ("T_ext~",):
                raise ValueError(
                    f"option {opt!r} in {pid!r}: loop K in 1..3 exists for the 3x3 requirements req1 and req2"
                )
        elif bm:
            lo, hi = float(bm[1]), float(bm[2])
            if REQUIREMENTS[req].norm != "hinf":
                raise ValueError(f"option {opt!r} in {pid!r}: a band applies to H-infinity requirements only")
            if not 0 <= lo < hi:
                raise ValueError(f"option {opt!r} in {pid!r}: the band must satisfy 0 <= LO < HI, got [{lo}, {hi}]")
            band = (lo, hi)
        else:
            raise ValueError(f"unknown option {opt!r} in {pid!r}; expected ':loopK' or ':band=LO-HI'")
    return loop, band


def problem_ids(*, members: bool = False) -> list[str]:
    """Canonical ids of the catalog: every requirement x variant x controller, and the
    paper's loop-at-a-time problems (:data:`PROBABILISTIC_PROBLEMS`).

    Parameters
    ----------
    members : bool
        List the members of the grid families too (``req2/theta=-15deg@optimal``, ...).

    Returns
    -------
    list of str
        Ids that :func:`problem` accepts.
    """
    out = []
    for ctrl in CONTROLLERS:
        for req in REQUIREMENTS:
            for variant in ("",) + FAMILIES:
                base = req + (f"/{variant}" if variant else "")
                out.append(f"{base}@{ctrl}")
                if members and variant:
                    out.extend(f"{req}/{m}@{ctrl}" for m in _grid_members(variant))
    return out + list(PROBABILISTIC_PROBLEMS)


def problem(pid: str, *, realization: str | None = None) -> "Problem":
    """The problem of id ``pid`` (module docstring for the grammar).

    Examples
    --------
    >>> p = problem("req2/grid72@initial")
    >>> p.id, p.is_family, len(p.members)
    ('req2/grid72@initial', True, 72)
    >>> problem("req2/theta=-15deg").fixed["theta"] == math.radians(-15)
    True
    """
    if not isinstance(pid, str):
        raise ValueError(f"a problem id is a string, got {pid!r}")
    m = _ID.match(pid.strip())
    if not m:
        raise ValueError(
            f"unknown problem id {pid!r}; expected REQ[/grid72|/grid1001|/theta=VAL[deg]|/sigma4=VAL]"
            f"[:loopK][:band=LO-HI][@optimal|@initial][#minimal|#paper|#folded] with REQ in {list(REQUIREMENTS)}, "
            f"e.g. 'req2/grid72@initial'"
        )
    ctrl = m["ctrl"] or DEFAULT_CONTROLLER
    if ctrl not in CONTROLLERS:
        raise ValueError(f"unknown controller {ctrl!r} in {pid!r}; expected one of {CONTROLLERS}")
    real = m["real"] or realization or DEFAULT_REALIZATION
    if realization is not None and m["real"] and m["real"] != realization:
        raise ValueError(f"problem id {pid!r} names realization {m['real']!r} but {realization!r} was asked")
    if real not in REALIZATIONS:
        raise ValueError(f"unknown realization {real!r}; expected one of {REALIZATIONS}")
    variant = m["variant"]
    if real == "folded" and variant is not None:
        raise ValueError(f"realization 'folded' in {pid!r} describes theta free on one period; a variant that "
                         f"fixes theta ({variant!r}) takes the minimal realization")
    theta = None
    if m["theta"] is not None:
        theta = float(m["theta"])
        theta = math.radians(theta) if m["deg"] else theta
        variant = f"theta={m['theta']}{m['deg'] or ''}"
    elif m["sigma"] is not None:
        sigma = float(m["sigma"])
        if not -1 <= sigma <= 1:
            raise ValueError(f"sigma4 = {sigma} in {pid!r} is outside [-1, 1]")
        theta = 4.0 * math.atan(sigma)
        variant = f"sigma4={m['sigma']}"
    if theta is not None:
        data.PARAMETERS_BY_NAME["theta"].check(theta)
    loop, band = _parse_options(m["opts"] or "", m["req"], pid)
    return Problem(m["req"], ctrl, real, variant, theta, loop=loop, band=band)


class Problem:
    """One analysis problem: a requirement of the loop over a parameter box.

    Do not build directly; use :func:`vvbench.problem`.

    Attributes
    ----------
    id : str
        Canonical id (``#minimal`` omitted).
    requirement, controller, realization : str
    bound : float or None
        1 (Req1), 1.5 (Req2), None (Req3: reported as a value).
    norm : {"hinf", "h2"}
    band : (float, float) or None
        Frequency band of the analysis (rad/s).
    fixed : dict
        Parameters held fixed (theta of a grid member), physical values.
    """

    def __init__(self, req: str, controller: str, realization: str, variant: str | None, theta: float | None,
                 *, loop: int | None = None, band: tuple[float, float] | None = None):
        self.requirement = req
        self.controller = controller
        self.realization = realization
        self.variant = variant
        self.loop = loop
        self._theta = theta
        self._req = REQUIREMENTS[req]
        self.bound = self._req.bound
        self.norm = self._req.norm
        self.band = self._req.band if band is None else (float(band[0]), float(band[1]))
        self.fixed = {} if theta is None else {"theta": float(theta)}
        self._band_option = band
        self._options = (f":loop{loop}" if loop else "") + (f":band={band[0]:g}-{band[1]:g}" if band else "")
        tail = f"@{controller}" + ("" if realization == DEFAULT_REALIZATION else f"#{realization}")
        self.id = req + (f"/{variant}" if variant else "") + self._options + tail

    def __repr__(self) -> str:
        return f"<Problem {self.id}: {self._req.title}, {self.norm}, bound {self.bound}, band {self.band}>"

    def __eq__(self, other) -> bool:
        return isinstance(other, Problem) and other.id == self.id

    def __hash__(self) -> int:
        return hash(self.id)

    # ------------------------------------------------------------- structure
    @property
    def description(self) -> str:
        what = {None: "the full box (theta free)"}.get(self.variant, None)
        if self.is_family:
            what = f"the family {self.variant} ({len(self._member_ids)} values of theta)"
        elif self.fixed:
            what = f"theta fixed at {math.degrees(self.fixed['theta']):.4g} deg"
        extra = "" if not self.loop else f"; loop at a time: channel ({self.loop}, {self.loop})"
        if self.band != self._req.band:
            extra += f"; band [{self.band[0]:g}, {self.band[1]:g}] rad/s"
        return f"{self._req.description}; {self.controller} gains; {what}{extra}"

    @property
    def is_family(self) -> bool:
        return self.variant in FAMILIES

    @cached_property
    def _member_ids(self) -> list[str]:
        if not self.is_family:
            return []
        tail = self.id.split("@", 1)[1]
        return [f"{self.requirement}/{m}{self._options}@{tail}" for m in _grid_members(self.variant)]

    @property
    def members(self) -> tuple["Problem", ...]:
        """The members of a grid family (theta fixed in each); ``()`` otherwise."""
        return tuple(problem(i) for i in self._member_ids)

    @property
    def member_ids(self) -> tuple[str, ...]:
        return tuple(self._member_ids)

    @property
    def folded(self) -> "Problem | None":
        """The same problem on one period of theta (realization ``"folded"``), or None.

        theta has period pi (:attr:`vvbench.Parameter.period`; docs/benchmark.md,
        section 2), so over ``[-pi/2, pi/2]`` the closed loop takes the same
        values as over the whole circle: a bound over the folded problem's box
        holds over this one's, and its LFR has 26 repetitions instead of 34.
        None when theta is fixed (a member or a family) or the problem is
        already folded.
        """
        if self.variant is not None or self.realization == "folded":
            return None
        # built directly: the id writes a band to 6 digits, the folded problem keeps it exactly
        return Problem(self.requirement, self.controller, "folded", None, None, loop=self.loop,
                       band=self._band_option)

    @property
    def lft(self) -> LFR:
        """The uncertain transfer as an LFR over the problem's parameters (theta closed for a member)."""
        if self._theta is not None:
            return _member_lft(self.requirement, self.controller, self.realization, self._theta, self.loop)
        return _requirement_lft(self.requirement, self.controller, self.realization, self.loop)

    @property
    def structure(self) -> BlockStructure:
        """Block structure of the uncertainty (repeated real scalars, normalized to [-1, 1])."""
        return self.lft.structure

    @property
    def parameters(self) -> tuple[Parameter, ...]:
        """The free parameters, in the benchmark's order, each with its repetitions in :attr:`lft`."""
        by = {p.name: p for p in self.lft.parameters}
        return tuple(by[n] for n in data.PARAMETER_NAMES if n in by)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def shape(self) -> tuple[int, int]:
        return self.lft.shape

    # ------------------------------------------------------------ evaluation
    def _strip_fixed(self, values):
        """Drop fixed parameters from ``values`` (allowed only at their fixed value)."""
        if values is None:
            return {}
        if isinstance(values, Mapping):
            out = dict(values)
            for k, v in self.fixed.items():
                if k in out:
                    given = np.asarray(out.pop(k), dtype=float)
                    if np.any(np.abs(given - v) > 1e-9 * max(1.0, abs(v))):
                        raise ValueError(
                            f"parameter {k!r} is fixed at {v!r} in problem {self.id!r}, got {given!r}"
                        )
            return out
        if hasattr(values, "columns"):
            return self._strip_fixed({c: values[c].to_numpy() for c in values.columns})
        if isinstance(values, (list, tuple)) and all(v is None or isinstance(v, Mapping) for v in values):
            return [self._strip_fixed(v) for v in values]
        raise ValueError(f"parameter values must be a dict, a sequence of dicts or a DataFrame, got {values!r}")

    def freqresp(self, values=None, w=None, *, method: str = "solve", max_cond: float | None = None) -> np.ndarray:
        """Exact frequency response at physical parameter values.

        Parameters
        ----------
        values : dict, sequence of dicts or DataFrame
            Physical values (theta in rad); missing names are nominal.
        w : array_like
            Frequencies, rad/s.

        Returns
        -------
        complex ndarray
            ``(len(w), n_out, n_in)`` for one point (a dict of scalars),
            ``(N, len(w), n_out, n_in)`` for a batch.  Req1 and Req3 are
            normalized as in docs/benchmark.md, section 6, Req2 is the plain input
            sensitivity.
        """
        if w is None:
            raise ValueError("freqresp needs the frequencies w (rad/s)")
        return self.lft.freqresp(self._strip_fixed(values), w, method=method, max_cond=max_cond)

    def gain(self, values=None, w=None) -> np.ndarray:
        """Largest singular value of the response at each frequency (same leading shape)."""
        H = self.freqresp(values, w)
        return np.linalg.svd(H, compute_uv=False)[..., 0]

    def statespace(self, values=None):
        """The transfer at one parameter point, as a ``control.StateSpace``."""
        return self.lft.statespace(self._strip_fixed(values))

    def _abcd(self, values):
        return self.lft.statespace_batch(self.lft._deltas_from(self._strip_fixed(values)))

    def spectral_abscissa(self, values=None) -> np.ndarray:
        """Largest real part of the closed-loop poles at each point (< 0: stable)."""
        A = self._abcd(values)[0]
        return np.linalg.eigvals(A).real.max(axis=-1)

    def _single(self, values) -> bool:
        return values is None or (isinstance(values, Mapping) and all(np.ndim(v) == 0 for v in values.values()))

    def h2norm(self, values=None) -> np.ndarray | float:
        """Exact H2 norm (Gramian, Zhou et al. 1996, sec. 4.6) at each point; ``inf`` where unstable."""
        from ..numerics import h2_norm, is_stable

        A, B, C, D = self._abcd(values)
        out = np.full(len(A), np.inf)
        stable = np.atleast_1d(is_stable(A))
        for k in np.flatnonzero(stable):
            if not np.any(D[k]):
                out[k] = h2_norm(A[k], B[k], C[k])
        return float(out[0]) if self._single(values) else out

    def hinfnorm(self, values=None, band: tuple[float, float] | None = None):
        """Exact H-infinity norm on the problem's band at each point, with its frequency.

        Bruinsma and Steinbuch's algorithm from the modal start
        (:func:`vvbench.numerics.hinf_norm_batch`); ``(inf, nan)`` where the
        closed loop is unstable.

        Returns
        -------
        peak, frequency : float or (N,) arrays
        """
        from ..numerics import hinf_norm_batch

        if self.norm != "hinf":
            raise ValueError(f"problem {self.id!r} is an {self.norm} problem; use h2norm")
        band = self.band if band is None else band
        peaks, freqs = hinf_norm_batch(*self._abcd(values), band=band, unstable="inf")
        if self._single(values):
            return float(peaks[0]), float(freqs[0])
        return peaks, freqs

    def value(self, values=None, frequency: float | None = None) -> float:
        """The exact value a witness achieves.

        For an H-infinity requirement: the largest singular value of the
        response at ``frequency`` (which must lie in the band), ``inf`` where
        the closed loop is unstable.  For the H2 requirement: the H2 norm
        (``frequency`` ignored).
        """
        if values is not None and not isinstance(values, Mapping):
            raise ValueError(f"a witness is one parameter point (a dict), got {type(values).__name__}")
        if self.norm == "h2":
            return float(self.h2norm(values or {}))
        if frequency is None:
            raise ValueError(f"problem {self.id!r} is an H-infinity problem: the witness needs a frequency")
        f = float(frequency)
        lo, hi = self.band
        if not (lo - 1e-9 <= f <= hi * (1 + 1e-9)):
            raise ValueError(f"frequency {f!r} rad/s is outside the band [{lo}, {hi}] of problem {self.id!r}")
        if self.spectral_abscissa(values or {})[0] >= 0:
            return math.inf
        return float(self.gain(values or {}, [f])[0])

    # ------------------------------------------------------------ the box
    def nominal(self) -> dict[str, float]:
        return {p.name: p.nominal for p in self.parameters}

    def normalize(self, values) -> np.ndarray:
        """(N, k) normalized values in [-1, 1] of physical values, in :attr:`parameter_names` order."""
        return self.lft._deltas_from(self._strip_fixed(values))

    def denormalize(self, deltas) -> list[dict[str, float]]:
        """Physical values of normalized points ``(N, k)`` (or one point ``(k,)``)."""
        d = np.atleast_2d(np.asarray(deltas, dtype=float))
        ps = self.parameters
        if d.shape[1] != len(ps):
            raise ValueError(f"expected {len(ps)} normalized values per point ({self.parameter_names}), got {d.shape[1]}")
        return [{p.name: float(p.denormalize(x)) for p, x in zip(ps, row)} for row in d]

    def vertices(self) -> Iterator[dict[str, float]]:
        """The corners of the box (physical values)."""
        import itertools

        ps = self.parameters
        for corner in itertools.product(*[(p.low, p.high) for p in ps]):
            yield dict(zip((p.name for p in ps), corner))
