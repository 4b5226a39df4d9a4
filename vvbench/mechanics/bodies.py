"""Multibody blocks: rigid body and one-port flexible body, as exact LFRs.

The models are those of the Satellite Dynamics Toolbox (Alazard and
Sanfedino, "Satellite dynamics toolbox for preliminary design phase", AAS GNC
2020; Sanfedino et al., SDTlib tutorial; docs/benchmark.md, section 3): a body
is seen through the direct dynamic model from the acceleration imposed at a
point to the wrench it needs there.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..lft import LFR, Parameter, block_diag
from .kinematics import rigid_mass


def _value_or_param(x):
    """(nominal value, Parameter or None) of a float-or-Parameter argument."""
    if isinstance(x, Parameter):
        return x.nominal, x
    return float(x), None


def rigid_body_lft(mass, inertia_diag, inertia_offdiag=(0.0, 0.0, 0.0)) -> LFR:
    """``blkdiag(m I3, J)`` at the centre of mass, with uncertain mass and diagonal inertia.

    Parameters
    ----------
    mass : float or Parameter
    inertia_diag : sequence of 3 float or Parameter
        ``Jxx, Jyy, Jzz``.
    inertia_offdiag : (Jxy, Jxz, Jyz)
        Fixed products of inertia.

    Returns
    -------
    LFR
        6x6 constant LFR; ``m`` has 3 repetitions, each uncertain diagonal term 1.
    """
    jxy, jxz, jyz = (float(v) for v in inertia_offdiag)
    J0 = np.array([[0.0, jxy, jxz], [jxy, 0.0, jyz], [jxz, jyz, 0.0]])
    m0, mp = _value_or_param(mass)
    Mm = LFR.constant(m0 * np.eye(3)) if mp is None else LFR.from_low_rank(mp, np.eye(3), np.eye(3), normalized=False)
    J = LFR.constant(J0)
    for i, term in enumerate(inertia_diag):
        e = np.zeros((3, 1))
        e[i] = 1.0
        v, p = _value_or_param(term)
        J = J + (LFR.constant(v * (e @ e.T)) if p is None else LFR.from_low_rank(p, e, e.T, normalized=False))
    parts = [Mm, J]
    return block_diag(*parts)


def mode_lft(omega: Parameter | float, damping: float, realization: str = "minimal") -> LFR:
    """One flexible mode ``phi(s) = (2 xi w s + w^2) / (s^2 + 2 xi w s + w^2)`` with uncertain ``w``.

    Parameters
    ----------
    omega : Parameter or float
        Natural frequency (rad/s), an ``"affine"`` parameter.
    damping : float
        Modal damping ratio ``xi``.
    realization : {"minimal", "paper"}
        ``"minimal"``: states ``x1 = w eta``, ``x2 = eta'``, in which ``w``
        enters linearly with rank 2: ``w I2``.  ``"paper"``: the physical
        states ``[eta, eta']`` with ``A(w) = [[0, 1], [-w^2, -2 xi w]]`` and
        ``C(w) = [w^2, 2 xi w]`` realized as two separate LFTs (``w I2``
        each), as an ``ss(A(w), B, C(w), 0)`` built from uncertain matrices:
        ``w I4``, the repetitions of the paper (docs/benchmark.md, section 4).

    Notes
    -----
    With ``eta'' + 2 xi w eta' + w^2 eta = u``, ``y = 2 xi w eta' + w^2 eta``
    has the transfer ``phi(s)`` (Preumont, *Vibration Control of Active
    Structures*, 3rd ed., 2011, ch. 2).
    """
    if not damping >= 0:
        raise ValueError(f"damping must be >= 0, got {damping!r}")
    xi = float(damping)
    if not isinstance(omega, Parameter):
        w = float(omega)
        if not w > 0:
            raise ValueError(f"mode frequency must be positive, got {omega!r}")
        return LFR.from_statespace(
            A=[[0.0, 1.0], [-w * w, -2 * xi * w]], B=[[0.0], [1.0]], C=[[w * w, 2 * xi * w]], D=[[0.0]]
        )
    p = omega
    if p.map != "affine" or p.low <= 0:
        raise ValueError(f"mode frequency {p.name!r} must be an affine parameter with positive range")
    a, h = p.mid, p.half
    if realization == "minimal":
        # channels: [x1, x2 | wd1, wd2 | u]; w*z = a z + h delta z
        # z_delta = [x2, x1 + 2 xi x2];  x1' = w x2;  x2' = u - w (x1 + 2 xi x2);  y = w (x1 + 2 xi x2)
        M = np.zeros((2 + 2 + 1, 2 + 2 + 1))
        X1, X2, D1, D2, U = 0, 1, 2, 3, 4
        M[X1, X2] = a
        M[X1, D1] = h
        M[X2, X1], M[X2, X2] = -a, -2 * xi * a
        M[X2, D2] = -h
        M[X2, U] = 1.0
        M[D1, X2] = 1.0
        M[D2, X1], M[D2, X2] = 1.0, 2 * xi
        M[4, X1], M[4, X2] = a, 2 * xi * a
        M[4, D2] = h
        return LFR(M, [("1/s", 2), (p.name, 2)], {p.name: p})
    if realization == "paper":
        row = _w_row_lft(p, xi)  # x -> w^2 x1 + 2 xi w x2
        A = LFR.constant([[0.0, 1.0], [0.0, 0.0]]) - LFR.constant([[0.0], [1.0]]) @ row
        integ = LFR.from_statespace(A=np.zeros((2, 2)), B=np.eye(2), C=np.eye(2), D=np.zeros((2, 2)))
        # x = (I - A/s)^-1 (B/s) u with B = [0; 1]
        x = integ.feedback(A, sign=+1.0) @ LFR.constant([[0.0], [1.0]])
        return _w_row_lft(p, xi) @ x
    raise ValueError(f"realization {realization!r} is not 'minimal' or 'paper'")


def _w_row_lft(p: Parameter, xi: float) -> LFR:
    """The row ``[w^2, 2 xi w]`` as an LFT with ``w I2``: ``w (w x1 + 2 xi x2)``."""
    a, h = p.mid, p.half
    # channels [d1, d2 | x1, x2]: z1 = x1, q = w z1 = a x1 + h d1; z2 = q + 2 xi x2; y = w z2 = a z2 + h d2
    M = np.zeros((3, 4))
    M[0, 2] = 1.0
    M[1, 0], M[1, 2], M[1, 3] = h, a, 2 * xi
    M[2, 0], M[2, 1], M[2, 2], M[2, 3] = a * h, h, a * a, 2 * xi * a
    return LFR(M, [(p.name, 2)], {p.name: p})


@dataclass(frozen=True)
class FlexibleAppendage:
    """A one-port flexible body cantilevered at its attachment point P.

    Parameters
    ----------
    mass : float
    inertia : (3, 3) array
        Inertia at its centre of mass A, in its own frame.
    com : (3,) array
        ``A - P`` in its own frame.
    frequencies : sequence of float or Parameter
        Mode frequencies (rad/s).
    damping : float or sequence of float
    participation : (n_modes, 6) array
        Modal participation factors ``L_P`` at P (rows are modes).
    """

    mass: float
    inertia: np.ndarray
    com: np.ndarray
    frequencies: Sequence
    damping: float | Sequence[float]
    participation: np.ndarray

    def __post_init__(self) -> None:
        L = np.asarray(self.participation, dtype=float)
        if L.ndim != 2 or L.shape[1] != 6 or L.shape[0] != len(self.frequencies):
            raise ValueError(
                f"participation factors must be ({len(self.frequencies)}, 6), got {L.shape}"
            )
        object.__setattr__(self, "participation", L)
        self.check_residual_mass()

    @property
    def total_mass(self) -> np.ndarray:
        """``D_P = tau(A-P)^T blkdiag(m I, J_A) tau(A-P)``: the model's DC gain."""
        return rigid_mass(self.mass, self.inertia, self.com)

    @property
    def residual_mass(self) -> np.ndarray:
        """``D_P0 = D_P - L_P^T L_P``."""
        L = self.participation
        return self.total_mass - L.T @ L

    def check_residual_mass(self) -> float:
        """Smallest eigenvalue of the residual mass; raise if it is not positive definite.

        The residual mass does not depend on the mode frequencies; were the
        mass, inertia or participation factors uncertain, it is affine in the
        mass and inertia, so its smallest eigenvalue (concave) would be
        smallest at a vertex: the check over the box reduces to the vertices.
        """
        lam = float(np.linalg.eigvalsh(self.residual_mass).min())
        if not lam > 0:
            raise ValueError(
                f"the residual mass D_P0 = D_P - L^T L is not positive definite (smallest eigenvalue {lam:.6g}): "
                "the participation factors exceed the body's mass"
            )
        return lam

    def _dampings(self) -> list[float]:
        d = self.damping
        return [float(d)] * len(self.frequencies) if np.ndim(d) == 0 else [float(x) for x in d]

    def lft(self, realization: str = "minimal") -> LFR:
        """``M_P(s) = D_P0 + sum_j l_j^T l_j phi_j(s)``: 6x6, acceleration at P -> wrench at P, own frame."""
        modes = [mode_lft(w, xi, realization) for w, xi in zip(self.frequencies, self._dampings())]
        L = self.participation
        return LFR.constant(self.residual_mass) + LFR.constant(L.T) @ block_diag(*modes) @ LFR.constant(L)

    def direct(self, s: np.ndarray, frequencies: Sequence[float] | None = None) -> np.ndarray:
        """``M_P(s)`` evaluated directly (no LFT) at complex ``s``: array (len(s), 6, 6)."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        ws = [w.nominal if isinstance(w, Parameter) else float(w) for w in self.frequencies]
        if frequencies is not None:
            ws = [float(w) for w in frequencies]
        out = np.broadcast_to(self.residual_mass, (len(s), 6, 6)).astype(complex)
        for l, w, xi in zip(self.participation, ws, self._dampings()):
            phi = (2 * xi * w * s + w * w) / (s * s + 2 * xi * w * s + w * w)
            out = out + phi[:, None, None] * np.outer(l, l)[None]
        return out

