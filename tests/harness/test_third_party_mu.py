"""A third-party mu analyzer on the public cover kernel: it passes the contract and its bound is certified."""

import json

import pytest

import vvbench_thirdparty_mu
from vvbench import check_analyzer
from vvbench.harness import load_registry, run

PROBLEM = "req1/theta=90deg"


@pytest.mark.slow
def test_third_party_band_cover_passes_the_contract_and_the_certificate_check():
    check_analyzer(vvbench_thirdparty_mu.BandCover, problems=[PROBLEM], time_limit_s=120.0)
    # the installed checkers (dgcheck, dg-validate) re-verify the certificate from the problem alone
    registry = load_registry(extra=[vvbench_thirdparty_mu])
    df = run([PROBLEM], ["thirdparty-band-cover"], time_limit_s=120.0, jobs=1, registry=registry)
    row = df.iloc[0]
    assert row["status"] == "ok", row["message"]
    assert row["upper_bound_status"] == "certified", row["message"]
    # both installed D-G checkers were asked and accepted; a disagreement would head the message
    checks = json.loads(row["checks"])
    assert {name: c["verdict"] for name, c in checks.items()} == {"dgcheck": "accepted",
                                                                   "dg-validate": "accepted"}, checks
    assert "CHECKERS DISAGREE" not in row["message"]
    # the cover certifies max(1.02 lower, local bound): above the lower bound, within a few % of it
    assert row["lower_bound"] <= row["upper_bound"] <= 1.05 * row["lower_bound"]
