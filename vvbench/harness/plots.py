"""The leaderboard's figures, drawn with matplotlib from the result rows alone.

The harness draws what every analyzer's rows have in common (bounds per
member of a family, time against tightness) and asks the plugins, through
the ``vvbench_plot_result`` hook, for the pictures of their own results
(:func:`analyzer_figures`).  Parameter names, units and display scales come
from the problems' :class:`vvbench.lft.Parameter` metadata.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display on a benchmark machine or in CI
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from vvbench.harness.result import MalformedResult, ProbabilityBounds, Result  # noqa: E402
from vvbench.harness.scoring import sound_upper_bound  # noqa: E402

_PNG = b"\x89PNG\r\n\x1a\n"
MEMBER_COLUMNS = ["problem", "analyzer", "member", "parameter", "label", "value", "shown", "lower", "upper"]


def problems_of(df: pd.DataFrame, problems=None) -> dict:
    """The problem object of every problem id of ``df``: ``{id: problem or None}``.

    Parameters
    ----------
    df : pandas.DataFrame
        Result rows.
    problems : mapping or iterable of problems, optional
        Problems to use as they are (``{id: problem}`` or objects with an
        ``id``), e.g. those of a campaign run on problem objects.  The other
        ids are rebuilt with :func:`vvbench.problem`; an id it does not know
        maps to ``None``.
    """
    if problems is None:
        given = {}
    elif isinstance(problems, dict):
        given = dict(problems)
    else:
        given = {p.id: p for p in problems}
    out = {}
    for pid in sorted(set(df["problem"].dropna())):
        if pid in given:
            out[pid] = given[pid]
            continue
        try:
            from vvbench.benchmark import problem

            out[pid] = problem(pid)
        except Exception:  # noqa: BLE001 - not a catalog id: the figures go without metadata
            out[pid] = None
    return out


def _parameter(problem, name: str):
    """The parameter ``name`` of ``problem`` (the full box of a family), or None."""
    for p in getattr(problem, "parameters", ()) or ():
        if getattr(p, "name", None) == name:
            return p
    return None


def _shown(param, name: str, value: float) -> tuple[float, str]:
    """``(display value, axis label)``; without display metadata the physical value and the name."""
    if param is not None and hasattr(param, "display") and hasattr(param, "label"):
        return float(param.display(value)), param.label
    unit = getattr(param, "unit", "") if param is not None else ""
    return float(value), f"{name} [{unit}]" if unit else name


def _swept(fixed: list[dict]) -> str | None:
    """The one fixed parameter whose value changes from member to member (a single one if none changes)."""
    names = sorted({k for f in fixed for k in f})
    varying = [n for n in names if len({f.get(n) for f in fixed}) > 1]
    if len(varying) == 1:
        return varying[0]
    return names[0] if len(names) == 1 and not varying else None


def member_bounds(df: pd.DataFrame, problems=None) -> pd.DataFrame:
    """Per-member bounds of the ``ok`` rows of family problems.

    Parameters
    ----------
    df : pandas.DataFrame
        Result rows.
    problems : mapping or iterable of problems, optional
        See :func:`problems_of`.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`MEMBER_COLUMNS`: ``parameter`` is the family's swept
        parameter (the member's fixed parameter that varies across the
        members; missing when there is none, or several), ``value`` its
        physical value, ``shown`` and ``label`` its display value and axis
        label from the :class:`~vvbench.lft.Parameter` metadata; ``lower``
        the verified lower bound, ``upper`` the sound upper bound (else NaN).
    """
    problems = problems_of(df, problems)
    lines = []
    ok = df[df["status"] == "ok"]
    sound = sound_upper_bound(df)
    for i, row in ok.iterrows():
        if pd.isna(row["members"]):
            continue
        members = json.loads(row["members"])
        name = _swept([m.get("fixed", {}) or {} for m in members.values()])
        param = _parameter(problems.get(row["problem"]), name) if name else None
        for key, m in members.items():
            value = (m.get("fixed", {}) or {}).get(name) if name else None
            shown, label = _shown(param, name, value) if value is not None else (math.nan, None)
            lines.append({
                "problem": row["problem"], "analyzer": row["analyzer"], "member": key,
                "parameter": name if value is not None else None, "label": label,
                "value": math.nan if value is None else float(value), "shown": shown,
                "lower": m["lower_bound"] if m.get("lower_bound_verified") else math.nan,
                "upper": m["upper_bound"] if m.get("upper_bound") is not None and not pd.isna(sound[i]) else math.nan,
            })
    return pd.DataFrame(lines, columns=MEMBER_COLUMNS)


#: Methods drawn in one bounds figure (the best by the ranking); the others get a small-multiples figure.
MAX_METHODS = 3


def _best_per_member(m: pd.DataFrame, name: str) -> pd.DataFrame:
    """One method's bounds per member, best over its repetitions: the largest verified lower bound,
    the smallest sound upper bound (columns ``shown``, ``lower``, ``upper``)."""
    g = m[m["analyzer"] == name]
    return g.groupby("shown").agg(lower=("lower", "max"), upper=("upper", "min")).reset_index()


def _finished(g: pd.DataFrame) -> pd.Series:
    """Per member of one method: whether its run finished it (a method that bounds from above
    finished the members it certified; one that never does, every member it has a bound of)."""
    if g["upper"].notna().any():
        return g["upper"].notna()
    return g["lower"].notna()


def quantity(problem) -> str:
    """What a bound of ``problem`` (a problem object, or ``None``) bounds, for an axis label."""
    return "worst-case H2 norm" if getattr(problem, "norm", None) == "h2" else "worst-case gain"


def bounds_figure(members: pd.DataFrame, problem: str, bound: float | None = None,
                  methods=None, ylabel: str = "worst-case gain") -> Figure | None:
    """Lower and upper bounds per member against the swept parameter of a family (the paper's mu-bound figures).

    Parameters
    ----------
    members : pandas.DataFrame
        :func:`member_bounds` of the result rows.
    problem : str
        Id of the family problem.
    bound : float, optional
        The requirement's bound, drawn as a horizontal line.
    methods : sequence of str, optional
        The methods to draw, in this order (default: every one, by name).
    ylabel : str
        What the bounds bound (:func:`quantity`).

    Returns
    -------
    matplotlib.figure.Figure or None
        Best over repetitions at each member (the largest verified lower
        bound, the smallest sound upper bound) against the parameter in its
        display unit, the x label from its metadata: the lower bound as a
        solid line, the certified upper bound dashed, the band between them
        shaded; a member the method's run did not finish (no certified upper
        bound where the method certifies others) is drawn hollow and left
        out of the lines, so that a budget running out is not read as a
        result.  ``None`` when ``problem`` has no per-member bounds along a
        single parameter.
    """
    m = members[(members["problem"] == problem) & members["shown"].notna()]
    if m.empty or m["parameter"].nunique() != 1:
        return None
    names = sorted(set(m["analyzer"])) if methods is None else [x for x in methods if x in set(m["analyzer"])]
    if not names:
        return None
    fig = Figure(figsize=(7, 3.8))
    ax = fig.subplots()
    for k, name in enumerate(names):
        g = _best_per_member(m, name)
        done = _finished(g)
        color = f"C{k}"
        z = 2 + len(names) - k  # the best-ranked method on top where two draw the same values
        f = g[done]
        if f["lower"].notna().any():
            ax.plot(f["shown"], f["lower"], "o-", ms=2.5, lw=1.2, color=color, zorder=z,
                    label=f"{name}: verified lower")
        if f["upper"].notna().any():
            ax.plot(f["shown"], f["upper"], "s--", ms=2.5, lw=1.0, color=color, zorder=z,
                    label=f"{name}: certified upper")
            both = f[f["lower"].notna() & f["upper"].notna()]
            ax.fill_between(both["shown"], both["lower"], both["upper"], color=color, alpha=0.15, lw=0)
        u = g[~done & g["lower"].notna()]
        if len(u):
            ax.plot(u["shown"], u["lower"], "o", ms=4, mfc="none", color=color,
                    label=f"{name}: not finished ({len(u)} of {len(g)})")
    if bound is not None:
        ax.axhline(bound, color="k", lw=0.8, ls=":", label="requirement")
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    ax.set_xlabel(m["label"].iloc[0])
    ax.set_ylabel(ylabel)
    ax.set_title(problem)
    ax.grid(alpha=0.3)
    _legend_below(fig, ax)  # inside the axes, the methods' long labels hid the bounds
    return fig


#: Labels longer than this (a method with its settings) get a legend of one column.
LONG_LABEL = 45


def _long_labels(ax) -> bool:
    """Whether a label of ``ax``'s legend is longer than :data:`LONG_LABEL`."""
    return max((len(t) for t in ax.get_legend_handles_labels()[1]), default=0) >= LONG_LABEL


