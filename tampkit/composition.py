"""conf/config.yaml composed for one command without Hydra, when the overrides need nothing Hydra adds.

A solve or a check composes one config and launches nothing; importing Hydra and running its
composition costs more than the rest of a small solve. This module repeats what Hydra's
composition does for the configs tampkit ships, in the same order with the same OmegaConf calls:
the defaults list of the primary config (the schema node, one option per group, then `_self_`),
each option embedded under its group's key, the struct flag set on the root, then each value
override applied with ``OmegaConf.update(cfg, key, value, merge=True)``.

It takes only the overrides whose meaning is plain: ``group=option`` for a group of the defaults
list and ``key=value`` with a number, true/false, null, a plain or quoted string, or a flat list of
those. For anything else (``+`` and ``~`` forms, interpolations, sweeps, a group option with a
defaults list of its own, two choices of one group) it answers None, and the caller composes with
Hydra, which also gives every error its usual wording. tests/test_composition.py holds the two
compositions equal, key by key and type by type, over the documented overrides.
"""

from __future__ import annotations

import re
from typing import Any, Callable

from omegaconf import DictConfig, OmegaConf, open_dict

__all__ = ["compose_plain", "parse_value"]

_KEY = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*\Z")
_INT = re.compile(r"[+-]?(0|[1-9][0-9]*)\Z")
_FLOAT = re.compile(r"[+-]?([0-9]+\.[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?\Z|[+-]?[0-9]+[eE][+-]?[0-9]+\Z")
_WORD = re.compile(r"[A-Za-z_/.][A-Za-z0-9_./:@%-]*\Z")
_QUOTED = re.compile(r"'[^'\\$]*'\Z|\"[^\"\\$]*\"\Z")
_NOT_PLAIN = object()


def parse_value(text: str) -> Any:
    """An override's value as Hydra's grammar reads it, or _NOT_PLAIN where it is not a plain value."""
    if text.startswith("[") and text.endswith("]"):
        inner = text[1:-1]
        if not inner:
            return []
        items = [parse_value(t) for t in inner.split(",")]
        return _NOT_PLAIN if any(i is _NOT_PLAIN or isinstance(i, list) for i in items) else items
    if _INT.match(text):
        return int(text)
    if _FLOAT.match(text):
        return float(text)
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    if low == "null":
        return None
    if low.lstrip("+-") in ("inf", "nan"):
        return _NOT_PLAIN
    if _QUOTED.match(text):
        return text[1:-1]
    if _WORD.match(text):
        return text
    return _NOT_PLAIN


def compose_plain(primary: DictConfig, overrides: list[str], node: Callable[[str, str], DictConfig | None],
                  schema: Callable[[str], DictConfig | None]) -> DictConfig | None:
    """The composed config, or None where Hydra must compose it.

    primary: conf/config.yaml as loaded; node(group, option): that option's config (None: unknown,
    or one this module does not compose); schema(name): a schema node the defaults list names.
    """
    defaults = primary.get("defaults")
    if defaults is None:
        return None
    chosen: dict[str, str] = {}
    order: list[tuple[str, str | None]] = []        # (group, option) or (schema name, None), "_self_"
    for entry in defaults:
        if isinstance(entry, str):
            order.append((entry, None))
        elif isinstance(entry, DictConfig) and len(entry) == 1:
            (group, option), = entry.items()
            if not isinstance(option, str) or "@" in group or "/" in group:
                return None
            order.append((group, option))
            chosen[group] = option
        else:
            return None
    values: list[tuple[str, Any]] = []
    picked: set[str] = set()
    for text in overrides:
        key, eq, raw = text.partition("=")
        if not eq or not _KEY.match(key):
            return None
        value = parse_value(raw)
        if value is _NOT_PLAIN:
            return None
        if key in chosen:
            if key in picked or not isinstance(value, str) or not _KEY.match(value):
                return None
            picked.add(key)
            chosen[key] = value
        else:
            values.append((key, value))
    cfg = OmegaConf.create()
    for name, option in order:
        if option is None:
            if name == "_self_":
                own = primary.copy()
                with open_dict(own):
                    own.pop("defaults", None)
                    own.pop("hydra", None)
                cfg.merge_with(own)
                continue
            loaded = schema(name)
        else:
            loaded = node(name, chosen[name])
            if loaded is not None:
                if "defaults" in loaded:
                    return None
                embedded = OmegaConf.create()
                OmegaConf.update(embedded, name, loaded, merge=False)
                loaded = embedded
        if loaded is None:
            return None
        cfg.merge_with(loaded)
    OmegaConf.set_struct(cfg, True)
    for key, value in values:
        OmegaConf.update(cfg, key, value, merge=True)
    return cfg

