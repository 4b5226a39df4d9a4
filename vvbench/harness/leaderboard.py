"""The leaderboard: markdown and a static HTML page, from result rows alone.

One report, two renderings: :func:`report` builds a list of blocks
(headings, paragraphs, tables, figures) and :func:`to_markdown` and
:func:`to_html` render them, so the two files never disagree.
"""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

import pandas as pd

from vvbench.harness import plots
from vvbench.harness.baselines import load_best_known, load_paper
from vvbench.harness.registry import default_registry
from vvbench.harness.scoring import best_lower_bounds, flag_unsound, method_labels, probability_table, ranking

MARKDOWN = "leaderboard.md"
HTML = "leaderboard.html"
FIGURES = "figures"

_SHOWN = {"rank": "rank", "analyzer": "analyzer", "statuses": "runs", "lower_bound": "lower bound",
          "gap": "gap to best", "upper_bound": "certified ub", "tightness": "ub / best lb",
          "claimed": "claimed ub (not checked)",
          "wall_s": "wall s", "cpu_s": "cpu s", "evaluations": "evaluations"}


def report(df: pd.DataFrame, figures_dir: Path, baselines=None, benchmark_json=None, *,
           registry=None, problems=None, defaults: dict | None = None) -> list[tuple]:
    """The blocks of the leaderboard of ``df``: ``(kind, content)`` pairs.

    Parameters
    ----------
    df : pandas.DataFrame
        Result rows.
    figures_dir : Path
        Where the figures are written.
    baselines : path-like, optional
        Baselines directory (best known worst cases, the paper's results).
    benchmark_json : path-like, optional
        A pytest-benchmark JSON file whose timings get a table.
    registry : Registry, optional
        The plugins asked for their analyzers' figures
        (``vvbench_plot_result``); default: the installed ones.
    problems : mapping or iterable of problems, optional
        Problem objects for ids that :func:`vvbench.problem` does not know
        (see :func:`vvbench.harness.plots.problems_of`).
    defaults : dict, optional
        ``{analyzer name: params}``, by default those of the registry's
        analyzers: which settings a method's label shows (a method is an
        analyzer with its settings; :func:`vvbench.harness.scoring.method_labels`).
    """
    best_known = load_best_known(baselines)
    paper = load_paper(baselines)
    registry = registry or default_registry()
    defaults = _installed_defaults(registry) if defaults is None else defaults
    df = flag_unsound(df, best_known)
    table = ranking(df, best_known, defaults)
    df = df.assign(analyzer_name=df["analyzer"], analyzer=method_labels(df, defaults))
    best = best_lower_bounds(df, best_known)
    figures_dir.mkdir(parents=True, exist_ok=True)
    problems = plots.problems_of(df, problems)
    members = plots.member_bounds(df, problems)
    own = plots.analyzer_figures(df, figures_dir, registry.hook, problems)
    blocks = [("h1", "vvbench leaderboard"), ("p", _provenance(df))]
    blocks.append(("p", "Per problem, best first. *gap to best*: how far the best verified lower bound "
                        "of the method is below the best verified worst case known (0 = the best known). "
                        "*certified ub*: its best upper bound whose certificate a checker verified; "
                        "*ub / best lb*: that bound over the worst case (1 = exact). An upper bound "
                        "that no checker verified is shown apart, as *claimed*, with the reason, and "
                        "never ranked. Refuted lower bounds and unsound or rejected upper bounds score nothing. "
                        "Times are medians over repetitions."))
    for pid in sorted(set(df["problem"])):
        blocks.append(("h2", pid))
        entry = best_known.get(pid)
        if pid in best:
            # Within the verification tolerance, the same worst case: credit the baseline.
            src = "baselines" if entry and entry["value"] >= best[pid] * (1 - 1e-9) else "this campaign"
            blocks.append(("p", f"Best verified worst case known: **{best[pid]:.6g}** ({src})."))
        rows = table[table["problem"] == pid]
        rows = rows.assign(claimed=[_claimed(v, why) for v, why in zip(rows["claimed_upper_bound"],
                                                                        rows["claimed_why"])])
        rows = rows[list(_SHOWN)].rename(columns=_SHOWN)
        blocks.append(("table", rows))
        published = paper[paper["problem"] == pid] if "problem" in paper else paper.iloc[:0]
        if len(published):
            blocks.append(("h3", "Published in the paper"))
            blocks.append(("table", published.drop(columns=["problem"])))
        swept = members.loc[members["problem"] == pid, "parameter"].dropna().unique()
        if len(swept) == 1:
            name = f"{pid}_{swept[0]}".replace("/", "_").replace("@", "_").replace(":", "_") + ".png"
            bound = getattr(problems.get(pid), "bound", None)
            fig = plots.bounds_vs_parameter(members, pid, figures_dir / name, bound)
            if fig is not None:
                blocks.append(("figure", (fig, f"Bounds against {swept[0]} on {pid}")))
        mine = [(kind, content) for p, kind, content in own if p == pid]
        if mine:
            blocks.append(("h3", "The analyzers' own figures"))
            blocks += [("p", content) if kind == "note" else ("figure", content) for kind, content in mine]
    probs = probability_table(df)
    if len(probs):
        blocks.append(("h2", "Probability of violation"))
        blocks.append(("p", "Guaranteed intervals (branch and bound: P(bad boxes) <= P <= 1 - P(good boxes)) "
                            "and Monte Carlo confidence intervals, narrowest first. A guaranteed interval "
                            "that misses another run's interval on the same problem is flagged DISAGREES: "
                            "one of the two is wrong (or the sample is one of the few that miss)."))
        shown = probs.rename(columns={"lower": "P lower", "upper": "P upper", "wall_s": "wall s"})
        for c in ("P lower", "P upper", "width"):
            shown[c] = shown[c].map(lambda v: f"{v:.4%}")
        blocks.append(("table", shown))
    fig = plots.time_vs_tightness(table, figures_dir / "time_vs_tightness.png")
    if fig is not None:
        blocks += [("h2", "Time against tightness"), ("figure", (fig, "Time against tightness"))]
    failed = df[df["status"] != "ok"]
    if len(failed):
        blocks.append(("h2", "Runs that did not end ok"))
        shown = failed[["problem", "analyzer", "repetition", "status", "message"]].copy()
        shown["message"] = shown["message"].fillna("").map(lambda m: m.splitlines()[0][:160] if m else "")
        blocks.append(("table", shown))
    if benchmark_json:
        blocks += [("h2", "Timing runs (pytest-benchmark)"), ("table", benchmark_table(benchmark_json))]
    return blocks


