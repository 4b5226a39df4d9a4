"""Box trees: the leaves tile the root, and the tree is rebuilt from the split points alone."""

import numpy as np
import pytest

import vvbench
from vvbench.lft import Box


def test_partition_tiles_the_box():
    root = Box.from_ranges({"theta": (-3.0, 5.0), "mB": (1.0, 2.0)}).partition(["theta"], 3)
    boxes = list(root.leaves())
    assert len(boxes) == 8
    edges = [b.ranges()["theta"] for b in boxes]
    assert edges[0][0] == -3.0 and edges[-1][1] == 5.0
    # halving [-3, 5] three times: exact binary fractions, so the edges meet exactly
    assert all(a[1] == b[0] and a[1] - a[0] == 1.0 for a, b in zip(edges, edges[1:]))
    assert all(b.ranges()["mB"] == (1.0, 2.0) for b in boxes)


def test_halve_keeps_the_parts_and_refuses_bad_splits():
    b = Box(["a", "b"], [0.0, 0.0], [1.0, 4.0])
    lo, hi = b.halve("b", at=1.0)
    assert b.split == 1 and b.at == 1.0 and b.children == [lo, hi]
    assert lo.ranges() == {"a": (0.0, 1.0), "b": (0.0, 1.0)} and hi.ranges()["b"] == (1.0, 4.0)
    with pytest.raises(ValueError, match="only a leaf"):
        b.halve("a")
    with pytest.raises(ValueError, match="outside"):
        lo.halve("a", at=2.0)
    with pytest.raises(ValueError, match="no parameter 'c'"):
        lo.halve("c")
    with pytest.raises(ValueError, match="lo <= hi"):
        Box(["a"], [1.0], [0.0])


def test_vertices_and_contains():
    b = Box(["a", "b", "c"], [0, 1, 2], [1, 2, 3])
    V = b.vertices()
    assert V.shape == (8, 3) and len({tuple(v) for v in V}) == 8
    assert b.contains(V).all() and not b.contains([[0.5, 1.5, 3.5]]).any()
    R = b.vertices(max_count=4, rng=np.random.default_rng(0))
    assert R.shape == (4, 3) and np.all((R == b.lo) | (R == b.hi))


def test_subclass_children_inherit_through_child():
    class Proved(Box):
        def __init__(self, names, lo, hi, stable=False):
            super().__init__(names, lo, hi)
            self.stable = stable

        def child(self, lo, hi):
            return Proved(self.names, lo, hi, self.stable)

    root = Proved(["x"], [0.0], [1.0], stable=True)
    assert all(c.stable and isinstance(c, Proved) for c in root.halve(0))


def test_restrict_gives_the_exact_lfr_of_the_box():
    """The LFR restricted to a box, at the box's normalized corner, equals the full LFR at that
    physical point (LFR.restrict is exact: an affine change of the parameter)."""
    p = vvbench.problem("req1")
    box = Box.from_parameters(p.parameters)
    left, _ = box.halve("mB")
    sub = left.restrict(p.lft)
    mB = next(q for q in sub.parameters if q.name == "mB")
    assert (mB.low, mB.high) == left.ranges()["mB"]
    x = {"mB": 900.0}
    H1 = sub.freqresp(x, [0.3, 1.7])
    H0 = p.lft.freqresp(x, [0.3, 1.7])
    assert np.allclose(H1, H0, rtol=1e-10, atol=1e-12)
