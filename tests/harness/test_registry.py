"""Plugins load through the registry; a broken one is reported and skipped."""

import types

from vvbench import Analyzer, Result, hookimpl
from vvbench.harness import load_registry


class Fine(Analyzer):
    name = "fine"

    def run(self, problem, budget):
        return Result()


def plugin(**hooks):
    return types.SimpleNamespace(**{k: hookimpl(v) for k, v in hooks.items()})


def test_broken_plugins_are_reported_and_skipped():
    good = plugin(vvbench_analyzers=lambda: [Fine])
    raising = plugin(vvbench_analyzers=lambda: 1 / 0)

    class NoName(Analyzer):
        def run(self, problem, budget):
            return Result()

    class Again(Fine):
        pass

    bad_classes = plugin(vvbench_analyzers=lambda: [object, NoName, Again])
    reg = load_registry(extra=["no_such_module_xyz", raising, good, bad_classes], entry_points=False)
    assert list(reg.analyzers) == ["fine"]
    errors = "\n".join(reg.errors)
    assert "no_such_module_xyz: failed to load: ModuleNotFoundError" in errors
    assert "ZeroDivisionError" in errors
    assert "not a subclass of vvbench.Analyzer" in errors and "has no name" in errors
    assert "already taken" in errors


def test_installed_entry_points_load():
    # The shipped plugins register through the `vvbench` group, like anyone's.
    from importlib.metadata import entry_points

    shipped = {ep.name for ep in entry_points(group="vvbench") if ep.value.startswith("vvbench_plugins")}
    assert "wcsearch" in shipped
    reg = load_registry()
    loaded = {p.name: p for p in reg.plugins}
    for name in shipped:
        assert name in loaded and loaded[name].distribution == "vvbench" and loaded[name].error is None
    assert "wcsearch" in reg.analyzers and reg.analyzers["wcsearch"].plugin == "wcsearch"
