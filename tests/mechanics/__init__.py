"""Tests of vvbench.mechanics."""
