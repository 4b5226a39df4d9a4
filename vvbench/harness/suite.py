"""The default suite: the paper's analysis problems (SPEC section 7)."""

from __future__ import annotations

#: The problems of SPEC section 7, in the paper's order.  Req1 on the full
#: Delta and on the 72-point grid; Req2 on the grid, on the 1001-point grid
#: and on the full Delta (with both gain sets, for the probabilistic
#: analysis of the initial gains); Req3.
DEFAULT_SUITE = (
    "req1@optimal",
    "req1/grid72@optimal",
    "req2/grid72@optimal",
    "req2/grid1001@optimal",
    "req2@optimal",
    "req2@initial",
    "req3@optimal",
)


def default_suite() -> list[str]:
    """The suite's problems that the installed catalog has."""
    import vvbench

    ids = set(vvbench.problem_ids()) if hasattr(vvbench, "problem_ids") else set()
    return [pid for pid in DEFAULT_SUITE if pid in ids]
