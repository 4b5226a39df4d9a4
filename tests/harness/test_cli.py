"""The command line: bad input gives one clear line and exit code 2."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from vvbench.cli import main

HERE = Path(__file__).parent


@pytest.fixture
def test_plugins(monkeypatch):
    monkeypatch.setenv("VVBENCH_PLUGINS", "vvbench_testplugins")


@pytest.mark.parametrize("argv, says", [
    (["run", "no-such-problem"], "no-such-problem"),
    (["run", "req1", "-a", "no-such-analyzer"], "unknown analyzer 'no-such-analyzer'"),
    (["run", "-t", "0"], "must be > 0"),
    (["run", "-j", "two"], "not a number"),
    (["run", "--resume", "--force"], "contradict"),
    (["frobnicate"], "invalid choice"),
    ([], "no command given"),
    (["show", "/no/such/results"], "no results at"),
    (["leaderboard", "/no/such/results"], "no results at"),
    (["check-plugin", "nobody"], "no analyzer or plugin named 'nobody'"),
    (["run", "--resume", "-o", "/no/such/campaign"], "holds no campaign to resume"),
    (["recheck", "--kill-after", "-5"], "must be > 0"),
    (["-p", "no_such_plugin_module", "run", "req1", "-a", "test-sampler"],
     "-p no_such_plugin_module: failed to load: ModuleNotFoundError"),
    (["run", "req1", "-a", "mu-bnb:max_boxes=abc"], "max_boxes must be an integer >= 1 or null"),
    (["run", "req1", "-a", "mu-lmi:angle_boxes=3"], "angle_boxes must be a power of two"),
    (["run", "req2:loop2:band=11-12@initial", "-a", "prob-mu:marginals=notjson"],
     "marginals must be a mapping of parameter names"),
    (["run", "req2:loop2:band=11-12@initial", "-a", 'prob-mu:marginals={"mB": ["weird", 1]}'],
     "marginal ['weird', 1] is not"),
    (["run", "req3", "-a", "h2-bound:route=foo"], "route must be one of cover, dissipation, got 'foo'"),
    (["baseline", "show", "--baselines", "/no/such/baselines"], "no baselines at /no/such/baselines"),
    # settings that fit no parameter of the problem: refused when the campaign is planned
    (["run", "req2", "-a", 'montecarlo:marginals={"nosuch": "uniform"}'],
     "on req2@optimal: marginals given for unknown parameters ['nosuch']"),
    (["run", "req2:loop2:band=11-12@initial", "-a", 'prob-mu:marginals={"mB": ["normal", 1.0, 5000]}'],
     "the distribution of 'mB' puts no mass on [800"),
    (["run", "req3", "-a", "h2-bound:route=dissipation,split_first=nosuch"],
     "split_first names ['nosuch'], not parameters of req3@optimal"),
])
def test_bad_input_gives_one_line(argv, says, capsys, test_plugins):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("vvbench: error: ") and says in err
    assert "Traceback" not in err


def test_an_output_directory_that_is_a_file_is_refused_before_any_work(tmp_path, capsys, test_plugins):
    afile = tmp_path / "afile"
    afile.write_text("kept\n")
    for argv, says in ((["run", "req1", "-a", "test-sampler", "-o", str(afile)], "is a file, not a directory"),
                       (["run", "req1", "-a", "test-sampler", "-o", str(afile / "sub")], "lies under"),
                       (["leaderboard", str(HERE / "no-rows"), "-o", str(afile)], "is a file, not a directory")):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and says in err and "Traceback" not in err, err
    assert afile.read_text() == "kept\n"


def test_a_campaign_that_can_run_nothing_says_why_and_fails(tmp_path, capsys):
    assert main(["run", "req3", "-a", "mu-grid", "-o", str(tmp_path / "c"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "skipped req3@optimal x mu-grid: not supported" in err and "nothing to run" in err, err


def test_console_script_bad_input_no_traceback():
    env = dict(os.environ, PYTHONPATH=str(HERE))
    out = subprocess.run([sys.executable, "-m", "vvbench.cli", "run", "req9"], capture_output=True,
                         text=True, env=env)
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "req9" in out.stderr


def test_list_shows_plugins_and_load_errors(capsys, monkeypatch):
    monkeypatch.setenv("VVBENCH_PLUGINS", "vvbench_testplugins,no_such_plugin_module")
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    import vvbench_testplugins

    n = len(vvbench_testplugins.vvbench_analyzers())
    assert "test-sampler" in out and f"vvbench_testplugins: {n} analyzers" in out
    assert "no_such_plugin_module: ERROR failed to load: ModuleNotFoundError" in out


def test_check_plugin(capsys, test_plugins):
    assert main(["check-plugin", "fault-raise", "--problem", "req1", "-t", "5"]) == 1
    out = capsys.readouterr().out
    assert "FAIL run(req1@optimal) gives status ok: status error: RuntimeError" in out
