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
import re
from pathlib import Path

import pandas as pd

from vvbench.harness import plots
from vvbench.harness.families import roll_up
from vvbench.harness.baselines import load_best_known, load_paper
from vvbench.harness.registry import default_registry
from vvbench.harness.store import COLUMNS, frame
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
    missing = [c for c in COLUMNS if c not in df.columns]
    if missing:  # rows of an older vvbench: what they lack is shown empty, and said so
        df = frame(df.to_dict("records"))
    best_known = load_best_known(baselines)
    paper = load_paper(baselines)
    registry = registry or default_registry()
    defaults = _installed_defaults(registry) if defaults is None else defaults
    runs = len(df)
    # members' bounds judged on their own rows first: a family's row meets only its members' lower bounds
    df = flag_unsound(roll_up(flag_unsound(df, best_known)), best_known)
    table = ranking(df, best_known, defaults)
    df = df.assign(analyzer_name=df["analyzer"], analyzer=method_labels(df, defaults))
    best = best_lower_bounds(df, best_known)
    figures_dir.mkdir(parents=True, exist_ok=True)
    problems = plots.problems_of(df, problems)
    members = plots.member_bounds(df, problems)
    own = plots.analyzer_figures(df, figures_dir, registry.hook, problems)
    probs = probability_table(df)
    blocks = [("h1", "vvbench leaderboard"), ("p", _provenance(df, runs))]
    if missing:
        blocks.append(("p", f"These rows lack the columns {', '.join(missing)} (written by an older vvbench): "
                            "what depends on them is left empty."))
    blocks += _summary_blocks(table, probs, paper, members)
    blocks.append(("h2", "Per problem"))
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
            blocks.append(("p", f"Best verified worst case known: **{_sig(best[pid])}** ({src})."))
        rows = table[table["problem"] == pid]
        rows = rows.assign(claimed=[_claimed(v, why) for v, why in zip(rows["claimed_upper_bound"],
                                                                        rows["claimed_why"])])
        rows = _readable(rows[list(_SHOWN)]).rename(columns=_SHOWN)
        blocks.append(("table", rows))
        published = paper[paper["problem"] == pid] if "problem" in paper else paper.iloc[:0]
        if len(published):
            blocks.append(("h3", "Published in the paper"))
            machines = sorted(set(published["machine"].dropna().astype(str)))
            if machines:
                blocks.append(("p", f"On {'; '.join(machines)}; not verified (rounded witnesses), not scored."))
            blocks.append(("list", [_paper_sentence(r) for _, r in published.iterrows()]))
        swept = members.loc[members["problem"] == pid, "parameter"].dropna().unique()
        if len(swept) == 1:
            name = plots.file_name(pid, swept[0])
            bound = getattr(problems.get(pid), "bound", None)
            with_members = set(members.loc[members["problem"] == pid, "analyzer"])
            order = [a for a in table.loc[table["problem"] == pid, "analyzer"] if a in with_members]
            shown = order[:plots.MAX_METHODS]
            fig = plots.bounds_vs_parameter(members, pid, figures_dir / name, bound, methods=shown,
                                            ylabel=plots.quantity(problems.get(pid)))
            if fig is not None:
                rest = order[plots.MAX_METHODS:]
                family = getattr(problems.get(pid), "members", None)
                blocks.append(("figure", (fig, plots.bounds_caption(members, pid, shown, swept[0], left_out=rest,
                                                                    size=len(family) if family else None))))
                small = plots.small_multiples(members, pid, rest, figures_dir / name.replace(".png", "_others.png"),
                                              bound)
                if small is not None:
                    blocks.append(("figure", (small, f"The other methods on {pid}, one panel each: verified lower "
                                                     "bound (solid), certified upper bound (dashed), unfinished "
                                                     "members hollow.")))
        fig = plots.time_vs_tightness(table[table["problem"] == pid], figures_dir / plots.file_name(pid, "time"), pid)
        if fig is not None:
            blocks.append(("figure", (fig, f"Time against tightness on {pid}: each method's median wall time "
                                           "against its best bound over the best verified worst case (squares: "
                                           "certified upper bounds, circles: verified lower bounds; 1 is exact).")))
        mine = [(kind, content) for p, kind, content in own if p == pid]
        if mine:
            blocks.append(("h3", "The analyzers' own figures"))
            blocks += [("p", content) if kind == "note" else ("figure", content) for kind, content in mine]
    if len(probs):
        blocks.append(("h2", "Probability of violation"))
        blocks.append(("p", "Guaranteed intervals (branch and bound: P(bad boxes) <= P <= 1 - P(good boxes)) "
                            "and Monte Carlo confidence intervals, narrowest first, each for the distribution "
                            "of the parameters it states. A guaranteed interval that misses another run's "
                            "interval of the same problem and the same distribution is flagged DISAGREES: "
                            "one of the two is wrong (or the sample is one of the few that miss). Intervals "
                            "of different distributions bound different probabilities and are not compared."))
        shown = probs.rename(columns={"lower": "P lower", "upper": "P upper", "wall_s": "wall s"})
        for c in ("P lower", "P upper", "width"):
            shown[c] = shown[c].map(_percent)
        shown["wall s"] = shown["wall s"].map(_seconds)
        blocks.append(("table", shown))
    failed = df[df["status"] != "ok"]
    if len(failed):
        blocks.append(("h2", "Runs that did not end ok"))
        shown = failed[["problem", "analyzer", "repetition", "status", "message"]].copy()
        shown["message"] = shown["message"].fillna("").map(lambda m: m.splitlines()[0][:160] if m else "")
        blocks.append(("table", shown))
    if benchmark_json:
        blocks += [("h2", "Timing runs (pytest-benchmark)"), ("table", benchmark_table(benchmark_json))]
    return blocks


