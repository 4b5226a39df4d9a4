"""Tests of the shipped analyzers (plugins/vvbench_plugins)."""
