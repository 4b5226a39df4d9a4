"""Re-checking the certificates of stored rows with the checkers installed now.

A row's ``upper_bound_status`` says what the checkers of the campaign that
wrote it found.  A checker added or corrected since then may disagree: this
module asks the installed checkers again (through
:func:`vvbench.harness.certificates.check_certificates`, each in its own
process) and rewrites the rows whose verdict changed, so that a bound shown
as certified is one the current checkers accept.
"""

from __future__ import annotations

import json
from pathlib import Path

from vvbench.harness import certificates
from vvbench.harness.result import Result
from vvbench.harness.store import PARQUET, ROWS, RunStore, _atomic_write, frame


def recheck(directory, hook, kill_after_s: float = 1800.0, log=print, full: bool = False) -> list[tuple]:
    """Re-check every stored certificate of an upper bound in ``directory``; returns the changes.

    Only the certificate a row stores is re-checked: a grid run's per-member
    certificates are not kept in its row, so its status stays as checked at
    run time (said in the log).  The rows are those of ``runs.jsonl``, or of
    the parquet where it holds more (a campaign kept without its JSON rows).
    They are rewritten (``runs.jsonl`` when it held them all, the parquet and
    CSV) only when some verdict changed; the row's message gains a line
    naming the re-check.

    A row whose checkers were stopped at ``kill_after_s`` or failed (and none
    rejected it) keeps its verdict, said in the log: only a check that ends
    changes one.

    Returns
    -------
    list of (problem, analyzer, old status, new status)
    """
    if not kill_after_s > 0:  # NaN too
        raise ValueError(f"kill_after_s must be a positive number of seconds, got {kill_after_s!r}")
    import pandas as pd
    import pyarrow.parquet as pq

    store = RunStore(directory)
    rows = store.rows()
    parquet = Path(directory) / PARQUET
    # a campaign kept as its parquet alone (its JSON rows dropped for their size) may hold more rows;
    # its row count is in the file's footer, so the table is read only when it does
    whole = not parquet.exists() or pq.read_metadata(parquet).num_rows <= len(rows)
    if not whole:
        rows = [{k: (None if _missing(v) else v) for k, v in r.items()}
                for r in pd.read_parquet(parquet).to_dict("records")]
    if not rows:
        raise ValueError(f"no result rows in {directory}")
    import vvbench

    changes = []
    for row in rows:
        cert = row.get("certificate")
        if row.get("status") != "ok" or row.get("upper_bound") is None:
            continue
        if not isinstance(cert, str) or not cert:
            if row.get("members"):
                log(f"{row['problem']} {row['analyzer']}: members' certificates are not stored; status "
                    f"{row.get('upper_bound_status')} as checked at run time")
            continue
        problem = vvbench.problem(row["problem"])
        result = Result(upper_bound=float(row["upper_bound"]), certificate=json.loads(cert))
        status, messages, checks, seconds = certificates.check_certificates(hook, problem, result, kill_after_s, full=full)
        old = row.get("upper_bound_status")
        said = ", ".join(f"{n} {c['verdict']} in {seconds.get(n, 0):.1f} s" for n, c in checks.items())
        undecided = [n for n, c in checks.items() if c["verdict"] in ("timeout", "error")]
        if undecided and status != certificates.REJECTED:
            # a checker that was stopped or failed has said nothing about the certificate: the
            # verdict of the check that did finish stands
            log(f"{row['problem']} {row['analyzer']}: kept {old}: not re-checked ({said})")
            continue
        log(f"{row['problem']} {row['analyzer']}: {old} -> {status} ({said})")
        if status != old or json.dumps(checks, sort_keys=True) != row.get("checks"):
            line = f"re-checked with vvbench {vvbench.__version__}: {old} -> {status}: " + "; ".join(messages)
            row.update(upper_bound_status=status, checks=json.dumps(checks, sort_keys=True),
                       check_s=json.dumps(seconds, sort_keys=True),
                       message="\n".join(m for m in (row.get("message") or "", line) if m))
            changes.append((row["problem"], row["analyzer"], old, status))
    if changes:
        if whole:
            path = Path(directory) / ROWS
            _atomic_write(path, lambda p: p.write_text("".join(json.dumps(r) + "\n" for r in rows)))
        store.export(frame(rows))
    return changes


def _missing(v) -> bool:
    try:
        return v is None or bool(v != v)
    except (TypeError, ValueError):
        return False

