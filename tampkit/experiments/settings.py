"""settings.json: the settings a run directory's results were made with, so that a resume may not mix
rows made with other settings, and no run replaces another experiment's results.

A run directory belongs to one experiment with one set of settings: the composed config, less what
the experiment varies itself (a sweep's resolutions and seeds) and what never changes a result
(what is printed, worker counts). Running into a directory that already holds results (results.csv
or summary.md) is a resume when both match, and bad input (exit 2) naming the keys when not.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from tampkit.core.errors import InputError, brief
from tampkit.io import read_json, write_json

SETTINGS_FILE = "settings.json"
RESULT_FILES = ("results.csv", "summary.md")
# Keys that never change a result: how much is printed, and how many local processes share the work.
IGNORED = ("verbose", "dataset.workers")


@dataclass(frozen=True)
class RunSettings:
    """What made a run directory's results: the experiment's name and its settings, flattened."""

    experiment: str                  # the experiment's name; "solve" for a run without one
    values: dict[str, Any]           # dotted key -> value (lists as lists)
    # the problem's files by content: "domain.file" / "domain.problem" / "domain.scene" -> SHA-256
    inputs: dict[str, str] = field(default_factory=dict)

    def to_json(self) -> dict:
        """The settings.json document."""
        doc: dict[str, Any] = {"experiment": self.experiment, "settings": self.values}
        if self.inputs:
            doc["inputs"] = self.inputs
        return doc


INPUT_KEYS = ("domain.file", "domain.problem", "domain.scene")


def file_digest(path: str | Path) -> str:
    """The SHA-256 of a file's bytes (read in blocks)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def with_inputs(current: RunSettings, cfg: DictConfig, reg) -> RunSettings:
    """current, with the contents of the domain's files (domain, problem, scene) it names.

    A resume compares these instead of the paths: a scene file edited since, at the same path, is
    other input; the same contents at another path are not.
    """
    from tampkit.from_config import resolve_domain

    spec, problem, scene = resolve_domain(cfg, reg)
    digests = {}
    for key, path in zip(INPUT_KEYS, (spec.domain, problem, scene)):
        if path:
            try:
                digests[key] = file_digest(path)
            except OSError as exc:
                raise InputError(f"cannot read ({exc.strerror or exc})", source=str(path)) from None
    return RunSettings(current.experiment, current.values, digests)


