"""dg-validate and dgcheck: two checkers written apart accept the same real certificates and reject
the same small corruptions of them; the harness asks both and certifies only what both accept."""

import copy
import json
import types
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import vvbench
from vvbench import Budget, Result, hookimpl
from vvbench.harness import certificates as harness_certificates
from vvbench.harness import load_registry
from vvbench_plugins import dgcheck, dgvalidate
from vvbench_plugins.mugrid import MuGrid

RESULTS = Path(__file__).resolve().parents[2] / "results"
CHECKERS = {"dgcheck": dgcheck.vvbench_check_certificate, "dg-validate": dgvalidate.vvbench_check_certificate}


def _grid_member(pid):
    p = vvbench.problem(pid)
    r = MuGrid().run(p, Budget(time_limit_s=1800.0, max_evaluations=20_000, seed=1))  # bounded by evaluations
    assert r.certificate["kind"] == "dg-intervals" and r.upper_bound is not None
    return p, r


@pytest.fixture(scope="module", params=["req1/theta=90deg", "req2/theta=-150deg"])
def member(request):
    """mu-grid's own dg-intervals certificate (the real writer) on one member of Req1 and of Req2."""
    return _grid_member(request.param)


def _tampered(r, edit):
    cert = copy.deepcopy(r.certificate)
    ub = edit(cert)
    return Result(upper_bound=r.upper_bound if ub is None else ub, certificate=cert)


def _verdicts(p, result):
    return {name: check(problem=p, result=result) for name, check in CHECKERS.items()}


def test_both_accept_the_analyzers_certificate(member):
    p, r = member
    for name, (ok, why) in _verdicts(p, r).items():
        assert ok is True, f"{name}: {why}"


def _end_past_failure(cert):
    """Interval 0's scalings certify its value up to where its LMI becomes singular;
    stretched to the band's end, they claim more than they prove."""
    assert len(cert["intervals"]) > 1
    cert["intervals"][0]["hi"] = cert["band"][1]


def _scale_D(cert):
    for iv in cert["intervals"]:
        iv["D"] = [{k: ((1 + 1e-3) * np.asarray(v)).tolist() for k, v in d.items()} for d in iv["D"]]


def _flip_G(cert):
    for iv in cert["intervals"]:
        iv["G"] = [None if g is None else {k: (-np.asarray(v)).tolist() for k, v in g.items()} for g in iv["G"]]


def _lower_value(cert):
    low = cert["value"] * (1 - 1e-4)
    cert["value"] = low
    for iv in cert["intervals"]:
        iv["value"] = min(iv["value"], low)
    return low


def _shorten_band(cert):
    """The certificate stops 1 % short of the band's end (its band and last intervals cut there)."""
    end = cert["band"][1] * 0.99
    cert["band"][1] = end
    cert["intervals"] = [dict(iv, hi=min(iv["hi"], end)) for iv in cert["intervals"] if iv["lo"] < end]


MUTATIONS = {"interval end past its failure point": _end_past_failure, "D scaled by 1 + 1e-3": _scale_D,
             "G sign flipped": _flip_G, "value lowered by 1e-4": _lower_value, "band shortened": _shorten_band}


@pytest.mark.parametrize("mutation", list(MUTATIONS))
def test_both_reject_a_small_corruption(member, mutation):
    p, r = member
    if mutation == "G sign flipped" and all(g is None for iv in r.certificate["intervals"] for g in iv["G"]):
        pytest.skip(f"the certificate of {p.id} uses no G scaling: nothing to flip")
    for name, (ok, why) in _verdicts(p, _tampered(r, MUTATIONS[mutation])).items():
        assert ok is False, f"{name} did not reject '{mutation}': {ok} {why}"
        assert "\n" not in why and why, why


def test_dg_validate_names_where_the_stretched_interval_fails(member):
    p, r = member
    ok, why = dgvalidate.check(p, _tampered(r, _end_past_failure))
    assert ok is False and "interval 0" in why and ("fails at" in why or "not proved" in why), why


