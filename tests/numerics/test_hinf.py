"""H-infinity norm on a band: known cases, python-control's ab13dd, dense sweeps, batches."""

import control
import numpy as np
import pytest

from vvbench.numerics import hinf_norm, hinf_norm_batch
from vvbench.numerics.hinf import _imaginary_crossings

from vvbench.numerics import freqresp

from .systems import (dense_sweep_peak, exact_sigma, random_modal,
                      recheck_tolerance, second_order)

TOL = 1e-9
# Bruinsma-Steinbuch certificate: true band norm in [peak, (1 + 2 TOL) peak].
CERT = 2 * TOL
METHODS = ["hamiltonian", "sweep"]


def _random_cases():
    """20 systems: 3x3, 2x1 and 1x2, damping 0.005, modes inside and outside the bands."""
    rng = np.random.default_rng(20240601)
    cases = []
    for k in range(20):
        p, m = [(3, 3), (2, 1), (1, 2), (3, 2)][k % 4]
        cases.append(random_modal(rng, modes=int(rng.integers(2, 7)), reals=int(rng.integers(0, 4)),
                                  p=p, m=m, feedthrough=k % 3 == 0))
    return cases


CASES = _random_cases()


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("wn,zeta", [(5.6, 0.005), (1.0, 0.1), (19.3, 0.5), (2.0, 0.7)])
def test_second_order_peak(method, wn, zeta):
    # Ogata, Modern Control Engineering, 5th ed., sec. 8-2: resonant peak
    # M_r = 1 / (2 zeta sqrt(1 - zeta^2)) at w_r = wn sqrt(1 - 2 zeta^2), zeta < 1/sqrt(2).
    peak, w = hinf_norm(*second_order(wn, zeta), tol=TOL, method=method)
    assert peak == pytest.approx(1 / (2 * zeta * np.sqrt(1 - zeta ** 2)), rel=CERT)
    # With u = w / wn, f(u) = |H|^-2 = (1 - u^2)^2 + 4 zeta^2 u^2 has f(u_r) = 4 zeta^2 (1 - zeta^2)
    # and f''(u_r) = 8 u_r^2 at u_r^2 = 1 - 2 zeta^2, so |H| drops by the relative amount
    # u_r^2 du^2 / (2 zeta^2 (1 - zeta^2)): a peak within e of the maximum is reached at a
    # relative distance du / u_r <= zeta sqrt(2 (1 - zeta^2) e) / u_r^2 (factor 2 for the
    # higher-order terms; for zeta = 0.7 the peak is flat and this is 3e-3).
    ur2 = 1 - 2 * zeta ** 2
    rel_w = 2 * zeta * np.sqrt(2 * (1 - zeta ** 2) * CERT) / ur2
    assert w == pytest.approx(wn * np.sqrt(ur2), rel=rel_w)


@pytest.mark.parametrize("method", METHODS)
def test_first_order_dc_and_band_edge(method):
    # 1/(s + a): |H(jw)| = 1 / sqrt(a^2 + w^2), decreasing: the maximum is at the lower edge.
    a = 3.0
    A, B, C = [[-a]], [[1.0]], [[1.0]]
    assert hinf_norm(A, B, C, None, method=method) == pytest.approx((1 / a, 0.0), rel=1e-15, abs=0)
    peak, w = hinf_norm(A, B, C, None, band=(1.0, 2.0), method=method)
    assert (peak, w) == pytest.approx((1 / np.sqrt(a ** 2 + 1), 1.0), rel=1e-15)


@pytest.mark.parametrize("method", METHODS)
def test_band_excludes_resonance(method):
    # Mode at 5.6 rad/s seen on [0, 2]: |H| increases below resonance, so the band norm is
    # |H(2j)| = wn^2 / |wn^2 - 4 + 4 j zeta wn|, far below the resonant peak 100.
    wn, zeta = 5.6, 0.005
    peak, w = hinf_norm(*second_order(wn, zeta), band=(0.0, 2.0), method=method)
    assert w == 2.0
    assert peak == pytest.approx(wn ** 2 / abs(wn ** 2 - 4 + 4j * zeta * wn), rel=1e-14)


@pytest.mark.parametrize("method", METHODS)
def test_feedthrough_above_band_peak(method):
    # H(s) = 2 - 1/(s + 1) = (2 s + 1)/(s + 1): |H| rises from 1 at DC to sigma(D) = 2 at
    # infinity.  On [0, 2] the norm is |H(2j)| = sqrt(17 / 5); on [0, inf) it is 2, at inf.
    sys = ([[-1.0]], [[1.0]], [[-1.0]], [[2.0]])
    assert hinf_norm(*sys, band=(0, 2), method=method) == pytest.approx((np.sqrt(17 / 5), 2.0),
                                                                        rel=1e-14)
    assert hinf_norm(*sys, method=method) == (2.0, np.inf)


