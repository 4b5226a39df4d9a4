"""prob-boxes as a type and its checker: round trip, validation, tampering caught."""

import copy
import json
from pathlib import Path

import pandas as pd
import pytest

import vvbench
from vvbench import Budget, ProbabilityBounds, Result
from vvbench.certificates import ProbBoxes, load_certificate
from vvbench.harness import certificates as harness_certificates
from vvbench.harness.registry import load_registry
from vvbench_plugins.probcheck import check
from vvbench_plugins.probmu import ProbMu

from ..toys import BiproperToy, HighPassToy
from .validation import assert_refused

RESULTS = Path(__file__).resolve().parents[2] / "results"


def Toy():
    """The biproper toy at the bound 2: a point violates iff ``k > 2``, P(violation) = 1 / 2.5 = 0.4."""
    return BiproperToy(2.0)


def Fine():
    """prob-mu with a target width the toy runs stop short of."""
    return ProbMu(target_width=1e-4)


@pytest.fixture(scope="module")
def toy_run():
    toy = Toy()
    r = Fine().run(toy, Budget(time_limit_s=3600, max_evaluations=200, seed=1))  # the time guards a hang
    statuses = {b[2] for b in r.certificate["boxes"]}
    assert {"good", "bad"} <= statuses, statuses
    return toy, r


def tampered(r, edit, probability=None):
    c = copy.deepcopy(r.certificate)
    edit(c)
    return Result(certificate=c, probability=probability or r.probability)


def test_round_trip_of_the_writers_certificate(toy_run):
    _, r = toy_run
    cert = ProbBoxes.from_json(r.certificate)
    assert cert.to_json() == r.certificate and load_certificate(r.certificate) == cert
    assert json.dumps(cert.to_json()) == json.dumps(r.certificate)


def test_round_trip_and_check_of_a_stored_certificate():
    """prob-mu on Req2 loop 2 as stored in results/probmu: theta folded (images listed), every
    proof re-verified (max_points=8: the points are a side check)."""
    df = pd.read_parquet(RESULTS / "probmu" / "results.parquet")
    row = df[(df["analyzer"] == "prob-mu") & (df["problem"] == "req2:loop2:band=11-12@initial")].iloc[0]
    c = json.loads(row["certificate"])
    cert = load_certificate(c)
    assert isinstance(cert, ProbBoxes) and cert.to_json() == c and cert.source_version == 2
    claimed = ProbabilityBounds(float(row["probability_lower"]), float(row["probability_upper"]), None)
    verdict, why = check(vvbench.problem(row["problem"]), Result(certificate=c, probability=claimed), max_points=8)
    assert verdict is True, why


def version_1(c):
    """The certificate as version 1 wrote it: boxes and history only."""
    c = copy.deepcopy(c)
    for key in ("bound", "band", "distribution", "proofs"):
        c.pop(key)
    c["version"] = 1
    c["boxes"] = [b[:3] for b in c["boxes"]]
    return c


def test_a_version_1_certificate_is_read_and_checked_partially(toy_run):
    toy, r = toy_run
    c = version_1(r.certificate)
    cert = load_certificate(c)
    assert cert.to_json() == c and cert.proofs == () and cert.distribution is None
    verdict, why = check(toy, Result(certificate=c, probability=r.probability))
    assert verdict == "partial" and "version-1 certificate carries no per-box proofs" in why, why
    c["boxes"][0].append({})
    assert_refused(ProbBoxes, c, lambda c: None, "boxes[0]: expected [lo, hi, status]")


def test_checker_certifies_the_toy_and_the_boxes_give_the_claim(toy_run):
    toy, r = toy_run
    verdict, why = check(toy, r)
    assert verdict is True and "proofs re-verified" in why, why
    assert r.probability.lower <= 0.4 <= r.probability.upper


