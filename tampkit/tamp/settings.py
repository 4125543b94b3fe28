"""The settings as one solve reads them: plain data from a composed config, each plugin's settings
as an object of its settings dataclass (OmegaConf checks the types, the dataclass the ranges), the
placement generator's choice.

Below the application's schema (tampkit.config, which imports these): the solve and the strategies
need them, and they must not import the module that composes the config.
"""

from __future__ import annotations

from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf

from tampkit.core.errors import InputError
from tampkit.core.settings import where_of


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


_OMEGACONF_TYPES = {"Integer": "int", "Float": "float", "Boolean": "bool", "String": "str"}


def omegaconf_message(text: str) -> str:
    """OmegaConf's first line about a value in tampkit's words ("expected float, got 'x'")."""
    import re

    m = re.match(r"Value '(.*?)' (?:of type '\w+' )?could not be converted to (\w+)", text)
    if m:
        return f"expected {_OMEGACONF_TYPES.get(m.group(2), m.group(2))}, got '{m.group(1)}'"
    m = re.match(r"Value '(.*)' is not a valid bool", text)
    if m:
        return f"expected true or false, got '{m.group(1)}'"
    m = re.match(r"Invalid value '(.*)', expected one of \[(.*)\]", text)
    if m:
        return f"expected one of {m.group(2)}, got '{m.group(1)}'"
    if text.startswith("Non optional field cannot be assigned None") or "is not Optional" in text:
        return "expected a value, got null"
    return text


def settings_object(cls: type, values: Any, where: str, *, skip: tuple[str, ...] = ("name",)) -> Any:
    """An instance of settings dataclass cls from values (a mapping over its defaults, or an instance):
    OmegaConf checks the keys and types, cls's __post_init__ the ranges; InputError names where.KEY.

    skip: keys of values that are not settings (a strategy's `name`)."""
    from omegaconf.errors import OmegaConfBaseException

    if isinstance(values, cls):
        return values
    given = {k: v for k, v in dict(values or {}).items() if k not in skip}
    known = list(cls.__dataclass_fields__)
    unknown = [k for k in given if k not in known]
    if unknown:
        raise InputError(f"unknown setting{did_you_mean(str(unknown[0]), known)} "
                         f"(known: {', '.join(sorted(known)) or 'none'})", source=f"{where}.{unknown[0]}")
    node = OmegaConf.structured(cls)
    OmegaConf.set_readonly(node, False)          # a frozen dataclass: its instance stays frozen
    for key, value in given.items():
        try:
            node[key] = value
        except OmegaConfBaseException as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise InputError(omegaconf_message(first), source=f"{where}.{key}") from None
    try:
        return OmegaConf.to_object(node)
    except InputError as exc:
        raise where_of(exc, cls, where) from None


def check_settings(values: dict, settings: type, where: str) -> None:
    """Check values against a plugin's settings dataclass (InputError names where.KEY)."""
    settings_object(settings, values, where)


def location_choice(cfg: DictConfig, scene_locations: dict, reg) -> tuple[Any, dict]:
    """(generator spec, settings) for a scene: the command line's locations=NAME and
    locations.NAME.KEY over the scene file's `locations:` section, over the generator's defaults."""
    chosen = plain(cfg.locations) or {}
    name = chosen.get("name")
    return choose_locations(name, lambda n: chosen.get(n) or {}, scene_locations, reg)


def choose_locations(name: str | None, given, scene_locations: dict, reg) -> tuple[Any, Any]:
    """(generator spec, settings object): generator name (None: the scene's choice, else grid) with
    given(name)'s settings over the scene file's `locations:` section, over the generator's defaults."""
    scene_locations = dict(scene_locations or {})
    chosen = name or scene_locations.get("generator") or "grid"
    spec = reg.get("locations", chosen, key="locations" if name else "scene: locations.generator")
    values: dict[str, Any] = {}
    if scene_locations.get("generator") == chosen:
        from_scene = {k: v for k, v in scene_locations.items() if k != "generator"}
        settings_object(spec.settings, from_scene, "scene: locations")      # the scene's own faults, named so
        values.update(from_scene)
    values.update({k: v for k, v in (given(chosen) or {}).items() if v is not None})
    return spec, settings_object(spec.settings, values, f"locations.{chosen}")
