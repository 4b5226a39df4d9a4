"""Named real uncertain parameters.

A parameter has a physical value ``p`` in ``[low, high]`` and a normalized
value ``delta`` in ``[-1, 1]``; the uncertain-system algebra works with
``delta``.  Two maps are offered:

``"affine"``
    ``p = mid + half * delta`` with ``mid = (low + high) / 2`` and
    ``half = (high - low) / 2``: a +-20 % parameter ``p0 (1 + 0.2 delta)``.
``"tan4"``
    ``sigma = tan(p / 4)`` affine in ``delta``, for an angle ``p`` in
    ``[-pi, pi]``: ``sigma = smid + shalf * delta`` over ``[tan(low/4),
    tan(high/4)]``; on the whole circle ``delta = sigma = tan(p / 4)``, the
    normalization of the solar-array angle (docs/benchmark.md, section 2), under which a
    rotation matrix is a rational, hence LFT, function of ``delta``
    (Dubanchet, *Modeling and control of a flexible space robot*, 2016).
``"tan2"``
    ``sigma = tan(p / 2)`` affine in ``delta`` over ``[tan(low/2),
    tan(high/2)]``, for an angle strictly inside ``(-pi, pi)``: the Cayley
    parameter of a rotation by ``p`` itself, so that a rotation needs half
    the repetitions of ``"tan4"`` (its square root).  On ``[-pi/2, pi/2]``,
    ``delta = sigma``: one period of an angle of period ``pi``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

ParameterMap = Literal["affine", "tan4", "tan2"]
#: The maps of an angle: its Cayley parameter, ``tan(p / k)``, is affine in ``delta``.
ANGLE_MAPS = {"tan4": 4.0, "tan2": 2.0}


@dataclass(frozen=True)
class Parameter:
    """A named real uncertain parameter.

    Parameters
    ----------
    name : str
        Identifier (also the name of its block in an LFT).
    nominal : float
        Nominal physical value.
    low, high : float
        Bounds of the physical value.
    unit : str
        Physical unit of the value, e.g. ``"kg"``, ``"rad/s"``.
    map : {"affine", "tan4", "tan2"}
        How the physical value maps to the normalized one (module docstring).
    description : str
        Free text.
    repetitions : int or None
        Number of repetitions of the parameter's block in a given LFT; set by
        the LFT that holds the parameter (see :meth:`LFR.parameters`).
    period : float or None
        A period of the model in this parameter, if it has one: the system at
        ``p`` and at ``p + period`` is the same (the benchmark's array angle:
        ``theta`` and ``theta + pi`` give the same closed loop, docs/benchmark.md,
        section 2).
        A statement about the model (kept by :meth:`restrict`), for analyzers
        that fold the range (``prob-mu`` checks it before it relies on it).
    display_unit : str
        Unit in which figures and reports show the value, when not ``unit``
        (an angle kept in ``"rad"`` and shown in ``"deg"``).
    display_scale : float
        Shown value per physical value: :meth:`display` is ``display_scale *
        p`` (``180 / pi`` from rad to deg).  Finite and positive, so that the
        order of values, and the direction of an axis, is kept.

    Examples
    --------
    >>> m = Parameter("mB", 1000.0, 800.0, 1200.0, "kg")
    >>> m.normalize(1100.0), m.denormalize(-1.0)
    (0.5, 800.0)
    >>> a = Parameter("a", 0.0, -math.pi, math.pi, "rad", display_unit="deg", display_scale=180 / math.pi)
    >>> a.label, round(a.display(math.pi / 2), 12)
    ('a [deg]', 90.0)
    """

    name: str
    nominal: float
    low: float
    high: float
    unit: str = ""
    map: ParameterMap = "affine"
    description: str = ""
    repetitions: int | None = None
    period: float | None = None
    display_unit: str = ""
    display_scale: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.display_unit, str):
            raise ValueError(f"parameter {self.name!r}: display_unit {self.display_unit!r} must be a str")
        if (isinstance(self.display_scale, bool) or not isinstance(self.display_scale, (int, float, np.floating))
                or not (np.isfinite(self.display_scale) and self.display_scale > 0)):
            raise ValueError(
                f"parameter {self.name!r}: display_scale {self.display_scale!r} must be a finite positive number"
            )
        if self.display_scale != 1.0 and not self.display_unit:
            # scaled values labelled with the physical unit would misstate them
            raise ValueError(f"parameter {self.name!r}: display_scale {self.display_scale!r} needs a display_unit")
        if self.period is not None and not (np.isfinite(self.period) and self.period > 0):
            raise ValueError(f"parameter {self.name!r}: period {self.period!r} must be a finite positive number")
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.low < self.high):
            raise ValueError(
                f"parameter {self.name!r}: range [{self.low}, {self.high}] must be finite with low < high"
            )
        if not self.low <= self.nominal <= self.high:
            raise ValueError(
                f"parameter {self.name!r}: nominal {self.nominal} outside [{self.low}, {self.high}]"
            )
        if self.map not in ("affine", *ANGLE_MAPS):
            raise ValueError(f"parameter {self.name!r}: map {self.map!r} is not 'affine', 'tan4' or 'tan2'")
        if self.map == "tan4" and (self.low < -math.pi - 1e-12 or self.high > math.pi + 1e-12):
            raise ValueError(
                f"parameter {self.name!r}: a 'tan4' angle must lie in [-pi, pi], got [{self.low}, {self.high}]"
            )
        if self.map == "tan2" and not (-math.pi < self.low and self.high < math.pi):
            raise ValueError(
                f"parameter {self.name!r}: a 'tan2' angle must lie inside (-pi, pi), got [{self.low}, {self.high}]"
            )

    @classmethod
    def relative(cls, name: str, nominal: float, spread: float, unit: str = "", description: str = ""):
        """A parameter ``nominal (1 + spread delta)``, e.g. ``spread=0.2`` for +-20 %."""
        lo, hi = sorted((nominal * (1 - spread), nominal * (1 + spread)))
        return cls(name, float(nominal), lo, hi, unit, "affine", description)

    def display(self, value):
        """The value as figures show it, in :attr:`shown_unit` (``display_scale * value``).

        Accepts a scalar (returns a float) or an array (returns an array);
        no range check, so that axis limits and bin edges can be converted too.
        """
        v = np.asarray(value, dtype=float) * self.display_scale
        return float(v) if v.ndim == 0 else v

    @property
    def shown_unit(self) -> str:
        """The unit of :meth:`display`: ``display_unit``, else ``unit``."""
        return self.display_unit or self.unit

    @property
    def label(self) -> str:
        """Axis label: the name and the shown unit, e.g. ``"theta [deg]"`` (the name alone without a unit)."""
        return f"{self.name} [{self.shown_unit}]" if self.shown_unit else self.name

    @property
    def mid(self) -> float:
        return 0.5 * (self.low + self.high)

    @property
    def half(self) -> float:
        return 0.5 * (self.high - self.low)

    @property
    def _affine(self) -> tuple[float, float]:
        """``(center, half-width)`` of the affine map from ``delta`` to ``p`` (or to ``tan(p/k)``)."""
        if self.map == "affine":
            return self.mid, self.half
        k = ANGLE_MAPS[self.map]
        unit = k * math.pi / 4.0  # the range on which delta is tan(p/k) itself
        if abs(self.low + unit) < 1e-12 and abs(self.high - unit) < 1e-12:
            return 0.0, 1.0  # (tan(pi/4) rounds below 1)
        a, b = math.tan(self.low / k), math.tan(self.high / k)
        return 0.5 * (a + b), 0.5 * (b - a)

    def restrict(self, low: float, high: float) -> tuple["Parameter", float, float]:
        """The parameter on the sub-range ``[low, high]``, and how its normalized value maps.

        Returns
        -------
        sub : Parameter
            Same name and map, range ``[low, high]`` (nominal clipped into it).
        center, scale : float
            ``delta = center + scale * delta_sub``: the old normalized value of
            the new one, exact (the maps are affine in ``delta``).
        """
        lo, hi = (float(x) for x in self.check(np.array([low, high])))
        if not lo < hi:
            raise ValueError(f"parameter {self.name!r}: sub-range [{low}, {high}] must have low < high")
        sub = replace(self, low=lo, high=hi, nominal=float(min(max(self.nominal, lo), hi)), repetitions=None)
        c0, h0 = self._affine
        c1, h1 = sub._affine
        return sub, (c1 - c0) / h0, h1 / h0

    def with_repetitions(self, n: int) -> "Parameter":
        return replace(self, repetitions=int(n))

    def check(self, value, *, tol: float = 1e-12) -> np.ndarray:
        """Return ``value`` as a float array, or raise naming the value and the box."""
        v = np.asarray(value, dtype=float) if not isinstance(value, complex) else None
        if v is None or not np.all(np.isfinite(v)):
            raise ValueError(f"parameter {self.name!r}: value {value!r} is not a finite real number")
        span = tol * max(1.0, abs(self.low), abs(self.high))
        bad = (v < self.low - span) | (v > self.high + span)
        if np.any(bad):
            first = float(v[bad].flat[0]) if v.ndim else float(v)
            raise ValueError(
                f"parameter {self.name!r}: value {first!r} is outside its range "
                f"[{self.low}, {self.high}] {self.unit}".rstrip()
            )
        return np.clip(v, self.low, self.high)

    def normalize(self, value):
        """Normalized value ``delta`` in [-1, 1] of a physical value (checked)."""
        v = self.check(value)
        c, h = self._affine
        d = ((v if self.map == "affine" else np.tan(v / ANGLE_MAPS[self.map])) - c) / h
        d = np.clip(d, -1.0, 1.0)  # rounding of tan at the range ends
        return float(d) if np.ndim(d) == 0 else d

    def denormalize(self, delta):
        """Physical value of a normalized ``delta`` in [-1, 1]."""
        d = np.asarray(delta, dtype=float)
        if np.any(np.abs(d) > 1 + 1e-12) or not np.all(np.isfinite(d)):
            raise ValueError(f"parameter {self.name!r}: normalized value {delta!r} is outside [-1, 1]")
        c, h = self._affine
        v = c + h * d if self.map == "affine" else ANGLE_MAPS[self.map] * np.arctan(c + h * d)
        return float(v) if np.ndim(v) == 0 else v

    @property
    def nominal_delta(self) -> float:
        return self.normalize(self.nominal)
