"""Two versions of prob-mu run at the same time, one core each: how to compare a change fairly.

Run::

    python benchmarks/probmu_ab.py 51a7e94 HEAD                       # two git revisions
    python benchmarks/probmu_ab.py /path/to/tree_a /path/to/tree_b \\
        --problem req2:band=11-12@initial --seconds 300 --seeds 1 7 --settings bad_cover=4

The interval prob-mu reaches in a given time depends on the machine's speed,
and on this project's machine that speed moved by 40 % within an hour (the
same code did 436 925 points in one 300 s run on the MIMO problem and
262 925 in another half an hour later), more than the changes being
compared.  Runs one after the other, even alone, then compare the hours
rather than the codes.  This runs both versions *at once*, one process and
one BLAS thread each (``Budget(workers=1)``), so that both see the same
machine, once per seed, and prints per seed the interval, its width, the
points and the D-G solves of each as a Markdown table.  A version is a
directory holding the ``vvbench`` and ``plugins`` trees or a git revision of
this repository, checked out into a temporary worktree (removed after).  Each run starts in
its version's directory and refuses a result whose ``vvbench`` or
``vvbench_plugins`` was imported from elsewhere (started in this repository,
``python -c`` would otherwise import the repository's ``vvbench`` for both).
``--settings`` are prob-mu settings, ``key=value`` as after ``-a prob-mu:``, given
to both.  ``--workers 2`` gives each run two workers (what a harness run on two
cores gets), four processes on two cores at once: each version still sees the
same machine, and a version whose workers stand idle leaves its share to the
other.  Two runs at once still differ a little: the same code as both versions
(seed 1, loop 2, 20 s) reached the same interval with 6 475 and 7 025 points.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: What each process runs: prob-mu on the problem, one worker, the result as one JSON line.
RUNNER = r"""
import json, re, sys
import vvbench
import vvbench_plugins
from vvbench import Budget
from vvbench_plugins.probmu import ProbMu
problem, seconds, seed, settings = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), json.loads(sys.argv[4])
workers = int(sys.argv[5])
r = ProbMu(**settings).run(vvbench.problem(problem), Budget(time_limit_s=seconds, seed=seed, workers=workers))
counts = " ".join(r.messages)
# "N points" after how they were evaluated (certified, modal, response), in any version's words
found = {"points": re.search(r"(\d+) (?:\w+ )?points, ", counts), "D-G solves": re.search(r"(\d+) D-G solves", counts)}
print(json.dumps({"lower": r.probability.lower, "upper": r.probability.upper,
                  "code": [vvbench.__file__, vvbench_plugins.__file__],
                  **{k: int(m.group(1)) if m else None for k, m in found.items()}}))