def _fastest_best(g: pd.DataFrame, column: str, largest: bool):
    """The row of ``g`` with the best ``column`` (largest or smallest), the fastest of those that tie
    with it (the same value to 1e-12: methods that found the same worst case); ``None`` if none has one."""
    values = g[column]
    if not values.notna().any():
        return None
    best = values.max() if largest else values.min()
    tied = g[(values - best).abs() <= 1e-12 * abs(best)]
    return tied.loc[tied["wall_s"].fillna(math.inf).idxmin()]


# ------------------------------------------------------------------ readable numbers ----

def _sig(v, digits: int = 7) -> str:
    """A bound with the digits that tell it from its neighbours (1.000197 and 0.9999, not 1.0002 twice)."""
    return "" if v is None or pd.isna(v) else f"{float(v):.{digits}g}"


def _seconds(v) -> str:
    """A time with 3 significant digits: 26.5, 0.0123, 1230."""
    if v is None or pd.isna(v):
        return ""
    v = float(v)
    return f"{v:.3g}" if abs(v) < 1e3 else f"{v:.0f}"


def _percent(v, digits: int = 4) -> str:
    """A share as a percentage with ``digits`` significant digits (0 as 0 %)."""
    if v is None or pd.isna(v):
        return ""
    v = float(v) * 100
    return "0 %" if v == 0 else f"{v:.{digits}g} %"


def _readable(rows: pd.DataFrame) -> pd.DataFrame:
    """The ranking's cells as strings: bounds to 7 significant digits, the gap as a percentage, the
    ratio to 6 decimals, times to 3 significant digits, evaluations as integers."""
    out = rows.copy()
    for c in ("lower_bound", "upper_bound"):
        if c in out:
            out[c] = out[c].map(_sig)
    if "gap" in out:
        out["gap"] = out["gap"].map(lambda v: _percent(v, 3))
    if "tightness" in out:
        out["tightness"] = out["tightness"].map(lambda v: "" if pd.isna(v) else f"{float(v):.6f}")
    for c in ("wall_s", "cpu_s"):
        if c in out:
            out[c] = out[c].map(_seconds)
    if "evaluations" in out:
        out["evaluations"] = out["evaluations"].map(lambda v: "" if pd.isna(v) else f"{int(round(float(v)))}")
    return out


_QUANTITIES = {"lower_bound": "lower bound", "upper_bound": "upper bound",
               "probability_upper": "P(violation) below", "probability_interval": "P(violation) interval from"}


def _paper_sentence(r) -> str:
    """One published result as a sentence: tool, what it gave, in how long, where in the paper."""
    tool = str(r.get("tool") or "the paper")
    q = str(r.get("quantity") or "note")
    value, t = r.get("value"), r.get("time_s")
    note = "" if pd.isna(r.get("note")) else str(r.get("note"))
    parts = []
    if q in ("probability_upper", "probability_interval") and not pd.isna(value):
        parts.append(f"{_QUANTITIES[q]} {_percent(value, 3)}")
    elif q in _QUANTITIES and not pd.isna(value):
        parts.append(f"{_QUANTITIES[q]} {_sig(value, 6)}")
    if not pd.isna(r.get("frequency_rad_s")):
        parts.append(f"at {_sig(r['frequency_rad_s'], 6)} rad/s")
    if not pd.isna(r.get("theta_deg")):
        parts.append(f"theta {_sig(r['theta_deg'], 4)} deg")
    if not pd.isna(t):
        parts.append(f"in {_seconds(t)} s")
    text = f"{tool}: " + (" ".join(parts) if parts else "")
    if note:
        text += ("; " if parts else "") + note
    where = "" if pd.isna(r.get("table")) else str(r.get("table"))
    return text + (f" ({where})." if where else ".")


