"""Helpers of the mu tests (imported by name: tests/ is not a package)."""

from vvbench.lft import Block, BlockStructure


def blocks(*spec):
    """BlockStructure from (kind, rows[, cols]) tuples, named b0, b1, ..."""
    return BlockStructure([Block(f"b{i}", *s) for i, s in enumerate(spec)])