@pytest.mark.parametrize("method", METHODS)
def test_all_pass_singular_R(method):
    # (s - a)/(s + a) = 1 - 2a/(s + a) is all-pass, |H| = 1 everywhere: gamma = (1 + 2 tol)
    # makes R = gamma^2 - D^2 ~ 4e-9, so the extended pencil replaces the Hamiltonian.
    a = 2.0
    peak, w = hinf_norm([[-a]], [[1.0]], [[-2 * a]], [[1.0]], band=(0, 12), method=method)
    assert peak == pytest.approx(1.0, rel=1e-14) and 0 <= w <= 12


def test_pencil_crossings_where_R_is_singular():
    # At gamma = sigma_1(D) exactly, R is singular; every crossing reported by the pencil must
    # make gamma a singular value of H(jw) (checked with python-control's evaluation).
    rng = np.random.default_rng(7)
    A, B, C, D = random_modal(rng, modes=3, reals=1, p=2, m=2, zeta=0.05, feedthrough=True)
    gamma = np.linalg.svd(D, compute_uv=False)[0]
    (wc,) = _imaginary_crossings(A[None], B[None], C[None], D[None], np.array([gamma]))
    sys = control.ss(A, B, C, D)
    for w in wc[wc > 1e-6]:
        sv = np.linalg.svd(sys.horner(1j * w)[:, :, 0], compute_uv=False)
        assert np.min(np.abs(sv - gamma)) < 1e-7 * gamma


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("k", range(len(CASES)))
def test_random_full_band_matches_ab13dd(method, k):
    # python-control's linfnorm calls SLICOT AB13DD (the same algorithm, a structured
    # Hamiltonian eigensolver); both are certified to ~1e-10, so 1e-6 is a wide margin.
    A, B, C, D = CASES[k]
    ref, _ = control.linfnorm(control.ss(A, B, C, D), tol=1e-10)
    peak, w = hinf_norm(A, B, C, D, tol=TOL, method=method)
    assert peak == pytest.approx(ref, rel=1e-6)
    if np.isfinite(w):
        _recheck(A, B, C, D, peak, w)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("band", [(0.0, 2.0), (0.0, 12.0), (3.0, 30.0)])
@pytest.mark.parametrize("k", range(len(CASES)))
def test_random_band_matches_dense_sweep(method, band, k):
    A, B, C, D = CASES[k]
    ref, _ = dense_sweep_peak(A, B, C, D, band)
    peak, w = hinf_norm(A, B, C, D, band=band, tol=TOL, method=method)
    assert band[0] <= w <= band[1]
    assert peak == pytest.approx(ref, rel=1e-6)
    _recheck(A, B, C, D, peak, w)


def _recheck(A, B, C, D, peak, w):
    """The harness re-checks sigma_max at the returned frequency.  With this package's own
    evaluation the peak is reproduced to rounding; against the exact value (mpmath) the
    error is bounded by the conditioning of the solve, which for a mode of damping 0.005
    reaches 1e-10 (measured errors stay below 1e-12)."""
    own = np.linalg.svd(freqresp(A, B, C, D, [w])[0], compute_uv=False)[0]
    assert own == pytest.approx(peak, rel=4 * np.finfo(float).eps)
    assert exact_sigma(A, B, C, D, w) == pytest.approx(peak, rel=recheck_tolerance(A, w))


def test_band_respected_when_peak_outside():
    # The largest peaks of these systems sit above 2 rad/s: the [0, 2] norm must be strictly
    # below the full norm, and equal to the [0, 2] sweep (checked above); here the separation.
    hits = 0
    for A, B, C, D in CASES:
        full, wf = hinf_norm(A, B, C, D)
        low, wl = hinf_norm(A, B, C, D, band=(0.0, 2.0))
        assert low <= full * (1 + CERT) and wl <= 2.0
        if wf > 2.0 * 1.05:
            hits += 1
            assert low < full
    assert hits >= 5


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("band", [(0.0, np.inf), (0.0, 12.0)])
def test_batch_equals_single(method, band):
    # same operations per system; a different stacking may change rounding, after which both
    # answers still satisfy the certificate, so compare within it.
    rng = np.random.default_rng(3)
    sys = [random_modal(rng, modes=4, reals=2, p=3, m=3, feedthrough=True) for _ in range(8)]
    A, B, C, D = (np.stack(x) for x in zip(*sys))
    peaks, ws = hinf_norm_batch(A, B, C, D, band=band, tol=TOL, method=method)
    for k in range(len(sys)):
        peak, w = hinf_norm(*sys[k], band=band, tol=TOL, method=method)
        assert peaks[k] == pytest.approx(peak, rel=CERT)
    assert peaks.shape == ws.shape == (8,)


