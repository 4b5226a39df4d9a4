"""vvbench: a benchmark harness for V&V algorithms of robust control."""

__version__ = "0.1.0"