def test_dg_validate_shares_no_code_with_the_producers():
    """It imports neither vvbench.mu nor the certificate classes (what the analyzers build with)."""
    src = Path(dgvalidate.__file__).read_text()
    assert "vvbench.mu" not in src.replace("``vvbench.mu``", "").replace(":mod:`vvbench.mu`", "")
    assert "from vvbench.certificates" not in src and "import vvbench.certificates" not in src
    assert "eigvals(" not in src  # no eigenvalues of a Hamiltonian (nor any non-Hermitian matrix)


def test_unknown_malformed_and_foreign_certificates_get_a_verdict(member):
    p, r = member
    assert dgvalidate.vvbench_check_certificate(p, Result(upper_bound=1.0, certificate={"kind": "other"})) is None
    bad = copy.deepcopy(r.certificate)
    del bad["intervals"][0]["D"]
    ok, why = dgvalidate.check(p, Result(upper_bound=r.upper_bound, certificate=bad))
    assert ok is False and "malformed" in why and "D" in why, why
    bad = copy.deepcopy(r.certificate)
    bad["intervals"][0]["lo"] = "zero"
    ok, why = dgvalidate.check(p, Result(upper_bound=r.upper_bound, certificate=bad))
    assert ok is False and "intervals[0].lo" in why, why
    # the certificate of one member checked on the other member's problem
    other = vvbench.problem("req2/theta=-150deg" if p.id.startswith("req1") else "req1/theta=90deg")
    for name, (ok, why) in _verdicts(other, r).items():
        assert ok is False and why, f"{name}: {ok} {why}"


def _committed(directory, analyzer=None):
    """The D-G certificates stored in a committed campaign (its parquet holds every row, also where
    its JSON rows were dropped for their size): ``(problem id, upper bound, status, JSON)``.  A
    ``"folded"`` certificate gives the one inside it, with the folded problem's id (the harness
    checked the fold; the D-G checkers check what it wraps).  ``analyzer``: only its rows."""
    df = pd.read_parquet(RESULTS / directory / "results.parquet")
    if analyzer is not None:
        df = df[df["analyzer"] == analyzer]
    out = []
    for _, row in df.iterrows():
        cert, pid = row["certificate"], row["problem"]
        if not isinstance(cert, str):
            continue
        cert = json.loads(cert)
        if cert.get("kind") == "folded":
            cert, pid = cert["certificate"], cert["problem"]
        if cert.get("kind") in dgvalidate.KINDS:
            out.append((pid, float(row["upper_bound"]), row["upper_bound_status"], cert))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("directory", ["latest", "mu"])
def test_both_checkers_agree_on_every_committed_certificate(directory):
    """Both accept what the campaign shows as certified; where one does not accept a certificate
    (results/mu's rows of an earlier engine, re-checked with ``vvbench recheck``), neither does,
    and the row says rejected."""
    certs = _committed(directory)
    assert certs, f"no D-G certificate in results/{directory}"
    for pid, ub, status, cert in certs:
        p = vvbench.problem(pid)
        got = _verdicts(p, Result(upper_bound=ub, certificate=cert))
        accepted = {name: v[0] is True for name, v in got.items()}
        assert len(set(accepted.values())) == 1, f"{pid}: the checkers disagree: {got}"
        assert accepted["dgcheck"] == (status == "certified"), f"{pid} stored as {status}: {got}"


def _accept_all():
    @hookimpl
    def vvbench_check_certificate(problem, result):
        cert = result.certificate
        return (True, "accepted without looking") if cert.get("kind") == "dg-intervals" else None

    return types.SimpleNamespace(vvbench_check_certificate=vvbench_check_certificate)


def test_the_harness_asks_both_and_reports_a_disagreement(member):
    p, r = member
    hook = load_registry(extra=["vvbench_plugins.dgcheck", "vvbench_plugins.dgvalidate"], entry_points=False).hook
    status, messages, checks, seconds = harness_certificates.check_certificates(hook, p, r, 600.0)
    assert status == harness_certificates.CERTIFIED, messages
    assert {c["verdict"] for c in checks.values()} == {"accepted"} and len(checks) == 2, checks
    assert set(seconds) == set(checks) and all(s >= 0 for s in seconds.values())
    # a careless checker accepts a corrupted certificate; the other two reject it
    hook = load_registry(extra=["vvbench_plugins.dgcheck", "vvbench_plugins.dgvalidate", _accept_all()],
                         entry_points=False).hook
    bad = _tampered(r, _lower_value)
    status, messages, checks, _ = harness_certificates.check_certificates(hook, p, bad, 600.0)
    assert status == harness_certificates.REJECTED, messages
    assert messages[0].startswith("CHECKERS DISAGREE"), messages
    assert sorted(c["verdict"] for c in checks.values()) == ["accepted", "rejected", "rejected"], checks