@pytest.mark.parametrize("edit, field", [
    (lambda c: c.pop("history"), "history: missing"),
    (lambda c: c.update(parameters=["k", "k"]), "parameters: expected distinct"),
    (lambda c: c.update(ranges=[[3.0, 0.5]]), "ranges[0]: expected low < high"),
    (lambda c: c["boxes"][0].__setitem__(2, "maybe"), "boxes[0][2]: expected one of"),
    (lambda c: c["boxes"][0].__setitem__(0, [c["boxes"][0][1][0]]), "boxes[0]: expected lo < hi along k"),
    (lambda c: c["boxes"][0].__setitem__(1, [float("inf")]), "boxes[0][1]: expected a finite number"),
    (lambda c: c["boxes"][0].__setitem__(0, []), "boxes[0][0]: expected 1 entries"),
    (lambda c: c["history"][0].__setitem__(1, 2.0), "history[0]: expected 0 <= lower <= upper <= 1"),
    (lambda c: c.update(version=5), "version: expected one of (1, 2, 3, 4)"),
    (lambda c: c.pop("bound"), "bound: missing"),
    (lambda c: c.update(distribution=["normal"]), "distribution: expected {parameter: marginal}"),
    (lambda c: c.update(distribution={"q": "uniform"}), "distribution: expected {parameter: marginal}"),
    (lambda c: c["proofs"][0].update(kind="good"), "proofs[0].kind: expected one of"),
    (lambda c: c["proofs"][0].update(lo=[5.0]), "proofs[0]: expected lo < hi"),
    (lambda c: c["proofs"][0]["certificate"].pop("intervals"), "proofs[0].certificate: intervals: missing"),
    (lambda c: c["boxes"][0].__setitem__(3, {"band": 999, "stability": 0}), "boxes[0][3]: proof 999 is not"),
    (lambda c: c["boxes"][0].__setitem__(3, {"bad": 0}), "boxes[0][3]: a good box has no proofs of kind ['bad']"),
    (lambda c: c["boxes"][0].__setitem__(3, [1, 2]), "boxes[0][3]: expected {proof kind: index}"),
])
def test_validation_names_the_field(toy_run, edit, field):
    _, r = toy_run
    assert_refused(ProbBoxes, r.certificate, edit, field)


def _inner_edge(c):
    """Index of a box whose upper edge is interior (not the range's end)."""
    return next(i for i, b in enumerate(c["boxes"]) if b[1][0] < c["ranges"][0][1])


@pytest.mark.parametrize("shift, word", [(+0.01, "overlap"), (-0.01, "gap")])
def test_a_moved_box_edge_is_rejected(toy_run, shift, word):
    toy, r = toy_run

    def edit(c):
        c["boxes"][_inner_edge(c)][1][0] += shift

    verdict, why = check(toy, tampered(r, edit), max_points=0)
    assert verdict is False and word in why, why


def test_a_box_outside_the_range_is_rejected(toy_run):
    toy, r = toy_run

    def edit(c):
        k = next(i for i, b in enumerate(c["boxes"]) if b[1][0] == c["ranges"][0][1])
        c["boxes"][k][1][0] += 0.01

    verdict, why = check(toy, tampered(r, edit), max_points=0)
    assert verdict is False and "leaves the range of k" in why, why


@pytest.mark.parametrize("which", ["narrower", "wider"])
def test_a_claimed_interval_other_than_the_boxes_is_rejected(toy_run, which):
    toy, r = toy_run
    pr = r.probability
    mid = 0.5 * (pr.lower + pr.upper)
    claims = ((ProbabilityBounds(mid, pr.upper, None), ProbabilityBounds(pr.lower, mid, None)) if which == "narrower"
              else (ProbabilityBounds(0.0, pr.upper, None), ProbabilityBounds(pr.lower, 1.0, None)))
    for claim in claims:
        verdict, why = check(toy, tampered(r, lambda c: None, claim), max_points=0)
        assert verdict is False and "but the boxes give" in why, why


def claim_of(c):
    """``[P(bad), 1 - P(good)]`` of a (tampered) certificate of the toy, k uniform on [0.5, 3]."""
    p = {s: sum(b[1][0] - b[0][0] for b in c["boxes"] if b[2] == s) / 2.5 for s in ("good", "bad")}
    return ProbabilityBounds(p["bad"], 1.0 - p["good"], None)


def retold(r, edit):
    """The result with its certificate edited and the claim the edited boxes give."""
    c = copy.deepcopy(r.certificate)
    edit(c)
    return Result(certificate=c, probability=claim_of(c))


def _index(c, status, nth=0):
    return [i for i, b in enumerate(c["boxes"]) if b[2] == status][nth]


def _proof(c, k, kind):
    return c["proofs"][c["boxes"][k][3][kind]]


def test_a_bad_box_relabelled_good_with_another_boxs_proofs_is_rejected(toy_run):
    """The bad box (k > 2 throughout) named good, with the proofs of a good box: it is not inside them."""
    toy, r = toy_run

    def edit(c):
        k, g = _index(c, "bad"), _index(c, "good")
        c["boxes"][k][2:] = ["good", dict(c["boxes"][g][3])]

    verdict, why = check(toy, retold(r, edit), max_points=0)
    assert verdict is False and "is not inside the box of its band proof" in why, why


