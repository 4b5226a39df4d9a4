"""dgcheck: certificates of mu-grid accepted, tampered ones rejected."""

import copy

import numpy as np
import pytest

import vvbench
from vvbench import Budget, Result
from vvbench_plugins.dgcheck import vvbench_check_certificate as check
from vvbench_plugins.mugrid import MuGrid


@pytest.fixture(scope="module")
def certified():
    p = vvbench.problem("req1/theta=90deg")
    r = MuGrid().run(p, Budget(time_limit_s=1800.0, max_evaluations=20_000, seed=1))  # bounded by evaluations
    assert r.certificate["kind"] == "dg-intervals"
    return p, r


def tampered(r, edit):
    cert = copy.deepcopy(r.certificate)
    ub = edit(cert)
    return Result(upper_bound=r.upper_bound if ub is None else ub, certificate=cert)


def test_accepts_the_analyzer_certificate(certified):
    p, r = certified
    ok, why = check(problem=p, result=r)
    assert ok, why


def test_ignores_other_kinds(certified):
    p, r = certified
    assert check(problem=p, result=Result(upper_bound=1.0, certificate={"kind": "other"})) is None


def test_rejects_a_scaled_D(certified):
    p, r = certified

    def edit(cert):  # D of every block scaled down, G kept: the uncertainty channels lose their margin
        iv = cert["intervals"][0]
        iv["D"] = [{k: (1e-6 * np.asarray(v)).tolist() for k, v in d.items()} for d in iv["D"]]

    ok, why = check(problem=p, result=tampered(r, edit))
    assert not ok and "interval 0" in why


def test_rejects_a_gap(certified):
    p, r = certified

    def edit(cert):  # every interval keeps a true claim, but none covers (x - 1e-3, x + 1e-3)
        x = 0.5 * sum(cert["band"])
        for iv in cert["intervals"]:
            if iv["lo"] < x + 1e-3 and iv["hi"] > x - 1e-3:
                if x - iv["lo"] > iv["hi"] - x:
                    iv["hi"] = x - 1e-3
                else:
                    iv["lo"] = x + 1e-3

    ok, why = check(problem=p, result=tampered(r, edit))
    assert not ok and ("gap" in why or "covered" in why), why


def test_rejects_an_upper_bound_lowered_by_1e6(certified):
    p, r = certified
    ok, why = check(problem=p, result=tampered(r, lambda cert: r.upper_bound * (1 - 1e-6)))
    assert not ok and "below the certified value" in why


def test_rejects_values_lowered_below_the_verified_lower_bound(certified):
    p, r = certified
    low = r.lower_bound * (1 - 1e-6)

    def edit(cert):
        for iv in cert["intervals"]:
            iv["value"] = low
        return low

    ok, why = check(problem=p, result=tampered(r, edit))
    assert not ok and "LMI fails" in why, why


def test_rejects_a_wrong_structure(certified):
    p, r = certified

    def edit(cert):
        cert["structure"] = cert["structure"][:-1]

    ok, why = check(problem=p, result=tampered(r, edit))
    assert not ok and "structure" in why


def test_rejects_a_changed_channel_scaling(certified):
    """The channel scales name the coordinates of D and G: changing one of a repeated
    block's scales (an admissible similarity, but not the one the scalings were
    computed in) breaks the LMI; a scaling of the wrong length is malformed."""
    p, r = certified
    k = next(i for i, b in enumerate(p.lft.structure) if b.rows > 1)

    def edit(cert):
        for iv in cert["intervals"]:
            t = np.atleast_1d(np.asarray(iv["scaling"][k], float)) * np.ones(p.lft.structure[k].rows)
            t[0] *= 1e3
            iv["scaling"][k] = t.tolist()

    ok, why = check(problem=p, result=tampered(r, edit))
    assert not ok and "interval" in why

    def edit_len(cert):
        cert["intervals"][0]["scaling"][k] = [1.0] * (p.lft.structure[k].rows + 1)

    ok, why = check(problem=p, result=tampered(r, edit_len))
    assert not ok and "one per repetition" in why
