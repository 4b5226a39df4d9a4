import json
import shutil
from pathlib import Path

from vvbench.harness import run
from vvbench.harness.baselines import load_best_known, load_paper, update_best_known

BASELINES = Path(__file__).resolve().parents[2] / "baselines"


def test_paper_rows_have_provenance():
    paper = load_paper(BASELINES)
    assert {"problem", "quantity", "value", "tool", "table", "machine"} <= set(paper.columns)
    assert paper["tool"].notna().all() and paper["machine"].notna().all()
    smac = paper[(paper["problem"] == "req1@optimal") & (paper["quantity"] == "upper_bound")]
    assert float(smac["value"].iloc[0]) == 1.2092


def test_best_known_witnesses_verify():
    import vvbench
    from vvbench.harness.verification import evaluate_witness

    for pid, entry in load_best_known(BASELINES).items():
        assert abs(evaluate_witness(vvbench.problem(pid), entry["witness"]) - entry["value"]) < 1e-9


def test_update_raises_only_to_verified_better(tmp_path, problems, registry):
    shutil.copy(BASELINES / "best_known.json", tmp_path / "best_known.json")
    df = run(problems, ["test-sampler", "fault-false-lb"], registry=registry)
    resolve = {p.id: p for p in problems}.get
    changes = update_best_known(df, tmp_path, resolve=resolve, source="test")
    assert len(changes) == 2
    best = load_best_known(tmp_path)
    assert best["fake@optimal"]["analyzer"] == "test-sampler"
    assert best["req2@optimal"]["value"] > 1.5  # untouched
    assert update_best_known(df, tmp_path, resolve=resolve) == []  # nothing better the second time
    json.loads((tmp_path / "best_known.json").read_text())
