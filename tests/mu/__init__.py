"""Tests of vvbench.mu."""
