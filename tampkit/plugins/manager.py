"""The plugin manager: loads the entry-point group "tampkit", checks what plugins register, and indexes it.

Checked as the best-kept pluggy hosts check (pytest, datasette): a hook implementation whose name
matches no hook specification (`tampkit_register_checker`) is refused (pluggy's `check_pending`),
and so is a hook that returns anything but a list of its kind's specs; both are exit status 2
naming the plugin and its distribution. A plugin that fails to import, or whose hook raises, is
reported once on standard error and left out: the commands that do not need it still work, and
`tampkit plugins` lists it as broken. Implementations given as "module:attr" strings are imported
the first time they are used (tampkit.plugins.lazy). TAMPKIT_TRACE_PLUGINS=1 prints each hook
call and each such import on standard error.
"""

from __future__ import annotations

import difflib
import importlib
import os
import sys
import time
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any

import pluggy

from tampkit.core.errors import InputError
import tampkit.plugins.hookspecs as hookspecs
from tampkit.plugins.lazy import Lazy

KINDS = ("strategies", "checkers", "locations", "domains", "experiments")
WHAT = {"strategies": "strategy", "checkers": "checker", "locations": "placement generator",
        "domains": "domain", "experiments": "experiment"}
# the fields of each kind's spec that hold implementations: a callable or a "module:attr" string
CALLABLES = {"strategies": ("factory",), "checkers": ("factory",), "locations": ("generate", "count"),
             "domains": (), "experiments": ("run", "report")}
BUILTINS = "tampkit.plugins.builtins"
TRACE = "TAMPKIT_TRACE_PLUGINS"


def spec_classes() -> dict[str, type]:
    """The spec class each hook must return instances of, by kind."""
    from tampkit.domain_pack import DomainSpec
    from tampkit.experiments import ExperimentSpec
    from tampkit.core.feasibility import CheckerSpec
    from tampkit.tamp.strategy import StrategySpec
    from tampkit.world.locations import LocationsSpec

    return {"strategies": StrategySpec, "checkers": CheckerSpec, "locations": LocationsSpec,
            "domains": DomainSpec, "experiments": ExperimentSpec}


@dataclass(frozen=True)
class Registered:
    """A spec and the distribution (package) whose plugin registered it."""

    spec: object
    distribution: str
    plugin: str


@dataclass(frozen=True)
class Broken:
    """A plugin left out: it failed to import, or one of its hooks raised."""

    plugin: str
    distribution: str
    error: str

    def text(self) -> str:
        """One line: which plugin, of which distribution, and why."""
        return f"plugin {self.plugin!r} ({self.distribution}) is broken and left out: {self.error}"


