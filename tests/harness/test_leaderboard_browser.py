"""The leaderboard as a reader sees it: rendered by a real browser (headless Chromium), every figure decoded."""

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from vvbench.harness import run
from vvbench.harness.leaderboard import write_leaderboard

BROWSER = next((b for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None)
pytestmark = pytest.mark.skipif(
    BROWSER is None, reason="no Chromium on this machine: install Debian's chromium (apt-get install chromium) "
                            "to check the leaderboard in a real browser")


def _render(page: Path) -> str:
    """The DOM after the page's load event, as headless Chromium leaves it."""
    out = subprocess.run([BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=10000",
                          "--dump-dom", page.resolve().as_uri()], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


def _check(page: Path):
    dom = _render(page)
    figures = len(re.findall(r"<img ", page.read_text()))
    got = re.search(r'data-figures="(\d+)/(\d+)"', dom)
    assert got, "the page's load handler did not run"
    assert int(got.group(2)) == figures and int(got.group(1)) == figures, f"figures decoded: {got.group(0)}"
    assert '<table class="summary">' in dom and "<h2>Summary</h2>" in dom


def test_the_committed_leaderboard_renders_with_every_figure():
    page = Path(__file__).resolve().parents[2] / "results" / "leaderboard.html"
    _check(page)


def test_a_fresh_leaderboard_renders_with_every_figure(tmp_path, problems, registry):
    df = run(problems, ["test-sampler", "test-bounder"], registry=registry)
    paths = write_leaderboard(df, tmp_path)
    _check(paths["html"])
