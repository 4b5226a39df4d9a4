"""The benchmark core against docs/benchmark.md: exactness, structure, published numbers."""

import math

import numpy as np
import pytest

import vvbench
from vvbench.benchmark import REQUIREMENTS, Gains, data, direct_dsc, direct_responses, initial_tuning
from vvbench.benchmark.problems import problem_ids

RNG_SEED = 20261212
N_POINTS = 50
W_EXACT = np.logspace(-3, 3, 61)


def random_points(n, seed=RNG_SEED):
    rng = np.random.default_rng(seed)
    return [{p.name: float(rng.uniform(p.low, p.high)) for p in data.PARAMETERS} for _ in range(n)]


@pytest.mark.parametrize("realization", ["minimal", "paper"])
@pytest.mark.parametrize("controller", ["optimal", "initial"])
def test_lft_equals_direct_evaluation(controller, realization):
    """docs/benchmark.md, section 4: the LFT is exact, to 1e-9 relative at every frequency.

    The error is relative to the response at that frequency, floored at 1e-4
    of its largest value over 1e-3..1e3 rad/s.  The floor matters only for
    the input sensitivity below ~1e-2 rad/s, where |S| ~ 1e-5: any
    state-space realization computes the double zero of S at s = 0 as
    I + (C (sI - A)^-1 B ~ -I), so it carries the rounding of O(1) terms,
    ~1e-14 absolute (1.5e-9 relative to |S| at 1e-3 rad/s, checked against
    a 50-digit evaluation in test_lft_matches_a_50_digit_evaluation)."""
    pts = random_points(N_POINTS)
    gains = Gains.named(controller)
    for req in REQUIREMENTS:
        p = vvbench.problem(f"{req}@{controller}", realization=realization)
        H = p.freqresp(pts, W_EXACT)
        assert H.shape == (N_POINTS, len(W_EXACT)) + p.shape
        for k, v in enumerate(pts):
            ref = direct_responses(gains, v, W_EXACT)[req]
            scale = np.linalg.norm(ref, axis=(1, 2))
            scale = np.maximum(scale, 1e-4 * scale.max())
            err = np.linalg.norm(H[k] - ref, axis=(1, 2)) / scale
            assert err.max() < 1e-9, (req, k, err.max())


@pytest.mark.parametrize("w", [1e-3, 1.0, 11.72])
def test_lft_matches_a_50_digit_evaluation(w):
    """Both evaluations against mpmath at 50 digits: the direct one to 1e-14
    (it inverts well-conditioned 6x6 and 3x3 matrices), the LFT to 1e-12
    where |S| is of order one, and to 1e-14 absolute everywhere."""
    from _mp_reference import S_mp

    g = Gains.named("optimal")
    p = vvbench.problem("req2")
    for v in random_points(2, seed=11):
        ref = S_mp(v, w, g)
        nref = np.linalg.norm(ref)
        assert np.linalg.norm(direct_responses(g, v, [w])["req2"][0] - ref) / nref < 1e-14
        err = np.linalg.norm(p.freqresp(v, [w])[0] - ref)
        assert err < 1e-14 * max(1.0, nref)
        if nref > 0.1:
            assert err / nref < 1e-12


def test_paper_realization_has_the_repetitions_of_section_4():
    p = vvbench.problem("req2", realization="paper")
    reps = {q.name: q.repetitions for q in p.parameters}
    assert reps == {"mB": 3, "JBxx": 1, "JByy": 1, "JBzz": 1, "w1": 8, "w2": 8, "w3": 8, "theta": 32}
    assert p.structure.rows == 62


def test_minimal_realization_is_smaller():
    p = vvbench.problem("req2")
    reps = {q.name: q.repetitions for q in p.parameters}
    assert reps == {"mB": 3, "JBxx": 1, "JByy": 1, "JBzz": 1, "w1": 4, "w2": 4, "w3": 4, "theta": 16}


def test_dc_mass_matches_section_3():
    D0 = direct_dsc([0.0])[0].real
    np.testing.assert_allclose(np.diag(D0)[3:], [767.881, 768.236, 115.075], atol=5e-4)


