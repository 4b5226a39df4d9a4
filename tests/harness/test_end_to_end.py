"""End to end: the example plugin, installed through its entry point, in a campaign and a leaderboard.

CI installs the plugin (``pip install -e examples/vvbench-example-plugin``);
where it is not installed the test puts it on the path with
``VVBENCH_PLUGINS`` instead, so the suite still runs.
"""

import importlib.metadata as md
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "vvbench-example-plugin"


@pytest.fixture(scope="module")
def env():
    env = dict(os.environ)
    if "example" not in [ep.name for ep in md.entry_points(group="vvbench")]:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(EXAMPLE / "src"), env.get("PYTHONPATH")]))
        env["VVBENCH_PLUGINS"] = "vvbench_example"
    return env


def vvbench(*args, env, check=True):
    out = subprocess.run([sys.executable, "-m", "vvbench.cli", *map(str, args)], capture_output=True,
                         text=True, env=env, timeout=300)
    if check:
        assert out.returncode == 0, out.stderr
    return out


@pytest.fixture(scope="module")
def campaign(tmp_path_factory, env):
    out = tmp_path_factory.mktemp("e2e") / "campaign"
    vvbench("run", "req1", "req2", "req2/grid72", "-a", "example-random", "-a", "example-nominal",
            "-n", "16", "-t", "60", "-o", out, "--no-progress", env=env)
    vvbench("leaderboard", out, "-o", out / "report", env=env)
    return out


def test_rows_hold_what_they_should(campaign):
    from vvbench import load_results

    df = load_results(campaign)
    # example-nominal does not support grid families: 2 + 2 + 1 runs.
    assert len(df) == 5 and set(df["status"]) == {"ok"}
    assert df["lower_bound_verified"].all()
    assert set(df["problem"]) == {"req1@optimal", "req2@optimal", "req2/grid72@optimal"}
    assert set(df["plugin"]) == {"example"} and set(df["plugin_version"]) == {"0.1.0"}
    for col in ("seed", "wall_s", "cpu_s", "evaluations", "witness", "vvbench_version", "python", "numpy",
                "machine", "git_commit"):
        assert df[col].notna().all(), col
    grid = df[df["problem"] == "req2/grid72@optimal"].iloc[0]
    assert grid["members"] and "theta" in grid["members"] and '"member"' in grid["witness"]
    stored = pd.read_parquet(campaign / "results.parquet")
    assert len(pd.read_csv(campaign / "results.csv")) == len(stored) == 5


def test_leaderboard_holds_ranking_paper_rows_and_plots(campaign):
    page = (campaign / "report" / "leaderboard.html").read_text()
    md_text = (campaign / "report" / "leaderboard.md").read_text()
    import json
    from pathlib import Path

    best = json.loads((Path(__file__).parents[2] / "baselines" / "best_known.json").read_text())
    best_grid = best["problems"]["req2/grid72@optimal"]["value"]
    for text in ("req1@optimal", "req2/grid72@optimal", "example-random", "example-nominal",
                 "Published in the paper", "SMAC muub", "1.2092", "gap to best", "ub / best lb",
                 f"Best verified worst case known: <b>{best_grid:.6g}</b>"):
        assert text in page, text
    assert "SMAC muub" in md_text and "req2_grid72_optimal_theta.png" in md_text
    assert (campaign / "report" / "figures" / "req2_grid72_optimal_theta.png").exists()


def test_show(campaign, env):
    out = vvbench("show", campaign, "--problem", "req1@optimal", env=env)
    assert "example-random" in out.stdout and "req2@optimal" not in out.stdout
