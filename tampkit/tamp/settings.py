"""The settings as one solve reads them: plain data from a composed config, each plugin's settings
checked against its declared defaults, the placement generator's choice.

Below the application's schema (tampkit.config, which imports these): the solve and the strategies
need them, and they must not import the module that composes the config.
"""

from __future__ import annotations

import math
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf

from tampkit.core.errors import InputError


def plain(node) -> Any:
    """A config node as plain Python data (enums as their names)."""
    if isinstance(node, (DictConfig, ListConfig)):
        return OmegaConf.to_container(node, resolve=True, enum_to_str=True)
    return node


def did_you_mean(word: str, candidates, n: int = 1) -> str:
    """' (did you mean X?)' for the candidates closest to word, or ''."""
    import difflib

    close = difflib.get_close_matches(word, list(candidates), n=n, cutoff=0.6)
    if not close:
        return ""
    return " (did you mean " + " or ".join(close) + "?)"


def check_settings(values: dict, defaults: dict, where: str) -> None:
    """Check values against a plugin's declared defaults: known keys, the defaults' types, no nan (InputError names where.KEY)."""
    for key, value in values.items():
        if key == "name":
            continue
        if key not in defaults:
            raise InputError(f"unknown setting{did_you_mean(key, defaults)} "
                             f"(known: {', '.join(sorted(defaults)) or 'none'})", source=f"{where}.{key}")
        d = defaults[key]
        if d is None or value is None:
            continue
        if isinstance(d, bool):
            ok = isinstance(value, bool)
        elif isinstance(d, int):
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif isinstance(d, float):
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        elif isinstance(d, str):
            ok = isinstance(value, str)
        elif isinstance(d, (list, tuple)):
            ok = isinstance(value, (list, tuple))
        elif isinstance(d, dict):
            ok = isinstance(value, dict)
        else:
            ok = True
        if not ok:
            raise InputError(f"expected {type(d).__name__}, got {value!r}", source=f"{where}.{key}")
        if isinstance(value, float) and math.isnan(value):
            raise InputError("is not a number (nan)", source=f"{where}.{key}")


def location_choice(cfg: DictConfig, scene_locations: dict, reg) -> tuple[Any, dict]:
    """(generator spec, settings) for a scene: the command line's locations=NAME and
    locations.NAME.KEY over the scene file's `locations:` section, over the generator's defaults."""
    chosen = plain(cfg.locations) or {}
    name = chosen.get("name")
    return choose_locations(name, lambda n: chosen.get(n) or {}, scene_locations, reg)


def choose_locations(name: str | None, given, scene_locations: dict, reg) -> tuple[Any, dict]:
    """(generator spec, settings): generator name (None: the scene's choice, else grid) with
    given(name)'s settings over the scene file's `locations:` section, over the generator's defaults."""
    scene_locations = dict(scene_locations or {})
    chosen = name or scene_locations.get("generator") or "grid"
    spec = reg.get("locations", chosen, key="locations" if name else "scene: locations.generator")
    settings = dict(spec.defaults)
    if scene_locations.get("generator") == chosen:
        from_scene = {k: v for k, v in scene_locations.items() if k != "generator"}
        check_settings(from_scene, dict(spec.defaults), "scene: locations")
        settings.update(from_scene)
    settings.update({k: v for k, v in (given(chosen) or {}).items() if v is not None})
    return spec, settings
