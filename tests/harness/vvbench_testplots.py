"""Figures of the harness tests: a plugin that draws the test sampler's results and one that raises.

Two plugins of the ``vvbench_plot_result`` hook, as objects a registry loads
like modules (:func:`vvbench.harness.load_registry` ``extra=``).
"""

from __future__ import annotations

from matplotlib.figure import Figure

from vvbench import hookimpl


class Draws:
    """Draws the lower bound of every ``test-sampler`` row; ``None`` for the others."""

    calls: list

    def __init__(self):
        self.calls = []

    @hookimpl
    def vvbench_plot_result(self, problem, analyzer, result, path):
        self.calls.append((getattr(problem, "id", None), analyzer, type(result).__name__, path.name))
        if analyzer != "test-sampler":
            return None
        fig = Figure(figsize=(3, 2))
        fig.subplots().bar(["lower bound"], [result.lower_bound])
        fig.savefig(path, dpi=60)
        return path


class Raises:
    """Fails on every ``test-bounder`` row, as a broken plugin would."""

    @hookimpl
    def vvbench_plot_result(self, analyzer, path):
        if analyzer == "test-bounder":
            raise RuntimeError("this plugin cannot draw\nsecond line")
        return None


class Lies:
    """Claims a figure it did not write for every ``test-sampler`` row."""

    @hookimpl
    def vvbench_plot_result(self, analyzer, path):
        if analyzer == "test-sampler":
            path.write_text("not a picture")
            return path
        return None
