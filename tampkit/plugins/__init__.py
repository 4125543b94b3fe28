"""Plugins: hook specifications, the plugin manager and the registration of the built-ins."""

from tampkit.plugins.hookspecs import hookimpl
from tampkit.plugins.manager import Registry, registry

__all__ = ["hookimpl", "Registry", "registry"]
