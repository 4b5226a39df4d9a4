"""The contract every analysis method honours: :class:`Analyzer` and its :class:`Budget`.

One contract for every method, built-in or third-party (the scikit-learn
model): a new method is a new subclass, never a new calling convention.
"""

from __future__ import annotations

import inspect
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

from .checks import check_count, check_number


@dataclass(frozen=True)
class Budget:
    """What one run may spend.

    Parameters
    ----------
    time_limit_s : float
        Wall-clock seconds the run may take.  An analyzer should return its
        best result before then; the harness kills the run's process a little
        later (``kill_after_s``) and records it as ``timeout``.
    max_evaluations : int or None
        Maximum number of evaluations of the problem (frequency-response
        points, H2 norms) the analyzer should make; ``None`` for no limit.
        Honouring it is the analyzer's job; the count it reports goes into
        the ``evaluations`` column.
    seed : int
        Seed of the run, derived by the harness from the problem, the
        analyzer and the repetition (:func:`vvbench.harness.seeds.derive_seed`),
        so that one run is reproducible alone.  The harness also seeds
        :mod:`random` and NumPy's legacy global generator with it.
    workers : int
        Processes the run may keep busy at once (itself included).  A local
        campaign gives each run the cores that its parallel runs leave
        (``cpu_count // min(jobs, runs)``), so ``-j 1`` lends a lone run
        the whole machine; an analyzer may ignore it.
    memory_limit_mb : float or None
        Memory (address space, MB) the run's process may allocate beyond
        what it inherits when it starts; an allocation past it fails
        (``MemoryError``) and the row is an ``error`` saying so.  ``None``:
        half the machine's memory (:func:`default_memory_limit_mb`).  Each
        process the run forks gets the same limit of its own.
    """

    time_limit_s: float = 60.0
    max_evaluations: int | None = None
    seed: int = 0
    workers: int = 1
    memory_limit_mb: float | None = None

    def __post_init__(self):
        check_number("time_limit_s", self.time_limit_s, low=0.0, low_open=True, note=" (seconds)")
        check_count("max_evaluations", self.max_evaluations, 1, none="no limit")
        check_count("seed", self.seed, 0)
        check_count("workers", self.workers, 1)
        if self.memory_limit_mb is not None:
            check_number("memory_limit_mb", self.memory_limit_mb, low=0.0, low_open=True, note=" (MB)")

    @property
    def kill_after_s(self) -> float:
        """Seconds after which the harness kills the run: 10 % and 1 s of slack.

        The slack covers process start-up and the return of the result, so an
        analyzer that stops at ``time_limit_s`` is never killed.
        """
        return 1.1 * self.time_limit_s + 1.0


