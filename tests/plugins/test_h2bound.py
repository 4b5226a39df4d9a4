"""``h2-bound`` and its certificate: sound bounds on closed-form cases, checked by ``dgcheck``, tampering rejected."""

import copy
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import vvbench
from vvbench import Result
from vvbench.harness.runner import plan
from vvbench.mu import h2_cover
from vvbench_plugins.dgcheck import check_boxes, check_dissipation, check_h2
from vvbench_plugins.h2bound import H2Bound
from vvbench_plugins.vertex import Vertex

from ..toys import BiproperToy, DampedModeH2Toy, FilteredDampedModeH2Toy, FirstOrderH2Toy, RotatedH2Toy


@pytest.fixture(scope="module")
def first_order():
    toy = FirstOrderH2Toy()
    got = h2_cover(toy.lft, toy.truth(), rel=0.05)
    return toy, got.value, got.certificate(toy.lft.structure, *toy.lft.shape)


def test_checker_accepts_the_cover(first_order):
    toy, value, cert = first_order
    ok, why = check_h2(toy, Result(upper_bound=value, certificate=cert))
    assert ok, why
    assert "certify H2 <=" in why


def _tampered(cert, change):
    c = copy.deepcopy(cert)
    change(c)
    return c


def _shift(c):  # a middle piece starts later: a gap before it
    p = c["columns"][0][len(c["columns"][0]) // 2]
    p["lo"] += 0.1 * (p["hi"] - p["lo"])


def _lower(c):  # a piece claims 10 % less than its scalings prove
    p = c["columns"][0][len(c["columns"][0]) // 2]
    p["value"] *= 0.9


@pytest.mark.parametrize("change, message", [
    (_shift, "gap"),
    (lambda c: c["columns"][0].pop(), "not covered"),                     # the tail beyond the last piece removed
    (_lower, "LMI fails|certify"),
    (lambda c: c.update(value=0.99 * c["value"]), "above the claimed"),
    (lambda c: c["columns"][0][-1].update(power=0), "power >= 1"),       # a constant bound up to infinity
])
def test_checker_rejects_a_tampered_cover(first_order, change, message):
    toy, value, cert = first_order
    ok, why = check_h2(toy, Result(upper_bound=value, certificate=_tampered(cert, change)))
    assert not ok
    assert any(m in why for m in message.split("|")), why


def test_checker_rejects_an_upper_bound_below_the_certificate(first_order):
    toy, value, cert = first_order
    ok, why = check_h2(toy, Result(upper_bound=0.99 * value, certificate=cert))
    assert not ok and "below the certified value" in why


def test_branch_and_bound_closes_on_a_damped_mode():
    """1 / (s^2 + 2 zeta wn s + wn^2), wn in [1.8, 2.2]: the worst case 1.46385 lies far below the
    box's cover (3.09 at rel = 0.05); the bound of the split boxes falls towards it."""
    toy = DampedModeH2Toy()
    ubs = []
    for boxes in (1, 4):
        res, _ = H2Bound(rel=0.05, max_boxes=boxes)._bound(toy, time.monotonic() + 600, seed=0)
        assert res.lower_bound == pytest.approx(toy.truth(), rel=1e-6)  # the search finds wn = 1.8
        assert res.upper_bound >= toy.truth()
        ok, why = (check_boxes if boxes > 1 else check_h2)(toy, res)
        assert ok, why
        ubs.append(res.upper_bound)
    assert ubs[1] < 0.8 * ubs[0]  # measured: 3.09 -> 2.08


@pytest.fixture(scope="module")
def damped_trees():
    """The damped mode's branch and bound at 4 boxes, its halves covered from scratch and with
    their parents' pieces (the windows only)."""
    toy = DampedModeH2Toy()
    out = {}
    for inherit in (False, True):
        res, solves = H2Bound(rel=0.05, max_boxes=4, inherit=inherit)._bound(toy, time.monotonic() + 600, seed=0)
        out[inherit] = res, solves
    return toy, out


def test_halves_that_keep_their_parents_pieces_are_checked_and_cheaper(damped_trees):
    """The halves covered on their windows alone are as sound (dgcheck re-verifies every node's
    shared pieces on its own box) and take far fewer solves for as tight a bound: measured 2.103
    with 136 solves against 2.095 with 239 from scratch (the worst case 1.46385).  Which of the
    two bounds is lower depends on the rounding of the D-G solves (summing the IPM's Schur
    complement in another order gave 2.085 against 2.102), so they are compared within 1 %."""
    toy, runs = damped_trees
    (scratch, s0), (kept, s1) = runs[False], runs[True]
    assert "shared" in kept.certificate["tree"] and "shared" not in scratch.certificate["tree"]
    for res in (scratch, kept):
        ok, why = check_boxes(toy, res)
        assert ok and "on 4 boxes" in why, why
        assert res.upper_bound >= toy.truth()
    assert kept.upper_bound < 1.01 * scratch.upper_bound and s1 < 0.75 * s0


def _shared(cert):
    return cert["tree"]["shared"]["columns"][0]


@pytest.mark.parametrize("change, message", [
    # a shared piece lowered to 0.3 of its level: a level is at most 2.4 times its D-G bound (the
    # ladder's slack 4 rel at rel 0.05, times the nominal's rise), so this one is below the gain
    (lambda c: _shared(c)[len(_shared(c)) // 2].update(value=0.3 * _shared(c)[len(_shared(c)) // 2]["value"]),
     "its shared pieces"),
    (lambda c: c["tree"].pop("shared"), "not covered|gap"),                         # the root's pieces removed
    # the root's pieces moved to its lower half: checked on the half's box, where its scalings fail
    (lambda c: c["tree"]["children"][0].update(shared=c["tree"].pop("shared")), "its shared pieces|gap"),
])
def test_tampered_shared_pieces_are_rejected(damped_trees, change, message):
    toy, runs = damped_trees
    res = runs[True][0]
    cert = copy.deepcopy(res.certificate)
    change(cert)
    ok, why = check_boxes(toy, Result(upper_bound=res.upper_bound, certificate=cert))
    assert not ok
    assert any(m in why for m in message.split("|")), why


def test_shared_pieces_above_a_mu_leaf_are_rejected(damped_trees):
    from vvbench.certificates import DGBoxes

    toy, runs = damped_trees
    cert = copy.deepcopy(runs[True][0].certificate)
    leaf = {"kind": "dg-intervals", "version": 1, "value": 1.0, "band": [0.0, 1.0], "n_out": 1, "n_in": 1,
            "structure": cert["tree"]["shared"]["structure"], "intervals": []}
    tree = {"split": "wn", "at": 2.0, "shared": cert["tree"]["shared"],
            "children": [{"leaf": leaf}, {"leaf": leaf}]}
    boxes = DGBoxes.from_json({"kind": "dg-boxes", "version": 1, "value": 1.0, "tree": tree})
    ok, why = check_boxes(toy, Result(upper_bound=10.0, certificate=boxes))
    assert not ok and "shared pieces above" in why


def test_a_tampered_leaf_is_rejected():
    toy = DampedModeH2Toy()
    res, _ = H2Bound(rel=0.05, max_boxes=2)._bound(toy, time.monotonic() + 600, seed=0)
    cert = copy.deepcopy(res.certificate)
    leaf = cert["tree"]["children"][1]["leaf"]
    leaf["columns"][0][3]["value"] *= 0.5
    ok, why = check_boxes(toy, Result(upper_bound=res.upper_bound, certificate=cert))
    assert not ok and "box wn [2, 2.2]" in why


def test_supports_h2_problems_only():
    runs, skipped = plan(["req1", "req3"], ["h2-bound"])
    assert [r.problem_id for r in runs] == ["req3@optimal"]
    assert any("req1" in s and "not supported" in s for s in skipped)


def test_a_system_that_is_not_strictly_proper_gets_a_clear_message():
    toy = FirstOrderH2Toy()
    toy.lft = BiproperToy(2.0).lft
    toy.parameters, toy.parameter_names = BiproperToy(2.0).parameters, ("k",)
    with pytest.raises(ValueError, match="not strictly proper over the box; its nominal feedthrough is nonzero"):
        H2Bound().run(toy, vvbench.Budget(time_limit_s=10))


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match="max_boxes must be an integer >= 1, got 0"):
        H2Bound(max_boxes=0).run(FirstOrderH2Toy(), vvbench.Budget(time_limit_s=10))
    with pytest.raises(ValueError, match=r"rel must be a finite number in \(0, 1\), got 2"):
        H2Bound(rel=2).run(FirstOrderH2Toy(), vvbench.Budget(time_limit_s=10))
    with pytest.raises(ValueError, match="inherit must be true or false, got 'yes please'"):
        H2Bound(inherit="yes please").run(FirstOrderH2Toy(), vvbench.Budget(time_limit_s=10))


def test_dg_validate_leaves_h2_trees_to_dgcheck():
    """dg-validate proves gain bounds; a split tree of H2 leaves is not one, so it does not answer."""
    from vvbench_plugins import dgvalidate

    toy = DampedModeH2Toy()
    res, _ = H2Bound(rel=0.05, max_boxes=2)._bound(toy, time.monotonic() + 600, seed=0)
    assert res.certificate["kind"] == "dg-boxes"
    assert dgvalidate.vvbench_check_certificate(problem=toy, result=res) is None


def test_the_evaluation_budget_bounds_the_run():
    """Bounded by solves, not seconds: too few give no upper bound and say why; enough give it."""
    toy = FirstOrderH2Toy()
    short = H2Bound(rel=0.05).run(toy, vvbench.Budget(time_limit_s=600, max_evaluations=10))
    assert short.upper_bound is None and any("gave up after" in m for m in short.messages)
    full = H2Bound(rel=0.05, max_boxes=1).run(toy, vvbench.Budget(time_limit_s=600, max_evaluations=2000))
    assert full.upper_bound >= toy.truth() and full.evaluations <= 2000
    ok, why = check_h2(toy, full)
    assert ok, why


@pytest.mark.slow
def test_a_benchmark_column_cover_is_accepted():
    """Req3 at theta = 0, the first noise input, walked as in the member's cover (its estimate, the
    worst case 0.122321, and the budget of six columns): the checker accepts every piece.  Its gain
    falls to 1e-4 at low frequency, solved at scale 1 there, and near 0.028 rad/s a certificate that
    passes at its interval's sample points can fail at a piece's own: the cover must test each piece
    where the checker does."""
    import types

    p = vvbench.problem("req3/theta=0deg@optimal")
    got = h2_cover(p.lft, 0.122321, columns=[0])
    assert got.complete, got.message
    col = p.lft[:, 0]
    one = types.SimpleNamespace(id="req3/theta=0deg@optimal, column 1", norm="h2", lft=col)
    ok, why = check_h2(one, Result(upper_bound=got.value, certificate=got.certificate(col.structure, *col.shape)))
    assert ok, why


@pytest.mark.slow
def test_a_benchmark_sub_box_storage_is_sound_and_accepted():
    """Req3 at theta = 0, on the sub-box of half the range of every parameter at its worst vertex
    (mB, JBxx, JByy, JBzz and w1 low, w2 and w3 high: docs/benchmark.md, section 8): one SDP,
    accepted by dgcheck, at least the exact norm at that vertex (0.122321, recomputed here by the
    Gramian), and within the member target's 2 % of it (measured 1.0121 in 28 s; a Popov
    storage gave 1.0178 on the half of every range around the member's centre, whose worst member
    is lower)."""
    import types

    from vvbench.mu import h2_dissipation

    p = vvbench.problem("req3/theta=0deg@optimal")
    low = {"mB", "JBxx", "JByy", "JBzz", "w1"}
    vertex = {q.name: q.low if q.name in low else q.high for q in p.parameters}
    ranges = {q.name: (q.low, 0.5 * (q.low + q.high)) if q.name in low else (0.5 * (q.low + q.high), q.high)
              for q in p.parameters}
    sub = types.SimpleNamespace(id="req3/theta=0deg@optimal, the worst vertex's sub-box", norm="h2",
                                lft=p.lft.restrict(ranges))
    got = h2_dissipation(sub.lft, threads=2)
    assert got.certificate is not None, got.status
    ok, why = check_dissipation(sub, Result(upper_bound=got.value, certificate=got.certificate.to_json()))
    assert ok, why
    worst = p.h2norm(vertex)
    assert worst == pytest.approx(0.122321, abs=1e-6)
    assert worst <= got.value <= 1.02 * worst


@pytest.mark.slow
def test_grid_members_are_bounded_above_every_verified_lower_bound():
    """req3/grid72@optimal, at a member drawn by a seeded generator: h2-bound's upper bound (the
    box alone, ``rel = 0.1``, bounded by evaluations), accepted by dgcheck, is at least every
    verified lower bound there, its own search's and vertex's, each witness's H2 norm recomputed
    here (Gramian).  One member (82 s alone, 170 s beside the other tests): every member is re-checked against its lower
    bounds in the committed grid campaign (the test below; the campaign's command: README)."""
    family = vvbench.problem("req3/grid72@optimal")
    for pid in np.random.default_rng(14).choice(family.member_ids, 1, replace=False):
        p = vvbench.problem(str(pid))
        r = H2Bound(rel=0.1, max_boxes=1).run(p, vvbench.Budget(time_limit_s=3600, max_evaluations=2000, seed=0))
        assert r.upper_bound is not None, (pid, r.messages)
        ok, why = check_h2(p, r)
        assert ok is True, (pid, why)
        v = Vertex().run(p, vvbench.Budget(time_limit_s=3600, max_evaluations=1000, seed=0))
        for got in (r, v):
            exact = p.h2norm(got.witness["parameters"])
            assert exact == pytest.approx(got.lower_bound, rel=1e-9), pid
            assert r.upper_bound >= exact, (pid, r.upper_bound, exact)


def test_the_committed_grid_campaign_bounds_every_certified_member_above_its_lower_bound():
    """results/h2 (h2-bound on req3/grid72@optimal, every member's box alone): each member's witness
    re-evaluated here (Gramian) gives its stored lower bound, every certified member's upper bound
    is at least it, and dgcheck accepted as many members as carry an upper bound."""
    df = pd.read_parquet(Path(__file__).resolve().parents[2] / "results" / "h2" / "results.parquet")
    (_, row), = df.iterrows()
    members = json.loads(row["members"])
    assert row["problem"] == "req3/grid72@optimal" and len(members) == 72
    bounded = 0
    for pid, m in members.items():
        exact = vvbench.problem(pid).h2norm(m["witness"]["parameters"])
        assert m["lower_bound_verified"] and exact == pytest.approx(m["lower_bound"], rel=1e-9), pid
        if m["upper_bound"] is not None:
            assert m["upper_bound"] >= exact, (pid, m["upper_bound"], exact)
            bounded += 1
    checks = json.loads(row["checks"])["dgcheck"]
    assert checks["verdict"] == "accepted" and checks["accepted"] == bounded > 0, (checks, bounded)


@pytest.mark.parametrize("campaign", ["h2-dissipation", "h2-dissipation-90deg"])
def test_the_committed_storage_campaign_is_certified_again_above_its_lower_bound(campaign):
    """results/h2-dissipation (route=dissipation on req3/theta=0deg@optimal, 1500 s, states scaled
    only) and results/h2-dissipation-90deg (req3/theta=90deg@optimal, its seven ranges halved
    first, 128 boxes, states and channels scaled): dgcheck accepts the stored tree again, from the
    problem alone, and its bound is at least the stored witness's H2 norm, re-evaluated here
    (Gramian)."""
    df = pd.read_parquet(Path(__file__).resolve().parents[2] / "results" / campaign / "results.parquet")
    (_, row), = df.iterrows()
    p = vvbench.problem(row["problem"])
    cert = json.loads(row["certificate"])
    assert row["upper_bound_status"] == "certified" and cert["kind"] == "dg-boxes"
    ok, why = check_boxes(p, Result(upper_bound=float(row["upper_bound"]), certificate=cert))
    assert ok and "storages with multipliers certify" in why, why
    exact = p.h2norm(json.loads(row["witness"])["parameters"])
    assert exact == pytest.approx(row["lower_bound"], rel=1e-9)
    assert row["upper_bound"] >= exact


@pytest.mark.parametrize("campaign, family", [("h2-dissipation-grid72", "req3/grid72@optimal"),
                                              ("h2-dissipation-grid72-initial", "req3/grid72@initial")])
def test_the_committed_storage_grid_certifies_every_member_run_within_the_member_target(campaign, family):
    """results/h2-dissipation-grid72 and -initial (route=dissipation on the members of req3/grid72 of
    each controller, each its own run of 300 s, ``-j 1``; all 72 members): dgcheck accepts every
    member's certificate again, from the problem alone; each bound is at least its witness's H2
    norm, re-evaluated here (Gramian), and within the member target's 2 % of it; and each run
    ended within its 300 s."""
    df = pd.read_parquet(Path(__file__).resolve().parents[2] / "results" / campaign / "results.parquet")
    members = set(vvbench.problem(family).member_ids)
    assert set(df["problem"]) == members and df["problem"].is_unique
    for _, row in df.iterrows():
        p = vvbench.problem(row["problem"])
        cert = json.loads(row["certificate"])
        check = check_boxes if cert["kind"] == "dg-boxes" else check_dissipation
        ok, why = check(p, Result(upper_bound=float(row["upper_bound"]), certificate=cert))
        assert ok and "storage" in why, (row["problem"], why)
        exact = p.h2norm(json.loads(row["witness"])["parameters"])
        assert exact == pytest.approx(row["lower_bound"], rel=1e-9), row["problem"]
        assert exact <= row["upper_bound"] <= 1.02 * exact, (row["problem"], row["upper_bound"], exact)
        assert row["wall_s"] <= row["time_limit_s"] == 300, row["problem"]


def test_a_popov_storage_of_version_1_reads_back_as_written():
    """The committed campaigns' leaves are version 1 (a storage on the states with a Popov term per
    block): read and written again unchanged, so a tree that holds them re-serializes as stored."""
    from vvbench.certificates import H2Dissipation

    df = pd.read_parquet(Path(__file__).resolve().parents[2] / "results" / "h2-dissipation-90deg" / "results.parquet")
    node = json.loads(df.iloc[0]["certificate"])["tree"]
    while "leaf" not in node:
        node = node["children"][0]
    leaf = node["leaf"]
    assert leaf["version"] == 1 and "H" in leaf["blocks"][0]
    assert H2Dissipation.from_json(leaf).to_json() == leaf


@pytest.fixture(scope="module")
def storage_tree():
    """route=dissipation on the filtered damped mode, split to 4 boxes (``tol = 0``: the box alone is
    within the default 2 % of its worst member already; two workers)."""
    toy = FilteredDampedModeH2Toy()
    res, solves = H2Bound(route="dissipation", tol=0.0, max_boxes=4)._bound(toy, time.monotonic() + 300, seed=0,
                                                                          workers=2)
    return toy, res, solves


def test_the_storage_route_bounds_a_damped_mode_by_checked_boxes(storage_tree):
    """The box alone bounds 0.7374, 1.0 % above the worst member (0.729969, computed on 401 values
    of wn: the slack of the inequalities' strictness, :mod:`tests.mu.test_h2_lmi`); the branch and
    bound's 4 boxes 0.7361 (measured), every leaf checked.  A half's SDP admits every storage of
    its box (its constraint set is smaller), so up to the strictness (1e-3, relative to each
    box's nominal norm) its bound is at most the box's."""
    toy, res, solves = storage_tree
    alone, _ = H2Bound(route="dissipation", max_boxes=1)._bound(toy, time.monotonic() + 300, seed=0)
    ok, why = check_dissipation(toy, alone)
    assert ok, why
    assert res.lower_bound == pytest.approx(toy.truth(), rel=1e-6)  # the search finds wn = 1.8
    ok, why = check_boxes(toy, res)
    assert ok and "storages with multipliers certify" in why and "on 4 boxes" in why, why
    assert toy.truth() <= res.upper_bound <= alone.upper_bound * (1 + 1e-3)
    assert alone.upper_bound <= toy.truth() * 1.02


def test_dg_validate_leaves_storage_trees_to_dgcheck(storage_tree):
    from vvbench_plugins import dgvalidate

    toy, res, _ = storage_tree
    assert res.certificate["kind"] == "dg-boxes"
    assert dgvalidate.vvbench_check_certificate(problem=toy, result=res) is None


def test_a_tampered_storage_leaf_is_rejected(storage_tree):
    toy, res, _ = storage_tree
    cert = copy.deepcopy(res.certificate)
    node = cert["tree"]
    while "leaf" not in node:
        node = node["children"][0]
    node["leaf"]["P"] = (0.9 * np.asarray(node["leaf"]["P"])).tolist()
    ok, why = check_boxes(toy, Result(upper_bound=res.upper_bound, certificate=cert))
    assert not ok and "fails" in why, why


@pytest.mark.parametrize("settings, message", [
    ({"route": "dissipation"}, "route=dissipation cannot bound h2-toy: .*C1 B2"),
    ({"route": "lmi"}, "route must be one of cover, dissipation, got 'lmi'"),
    ({"route": "dissipation", "split_first": "b"}, r"split_first names \['b'\], not parameters of h2-toy \(a\)"),
    ({"split_first": "a"}, "split_first is a setting of route=dissipation"),
])
def test_bad_route_settings_are_refused_with_a_clear_message(settings, message):
    with pytest.raises(ValueError, match=message):
        H2Bound(**settings).run(FirstOrderH2Toy(), vvbench.Budget(time_limit_s=10))


def test_a_bounded_box_is_split_where_its_range_costs_most():
    """The split of a bounded box follows the storage bound's sensitivity; with none known (every
    value 0, or none reported) the widest envelope decides instead."""
    from vvbench_plugins.h2bound import _most_sensitive

    assert _most_sensitive({"mB": 1e-4, "JBzz": 0.066, "w2": 0.0055}) == "JBzz"
    assert _most_sensitive({"mB": 0.0, "JBzz": 0.0}) is None
    assert _most_sensitive({}) is None and _most_sensitive(None) is None


@pytest.fixture(scope="module")
def folded_run():
    """route=dissipation on the rotated toy (theta of period pi), 8 boxes, and the registry of dgcheck."""
    from vvbench.harness.registry import load_registry

    toy = RotatedH2Toy()
    res, _ = H2Bound(route="dissipation", max_boxes=8, tol=0.0)._bound(toy, time.monotonic() + 300, seed=0)
    hook = load_registry(extra=["vvbench_plugins.dgcheck"], entry_points=False).hook
    return toy, res, hook


def test_a_periodic_parameter_is_bounded_on_one_period_and_the_fold_is_checked(folded_run):
    """The toy's theta has period pi: the bound runs on [-pi/2, pi/2] with 4 channels instead of 8
    and the harness certifies the folded certificate.  The worst case, sqrt of the larger filtered
    mode's squared norm (0.0065132, the Lyapunov equations of :meth:`RotatedH2Toy.truth`), lies
    below the bound; 8 boxes reach 1.019 times it folded, 1.053 unfolded (measured), so 1.03 leaves
    room for the solver's rounding and not for the unfolded bound."""
    from vvbench.harness import certificates as hc

    toy, res, hook = folded_run
    assert res.certificate["kind"] == "folded" and res.certificate["problem"] == "rotated-h2-toy#folded"
    assert "bounded on one period: rotated-h2-toy#folded (4 parameter channels, 8 unfolded)" in res.messages
    assert toy.truth() <= res.upper_bound <= 1.03 * toy.truth()
    assert res.lower_bound == pytest.approx(toy.truth(), rel=1e-6)
    status, msgs, _, _ = hc.check_certificates(hook, toy, res, 120.0)
    assert status == hc.CERTIFIED, msgs
    assert any("storages with multipliers certify" in m for m in msgs), msgs


def _with(res, edit):
    cert = copy.deepcopy(res.certificate)
    edit(cert)
    return Result(upper_bound=res.upper_bound, lower_bound=res.lower_bound, certificate=cert)


@pytest.mark.parametrize("edit, message", [
    (lambda c: c.update(problem="rotated-h2-toy"), "is about 'rotated-h2-toy', not rotated-h2-toy's folded form"),
    (lambda c: c["certificate"].update(kind="folded"), "a fold inside a fold"),
    (lambda c: c.pop("problem"), "problem: missing"),
    (lambda c: c.update(value=0.5 * c["value"]), "is not the claim's"),
])
def test_a_tampered_fold_is_rejected(folded_run, edit, message):
    from vvbench.harness import certificates as hc

    toy, res, hook = folded_run
    status, msgs, _, _ = hc.check_certificates(hook, toy, _with(res, edit), 120.0)
    assert status == hc.REJECTED and any("the fold does not hold" in m and message in m for m in msgs), msgs


def test_a_fold_onto_another_system_or_range_is_rejected(folded_run):
    """The fold is checked on the problem's own systems: a folded form that is another system, or
    whose angle spans less than a period, or a problem without one, is refused by name."""
    from vvbench.harness.certificates import check_fold

    toy, res, _ = folded_run
    assert check_fold(toy, res.certificate)[0] is toy.folded
    other = RotatedH2Toy()
    other.folded.lft = 2.0 * other.folded.lft
    folded, why = check_fold(other, res.certificate)
    assert folded is None and "differ by 1.00e+00 relative at the same angles" in why, why
    short = RotatedH2Toy()
    short.folded.parameters = (short.folded.parameters[0].restrict(-1.0, 1.0)[0],)
    folded, why = check_fold(short, res.certificate)
    assert folded is None and "is not one period 3.14159" in why, why
    folded, why = check_fold(FirstOrderH2Toy(), res.certificate)
    assert folded is None and "h2-toy has no folded form" in why
    other = RotatedH2Toy()
    other.folded.norm = "hinf"
    folded, why = check_fold(other, res.certificate)
    assert folded is None and "not the same requirement" in why, why
    from vvbench.certificates import Folded, load_certificate

    nested = Folded(res.upper_bound, "rotated-h2-toy#folded", load_certificate(res.certificate))
    folded, why = check_fold(toy, Folded(res.upper_bound, "rotated-h2-toy#folded", nested))
    assert folded is None and "a fold inside a fold" in why, why


def test_the_benchmark_full_set_folds_onto_one_period(folded_run):
    """Req3's full box and its folded realization agree at the fold's random points (the checker's
    own test of the period, docs/benchmark.md, sections 2 and 4); a member has no folded form."""
    from vvbench.harness.certificates import check_fold

    _, res, _ = folded_run
    cert = dict(res.certificate, problem="req3@optimal#folded")
    folded, why = check_fold(vvbench.problem("req3@optimal"), cert)
    assert folded is not None and folded.id == "req3@optimal#folded" and folded.structure.rows == 26, why
    folded, why = check_fold(vvbench.problem("req3/theta=0deg"), cert)
    assert folded is None and "has no folded form" in why


@pytest.mark.parametrize("campaign, pid", [("h2-dissipation-full", "req3@optimal"),
                                           ("h2-dissipation-full-initial", "req3@initial")])
def test_the_committed_full_set_bound_is_certified_again_through_its_fold(campaign, pid):
    """results/h2-dissipation-full and -full-initial (route=dissipation on the full set of each
    controller, theta free, 2400 s, ``-j 1``): bounded on the folded problem (theta on one period,
    26 channels), cut into 32 slabs of theta first; the harness checks the fold and dgcheck every
    leaf storage again, from the problem alone; the bound is at least its witness's H2 norm,
    re-evaluated here on the full box."""
    from vvbench.harness import certificates as hc
    from vvbench.harness.registry import load_registry

    df = pd.read_parquet(Path(__file__).resolve().parents[2] / "results" / campaign / "results.parquet")
    row = df.iloc[0]
    p = vvbench.problem(row["problem"])
    assert p.id == pid and len(df) == 1
    cert = json.loads(row["certificate"])
    assert cert["kind"] == "folded" and cert["problem"] == f"{pid}#folded"
    res = Result(upper_bound=float(row["upper_bound"]), certificate=cert)
    hook = load_registry(extra=["vvbench_plugins.dgcheck"], entry_points=False).hook
    status, msgs, _, _ = hc.check_certificates(hook, p, res, 600.0)
    assert status == hc.CERTIFIED and any("storages with multipliers certify" in m for m in msgs), msgs
    exact = p.h2norm(json.loads(row["witness"])["parameters"])
    assert exact == pytest.approx(row["lower_bound"], rel=1e-9)
    assert exact <= row["upper_bound"]
