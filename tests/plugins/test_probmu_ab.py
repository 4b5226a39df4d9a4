"""benchmarks/probmu_ab.py: each version runs its own code, wherever the comparison is started."""

import importlib.util
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _script():
    spec = importlib.util.spec_from_file_location("probmu_ab", ROOT / "benchmarks" / "probmu_ab.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _tree(path: Path, parts=("vvbench", "plugins")) -> Path:
    for part in parts:
        shutil.copytree(ROOT / part, path / part, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    return path


@pytest.mark.slow
def test_each_version_imports_its_own_tree_when_started_from_the_repository(tmp_path, monkeypatch):
    # started from the repository, `python -c` would put the repository's vvbench first on the path
    monkeypatch.chdir(ROOT)
    ab = _script()
    a, a2 = _tree(tmp_path / "a"), _tree(tmp_path / "a2")
    b = _tree(tmp_path / "b", ("plugins",))  # no vvbench of its own: the installed one is imported
    rows = ab.run_pair([a, a2], "req2:loop2:band=11-12@initial", 2.0, 1, {})
    assert len(rows) == 2 and all(0.0 <= r["lower"] <= r["upper"] <= 1.0 for r in rows)
    with pytest.raises(SystemExit, match="not its own tree's code"):
        ab.run_pair([a, b], "req2:loop2:band=11-12@initial", 2.0, 1, {})