def _claimed(value, why) -> str:
    """The cell of a bound that no checker verified: its value and why, never a bare number."""
    return "" if pd.isna(value) else f"{_cell(value)} ({why})"


def _installed_defaults(registry) -> dict:
    """``get_params()`` of each analyzer of ``registry`` built with its defaults (those that build)."""
    out = {}
    for name, info in registry.analyzers.items():
        try:
            out[name] = info.cls().get_params()
        except Exception:  # noqa: BLE001 - a broken analyzer: its labels fall back to the rows
            continue
    return out


def _provenance(df: pd.DataFrame) -> str:
    def one(col):
        vals = sorted(set(df[col].dropna().astype(str)))
        return ", ".join(vals) if vals else "?"

    return (f"{len(df)} runs; vvbench {one('vvbench_version')}, commit {one('git_commit')}; "
            f"Python {one('python')}, NumPy {one('numpy')}; machine {one('machine')}; "
            f"finished {df['finished_at'].min()} to {df['finished_at'].max()}.")


def benchmark_table(path) -> pd.DataFrame:
    """The timings of a saved ``pytest --benchmark-json`` file."""
    data = json.loads(Path(path).read_text())
    return pd.DataFrame([{"benchmark": b["fullname"].split("::")[-1], "mean s": b["stats"]["mean"],
                          "stddev s": b["stats"]["stddev"], "rounds": b["stats"]["rounds"]}
                         for b in data.get("benchmarks", [])])


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def to_markdown(blocks, base: Path) -> str:
    out = []
    for kind, content in blocks:
        if kind in ("h1", "h2", "h3"):
            out.append("#" * int(kind[1]) + " " + content)
        elif kind == "p":
            out.append(content)
        elif kind == "table":
            cols = list(content.columns)
            lines = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
            for _, row in content.iterrows():
                lines.append("| " + " | ".join(_cell(row[c]).replace("|", "\\|").replace("\n", " ")
                                               for c in cols) + " |")
            out.append("\n".join(lines))
        elif kind == "figure":
            path, alt = content
            out.append(f"![{alt}]({Path(path).relative_to(base).as_posix()})")
    return "\n\n".join(out) + "\n"


def to_html(blocks) -> str:
    """A self-contained page: the figures are embedded, so the file can be mailed or published."""
    body = []
    for kind, content in blocks:
        if kind in ("h1", "h2", "h3"):
            body.append(f"<{kind}>{html.escape(content)}</{kind}>")
        elif kind == "p":
            text = html.escape(content)
            for mark, tag in (("**", "b"), ("*", "i")):
                parts = text.split(mark)
                text = "".join(p if i % 2 == 0 else f"<{tag}>{p}</{tag}>" for i, p in enumerate(parts))
            body.append(f"<p>{text}</p>")
        elif kind == "table":
            cols = list(content.columns)
            head = "".join(f"<th>{html.escape(str(c))}</th>" for c in cols)
            rows = "".join("<tr>" + "".join(f"<td>{html.escape(_cell(r[c]))}</td>" for c in cols) + "</tr>"
                           for _, r in content.iterrows())
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
        elif kind == "figure":
            path, alt = content
            data = base64.b64encode(Path(path).read_bytes()).decode()
            body.append(f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'
                        f"<figcaption>{html.escape(alt)}</figcaption></figure>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}"
             "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f0f0f0}"
             "figure img{max-width:100%}")
    return (f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>vvbench leaderboard</title>"
            f"<style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")


def write_leaderboard(df: pd.DataFrame, out_dir="results", baselines=None, benchmark_json=None, *,
                      registry=None, problems=None, defaults: dict | None = None) -> dict:
    """Write ``leaderboard.md``, ``leaderboard.html`` and ``figures/`` under ``out_dir``.

    The arguments are those of :func:`report`.

    Returns
    -------
    dict
        ``{"markdown": path, "html": path}``.
    """
    out_dir = Path(out_dir)
    blocks = report(df, out_dir / FIGURES, baselines, benchmark_json, registry=registry, problems=problems,
                    defaults=defaults)
    md, page = out_dir / MARKDOWN, out_dir / HTML
    md.write_text(to_markdown(blocks, out_dir))
    page.write_text(to_html(blocks))
    return {"markdown": md, "html": page}