def _two_certified_rows(member, tmp_path):
    """A campaign in ``tmp_path`` that stored the member's certificate and a corrupted copy, both as
    certified; the store, and the hook of both checkers."""
    from vvbench.harness.store import RunStore

    p, r = member
    store = RunStore(tmp_path)
    for rep, res in enumerate([r, _tampered(r, _lower_value)]):
        store.append({"problem": p.id, "analyzer": "mu-grid", "settings": "{}", "repetition": rep, "seed": 1,
                      "status": "ok", "message": "", "upper_bound": res.upper_bound, "evaluations": 0,
                      "upper_bound_status": "certified", "certificate": json.dumps(res.certificate)})
    hook = load_registry(extra=["vvbench_plugins.dgcheck", "vvbench_plugins.dgvalidate"], entry_points=False).hook
    return store, hook


def test_recheck_marks_a_stored_bound_the_checkers_no_longer_accept(member, tmp_path):
    """A campaign stored two rows as certified; one certificate was corrupted since: the re-check
    with both checkers keeps the first certified and marks the second rejected, in the rows on disk."""
    from vvbench.harness.recheck import recheck
    from vvbench import load_results

    store, hook = _two_certified_rows(member, tmp_path)
    changes = recheck(tmp_path, hook, 600.0, log=lambda line: None)
    assert [(c[2], c[3]) for c in changes] == [("certified", "certified"), ("certified", "rejected")], changes
    df = load_results(tmp_path).sort_values("repetition")
    assert list(df["upper_bound_status"]) == ["certified", "rejected"]
    checks = json.loads(df["checks"].iloc[1])
    assert "re-checked" in df["message"].iloc[1] and len(checks) == 2, checks
    assert {c["verdict"] for c in checks.values()} == {"rejected"}, checks


def test_a_recheck_whose_checkers_are_stopped_changes_no_verdict(member, tmp_path):
    """Checkers stopped before they answer have said nothing: the stored verdicts, even that of a
    corrupted certificate, stay as the run's checks left them, and the rows on disk are untouched."""
    from vvbench.harness.recheck import recheck

    store, hook = _two_certified_rows(member, tmp_path)
    before = store.rows_path.read_text()
    said = []
    assert recheck(tmp_path, hook, 1e-3, log=said.append) == []
    assert len(said) == 2 and all("kept certified: not re-checked" in line for line in said), said
    assert store.rows_path.read_text() == before
    for bad in (0.0, -5.0, float("nan")):
        with pytest.raises(ValueError, match="kill_after_s must be a positive"):
            recheck(tmp_path, hook, bad, log=said.append)


@pytest.fixture(scope="module")
def stored_boxes():
    """The dg-boxes certificate of mu-lmi on Req1, full set (folded or not), as the main job stored it."""
    (pid, ub, status, cert), = [c for c in _committed("latest", "mu-lmi")
                                if c[0] in ("req1@optimal", "req1@optimal#folded")]
    return vvbench.problem(pid), ub, cert


def _move_split(cert):
    """Moving a split moves the edges of the boxes beside it: their leaves were computed on the
    LFR restricted to the old boxes."""
    cert["tree"]["children"][0]["at"] += 0.05


def _first_leaf(cert):
    node = cert["tree"]
    while "leaf" not in node:
        node = node["children"][0]
    return node["leaf"]


def _flip_leaf_G(cert):
    """The G scalings of the first leaf negated.  (Scaling its D by 1 + 1e-3, as for a single cover,
    is no corruption of mu-lmi's folded Req1 tree: the LMI then fails only on [0.0854829,
    0.0854908] rad/s of its second interval, where the next interval covers the band; dgcheck,
    which holds every interval to its whole claim, rejects it, dg-validate, which proves the
    band, rightly does not.)"""
    _flip_G(_first_leaf(cert))