def _legend_below(fig, ax):
    """The legend of ``ax`` under everything else of ``fig`` (the constrained layout makes room for
    it below the axis label), in two columns unless a label is long."""
    handles, labels = ax.get_legend_handles_labels()
    fig.set_layout_engine("constrained")
    fig.legend(handles, labels, fontsize=7, ncol=1 if _long_labels(ax) else 2, loc="outside lower center",
               frameon=False)


def small_multiples(members: pd.DataFrame, problem: str, methods, path: Path, bound: float | None = None) -> Path | None:
    """One small panel per method of ``methods`` (those the main bounds figure leaves out), on a
    shared axis, written as a PNG at ``path``; ``None`` when there is nothing to draw."""
    m = members[(members["problem"] == problem) & members["shown"].notna()]
    names = [x for x in methods if x in set(m["analyzer"])]
    if not names:
        return None
    cols = min(3, len(names))
    rows = -(-len(names) // cols)
    fig = Figure(figsize=(3.2 * cols, 2.4 * rows))
    axes = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False)
    for ax, name in zip(axes.flat, names):
        g = _best_per_member(m, name)
        done = _finished(g)
        ax.plot(g.loc[done, "shown"], g.loc[done, "lower"], "o-", ms=1.5, lw=0.8, color="C0")
        if g["upper"].notna().any():
            ax.plot(g.loc[done, "shown"], g.loc[done, "upper"], "--", lw=0.8, color="C1")
        if (~done).any():
            ax.plot(g.loc[~done, "shown"], g.loc[~done, "lower"], "o", ms=3, mfc="none", color="C0")
        if bound is not None:
            ax.axhline(bound, color="k", lw=0.6, ls=":")
        ax.set_title(name, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    fig.supxlabel(m["label"].iloc[0], fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def bounds_caption(members: pd.DataFrame, problem: str, methods, parameter: str, left_out=(),
                   size: int | None = None) -> str:
    """What :func:`bounds_figure` compares, with how many members each method finished.

    ``size``: the family's number of members (what a method's count is out of); without it, the
    most members any method has a result for.
    """
    m = members[members["problem"] == problem]
    total = size if size is not None else int(m.groupby("analyzer")["member"].nunique().max() if len(m) else 0)
    parts = []
    for name in methods:
        g = _best_per_member(m, name)
        parts.append(f"{name} ({int(_finished(g).sum())} of {total} members finished)")
    text = (f"Bounds against {parameter} on {problem}: per member, the verified lower bound (solid) and the "
            f"certified upper bound (dashed, the band between shaded) of the best methods by the ranking: "
            + ", ".join(parts) + ". Hollow markers: members a run has a lower bound of but did not finish "
            "(its budget ran out); members it has no result for are not drawn.")
    if len(left_out):
        text += " The other methods are in the small multiples below: " + ", ".join(left_out) + "."
    return text


def bounds_vs_parameter(members: pd.DataFrame, problem: str, path: Path, bound: float | None = None,
                        methods=None, ylabel: str = "worst-case gain") -> Path | None:
    """Write :func:`bounds_figure` as a PNG at ``path``; ``None`` (nothing written) when there is no figure."""
    fig = bounds_figure(members, problem, bound, methods, ylabel)
    if fig is None:
        return None
    fig.savefig(path, dpi=110)
    return path


def time_vs_tightness(ranking: pd.DataFrame, path: Path, title: str | None = None) -> Path | None:
    """Median wall time against tightness (ub / best lb) or gap (lower-bound methods), one point per
    method and kind of bound; ``ranking`` is that of one problem (or several, drawn together)."""
    r = ranking[ranking["wall_s"].notna() & (ranking["tightness"].notna() | ranking["gap"].notna())]
    if r.empty:
        return None
    fig, ax = plt.subplots(figsize=(8.5, 3.8))
    if title:
        ax.set_title(title)
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    for k, (name, g) in enumerate(r.groupby("analyzer")):
        tight, low = g["tightness"].notna(), g["gap"].notna()
        if tight.any():
            ax.scatter(g.loc[tight, "wall_s"], g.loc[tight, "tightness"], marker="s", color=f"C{k}",
                       label=f"{name}: certified upper / best lower")
        if low.any():
            ax.scatter(g.loc[low, "wall_s"], 1 - g.loc[low, "gap"], marker="o", color=f"C{k}",
                       label=f"{name}: lower / best lower")
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.set_xscale("log")
    lo, hi = float(r["wall_s"].min()), float(r["wall_s"].max())
    if lo > 0 and hi / lo < 10:
        # times within a factor of a few (equal budgets): a log axis that spans only them labels
        # its minor ticks at 1e-3 spacing, on top of each other; a wider span labels a few
        ax.set_xlim(lo / 1.8, hi * 1.8)
    ax.set_xlabel("median wall time per run [s]")
    ax.set_ylabel("bound / best verified worst case")
    ax.grid(alpha=0.3, which="both")
    if not _long_labels(ax):
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))  # beside the points, not on them
        fig.tight_layout()
    else:  # beside, long labels leave the axes too narrow for their tick labels
        _legend_below(fig, ax)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _number(v):
    return None if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)) else float(v)


