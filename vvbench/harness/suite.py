"""The default suite: the paper's analysis problems (docs/benchmark.md, section 7)."""

from __future__ import annotations


def default_suite() -> list[str]:
    """The problems of the paper's analyses (``vvbench.PAPER_PROBLEMS``), in its order.

    Req1 on the full Delta and on the 72-point grid; Req2 on the 72- and
    1001-point grids and on the full Delta; Req3.  The benchmark core owns
    the list, so the suite follows the catalog.
    """
    from vvbench.benchmark import PAPER_PROBLEMS

    return list(PAPER_PROBLEMS)