def test_methods_agree_on_lightly_damped_batch():
    rng = np.random.default_rng(11)
    sys = [random_modal(rng, modes=12, reals=4, p=3, m=3) for _ in range(10)]
    A, B, C, D = (np.stack(x) for x in zip(*sys))
    for band in [(0.0, 2.0), (0.0, 12.0), (0.0, np.inf)]:
        ham, _ = hinf_norm_batch(A, B, C, D, band=band)
        swp, _ = hinf_norm_batch(A, B, C, D, band=band, method="sweep")
        np.testing.assert_allclose(swp, ham, rtol=1e-6)


def test_statespace_input():
    sys = control.ss(*second_order(2.0, 0.1))
    assert hinf_norm(sys) == pytest.approx(hinf_norm(*second_order(2.0, 0.1)), rel=0)


def test_unstable_raises_naming_eigenvalue():
    with pytest.raises(ValueError, match=r"eigenvalue 0\.5"):
        hinf_norm([[0.5]], [[1.0]], [[1.0]], None)
    with pytest.raises(ValueError, match="system 1.*eigenvalue"):
        hinf_norm_batch(np.array([[[-1.0]], [[0.0]]]), np.ones((2, 1, 1)), np.ones((2, 1, 1)))


@pytest.mark.parametrize("args,match", [
    (([[-1.0, 0.0]], [[1.0]], [[1.0]], None), r"A must have shape \(n, n\)"),
    (([[-1.0]], [[1.0], [2.0]], [[1.0]], None), "B must have shape"),
    (([[-1.0]], [[1.0]], [[1.0, 2.0]], None), "C must have shape"),
    (([[-1.0]], [[1.0]], [[1.0]], [[1.0, 2.0]]), "D must have shape"),
])
def test_shape_errors(args, match):
    with pytest.raises(ValueError, match=match):
        hinf_norm(*args)


@pytest.mark.parametrize("band", [(2.0, 1.0), (-1.0, 2.0), (np.nan, 1.0), (1.0,)])
def test_band_errors(band):
    with pytest.raises(ValueError, match="band"):
        hinf_norm(*second_order(1.0, 0.1), band=band)


def test_start_frequency_gives_the_same_certified_norm():
    """hinf_norm_batch(start_w=...) starts the Hamiltonian iteration elsewhere; the
    certified result must not depend on it (same norm to the 2 tol certificate)."""
    import vvbench

    p = vvbench.problem("req2")
    rng = np.random.default_rng(3)
    pts = {q.name: rng.uniform(q.low, q.high, 6) for q in p.parameters}
    A, B, C, D = p.lft.statespace_batch(p.normalize(pts))
    ref, _ = hinf_norm_batch(A, B, C, D, band=p.band)
    for w0 in (np.zeros(6), np.full(6, 12.0), rng.uniform(0, 12, 6)):
        got, w = hinf_norm_batch(A, B, C, D, band=p.band, start_w=w0)
        np.testing.assert_allclose(got, ref, rtol=3e-9)
    with pytest.raises(ValueError, match="start_w"):
        hinf_norm_batch(A, B, C, D, band=p.band, start_w=np.full(6, 20.0))


# ------------------------------------------------------------ where the iteration starts
@pytest.mark.parametrize("band", [(0.0, 12.0), (0.5, 3.0)])
def test_modal_start_agrees_with_the_pole_start_on_random_systems(band):
    """Both starts are certified: each peak lies in [true / (1 + 2 TOL), true], so they
    agree to CERT (plus rounding); CASES mix feedthrough, shapes and modes off the band."""
    for A, B, C, D in CASES:
        Ab, Bb, Cb, Db = (X[None] for X in (A, B, C, D))
        modal, wm = hinf_norm_batch(Ab, Bb, Cb, Db, band=band, tol=TOL)
        poles, _ = hinf_norm_batch(Ab, Bb, Cb, Db, band=band, tol=TOL, start="poles")
        np.testing.assert_allclose(modal, poles, rtol=CERT + 1e-12)
        assert band[0] <= wm[0] <= band[1]
        assert exact_sigma(A, B, C, D, wm[0]) == pytest.approx(modal[0], rel=recheck_tolerance(A, wm[0]))


def test_modal_start_agrees_with_the_pole_start_on_benchmark_samples():
    import vvbench

    p = vvbench.problem("req2")
    d = np.random.default_rng(11).uniform(-1, 1, (24, len(p.parameters)))
    A, B, C, D = p.lft.statespace_batch(d)
    modal, w = hinf_norm_batch(A, B, C, D, band=p.band, unstable="inf")
    poles, _ = hinf_norm_batch(A, B, C, D, band=p.band, start="poles", unstable="inf")
    assert np.all(np.isfinite(modal))  # req2's closed loop is stable on the whole box
    np.testing.assert_allclose(modal, poles, rtol=CERT + 1e-12)
    np.testing.assert_allclose([p.value(v, frequency=f) for v, f in zip(p.denormalize(d), w)], modal,
                               rtol=1e-12)  # the frequency reproduces the peak


