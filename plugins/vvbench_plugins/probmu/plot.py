"""The picture of a ``prob-mu`` run, drawn from its ``"prob-boxes"`` certificate alone.

Private to prob-mu: the leaderboard reaches it through prob-mu's
``vvbench_plot_result`` hook.  The picture is the one of Thai, Roos and
Biannic ("Probabilistic mu-analysis for stability and H-infinity
performance", ACC 2019, the partition figures): the leaf boxes of the
branch and bound on two parameters, and the guaranteed interval
``[P(bad boxes), 1 - P(good boxes)]`` as it narrows.
"""

from __future__ import annotations

import math

from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

#: Face colour of a leaf box by its status.
COLOURS = {"good": "tab:green", "bad": "tab:red", "undecided": "0.6"}


def _certificate(obj) -> dict:
    """The ``prob-boxes`` certificate of a Result, of a Result's dict, or the certificate itself (the
    one inside a ``"folded"`` certificate)."""
    cert = getattr(obj, "certificate", obj)
    if isinstance(cert, dict) and "certificate" in cert and "kind" not in cert:
        cert = cert["certificate"]
    if isinstance(cert, dict) and cert.get("kind") == "folded":  # the boxes of the folded problem
        cert = cert.get("certificate")
    if not isinstance(cert, dict) or cert.get("kind") != "prob-boxes":
        kind = cert.get("kind") if isinstance(cert, dict) else type(cert).__name__
        raise ValueError(f"need a prob-mu Result or its 'prob-boxes' certificate, got {kind!r}")
    return cert


def most_split(cert: dict, count: int = 2) -> tuple[str, ...]:
    """The ``count`` parameters the boxes were split along the most.

    A split halves a box along one parameter, so ``log2(full width / box
    width)`` counts the splits of a box along it; summed over the leaves.
    """
    names = cert["parameters"]
    full = [hi - lo for lo, hi in cert["ranges"]]
    splits = [sum(math.log2(full[j] / max(b[1][j] - b[0][j], 1e-300)) for b in cert["boxes"])
              for j in range(len(names))]
    return tuple(names[j] for j in sorted(range(len(names)), key=lambda j: -splits[j])[:count])


class _Axis:
    """How one parameter is shown: scale and label from its ``Parameter`` metadata, if the problem has it."""

    def __init__(self, name: str, parameter=None):
        self.name = name
        self.param = parameter if hasattr(parameter, "display") and hasattr(parameter, "label") else None

    def __call__(self, value: float) -> float:
        return float(self.param.display(value)) if self.param is not None else float(value)

    @property
    def label(self) -> str:
        return self.param.label if self.param is not None else self.name


def boxes_figure(certificate, parameters=(), params=None) -> Figure:
    """The figure of a ``prob-boxes`` certificate.

    Left: the leaf boxes projected on two parameters (good green, bad red,
    undecided grey; the projections overlap, so the colours are
    translucent).  Right: the guaranteed interval against time.

    Parameters
    ----------
    certificate : dict or Result
        A ``prob-boxes`` certificate, or a result carrying one.
    parameters : iterable of vvbench.lft.Parameter
        The problem's parameters: the axes show each in its display unit
        (:meth:`~vvbench.lft.Parameter.display`) with its
        :attr:`~vvbench.lft.Parameter.label`.  A certificate parameter
        without one is shown as it is, labelled by its name.
    params : sequence of str, optional
        The one or two parameters of the projection; default
        :func:`most_split`.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        Not a ``prob-boxes`` certificate, or a projection parameter that it does not have.
    """
    cert = _certificate(certificate)
    names = list(cert["parameters"])
    params = tuple(params) if params else most_split(cert)
    if not 1 <= len(params) <= 2:
        raise ValueError(f"params {params!r}: the projection needs one or two parameters")
    for p in params:
        if p not in names:
            raise ValueError(f"parameter {p!r} is not in the certificate; expected one of {names}")
    idx = [names.index(p) for p in params]
    meta = {getattr(p, "name", None): p for p in parameters or ()}
    axes = [_Axis(p, meta.get(p)) for p in params]
    fig = Figure(figsize=(11, 4.5))
    ax, bx = fig.subplots(1, 2)
    # undecided boxes last: drawn over the decided ones they overlap in the projection
    for lo, hi, status, *_ in sorted(cert["boxes"], key=lambda b: b[2] == "undecided"):
        x0, x1 = axes[0](lo[idx[0]]), axes[0](hi[idx[0]])
        y0, y1 = (axes[1](lo[idx[1]]), axes[1](hi[idx[1]])) if len(idx) > 1 else (0.0, 1.0)
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor=COLOURS[status], alpha=0.35,
                               edgecolor="k", linewidth=0.2))
    rng = cert["ranges"]
    ax.set_xlim(axes[0](rng[idx[0]][0]), axes[0](rng[idx[0]][1]))
    ax.set_xlabel(axes[0].label)
    if len(idx) > 1:
        ax.set_ylim(axes[1](rng[idx[1]][0]), axes[1](rng[idx[1]][1]))
        ax.set_ylabel(axes[1].label)
    else:
        ax.set_ylim(0.0, 1.0)
        ax.set_yticks([])
    ax.set_title(f"{len(cert['boxes'])} leaf boxes: good green, bad red, undecided grey")
    h = cert["history"]
    t = [x[0] for x in h]
    bx.fill_between(t, [100 * x[1] for x in h], [100 * x[2] for x in h], step="post", alpha=0.3)
    bx.step(t, [100 * x[1] for x in h], where="post", label="lower: P(bad boxes)")
    bx.step(t, [100 * x[2] for x in h], where="post", label="upper: 1 - P(good boxes)")
    bx.set_yscale("symlog", linthresh=1.0)
    bx.set_xlabel("time [s]")
    bx.set_ylabel("P(violation) [%]")
    bx.legend()
    bx.set_title(f"guaranteed interval [{100 * h[-1][1]:.3g} %, {100 * h[-1][2]:.3g} %]")
    fig.tight_layout()
    return fig


def probability_boxes(certificate, path, parameters=(), params=None):
    """Write :func:`boxes_figure` as a PNG at ``path``; returns ``path``."""
    boxes_figure(certificate, parameters, params).savefig(path, dpi=110)
    return path
