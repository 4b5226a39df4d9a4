"""The runner: problems x analyzers x repetitions, each run isolated, rows on disk as they finish.

A campaign is planned (:func:`plan`) into independent runs; each run forks a
process of its own (:mod:`vvbench.harness.isolation`) with a time limit,
either locally, ``jobs`` at a time, or as tasks on a Dask distributed
cluster (each task forks its run inside the worker).  Whatever a run does,
the harness turns it into one row (:func:`make_row`): verified, certificate
checked, and appended to ``runs.jsonl`` before the next run is recorded.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import platform
import random
import re
import resource
import select
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from vvbench.harness import certificates
from vvbench.harness.analyzer import Budget, default_memory_limit_mb
from vvbench.harness.isolation import Outcome, run_isolated, start
from vvbench.harness.provenance import provenance
from vvbench.harness.registry import AnalyzerInfo, default_registry
from vvbench.harness.result import MalformedResult, Result
from vvbench.harness.seeds import derive_seed
from vvbench.harness.verification import verify


class CampaignError(ValueError):
    """A campaign that cannot start as asked (bad problem, analyzer or option)."""


@dataclass
class Run:
    """One planned run: an analyzer with its settings on a problem, one repetition.

    ``problem_ref`` is what the process of the run resolves: the problem id
    when the problem comes from the catalog (cheap to send to a cluster
    worker), else the problem object itself.  ``settings`` are all the
    analyzer's settings (``get_params()``, defaults included): the run's
    process builds ``cls(**settings)``.  ``default_settings`` says whether
    they are the defaults.
    """

    problem_id: str
    analyzer: AnalyzerInfo
    repetition: int
    budget: Budget
    problem: object
    problem_ref: object
    settings: dict = field(default_factory=dict)
    default_settings: bool = True

    @property
    def settings_json(self) -> str:
        """The settings as recorded in the ``settings`` column: JSON, keys sorted."""
        return settings_json(self.settings)

    @property
    def key(self) -> tuple:
        """Identity of the run, as :func:`vvbench.harness.store.run_key` of its row."""
        return (self.problem_id, self.analyzer.name, self.settings_json, self.repetition)


def settings_json(settings: Mapping) -> str:
    """``settings`` as JSON text with sorted keys (no NaN or infinity)."""
    return json.dumps(dict(settings), sort_keys=True, allow_nan=False)


# A comma starts a new setting only before `key=`: a value may hold commas (a list).
_NEXT_SETTING = re.compile(r",(?=\s*[A-Za-z_][A-Za-z0-9_]*\s*=)")


def parse_analyzer_spec(spec: str) -> tuple[str, dict]:
    """``"name"`` or ``"name:key=value,key=value"`` as ``(name, {key: text})``.

    A value may hold commas (``grid=1,2,3``): a comma starts a new setting
    only when ``key=`` follows it.  The values stay strings; the analyzer
    converts them (:meth:`vvbench.Analyzer.convert_settings`).

    Raises
    ------
    CampaignError
        An empty name, nothing after the colon, a setting without ``=`` or
        with an empty key, or a key given twice.
    """
    name, colon, rest = spec.partition(":")
    name = name.strip()
    if not name:
        raise CampaignError(f"analyzer {spec!r} has no name before ':'; expected NAME:key=value,...")
    if not colon:
        return name, {}
    if not rest.strip():
        raise CampaignError(f"analyzer {spec!r} has no settings after ':'; expected {name}:key=value,...")
    settings = {}
    for item in _NEXT_SETTING.split(rest):
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or not key.isidentifier():
            raise CampaignError(f"analyzer {spec!r}: setting {item.strip()!r} is not key=value")
        if key in settings:
            raise CampaignError(f"analyzer {spec!r}: setting {key!r} given twice")
        settings[key] = value.strip()
    return name, settings


def resolve_problem(ref):
    """A problem object from an id (through :func:`vvbench.problem`) or a problem object."""
    if not isinstance(ref, str):
        return ref
    from vvbench.benchmark import problem

    return problem(ref)


def plan(problems, analyzers, repetitions: int = 1, budget: Budget = Budget(), registry=None):
    """The runs of a campaign, and the pairs skipped as unsupported.

    Parameters
    ----------
    problems : list of str or problem objects
        Problem ids (``vvbench.problem_ids()``) or problems.
    analyzers : list, or None
        ``None`` for every installed analyzer (default settings).  Items: a
        name, a name with settings (``"mu-lmi:tol=0.005,angle_boxes=4"``, see
        :func:`parse_analyzer_spec`), an Analyzer class, or a pair
        ``(name or class, {setting: value or string})``.  One analyzer may
        appear with several settings: each is a method of its own.
    repetitions : int
        Runs per problem x analyzer, each with its own derived seed.
    budget : Budget
        Time limit and evaluations of each run (its seed is replaced).
    registry : Registry, optional

    Returns
    -------
    runs : list of Run
    skipped : list of str
        ``"problem x analyzer: why"`` for every pair not run.

    Raises
    ------
    CampaignError
        An unknown problem, analyzer or setting, a bad setting value, or a
        bad repetition count.
    """
    registry = registry or default_registry()
    if repetitions < 1:
        raise CampaignError(f"repetitions must be >= 1, got {repetitions}")
    methods = _methods(_analyzer_infos(analyzers, registry))
    runs, skipped = [], []
    for ref in problems:
        try:
            problem = resolve_problem(ref)
        except ValueError as exc:
            raise CampaignError(str(exc)) from None
        for info, analyzer, settings, default, broken in methods:
            label = info.name if default else f"{info.name} {settings_json(settings)}"
            if broken:
                skipped.append(f"{problem.id} x {label}: {broken}")
                continue
            try:
                ok = bool(analyzer.supports(problem))
            except Exception as exc:  # noqa: BLE001 - a broken supports() skips its analyzer
                ok, why = False, f"supports() raised {type(exc).__name__}: {exc}"
            else:
                why = "not supported"
            if not ok:
                skipped.append(f"{problem.id} x {label}: {why}")
                continue
            if hasattr(analyzer, "check"):
                try:
                    analyzer.check(problem)
                except ValueError as exc:
                    raise CampaignError(f"{label} on {problem.id}: {' '.join(str(exc).split())}") from None
            for rep in range(repetitions):
                seed = derive_seed(problem.id, info.name, rep)
                runs.append(Run(problem.id, info, rep, replace(budget, seed=seed), problem,
                                problem.id if isinstance(ref, str) else problem, settings, default))
    return runs, skipped


def _analyzer_infos(analyzers, registry) -> list[tuple[AnalyzerInfo, dict]]:
    """Each requested analyzer and the settings asked of it (strings or values)."""
    if analyzers is None:
        return [(info, {}) for info in registry.analyzers.values()]
    infos = []
    for a in analyzers:
        settings = {}
        if isinstance(a, tuple) and len(a) == 2 and isinstance(a[1], Mapping):
            a, settings = a[0], dict(a[1])
        elif isinstance(a, str):
            a, settings = parse_analyzer_spec(a)
        if isinstance(a, str):
            try:
                infos.append((registry.analyzer(a), settings))
            except ValueError as exc:
                raise CampaignError(str(exc)) from None
        elif isinstance(a, AnalyzerInfo):
            infos.append((a, settings))
        else:
            infos.append((registry.info_for(a), settings))
    return infos


def _methods(infos):
    """``(info, analyzer, settings, default, broken)`` per distinct analyzer x settings.

    The analyzer is built here, in the harness's process, so a bad setting
    stops the campaign before any run; ``settings`` are its ``get_params()``,
    what the run's process will build it with.  An analyzer whose defaults
    fail to build is skipped on every problem (``broken`` says why) rather
    than stopping the campaign.
    """
    out, seen = [], set()
    for info, asked in infos:
        try:
            defaults = info.cls().get_params() if hasattr(info.cls, "get_params") else {}
        except Exception as exc:  # noqa: BLE001 - a broken constructor skips its analyzer
            if asked:
                raise CampaignError(f"{info.name}: cannot be built: {type(exc).__name__}: {exc}") from None
            out.append((info, None, {}, True, f"{info.name}() raised {type(exc).__name__}: {exc}"))
            continue
        if asked and not hasattr(info.cls, "from_settings"):
            raise CampaignError(f"{info.name} is not a vvbench.Analyzer: it takes no settings")
        try:
            analyzer = info.cls.from_settings(asked) if asked else info.cls()
            settings = analyzer.get_params() if hasattr(analyzer, "get_params") else {}
            text = settings_json(settings)
        except (TypeError, ValueError) as exc:
            raise CampaignError(" ".join(str(exc).split())) from None
        if (info.name, text) in seen:
            continue
        seen.add((info.name, text))
        out.append((info, analyzer, settings, text == settings_json(defaults), None))
    return out


def analyze(cls, problem_ref, budget: Budget, settings: Mapping | None = None) -> dict:
    """Body of one run, in its own process: seed, build ``cls(**settings)``, run, validate.

    Returns the result as a dict; a result that is not a :class:`Result`,
    or breaks its contract, raises :class:`MalformedResult` here, so the
    row says what is wrong with it.
    """
    random.seed(budget.seed)
    np.random.seed(budget.seed)
    limit_memory(budget.memory_limit_mb)
    problem = resolve_problem(problem_ref)
    result = cls(**(settings or {})).run(problem, budget)
    if not isinstance(result, Result):
        raise MalformedResult(f"run() returned {type(result).__name__}, not a vvbench.Result")
    data = result.to_dict()
    try:
        json.dumps(data)
    except (TypeError, ValueError) as exc:
        raise MalformedResult(f"result is not JSON-able: {exc}") from None
    return data


#: Characters of a row's message kept (the rest is cut, and the cut said).
MAX_MESSAGE_CHARS = 64_000


def cap_message(text: str) -> str:
    """``text`` cut to :data:`MAX_MESSAGE_CHARS`, with a note of how much was cut in the middle:
    the head (the harness's own lines come first: verification, certificates) and the tail (an
    analyzer's summary comes last) are kept."""
    if len(text) <= MAX_MESSAGE_CHARS:
        return text
    head, tail = MAX_MESSAGE_CHARS * 3 // 4, MAX_MESSAGE_CHARS // 4
    return f"{text[:head]}\n[... {len(text) - head - tail} characters cut ...]\n{text[-tail:]}"


def limit_memory(limit_mb: float | None) -> None:
    """Cap this process's address space at what it has now plus ``limit_mb`` (default: half
    the machine's memory): a run that allocates past it gets a ``MemoryError`` of its own
    instead of taking the machine down.  Address space, not resident memory (POSIX
    ``RLIMIT_AS``, what a process can set for itself): the libraries already mapped count
    in what it has now."""
    limit = default_memory_limit_mb() if limit_mb is None else float(limit_mb)
    try:
        with open("/proc/self/statm") as fh:
            now = int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return
    cap = now + int(limit * 2**20)
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))


