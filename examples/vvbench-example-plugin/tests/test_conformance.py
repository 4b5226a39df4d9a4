"""A plugin's own tests: the vvbench conformance checks on each analyzer."""

import pytest

from vvbench import check_analyzer
from vvbench_example import NominalSweep, RandomSearch


@pytest.mark.parametrize("cls", [NominalSweep, RandomSearch])
def test_conformance(cls):
    check_analyzer(cls, problems=["req1"], time_limit_s=10)