def test_req1_nominal_peak_is_the_static_pointing_error():
    """docs/benchmark.md, sections 6 and 8: the peak of Req1 sits at DC and equals
    max_i T_ext,i / (APE_i Kp_i) = 0.99993 (optimal gains)."""
    p = vvbench.problem("req1")
    w = np.concatenate([[0.0], np.linspace(1e-3, 2.0, 4000)])
    g = p.gain({}, w)
    assert g.max() == pytest.approx(0.99993, abs=1e-5)
    closed_form = max(data.T_EXT / (data.APE * np.asarray(Gains.named("optimal").Kp)))
    assert g[0] == pytest.approx(closed_form, rel=1e-9)


def _peak(p, values, lo, hi):
    w = np.linspace(lo, hi, 4001)
    g = p.gain(values, w)
    k = int(g.argmax())
    wf = np.linspace(w[max(k - 1, 0)], w[min(k + 1, len(w) - 1)], 401)
    gf = p.gain(values, wf)
    return gf.max(), wf[gf.argmax()]


def test_req2_at_smac_worst_case():
    """docs/benchmark.md, section 8: SMAC's worst case gives 1.5004 at 11.7211 rad/s."""
    v = dict(mB=800, JBxx=60, JByy=32, JBzz=67.22, w1=6.720, w2=22.383, w3=42.480, theta=math.radians(-15))
    peak, w = _peak(vvbench.problem("req2"), v, 10.0, 12.0)
    assert peak == pytest.approx(1.5004, abs=3e-4)
    assert w == pytest.approx(11.72, abs=0.05)


def test_req2_at_wcgain_worst_case():
    """docs/benchmark.md, section 8: wcgain's worst case gives 1.5003 at 11.7146 rad/s."""
    v = dict(mB=814.99, JBxx=60, JByy=32.82, JBzz=64, w1=6.720, w2=15.877, w3=42.480, theta=math.radians(-15))
    peak, w = _peak(vvbench.problem("req2"), v, 10.0, 12.0)
    assert peak == pytest.approx(1.5003, abs=3e-4)
    assert w == pytest.approx(11.7146, abs=0.05)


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


def test_theta_and_theta_plus_pi_give_the_same_loop():
    """The symmetry of docs/benchmark.md, section 2, which theta declares (``period``: prob-mu folds
    the circle on it)."""
    p = vvbench.problem("req2")
    theta = {q.name: q for q in p.parameters}["theta"]
    assert theta.period == math.pi and p.lft.restrict({"theta": (0.0, 1.0)}).parameters[-1].period == math.pi
    pts = random_points(10, seed=3)
    for v in pts:
        th = -abs(v["theta"])
        a = p.freqresp({**v, "theta": th}, W_EXACT)
        b = p.freqresp({**v, "theta": th + math.pi}, W_EXACT)
        assert np.abs(a - b).max() / np.abs(a).max() < 1e-9


def test_initial_tuning_is_the_papers():
    g = initial_tuning()
    ref = Gains.named("initial")
    np.testing.assert_allclose(g.Kp, ref.Kp, rtol=1e-4)
    np.testing.assert_allclose([g.Kv[0], g.Kv[2]], [ref.Kv[0], ref.Kv[2]], rtol=1e-4)
    np.testing.assert_allclose([g.w[0], g.w[2]], [ref.w[0], ref.w[2]], rtol=1e-4)


def test_grid_families():
    g72 = vvbench.problem("req2/grid72")
    assert g72.is_family and len(g72.members) == 72
    thetas = [m.fixed["theta"] for m in g72.members]
    np.testing.assert_allclose(np.degrees(thetas), np.arange(-175, 181, 5), atol=1e-12)
    m = g72.members[32]
    assert m.id == "req2/theta=-15deg@optimal"
    assert "theta" not in m.parameter_names and len(m.parameters) == 7
    assert vvbench.problem(m.id) == m
    v = dict(mB=820.0, w1=6.0)
    np.testing.assert_allclose(
        m.freqresp(v, W_EXACT), g72.freqresp({**v, "theta": m.fixed["theta"]}, W_EXACT), rtol=1e-10, atol=1e-13
    )
    g1001 = vvbench.problem("req2/grid1001@initial")
    sig = [math.tan(mm.fixed["theta"] / 4) for mm in g1001.members]
    np.testing.assert_allclose(sig, np.linspace(-1, 1, 1001), atol=1e-12)


