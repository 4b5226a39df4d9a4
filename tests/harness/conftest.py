import sys
from pathlib import Path

# The test plugin and the fake problem are plain modules beside this file;
# put them on the path whatever pytest's import mode.
sys.path.insert(0, str(Path(__file__).parent))

import pytest  # noqa: E402

import vvbench_testplugins  # noqa: E402
from fakes import fake_problems  # noqa: E402
from vvbench.harness import load_registry  # noqa: E402


@pytest.fixture
def registry():
    """The test analyzers alone (no installed plugins): results do not depend on the machine."""
    return load_registry(extra=[vvbench_testplugins], entry_points=False)


@pytest.fixture
def problems():
    return fake_problems()