def remote_run(cls, problem_ref, budget: Budget, settings: Mapping | None = None) -> tuple[Outcome, str]:
    """A Dask task: fork the run inside the worker; return its outcome and the host."""
    return run_isolated(analyze, (cls, problem_ref, budget, settings), budget.kill_after_s), platform.node()


def make_row(run: Run, outcome: Outcome, hook, host: str | None = None, full_check: bool = False) -> dict:
    """The result row of a finished run: its outcome verified and its certificates checked.

    Verification happens here, in the harness's process, on the problem
    object the harness built: the run's process never had a chance to
    change it.
    """
    info = run.analyzer
    row = {
        "problem": run.problem_id, "analyzer": info.name, "settings": run.settings_json,
        "repetition": run.repetition,
        "seed": run.budget.seed, "status": None, "message": "",
        "lower_bound": None, "lower_bound_verified": None, "lower_bound_value": None,
        "witness": None, "upper_bound": None, "upper_bound_status": certificates.NONE, "checks": None,
        "check_s": None,
        "certificate": None, "probability_lower": None, "probability_upper": None,
        "probability_confidence": None, "members": None, "evaluations": 0,
        "wall_s": outcome.wall_s, "cpu_s": outcome.cpu_s,
        "time_limit_s": run.budget.time_limit_s, "max_evaluations": run.budget.max_evaluations,
        "host": host or platform.node(),
        "finished_at": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "plugin": info.plugin, "plugin_version": info.version,
        **provenance(),
    }
    if outcome.kind != "ok":
        row["status"] = "timeout" if outcome.kind == "timeout" else "error"
        message = outcome.message
        if outcome.kind == "error" and message.startswith("MemoryError"):
            limit = run.budget.memory_limit_mb or default_memory_limit_mb()
            message = (f"memory limit: the run allocated past its {limit:.0f} MB "
                       f"(Budget.memory_limit_mb, --memory-limit)\n{message}")
        row["message"] = cap_message(message)
        return row
    try:
        result = Result.from_dict(outcome.value)
        verdict = verify(run.problem, result)
    except MalformedResult as exc:
        row["status"], row["message"] = "error", f"MalformedResult: {exc}"
        return row
    ub_status, cert_messages, checks, check_s = certificates.check_certificates(
        hook, run.problem, result, run.budget.kill_after_s, full=full_check)
    if verdict.upper_bound is not None and ub_status == certificates.NONE:
        ub_status = certificates.CLAIMED
    probability = result.probability
    row.update({
        "status": "refuted" if verdict.refuted else "ok",
        "message": cap_message("\n".join(verdict.messages + cert_messages + result.messages)),
        "lower_bound": verdict.lower_bound,
        "lower_bound_verified": verdict.lower_bound_verified,
        "lower_bound_value": verdict.lower_bound_value,
        "witness": None if verdict.witness is None else json.dumps(verdict.witness),
        "upper_bound": verdict.upper_bound,
        "upper_bound_status": ub_status,
        "checks": json.dumps(checks, sort_keys=True) if checks else None,
        "check_s": json.dumps(check_s, sort_keys=True) if check_s else None,
        "certificate": None if result.certificate is None else json.dumps(result.certificate),
        "probability_lower": probability.lower if probability else None,
        "probability_upper": probability.upper if probability else None,
        "probability_confidence": probability.confidence if probability else None,
        "members": json.dumps(verdict.members) if verdict.members else None,
        "evaluations": result.evaluations,
    })
    return row