# ------------------------------------------------------------------ the summary ----

def _method_cell(value, method, wall) -> str:
    return "" if pd.isna(value) else f"{_sig(value)} ({method}, {_seconds(wall)} s)"


def summary_table(table: pd.DataFrame, paper: pd.DataFrame, members: pd.DataFrame | None = None) -> pd.DataFrame:
    """One line per problem: the best verified lower bound and the best certified upper bound (each
    with its method and time), their gap, and the paper's published results for the same problem.

    ``table`` is :func:`vvbench.harness.scoring.ranking`; ``paper`` the published rows
    (:func:`vvbench.harness.baselines.load_paper`); ``members`` the per-member bounds
    (:func:`vvbench.harness.plots.member_bounds`), for "k of n members certified" where a
    family has no bound of its own.  The time ratio compares our time of the best bound of a
    kind with the paper's for the same kind: across machines (a 2 GHz laptop, MATLAB, there).
    """
    lines = []
    for pid, g in table.groupby("problem", sort=True):
        lb, ub = _fastest_best(g, "lower_bound", largest=True), _fastest_best(g, "upper_bound", largest=False)
        pub = paper[paper["problem"] == pid] if "problem" in paper else paper.iloc[:0]
        ub_cell = _method_cell(ub["upper_bound"], ub["analyzer"], ub["wall_s"]) if ub is not None else ""
        claimed = g[g["claimed_upper_bound"].notna()]
        if ub is None and len(claimed):
            c = claimed.loc[claimed["claimed_upper_bound"].idxmin()]
            ub_cell = f"none certified (claimed {_sig(c['claimed_upper_bound'])} by {c['analyzer']}: {c['claimed_why']})"
        elif ub is None and members is not None and len(members):
            m = members[members["problem"] == pid]
            if len(m):
                best = m.groupby(["analyzer", "member"])["upper"].min().notna().groupby("analyzer").agg(["sum", "size"])
                k, n = best["sum"].max(), best["size"].max()
                if k:
                    ub_cell = f"none for the family ({k} of {n} members certified)"
        gap = (ub["upper_bound"] / lb["lower_bound"] - 1) if ub is not None and lb is not None else math.nan
        ratio = ""
        for ours, quantity in ((ub, "upper_bound"), (lb, "lower_bound")):
            timed = pub[(pub["quantity"] == quantity) & pub["time_s"].notna()] if len(pub) else pub
            if ours is not None and len(timed):
                theirs = timed.loc[timed["time_s"].idxmin()]
                ratio = (f"{ours['wall_s'] / float(theirs['time_s']):.3g} ({quantity.replace('_', ' ')}, "
                         f"vs {theirs['tool']})")
                break
        lines.append({
            "problem": pid,
            "best verified lb": _method_cell(lb["lower_bound"], lb["analyzer"], lb["wall_s"]) if lb is not None else "",
            "best certified ub": ub_cell or "none",
            "ub / lb - 1": _percent(gap, 3),
            "paper": " ".join(_paper_sentence(r) for _, r in pub.iterrows()) if len(pub) else "",
            "time ours / paper (across machines)": ratio,
        })
    return pd.DataFrame(lines, columns=["problem", "best verified lb", "best certified ub", "ub / lb - 1",
                                        "paper", "time ours / paper (across machines)"])


