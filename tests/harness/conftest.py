import pytest

import vvbench_testplugins
from fakes import fake_problems
from vvbench.harness import load_registry


@pytest.fixture
def registry():
    """The test analyzers alone (no installed plugins): results do not depend on the machine."""
    return load_registry(extra=[vvbench_testplugins], entry_points=False)


@pytest.fixture
def problems():
    return fake_problems()