@dataclass
class Registry:
    """Everything the loaded plugins registered, by kind and name, and the plugins left out."""

    strategies: dict[str, Registered] = field(default_factory=dict)
    checkers: dict[str, Registered] = field(default_factory=dict)
    locations: dict[str, Registered] = field(default_factory=dict)
    domains: dict[str, Registered] = field(default_factory=dict)
    experiments: dict[str, Registered] = field(default_factory=dict)
    broken: dict[str, Broken] = field(default_factory=dict)

    def get(self, kind: str, name: str, key: str | None = None):
        """The spec registered under name, or an InputError listing the known names (and any broken plugin)."""
        table: dict[str, Registered] = getattr(self, kind)
        if name not in table:
            known = ", ".join(sorted(table)) or "none"
            close = difflib.get_close_matches(str(name), list(table), n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            broken = "".join(f"; {b.text()}" for b in self.broken.values())
            raise InputError(f"unknown {WHAT[kind]} {name!r} ({hint}registered: {known}; `tampkit plugins` "
                             f"lists them){broken}", source=key)
        return table[name].spec


class _PluginManager(pluggy.PluginManager):
    """pluggy's manager, taking any function named tampkit_* as a hook implementation (as pytest takes
    pytest_*), so that a misspelt, undecorated one is refused instead of ignored."""

    def parse_hookimpl_opts(self, plugin, name: str):
        opts = super().parse_hookimpl_opts(plugin, name)
        if opts is None and name.startswith(f"{hookspecs.PROJECT}_"):
            attr = getattr(plugin, name, None)
            if callable(attr) and not isinstance(attr, type):
                return {}
        return opts


@dataclass
class Loaded:
    """A plugin manager with every plugin that imported, and the ones that did not."""

    pm: pluggy.PluginManager
    distributions: dict[str, str]                 # plugin name -> distribution
    broken: dict[str, Broken]


def _trace(message: str) -> None:
    if os.environ.get(TRACE, "") not in ("", "0"):
        print(f"tampkit: plugins: {message}", file=sys.stderr, flush=True)


def _entry_points():
    from importlib.metadata import entry_points

    return list(entry_points(group=hookspecs.PROJECT))


def plugin_manager(entry_points=None) -> Loaded:
    """A plugin manager with the hook specifications and every installed plugin that imports
    (entry_points: the group "tampkit"'s entry points, or objects with their name, value, dist and load)."""
    pm = _PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    dists: dict[str, str] = {}
    broken: dict[str, Broken] = {}
    for ep in _entry_points() if entry_points is None else entry_points:
        dist = getattr(getattr(ep, "dist", None), "name", None) or "?"
        if pm.get_plugin(ep.name) is not None or pm.is_blocked(ep.name):
            continue
        t0 = time.perf_counter()
        try:
            plugin = ep.load()
        except Exception as exc:    # noqa: BLE001 - whatever a plugin's import raises, it is that plugin's
            broken[ep.name] = Broken(ep.name, dist, f"importing {ep.value} raised {type(exc).__name__}: {exc}")
            continue
        _trace(f"imported plugin {ep.name!r} ({dist}) from {ep.value} in {1000 * (time.perf_counter() - t0):.1f} ms")
        if pm.is_registered(plugin):         # one module named by two entry points
            continue
        _register(pm, plugin, ep.name, dist)
        dists[ep.name] = dist
    # Running from a source tree without installed metadata still registers the built-ins,
    # through the same hooks (never twice).
    builtins = importlib.import_module(BUILTINS)
    if not pm.is_registered(builtins):
        _register(pm, builtins, "tampkit.builtins", "tampkit")
        dists["tampkit.builtins"] = "tampkit"
    _check_pending(pm, dists)
    return Loaded(pm, dists, broken)


def _register(pm: pluggy.PluginManager, plugin: object, name: str, dist: str) -> None:
    try:
        pm.register(plugin, name=name)
    except pluggy.PluginValidationError as exc:   # a hook taking arguments its specification does not give
        raise InputError(f"plugin {name!r} ({dist}): {exc}", source="plugins") from None


def _check_pending(pm: pluggy.PluginManager, dists: dict[str, str]) -> None:
    """pluggy's check_pending, as an InputError naming the plugin, its distribution and the nearest hook."""
    try:
        pm.check_pending()
    except pluggy.PluginValidationError:
        known = [n for n in dir(hookspecs) if n.startswith(f"{hookspecs.PROJECT}_")]
        for hook_name in sorted(pm.hook.__dict__):
            caller = getattr(pm.hook, hook_name)
            if hook_name.startswith("_") or caller.has_spec():
                continue
            for impl in caller.get_hookimpls():
                close = difflib.get_close_matches(hook_name, known, n=1)
                hint = f"did you mean {close[0]}? " if close else ""
                raise InputError(f"plugin {impl.plugin_name!r} ({dists.get(impl.plugin_name, '?')}) implements "
                                 f"{hook_name}, which is no tampkit hook ({hint}hooks: {', '.join(known)}; "
                                 "docs/plugins.md)", source="plugins") from None
        raise


def _checked(kind: str, returned: Any, cls: type, plugin: str, dist: str, hook: str) -> list:
    """What a hook returned, each spec checked and its "module:attr" strings made Lazy (InputError naming the plugin)."""
    who = f"plugin {plugin!r} ({dist})"
    if returned is None:
        return []
    if not isinstance(returned, (list, tuple)):
        raise InputError(f"{who}: {hook}() returned {type(returned).__name__}, expected a list of "
                         f"{cls.__name__}", source="plugins")
    out = []
    classes = spec_classes()
    for k, spec in enumerate(returned):
        if not isinstance(spec, cls):
            other = next((kd for kd, c in classes.items() if isinstance(spec, c)), None)
            also = f" (a {type(spec).__name__} is returned by tampkit_register_{other})" if other else ""
            raise InputError(f"{who}: {hook}() returned a {type(spec).__name__} at [{k}], expected "
                             f"{cls.__name__}{also}", source="plugins")
        name = getattr(spec, "name", None)
        if not isinstance(name, str) or not name.strip():
            raise InputError(f"{who}: {hook}() returned a {cls.__name__} at [{k}] without a name", source="plugins")
        changes = {}
        for attr in CALLABLES[kind]:
            value = getattr(spec, attr, None)
            if isinstance(value, str):
                changes[attr] = _traced(Lazy(value, plugin=plugin, distribution=dist,
                                             where=f"{WHAT[kind]} {name!r}"))
            elif value is not None and not callable(value):
                raise InputError(f"{who}: {cls.__name__} {name!r}: {attr} is a {type(value).__name__}, expected "
                                 "a callable or a \"module:attr\" string", source="plugins")
        out.append(replace(spec, **changes) if changes else spec)
    return out


def _traced(ref: Lazy) -> Lazy:
    """ref, printing its import when TAMPKIT_TRACE_PLUGINS is set."""
    if os.environ.get(TRACE, "") in ("", "0"):
        return ref
    load = ref.load

    def traced_load():
        first = ref._loaded is None
        t0 = time.perf_counter()
        out = load()
        if first:
            _trace(f"imported {ref.target} for {ref.where} of plugin {ref.plugin!r} ({ref.distribution}) in "
                   f"{1000 * (time.perf_counter() - t0):.1f} ms")
        return out

    ref.load = traced_load  # type: ignore[method-assign]
    return ref


def collect(loaded: Loaded) -> Registry:
    """Call every plugin's registration hooks, check what they return and index the specs by name."""
    pm, dists = loaded.pm, loaded.distributions
    reg = Registry(broken=dict(loaded.broken))
    classes = spec_classes()
    found: dict[str, list[tuple[str, list, str]]] = {kind: [] for kind in KINDS}
    for kind in KINDS:
        hook = f"tampkit_register_{kind}"
        caller = getattr(pm.hook, hook)
        # Calling each implementation on its own tells which plugin registered which name.
        for impl in reversed(caller.get_hookimpls()):
            plugin = impl.plugin_name
            if plugin in reg.broken:
                continue
            dist = dists.get(plugin) or ("tampkit" if plugin.startswith("tampkit") else plugin)
            t0 = time.perf_counter()
            try:
                returned = impl.function()
            except Exception as exc:   # noqa: BLE001 - a plugin's fault, reported as that plugin's
                reg.broken[plugin] = Broken(plugin, dist, f"{hook}() raised {type(exc).__name__}: {exc}")
                continue
            specs = _checked(kind, returned, classes[kind], plugin, dist, hook)
            _trace(f"{hook}() of {plugin!r} ({dist}) returned {len(specs)} "
                   f"[{', '.join(s.name for s in specs)}] in {1000 * (time.perf_counter() - t0):.1f} ms")
            found[kind].append((plugin, specs, dist))
    for kind in KINDS:
        table = getattr(reg, kind)
        for plugin, specs, dist in found[kind]:
            if plugin in reg.broken:         # a later hook of this plugin raised: all of it is left out
                continue
            for spec in specs:
                name = spec.name
                if name in table:
                    other = table[name]
                    raise InputError(f"{WHAT[kind]} {name!r} is "
                                     f"registered twice: by {other.distribution} ({other.plugin}) and by "
                                     f"{dist} ({plugin})", source="plugins")
                table[name] = Registered(spec, dist, plugin)
    return reg


@lru_cache(maxsize=1)
def registry() -> Registry:
    """The registry of this process (plugins are loaded once; a broken one is reported once)."""
    reg = collect(plugin_manager())
    for b in reg.broken.values():
        print(f"tampkit: warning: {b.text()} (`tampkit plugins` lists it)", file=sys.stderr)
    return reg