"""


def _tree(version: str, scratch: Path) -> Path:
    """The directory holding ``vvbench`` and ``plugins`` of ``version`` (a directory or a git revision)."""
    path = Path(version)
    if path.is_dir():
        if not (path / "vvbench").is_dir() or not (path / "plugins").is_dir():
            raise SystemExit(f"probmu_ab: {version!r} holds no vvbench and plugins directories")
        return path.resolve()
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--verify", "--quiet", f"{version}^{{commit}}"],
                         capture_output=True, text=True)
    if rev.returncode:
        raise SystemExit(f"probmu_ab: {version!r} is neither a directory nor a git revision of {ROOT}")
    dest = scratch / rev.stdout.strip()[:12]
    if not dest.exists():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet", str(dest),
                        rev.stdout.strip()], check=True)
    return dest


def _settings(pairs) -> dict:
    """``key=value`` arguments as prob-mu settings, converted as ``-a prob-mu:key=value`` would be
    (:meth:`vvbench.Analyzer.convert_settings`: each to the type of its default)."""
    from vvbench_plugins.probmu import ProbMu

    raw = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise SystemExit(f"probmu_ab: a setting is key=value, got {pair!r}")
        raw[key] = value
    try:
        return ProbMu.convert_settings(raw)
    except ValueError as exc:
        raise SystemExit(f"probmu_ab: {exc}") from None


def run_pair(trees, problem: str, seconds: float, seed: int, settings: dict, labels=None,
             workers: int = 1) -> list[dict]:
    """Both versions at once on ``problem`` for ``seconds``, seed ``seed``, ``workers`` each: their
    results, in order (``labels`` name the versions in an error)."""
    labels = labels or [str(t) for t in trees]
    procs = []
    for tree in trees:
        env = dict(os.environ, PYTHONPATH=f"{tree}{os.pathsep}{tree / 'plugins'}",
                   OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
        # run from the tree: ``python -c`` puts its working directory first on the path, and run from
        # this repository it would import this repository's vvbench instead of the tree's
        procs.append(subprocess.Popen([sys.executable, "-c", RUNNER, problem, str(seconds), str(seed),
                                       json.dumps(settings), str(workers)], env=env, cwd=tree,
                                      stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True))
    out = []
    try:
        outputs = [p.communicate() for p in procs]
    except BaseException:  # interrupted or terminated: the runs must not outlive the comparison
        for p in procs:
            p.kill()
        raise
    for tree, label, p, (stdout, stderr) in zip(trees, labels, procs, outputs):
        if p.returncode:
            last = (stderr.strip().splitlines() or ["no message"])[-1]
            raise SystemExit(f"probmu_ab: the run of {label} failed: {last}")
        row = json.loads(stdout.strip().splitlines()[-1])
        foreign = [f for f in row.pop("code") if not Path(f).resolve().is_relative_to(Path(tree).resolve())]
        if foreign:
            raise SystemExit(f"probmu_ab: the run of {label} imported {foreign[0]}, not its own tree's code")
        out.append(row)
    return out


def _terminated(signum, frame):
    raise SystemExit(f"probmu_ab: terminated (signal {signum})")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", help="the first version: a directory or a git revision")
    ap.add_argument("b", help="the second version")
    ap.add_argument("--problem", default="req2:loop2:band=11-12@initial")
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 7])
    ap.add_argument("--settings", nargs="*", default=[], help="prob-mu settings for both, key=value")
    ap.add_argument("--workers", type=int, default=1,
                    help="workers of each run (Budget.workers; default 1: one core each)")
    args = ap.parse_args(argv)
    if not args.seconds > 0:
        raise SystemExit(f"probmu_ab: --seconds must be positive, got {args.seconds!r}")
    if not args.workers >= 1:
        raise SystemExit(f"probmu_ab: --workers must be at least 1, got {args.workers!r}")
    settings = _settings(args.settings)
    try:  # bad input is told here, in one line, before any run starts
        import vvbench
        from vvbench_plugins.probmu import ProbMu

        vvbench.problem(args.problem)
        ProbMu(**settings)
    except (ValueError, TypeError) as exc:
        raise SystemExit(f"probmu_ab: {exc}") from None
    # a terminated comparison still removes its worktrees (the finally below; SIGTERM skips it)
    signal.signal(signal.SIGTERM, _terminated)
    scratch = Path(tempfile.mkdtemp(prefix="probmu_ab_"))
    try:
        trees = [_tree(v, scratch) for v in (args.a, args.b)]
        each = "one worker" if args.workers == 1 else f"{args.workers} workers"
        print(f"{args.problem}, {args.seconds:g} s, {each} each, both at once"
              + (f", settings {settings}" if settings else ""))
        print(f"\n| seed | {args.a} | {args.b} |\n|---|---|---|")
        for seed in args.seeds:
            cells = [f"[{r['lower']:.3%}, {r['upper']:.3%}]: {100 * (r['upper'] - r['lower']):.3f} points "
                     f"({r['points']} points, {r['D-G solves']} solves)"
                     for r in run_pair(trees, args.problem, args.seconds, seed, settings, [args.a, args.b],
                                       args.workers)]
            print(f"| {seed} | {cells[0]} | {cells[1]} |", flush=True)
    finally:
        for tree in scratch.iterdir():
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                           capture_output=True)
        shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
