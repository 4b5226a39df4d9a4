"""Uncertain-system algebra: named real parameters and exact upper LFTs."""

from .structure import Block, BlockStructure

__all__ = ["Block", "BlockStructure"]
