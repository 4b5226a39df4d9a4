"""Result rows on disk: appended as each run finishes, exported as parquet and CSV.

A campaign directory holds

``runs.jsonl``
    One JSON row per finished run, appended and flushed the moment the run
    ends: the record of truth, which survives Ctrl-C and a killed harness
    (a half-written last line is ignored).  ``--resume`` reads it to skip
    finished runs.
``results.parquet``, ``results.csv``
    The tidy table of all rows, scored (:mod:`vvbench.harness.scoring`),
    written when the campaign ends or is interrupted.
``campaign.json``
    What was asked: problems, analyzers (with their settings), repetitions, budget.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd

ROWS = "runs.jsonl"
PARQUET = "results.parquet"
CSV = "results.csv"
META = "campaign.json"

#: The columns of a result row, in order, with their pandas dtypes.
COLUMNS = {
    "problem": "string",
    "analyzer": "string",
    "settings": "string",            # JSON, sorted keys: the analyzer's get_params()
    "repetition": "int64",
    "seed": "int64",
    "status": "string",              # ok | error | timeout | refuted
    "message": "string",
    "lower_bound": "float64",        # as claimed (or the best verified member's)
    "lower_bound_verified": "boolean",
    "lower_bound_value": "float64",  # the exact value at the witness
    "witness": "string",             # JSON
    "upper_bound": "float64",
    "upper_bound_status": "string",  # none | claimed | certified | checked-partially | rejected | unsound
    "checks": "string",              # JSON: checker -> its verdict and counts (certificates.check_certificates)
    "certificate": "string",         # JSON
    "probability_lower": "float64",
    "probability_upper": "float64",
    "probability_confidence": "float64",
    "members": "string",             # JSON: member id -> bounds, fixed values (theta)
    "evaluations": "int64",
    "wall_s": "float64",
    "cpu_s": "float64",
    "check_s": "string",             # JSON: checker -> wall-clock seconds it took
    "time_limit_s": "float64",
    "max_evaluations": "float64",    # NaN for no limit
    "host": "string",
    "finished_at": "string",
    "plugin": "string",
    "plugin_version": "string",
    "vvbench_version": "string",
    "python": "string",
    "numpy": "string",
    "machine": "string",
    "git_commit": "string",
}

KEY = ("problem", "analyzer", "settings", "repetition")

#: The ``settings`` of a row stored without that column: the analyzer's defaults.
NO_SETTINGS = "{}"


def _settings(row) -> str:
    text = row.get("settings")
    return text if isinstance(text, str) and text else NO_SETTINGS


def run_key(row) -> tuple:
    """The identity of a run: one problem x analyzer with its settings x repetition."""
    return (row["problem"], row["analyzer"], _settings(row), int(row["repetition"]))


def frame(rows) -> pd.DataFrame:
    """The tidy table of ``rows`` (dicts), with every column and its dtype.

    A row without ``settings`` (stored before the column existed) reads as
    ``"{}"``: the defaults of its analyzer.
    """
    rows = [dict(r, settings=_settings(r)) for r in rows]
    df = pd.DataFrame(rows, columns=list(COLUMNS))
    return df.astype(COLUMNS)


class RunStore:
    """The rows of one campaign directory."""

    def __init__(self, directory):
        self.directory = Path(directory)

    @property
    def rows_path(self) -> Path:
        return self.directory / ROWS

    def rows(self) -> list[dict]:
        """Every finished row; for a run recorded twice, the last one."""
        if not self.rows_path.exists():
            return []
        rows = {}
        with self.rows_path.open() as fh:
            for line in fh:
                try:
                    row = json.loads(line)
                except ValueError:  # the line a killed harness was writing
                    continue
                rows[run_key(row)] = row
        return list(rows.values())

    def done(self) -> set[tuple]:
        return {run_key(r) for r in self.rows()}

    def append(self, row: dict):
        """Add one row and get it onto the disk before the next run ends."""
        self.directory.mkdir(parents=True, exist_ok=True)
        with self.rows_path.open("a") as fh:
            fh.write(json.dumps(row) + "\n")
            fh.flush()
            os.fsync(fh.fileno())

    def clear(self):
        for name in (ROWS, PARQUET, CSV, META):
            (self.directory / name).unlink(missing_ok=True)

    def meta(self) -> dict | None:
        """The campaign's plan as :meth:`write_meta` stored it, or ``None`` where there is none."""
        path = self.directory / META
        if not path.is_file():
            return None
        try:
            meta = json.loads(path.read_text())
        except ValueError:
            raise ValueError(f"{path} is not a campaign's plan (not JSON): remove it, or name the problems") from None
        if not isinstance(meta, dict):
            raise ValueError(f"{path} is not a campaign's plan (a JSON object was expected)")
        return meta

    def write_meta(self, meta: dict):
        self.directory.mkdir(parents=True, exist_ok=True)
        _atomic_write(self.directory / META, lambda p: p.write_text(json.dumps(meta, indent=2)))

    def export(self, df: pd.DataFrame):
        """Write the table as parquet with a CSV beside it (each replaced atomically)."""
        self.directory.mkdir(parents=True, exist_ok=True)
        _atomic_write(self.directory / PARQUET, lambda p: df.to_parquet(p, index=False))
        _atomic_write(self.directory / CSV, lambda p: df.to_csv(p, index=False))


def _atomic_write(path: Path, write):
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


def load_results(path) -> pd.DataFrame:
    """Load stored result rows as the tidy table.

    Parameters
    ----------
    path : str or Path
        A campaign directory (its ``runs.jsonl``, else its parquet), or a
        ``.jsonl``, ``.parquet`` or ``.csv`` file.

    Returns
    -------
    pandas.DataFrame
        One row per run, the columns of :data:`COLUMNS`.

    Raises
    ------
    FileNotFoundError
        Nothing stored at ``path``.
    """
    path = Path(path)
    if path.is_dir():
        if (path / ROWS).exists():
            return frame(RunStore(path).rows())
        path = path / PARQUET
    if not path.exists():
        raise FileNotFoundError(f"no results at {path}")
    if path.suffix == ".jsonl":
        return frame(RunStore(path.parent).rows() if path.name == ROWS else
                     [json.loads(line) for line in path.read_text().splitlines() if line.strip()])
    if path.suffix == ".csv":
        return frame(pd.read_csv(path).to_dict("records"))
    return frame(pd.read_parquet(path).to_dict("records"))
