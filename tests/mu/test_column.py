"""The column lower bound ``||F(Delta) v|| > b`` over a box (vvbench.mu.column): exact cases and soundness."""

import numpy as np
import pytest

from vvbench.lft import LFR, Parameter
from vvbench.mu import column_lower_bound, column_matrix

from ..toys import MimoToy


def _at_zero(lfr, ranges):
    sub = lfr.restrict(ranges)
    st, M = sub.frequency_lft([0.0])
    return sub, st, M[0]


@pytest.mark.parametrize("k1_low, proved", [(2.05, True), (2.01, True), (1.999, False), (1.9, False)])
def test_the_rotated_diagonal_is_bounded_below_exactly_where_it_exceeds_the_bound(k1_low, proved):
    """``F = R diag(k1, k2) R^T`` at ``w = 0`` (the 2x2 toy), ``v = R e1``: ``||F v|| = k1``, so
    ``min ||F v|| = k1_low`` over ``k1 in [k1_low, 3]``, ``k2 in [0.5, 1]``.  Above the bound 2
    the S-procedure proves it (its matrix positive definite); at or below, a point of the box has
    ``||F v|| <= 2``, and no certificate may exist."""
    toy = MimoToy(2.0)
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    v = np.array([c, s])
    sub, st, M = _at_zero(toy.lft, {"k1": (k1_low, 3.0), "k2": (0.5, 1.0)})
    cert = column_lower_bound(M, st, v, 2.0)
    assert (cert is not None) == proved
    if proved:
        low = np.linalg.eigvalsh(column_matrix(M, st, v, 2.0, cert.D, cert.G))[0]
        assert low == pytest.approx(cert.value) and low > 0
        assert all(np.linalg.eigvalsh(d)[0] > 0 for d in cert.D)


def test_a_proved_column_exceeds_the_bound_at_every_sampled_point():
    """Soundness on a 2x2 system whose output direction turns with two parameters: wherever a
    certificate is returned, ``||F(Delta) v|| > b`` at 400 random points and the 4 vertices of
    the box (exact responses), for boxes both sides of the bound."""
    a, th = Parameter("a", 2.0, 1.0, 3.0), Parameter("th", 0.0, -0.6, 0.6)
    # R(th) ~ [[1, -th], [th, 1]] (a rotation to first order, exactly an LFR), times diag(a, 0.5)
    e1, e2 = np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]])

    def outer(x, p, y):
        return LFR.constant(x) @ LFR.parameter(p) @ LFR.constant(y.T)

    R = LFR.constant(np.eye(2)) + outer(e2, th, e1) - outer(e1, th, e2)
    lfr = R @ (outer(e1, a, e1) + LFR.constant(0.5 * e2 @ e2.T))
    rng = np.random.default_rng(3)
    proved = 0
    for lo_a, half in ((1.8, 0.1), (2.2, 0.3), (2.05, 0.05), (1.5, 0.4), (2.6, 0.6)):
        ranges = {"a": (lo_a, 3.0), "th": (-half, half)}
        sub, st, M = _at_zero(lfr, ranges)
        v = np.array([1.0, 0.0])
        cert = column_lower_bound(M, st, v, 2.0)
        X = np.vstack([rng.uniform(-1, 1, (400, 2)), [[-1, -1], [-1, 1], [1, -1], [1, 1]]])
        F = sub.frequency_response(X, [0.0])[:, 0]
        norms = np.linalg.norm(F @ v, axis=1)
        if cert is not None:
            proved += 1
            assert norms.min() > 2.0
        if norms.min() <= 2.0:
            assert cert is None
    assert proved >= 2  # the test exercises proofs, not only refusals


def test_bad_input_is_refused_with_a_message():
    toy = MimoToy(2.0)
    sub, st, M = _at_zero(toy.lft, {"k1": (2.05, 3.0), "k2": (0.5, 1.0)})
    with pytest.raises(ValueError, match="bound must be positive"):
        column_lower_bound(M, st, np.array([1.0, 0.0]), 0.0)
    with pytest.raises(ValueError, match="does not fit"):
        column_lower_bound(M, st, np.array([1.0, 0.0, 0.0]), 2.0)
