"""The uncertain-system algebra against python-control and closed forms."""

import math

import control
import numpy as np
import pytest

from vvbench.lft import LFR, Parameter, append, hstack, interconnect, vstack

W = np.array([0.0, 0.3, 1.0, 7.0, 100.0])
# LU solves on systems of a few states: errors are a few ulp times the
# condition number of (jwI - A); 1e-10 relative leaves wide margin.
RTOL = 1e-10


def rand_ss(rng, n, p, m):
    sys = control.rss(n, p, m)
    return sys


def resp(sys, w):
    """control's frequency response as (K, p, m)."""
    fr = control.frequency_response(sys, w)
    H = np.asarray(fr.complex).reshape(sys.noutputs, sys.ninputs, len(w))
    return np.moveaxis(H, -1, 0)


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def test_statespace_round_trip(rng):
    np.random.seed(1)
    g = control.rss(4, 2, 3)
    H = LFR.from_statespace(g)
    assert H.shape == (2, 3) and H.nstates == 4
    np.testing.assert_allclose(H.freqresp({}, W), resp(g, W), rtol=RTOL, atol=1e-12)


@pytest.mark.parametrize("op", ["series", "sum", "diff", "feedback", "inverse", "transpose", "hstack", "vstack"])
def test_operations_match_control(op):
    np.random.seed(2)
    a = control.rss(3, 2, 2)
    b = control.rss(2, 2, 2)
    b.D[:] = np.eye(2) * 3 + b.D  # invertible feedthrough for the inverse
    A, B = LFR.from_statespace(a), LFR.from_statespace(b)
    ref = {
        "series": lambda: (A @ B, a * b),
        "sum": lambda: (A + B, a + b),
        "diff": lambda: (A - B, a - b),
        "feedback": lambda: (A.feedback(B), control.feedback(a, b)),
        "inverse": lambda: (B.inv(), None),
        "transpose": lambda: (A.T, None),
        "hstack": lambda: (hstack([A, B]), None),
        "vstack": lambda: (vstack([A, B]), None),
    }[op]
    got, want = ref()
    Hg = got.freqresp({}, W)
    if op == "inverse":
        Hw = np.linalg.inv(resp(b, W))
    elif op == "transpose":
        Hw = np.swapaxes(resp(a, W), 1, 2)
    elif op == "hstack":
        Hw = np.concatenate([resp(a, W), resp(b, W)], axis=2)
    elif op == "vstack":
        Hw = np.concatenate([resp(a, W), resp(b, W)], axis=1)
    else:
        Hw = resp(want, W)
    np.testing.assert_allclose(Hg, Hw, rtol=RTOL, atol=1e-11)


def test_parameter_blocks_merge_and_evaluate_exactly():
    k = Parameter.relative("k", 2.0, 0.5)  # [1, 3]
    c = Parameter("c", 0.5, 0.0, 1.0)
    K = LFR.parameter(k)
    C = LFR.parameter(c)
    # H = (k + c k) / (1 + k^2): k appears 3 times in the expression
    H = (K + C @ K) @ (LFR.constant(1.0) + K @ K).inv()
    assert H.repetitions == {"k": 4, "c": 1}
    for kv, cv in [(1.0, 0.0), (2.5, 0.3), (3.0, 1.0)]:
        got = H.freqresp({"k": kv, "c": cv}, [0.0])[0, 0, 0]
        assert got == pytest.approx((kv + cv * kv) / (1 + kv * kv), rel=1e-13)


def test_substitute_leaves_an_lft_over_the_rest():
    k = Parameter.relative("k", 2.0, 0.5)
    c = Parameter("c", 0.5, 0.0, 1.0)
    H = (LFR.parameter(k) + LFR.parameter(c)).inv()
    Hk = H.fix(k=3.0)
    assert Hk.repetitions == {"c": 1}
    assert Hk.freqresp({"c": 0.25}, [0.0])[0, 0, 0] == pytest.approx(1 / 3.25, rel=1e-14)


def test_dynamic_lft_with_parameter_in_the_loop():
    """``1 / (s + a)`` with ``a`` uncertain: the pole moves with ``a``."""
    a = Parameter.relative("a", 2.0, 0.5)
    integ = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
    H = integ.feedback(LFR.parameter(a))
    w = np.array([0.0, 1.0, 10.0])
    for av in (1.0, 2.0, 3.0):
        np.testing.assert_allclose(H.freqresp({"a": av}, w)[:, 0, 0], 1 / (1j * w + av), rtol=1e-13)
    assert H.statespace({"a": 3.0}).A[0, 0] == pytest.approx(-3.0)


def test_batch_equals_single_points():
    a = Parameter.relative("a", 2.0, 0.5)
    integ = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
    H = integ.feedback(LFR.parameter(a))
    vals = np.array([1.0, 1.7, 2.9])
    Hb = H.freqresp({"a": vals}, W)
    assert Hb.shape == (3, len(W), 1, 1)
    for i, v in enumerate(vals):
        np.testing.assert_allclose(Hb[i], H.freqresp({"a": v}, W), rtol=1e-13)