def default_memory_limit_mb() -> float:
    """Half the machine's physical memory, in MB (a run's default :attr:`Budget.memory_limit_mb`)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20 / 2
    except (ValueError, OSError, AttributeError):
        return 8192.0


class Analyzer:
    """Base class of an analysis method (Monte Carlo, worst-case search, mu bounds, ...).

    Subclass it, set :attr:`name`, and implement :meth:`run` (and
    :meth:`supports` if the method does not apply to every problem)::

        from vvbench import Analyzer, Result, hookimpl

        class MyMethod(Analyzer):
            name = "my-method"

            def supports(self, problem):
                return problem.norm == "hinf"

            def run(self, problem, budget):
                ...
                return Result(lower_bound=v, witness={"parameters": x, "frequency": w})

        @hookimpl
        def vvbench_analyzers():
            return [MyMethod]

    Settings of the method (tolerances, sample designs, ...) are the keyword
    parameters of ``__init__``, each with a default and stored unchanged under
    its own name (the scikit-learn estimator convention)::

        class MyMethod(Analyzer):
            name = "my-method"

            def __init__(self, tol=1e-3, starts=8):
                self.tol = tol
                self.starts = starts

    :meth:`get_params` then reads them back by introspecting the signature,
    every result row records them (the ``settings`` column, defaults
    included), and the command line sets them:
    ``vvbench run -a my-method:tol=0.01,starts=4``.  Settings must be
    JSON-able (numbers, strings, booleans, None, lists, dicts); a mutable
    default is written ``None`` and replaced inside ``__init__``.

    The harness instantiates the class with these settings (none: the
    defaults), in a fresh process for every run; an analyzer keeps no state
    between runs.  Check a new analyzer with
    :func:`vvbench.harness.check_analyzer` or ``vvbench check-plugin NAME``.
    """

    #: Unique name of the method, as it appears in the result rows.
    name: ClassVar[str] = ""
    #: Version of the method; defaults to the version of the plugin's distribution.
    version: ClassVar[str | None] = None
    #: One line saying what the method does, shown by ``vvbench list``.
    description: ClassVar[str] = ""

    @classmethod
    def _param_defaults(cls) -> dict:
        """The keyword parameters of ``__init__`` and their defaults (``inspect.Parameter.empty`` if none)."""
        init = cls.__init__
        if init is object.__init__:
            return {}
        out = {}
        for p in inspect.signature(init).parameters.values():
            if p.name == "self" or p.kind == p.VAR_KEYWORD:
                continue
            if p.kind == p.VAR_POSITIONAL:
                raise TypeError(f"{cls.__qualname__}.__init__ takes *{p.name}: analyzer settings "
                                "must be named keyword parameters")
            out[p.name] = p.default
        return out

    @classmethod
    def default_params(cls) -> dict:
        """The settings of ``cls()`` without building it: each parameter's default."""
        return {k: v for k, v in cls._param_defaults().items() if v is not inspect.Parameter.empty}

    def get_params(self) -> dict:
        """The settings of this analyzer: every ``__init__`` keyword parameter and its current value.

        Returns
        -------
        dict
            ``{name: value}``, read from the attribute of the same name.

        Raises
        ------
        TypeError
            A parameter of ``__init__`` is not stored as an attribute of that name.
        """
        out = {}
        for key in type(self)._param_defaults():
            try:
                out[key] = getattr(self, key)
            except AttributeError:
                raise TypeError(f"{type(self).__qualname__} does not store its setting {key!r}: "
                                f"write `self.{key} = {key}` in __init__") from None
        return out

    def set_params(self, **settings) -> "Analyzer":
        """Change settings in place (values, not strings; see :meth:`from_settings`).

        Raises
        ------
        ValueError
            A name that is not a parameter of ``__init__``.
        """
        known = type(self)._param_defaults()
        for key, value in settings.items():
            if key not in known:
                raise ValueError(_unknown(type(self), key, known))
            setattr(self, key, value)
        return self

    @classmethod
    def convert_settings(cls, settings: Mapping) -> dict:
        """Settings given as strings (command line) or values, converted to the types of the defaults.

        A string becomes the type of the parameter's default: ``int``,
        ``float`` (finite), ``bool`` (``true/false``, ``yes/no``, ``on/off``,
        ``1/0``), ``str``, a tuple or list of numbers (comma-separated, with
        or without brackets) or, for a ``None`` default, ``none``/``null`` or a
        JSON value (a number, a list, a dict, ...), else the string itself.
        Any other value is kept as given.

        Parameters
        ----------
        settings : mapping of str to str or value

        Returns
        -------
        dict
            The converted settings (only those given).

        Raises
        ------
        ValueError
            One line naming the analyzer, the bad key or value and what was
            expected (for an unknown key, the known ones).
        """
        known = cls._param_defaults()
        who = getattr(cls, "name", "") or cls.__qualname__
        out = {}
        for key, value in settings.items():
            if key not in known:
                raise ValueError(_unknown(cls, key, known))
            if isinstance(value, str):
                value = _from_string(who, key, value, known[key])
            try:
                json.dumps(value, allow_nan=False)
            except (TypeError, ValueError):
                raise ValueError(f"{who}: setting {key}={value!r} is not JSON-able; expected a number, "
                                 "string, bool, None, list or dict") from None
            out[key] = value
        return out

    @classmethod
    def from_settings(cls, settings: Mapping | None = None) -> "Analyzer":
        """An analyzer built with ``settings`` (strings or values, see :meth:`convert_settings`).

        Raises
        ------
        ValueError
            A bad key or value, or one the constructor refuses.
        """
        values = cls.convert_settings(settings or {})
        try:
            return cls(**values)
        except (TypeError, ValueError) as exc:
            who = getattr(cls, "name", "") or cls.__qualname__
            raise ValueError(f"{who}: settings {values} refused: {' '.join(str(exc).split())}") from None

    def supports(self, problem) -> bool:
        """Whether the method applies to ``problem`` (default: every problem).

        Must be cheap and must not raise: it is called in the harness's own
        process while a campaign is planned.
        """
        return True

    def check(self, problem) -> None:
        """Refuse settings that do not fit ``problem`` (a ``ValueError`` in one line naming them).

        The harness calls it while it plans a campaign, in its own process, for
        each problem the analyzer supports, so that, e.g., marginals of a
        parameter the problem does not have stop the campaign before any run
        instead of failing every run.  Must be cheap.  Default: nothing to check.
        """

    def run(self, problem, budget: Budget):
        """Analyse ``problem`` within ``budget`` and return a :class:`vvbench.Result`."""
        raise NotImplementedError(f"{type(self).__name__}.run is not implemented")



def _unknown(cls, key, known) -> str:
    who = getattr(cls, "name", "") or cls.__qualname__
    names = ", ".join(sorted(known)) or "none (it takes no settings)"
    return f"{who}: unknown setting {key!r}; known settings: {names}"


_TRUE, _FALSE = {"true", "yes", "on", "1"}, {"false", "no", "off", "0"}


def _from_string(who: str, key: str, text: str, default):
    """``text`` as a value of the type of ``default``; ``ValueError`` saying what was expected."""
    t = text.strip()

    def bad(expected):
        return ValueError(f"{who}: setting {key}={text!r} is not {expected} (the default is {default!r})")

    if isinstance(default, bool):
        if t.lower() in _TRUE | _FALSE:
            return t.lower() in _TRUE
        raise bad("a bool (true/false)")
    if isinstance(default, int):
        try:
            return int(t)
        except ValueError:
            raise bad("an integer") from None
    if isinstance(default, float):
        try:
            value = float(t)
        except ValueError:
            raise bad("a number") from None
        if not math.isfinite(value):
            raise bad("a finite number")
        return value
    if isinstance(default, str):
        return text
    if isinstance(default, (tuple, list)):
        kind = float if any(isinstance(v, float) for v in default) or not default else int
        items = [s.strip() for s in t.strip("()[]").split(",") if s.strip()]
        try:
            values = [kind(s) for s in items]
        except ValueError:
            raise bad(f"a comma-separated list of {'numbers' if kind is float else 'integers'}") from None
        if not all(math.isfinite(v) for v in values):
            raise bad("a list of finite numbers")
        return type(default)(values)
    if default is None:
        if t.lower() in ("none", "null"):
            return None
        try:
            return json.loads(t)
        except ValueError:
            return text
    if default is inspect.Parameter.empty:
        return text
    raise bad(f"convertible: no conversion from a string to {type(default).__name__}")
