"""Certified upper bounds of mixed mu and of the worst-case gain.

Two methods, both returning a :class:`~vvbench.mu.certificate.Certificate`
whose value is recomputed from the scalings (never an SDP objective):

- ``"osborne"``: per-block diagonal balancing (:mod:`vvbench.mu.balance`;
  Osborne, J. ACM 7, 1960, in the block form of Packard & Doyle, Automatica
  29(1), 1993, sec. 9), ``D = diag(d_i^2 I)``, ``G = 0``;
- ``"dg"`` (and ``"d"``: the same with ``G = 0``): the LMI bound of Fan, Tits
  & Doyle (1991) / Young (1993) with full Hermitian ``D_i``, ``G_i`` on
  repeated real scalars, solved by :class:`DGProblem` (by default with the
  interior point method of :mod:`vvbench.mu.ipm` on the affine basis of
  :mod:`vvbench.mu.lmi_basis`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._core import check_matrix, check_structure, herm
from .balance import channel_scaling, osborne_certificate, scaling_vectors
from .certificate import Certificate, certified_value, make_certificate
from .clarabel_sdp import ClarabelSDP
from .ipm import ipm_blocks, sdp_ipm, single_thread_blas
from .lmi_basis import LMIBasis

#: A gain problem whose nominal gain is below this is solved at scale 1 (:meth:`DGProblem._gain_scale`).
#: The solvers stop at ``|p - d| / (1 + |p| + |d|) <= 1e-4`` with the objective ``gamma^2``: below
#: ``gamma = 0.1`` that tolerance exceeds 1 % of ``gamma^2``, above it the solve is left as it is.
SMALL_GAIN = 0.1


@dataclass(frozen=True)
class UpperBound:
    """A certified upper bound.

    Attributes
    ----------
    value : float
        ``beta`` with ``mu(M) <= beta`` (or ``gamma`` bounding the worst-case
        gain); equal to ``certificate.value``.
    certificate : Certificate
        The scalings; :func:`~vvbench.mu.check_certificate` re-verifies them.
    status : str
        How it was obtained: ``"osborne"``, or the last solver status.
    method : str
    """

    value: float
    certificate: Certificate
    status: str
    method: str


class DGProblem:
    """The D-G scaling SDP of one structure, set up once and solved per frequency.

    Parameters
    ----------
    structure : BlockStructure
    n_out, n_in : int
        Performance channels: non-zero for the worst-case gain (skewed mu).
    use_g : bool
        False gives the D-only bound (``G = 0``), cheaper and still certified.
    solver : str
        ``"ipm"`` (default): the primal-dual interior point method of
        :mod:`vvbench.mu.ipm` on the complex Hermitian LMI, no cvxpy (tens
        of milliseconds on the 18-repetition benchmark structure);
        ``"clarabel-direct"``: the same SDP handed to Clarabel without cvxpy;
        ``"cvxpy-clarabel"`` or any cvxpy solver name (``"CLARABEL"``,
        ``"SCS"``, ...): the reference formulation of
        :mod:`vvbench.mu.reference`, compiled once (DPP), which the fast
        solvers are tested against.  SCS's first-order answers are too
        coarse for a tight certificate here.
    solver_opts : dict, optional
        ``"ipm"``: ``tol`` (relative duality gap and infeasibilities, default
        1e-4) and ``max_iter``; ``"clarabel-direct"``: Clarabel settings; cvxpy: passed
        to ``Problem.solve``.
    fallback : bool
        Where the IPM breaks down on a gain problem, solve the same SDP with
        Clarabel (default).  Ten times slower on the benchmark's full set
        (15 to 18 s a solve against 1.5 s): a branch and bound that would
        rather split the box than wait turns it off, and gets the Osborne
        bound instead.

    Notes
    -----
    Fan, Tits & Doyle (1991); Young (1993).  The LMI
    ``N^H Dl N + j(G N - N^H G^H) - Dr <= 0`` is linear in the scalings with
    coefficients ``N^H E_k N`` (``E_k`` a basis of the admissible ``Dl``) and
    ``j(F_k N - N^H F_k^H)`` (a basis of ``G``), computed in numpy at each
    frequency (:class:`~vvbench.mu.lmi_basis.LMIBasis`).
    For mu the LMI is homogeneous in ``beta``: a feasibility problem in
    ``N = S M S^-1 / beta`` with ``D >= I``, bisected by :meth:`upper_bound`.
    For the worst-case gain the objective is ``gamma^2`` itself (one solve).
    Whatever the solver, the value returned is the one the scalings certify.
    """

    _FAST = ("ipm", "clarabel-direct")

    def __init__(self, structure, n_out: int = 0, n_in: int = 0, use_g: bool = True,
                 solver: str = "ipm", solver_opts: dict | None = None, fallback: bool = True):
        self.fallback = bool(fallback)
        self.structure = check_structure(structure)
        self.n_out, self.n_in = int(n_out), int(n_in)
        self.kind = "gain" if (n_out or n_in) else "mu"
        self.use_g = bool(use_g)
        self.solver = "CLARABEL" if solver == "cvxpy-clarabel" else solver
        self.solver_opts = dict(solver_opts or {})
        self._floor = 1e-6 if self.kind == "gain" else 1.0
        if self.solver in self._FAST:
            self._basis = LMIBasis(self.structure, self.n_out, self.n_in, self.use_g)
            if self.solver == "clarabel-direct":
                self._clarabel = ClarabelSDP(self._basis, self._floor, self.solver_opts)
        else:
            # cvxpy is imported by the reference formulation only, off the analyzers' path
            from .reference import ReferenceSDP, installed_solvers

            if self.solver not in installed_solvers():
                raise ValueError(f"solver must be 'ipm', 'clarabel-direct', 'cvxpy-clarabel' or an "
                                 f"installed cvxpy solver {installed_solvers()}, got {solver!r}")
            self._reference = ReferenceSDP(self.structure, self.n_out, self.n_in, self.use_g)

    def _solve(self, N, d=None, floor_scale=1.0):
        """One SDP solve at the pre-scaled matrix ``N``: ``(D, G, status)``, ``D`` None on failure.

        ``d`` (gain, IPM only): per-block size of the pre-scaling, see :meth:`_solve_ipm`.
        ``floor_scale``: the floor ``D >= floor I`` times this (a gain problem solved at another
        scale, :meth:`_gain_bound`; the cvxpy reference keeps its own).
        """
        if self.solver == "ipm":
            return self._solve_ipm(N, d=d, floor_scale=floor_scale)
        if self.solver == "clarabel-direct":
            x, status, _ = self._clarabel.solve(N, floor_scale)
            if not np.all(np.isfinite(x)) or x.size != self._basis.n:
                return None, None, status
            D, G = self._basis.scalings(x)
            return D, G, status
        return self._reference.solve(N, self.solver, self.solver_opts)

    def _solve_ipm(self, N, d=None, floor_scale=1.0):
        """The SDP by the interior point method, from ``D = I`` shifted into the cone.

        With ``d`` (gain), a small trace weight prefers, among near-optimal
        scalings, a small ``D`` in the coordinates of ``M``.
        """
        B = self._basis
        C, A = B.matrices(N)
        c = B.objective()
        if self.kind == "gain" and d is not None:
            # Among (near-)optimal scalings, prefer a small D in M's coordinates:
            # the certificate's rounding margin grows with ||Dl|| there.
            d2 = np.asarray(d[:-1]) ** 2
            c = c + B.trace_weights(self.solver_opts.get("d_weight", 1e-6) * d2
                                    / max(1.0, d2.max()))
        blocks = ipm_blocks(B, C, A, self._floor * floor_scale, N)
        D0 = [np.eye(b.rows if b.is_scalar else 1) for b in self.structure]
        x0 = B.coordinates(D0, [None] * len(self.structure), t=1 + np.linalg.norm(N, 2) ** 2)
        S0 = [b.value(x0) for b in blocks]
        for k, Sk in enumerate(S0):  # an infeasible start: shift into the cone
            lam = np.linalg.eigvalsh(Sk)[0]
            scale = 1.0 if k else max(1.0, np.linalg.norm(Sk, 2) * 1e-2)
            if lam < 1e-2 * scale:
                S0[k] = Sk + (1e-2 * scale - lam) * np.eye(len(Sk))
        # 1e-4 and not tighter: the scalings only need to certify a value, which the certificate
        # step then computes exactly from them; the bound is about 5e-5 (relative) above the optimum at
        # most, while the IPM's last iterations to 1e-6 cost a third of a solve and often end
        # "numerical" on the full sets (then Clarabel, 10x slower).  Less centred than the optimum,
        # the scalings also hold on longer frequency intervals: on three Req2 angle boxes
        # 28-31 -> 10-16 solves a cover, 40-81 s -> 8-10 s (tol 1e-6 -> 1e-4, measured).
        opts = {"tol": 1e-4, "max_iter": 60}
        opts.update({k: v for k, v in self.solver_opts.items() if k != "d_weight"})
        with single_thread_blas():
            x, info = sdp_ipm(blocks, c, x0, S0=S0, **opts)
        if not np.all(np.isfinite(x)):
            return None, None, info["status"]
        D, G = B.scalings(x)
        return D, G, info["status"]

    def _unscale(self, D, G, scaling, beta=1.0):
        """Scalings of the pre-scaled (and 1/beta-scaled) matrix -> of M.

        With ``N = T M T^-1``, ``T = diag(t)`` per block, the congruence by
        ``T`` turns the LMI in N into the LMI in M with ``T D T`` and ``T G T``.
        """
        TT = [np.outer(t, t) if np.size(t) > 1 else np.asarray(t).reshape(()) ** 2 for t in scaling]
        D = [Di * tt for Di, tt in zip(D, TT)]
        G = [None if Gi is None else Gi * tt * beta for Gi, tt in zip(G, TT)]
        return D, G

    def at_level(self, M, level: float) -> UpperBound:
        """Scalings from one SDP solve at the level ``level`` (mu only).

        One step of the bisection of :meth:`upper_bound`: the LMI of
        ``M / level`` (Fan, Tits & Doyle 1991), without the search for the
        smallest level.  Scalings feasible at ``level`` keep a margin at any
        larger value, which is what a frequency-interval certificate needs
        (:func:`~vvbench.mu.certified_interval`): a robust stability proof
        asks for ``mu < 1``, not for the smallest bound.

        Returns
        -------
        UpperBound
            The value the scalings certify (``inf`` when the solve found
            none); it may exceed ``level`` when the LMI is infeasible there.
        """
        if self.kind != "mu":
            raise ValueError("at_level is for mu problems (n_out = n_in = 0); the gain problem "
                             "minimizes its level in one solve (upper_bound)")
        level = float(level)
        if not (math.isfinite(level) and level > 0):
            raise ValueError(f"level must be a finite positive number, got {level!r}")
        M = check_matrix(M, self.structure, 0, 0, stack=False)
        scaling = channel_scaling(M, self.structure, 0, 0)
        sz, sw = scaling_vectors(self.structure, scaling, 0, 0)
        c, status = self._at_level(M, sz[:, None] * M / sw[None, :], scaling, level)
        method = "dg" if self.use_g else "d"
        if c is not None:
            return UpperBound(c.value, c, str(status), method)
        c = Certificate(self.structure, tuple(np.eye(b.rows if b.is_scalar else 1, dtype=complex)
                                              for b in self.structure),
                        (None,) * len(self.structure), math.inf, "mu", 0, 0, {"method": method})
        return UpperBound(math.inf, c, str(status), method)

    def _at_level(self, M, N0, scaling, level):
        """One mu SDP at ``level`` on the pre-scaled ``N0``: ``(certificate of M or None, status)``."""
        D, G, status = self._solve(N0 / level)
        if D is None:
            return None, status
        D, G = self._unscale(D, G, scaling, level)
        try:
            return make_certificate(M, self.structure, D, G, "mu", method="dg" if self.use_g else "d",
                                    level=level), status
        except (ValueError, np.linalg.LinAlgError):
            return None, status

    def _prescale(self, M):
        """The channel-wise Osborne balancing of ``M`` and the balanced matrix.

        Returns
        -------
        scaling : list of ndarray
            Per block, the scales of :func:`~vvbench.mu.channel_scaling`.
        N0 : ndarray
            ``T M T^-1``: the matrix the SDP is solved for (better
            conditioned; its scalings map back by :meth:`_unscale`).
        d : ndarray
            Per block the root-mean-square scale, then 1 for the performance
            block: the IPM's preference of small D in M's coordinates.
        """
        scaling = channel_scaling(M, self.structure, self.n_out, self.n_in)
        sz, sw = scaling_vectors(self.structure, scaling, self.n_out, self.n_in)
        N0 = sz[:, None] * M / sw[None, :]
        d = np.array([np.sqrt(np.mean(t**2)) for t in scaling] + [1.0])
        return scaling, N0, d

    def _direct(self) -> bool:
        """Whether the gain scalings are certified as solved, without a common-factor search.

        The IPM's gain scalings are optimal for the fixed performance scaling,
        so they need no search for the best common factor of (D, G)
        (:func:`~vvbench.mu.certificate.make_certificate`); the Osborne
        candidate and that search are then only a fallback.
        """
        return self.kind == "gain" and self.solver == "ipm"

    def _first_candidate(self, M, start):
        """The best certificate before any solve: Osborne's (unless direct) or ``start``'s."""
        best = None if self._direct() else osborne_certificate(M, self.structure, self.n_out,
                                                               self.n_in, self.kind)
        if start is not None:
            c = refine_certificate(M, start)
            if best is None or c.value < best.value:
                best = c
        return best

    def _gain_certificate(self, M, N0, scaling, D, G):
        """The certificate of ``M`` from gain scalings of the balanced ``N0``, or None.

        Direct (IPM) scalings are certified as they are; when their value in
        ``M``'s coordinates is far above the one in ``N0``'s (the checker's
        rounding margin dominates there), the common-factor search of
        :func:`~vvbench.mu.certificate.make_certificate` is tried as well and
        the better of the two kept.
        """
        direct = self._direct()
        vN = np.inf
        if direct:  # the value in the well-scaled coordinates: what rounding may cost in M's
            try:
                vN = certified_value(N0, self.structure, [herm(x) for x in D],
                                     [None if g is None else herm(g) for g in G],
                                     self.kind, self.n_out, self.n_in)
            except (ValueError, np.linalg.LinAlgError):
                pass
        D, G = self._unscale(D, G, scaling)
        method = "dg" if self.use_g else "d"
        try:
            c = None
            if direct:
                D = tuple(herm(Di) for Di in D)
                G = tuple(None if Gi is None else herm(Gi) for Gi in G)
                v = certified_value(M, self.structure, D, G, self.kind, self.n_out, self.n_in)
                if np.isfinite(v):
                    c = Certificate(self.structure, D, G, v, self.kind, self.n_out, self.n_in,
                                    {"method": method})
            if c is None or c.value > vN * (1 + 1e-5):
                c2 = make_certificate(M, self.structure, D, G, self.kind, self.n_out,
                                      self.n_in, method=method)
                c = c2 if c is None or c2.value < c.value else c
        except (ValueError, np.linalg.LinAlgError):
            return None
        return c

    def _gain_bound(self, M, N0, scaling, d, best, statuses):
        """The worst-case gain: one solve, Clarabel if the IPM broke down, Osborne last.

        Returns the best certificate among ``best`` and those found;
        ``statuses`` gets each solve's status.
        """
        def keep(c):
            return c if c is not None and (best is None or c.value < best.value) else best

        # the solve at gain scale 1: the solvers' tolerances mix absolute and relative terms
        # (``|p - d| / (1 + |p| + |d|)``), and with the objective gamma^2 ~ 1e-4 (Req3's columns)
        # "solved" left the bound 20 % above the optimum (10.6 rad/s, column 1).  The floor of D
        # is scaled with it, so that the scalings mapped back obey the same floor.
        g0 = self._gain_scale(N0)
        Ng = N0.copy()
        Ng[self.structure.cols:] /= g0

        def unscaled(D, G):
            # (D, G) proving gamma for Ng prove g0 gamma for N0 as (g0^2 D, g0^2 G): the LMI
            # multiplied by g0^2, G acting on the parameter channels only
            return [g0**2 * x for x in D], [None if g is None else g0**2 * g for g in G]

        D, G, status = self._solve(Ng, d=d, floor_scale=g0**-2)
        statuses.append(status)
        if D is not None:
            best = keep(self._gain_certificate(M, N0, scaling, *unscaled(D, G)))
        if self._direct() and self.fallback and (best is None or not np.isfinite(best.value)):
            # the IPM broke down (seen on req1): the same SDP through Clarabel
            if not hasattr(self, "_clarabel"):
                self._clarabel = ClarabelSDP(self._basis, self._floor)
            x, status, _ = self._clarabel.solve(Ng, g0**-2)
            statuses.append(f"clarabel-direct: {status}")
            if x.size == self._basis.n and np.all(np.isfinite(x)):
                best = keep(self._gain_certificate(M, N0, scaling, *unscaled(*self._basis.scalings(x))))
        if best is None or not np.isfinite(best.value):
            best = keep(osborne_certificate(M, self.structure, self.n_out, self.n_in, self.kind))
        return best

    def _gain_scale(self, N0) -> float:
        """The scale of a small gain problem at ``N0``: the nominal gain ``||N0_22||`` (a lower bound
        of the worst case), else the performance rows' norm, when it is below
        :data:`SMALL_GAIN`; 1 otherwise.

        Only small gains are scaled up: there the tolerances are absolute in gamma^2.  (Scaling a
        large one down would scale its ``D`` down towards the solver's floor ``D >= 1e-6 I``.)
        """
        r, c = self.structure.cols, self.structure.rows
        for g in (np.linalg.norm(N0[r:, c:], 2), np.linalg.norm(N0[r:], 2)):
            if np.isfinite(g) and g > 1e-150:
                return float(g) if g < SMALL_GAIN else 1.0
        return 1.0

    def _mu_bisection(self, M, N0, scaling, best, lower, rtol, max_iter, statuses):
        """Bisection on the level ``beta`` of the homogeneous mu LMI, from ``[lower, best.value]``.

        Each level is one feasibility solve (:meth:`_at_level`); the upper end
        moves to the best value certified so far, never to an uncertified
        level.  Returns the best certificate; ``statuses`` gets each solve's
        status.
        """
        lo, hi = max(float(lower), 0.0), best.value
        for _ in range(max_iter):
            if hi - lo <= rtol * hi:
                break
            beta = (lo + hi) / 2 if lo > 0 else hi / 2
            c, status = self._at_level(M, N0, scaling, beta)
            statuses.append(status)
            v = float("inf") if c is None else c.value
            if c is not None and c.value < best.value:
                best = c
            if v <= beta * (1 + rtol):
                hi = min(hi, best.value)
            else:
                lo = beta
        return best

    def upper_bound(self, M, lower: float = 0.0, rtol: float = 1e-4, max_iter: int = 30,
                    start: Certificate | None = None) -> UpperBound:
        """Certified D-G upper bound at one frequency.

        Parameters
        ----------
        M : (n, m) array_like
        lower : float
            A known lower bound (e.g. from :func:`~vvbench.mu.lower_bound`): the
            mu bisection starts from it.
        rtol : float
            Relative width of the final mu bisection bracket.
        max_iter : int
            Maximum number of SDP solves for mu.
        start : Certificate, optional
            Scalings from a neighbouring frequency (or grid member): their
            certified value at ``M`` (:func:`refine_certificate`, no solver) is
            a candidate, kept when the solve does no better.

        Notes
        -----
        The steps: a first candidate (:meth:`_first_candidate`), the
        balancing (:meth:`_prescale`), then one gain solve
        (:meth:`_gain_bound`) or the mu bisection (:meth:`_mu_bisection`).
        """
        M = check_matrix(M, self.structure, self.n_out, self.n_in, stack=False)
        best = self._first_candidate(M, start)
        scaling, N0, d = self._prescale(M)
        statuses = []
        if self.kind == "gain":
            best = self._gain_bound(M, N0, scaling, d, best, statuses)
        else:
            if best.value == 0:
                return UpperBound(0.0, best, "osborne", "dg")
            best = self._mu_bisection(M, N0, scaling, best, lower, rtol, max_iter, statuses)
        status = statuses[-1] if statuses else "osborne"
        if best.info.get("method") == "osborne":
            status = f"osborne ({status})"
        return UpperBound(best.value, best, str(status), "dg" if self.use_g else "d")


def refine_certificate(M, cert: Certificate) -> Certificate:
    """The certificate that the scalings of ``cert`` give at another matrix.

    The cheap path of a frequency sweep: scalings from the previous frequency
    (or grid member) certify a bound at ``M`` by an eigenvalue problem, no
    solver (for the worst-case gain after the best common factor of (D, G),
    see :func:`~vvbench.mu.certificate.make_certificate`).  Any scalings give
    a valid bound; this one is tight when ``M`` is close to the matrix that
    ``cert`` was computed for.
    """
    return make_certificate(M, cert.structure, cert.D, cert.G, cert.kind, cert.n_out, cert.n_in,
                            method="start")


def upper_bound(M, structure, method: str = "dg", n_out: int = 0, n_in: int = 0,
                problem: DGProblem | None = None, **kwargs):
    """Certified upper bound of mixed mu (or of the worst-case gain).

    Parameters
    ----------
    M : (n, m) or (nw, n, m) array_like
        The matrix, or a stack over frequencies.
    structure : BlockStructure
    method : {"dg", "d", "osborne"}
        ``"osborne"``: diagonal balancing only, no solver (fast first pass);
        ``"d"``: LMI with full D, G = 0; ``"dg"``: full D and G (tightest).
    n_out, n_in : int
        Performance channels; non-zero gives the worst-case gain bound
        ``max ||F_u(M, Delta)||`` over ``||Delta_i|| <= 1``.
    problem : DGProblem, optional
        A compiled problem to reuse (else one is compiled for this call and
        reused over the stack).
    **kwargs
        Passed to :meth:`DGProblem.upper_bound` (``lower``, ``rtol``, ...).

    Returns
    -------
    UpperBound or list of UpperBound
        One per frequency for a stack.

    Notes
    -----
    Every value is the one that the returned scalings certify, computed from
    them by :func:`~vvbench.mu.certificate.certified_value`; an inaccurate
    solve only makes it larger, never invalid.
    """
    structure = check_structure(structure)
    Ms = check_matrix(M, structure, n_out, n_in)
    if method not in ("dg", "d", "osborne"):
        raise ValueError(f"method must be 'dg', 'd' or 'osborne', got {method!r}")
    stack = Ms.ndim == 3
    Ms = Ms if stack else Ms[None]
    kind = "gain" if (n_out or n_in) else "mu"
    out = []
    if method == "osborne":
        for Mk in Ms:
            c = osborne_certificate(Mk, structure, n_out, n_in, kind)
            out.append(UpperBound(c.value, c, "osborne", "osborne"))
    else:
        use_g = method == "dg"
        if problem is None:
            problem = DGProblem(structure, n_out, n_in, use_g=use_g)
        elif (problem.structure, problem.n_out, problem.n_in, problem.use_g) != (
                structure, n_out, n_in, use_g):
            raise ValueError("problem was compiled for another structure, channels or method")
        out = [problem.upper_bound(Mk, **kwargs) for Mk in Ms]
    return out if stack else out[0]


def worst_case_gain_upper_bound(M, structure, n_out: int, n_in: int, method: str = "dg", **kwargs):
    """Certified upper bound of ``max sigma_max(F_u(M, Delta))`` over the unit
    ball of the structure (skewed mu): :func:`upper_bound` with performance
    channels ``n_out`` (rows of M after the block inputs) and ``n_in``."""
    if not (n_out > 0 and n_in > 0):
        raise ValueError(f"n_out and n_in must be positive, got {n_out} and {n_in}")
    return upper_bound(M, structure, method=method, n_out=n_out, n_in=n_in, **kwargs)