def _lower_leaf_value(cert):
    _lower_value(_first_leaf(cert))
    cert["value"] *= 1 - 1e-4
    return cert["value"]


BOX_MUTATIONS = {"split point moved": _move_split, "a leaf's G negated": _flip_leaf_G,
                 "value lowered by 1e-4": _lower_leaf_value}


@pytest.mark.slow
@pytest.mark.parametrize("mutation", list(BOX_MUTATIONS))
def test_both_reject_a_small_corruption_of_a_box_tree(stored_boxes, mutation):
    p, ub, cert = stored_boxes
    cert = copy.deepcopy(cert)
    new = BOX_MUTATIONS[mutation](cert)
    for name, (ok, why) in _verdicts(p, Result(upper_bound=ub if new is None else new, certificate=cert)).items():
        assert ok is False and "box" in why, f"{name} did not reject '{mutation}': {ok} {why}"


@pytest.mark.slow
def test_a_whole_req2_grid72_campaign_is_certified_by_both():
    """mu-grid on the 72 members of Req2 through the harness (bounded by evaluations, not seconds):
    every member's certificate accepted by both checkers, the row certified, both times recorded."""
    from vvbench.harness import run

    hook_names = {"dgcheck", "dg-validate"}
    df = run(["req2/grid72"], ["mu-grid"], time_limit_s=1800.0, max_evaluations=200_000, jobs=1)
    row = df.iloc[0]
    assert row["status"] == "ok" and row["upper_bound_status"] == "certified", row["message"]
    checks, seconds = json.loads(row["checks"]), json.loads(row["check_s"])
    assert {n: (c["verdict"], c["accepted"]) for n, c in checks.items()} == {n: ("accepted", 72) for n in hook_names}
    assert set(seconds) == hook_names


# ------------------------------------------------- frequency-parameter intervals ----

def _frequency_cover(p, band, target, ranges=None):
    """A dg-intervals certificate of frequency-parameter intervals (the core's writer) on ``p``."""
    from vvbench.mu import Sweeper, cover_band, cover_certificate

    sweeper = Sweeper(p.lft)
    cover = cover_band(sweeper, band, target, frequency=True)
    assert cover.complete, cover.message
    cert = cover_certificate(cover, sweeper.structure, sweeper.n_out, sweeper.n_in)
    assert any(iv.get("frequency") for iv in cert["intervals"])
    return Result(upper_bound=cover.value, certificate=cert)


@pytest.fixture(scope="module")
def damped():
    from ..toys import DampedModeToy

    toy = DampedModeToy()
    return toy, _frequency_cover(toy, toy.band, 1.1 * toy.truth())


def _freq_intervals(cert):
    return [iv for iv in cert["intervals"] if iv.get("frequency")]


def _stretch_frequency_interval(cert):
    """Its matrix is built from the interval's middle and half-width: a moved end is another matrix."""
    iv = _freq_intervals(cert)[0]
    iv["hi"] = iv["lo"] + 1.02 * (iv["hi"] - iv["lo"])


def _scale_frequency_D(cert, factor=1.1):
    """Beyond the scalings' slack (measured on the toy: D x 1.01 and x 0.99 still certify the value,
    a true certificate both checkers accept; x 1.1 and x 0.9 do not)."""
    for iv in _freq_intervals(cert):
        iv["D"] = [{k: (factor * np.asarray(v)).tolist() for k, v in d.items()} for d in iv["D"]]


def _drop_frequency_G(cert):
    """Without G the frequency is treated as complex: the mode's peak is then reached off the axis."""
    iv = max(_freq_intervals(cert), key=lambda iv: iv["value"])
    iv["G"][0] = None


def _lower_frequency_value(cert):
    iv = max(_freq_intervals(cert), key=lambda iv: iv["value"])
    iv["value"] *= 1 - 1e-2
    cert["value"] = max(x["value"] for x in cert["intervals"])
    return cert["value"]


def _perturb_basis(cert):
    b = _freq_intervals(cert)[0]["frequency"]["basis"]
    re = np.asarray(b["re"])
    re[0, -1] += 0.05 * np.abs(re).max()
    b["re"] = re.tolist()


def _drop_frequency(cert):
    """Without its basis the record is read as scalings of M(jw): the lists no longer match the structure."""
    del _freq_intervals(cert)[0]["frequency"]


