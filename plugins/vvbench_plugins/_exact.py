"""Re-export of :mod:`vvbench.analysis` for the plugin modules that still import it from here."""

from vvbench.analysis import Best, Clock, Evaluator, family_result  # noqa: F401

__all__ = ["Best", "Clock", "Evaluator", "family_result"]
