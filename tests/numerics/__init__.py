"""Tests of vvbench.numerics."""
