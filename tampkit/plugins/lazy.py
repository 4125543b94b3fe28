"""Implementations named as "module:attr": imported the first time they are called.

A spec may give its factory (a checker's or a strategy's), its generator (a placement
generator's) or its runner (an experiment's) as a string such as
``"tampkit_reach.checker:ReachChecker"``. Listing the plugins and composing the settings then
imports none of the implementations; a solve imports the ones it uses.
"""

from __future__ import annotations

import importlib
from typing import Any, Callable

from tampkit.core.errors import InputError


class Lazy:
    """A callable named "module:attr" (attr may be dotted), imported on its first call."""

    def __init__(self, target: str, *, plugin: str = "?", distribution: str = "?", where: str = "plugins"):
        self.target = target
        self.plugin = plugin
        self.distribution = distribution
        self.where = where
        self._loaded: Callable[..., Any] | None = None
        module, sep, attr = target.partition(":")
        if not sep or not module or not attr:
            raise InputError(f"{target!r} is not \"module:attr\" (plugin {plugin!r} of {distribution})",
                             source=where)
        self.module_name, self.attr = module, attr
        self.__module__ = module      # the implementation's module (what generated documentation reads)

    def load(self) -> Callable[..., Any]:
        """The implementation itself, imported now if it is not yet (InputError naming the plugin)."""
        if self._loaded is None:
            who = f"plugin {self.plugin!r} ({self.distribution})"
            try:
                obj: Any = importlib.import_module(self.module_name)
            except Exception as exc:   # noqa: BLE001 - whatever the plugin's module raises on import
                raise InputError(f"{who}: cannot import {self.module_name} (for {self.target}): "
                                 f"{type(exc).__name__}: {exc}", source=self.where) from exc
            for part in self.attr.split("."):
                try:
                    obj = getattr(obj, part)
                except AttributeError:
                    raise InputError(f"{who}: {self.module_name} has no {self.attr} (for {self.target})",
                                     source=self.where) from None
            if not callable(obj):
                raise InputError(f"{who}: {self.target} is not callable", source=self.where)
            self._loaded = obj
        return self._loaded

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self.load()(*args, **kwargs)

    def __repr__(self) -> str:
        return f"Lazy({self.target!r})"


def load(ref: Any) -> Any:
    """What ref stands for: the implementation behind a Lazy, anything else as it is."""
    return ref.load() if isinstance(ref, Lazy) else ref