def test_interconnect_uses_each_system_once():
    k = Parameter.relative("k", 2.0, 0.5)
    Kp = LFR.parameter(k)
    plant = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])  # 1/s
    # y = plant(u), u = k (r - y), outputs [y; u]
    H = interconnect(
        systems=[(plant, [("p.u", 1)], [("y", 1)]), (Kp, [("k.e", 1)], [("u", 1)])],
        connections={"p.u": [("u", 1.0)], "k.e": [("r", 1.0), ("y", -1.0)]},
        inputs=[("r", 1)],
        outputs=[("y", [("y", 1.0)]), ("u", [("u", 1.0)])],
    )
    assert H.repetitions == {"k": 1}
    w = np.array([0.5, 3.0])
    for kv in (1.0, 3.0):
        s = 1j * w
        np.testing.assert_allclose(H.freqresp({"k": kv}, w)[:, 0, 0], kv / (s + kv), rtol=1e-13)
        np.testing.assert_allclose(H.freqresp({"k": kv}, w)[:, 1, 0], kv * s / (s + kv), rtol=1e-13)


def test_frequency_lft_closes_to_the_response():
    k = Parameter.relative("k", 2.0, 0.5)
    integ = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
    H = integ.feedback(LFR.parameter(k) @ LFR.parameter(k))
    st, Mw = H.frequency_lft(W[1:])
    assert st.rows == 2
    d = k.normalize(2.7)
    Delta = d * np.eye(2)
    for j, w in enumerate(W[1:]):
        M = Mw[j]
        F = M[2:, 2:] + M[2:, :2] @ Delta @ np.linalg.solve(np.eye(2) - M[:2, :2] @ Delta, M[:2, 2:])
        assert F[0, 0] == pytest.approx(1 / (1j * w + 2.7**2), rel=1e-12)


def test_solve_and_eig_methods_agree():
    np.random.seed(5)
    g = control.rss(6, 2, 2)
    H = LFR.from_statespace(g)
    np.testing.assert_allclose(H.freqresp({}, W, method="eig"), H.freqresp({}, W, method="solve"), rtol=1e-9)


def test_bad_input_messages():
    k = Parameter.relative("k", 2.0, 0.5)
    H = LFR.parameter(k)
    with pytest.raises(ValueError, match="unknown parameter.*'q'"):
        H.freqresp({"q": 1.0}, [1.0])
    with pytest.raises(ValueError, match="value 5.0 is outside its range"):
        H.freqresp({"k": 5.0}, [1.0])
    with pytest.raises(ValueError, match="do not match"):
        LFR.constant(np.ones((2, 3))) @ LFR.constant(np.ones((2, 2)))
    with pytest.raises(ValueError, match="shapes"):
        LFR.constant(np.ones((2, 3))) + LFR.constant(np.ones((2, 2)))
    with pytest.raises(ValueError, match="two different parameters"):
        append(LFR.parameter(k), LFR.parameter(Parameter.relative("k", 3.0, 0.5)))
    with pytest.raises(ValueError, match="singular"):
        LFR.constant(np.zeros((2, 2))).inv()


def test_interconnection_is_the_frequency_lft():
    k = Parameter.relative("k", 2.0, 0.5)
    integ = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
    H = integ.feedback(LFR.parameter(k))
    A, B, C, D = H.interconnection()
    _, Mw = H.frequency_lft([2.0])
    np.testing.assert_allclose(C @ np.linalg.solve(2j * np.eye(len(A)) - A, B) + D, Mw[0], rtol=1e-14)


def test_restrict_to_a_sub_box_is_exact():
    import vvbench

    p = vvbench.problem("req2")
    L = p.lft
    sub = {"mB": (800.0, 900.0), "w1": (6.0, 6.72), "theta": (-0.5, -0.1)}
    Ls = L.restrict(sub)
    assert Ls.repetitions == L.repetitions
    rng = np.random.default_rng(2)
    w = np.array([0.5, 5.0, 11.7])
    for _ in range(5):
        v = {q.name: rng.uniform(*sub.get(q.name, (q.low, q.high))) for q in p.parameters}
        np.testing.assert_allclose(Ls.freqresp(v, w), L.freqresp(v, w), rtol=1e-10, atol=1e-13)
    # the corners of the sub-box are the normalized corners of the restricted LFR
    ps = {q.name: q for q in Ls.parameters}
    assert ps["theta"].denormalize(-1.0) == pytest.approx(-0.5) and ps["theta"].denormalize(1.0) == pytest.approx(-0.1)
    with pytest.raises(ValueError, match="outside its range"):
        L.restrict({"mB": (700.0, 900.0)})


