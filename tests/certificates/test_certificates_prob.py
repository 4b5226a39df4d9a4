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

from ..toys import BiproperToy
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
    """prob-mu on Req2 loop 2 as stored in results/probmu: 3310 boxes, theta folded (images listed)."""
    df = pd.read_parquet(RESULTS / "probmu" / "results.parquet")
    row = df[df["analyzer"] == "prob-mu"].iloc[0]
    c = json.loads(row["certificate"])
    cert = load_certificate(c)
    assert isinstance(cert, ProbBoxes) and cert.to_json() == c
    claimed = ProbabilityBounds(float(row["probability_lower"]), float(row["probability_upper"]), None)
    verdict, why = check(vvbench.problem(row["problem"]), Result(certificate=c, probability=claimed), max_points=8)
    assert verdict == "partial", why


def test_checker_passes_the_toy_partially_and_the_boxes_give_the_claim(toy_run):
    toy, r = toy_run
    verdict, why = check(toy, r)
    assert verdict == "partial" and "not re-proved" in why, why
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


def test_a_claimed_interval_narrower_than_the_boxes_is_rejected(toy_run):
    toy, r = toy_run
    pr = r.probability
    mid = 0.5 * (pr.lower + pr.upper)
    for claim in (ProbabilityBounds(mid, pr.upper, None), ProbabilityBounds(pr.lower, mid, None)):
        verdict, why = check(toy, tampered(r, lambda c: None, claim), max_points=0)
        assert verdict is False and "does not contain" in why, why


def test_a_good_box_holding_a_violating_point_is_rejected(toy_run):
    """A bad box (k > 2 throughout) relabelled good, with a claim wide enough for the new
    probabilities: only the points can tell, and its centre violates."""
    toy, r = toy_run

    def edit(c):
        k = next(i for i, b in enumerate(c["boxes"]) if b[2] == "bad")
        c["boxes"][k][2] = "good"

    verdict, why = check(toy, tampered(r, edit, ProbabilityBounds(0.0, 1.0, None)))
    assert verdict is False and "good box" in why and "violating" in why, why


def test_the_harness_records_a_partial_check_and_a_rejection(toy_run):
    toy, r = toy_run
    hook = load_registry(extra=["vvbench_plugins.probcheck"], entry_points=False).hook
    status, msgs, _, _ = harness_certificates.check_certificates(hook, toy, r, 60.0)
    assert status == harness_certificates.PARTIAL and status != harness_certificates.CERTIFIED, msgs
    bad = tampered(r, lambda c: None, ProbabilityBounds(r.probability.upper, r.probability.upper, None))
    status, msgs, _, _ = harness_certificates.check_certificates(hook, toy, bad, 60.0)
    assert status == harness_certificates.REJECTED, msgs
