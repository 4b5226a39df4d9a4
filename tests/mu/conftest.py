import numpy as np
import pytest

from .mu_helpers import blocks


@pytest.fixture
def ab13md_example():
    """SLICOT AB13MD documentation example (AB13MD.dat); slycot's test copy."""
    row = [-1 + 6j, 2 - 3j, 3 + 8j, 3 + 8j, -5 - 9j, -6 + 2j,
           4 + 2j, -2 + 5j, -6 - 7j, -4 + 11j, 8 - 7j, 12 - 1j,
           5 - 4j, -4 - 8j, 1 - 3j, -6 + 14j, 2 - 5j, 4 + 16j]
    Z = np.array(row * 2).reshape(6, 6)
    # NBLOCK = [1, 1, 2, 1, 1], ITYPE = [1, 1, 2, 2, 2]: complex blocks are full
    s = blocks(("real", 1), ("real", 1), ("full", 2), ("full", 1), ("full", 1))
    return Z, s
