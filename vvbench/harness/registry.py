"""The plugin registry: which analyzers are installed, and which plugins failed to load.

Plugins come from the ``vvbench`` entry-point group (the shipped analyzers
included), from ``VVBENCH_PLUGINS`` (comma-separated module names) and from
the ``extra`` argument of :func:`load_registry`.  A plugin that fails to
import, whose hook raises, or that returns something other than analyzer
classes is recorded in :attr:`Registry.errors` and skipped: one broken plugin
never stops the others.
"""

from __future__ import annotations

import functools
import importlib
import importlib.metadata as metadata
import os
from dataclasses import dataclass, field

import pluggy

import vvbench.hookspecs as hookspecs
from vvbench.harness.analyzer import Analyzer

ENV_PLUGINS = "VVBENCH_PLUGINS"


class UnknownAnalyzer(ValueError):
    """An analyzer name that no installed plugin provides."""


@dataclass
class AnalyzerInfo:
    """An installed analyzer: its class and where it comes from."""

    name: str
    cls: type
    plugin: str
    version: str | None
    description: str = ""


@dataclass
class PluginInfo:
    """A plugin as loaded: its distribution, version and, if it broke, why."""

    name: str
    distribution: str | None = None
    version: str | None = None
    analyzers: list[str] = field(default_factory=list)
    error: str | None = None


@dataclass
class Registry:
    """The loaded plugins and the analyzers they provide."""

    manager: pluggy.PluginManager
    plugins: list[PluginInfo]
    analyzers: dict[str, AnalyzerInfo]

    @property
    def errors(self) -> list[str]:
        """One line per plugin problem, e.g. ``"plugin broken: ImportError: ..."``."""
        return [f"plugin {p.name}: {p.error}" for p in self.plugins if p.error]

    @property
    def hook(self):
        return self.manager.hook

    def analyzer(self, name: str) -> AnalyzerInfo:
        """The installed analyzer ``name``; :class:`UnknownAnalyzer` otherwise."""
        try:
            return self.analyzers[name]
        except KeyError:
            known = ", ".join(sorted(self.analyzers)) or "none"
            raise UnknownAnalyzer(f"unknown analyzer {name!r}; installed analyzers: {known}") from None

    def info_for(self, cls: type) -> AnalyzerInfo:
        """Info of an analyzer class, registered or not (a class handed to the runner)."""
        name = getattr(cls, "name", "")
        known = self.analyzers.get(name)
        if known is not None and known.cls is cls:
            return known
        module = getattr(cls, "__module__", "")
        dist, version = _distribution_of(module)
        return AnalyzerInfo(name, cls, dist or module, getattr(cls, "version", None) or version,
                            getattr(cls, "description", ""))


def load_registry(extra=(), entry_points: bool = True) -> Registry:
    """Load the plugins and collect their analyzers.

    Parameters
    ----------
    extra : iterable of str or module
        More plugins: module names or objects holding ``@hookimpl`` functions.
    entry_points : bool
        Load the ``vvbench`` entry-point group (and ``VVBENCH_PLUGINS``).

    Returns
    -------
    Registry
    """
    manager = pluggy.PluginManager(hookspecs.PROJECT)
    manager.add_hookspecs(hookspecs)
    plugins: list[PluginInfo] = []
    sources: list[tuple[str, object]] = []
    if entry_points:
        for ep in metadata.entry_points(group=hookspecs.PROJECT):
            dist = getattr(ep, "dist", None)
            sources.append((ep.name, ep, dist.name if dist else None, dist.version if dist else None))
        for name in filter(None, (s.strip() for s in os.environ.get(ENV_PLUGINS, "").split(","))):
            sources.append((name, name, *_distribution_of(name)))
    for item in extra:
        name = item if isinstance(item, str) else getattr(item, "__name__", repr(item))
        sources.append((name, item, *_distribution_of(name)))

    analyzers: dict[str, AnalyzerInfo] = {}
    seen = set()
    for name, source, dist, version in sources:
        info = PluginInfo(name, dist, version)
        plugins.append(info)
        try:
            plugin = _load(source)
            if id(plugin) in seen:  # the same module named twice (entry point and -p)
                plugins.pop()
                continue
            seen.add(id(plugin))
            manager.register(plugin, name=f"{name}#{len(plugins)}")
        except Exception as exc:  # noqa: BLE001 - a broken plugin is reported, not fatal
            info.error = f"failed to load: {type(exc).__name__}: {exc}"
            continue
        _collect(manager, plugin, info, analyzers)
    return Registry(manager, plugins, analyzers)


@functools.lru_cache(maxsize=1)
def default_registry() -> Registry:
    """The registry of installed plugins, loaded once per process."""
    return load_registry()


def _load(source):
    # Duck-typed: editable installs may hand out importlib_metadata's EntryPoint, not the stdlib's.
    if hasattr(source, "load") and hasattr(source, "group"):
        return source.load()
    if isinstance(source, str):
        return importlib.import_module(source)
    return source


def _collect(manager, plugin, info: PluginInfo, analyzers: dict):
    """Call this plugin's ``vvbench_analyzers`` alone, so a failure is its own."""
    for impl in manager.hook.vvbench_analyzers.get_hookimpls():
        if impl.plugin is not plugin:
            continue
        try:
            classes = list(impl.function())
        except Exception as exc:  # noqa: BLE001
            info.error = f"vvbench_analyzers() raised {type(exc).__name__}: {exc}"
            return
        problems = []
        for cls in classes:
            why = _contract_error(cls, analyzers)
            if why:
                problems.append(why)
                continue
            analyzers[cls.name] = AnalyzerInfo(cls.name, cls, info.name,
                                               cls.version or info.version, cls.description)
            info.analyzers.append(cls.name)
        if problems:
            info.error = "; ".join(problems)


def _contract_error(cls, analyzers) -> str | None:
    if not (isinstance(cls, type) and issubclass(cls, Analyzer)):
        return f"{cls!r} is not a subclass of vvbench.Analyzer"
    if not isinstance(cls.name, str) or not cls.name.strip():
        return f"{cls.__qualname__} has no name"
    if cls.name in analyzers:
        return f"{cls.__qualname__}: analyzer name {cls.name!r} is already taken by {analyzers[cls.name].plugin}"
    if cls.run is Analyzer.run:
        return f"{cls.__qualname__} does not implement run()"
    return None


@functools.lru_cache(maxsize=1)
def _packages_distributions():
    # Scans every installed distribution: once per process is enough.
    return metadata.packages_distributions()


def _distribution_of(module_name: str):
    """(distribution, version) that provides a module, or (None, None)."""
    top = module_name.split(".")[0]
    try:
        dists = _packages_distributions().get(top) or []
        if dists:
            return dists[0], metadata.version(dists[0])
    except Exception:  # noqa: BLE001 - metadata of odd installs is best effort
        pass
    return None, None


__all__ = ["AnalyzerInfo", "PluginInfo", "Registry", "UnknownAnalyzer", "default_registry",
           "load_registry"]