def test_a_good_box_moved_onto_violating_points_with_its_proof_is_rejected(toy_run):
    """A good box and the box of its band proof both moved onto ``k > 2`` (the leaf swapped with a bad
    one, so the boxes still tile, and the bad one's proof moved onto the good leaf): neither proof's
    scalings hold on its new box."""
    toy, r = toy_run

    def edit(c):
        k, g = _index(c, "bad"), _index(c, "good")
        (bk, gk) = c["boxes"][k], c["boxes"][g]
        c["boxes"][k], c["boxes"][g] = [bk[0], bk[1], "good", gk[3]], [gk[0], gk[1], "bad", bk[3]]
        _proof(c, k, "band").update(lo=list(bk[0]), hi=list(bk[1]))  # its stability proof holds on all k
        _proof(c, g, "bad").update(lo=list(gk[0]), hi=list(gk[1]))

    verdict, why = check(toy, retold(r, edit), max_points=0)
    assert verdict is False and "proof" in why and ("LMI fails" in why or "above the bound" in why
                                                    or "not below 1 / bound" in why), why


def test_an_enlarged_bad_box_is_rejected(toy_run):
    """The box of a bad proof stretched down to k = 0.5 (points that satisfy the requirement): its
    bound of the inverse does not hold there; the leaf stretched alone leaves its proof's box."""
    toy, r = toy_run

    def stretch_proof(c):
        _proof(c, _index(c, "bad"), "bad")["lo"] = [0.5]

    verdict, why = check(toy, tampered(r, stretch_proof), max_points=0)
    assert verdict is False and "(bad)" in why, why

    def stretch_leaf(c):
        k = _index(c, "bad")
        c["boxes"][k][0] = [c["boxes"][k][0][0] - 0.05]

    verdict, why = check(toy, tampered(r, stretch_leaf), max_points=0)
    assert verdict is False and ("overlap" in why or "not inside" in why), why


def test_a_probability_changed_through_the_distribution_is_rejected(toy_run):
    """The certificate's distribution changed (normal instead of uniform): the row's stated one
    differs; stated the same in the row too, the recomputed probabilities are not the claim."""
    toy, r = toy_run

    def edit(c):
        c["distribution"] = {"k": ["normal", 0.5, 2.5]}

    verdict, why = check(toy, tampered(r, edit), max_points=0)
    assert verdict is False and "states the distribution" in why, why
    pr = r.probability
    claim = ProbabilityBounds(pr.lower, pr.upper, None, 'marginals {"k": ["normal", 0.5, 2.5]}')
    verdict, why = check(toy, tampered(r, edit, claim), max_points=0)
    assert verdict is False and "but the boxes give" in why, why


def test_a_decided_box_without_its_proof_is_rejected(toy_run):
    toy, r = toy_run

    def edit(c):
        c["boxes"][_index(c, "bad")][3] = {}

    verdict, why = check(toy, tampered(r, edit), max_points=0)
    assert verdict is False and "names no bad proof" in why, why


@pytest.fixture(scope="module")
def chained_run():
    """The high-pass toy with covers of one solve: good boxes that name two band proofs, the start of
    the band (a parent's cover stopped part-way) and the rest (their own)."""
    toy = HighPassToy(2.0)
    r = ProbMu(target_width=1e-4, band_solves=1).run(toy, Budget(time_limit_s=3600, max_evaluations=300, seed=1))
    k = next(i for i, b in enumerate(r.certificate["boxes"]) if b[2] == "good" and isinstance(b[3]["band"], list))
    return toy, r, k


def test_a_band_chain_round_trips_and_a_list_is_refused_before_version_3(chained_run):
    _, r, k = chained_run
    assert r.certificate["version"] == 4
    assert ProbBoxes.from_json(r.certificate).to_json() == r.certificate
    old = copy.deepcopy(r.certificate)
    old["version"] = 2
    with pytest.raises(vvbench.certificates.CertificateError, match=rf"boxes\[{k}\]\[3\]\['band'\]: expected"):
        ProbBoxes.from_json(old)
    assert_refused(ProbBoxes, r.certificate, lambda c: c["boxes"][k][3].update(band=[]), f"boxes[{k}][3]['band']")


