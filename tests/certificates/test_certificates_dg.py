"""dg-intervals and dg-boxes as types: JSON round trip on real certificates, validation, tampering caught."""

import copy
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import vvbench
from vvbench import Budget, Result
from vvbench.certificates import CertificateError, DGBoxes, DGIntervals, DGSplit, load_certificate
from vvbench_plugins.dgcheck import vvbench_check_certificate as check
from vvbench_plugins.mugrid import MuGrid

from .validation import assert_refused

RESULTS = Path(__file__).resolve().parents[2] / "results"


@pytest.fixture(scope="module")
def grid_run():
    """mu-grid's own dg-intervals certificate (the real writer) on one member of Req1."""
    p = vvbench.problem("req1/theta=90deg")
    r = MuGrid().run(p, Budget(time_limit_s=60.0, seed=1))
    assert r.certificate["kind"] == "dg-intervals"
    return p, r


@pytest.fixture(scope="module")
def stored_boxes():
    """The newest dg-boxes certificate of mu-lmi on Req1, full set, as stored in results/mu."""
    df = pd.read_parquet(RESULTS / "mu" / "results.parquet")
    row = df[(df["analyzer"] == "mu-lmi") & (df["problem"] == "req1@optimal")].iloc[-1]
    return vvbench.problem(row["problem"]), float(row["upper_bound"]), json.loads(row["certificate"])


def test_dg_intervals_round_trip(grid_run):
    _, r = grid_run
    cert = DGIntervals.from_json(r.certificate)
    assert cert.to_json() == r.certificate
    assert json.dumps(cert.to_json()) == json.dumps(r.certificate)  # same keys, same order
    assert load_certificate(r.certificate) == cert
    assert len(cert.intervals) == len(r.certificate["intervals"])
    assert cert.structure == p_structure(r) and cert.intervals[0].D[0].shape == (cert.structure[0].rows,) * 2


def p_structure(r):
    return vvbench.problem("req1/theta=90deg").lft.structure


def test_dg_boxes_round_trip_of_a_stored_certificate(stored_boxes):
    _, _, c = stored_boxes
    cert = load_certificate(c)
    assert isinstance(cert, DGBoxes) and isinstance(cert.tree, DGSplit)
    assert cert.to_json() == c


def _set(path, value):
    def edit(c):
        node = c
        for k in path[:-1]:
            node = node[k]
        if value is KeyError:
            del node[path[-1]]
        else:
            node[path[-1]] = value
    return edit


@pytest.mark.parametrize("edit, field", [
    (_set(["band"], KeyError), "band: missing"),
    (_set(["kind"], "dg-interval"), "kind"),
    (_set(["version"], 2), "version"),
    (_set(["value"], "1.0"), "value: expected a number"),
    (_set(["value"], float("nan")), "value: expected a finite number"),
    (_set(["n_out"], -1), "n_out"),
    (_set(["structure", 0, "kind"], "imaginary"), "structure[0]"),
    (_set(["intervals", 0, "lo"], 1e9), "intervals[0]: expected lo <= hi"),
    (_set(["intervals", 0, "w0"], None), "intervals[0].w0"),
    (_set(["intervals", 0, "scaling", 0], -1.0), "intervals[0].scaling[0]: expected positive"),
    (_set(["intervals", 0, "D"], []), "intervals[0].D: expected"),
    (_set(["intervals", 0, "D", 0, "im"], [[1.0]]), "intervals[0].D[0]"),
])
def test_dg_intervals_validation_names_the_field(grid_run, edit, field):
    _, r = grid_run
    assert_refused(DGIntervals, r.certificate, edit, field)


def test_a_non_hermitian_D_is_malformed(grid_run):
    _, r = grid_run
    c = copy.deepcopy(r.certificate)
    k = next(i for i, b in enumerate(c["structure"]) if b["rows"] > 1)
    c["intervals"][0]["D"][k]["re"][0][1] += 1.0  # D[0, 1] != conj(D[1, 0])
    with pytest.raises(CertificateError, match=rf"intervals\[0\].D\[{k}\]: expected a Hermitian"):
        DGIntervals.from_json(c)