def test_modal_start_on_defective_and_clustered_systems():
    """A Jordan block (singular eigenvector matrix: the pole start is used) and a sharp
    mode of damping 0.002 beside a real pole at nearly the same rate."""
    A = np.array([[[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, -1.0]],
                  [[-0.01, 5.0, 0.0], [-5.0, -0.01, 0.0], [0.0, 0.0, -0.0100001]]])
    B = np.ones((2, 3, 1))
    C = np.ones((2, 1, 3))
    D = np.zeros((2, 1, 1))
    for band in [(0.0, 12.0), (1.0, 4.0)]:
        ref = [dense_sweep_peak(A[k], B[k], C[k], D[k], band)[0] for k in range(2)]
        peak, w = hinf_norm_batch(A, B, C, D, band=band)
        np.testing.assert_allclose(peak, ref, rtol=1e-6)  # the dense sweep's own accuracy
        np.testing.assert_allclose(peak, hinf_norm_batch(A, B, C, D, band=band, start="poles")[0],
                                   rtol=CERT + 1e-12)
        assert np.all((band[0] <= w) & (w <= band[1]))


def test_unstable_systems_give_inf_on_request():
    stable = second_order(2.0, 0.1)
    A = np.stack([stable[0], [[0.0, 1.0], [-4.0, 0.4]], stable[0]])
    B, C = np.stack([stable[1]] * 3), np.stack([stable[2]] * 3)
    peak, w = hinf_norm_batch(A, B, C, band=(0.0, 12.0), unstable="inf")
    assert peak[1] == np.inf and np.isnan(w[1])
    # the resonant peak of the stable ones (Ogata, sec. 8-2)
    np.testing.assert_allclose(peak[[0, 2]], 1 / (0.2 * np.sqrt(0.99)), rtol=1e-12)
    with pytest.raises(ValueError, match="system 1: the system is not stable"):
        hinf_norm_batch(A, B, C, band=(0.0, 12.0))
    assert hinf_norm(A[1], B[1], C[1], band=(0.0, 12.0), unstable="inf")[0] == np.inf


@pytest.mark.parametrize("kw,match", [({"start": "grid"}, "start must be one of"),
                                      ({"unstable": "nan"}, "unstable must be")])
def test_option_errors(kw, match):
    with pytest.raises(ValueError, match=match):
        hinf_norm(*second_order(1.0, 0.1), **kw)


# ------------------------------------------------------------ the uncertified modal value
@pytest.mark.parametrize("band", [(0.0, 2.0), (0.0, 12.0), (3.0, 30.0)])
def test_modal_method_is_a_lower_bound_exact_at_its_frequency(band):
    """``method="modal"`` returns the gain at a frequency of the band: at most the certified
    norm (which is at least the true one), and reproduced there as the harness re-checks it."""
    for A, B, C, D in CASES:
        Ab, Bb, Cb, Db = (X[None] for X in (A, B, C, D))
        cert, _ = hinf_norm_batch(Ab, Bb, Cb, Db, band=band, tol=TOL)
        peak, w = hinf_norm_batch(Ab, Bb, Cb, Db, band=band, method="modal")
        assert band[0] <= w[0] <= band[1]
        assert peak[0] <= cert[0] * (1 + 1e-12)
        _recheck(A, B, C, D, peak[0], w[0])


def test_modal_method_on_benchmark_samples_and_unbounded_bands():
    """On the closed loops of the narrow-band problem the modal sweep finds the certified peak
    (as measured when the method was introduced: the Hamiltonian test then finds no higher
    crossing, so both return the same evaluation); on an unbounded band the method is the
    certified one."""
    import vvbench

    p = vvbench.problem("req2:loop2:band=11-12@initial")
    d = np.random.default_rng(5).uniform(-1, 1, (24, len(p.parameters)))
    A, B, C, D = p.lft.statespace_batch(d)
    cert, _ = hinf_norm_batch(A, B, C, D, band=p.band, unstable="inf")
    peak, _ = hinf_norm_batch(A, B, C, D, band=p.band, unstable="inf", method="modal")
    np.testing.assert_allclose(peak, cert, rtol=CERT)
    sys = [random_modal(np.random.default_rng(7), modes=4, reals=2, p=2, m=2) for _ in range(3)]
    A, B, C, D = (np.stack(x) for x in zip(*sys))
    np.testing.assert_array_equal(hinf_norm_batch(A, B, C, D, method="modal")[0],
                                  hinf_norm_batch(A, B, C, D)[0])
