"""The storage-function bound of the worst-case H2 norm: sound on closed-form and computed worst cases,
tight where it should be, re-verified by dgcheck, tampering and inapplicable systems refused."""

import copy
import math

import numpy as np
import pytest

from vvbench import Result
from vvbench.certificates import CertificateError, H2Dissipation
from vvbench.mu import dissipation_applicable, h2_dissipation
from vvbench.lft.structure import Block, BlockStructure
from vvbench.mu.h2_lmi import channel_scaling
from vvbench_plugins.dgcheck import check_dissipation

from ..toys import FilteredCubicH2Toy, FilteredDampedModeH2Toy, FilteredFirstOrderH2Toy, FirstOrderH2Toy, IllPosedH2Toy


@pytest.fixture(scope="module")
def first_order():
    toy = FilteredFirstOrderH2Toy()
    got = h2_dissipation(toy.lft)
    assert got.certificate is not None, got.status
    return toy, got


def test_first_order_chain_bound_is_its_closed_form_worst_case(first_order):
    """b / ((s + a)(s + 1)), a in [0.5, 2]: the worst case b / sqrt(2 a1 (1 + a1)) = 1.632993.

    The storage follows ``a`` exactly here: measured 9.6e-4 above the truth with the default
    strictness of 1e-3 of the nominal squared norm.  The slack is
    that strictness (in the square, so about half of it in the norm, times the storage's size
    over the nominal's) and the solver's tolerance (1e-8), so 2e-3 is a bound with room."""
    toy, got = first_order
    assert toy.truth() == pytest.approx(toy.h2norm({"a": 0.5}), rel=1e-12)  # the closed form
    assert toy.truth() <= got.value <= toy.truth() * (1 + 2e-3)


def test_the_sensitivity_is_the_closed_form_slope_of_the_worst_case(first_order):
    """The range of ``a`` shrunk to ``1 - eps`` of itself about its centre 1.25 moves the worst
    case to ``a1 = 0.5 + 0.75 eps``; the bound follows the closed form ``b / sqrt(2 a1 (1 + a1))``
    (within its 1e-3 slack), whose relative fall per unit ``eps`` is ``0.375 (1 / a1 + 1 / (1 +
    a1)) = 1`` at ``eps = 0``.  The dual's first-order estimate must give it within 1 % (measured
    1.00066; a finite difference of two solves, eps = 0.01, gives 0.988)."""
    _, got = first_order
    assert set(got.sensitivity) == {"a"}
    assert got.sensitivity["a"] == pytest.approx(1.0, rel=1e-2)


def test_the_checker_accepts_the_storage(first_order):
    toy, got = first_order
    ok, why = check_dissipation(toy, Result(upper_bound=got.value, certificate=got.certificate.to_json()))
    assert ok, why
    assert "certifies H2 <=" in why


def test_damped_mode_bound_is_sound_and_exact_up_to_its_strictness():
    """The damped mode behind a filter: the storage bound is above the worst member (0.729969,
    computed on 401 values of wn) on the box and on sub-boxes at its worst end, every bound
    accepted by dgcheck.  A storage quadratic in ``(x, p)`` bounds the whole box up to the
    strictness of its inequalities: measured 1.0e-2, 1.0e-3, 1.0e-4, 1.0e-5 above the truth with
    strictness 1e-3 (the default), 1e-4, 1e-5, 1e-6, a slack about ten times the strictness; at
    1e-6 it must be within 1e-4 (ten times that again, for the solver's tolerance).  A Popov
    storage gave 0.8537 on the box, 17 % above."""
    toy = FilteredDampedModeH2Toy()
    truth = toy.truth()
    for hi in (2.2, 2.0, 1.85):
        lfr = toy.lft.restrict({"wn": (1.8, hi)})
        got = h2_dissipation(lfr)
        sub = copy.copy(toy)
        sub.lft = lfr
        ok, why = check_dissipation(sub, Result(upper_bound=got.value, certificate=got.certificate))
        assert ok, why
        assert truth <= got.value <= truth * (1 + 100 * 1e-3)
    tight = h2_dissipation(toy.lft, margin=1e-6)
    ok, why = check_dissipation(toy, Result(upper_bound=tight.value, certificate=tight.certificate))
    assert ok, why
    assert truth <= tight.value <= truth * (1 + 1e-4)


def _tampered(got, change):
    c = copy.deepcopy(got.certificate.to_json())
    change(c)
    return c


def _scaled(key, factor):
    def change(c):
        c[key] = (np.asarray(c[key]) * factor).tolist()
    return change


def _block(key, factor):
    def change(c):
        c["blocks"][0][key] = (np.asarray(c["blocks"][0][key]) * factor).tolist()
    return change