def probability_summary(probs: pd.DataFrame, paper: pd.DataFrame) -> pd.DataFrame:
    """Per problem and distribution: the narrowest guaranteed interval, the narrowest Monte Carlo
    interval of the same distribution, and the paper's published probabilities for the problem."""
    lines = []
    if not len(probs):
        return pd.DataFrame(lines)
    for (pid, dist), g in probs.groupby(["problem", "distribution"], sort=True):
        guar = g[g["kind"] == "guaranteed"].sort_values("width")
        mc = g[g["kind"] != "guaranteed"].sort_values("width")
        # the paper's probabilities are for the uniform distribution
        pub = paper[(paper["problem"] == pid) & paper["quantity"].astype(str).str.startswith("probability")] \
            if "problem" in paper and dist == "uniform" else paper.iloc[:0]

        def cell(t):
            if not len(t):
                return ""
            r = t.iloc[0]
            return f"[{_percent(r['lower'])}, {_percent(r['upper'])}] ({r['analyzer']}, {_seconds(r['wall_s'])} s)"

        lines.append({"problem": pid, "distribution": dist, "narrowest guaranteed": cell(guar) or "none",
                      "Monte Carlo (same distribution)": cell(mc) or "none",
                      "paper": " ".join(_paper_sentence(r) for _, r in pub.iterrows())})
    return pd.DataFrame(lines)


def _summary_blocks(table, probs, paper, members) -> list[tuple]:
    blocks = [("h2", "Summary"),
              ("p", "Per problem: the best verified lower bound and the best certified upper bound of this "
                    "campaign, each with its method and wall time, their gap, and the paper's published results "
                    "(MATLAB on a 2 GHz laptop: a ratio of times is across machines). A family's upper bound "
                    "counts only when every member is certified."),
              ("table", summary_table(table, paper, members))]
    ps = probability_summary(probs, paper)
    if len(ps):
        blocks += [("p", "Probability of violation: the narrowest guaranteed interval and Monte Carlo interval "
                         "per problem and distribution, beside the paper's (STOWAT, uniform distribution)."),
                   ("table", ps)]
    return blocks


def _claimed(value, why) -> str:
    """The cell of a bound that no checker verified: its value and why, never a bare number."""
    return "" if pd.isna(value) else f"{_sig(value)} ({why})"


def _installed_defaults(registry) -> dict:
    """``get_params()`` of each analyzer of ``registry`` built with its defaults (those that build)."""
    out = {}
    for name, info in registry.analyzers.items():
        try:
            out[name] = info.cls().get_params()
        except Exception:  # noqa: BLE001 - a broken analyzer: its labels fall back to the rows
            continue
    return out


def _provenance(df: pd.DataFrame, runs: int) -> str:
    def one(col):
        vals = sorted({v.strip() for text in df[col].dropna().astype(str) for v in text.split(",")})
        return ", ".join(vals) if vals else "?"

    return (f"{runs} runs; vvbench {one('vvbench_version')}, commit {one('git_commit')}; "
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
        elif kind == "list":
            out.append("\n".join(f"- {item}" for item in content))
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
        elif kind == "list":
            body.append("<ul>" + "".join(f"<li>{html.escape(item)}</li>" for item in content) + "</ul>")
        elif kind == "table":
            cols = list(content.columns)
            head = "".join(f"<th>{html.escape(str(c))}</th>" for c in cols)
            rows = "".join("<tr>" + "".join(f"<td>{_breakable(html.escape(_cell(r[c])))}</td>" for c in cols)
                           + "</tr>" for _, r in content.iterrows())
            # the summaries' cells are sentences and intervals: read left to right
            cls = ' class="summary"' if cols[:1] == ["problem"] and "paper" in cols else ""
            body.append(f"<table{cls}><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
        elif kind == "figure":
            path, alt = content
            data = base64.b64encode(Path(path).read_bytes()).decode()
            body.append(f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'
                        f"<figcaption>{html.escape(alt)}</figcaption></figure>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}"
             "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f0f0f0}"
             "table.summary td{text-align:left;vertical-align:top}"
             "figure img{max-width:100%}")
    # once loaded, the page records how many of its figures a browser decoded (body data-figures="k/n"):
    # what a check in a real browser reads back
    check = ("<script>window.addEventListener('load',function(){var im=Array.prototype.slice.call(document.images);"
             "document.body.setAttribute('data-figures',im.filter(function(i){return i.complete&&i.naturalWidth>0;})"
             ".length+'/'+im.length);});</script>")
    return (f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>vvbench leaderboard</title>"
            f"<style>{style}</style></head><body>\n" + "\n".join(body) + f"\n{check}\n</body></html>\n")


def _breakable(text: str) -> str:
    """``text`` (escaped HTML) with a line-break opportunity after each comma or ``[`` inside a word.

    An analyzer's label with its settings (``h2-bound[max_boxes=256,route=dissipation,...]``) has
    no space: unbroken, it sets its column's least width, and the browser squeezes the sentences
    beside it into columns a word wide (rows a screen tall)."""
    return re.sub(r"([,\[])(?=\S)", r"\1<wbr>", text)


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