def _flatten(node: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(node, dict) and node:
        out: dict[str, Any] = {}
        for k, v in node.items():
            out.update(_flatten(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: node}


def _skipped(key: str, skip: tuple[str, ...]) -> bool:
    return any(key == s or key.startswith(s + ".") for s in skip)


def of_config(cfg: DictConfig | dict, varies: tuple[str, ...] = ()) -> RunSettings:
    """The settings of a composed config, less the keys in varies and IGNORED."""
    data = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True) if isinstance(cfg, DictConfig) else cfg
    data = {k: v for k, v in dict(data).items() if k != "hydra"}
    exp = data.get("experiment")
    name = str(exp.get("name") or "experiment") if isinstance(exp, dict) else "solve"
    values = {k: v for k, v in _flatten(data).items() if not _skipped(k, (*IGNORED, *varies))}
    return RunSettings(name, values)


def recorded(out_dir: Path, varies: tuple[str, ...] = ()) -> RunSettings | None:
    """The settings out_dir's results were made with: settings.json, else (a folder written before
    settings.json existed) its config.yaml; None when out_dir holds no results."""
    if not any((out_dir / f).is_file() for f in RESULT_FILES):
        return None
    path = out_dir / SETTINGS_FILE
    try:
        if path.is_file():
            doc = read_json(path, "settings record")
            if not (isinstance(doc, dict) and isinstance(doc.get("settings"), dict)):
                raise ValueError("expected {experiment, settings}")
            values = {k: v for k, v in doc["settings"].items() if not _skipped(k, (*IGNORED, *varies))}
            inputs = doc.get("inputs") if isinstance(doc.get("inputs"), dict) else {}
            return RunSettings(str(doc.get("experiment")), values, {str(k): str(v) for k, v in inputs.items()})
        path = out_dir / "config.yaml"
        if path.is_file():
            return of_config(OmegaConf.to_container(OmegaConf.load(path), resolve=False), varies)
    except Exception as exc:       # json, yaml and decoding errors: a damaged record
        raise InputError(f"cannot be read ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__}), so "
                         "it is unknown what settings the results here were made with; use a new folder",
                         source=str(path)) from None
    raise InputError("holds results but no settings.json or config.yaml, so it is unknown what settings they "
                     "were made with; use a new folder", source=str(out_dir))


def _show(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ",".join(_show(v) for v in value) + "]"
    return str(value)


def check(out_dir: Path, current: RunSettings, varies: tuple[str, ...] = ()) -> bool:
    """Refuse (InputError) a run whose results would mix with or replace results made otherwise;
    True when out_dir holds results made with the same settings (a resume)."""
    before = recorded(out_dir, varies)
    if before is None:
        return False
    held = ", ".join(f for f in RESULT_FILES if (out_dir / f).is_file())
    if before.experiment != current.experiment:
        raise InputError(f"holds the results of {_what(before.experiment)} ({held}); this run is "
                         f"{_what(current.experiment)} and would replace them; use a new folder "
                         "(hydra.run.dir=DIR)", source=str(out_dir))
    # the files both know by content are compared by content, not by where they are
    changed = sorted(k for k in set(before.inputs) & set(current.inputs) if before.inputs[k] != current.inputs[k])
    if changed:
        k = changed[0]
        name = current.values.get(k) or before.values.get(k) or k
        raise InputError(f"the results here were made from other contents of {k} ({brief(str(name), 200)} has "
                         "changed since, or names another file); use a new folder, or the files they were made "
                         "from", source=str(out_dir / "results.csv" if (out_dir / "results.csv").is_file() else out_dir))
    by_content = set(before.inputs) & set(current.inputs)
    before = _as_now(before, current)
    # a setting newer than the record (a folder made by an older tampkit) matches at its default
    defaults = _defaults()
    keys = sorted(k for k in set(before.values) | set(current.values)
                  if k not in by_content
                  and before.values.get(k, _ABSENT) != current.values.get(k, _ABSENT)
                  and not (k not in before.values and current.values.get(k) == defaults.get(k, _ABSENT)))
    if keys:
        def side(values: dict) -> str:
            shown = ", ".join(f"{k}={_show(values[k])}" if k in values else f"no {k}" for k in keys[:5])
            return shown + (f" (and {len(keys) - 5} more)" if len(keys) > 5 else "")
        first = "results.csv" if (out_dir / "results.csv").is_file() else held
        raise InputError(f"was made with {side(before.values)}; this run has {side(current.values)}; "
                         "use a new folder or the same settings", source=str(out_dir / first))
    return True


_ABSENT = object()


def _defaults() -> dict[str, Any]:
    """The top-level settings' defaults, flattened (tampkit.config's schema)."""
    from tampkit.config import TampkitConfig

    return _flatten(OmegaConf.to_container(OmegaConf.structured(TampkitConfig), enum_to_str=True))


def _as_now(before: RunSettings, current: RunSettings) -> RunSettings:
    """A record made by an older tampkit in today's layout: the experiment-only sections (dataset.*,
    train.*) were in every run's settings, read only by the experiments that now pull them in; the
    top-level generalisation and max_horizon held the strategy's value, which is now its own
    (strategy.KEY), the top-level keys being shortcuts left null."""
    from tampkit.config import EXPERIMENT_SECTIONS, SHORTCUTS

    values = dict(before.values)
    for section in EXPERIMENT_SECTIONS:
        if not any(k.startswith(f"{section}.") for k in current.values):
            values = {k: v for k, v in values.items() if not k.startswith(f"{section}.")}
    for key in SHORTCUTS:
        if (current.values.get(key, _ABSENT) is None and values.get(key) is not None
                and values.get(key) == values.get(f"strategy.{key}")):
            values[key] = None
    return RunSettings(before.experiment, values, before.inputs)


def _what(experiment: str) -> str:
    return "a single solve" if experiment == "solve" else f"experiment {experiment}"


def record(out_dir: Path, current: RunSettings) -> None:
    """Write settings.json (atomically) before the first result."""
    write_json(out_dir / SETTINGS_FILE, current.to_json())
