"""The benchmark against its published numbers (nominal peaks, the worst cases of SMAC, wcgain, systune)."""

import math

import numpy as np
import pytest

import vvbench
from vvbench.benchmark import Gains, data, direct_responses

from .points import refined_peak


def test_req1_nominal_peak_is_the_static_pointing_error():
    """docs/benchmark.md, sections 6 and 8: the peak of Req1 sits at DC and equals
    max_i T_ext,i / (APE_i Kp_i) = 0.99993 (optimal gains)."""
    p = vvbench.problem("req1")
    w = np.concatenate([[0.0], np.linspace(1e-3, 2.0, 4000)])
    g = p.gain({}, w)
    assert g.max() == pytest.approx(0.99993, abs=1e-5)
    closed_form = max(data.T_EXT / (data.APE * np.asarray(Gains.named("optimal").Kp)))
    assert g[0] == pytest.approx(closed_form, rel=1e-9)


def test_req2_at_smac_worst_case():
    """docs/benchmark.md, section 8: SMAC's worst case gives 1.5004 at 11.7211 rad/s."""
    v = dict(mB=800, JBxx=60, JByy=32, JBzz=67.22, w1=6.720, w2=22.383, w3=42.480, theta=math.radians(-15))
    peak, w = refined_peak(vvbench.problem("req2"), v, 10.0, 12.0)
    assert peak == pytest.approx(1.5004, abs=3e-4)
    assert w == pytest.approx(11.72, abs=0.05)


def test_req2_at_wcgain_worst_case():
    """docs/benchmark.md, section 8: wcgain's worst case gives 1.5003 at 11.7146 rad/s."""
    v = dict(mB=814.99, JBxx=60, JByy=32.82, JBzz=64, w1=6.720, w2=15.877, w3=42.480, theta=math.radians(-15))
    peak, w = refined_peak(vvbench.problem("req2"), v, 10.0, 12.0)
    assert peak == pytest.approx(1.5003, abs=3e-4)
    assert w == pytest.approx(11.7146, abs=0.05)


@pytest.mark.slow
def test_req3_worst_case_over_vertices_and_theta_grid():
    """docs/benchmark.md, section 8: the systune worst-case variance 0.1223 (section 8.2: 0.12232 at theta = 180 deg)."""
    p = vvbench.problem("req3")
    pts = []
    for th in np.radians(np.arange(-180, 181, 30)):
        for v in p.vertices():
            if v["theta"] == p.parameters[-1].low:  # theta enumerated by the grid instead
                pts.append({**v, "theta": float(th)})
    vals = p.h2norm(pts)
    assert len(vals) == 128 * 13
    assert np.all(np.isfinite(vals))
    assert vals.max() == pytest.approx(0.1223, abs=5e-4)


def test_hinfnorm_is_the_band_peak_of_a_dense_sweep():
    """The exact band norm at SMAC's worst case against the refined sweep of
    refined_peak (4001 points + 401 around the maximum: ~1e-7 relative resolution
    of a peak whose half-width is ~0.05 rad/s)."""
    v = dict(mB=800, JBxx=60, JByy=32, JBzz=67.22, w1=6.720, w2=22.383, w3=42.480, theta=math.radians(-15))
    p = vvbench.problem("req2")
    peak, w = p.hinfnorm(v)
    ref, wref = refined_peak(p, v, 0.0, 12.0)
    # Bruinsma-Steinbuch stops with the norm certified in [peak, (1 + 2 tol) peak], tol = 1e-9
    assert peak * (1 + 2e-9) >= ref
    assert peak == pytest.approx(ref, rel=1e-6)
    assert p.value(v, w) == pytest.approx(peak, rel=1e-12)


def test_req1_worst_case_is_not_at_dc():
    """The worst case of Req1 is not its DC value 0.99993, the same whatever the
    uncertainty (docs/benchmark.md, section 6): at heavy inertias, low mode
    frequencies and theta ~ 90 deg, the x-axis pointing error peaks at 0.211
    rad/s at 1.000197 (> 1: the requirement is violated).  Found by wcsearch; the direct
    (non-LFT) evaluation gives the same value to 1e-9."""
    v = {"mB": 1200.0, "JBxx": 90.0, "JByy": 48.0, "JBzz": 96.0, "w1": 4.48, "w2": 15.44, "w3": 28.32,
         "theta": 1.575651429093401}
    p = vvbench.problem("req1")
    peak, w = p.hinfnorm(v)
    assert peak == pytest.approx(1.000197, abs=2e-6)
    assert w == pytest.approx(0.2113, abs=2e-3)
    direct = np.linalg.svd(direct_responses(Gains.named("optimal"), v, [w])["req1"][0], compute_uv=False)[0]
    assert direct == pytest.approx(peak, rel=1e-9)
    assert p.value(v, 0.0) == pytest.approx(0.99993, abs=1e-5)
