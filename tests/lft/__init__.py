"""Tests of vvbench.lft."""