def row_result(row) -> Result:
    """The :class:`vvbench.Result` a stored result row records (a dict or a pandas row).

    The row keeps the verified form of a result: the bounds, the witness,
    the certificate, the probability bounds (their distribution is not
    stored: ``"uniform"``), the evaluations, the row's message lines as
    messages, and per member its bounds and witness.

    Raises
    ------
    MalformedResult
        A row whose fields do not make a valid result.
    """
    def text(col):
        v = row.get(col) if hasattr(row, "get") else None
        return None if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)) else v

    def load(col):
        v = text(col)
        return None if v is None else json.loads(v)

    members = {}
    for key, m in (load("members") or {}).items():
        lb = m.get("lower_bound") if m.get("witness") is not None else None
        members[key] = {"lower_bound": lb, "witness": m.get("witness") if lb is not None else None,
                        "upper_bound": m.get("upper_bound")}
    lower, upper = _number(text("probability_lower")), _number(text("probability_upper"))
    probability = None
    if lower is not None and upper is not None:
        probability = vars(ProbabilityBounds(lower, upper, _number(text("probability_confidence"))))
    witness = load("witness")
    lb = _number(text("lower_bound")) if witness is not None else None
    evaluations = text("evaluations")
    return Result.from_dict({
        "lower_bound": lb, "witness": witness if lb is not None else None,
        "upper_bound": _number(text("upper_bound")), "certificate": load("certificate"),
        "probability": probability, "evaluations": 0 if evaluations is None else int(evaluations),
        "messages": (text("message") or "").splitlines(), "members": members,
    })