def test_a_band_chain_with_a_part_missing_or_stretched_is_rejected(chained_run):
    """A good box naming only the second of its band proofs leaves the band's start uncovered; the
    first proof's band stretched beyond what its intervals cover fails its own check; a band proof
    whose band leaves the requirement's is refused."""
    toy, r, k = chained_run

    def drop_first(c):
        c["boxes"][k][3]["band"] = c["boxes"][k][3]["band"][1:]

    verdict, why = check(toy, tampered(r, drop_first), max_points=0)
    assert verdict is False and f"good box {k}: its band proofs cover the band" in why and "only up to 0" in why, why

    def stretch_first(c):
        first = c["proofs"][c["boxes"][k][3]["band"][0]]["certificate"]
        first["band"][1] = 11.0

    verdict, why = check(toy, tampered(r, stretch_first), max_points=0)
    assert verdict is False and "covered only up to" in why, why

    def beyond(c):
        last = c["proofs"][c["boxes"][k][3]["band"][-1]]["certificate"]
        last["band"][1] = 13.0

    verdict, why = check(toy, tampered(r, beyond), max_points=0)
    assert verdict is False and "is not a part of the requirement's" in why, why


def test_the_good_proofs_are_sampled_beyond_a_count_and_all_checked_with_full(toy_run, monkeypatch):
    from vvbench_plugins import probcheck

    toy, r = toy_run
    monkeypatch.setattr(probcheck, "GOOD_PROOFS_CHECKED", 1)
    verdict, why = check(toy, r, max_points=0)
    assert verdict == "partial" and "a seeded sample of 1" in why and "--full-check" in why, why
    verdict, why = check(toy, r, full=True, max_points=0)
    assert verdict is True, why


def test_a_normal_marginal_is_recomputed_and_contains_the_exact_probability():
    """k truncated normal (sd 0.5 around 1.5) on [0.5, 3]: P(k > 2) in closed form."""
    from scipy import stats

    toy = Toy()
    spec = ["normal", 0.5, 1.5]
    r = ProbMu(target_width=1e-4, marginals={"k": spec}).run(
        toy, Budget(time_limit_s=3600, max_evaluations=200, seed=1))
    n = stats.norm(1.5, 0.5)
    exact = (n.cdf(3.0) - n.cdf(2.0)) / (n.cdf(3.0) - n.cdf(0.5))
    assert r.probability.distribution == 'marginals {"k": ["normal", 0.5, 1.5]}'
    assert r.probability.lower <= exact <= r.probability.upper
    assert r.probability.upper - r.probability.lower < 0.05
    verdict, why = check(toy, r, max_points=0)
    assert verdict is True and "normal" in why, why


def test_the_harness_records_a_certified_check_and_a_rejection(toy_run):
    toy, r = toy_run
    hook = load_registry(extra=["vvbench_plugins.probcheck"], entry_points=False).hook
    status, msgs, _, _ = harness_certificates.check_certificates(hook, toy, r, 60.0)
    assert status == harness_certificates.CERTIFIED, msgs
    bad = tampered(r, lambda c: None, ProbabilityBounds(r.probability.upper, r.probability.upper, None))
    status, msgs, _, _ = harness_certificates.check_certificates(hook, toy, bad, 60.0)
    assert status == harness_certificates.REJECTED, msgs


def test_the_harness_passes_full_check_to_the_checkers(toy_run, monkeypatch):
    from vvbench_plugins import probcheck

    toy, r = toy_run
    monkeypatch.setattr(probcheck, "GOOD_PROOFS_CHECKED", 1)  # forked children see it
    hook = load_registry(extra=["vvbench_plugins.probcheck"], entry_points=False).hook
    status, msgs, _, _ = harness_certificates.check_certificates(hook, toy, r, 60.0)
    assert status == harness_certificates.PARTIAL, msgs
    status, msgs, _, _ = harness_certificates.check_certificates(hook, toy, r, 60.0, full=True)
    assert status == harness_certificates.CERTIFIED, msgs


def test_a_campaign_run_with_full_check_certifies_what_a_sample_leaves_partial(tmp_path, monkeypatch):
    from vvbench.harness.campaign import run
    from vvbench_plugins import probcheck

    monkeypatch.setattr(probcheck, "GOOD_PROOFS_CHECKED", 1)  # the runs and checks fork: they see it
    rows = {}
    for full in (False, True):
        df = run([Toy()], [("prob-mu", {"target_width": 1e-4})], max_evaluations=200, time_limit_s=600,
                 jobs=1, full_check=full, registry=load_registry(extra=["vvbench_plugins.probmu",
                                                                        "vvbench_plugins.probcheck"],
                                                                 entry_points=False))
        rows[full] = df.iloc[0]
    assert rows[False]["upper_bound_status"] == harness_certificates.PARTIAL, rows[False]["message"]
    assert rows[True]["upper_bound_status"] == harness_certificates.CERTIFIED, rows[True]["message"]
