"""Tests of vvbench.benchmark."""
