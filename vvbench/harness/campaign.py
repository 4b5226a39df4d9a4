"""A campaign end to end: plan, resume, execute, record, score and export."""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

import pandas as pd

from vvbench.harness import certificates
from vvbench.harness import store as _store
from vvbench.harness.analyzer import Budget
from vvbench.harness.baselines import load_best_known
from vvbench.harness.registry import default_registry
from vvbench.harness.runner import CampaignError, execute_dask, execute_local, make_row, plan, progress_bar
from vvbench.harness.scoring import flag_unsound
from vvbench.harness.suite import DEFAULT_TIME_LIMIT_S, default_suite, in_suite, suite_time_limit, suite_workers


def run(problems=None, analyzers=None, *, repetitions: int | None = None, time_limit_s: float | None = None,
        max_evaluations: int | None = None, jobs: int | None = None, scheduler=None, out=None,
        resume: bool = False, force: bool = False, progress: bool = False, baselines=None,
        registry=None, on_row=None, log=None, require_certificates: bool = False,
        memory_limit_mb: float | None = None, full_check: bool = False) -> pd.DataFrame:
    """Run a campaign and return its tidy result rows.

    Parameters
    ----------
    problems : list of str or problem objects, optional
        Default: the default suite, the paper's problems (``vvbench.PAPER_PROBLEMS``);
        with ``resume`` and no ``analyzers`` either, the campaign stored in ``out``.
    analyzers : list, optional
        Names (with settings: ``"mu-lmi:tol=0.005"``), Analyzer classes or
        ``(name or class, settings)`` pairs, as :func:`~vvbench.harness.runner.plan`.
        Default: every installed analyzer with its default settings; each
        runs on the problems it supports.  Runs of one analyzer with
        different settings are different runs (rows, resume keys).
    repetitions : int, optional
        Runs per problem x analyzer, with seeds derived from the names and the
        repetition (default 1, or the stored campaign's when it is resumed).
    time_limit_s, max_evaluations : float, int or None
        The :class:`~vvbench.harness.analyzer.Budget` of each run.  Without
        ``time_limit_s``: the default suite's time of each analyzer on each
        problem (:func:`~vvbench.harness.suite.suite_time_limit`) when
        ``problems`` is None, else :data:`~vvbench.harness.suite.DEFAULT_TIME_LIMIT_S`.
        The runs start longest first (a shorter campaign on several cores).
    jobs : int, optional
        Runs at a time on this machine (default: the number of cores).
    scheduler : str, distributed.Client or cluster, optional
        Run on a Dask distributed cluster instead (``jobs`` is then ignored).
    out : path-like, optional
        Campaign directory: rows are appended to ``out/runs.jsonl`` as each
        run finishes, and exported to parquet and CSV at the end.  ``None``
        keeps the rows in memory only.
    resume : bool
        Continue the campaign in ``out``: finished runs are not redone.  Given
        neither ``problems`` nor ``analyzers``, the campaign goes on as it was
        planned (its problems, analyzers with their settings, repetitions,
        time limit and evaluations, from ``out/campaign.json``; each given
        here replaces the stored one); an ``out`` without that plan is an
        error.
    force : bool
        Start over, discarding the rows in ``out``.
    progress : bool
        Show a progress bar on stderr.
    baselines : path-like, optional
        Baselines directory (best known worst cases used for scoring).
    registry : Registry, optional
        Where analyzer names are looked up (default: the installed plugins).
    on_row : callable, optional
        Called with each new row as it is recorded.
    log : callable, optional
        Called with one-line notices (runs skipped, resumed).
    memory_limit_mb : float, optional
        Memory each run may allocate (:attr:`~vvbench.harness.analyzer.Budget.memory_limit_mb`;
        default: half the machine's).
    require_certificates : bool
        An upper bound that no checker verified (``claimed``,
        ``checked-partially``) counts as none: its row keeps it only in the
        message.  Without it such a bound is kept, shown apart and never
        ranked (:func:`vvbench.harness.scoring.ranking`).
    full_check : bool
        The checkers check every part of each certificate where they would
        otherwise check a sample of a large one (``--full-check``).

    Returns
    -------
    pandas.DataFrame
        All rows of the campaign (those of a resumed one included), scored:
        see :data:`vvbench.harness.store.COLUMNS`.

    Raises
    ------
    CampaignError
        Bad problems, analyzers or options; nothing is run.
    KeyboardInterrupt
        After the finished rows are safely stored and exported.
    """
    log = log or (lambda msg: None)
    registry = registry or default_registry()
    if resume and out is not None and problems is None and analyzers is None:
        stored = _stored_plan(out)
        problems, analyzers = stored["problems"], stored["analyzers"]
        repetitions = stored["repetitions"] if repetitions is None else repetitions
        time_limit_s = stored["time_limit_s"] if time_limit_s is None else time_limit_s
        max_evaluations = stored["max_evaluations"] if max_evaluations is None else max_evaluations
    repetitions = 1 if repetitions is None else repetitions
    suite_times = problems is None and time_limit_s is None
    whole_suite = problems is None
    if problems is None:
        problems = default_suite()
        if not problems:
            raise CampaignError("the default suite is empty: no benchmark problems are installed")
    try:
        budget = Budget(time_limit_s=DEFAULT_TIME_LIMIT_S if time_limit_s is None else time_limit_s,
                        max_evaluations=max_evaluations, memory_limit_mb=memory_limit_mb)
    except ValueError as exc:
        raise CampaignError(str(exc)) from None
    if jobs is not None and jobs < 1:
        raise CampaignError(f"jobs must be >= 1, got {jobs}")
    runs, skipped = plan(problems, analyzers, repetitions, budget, registry)
    if whole_suite:
        left = [r for r in runs if not in_suite(r.problem_id, r.analyzer.name)]
        runs = [r for r in runs if in_suite(r.problem_id, r.analyzer.name)]
        skipped += sorted({f"{r.problem_id} x {r.analyzer.name}: left out of the default suite (suite.LEFT_OUT: "
                           f"run it alone)" for r in left})
    if suite_times:
        runs = [replace(r, budget=replace(r.budget, time_limit_s=suite_time_limit(r.problem_id, r.analyzer.name)))
                for r in runs]
    # longest first: the short runs fill the cores at the end
    runs.sort(key=lambda r: -r.budget.time_limit_s)
    for line in skipped:
        log(f"skipped {line}")
    if not runs:
        log("nothing to run: no installed analyzer supports these problems (see `vvbench list`)")

    store = _store.RunStore(out) if out is not None else None
    rows = []
    if store is not None:
        done = store.done()
        if done and not (resume or force):
            raise CampaignError(f"{out} already holds {len(done)} finished runs: "
                                "pass --resume to continue that campaign or --force to start over")
        if force and not resume:
            store.clear()
            done = set()
        if done:
            log(f"resuming: {sum(_done(r, done) for r in runs)} of {len(runs)} runs already done")
        runs = [r for r in runs if not _done(r, done)]
        settings = {}
        for name, text in {(r.analyzer.name, r.settings_json) for r in runs} | {k[1:3] for k in done}:
            settings.setdefault(name, []).append(text)
        store.write_meta({
            "problems": sorted({r.problem_id for r in runs} | {k[0] for k in done}),
            "analyzers": sorted({r.analyzer.name for r in runs} | {k[1] for k in done}),
            "settings": {name: sorted(texts) for name, texts in sorted(settings.items())},
            "repetitions": repetitions,
            "default_suite": whole_suite,
            "time_limit_s": "suite" if suite_times else budget.time_limit_s,
            "max_evaluations": max_evaluations,
        })

    bar = progress_bar(len(runs), progress)

    def record(run, outcome, host):
        row = make_row(run, outcome, registry.hook, host, full_check=full_check)
        if require_certificates:
            _require_certificate(row)
        if store is not None:
            store.append(row)
        rows.append(row)
        bar.update(1)
        bar.set_postfix_str(f"{run.problem_id} {run.analyzer.name}: {row['status']}", refresh=False)
        if on_row is not None:
            on_row(row)

    try:
        if scheduler is not None:
            execute_dask(runs, scheduler, record)
        else:
            jobs = jobs or os.cpu_count() or 1
            workers = max(1, (os.cpu_count() or 1) // max(1, min(jobs, len(runs))))
            runs = [replace(r, budget=replace(r.budget, workers=suite_workers(r.problem_id, r.analyzer.name, workers)
                                              if suite_times else workers)) for r in runs]
            execute_local(runs, jobs, record)
    finally:
        bar.close()
        df = _store.frame(store.rows() if store is not None else rows)
        df = flag_unsound(df, load_best_known(baselines))
        if store is not None:
            store.export(df)
    return df


def _stored_plan(out) -> dict:
    """What :func:`run` needs to go on with the campaign planned in ``out`` (its ``campaign.json``).

    The analyzers come back with the settings their runs were keyed by, so
    that the finished runs are recognized even where an analyzer's defaults
    have changed since.  A plan written before it said whether it was the
    default suite is taken for the suite when its time limits were the suite's.
    """
    try:
        meta = _store.RunStore(out).meta()
    except ValueError as exc:
        raise CampaignError(str(exc)) from None
    if meta is None:
        raise CampaignError(f"{out} holds no campaign to resume (no {_store.META}): "
                            "name the problems to run, or leave out --resume")
    try:
        limit = meta.get("time_limit_s")
        suite = bool(meta.get("default_suite", limit == "suite"))
        settings = meta.get("settings") or {name: [_store.NO_SETTINGS] for name in meta["analyzers"]}
        analyzers = [(name, json.loads(text)) for name, texts in settings.items() for text in texts]
        return {"problems": None if suite else list(meta["problems"]), "analyzers": analyzers,
                "repetitions": int(meta.get("repetitions", 1)),
                "time_limit_s": None if limit in (None, "suite") else float(limit),
                "max_evaluations": meta.get("max_evaluations")}
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise CampaignError(f"{Path(out) / _store.META} is not a campaign's plan ({type(exc).__name__}: "
                            f"{exc}): name the problems to run") from None


def _require_certificate(row: dict) -> None:
    """Drop an upper bound of ``row`` that no checker verified, saying so in its message."""
    if row.get("upper_bound_status") not in (certificates.CLAIMED, certificates.PARTIAL):
        return
    why = (f"upper bound {row['upper_bound']!r} not counted: {row['upper_bound_status']}, "
           f"and certificates are required (--require-certificates)")
    row["message"] = f"{row['message']}\n{why}" if row.get("message") else why
    row["upper_bound"], row["upper_bound_status"] = None, certificates.NONE


def _done(run, done: set) -> bool:
    """Whether ``run`` has a row in ``done`` (keys of :func:`vvbench.harness.store.run_key`).

    A row stored without settings stands for the analyzer's defaults.
    """
    legacy = (run.problem_id, run.analyzer.name, _store.NO_SETTINGS, run.repetition)
    return run.key in done or (run.default_settings and legacy in done)
