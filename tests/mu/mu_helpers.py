"""Helpers of the mu tests."""

from vvbench.lft import Block, BlockStructure


def blocks(*spec):
    """BlockStructure from (kind, rows[, cols]) tuples, named b0, b1, ..."""
    return BlockStructure([Block(f"b{i}", *s) for i, s in enumerate(spec)])
