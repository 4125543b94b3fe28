"""A plugin's settings: a dataclass its spec declares (`settings=`), the one source of its defaults.

Every strategy, checker and placement generator declares its settings as a dataclass: the type
hints are the types OmegaConf checks when the settings are composed, `__post_init__` checks the
ranges (raising InputError with `source=` the field's name; the framework adds the section, so a
user reads `checkers.motion.planning_time`), and the field defaults are the only defaults. The
plugin receives an instance of it, read by attribute (`settings.planning_time`).

A plugin written against the older `defaults={...}` mapping still works: its mapping becomes a
dataclass made here (types from the values), whose instances also answer `settings["key"]`, and
a DeprecationWarning says to declare the dataclass instead.

No OmegaConf here (tampkit.tamp.settings composes and checks values against these classes).
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import re
import sys
import typing
import warnings
from typing import Any, Iterator, Mapping, Optional

from tampkit.core.errors import InputError

__all__ = ["MappingAccess", "NoSettings", "defaults_of", "field_help", "field_types", "is_settings_class",
           "settings_class"]


@dataclasses.dataclass(frozen=True)
class NoSettings:
    """The settings of a plugin that has none."""


class MappingAccess:
    """Read access by key as well as by attribute: what a plugin written for `defaults={...}` expects."""

    def __getitem__(self, key: str) -> Any:
        if key not in self.__dataclass_fields__:        # type: ignore[attr-defined]
            raise KeyError(key)
        return getattr(self, key)

    def get(self, key: str, default: Any = None) -> Any:
        """The value of key, or default where there is no such setting."""
        return getattr(self, key) if key in self.__dataclass_fields__ else default   # type: ignore[attr-defined]

    def keys(self) -> list[str]:
        """The settings' names."""
        return list(self.__dataclass_fields__)            # type: ignore[attr-defined]

    def items(self) -> list[tuple[str, Any]]:
        """(name, value) of every setting."""
        return [(k, getattr(self, k)) for k in self.keys()]

    def __iter__(self) -> Iterator[str]:
        return iter(self.keys())

    def __len__(self) -> int:
        return len(self.keys())

    def __contains__(self, key: object) -> bool:
        return key in self.__dataclass_fields__           # type: ignore[attr-defined]


def is_settings_class(cls: Any) -> bool:
    """True for a dataclass type (not an instance) every field of which has a default."""
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        return False
    return all(f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
               for f in dataclasses.fields(cls))


def _type_of(value: Any) -> Any:
    if value is None:
        return Any
    for t in (bool, int, float, str):
        if isinstance(value, t):
            return t
    if isinstance(value, (list, tuple)):
        return typing.List[Any]
    if isinstance(value, dict):
        return typing.Dict[str, Any]
    return Any


def _from_defaults(name: str, defaults: Mapping[str, Any]) -> type:
    """A dataclass for an older plugin's defaults mapping: each field typed as its default is (None: any value)."""
    fields = []
    for key, value in dict(defaults).items():
        if not isinstance(key, str) or not key.isidentifier():
            raise TypeError(f"setting name {key!r} of {name!r} is not a Python identifier")
        t = _type_of(value)
        if t is Any or value is None:
            fields.append((key, Optional[Any], dataclasses.field(default=None)))
        elif isinstance(value, (list, tuple, dict)):
            frozen = list(value) if isinstance(value, (list, tuple)) else dict(value)
            fields.append((key, t, dataclasses.field(default_factory=lambda v=frozen: type(v)(v))))
        else:
            fields.append((key, t, dataclasses.field(default=value)))
    cls_name = "".join(p.capitalize() for p in re.split(r"\W+", name) if p) + "Settings"
    return dataclasses.make_dataclass(cls_name or "PluginSettings", fields, bases=(MappingAccess,))


def settings_class(name: str, settings: Any, defaults: Mapping[str, Any] | None, kind: str) -> type:
    """The settings dataclass of a spec: settings= as given, or one made from an older defaults= mapping."""
    if settings is not None:
        if defaults and dict(defaults) != defaults_of(settings):     # (dataclasses.replace passes both)
            raise TypeError(f"{kind} {name!r}: give settings= (a dataclass) or defaults=, not both")
        if not is_settings_class(settings):
            raise TypeError(f"{kind} {name!r}: settings= must be a dataclass type whose fields all have defaults, "
                            f"not {settings!r}")
        return settings
    if not defaults:
        return NoSettings
    if not isinstance(defaults, Mapping):
        raise TypeError(f"{kind} {name!r}: defaults= must be a mapping, not {type(defaults).__name__}")
    warnings.warn(f"{kind} {name!r} declares defaults={{...}}: declare a settings dataclass (settings=...) "
                  "instead (docs/plugins.md)", DeprecationWarning, stacklevel=4)
    return _from_defaults(name, defaults)


