"""The ``vvbench`` command line: list, run, leaderboard, show, check-plugin, baseline.

Bad input (an unknown problem or analyzer, a bad option) gives one line on
stderr and exit code 2, never a traceback; Ctrl-C during ``run`` keeps the
finished rows and exits with 130.

    vvbench run && vvbench leaderboard       # the default suite, then its report
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DEFAULT_RESULTS = Path("results") / "latest"
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class UsageError(Exception):
    """Bad input from the user: reported in one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse prints the usage too: one clear line is enough
        raise UsageError(f"{message} (see {self.prog} --help)")


def main(argv=None) -> int:
    """Entry point of the ``vvbench`` console script."""
    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "command", None):
            raise UsageError("no command given: choose one of list, run, leaderboard, show, "
                             "check-plugin, baseline (see vvbench --help)")
        return args.func(args) or 0
    except UsageError as exc:
        return _fail(exc)
    except (ValueError, OSError, KeyError) as exc:
        # The harness's own errors of input (unknown problem, analyzer, file) are ValueErrors; a
        # directory that cannot be written or a scheduler that cannot be reached, OSErrors.  Rows
        # already finished are on disk by then (each is written as its run ends).
        return _fail(exc)
    except BrokenPipeError:  # `vvbench show | head`
        return 0


def _fail(exc) -> int:
    text = " ".join(str(exc).split()) if str(exc) else type(exc).__name__
    print(f"vvbench: error: {text}", file=sys.stderr)
    return EXIT_USAGE