def test_value_of_a_witness():
    p = vvbench.problem("req2")
    v = dict(mB=800, JBxx=60, JByy=32, JBzz=67.22, w1=6.720, w2=22.383, w3=42.480, theta=math.radians(-15))
    assert p.value(v, 11.7155) == pytest.approx(float(p.gain(v, [11.7155])[0]), rel=1e-14)
    assert vvbench.problem("req3").value({}) == pytest.approx(vvbench.problem("req3").h2norm({}), rel=1e-14)


def test_catalog_ids_all_parse():
    ids = problem_ids()
    assert len(ids) == 2 * 3 * 3 + len(vvbench.PROBABILISTIC_PROBLEMS)
    for i in ids:
        assert vvbench.problem(i).id == i


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: vvbench.problem("req4"), "unknown problem id 'req4'"),
        (lambda: vvbench.problem("req2@best"), "unknown controller 'best'"),
        (lambda: vvbench.problem("req2#tiny"), "unknown realization 'tiny'"),
        (lambda: vvbench.problem("req2").freqresp({"mass": 1.0}, [1.0]), "unknown parameter.*'mass'"),
        (lambda: vvbench.problem("req2").freqresp({"mB": 1300.0}, [1.0]), "'mB': value 1300.0 is outside"),
        (lambda: vvbench.problem("req2").freqresp({"theta": 4.0}, [1.0]), "'theta': value 4.0 is outside"),
        (lambda: vvbench.problem("req2").freqresp({}, [[1.0, 2.0]]), "1-D array"),
        (lambda: vvbench.problem("req2").freqresp({"mB": [800.0, 900.0], "w1": [6.0]}, [1.0]), "one length"),
        (lambda: vvbench.problem("req2/theta=-15deg").freqresp({"theta": 0.1}, [1.0]), "fixed at"),
        (lambda: vvbench.problem("req2").value({}, 20.0), "outside the band"),
        (lambda: vvbench.problem("req2").value({}), "needs a frequency"),
        (lambda: vvbench.problem("req2/sigma4=1.5"), "outside"),
        (lambda: vvbench.problem("req2:loop4"), "loop K in 1..3"),
        (lambda: vvbench.problem("req3:loop1"), "loop K in 1..3"),
        (lambda: vvbench.problem("req3:band=1-2"), "H-infinity requirements only"),
        (lambda: vvbench.problem("req2:band=3-1"), "0 <= LO < HI"),
        (lambda: vvbench.problem("req2:bandwidth"), "unknown option 'bandwidth'"),
        (lambda: vvbench.problem("req2:band=11-12").value({}, 5.0), "outside the band"),
    ],
)
def test_bad_input_is_a_clear_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_hinfnorm_is_the_band_peak_of_a_dense_sweep():
    """The exact band norm at SMAC's worst case against the refined sweep of
    _peak (4001 points + 401 around the maximum: ~1e-7 relative resolution
    of a peak whose half-width is ~0.05 rad/s)."""
    v = dict(mB=800, JBxx=60, JByy=32, JBzz=67.22, w1=6.720, w2=22.383, w3=42.480, theta=math.radians(-15))
    p = vvbench.problem("req2")
    peak, w = p.hinfnorm(v)
    ref, wref = _peak(p, v, 0.0, 12.0)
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


def test_loop_at_a_time_problems():
    """docs/benchmark.md, section 7: the probabilistic analyses use the SISO input sensitivity
    of one axis, S[k, k] with the other loops closed, on [0, 12] or [11, 12] rad/s."""
    full = vvbench.problem("req2@initial")
    pts = random_points(5, seed=8)
    w = np.linspace(11.0, 12.0, 7)
    for k in (1, 2, 3):
        p = vvbench.problem(f"req2:loop{k}:band=11-12@initial")
        assert p.shape == (1, 1) and p.band == (11.0, 12.0) and p.loop == k
        np.testing.assert_allclose(p.freqresp(pts, w)[..., 0, 0], full.freqresp(pts, w)[..., k - 1, k - 1], rtol=1e-12)
        assert p.lft.repetitions == full.lft.repetitions
    g = vvbench.problem("req2/grid72:loop2:band=11-12@initial")
    m = g.members[32]
    assert m.id == "req2/theta=-15deg:loop2:band=11-12@initial" and m.band == (11.0, 12.0) and m.loop == 2
    for pid in vvbench.PROBABILISTIC_PROBLEMS:
        assert vvbench.problem(pid).id == pid
