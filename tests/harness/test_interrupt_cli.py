"""Ctrl-C on `vvbench run` keeps the finished rows; `--resume` redoes none of them."""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest
from pathlib import Path

HERE = Path(__file__).parent


@pytest.fixture(autouse=True)
def ctrl_c_raises():
    """Ctrl-C as at a terminal, whatever this process inherited: a job started in the
    background by a non-interactive shell has SIGINT ignored, and so would its children."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _default_sigint():  # in the child, before exec: Python then installs its own handler
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _ignore_sigint():  # as in a job a non-interactive shell starts in the background
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _interrupted(tmp_path, sig, preexec):
    """A campaign of 4 slow runs sent ``sig`` once its first row is written: ``(cmd, env, out, log)``,
    after checking that it stopped as interrupted with 1 to 3 rows kept."""
    log = tmp_path / "started.txt"
    env = dict(os.environ, PYTHONPATH=str(HERE), VVBENCH_PLUGINS="vvbench_testplugins",
               VVBENCH_TEST_LOG=str(log), VVBENCH_TEST_SLEEP="0.7")
    out = tmp_path / "c"
    cmd = [sys.executable, "-m", "vvbench.cli", "run", "req1", "-a", "test-slow", "-r", "4", "-j", "1",
           "-o", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, text=True, preexec_fn=preexec)
    rows = out / "runs.jsonl"
    deadline = time.time() + 60
    while time.time() < deadline and not (rows.exists() and rows.read_text().count("\n") >= 1):
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    kept = rows.read_text().count("\n")
    assert 1 <= kept < 4
    return cmd, env, out, log


@pytest.mark.slow
@pytest.mark.parametrize("sig, preexec", [(signal.SIGTERM, _default_sigint), (signal.SIGINT, _ignore_sigint)],
                         ids=["sigterm", "sigint-ignored-at-start"])
def test_kill_stops_a_campaign_as_ctrl_c_does(tmp_path, sig, preexec):
    """``kill -TERM``, and ``kill -INT`` of a campaign started with SIGINT ignored (in the background
    by a script): the campaign stops as interrupted, its finished rows kept and exported."""
    import pandas as pd

    _, _, out, _ = _interrupted(tmp_path, sig, preexec)
    kept = (out / "runs.jsonl").read_text().count("\n")
    assert len(pd.read_parquet(out / "results.parquet")) == kept


@pytest.mark.slow
def test_sigint_then_resume(tmp_path):
    cmd, env, out, log = _interrupted(tmp_path, signal.SIGINT, _default_sigint)
    done = subprocess.run(cmd + ["--resume"], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "4 runs (ok 4)" in done.stdout
    started = log.read_text().splitlines()
    # Every seed ran; only the run cut by Ctrl-C (if any) ran twice.
    assert len(set(started)) == 4 and len(started) <= 5


_ctrl_c_in_fork = {"armed": False}


def _send_ctrl_c_after_fork():
    if _ctrl_c_in_fork["armed"]:
        _ctrl_c_in_fork["armed"] = False
        os.kill(os.getpid(), signal.SIGINT)


os.register_at_fork(after_in_parent=_send_ctrl_c_after_fork)


def test_ctrl_c_during_fork_is_not_swallowed(monkeypatch):
    """A Ctrl-C that lands in os.fork's at-fork handlers still stops the harness.

    Without the handler deferring SIGINT across the fork, its KeyboardInterrupt is raised
    inside an at-fork handler, printed as "Exception ignored" and lost: the
    campaign then ran to its end and exited 0 (seen once in CI).
    """
    from vvbench.harness.isolation import start

    pids = []
    fork = os.fork

    def recording_fork():
        pid = fork()
        pids.append(pid)
        return pid

    monkeypatch.setattr(os, "fork", recording_fork)
    # Another thread may be the one the signal reaches (Dask and tqdm start threads).
    threading.Thread(target=time.sleep, args=(3,), daemon=True).start()
    _ctrl_c_in_fork["armed"] = True
    with pytest.raises(KeyboardInterrupt):
        start(time.sleep, (30,), kill_after_s=60)
    assert not _ctrl_c_in_fork["armed"]
    # The child was killed and reaped, not left sleeping.
    with pytest.raises(ChildProcessError):
        os.waitpid(pids[0], os.WNOHANG)
