"""The picture of a ``prob-mu`` run: :func:`vvbench.harness.plots.probability_boxes`.

Kept as the plugin's entry point (``vvbench_plugins.probmu.plot``); the
drawing lives with the harness's other figures, which the leaderboard draws
from the ``"prob-boxes"`` certificates of the result rows.
"""

from __future__ import annotations


def plot(result_or_certificate, path, params=None):
    """Write the PNG at ``path`` (see :func:`vvbench.harness.plots.probability_boxes`); return ``path``."""
    from vvbench.harness.plots import probability_boxes

    return probability_boxes(result_or_certificate, path, params)