def _coupling(factor):
    """The storage's cross terms between the states and the parameter channels, times ``factor``."""
    def change(c):
        P, n = np.asarray(c["P"]), len(c["scaling"])
        P[:n, n:] *= factor
        P[n:, :n] *= factor
        c["P"] = P.tolist()
    return change


@pytest.mark.parametrize("change, message", [
    (_scaled("P", 0.9), "dissipation inequality fails|lower bound fails"),   # a smaller storage: a lower claim
    (_block("X", -1.0), "not positive definite"),                             # a multiplier of the wrong sign
    (_coupling(50.0), "fails"),                                               # a storage coupling that breaks both
    (lambda c: c["blocks"][0].update(H=[[1.0]]), "belongs to version 1"),      # a Popov term in version 2
    (lambda c: c.update(value=0.99 * c["value"]), "above the claimed"),
    (_scaled("scaling", 3.0), "power of two|powers of two"),
    (_scaled("scaling", 2.0**-1030), "underflows|power of two"),
    (lambda c: c["structure"][0].update(rows=2), "expected a 4x4|expected a 2x2|structure"),
    (lambda c: c.update(channel_scaling=[0.75]), "power of two"),
    (lambda c: c.update(channel_scaling=[0.5, 0.5]), "expected 1 entries"),
    (lambda c: c.update(channel_scaling=[2.0**-1070]), "underflows"),
])
def test_the_checker_rejects_a_tampered_storage(first_order, change, message):
    toy, got = first_order
    ok, why = check_dissipation(toy, Result(upper_bound=got.value, certificate=_tampered(got, change)))
    assert not ok
    assert any(m in why for m in message.split("|")), why


def test_the_checker_rejects_an_upper_bound_below_the_certificate(first_order):
    toy, got = first_order
    ok, why = check_dissipation(toy, Result(upper_bound=0.99 * got.value, certificate=got.certificate))
    assert not ok and "below the certified value" in why


def test_a_malformed_certificate_names_its_field(first_order):
    _, got = first_order
    c = got.certificate.to_json()
    c["blocks"][0]["Y"] = [[0.0, 1.0], [1.0, 0.0]]  # symmetric where a skew matrix is expected
    with pytest.raises(CertificateError, match=r"blocks\[0\]\.Y: expected a skew matrix"):
        H2Dissipation.from_json(c)


def test_a_system_fed_directly_by_its_inputs_is_refused():
    """b / (s + a): the input drives the uncertain state itself (C1 B2 = 1), so the storage at
    the impulse depends on the parameter; the bound does not apply and says why."""
    lfr = FirstOrderH2Toy().lft
    assert "C1 B2" in dissipation_applicable(lfr)
    with pytest.raises(ValueError, match="cannot bound this system: .*C1 B2"):
        h2_dissipation(lfr)


def test_a_box_with_unstable_members_has_no_bound():
    """b / ((s + a)(s + 1)) with a in [-0.5, 2]: stable at its centre, unstable for a < 0
    (infinite H2 norm there); no storage can exist (it would prove every member stable), and
    none is claimed."""
    toy = FilteredFirstOrderH2Toy(a1=-0.5, a2=2.0)
    got = h2_dissipation(toy.lft)
    assert got.certificate is None and math.isinf(got.value), got.status


def test_a_loop_beyond_small_gain_is_bounded_and_checked():
    """b / ((s + a^3)(s + 1)), a in [1, 3]: ||D11|| = 2.414 (a product of three copies of a), so the
    small-gain test cannot show the loop well posed; the dissipation inequality does (the
    module's docstring), and the bound is the closed form's 1 within the same allowance as the
    first-order chain (measured 4.7e-5 above), accepted by
    dgcheck; the multipliers live in the certificate's channel scaling, and without it they
    prove nothing (the dissipation inequality then fails by 352)."""
    toy = FilteredCubicH2Toy()
    A, B, C, D = toy.lft.interconnection()
    assert np.linalg.norm(D[:3, :3], 2) > 2.4
    assert toy.truth() == pytest.approx(1.0, rel=1e-12)
    assert toy.h2norm({"a": 1.0}) == pytest.approx(1.0, rel=1e-9)  # the closed form, computed
    assert dissipation_applicable(toy.lft) == ""
    got = h2_dissipation(toy.lft)
    assert got.certificate is not None, got.status
    assert 1.0 <= got.value <= 1.0 + 2e-3
    cert = got.certificate.to_json()
    ok, why = check_dissipation(toy, Result(upper_bound=got.value, certificate=cert))
    assert ok, why
    assert cert["channel_scaling"] != [1.0, 1.0, 1.0]
    del cert["channel_scaling"]
    ok, why = check_dissipation(toy, Result(upper_bound=got.value, certificate=cert))
    assert not ok and "dissipation inequality fails" in why, why


