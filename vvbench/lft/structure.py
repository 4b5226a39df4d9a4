"""Block structures of uncertainty for linear fractional transformations.

A block structure is the ordered list of the blocks of a block-diagonal
uncertainty ``Delta = blkdiag(Delta_1, ..., Delta_k)``.  It is shared by the
uncertain-system algebra (:mod:`vvbench.lft`) and by the mu kernels, so that an
analyzer can hand the structure of a problem's LFT straight to a bound.

Conventions (Zhou, Doyle and Glover, *Robust and Optimal Control*, 1996, ch. 10
and 11): the upper LFT is

    F_u(M, Delta) = M22 + M21 Delta (I - M11 Delta)^-1 M12,

with ``w = Delta z`` and ``z = M11 w + M12 u``.  Block ``i`` maps its ``cols``
inputs ``z_i`` to its ``rows`` outputs ``w_i``; so ``M11`` has
``sum(cols)`` rows and ``sum(rows)`` columns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Iterator, Literal, Sequence

import numpy as np

BlockKind = Literal["real", "complex", "full"]
_KINDS = ("real", "complex", "full")


@dataclass(frozen=True)
class Block:
    """One block of a block-diagonal uncertainty.

    Parameters
    ----------
    name : str
        Name of the block; for a parameter block, the parameter's name.
    kind : {"real", "complex", "full"}
        ``"real"``: repeated real scalar ``delta I_n`` with ``delta`` real;
        ``"complex"``: repeated complex scalar ``delta I_n``;
        ``"full"``: full complex matrix of shape ``(rows, cols)``.
    rows, cols : int
        Shape of the block.  A scalar block is square (``rows == cols`` is the
        number of repetitions).
    """

    name: str
    kind: BlockKind
    rows: int
    cols: int | None = None

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ValueError(f"block {self.name!r}: kind {self.kind!r} is not one of {_KINDS}")
        cols = self.rows if self.cols is None else self.cols
        object.__setattr__(self, "cols", cols)
        if int(self.rows) != self.rows or self.rows < 1 or int(cols) != cols or cols < 1:
            raise ValueError(
                f"block {self.name!r}: shape ({self.rows}, {cols}) must be positive integers"
            )
        if self.kind != "full" and self.rows != cols:
            raise ValueError(
                f"block {self.name!r}: a repeated scalar block is square, got ({self.rows}, {cols})"
            )

    @property
    def repetitions(self) -> int:
        """Number of repetitions of a scalar block (its size)."""
        return self.rows

    @property
    def is_scalar(self) -> bool:
        return self.kind != "full"


class BlockStructure(Sequence[Block]):
    """An ordered, immutable sequence of :class:`Block`.

    Examples
    --------
    >>> s = BlockStructure([Block("a", "real", 2), Block("perf", "full", 3, 6)])
    >>> s.rows, s.cols
    (5, 8)
    >>> s.slices()
    [slice(0, 2, None), slice(2, 5, None)]
    """

    def __init__(self, blocks: Iterable[Block] = ()) -> None:
        self._blocks = tuple(blocks)
        names = [b.name for b in self._blocks]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"block names must be unique, repeated: {sorted(dup)}")

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, str):
            for b in self._blocks:
                if b.name == i:
                    return b
            raise KeyError(f"no block named {i!r}; blocks are {self.names}")
        return self._blocks[i]

    def __len__(self) -> int:
        return len(self._blocks)

    def __iter__(self) -> Iterator[Block]:
        return iter(self._blocks)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, BlockStructure) and self._blocks == other._blocks

    def __hash__(self) -> int:
        return hash(self._blocks)

    def __repr__(self) -> str:
        inner = ", ".join(
            f"{b.name}:{b.kind}{b.rows}" + ("" if b.is_scalar else f"x{b.cols}") for b in self
        )
        return f"BlockStructure([{inner}])"

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self._blocks)

    @property
    def rows(self) -> int:
        """Total number of block outputs (rows of Delta, columns of M11)."""
        return sum(b.rows for b in self._blocks)

    @property
    def cols(self) -> int:
        """Total number of block inputs (columns of Delta, rows of M11)."""
        return sum(b.cols for b in self._blocks)

    def slices(self, side: Literal["rows", "cols"] = "rows") -> list[slice]:
        """Slices of each block along the rows (``w``) or columns (``z``) of Delta."""
        out, k = [], 0
        for b in self._blocks:
            n = b.rows if side == "rows" else b.cols
            out.append(slice(k, k + n))
            k += n
        return out

    def delta(self, values: Sequence[complex | np.ndarray]) -> np.ndarray:
        """Assemble ``Delta = blkdiag(...)`` from one value per block.

        A scalar block takes a scalar; a full block a matrix of its shape.
        """
        if len(values) != len(self):
            raise ValueError(f"expected {len(self)} block values, got {len(values)}")
        dtype = complex if any(np.iscomplexobj(v) for v in values) else float
        D = np.zeros((self.rows, self.cols), dtype=dtype)
        for b, r, c, v in zip(self, self.slices("rows"), self.slices("cols"), values):
            if b.is_scalar:
                if np.ndim(v) != 0:
                    raise ValueError(f"block {b.name!r} is scalar, got an array of shape {np.shape(v)}")
                if b.kind == "real" and np.iscomplexobj(v) and np.imag(v) != 0:
                    raise ValueError(f"block {b.name!r} is real, got {v!r}")
                D[r, c] = v * np.eye(b.rows)
            else:
                v = np.asarray(v)
                if v.shape != (b.rows, b.cols):
                    raise ValueError(
                        f"block {b.name!r} has shape {(b.rows, b.cols)}, got {v.shape}"
                    )
                D[r, c] = v
        return D

    def append(self, *blocks: Block) -> "BlockStructure":
        return BlockStructure(self._blocks + tuple(blocks))