def execute_local(runs, jobs: int, on_outcome):
    """Run ``runs`` as forked processes, ``jobs`` at a time; call ``on_outcome(run, outcome, host)``.

    One loop waits on the pipes of all running children: no threads, so
    nothing else runs in the harness's process when it forks.  On any
    exception (Ctrl-C included) the children still running are killed.
    """
    pending = list(runs)
    running = {}
    try:
        while pending or running:
            while pending and len(running) < jobs:
                run = pending.pop(0)
                child = start(analyze, (run.analyzer.cls, run.problem, run.budget, run.settings),
                              run.budget.kill_after_s)
                running[child] = run
            fds = [c.fd for c in running if not c._eof]
            wait = max(0.005, min(0.2, min(c.deadline for c in running) - time.monotonic()))
            if fds:
                select.select(fds, [], [], wait)
            else:
                time.sleep(min(wait, 0.01))
            for child in list(running):
                if child.poll() is not None:
                    on_outcome(running.pop(child), child.outcome, None)
    finally:
        for child in running:
            child.close()


def execute_dask(runs, scheduler, on_outcome):
    """Run ``runs`` as tasks on a Dask distributed cluster.

    ``scheduler`` is an address (``tcp://host:8786``), a ``Client`` or a
    cluster object (``LocalCluster``).  Each task forks its run inside the
    worker, so a crash or a hang of an analyzer never takes a worker down.
    Tasks are not retried: a run that fails fails once, as locally.
    """
    from distributed import Client, as_completed

    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    futures = {}
    try:
        for run in runs:
            # The settings' JSON would put braces and quotes in the task key: a digest names them.
            tag = hashlib.sha1(run.settings_json.encode()).hexdigest()[:8]
            fut = client.submit(remote_run, run.analyzer.cls, run.problem_ref, run.budget, run.settings,
                                pure=False, retries=0,
                                key=f"vvbench-{run.problem_id}-{run.analyzer.name}-{tag}-{run.repetition}"
                                    f"-{os.getpid()}-{time.time_ns()}")
            futures[fut] = run
        for fut in as_completed(list(futures)):
            run = futures.pop(fut)
            try:
                outcome, host = fut.result()
            except Exception as exc:  # noqa: BLE001 - a lost worker is one error row
                outcome, host = Outcome("error", message=f"dask task failed: {type(exc).__name__}: {exc}"), None
            on_outcome(run, outcome, host)
    finally:
        for fut in futures:
            fut.cancel()
        if own:
            client.close()


def progress_bar(total: int, enabled: bool):
    """A tqdm bar on stderr (a no-op object when disabled)."""
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, file=sys.stderr, unit="run", dynamic_ncols=True)
