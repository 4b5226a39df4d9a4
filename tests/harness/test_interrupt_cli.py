"""Ctrl-C on `vvbench run` keeps the finished rows; `--resume` redoes none of them."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).parent


def test_sigint_then_resume(tmp_path):
    log = tmp_path / "started.txt"
    env = dict(os.environ, PYTHONPATH=str(HERE), VVBENCH_PLUGINS="vvbench_testplugins",
               VVBENCH_TEST_LOG=str(log), VVBENCH_TEST_SLEEP="0.7")
    out = tmp_path / "c"
    cmd = [sys.executable, "-m", "vvbench.cli", "run", "req1", "-a", "test-slow", "-r", "4", "-j", "1",
           "-o", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, text=True)
    rows = out / "runs.jsonl"
    deadline = time.time() + 60
    while time.time() < deadline and not (rows.exists() and rows.read_text().count("\n") >= 1):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    kept = rows.read_text().count("\n")
    assert 1 <= kept < 4
    done = subprocess.run(cmd + ["--resume"], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "4 runs (ok 4)" in done.stdout
    started = log.read_text().splitlines()
    # Every seed ran; only the run cut by Ctrl-C (if any) ran twice.
    assert len(set(started)) == 4 and len(started) <= 5
