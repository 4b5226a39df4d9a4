"""The picture of a ``prob-mu`` run, drawn from its ``"prob-boxes"`` certificate alone.

Left: the leaf boxes projected on two parameters (good green, bad red,
undecided grey; the projections overlap, so the colours are translucent).
Right: the guaranteed interval ``[P(bad), 1 - P(good)]`` against time.
"""

from __future__ import annotations

import math


def _certificate(obj) -> dict:
    cert = getattr(obj, "certificate", obj)
    if isinstance(cert, dict) and "certificate" in cert and "kind" not in cert:
        cert = cert["certificate"]
    if not isinstance(cert, dict) or cert.get("kind") != "prob-boxes":
        raise ValueError("need a prob-mu Result or its 'prob-boxes' certificate")
    return cert


def plot(result_or_certificate, path, params=None):
    """Write the PNG at ``path``; ``params`` are the two parameters of the projection.

    Returns ``path``.  Default projection: the first two parameters (theta in degrees).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    cert = _certificate(result_or_certificate)
    names = cert["parameters"]
    params = tuple(params or names[:2])
    idx = [names.index(p) for p in params]
    colours = {"good": "tab:green", "bad": "tab:red", "undecided": "0.6"}
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.5))
    scale = [180 / math.pi if p == "theta" else 1.0 for p in params]
    for lo, hi, status in sorted(cert["boxes"], key=lambda b: b[2] == "undecided"):
        if len(idx) == 1:
            x0, x1 = lo[idx[0]] * scale[0], hi[idx[0]] * scale[0]
            y0, y1 = 0.0, 1.0
        else:
            x0, x1 = lo[idx[0]] * scale[0], hi[idx[0]] * scale[0]
            y0, y1 = lo[idx[1]] * scale[1], hi[idx[1]] * scale[1]
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor=colours[status], alpha=0.35,
                               edgecolor="k", linewidth=0.2))
    rng = cert["ranges"]
    ax.set_xlim(rng[idx[0]][0] * scale[0], rng[idx[0]][1] * scale[0])
    ax.set_xlabel(params[0] + (" (deg)" if params[0] == "theta" else ""))
    if len(idx) > 1:
        ax.set_ylim(rng[idx[1]][0] * scale[1], rng[idx[1]][1] * scale[1])
        ax.set_ylabel(params[1] + (" (deg)" if params[1] == "theta" else ""))
    ax.set_title(f"{len(cert['boxes'])} leaf boxes: good green, bad red, undecided grey")
    h = cert["history"]
    t = [x[0] for x in h]
    bx.fill_between(t, [100 * x[1] for x in h], [100 * x[2] for x in h], step="post", alpha=0.3)
    bx.step(t, [100 * x[1] for x in h], where="post", label="lower: P(bad boxes)")
    bx.step(t, [100 * x[2] for x in h], where="post", label="upper: 1 - P(good boxes)")
    bx.set_yscale("symlog", linthresh=1.0)
    bx.set_xlabel("time (s)")
    bx.set_ylabel("P(violation) (%)")
    bx.legend()
    bx.set_title(f"guaranteed interval [{100 * h[-1][1]:.3g} %, {100 * h[-1][2]:.3g} %]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
