"""The plugin manager: loads the entry-point group "tampkit" and collects what plugins register."""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from functools import lru_cache

import pluggy

from tampkit.core.errors import InputError
import tampkit.plugins.hookspecs as hookspecs

KINDS = ("strategies", "checkers", "locations", "domains", "experiments")


@dataclass(frozen=True)
class Registered:
    """A spec and the distribution (package) whose plugin registered it."""

    spec: object
    distribution: str
    plugin: str


@dataclass
class Registry:
    """Everything the loaded plugins registered, by kind and name."""

    strategies: dict[str, Registered] = field(default_factory=dict)
    checkers: dict[str, Registered] = field(default_factory=dict)
    locations: dict[str, Registered] = field(default_factory=dict)
    domains: dict[str, Registered] = field(default_factory=dict)
    experiments: dict[str, Registered] = field(default_factory=dict)

    def get(self, kind: str, name: str, key: str | None = None):
        """The spec registered under name, or an InputError listing the known names."""
        table: dict[str, Registered] = getattr(self, kind)
        if name not in table:
            import difflib

            known = ", ".join(sorted(table)) or "none"
            what = {"strategies": "strategy", "locations": "location generator"}.get(kind, kind[:-1])
            close = difflib.get_close_matches(str(name), list(table), n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise InputError(f"unknown {what} {name!r} ({hint}registered: {known}; `tampkit plugins` lists them)",
                             source=key)
        return table[name].spec


def plugin_manager() -> pluggy.PluginManager:
    """A plugin manager with the hook specifications and every installed plugin loaded."""
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    pm.load_setuptools_entrypoints(hookspecs.PROJECT)
    # Running from a source tree without installed metadata still registers the built-ins,
    # through the same hooks (never twice).
    builtins = importlib.import_module("tampkit.plugins.builtins")
    if not pm.is_registered(builtins):
        pm.register(builtins, name="tampkit.builtins")
    return pm


def _distributions(pm: pluggy.PluginManager) -> dict[int, str]:
    out = {}
    for plugin, dist in pm.list_plugin_distinfo():
        name = getattr(dist, "project_name", None) or getattr(dist, "metadata", {}).get("name", "?")
        out[id(plugin)] = name
    return out


def collect(pm: pluggy.PluginManager) -> Registry:
    """Call every plugin's registration hooks and index the specs by name."""
    reg = Registry()
    dists = _distributions(pm)
    for kind in KINDS:
        caller = getattr(pm.hook, f"tampkit_register_{kind}")
        table = getattr(reg, kind)
        # Calling each implementation on its own tells which plugin registered which name.
        for impl in reversed(caller.get_hookimpls()):
            plugin = impl.plugin
            dist = dists.get(id(plugin))
            if dist is None:
                modname = getattr(plugin, "__name__", type(plugin).__name__)
                dist = "tampkit" if modname.startswith("tampkit.") else modname
            specs = impl.function() or []
            for spec in specs:
                name = spec.name
                if name in table:
                    other = table[name]
                    what = {"strategies": "strategy", "locations": "location generator"}.get(kind, kind[:-1])
                    raise InputError(f"{what} {name!r} is "
                                     f"registered twice: by {other.distribution} ({other.plugin}) and by "
                                     f"{dist} ({impl.plugin_name})", source="plugins")
                table[name] = Registered(spec, dist, impl.plugin_name)
    return reg


@lru_cache(maxsize=1)
def registry() -> Registry:
    """The registry of this process (plugins are loaded once)."""
    return collect(plugin_manager())