def test_a_tan2_angle_maps_and_restricts_exactly():
    """``delta = tan(theta / 2)`` on [-pi/2, pi/2]; a sub-range is affine in it, as for 'tan4'."""
    half = Parameter("phi", 0.0, -math.pi / 2, math.pi / 2, "rad", "tan2", period=math.pi)
    for th in (-math.pi / 2, -0.7, 0.0, 0.3, math.pi / 2):
        assert half.normalize(th) == pytest.approx(math.tan(th / 2), abs=1e-15)
        assert half.denormalize(half.normalize(th)) == pytest.approx(th, abs=1e-14)
    sub, c, h = half.restrict(0.2, 1.0)
    assert sub.map == "tan2" and sub.period == math.pi
    for d in (-1.0, 0.0, 0.5, 1.0):  # the old normalized value of the new one
        assert half.normalize(sub.denormalize(d)) == pytest.approx(c + h * d, abs=1e-15)
    assert sub.denormalize(-1.0) == pytest.approx(0.2) and sub.denormalize(1.0) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="'tan2' angle must lie inside \\(-pi, pi\\)"):
        Parameter("phi", 0.0, -math.pi, 1.0, "rad", "tan2")


@pytest.mark.parametrize("pid", ["req2", "req3", "req2:loop2:band=11-12@initial"])
def test_frequency_response_through_M_is_the_state_space_response(pid):
    """``LFR.frequency_response`` (``F_u(M(jw), Delta)``, the states closed once per frequency)
    equals the state-space route (the parameters closed at each point, then the states) at
    random points of the benchmark's closed loops, 0 to 12 rad/s: both are backward-stable
    solves of 30 to 40 unknowns, so they agree to rounding (measured 1.5e-14 of the largest
    response; 1e-12 asserted)."""
    import vvbench
    from vvbench.numerics import freqresp_batch

    lfr = vvbench.problem(pid).lft
    D = np.random.default_rng(7).uniform(-1, 1, (40, len(lfr.parameter_blocks)))
    w = np.array([0.0, 1e-3, 0.5, 5.7546, 11.5, 12.0])
    got = lfr.frequency_response(D, w)
    want = freqresp_batch(*lfr.statespace_batch(D), w)
    assert got.shape == want.shape == (40, len(w)) + lfr.shape
    assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()


def test_frequency_response_where_M_has_a_pole_on_the_axis():
    """``1 / (s + a)`` with ``a`` in ``[-1, 1]``, nominal 0: ``M(jw)`` (the parameter channel
    open: an integrator) has a pole at ``w = 0``, the response at ``a != 0`` has not, and there it
    is ``1 / (jw + a)`` (taken the state-space way); at the other frequencies through ``M``."""
    a = Parameter("a", 0.0, -1.0, 1.0)
    integ = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
    H = integ.feedback(LFR.parameter(a))
    av = np.array([0.5, -0.25, 1.0])
    w = np.array([0.0, 2.0])
    with pytest.raises(np.linalg.LinAlgError):  # M(j0) does not exist
        H.frequency_lft([0.0])
    got = H.frequency_response(av[:, None], w)[:, :, 0, 0]
    np.testing.assert_allclose(got, 1.0 / (1j * w[None, :] + av[:, None]), rtol=1e-13)


def test_frequency_response_rejects_points_of_the_wrong_shape():
    lfr = LFR.parameter(Parameter("a", 0.0, -1.0, 1.0))
    with pytest.raises(ValueError, match=r"deltas must have shape \(N, 1\)"):
        lfr.frequency_response(np.zeros((3, 2)), [1.0])


@pytest.mark.parametrize("pid", ["req2", "req2:band=11-12@initial"])
def test_frequency_response_pairs_are_the_responses_at_each_points_own_frequency(pid):
    """``LFR.frequency_response_pairs`` (point ``i`` at ``w[i]``) equals ``frequency_response`` of
    that point at that frequency: the same two solves, stacked over pairs (1e-12 of the largest
    response: both backward stable, as above)."""
    import vvbench

    lfr = vvbench.problem(pid).lft
    rng = np.random.default_rng(11)
    D = rng.uniform(-1, 1, (12, len(lfr.parameter_blocks)))
    w = rng.uniform(0.0, 12.0, 12)
    got = lfr.frequency_response_pairs(D, w)
    want = np.stack([lfr.frequency_response(D[i:i + 1], [w[i]])[0, 0] for i in range(len(w))])
    assert got.shape == (12,) + lfr.shape
    assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()
    with pytest.raises(ValueError, match="expected one frequency per point \\(12\\), got 3"):
        lfr.frequency_response_pairs(D, w[:3])


def test_frequency_response_pairs_where_M_has_a_pole_on_the_axis():
    """The integrator toy of the test above: ``M(j0)`` does not exist, so the pairs go the
    state-space way, ``1 / (jw + a)``."""
    a = Parameter("a", 0.0, -1.0, 1.0)
    integ = LFR.from_statespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])
    H = integ.feedback(LFR.parameter(a))
    av, w = np.array([0.5, -0.25, 1.0]), np.array([0.0, 2.0, 0.0])
    got = H.frequency_response_pairs(av[:, None], w)[:, 0, 0]
    np.testing.assert_allclose(got, 1.0 / (1j * w + av), rtol=1e-13)