def _is_png(path: Path) -> bool:
    if not path.is_file():
        return False
    with path.open("rb") as fh:
        return fh.read(len(_PNG)) == _PNG


def file_name(*parts) -> str:
    """A figure's file name from its parts (``"req2/grid72@optimal", "theta"`` -> ``req2_grid72_optimal_theta.png``)."""
    return "_".join(str(p) for p in parts).replace("/", "_").replace("@", "_").replace(":", "_") + ".png"


def analyzer_figures(df: pd.DataFrame, figures_dir: Path, hook, problems=None) -> list[tuple]:
    """The analyzers' own figures of the ``ok`` rows, through the ``vvbench_plot_result`` hook.

    Every implementation of the hook is asked about every ``ok`` row, one at
    a time, so that one that raises costs only its own figure.  The first
    figure of a row is ``<problem>_<analyzer>_<repetition>.png``; an
    implementation asked after a figure of the row was taken gets the next
    name (``..._2.png``), so that it cannot overwrite it.

    Parameters
    ----------
    df : pandas.DataFrame
        Result rows (``analyzer``: the method's label; ``analyzer_name``, if
        present, the analyzer's own name, which the hook is given).
    figures_dir : Path
        Where the figures are written (one file name per row).
    hook : pluggy hook relay
        ``registry.hook`` of the loaded plugins.
    problems : mapping or iterable of problems, optional
        See :func:`problems_of`.

    Returns
    -------
    list of (str, str, object)
        ``(problem id, "figure", (path, caption))`` or ``(problem id, "note",
        one line)``, in the order of problem, analyzer and repetition.
    """
    problems = problems_of(df, problems)
    impls = hook.vvbench_plot_result.get_hookimpls()
    out = []
    if not impls:
        return out
    root = Path(figures_dir).resolve()
    ok = df[df["status"] == "ok"].sort_values(["problem", "analyzer", "repetition"])
    for _, row in ok.iterrows():
        pid, name, rep = row["problem"], row["analyzer"], int(row["repetition"])
        what = f"{name} on {pid}, repetition {rep}"
        try:
            result = row_result(row)
        except (MalformedResult, ValueError) as exc:
            out.append((pid, "note", f"No figure of {what}: its row is not a valid result ({exc})."))
            continue
        stem = file_name(pid, name, rep)[:-4]
        seen = set()
        for impl in impls:
            # a fresh name once a figure is taken: a second plugin cannot overwrite the first's
            path = Path(figures_dir) / (f"{stem}.png" if not seen else f"{stem}_{len(seen) + 1}.png")
            plugin = getattr(impl.plugin, "__name__", None) or type(impl.plugin).__qualname__
            # the hook is asked by the analyzer's own name, not by its label with settings
            args = {"problem": problems.get(pid), "analyzer": row.get("analyzer_name", name), "result": result,
                    "path": path}
            try:
                got = impl.function(**{a: args[a] for a in impl.argnames})
            except Exception as exc:  # noqa: BLE001 - a plugin's failure costs only its figure
                first = (str(exc).splitlines() or [""])[0][:160]
                out.append((pid, "note", f"No figure of {what}: plugin {plugin} raised "
                                         f"{type(exc).__name__}: {first}"))
                continue
            if got is None:
                continue
            fig = Path(got).resolve()
            if fig in seen or root not in fig.parents or not _is_png(fig):
                out.append((pid, "note", f"No figure of {what}: plugin {plugin} returned {str(got)!r}, "
                                         f"not a PNG file in {figures_dir}"))
                continue
            seen.add(fig)
            caption = f"{what} (drawn by plugin {plugin})"
            out.append((pid, "figure", (Path(figures_dir) / fig.relative_to(root), caption)))
    return out
