"""Tests of vvbench.analysis, the toolkit for writing analyzers."""