def defaults_of(cls: type) -> dict[str, Any]:
    """name -> default of every field of a settings dataclass (fresh copies of list and dict defaults)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        out[f.name] = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
    return out


@functools.lru_cache(maxsize=None)
def field_types(cls: type) -> dict[str, Any]:
    """name -> resolved type hint of every field of a settings dataclass (do not change the answer)."""
    module = sys.modules.get(cls.__module__)
    hints = typing.get_type_hints(cls, vars(module) if module is not None else None)
    return {f.name: hints.get(f.name, Any) for f in dataclasses.fields(cls)}


def field_help(cls: type) -> dict[str, str]:
    """name -> the comment beside each field in the class's source (continued on comment lines aligned under it)."""
    out: dict[str, str] = {}
    for klass in reversed([k for k in cls.__mro__ if dataclasses.is_dataclass(k)]):
        try:
            source = inspect.getsource(klass)
        except (OSError, TypeError):
            continue
        out.update(trailing_comments(source))
    return {f.name: out[f.name] for f in dataclasses.fields(cls) if f.name in out}


def trailing_comments(source: str) -> dict[str, str]:
    """name -> comment of lines `name: type = default  # comment` (or `"name": value,  # comment`),
    each continued by the comment-only lines whose "#" stands in the same column."""
    out: dict[str, str] = {}
    last: tuple[str, int] | None = None
    for line in source.splitlines():
        stripped = line.lstrip()
        if stripped.startswith("#"):
            if last is not None and line.index("#") == last[1]:
                out[last[0]] += " " + stripped.lstrip("#").strip()
                continue
            last = None
            continue
        last = None
        m = re.match(r'\s*"?(\w+)"?\s*:\s*[^#]*?(#\s*(.+))$', line)
        if m and m.group(1) not in out:
            out[m.group(1)] = m.group(3).strip()
            last = (m.group(1), m.start(2))
    return out


def where_of(exc: InputError, cls: type, where: str) -> InputError:
    """exc raised by cls's __post_init__, its source (a field's name) put under where (`checkers.motion`)."""
    source = exc.source or ""
    head = source.split(".")[0].split("[")[0]
    if head in getattr(cls, "__dataclass_fields__", {}) and not source.startswith(f"{where}."):
        return InputError(exc.detail, source=f"{where}.{source}")
    return exc


def build(cls: type, values: Any, where: str) -> Any:
    """An instance of settings class cls from values (a mapping over its defaults, or an instance),
    its __post_init__ checks naming where.KEY. Types are not converted: tampkit.tamp.settings.settings_object
    checks them first, where the values come from a user."""
    if isinstance(values, cls):
        return values
    given = dict(values or {})
    known = list(cls.__dataclass_fields__)       # type: ignore[attr-defined]
    unknown = [k for k in given if k not in known]
    if unknown:
        import difflib

        close = difflib.get_close_matches(str(unknown[0]), known, n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]}?)" if close else ""
        raise InputError(f"unknown setting{hint} (known: {', '.join(sorted(known)) or 'none'})",
                         source=f"{where}.{unknown[0]}")
    types = field_types(cls)
    for key, value in list(given.items()):
        given[key] = _typed(value, types[key], f"{where}.{key}")
    try:
        return cls(**given)
    except InputError as exc:
        raise where_of(exc, cls, where) from None


def _typed(value: Any, hint: Any, key: str) -> Any:
    """value as a field of type hint takes it (an int for a float, an enum's name for the enum), or an InputError."""
    import enum

    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any or isinstance(hint, typing.TypeVar):
        return value
    if origin is typing.Union:
        if value is None and type(None) in args:
            return None
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1:
            return _typed(value, rest[0], key)
        return value
    if value is None:
        raise InputError(f"expected {_name(hint)}, got null", source=key)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        if isinstance(value, hint):
            return value
        names = [m.name for m in hint]
        if isinstance(value, str) and value in names:
            return hint[value]
        raise InputError(f"expected one of {', '.join(names)}, got {value!r}", source=key)
    if hint is bool:
        if isinstance(value, bool):
            return value
    elif hint is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif hint is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            try:
                return float(value)
            except OverflowError:
                return value            # too big for a float: the range check says so
    elif hint is str:
        if isinstance(value, str):
            return value
    elif origin in (list, tuple) or hint in (list, tuple):
        if isinstance(value, (list, tuple)):
            inner = args[0] if args else Any
            return [_typed(v, inner, f"{key}[{i}]") for i, v in enumerate(value)]
    elif origin is dict or hint is dict:
        if isinstance(value, Mapping):
            return dict(value)
    else:
        return value                    # a type this check does not know: the dataclass decides
    raise InputError(f"expected {_name(hint)}, got {value!r}", source=key)


def _name(hint: Any) -> str:
    return getattr(hint, "__name__", None) or str(hint).replace("typing.", "")
