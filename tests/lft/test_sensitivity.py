"""Gradients of the largest singular value against central finite differences."""

import numpy as np
import pytest

import vvbench
from vvbench.lft import gain_gradient


@pytest.mark.parametrize("pid, w", [("req2", 11.7), ("req1", 1.3), ("req2/theta=-15deg", 5.9)])
def test_gradient_matches_finite_differences(pid, w):
    """Central differences with step h have error O(h^2 f''') ~ 1e-8 here, and
    rounding ~eps/h ~ 1e-10: agreement to 1e-5 relative (plus 1e-8 absolute)
    is what a correct gradient gives and a wrong one cannot."""
    p = vvbench.problem(pid)
    L = p.lft
    rng = np.random.default_rng(4)
    d = rng.uniform(-0.9, 0.9, len(L.parameter_blocks))
    g = gain_gradient(L, d, w)
    assert g.gain == pytest.approx(float(p.gain(p.denormalize(d)[0], [w])[0]), rel=1e-12)
    h = 1e-5
    for i in range(len(d)):
        e = np.zeros_like(d)
        e[i] = h
        fd = (gain_gradient(L, d + e, w).gain - gain_gradient(L, d - e, w).gain) / (2 * h)
        assert g.d_delta[i] == pytest.approx(fd, rel=1e-5, abs=1e-8)
    hw = 1e-5
    fdw = (gain_gradient(L, d, w + hw).gain - gain_gradient(L, d, w - hw).gain) / (2 * hw)
    assert g.d_w == pytest.approx(fdw, rel=1e-5, abs=1e-8)
    assert g.gap > 0


def test_gradient_rejects_bad_shapes():
    L = vvbench.problem("req2").lft
    with pytest.raises(ValueError, match=r"shape \(8,\)"):
        gain_gradient(L, np.zeros(3), 1.0)