FREQUENCY_MUTATIONS = {"interval end moved by 2 %": _stretch_frequency_interval,
                       "D scaled by 1.1": _scale_frequency_D, "G of the frequency block removed": _drop_frequency_G,
                       "value lowered by 1e-2": _lower_frequency_value,
                       "basis perturbed": _perturb_basis, "frequency record removed": _drop_frequency}


def test_both_accept_a_frequency_parameter_certificate(damped):
    toy, r = damped
    for name, (ok, why) in _verdicts(toy, r).items():
        assert ok is True, f"{name}: {why}"


@pytest.mark.parametrize("mutation", list(FREQUENCY_MUTATIONS))
def test_both_reject_a_corrupted_frequency_parameter_certificate(damped, mutation):
    toy, r = damped
    for name, (ok, why) in _verdicts(toy, _tampered(r, FREQUENCY_MUTATIONS[mutation])).items():
        assert ok is False, f"{name} did not reject '{mutation}': {ok} {why}"


@pytest.mark.slow
def test_both_accept_the_frequency_cover_of_the_lightly_damped_box():
    """The engine's acceptance box: Req2, loop 1, optimal gains, 1/16 of every range around the
    nominal values, theta within 22.5 degrees of 0, the band [0, 12] at the bound 1.5."""
    import math

    p = vvbench.problem("req2:loop1@optimal")
    ranges = {q.name: ((-math.pi / 8, math.pi / 8) if q.name == "theta" else
                       (q.nominal - (q.high - q.low) / 32, q.nominal + (q.high - q.low) / 32)) for q in p.parameters}
    sub = types.SimpleNamespace(id="box", norm=p.norm, band=p.band, lft=p.lft.restrict(ranges),
                                parameters=p.parameters)
    r = _frequency_cover(sub, p.band, p.bound)
    for name, (ok, why) in _verdicts(sub, r).items():
        assert ok is True, f"{name}: {why}"
    for mutation in ("value lowered by 1e-2", "G of the frequency block removed"):
        for name, (ok, why) in _verdicts(sub, _tampered(r, FREQUENCY_MUTATIONS[mutation])).items():
            assert ok is False, f"{name} did not reject '{mutation}': {ok} {why}"


DAMPED_POLE = Path(__file__).resolve().parents[1] / "data" / "req2_interval_at_a_damped_pole.json"


def _pole_interval():
    """The stored interval (tests/data) on its box of req2@optimal, as a problem whose band is the part
    of it the checker must prove, and its certificate."""
    data = json.loads(DAMPED_POLE.read_text())
    p = vvbench.problem(data["problem"])
    sub = types.SimpleNamespace(id="box", norm=p.norm, band=tuple(data["part"]), parameters=p.parameters,
                                lft=p.lft.restrict({k: tuple(v) for k, v in data["box"].items()}))
    leaf = data["leaf"]
    return sub, Result(upper_bound=leaf["value"], certificate=leaf)


def test_dg_validate_proves_an_interval_across_a_lightly_damped_pole():
    """One interval of a real certificate of the default suite (mu-lmi on req2@optimal) that crosses
    its box's lightly damped pole -0.030 + 5.7546j (damping 0.0052).  There the checker's scaled
    LMI has the largest eigenvalue -1.49e-4; with the resolvent's rounding bounded through ``Gh C``
    and ``N^H Dl C`` alone (the G scalings are large) its enclosures stayed 1.5e-4 above that, even
    on sub-intervals of 1e-11 rad/s, and the checker could not decide ("margin below rounding")
    what dgcheck accepted.  Met through ``C (jwI - A)^-1`` the excess is 7e-6, and it is proved."""
    sub, r = _pole_interval()
    ok, why = dgvalidate.check(sub, r)
    assert ok is True, why
    # still a test: with its G scalings negated the same interval fails, and is rejected
    bad = copy.deepcopy(r.certificate)
    iv = bad["intervals"][0]
    iv["G"] = [None if g is None else {k: (-np.asarray(v)).tolist() for k, v in g.items()} for g in iv["G"]]
    ok, why = dgvalidate.check(sub, Result(upper_bound=r.upper_bound, certificate=bad))
    assert ok is False and "the LMI fails at" in why, why
