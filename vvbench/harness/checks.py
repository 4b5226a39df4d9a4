"""Checks of settings: a bad value is refused in one line that names it and says what was expected.

Public as :mod:`vvbench.analysis`'s ``check_*``; the harness checks a
:class:`vvbench.Budget` with them too.  An analyzer calls them in its ``__init__``: the harness builds every analyzer
of a campaign in its own process before any run
(:meth:`vvbench.Analyzer.from_settings`), so a bad setting given on the
command line stops the campaign there, in one line, instead of becoming an
error row of each run.  Each check returns the value it accepted (an integer
as ``int``, a number as ``float``).

>>> check_count("max_boxes", 16)
16
>>> check_number("tol", -0.1, low=0.0)
Traceback (most recent call last):
    ...
ValueError: tol must be a finite number >= 0, got -0.1
"""

from __future__ import annotations

import math
import numbers


def check_flag(name: str, value) -> bool:
    """``value`` if it is a boolean (``True``/``False``; not 0, 1 or a string)."""
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be true or false, got {value!r}")
    return value


def check_choice(name: str, value, choices):
    """``value`` if it is one of ``choices``."""
    if not any(value == c and type(value) is type(c) for c in choices):
        raise ValueError(f"{name} must be one of {', '.join(map(str, choices))}, got {value!r}")
    return value


def check_count(name: str, value, minimum: int = 1, *, none: str | None = None, note: str = "") -> int | None:
    """``value`` as an ``int`` if it is an integer (not a boolean) ``>= minimum``.

    ``none``: what ``None`` means, if it is allowed (said in the message); ``note``: added to it.
    """
    if value is None and none is not None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        alt = f" or null ({none})" if none is not None else ""
        raise ValueError(f"{name} must be an integer >= {minimum}{alt}{note}, got {value!r}")
    return int(value)


def check_power_of_two(name: str, value) -> int:
    """``value`` as an ``int`` if it is a power of two ``>= 1`` (1, 2, 4, ...)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1 or value & (value - 1):
        raise ValueError(f"{name} must be a power of two >= 1 (1, 2, 4, 8, ...), got {value!r}")
    return int(value)


def check_number(name: str, value, *, low: float = -math.inf, high: float = math.inf, low_open: bool = False,
                 high_open: bool = False, note: str = "") -> float:
    """``value`` as a ``float`` if it is a finite real number (not a boolean) in the interval.

    The interval runs from ``low`` to ``high``, each end included unless
    ``low_open`` / ``high_open``; ``note`` is added to the message (what the
    setting means).
    """
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
    if ok:
        v = float(value)
        ok = (v > low if low_open else v >= low) and (v < high if high_open else v <= high)
    if not ok:
        where = _interval(low, high, low_open, high_open)
        raise ValueError(f"{name} must be a finite number{' ' + where if where else ''}{note}, got {value!r}")
    return float(value)


def _interval(low, high, low_open, high_open) -> str:
    if math.isinf(high):
        return "" if math.isinf(low) else f"{'>' if low_open else '>='} {low:g}"
    if math.isinf(low):
        return f"{'<' if high_open else '<='} {high:g}"
    return f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