def _balanced(B1, C1, D11, c):
    """Each channel's row and column norms (its diagonal entry left out) in the scaled loop."""
    M = D11 * (c[None, :] / c[:, None])
    M = M - np.diag(np.diag(M))
    rows = np.hypot(np.linalg.norm(C1 / c[:, None], axis=1), np.linalg.norm(M, axis=1))
    cols = np.hypot(np.linalg.norm(B1 * c[None, :], axis=0), np.linalg.norm(M, axis=0))
    return rows, cols, np.linalg.norm(M + np.diag(np.diag(D11)), 2)


def test_channel_scaling_balances_a_strictly_triangular_loop():
    """A chain of three channels, each feeding the next with gain 1024, each seen once by the
    states: Osborne's balancing (exact here: the balanced scales, 32, 1, 1/32, are powers of
    two) leaves every channel's row and column norms equal, and takes the loop's norm from 1024
    down to 32 (the chain's gains spread over its channels).  One repeated block of three
    channels balances the same way, channel by channel."""
    A, B1, C1 = -np.eye(2), np.array([[1.0, 0, 0], [0, 0, 1.0]]), np.array([[1.0, 0], [0, 0], [0, 1.0]])
    D11 = np.diag([1024.0, 1024.0], 1)
    c = channel_scaling(A, B1, C1, D11, BlockStructure([Block(f"d{i}", "real", 1) for i in range(3)]))
    assert np.array_equal(c, channel_scaling(A, B1, C1, D11, BlockStructure([Block("d", "real", 3)])))
    assert np.all(np.frexp(c)[0] == 0.5)
    rows, cols, norm = _balanced(B1, C1, D11, c)
    assert np.allclose(rows, cols), (rows, cols)
    assert np.linalg.norm(D11, 2) == 1024 and norm == 32


def test_channel_scaling_tames_the_full_sets_rotation():
    """Req3's full set on a sub-box (theta within 5 deg of 0, four parameters halved): theta's
    nested rotations give ``||D11|| = 48.7`` with a spectral radius of 0.11, where Clarabel
    stops on a numerical error; balanced, the loop's norm is below 1 (0.25 measured; a diagonal
    similarity cannot go below the spectral radius, and no channel needs more).  Osborne's
    balance makes each channel's row and column norms equal; rounding every scale to a power of
    two moves it by at most a factor sqrt(2), so an entry of the channel's row or column by at
    most 2 (its own scale and the other end's), and their ratio stays within a factor of 4."""
    import vvbench
    from vvbench.mu.h2_lmi import state_scaling

    lfr = vvbench.problem("req3@optimal").lft.restrict(
        {"theta": (-math.radians(5), math.radians(5)), "mB": (800, 1000), "JBxx": (60, 75),
         "JByy": (32, 40), "JBzz": (64, 80)})
    A, B, C, D = lfr.interconnection()
    R = lfr.structure.rows
    t = state_scaling(A, B, C)
    A, B, C = A * (t[None, :] / t[:, None]), B / t[:, None], C * t[None, :]
    D11 = D[:R, :R]
    c = channel_scaling(A, B[:, :R], C[:R], D11, lfr.structure)
    rows, cols, norm = _balanced(B[:, :R], C[:R], D11, c)
    assert np.linalg.norm(D11, 2) > 40 and max(abs(np.linalg.eigvals(D11))) < 0.2
    assert norm < 1
    live = (rows > 0) & (cols > 0)
    assert np.all((rows[live] / cols[live] >= 0.25) & (rows[live] / cols[live] <= 4.0))


def test_a_box_where_the_loop_is_ill_posed_has_no_bound():
    """f = 1 + delta / (2 (1 - 2 delta)) on [-1, 1]: the loop is ill posed at delta = 1/2 and the
    members just above it are unstable; a storage would prove the loop well posed on the box
    (the module's docstring), so none exists, and none is claimed."""
    toy = IllPosedH2Toy()
    assert max(np.linalg.eigvals(toy.lft.statespace({"a": 0.6}).A).real) > 0
    assert max(np.linalg.eigvals(toy.lft.statespace({"a": 0.0}).A).real) < 0
    got = h2_dissipation(toy.lft)
    assert got.certificate is None and math.isinf(got.value), got.status


def test_the_checker_names_a_storage_of_the_wrong_size(first_order):
    """A storage built as a record (not read from JSON, which checks its size) of neither the
    states' size nor the states' and channels': refused with both sizes named."""
    import dataclasses

    toy, got = first_order
    cert = dataclasses.replace(got.certificate, P=np.eye(len(got.certificate.P) + 1))
    ok, why = check_dissipation(toy, Result(upper_bound=got.value, certificate=cert))
    assert not ok and "the storage P is" in why and "expected" in why, why