def test_checker_rejects_an_interval_end_moved_past_its_failure_point(grid_run):
    """The scalings of interval 0 certify its value up to the frequency
    :func:`vvbench.mu.certified_interval` finds (where the LMI becomes singular);
    stretching the interval to the band's end claims more than they prove."""
    p, r = grid_run
    c = copy.deepcopy(r.certificate)
    assert len(c["intervals"]) > 1  # else interval 0 reaches the band's end already
    c["intervals"][0]["hi"] = c["band"][1]
    ok, why = check(problem=p, result=Result(upper_bound=r.upper_bound, certificate=c))
    assert ok is False and "interval 0" in why, why


def test_checker_rejects_a_scaled_D_and_accepts_the_typed_certificate(grid_run):
    p, r = grid_run
    ok, why = check(problem=p, result=Result(upper_bound=r.upper_bound,
                                             certificate=DGIntervals.from_json(r.certificate)))
    assert ok, why
    c = copy.deepcopy(r.certificate)
    c["intervals"][0]["D"] = [{k: (1e-6 * np.asarray(v)).tolist() for k, v in d.items()}
                              for d in c["intervals"][0]["D"]]
    ok, why = check(problem=p, result=Result(upper_bound=r.upper_bound, certificate=c))
    assert ok is False and "interval 0" in why, why


def test_dg_boxes_split_point_moved_is_rejected(stored_boxes):
    """Moving a split moves the edges of the two boxes beside it: the leaf certificates were
    computed on the LFR restricted to the old boxes and do not hold on the new ones."""
    p, ub, c = stored_boxes
    c = copy.deepcopy(c)
    node = c["tree"]["children"][0]
    node["at"] += 0.05
    ok, why = check(problem=p, result=Result(upper_bound=ub, certificate=c))
    assert ok is False and "box" in why, why


def test_dg_boxes_malformed_splits(stored_boxes):
    p, _, c = stored_boxes
    full = {q.name: (q.low, q.high) for q in p.parameters}
    bad = copy.deepcopy(c)
    bad["tree"]["at"] = 10.0  # theta's range is [-pi, pi]
    with pytest.raises(CertificateError, match=r"tree.at: expected a point strictly inside theta"):
        list(DGBoxes.from_json(bad).boxes(full))
    bad = copy.deepcopy(c)
    bad["tree"]["children"] = bad["tree"]["children"][:1]
    with pytest.raises(CertificateError, match=r"tree.children: expected 2 entries, got 1"):
        DGBoxes.from_json(bad)
    bad = copy.deepcopy(c)
    bad["tree"]["split"] = "phi"
    with pytest.raises(CertificateError, match=r"tree.split: expected one of"):
        list(DGBoxes.from_json(bad).boxes(full))


def test_dg_boxes_rebuilt_boxes_tile_the_box(stored_boxes):
    """The stored tree cuts theta in 16 equal pieces: the rebuilt boxes are those pieces, in order."""
    p, _, c = stored_boxes
    full = {q.name: (q.low, q.high) for q in p.parameters}
    boxes = [b for b, _ in DGBoxes.from_json(c).boxes(full)]
    edges = [b["theta"] for b in boxes]
    assert len(boxes) == 16 and edges[0][0] == -np.pi and edges[-1][1] == np.pi
    assert all(a[1] == b[0] for a, b in zip(edges, edges[1:]))
    assert all(b[n] == full[n] for b in boxes for n in full if n != "theta")


@pytest.mark.slow
def test_stored_dg_boxes_certificate_still_checks(stored_boxes):
    p, ub, c = stored_boxes
    ok, why = check(problem=p, result=Result(upper_bound=ub, certificate=c))
    assert ok, why