def _build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="vvbench", description="Benchmark V&V methods of robust control on the "
                "SDTlib flexible spacecraft.")
    p.add_argument("-p", "--plugin", action="append", default=[], metavar="MODULE",
                   help="load one more plugin module (also: VVBENCH_PLUGINS=mod1,mod2)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    s = sub.add_parser("list", help="problems, analyzers and plugins (with versions and load errors)")
    s.set_defaults(func=cmd_list)

    s = sub.add_parser("run", help="run a campaign (default: the default suite, every analyzer)")
    s.add_argument("problems", nargs="*", metavar="PROBLEM", help="problem ids (default: the default suite)")
    s.add_argument("-a", "--analyzer", action="append", metavar="NAME[:KEY=VALUE,...]",
                   help="analyzer to run, with settings after a colon (-a mu-lmi:tol=0.005,angle_boxes=4); "
                        "repeatable, also one analyzer with several settings (default: every installed "
                        "one that supports the problem, default settings)")
    s.add_argument("-r", "--repetitions", type=_positive(int), default=None, metavar="N",
                   help="runs per problem and analyzer (default 1; with --resume, the campaign's)")
    s.add_argument("-t", "--time-limit", type=_positive(float), default=None, metavar="SECONDS",
                   help="time limit of each run (default: the default suite's time per analyzer and "
                        "problem, see vvbench.harness.suite; 60 for the problems named)")
    s.add_argument("-n", "--max-evaluations", type=_positive(int), default=None, metavar="N")
    s.add_argument("--memory-limit", type=_positive(float), default=None, metavar="MB",
                   help="memory a run may allocate (default: half the machine's); past it the run is an error")
    s.add_argument("-j", "--jobs", type=_positive(int), default=None, metavar="N",
                   help="runs at a time on this machine (default: one per core)")
    s.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed cluster")
    s.add_argument("-o", "--out", type=Path, default=DEFAULT_RESULTS, metavar="DIR",
                   help=f"campaign directory (default {DEFAULT_RESULTS})")
    s.add_argument("--resume", action="store_true",
                   help="continue the campaign in --out (without problems and -a: as it was planned)")
    s.add_argument("--force", action="store_true", help="discard the rows in --out and start over")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.add_argument("--require-certificates", action="store_true",
                   help="an upper bound counts only with a certificate a checker verified (others count as none)")
    s.add_argument("--full-check", action="store_true",
                   help="check every part of each certificate (a checker may otherwise sample a large one)")
    s.set_defaults(func=cmd_run)

    s = sub.add_parser("leaderboard", help="markdown and HTML report of stored results")
    s.add_argument("results", nargs="*", type=Path, metavar="RESULTS",
                   help=f"campaign directories or result files (default {DEFAULT_RESULTS})")
    s.add_argument("-o", "--out", type=Path, default=Path("results"), metavar="DIR")
    s.add_argument("--benchmark-json", type=Path, metavar="FILE", help="include a pytest-benchmark JSON file")
    s.add_argument("--baselines", type=Path, metavar="DIR")
    s.set_defaults(func=cmd_leaderboard)

    s = sub.add_parser("recheck", help="re-check stored certificates with the checkers installed now")
    s.add_argument("results", nargs="?", type=Path, default=DEFAULT_RESULTS, metavar="DIR",
                   help=f"a campaign directory (default {DEFAULT_RESULTS})")
    s.add_argument("--kill-after", type=_positive(float), default=1800.0, metavar="S",
                   help="seconds after which a checker is stopped (default 1800); a stopped checker "
                        "changes no verdict")
    s.add_argument("--full-check", action="store_true",
                   help="check every part of each certificate (a checker may otherwise sample a large one)")
    s.set_defaults(func=cmd_recheck)

    s = sub.add_parser("show", help="print stored result rows")
    s.add_argument("results", nargs="?", type=Path, default=DEFAULT_RESULTS, metavar="RESULTS")
    s.add_argument("--problem", help="only this problem")
    s.add_argument("--analyzer", help="only this analyzer")
    s.add_argument("--full", action="store_true", help="every column and the whole messages")
    s.set_defaults(func=cmd_show)

    s = sub.add_parser("check-plugin", help="conformance checks of an analyzer or of every analyzer of a plugin")
    s.add_argument("name", metavar="NAME", help="analyzer name or plugin (entry-point) name")
    s.add_argument("--problem", action="append", metavar="ID", help="check on this problem (repeatable)")
    s.add_argument("-t", "--time-limit", type=_positive(float), default=10.0, metavar="SECONDS")
    s.set_defaults(func=cmd_check_plugin)

    s = sub.add_parser("baseline", help="the best known worst cases (baselines/best_known.json)")
    bsub = s.add_subparsers(dest="action", metavar="ACTION", required=True)
    b = bsub.add_parser("update", help="raise the best known worst cases to a campaign's verified ones")
    b.add_argument("results", nargs="?", type=Path, default=DEFAULT_RESULTS, metavar="RESULTS")
    b.add_argument("--baselines", type=Path, metavar="DIR")
    b.set_defaults(func=cmd_baseline_update)
    b = bsub.add_parser("show", help="print the best known worst cases")
    b.add_argument("--baselines", type=Path, metavar="DIR")
    b.set_defaults(func=cmd_baseline_show)
    return p


def _positive(kind):
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{text} must be > 0")
        return value

    parse.__name__ = kind.__name__
    return parse


def _writable_directory(path: Path, option: str) -> None:
    """Refuse, before any work, an output directory that is a file or lies under one."""
    for part in (path, *path.parents):
        if part.exists():
            if not part.is_dir():
                where = "is" if part == path else f"lies under {part}, which is"
                raise UsageError(f"{option} {path}: {where} a file, not a directory")
            return


def _registry(args):
    from vvbench.harness.registry import load_registry

    return load_registry(extra=args.plugin)


def _warn_plugin_errors(registry, named=()):
    """Warn of plugins that failed to load; one named with ``-p`` is an error (it was asked for)."""
    for plugin in registry.plugins:
        if plugin.error and plugin.name in named:
            hint = (": a module of the current directory needs PYTHONPATH=." if "ModuleNotFoundError" in plugin.error
                    else "")
            raise UsageError(f"-p {plugin.name}: {plugin.error}{hint}")
    for line in registry.errors:
        print(f"vvbench: warning: {line} (skipped)", file=sys.stderr)


def cmd_list(args):
    import vvbench

    registry = _registry(args)
    ids = vvbench.problem_ids() if hasattr(vvbench, "problem_ids") else []
    print("problems:")
    for pid in ids:
        print(f"  {pid}")
    if not ids:
        print("  (none: the benchmark core is not installed)")
    print("analyzers:")
    for info in sorted(registry.analyzers.values(), key=lambda i: i.name):
        print(f"  {info.name:<24} {info.plugin} {info.version or ''}  {info.description}".rstrip())
    if not registry.analyzers:
        print("  (none installed)")
    print("plugins:")
    for plugin in registry.plugins:
        dist = f" ({plugin.distribution} {plugin.version})" if plugin.distribution else ""
        status = f"ERROR {plugin.error}" if plugin.error else f"{len(plugin.analyzers)} analyzers"
        print(f"  {plugin.name}{dist}: {status}")


def _interrupt_on_term(signum, frame):
    """SIGTERM (``kill``, ``timeout``, a batch scheduler) ends a campaign as Ctrl-C does: through
    the SIGINT handler of the moment, which the harness holds back across a fork."""
    import signal

    handler = signal.getsignal(signal.SIGINT)
    if callable(handler):
        handler(signal.SIGINT, frame)
    else:
        raise KeyboardInterrupt


def _interruptible():
    """Make ``kill -INT`` and ``kill -TERM`` stop a campaign cleanly (its finished rows kept and
    exported).  A job a non-interactive shell starts in the background inherits SIGINT ignored;
    no terminal's Ctrl-C reaches a background job, so restoring it only lets ``kill -INT`` work."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _interrupt_on_term)


def cmd_run(args):
    from vvbench.harness.campaign import run

    if args.resume and args.force:
        raise UsageError("--resume and --force contradict each other: choose one")
    _writable_directory(args.out, "-o")
    registry = _registry(args)
    _warn_plugin_errors(registry, args.plugin)
    log = lambda msg: print(f"vvbench: {msg}", file=sys.stderr)  # noqa: E731
    _interruptible()
    try:
        df = run(args.problems or None, args.analyzer, repetitions=args.repetitions,
                 time_limit_s=args.time_limit, max_evaluations=args.max_evaluations, jobs=args.jobs,
                 scheduler=args.scheduler, out=args.out, resume=args.resume, force=args.force,
                 progress=not args.no_progress, registry=registry, log=log,
                 require_certificates=args.require_certificates, memory_limit_mb=args.memory_limit,
                 full_check=args.full_check)
    except KeyboardInterrupt:
        from vvbench.harness.store import RunStore

        n = len(RunStore(args.out).rows())
        print(f"vvbench: interrupted; {n} finished rows kept in {args.out}; "
              f"continue with the same command and --resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    if df.empty:  # the log said why (nothing supported); a campaign that ran nothing is no success
        return EXIT_USAGE
    counts = ", ".join(f"{k} {v}" for k, v in df["status"].value_counts().sort_index().items())
    print(f"{len(df)} runs ({counts}) in {args.out}")
    return 0


def cmd_leaderboard(args):
    import pandas as pd

    from vvbench.harness.leaderboard import write_leaderboard
    from vvbench.harness.store import load_results

    _writable_directory(args.out, "-o")
    sources = args.results or [DEFAULT_RESULTS]
    df = pd.concat([load_results(s) for s in sources], ignore_index=True)
    if df.empty:
        raise UsageError(f"no result rows in {', '.join(map(str, sources))}")
    registry = _registry(args)  # plugins named with -p draw their analyzers' figures too
    _warn_plugin_errors(registry, args.plugin)
    paths = write_leaderboard(df, args.out, args.baselines, args.benchmark_json, registry=registry)
    print(f"wrote {paths['markdown']} and {paths['html']}")


def cmd_recheck(args):
    from vvbench.harness.recheck import recheck

    if not any((args.results / name).exists() for name in ("runs.jsonl", "results.parquet")):
        raise UsageError(f"{args.results} is not a campaign directory (no runs.jsonl nor results.parquet)")
    registry = _registry(args)
    _warn_plugin_errors(registry, args.plugin)
    changes = recheck(args.results, registry.hook, args.kill_after, full=args.full_check)
    print(f"{len(changes)} row(s) changed" + "".join(f"\n  {p} {a}: {o} -> {n}" for p, a, o, n in changes))


def cmd_show(args):
    import pandas as pd

    from vvbench.harness.store import load_results

    df = load_results(args.results)
    for col in ("problem", "analyzer"):
        value = getattr(args, col)
        if value is not None:
            if value not in set(df[col]):
                raise UsageError(f"no rows of {col} {value!r} in {args.results}")
            df = df[df[col] == value]
    if not args.full:
        df = df[["problem", "analyzer", "repetition", "status", "lower_bound", "lower_bound_verified",
                 "upper_bound", "upper_bound_status", "wall_s", "cpu_s", "evaluations", "message"]].copy()
        df["message"] = df["message"].fillna("").map(lambda m: m.splitlines()[0][:60] if m else "")
    with pd.option_context("display.width", 200, "display.max_columns", None, "display.max_rows", None,
                           "display.max_colwidth", None if args.full else 60):
        print(df.to_string(index=False))


def cmd_check_plugin(args):
    from vvbench.harness.conformance import check_analyzer

    registry = _registry(args)
    if args.name in registry.analyzers:
        classes = [registry.analyzers[args.name].cls]
    else:
        plugins = [p for p in registry.plugins if args.name in (p.name, p.distribution)]
        if not plugins:
            known = sorted(set(registry.analyzers) | {p.name for p in registry.plugins})
            raise UsageError(f"no analyzer or plugin named {args.name!r}; known: {', '.join(known) or 'none'}")
        for plugin in plugins:
            if plugin.error:
                print(f"FAIL plugin {plugin.name} loads: {plugin.error}")
        classes = [registry.analyzers[n].cls for p in plugins for n in p.analyzers]
        if any(p.error for p in plugins) and not classes:
            return 1
    failed = 0
    for cls in classes:
        print(f"{cls.name} ({cls.__module__}.{cls.__qualname__}):")
        for check in check_analyzer(cls, problems=args.problem, time_limit_s=args.time_limit,
                                    raise_on_failure=False):
            print(f"  {check}")
            failed += not check.passed
    print("all checks passed" if not failed else f"{failed} check(s) failed")
    return 1 if failed else 0


def cmd_baseline_update(args):
    from vvbench.harness.baselines import update_best_known
    from vvbench.harness.store import load_results

    changes = update_best_known(load_results(args.results), args.baselines, source=str(args.results))
    print("\n".join(changes) if changes else "no better verified worst case: baselines unchanged")


def cmd_baseline_show(args):
    from vvbench.harness.baselines import BEST, baselines_dir, load_best_known

    if not (baselines_dir(args.baselines) / BEST).is_file():
        raise UsageError(f"no baselines at {baselines_dir(args.baselines)} (no {BEST} there)")
    for pid, entry in sorted(load_best_known(args.baselines).items()):
        w = entry["witness"]
        print(f"{pid:<28} {entry['value']:.9g}  at w={w.get('frequency')}  by {entry.get('analyzer')}")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
