"""Tests of vvbench.harness."""
