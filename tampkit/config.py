"""Settings: one place. The Hydra schema, composition, and validation against the plugins' specs.

conf/config.yaml composes the groups strategy/, feasibility/, domain/ and (with +experiment=NAME)
experiment/. The schema below types the top-level keys, so a wrong key or type is an error that
names the key. Each strategy, checker and placement generator declares a settings dataclass
(tampkit.core.settings): stored in Hydra's ConfigStore under its group (strategy/NAME, and in the
schema under checkers.NAME and locations.NAME), so OmegaConf checks the types as the settings are
composed and the dataclass's __post_init__ checks the ranges. Strategies, checkers and domains
registered by plugins without a YAML file of their own become group options, so
`feasibility=their_name` works with no change to tampkit.

The settings only experiments read (dataset.*, train.*) are not in the root schema: an experiment
that uses them pulls their schema into its defaults list (`- /schema/dataset@dataset`).

This module does not load plugins: the functions that need them take the registry as an argument
(`tampkit.plugins.manager.registry()`), so that plugins, which import this module, never import the
module that loads them.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from importlib import resources
from typing import Any, Dict, List, Optional

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from tampkit.core.errors import InputError
from tampkit.core.settings import field_types
from tampkit.strategies.settings import Generalisation
from tampkit.tamp.settings import check_settings, omegaconf_message, settings_object
from tampkit.tamp.settings import choose_locations, did_you_mean, location_choice, plain

__all__ = ["EXPERIMENT_SECTIONS", "Generalisation", "SHORTCUTS", "TampkitConfig", "apply_shortcuts",
           "check_settings", "choose_locations", "compose", "did_you_mean", "group_options", "known_keys",
           "location_choice", "plain", "prepare_config_store", "register_resolvers", "store_experiment_schemas",
           "strategy_settings", "validate"]

CONFIG_MODULE = "tampkit.conf"


@dataclass
class DomainConfig:
    """Which problem: a registered domain by name, or files (file/problem/scene paths)."""

    name: str = "unpack"             # a registered domain (`tampkit plugins`); domain=PATH sets file/problem/scene
    file: Optional[str] = None       # a domain.pddl path instead of a registered name
    problem: Optional[str] = None    # default: the pack's problem
    scene: Optional[str] = None      # default: the pack's scene (none for symbolic domains)


@dataclass
class FeasibilityConfig:
    """The checkers asked, in order; screens first, the refiner (e.g. motion) last."""

    name: str = "motion"             # the name the plan document records
    pipeline: List[str] = field(default_factory=lambda: ["motion"])   # checker names in order: screens, then one refiner


@dataclass
class RobotSetupConfig:
    """The robot of a dataset's scenes: a learned checker is trained for one robot set-up."""

    urdf: str = "iiwa_gripper"                   # a shipped robot by name, or a URDF path
    base_position: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.6])   # metres, world frame
    mount_size: List[float] = field(default_factory=lambda: [0.2, 0.2, 0.6])   # a static box under the base, standing on the floor; [] for none


@dataclass
class SamplerConfig:
    """Ranges of the scene sampler (metres; [low, high] ranges are sampled uniformly)."""

    target_xy: List[float] = field(default_factory=lambda: [-0.85, 0.85])    # the target's x and y: the robot's whole workspace and beyond
    support_height: List[float] = field(default_factory=lambda: [-0.45, 0.4])   # the table top's height
    support_size: List[float] = field(default_factory=lambda: [0.5, 1.2])       # each side of the table top
    target_size: List[float] = field(default_factory=lambda: [0.03, 0.055])     # each side of the target's footprint (the fingers open 6 cm)
    target_height: List[float] = field(default_factory=lambda: [0.05, 0.2])     # the target's height
    neighbour_weights: List[float] = field(default_factory=lambda: [0.12, 0.12, 0.12, 0.11, 0.11, 0.1, 0.1, 0.1, 0.12])   # relative frequency of 0 ... 8 neighbours
    neighbour_size: List[float] = field(default_factory=lambda: [0.01, 0.15])   # each side of a neighbour's footprint (1 cm: walls)
    neighbour_height: List[float] = field(default_factory=lambda: [0.03, 0.3])  # a neighbour's height
    close_fraction: float = 0.6            # share of neighbours placed close to the target ...
    close_gap: List[float] = field(default_factory=lambda: [0.002, 0.03])       # ... with this gap between the footprints; the others with far_gap
    far_gap: List[float] = field(default_factory=lambda: [0.03, 0.2])           # the gap of the other neighbours
    block_fraction: float = 0.3            # share of scenes whose neighbours fill cells of a 3 x 3 block around the target
    overlap_fraction: float = 0.03         # share of (scattered) neighbours that overlap the target's footprint
    shelf_fraction: float = 0.15           # share of scenes whose support is a board (a shelf) ...
    shelf_size: List[float] = field(default_factory=lambda: [0.2, 0.6])         # ... this wide, each side (also the overhead boards')
    shelf_thickness: List[float] = field(default_factory=lambda: [0.01, 0.04])  # a board's thickness
    shelf_drop: List[float] = field(default_factory=lambda: [0.1, 0.4])         # ... over a table this far below the board's bottom
    stack_fraction: float = 0.12           # share of scenes whose target stands on a box ...
    stack_height: List[float] = field(default_factory=lambda: [0.03, 0.15])     # ... this tall
    overhead_fraction: float = 0.12        # share of scenes with a board above the target ...
    overhead_gap: List[float] = field(default_factory=lambda: [0.01, 0.2])      # ... this far above the target's top
    wall_fraction: float = 0.3             # share of scenes with one or two thin static walls beside the target (a slot) ...
    wall_thickness: List[float] = field(default_factory=lambda: [0.005, 0.02])  # ... this thick ...
    wall_height: List[float] = field(default_factory=lambda: [0.03, 0.2])       # ... this tall ...
    wall_length: List[float] = field(default_factory=lambda: [0.08, 0.4])       # ... this long ...
    wall_gap: List[float] = field(default_factory=lambda: [0.003, 0.05])        # ... this far from the target's footprint
    post_fraction: float = 0.7             # share of scenes with a board (overhead, else the shelf) whose edge stands on two posts ...
    post_size: List[float] = field(default_factory=lambda: [0.02, 0.05])        # ... this wide, each side
    board_wall_fraction: float = 0.0       # share of scenes with a board overhead and no walls beside the target whose walls stand on that board
    window: float = 0.5                    # neighbours lie inside this target-centred square (the NFC image)
    desk_window: List[float] = field(default_factory=lambda: [0.8, 0.6])        # the target lies inside this table-centred window (the small DVH image)
    mount_clearance: float = 0.02          # the table keeps this far from the robot's mount
    max_tries: int = 50                    # placement tries per body before it is left out


@dataclass
class DatasetConfig:
    """A feasibility dataset: where, how big, which seed, how it is split into shards and jobs."""

    path: Optional[str] = None       # the dataset folder (default: dataset/ in the run directory)
    size: int = 1000                 # scenes; each is labelled in the 5 grasp directions
    seed: int = 0                    # same seed, same scenes, same labels, byte-identical shards
    shard_size: int = 250            # scenes per shard file (the unit of parallel work and of resuming)
    workers: int = 0                 # local processes (0: one per core)
    part: int = 0                    # cluster jobs: this job makes the shards with index % parts == part
    parts: int = 1                   # cluster jobs: how many jobs share the shards
    robot: RobotSetupConfig = field(default_factory=RobotSetupConfig)   # the robot set-up every scene shares
    sampler: SamplerConfig = field(default_factory=SamplerConfig)       # how the scenes are sampled


@dataclass
class ModelConfig:
    """A learned checker's network: a preset by name, any size overridden (null: the preset's)."""

    name: str = "nfc"                         # nfc | dvh | dvh_wide
    image: Optional[str] = None               # object | object_64 | desk | wide_desk
    filters: Optional[List[int]] = None       # channels of each convolution
    kernels: Optional[List[int]] = None       # kernel size of each convolution
    strides: Optional[List[int]] = None       # stride of each convolution
    padding: Optional[List[int]] = None       # padding of each convolution
    pool: Optional[int] = None                # max-pooling size after each convolution (1: none)
    hidden: Optional[List[int]] = None        # widths of the fully connected layers
    canonical: Optional[bool] = None          # turn views into the canonical sector of the set-up's symmetry


@dataclass
class TrainConfig:
    """Training a learned checker (train_nfc, train_dvh)."""

    epochs: int = 40                          # at most this many passes over the training split
    patience: int = 5                         # stop after this many epochs without a better validation loss
    batch_size: int = 32                      # samples per optimiser step
    lr: float = 1e-3                          # Adam learning rate
    split: float = 0.9                        # share of the scenes used for training; the rest validate
    pos_weight: Any = "balance"               # weight of feasible labels in the loss: a number, or balance (negatives/positives)
    seed: int = 0                             # initial weights, split and batch order
    threads: int = 2                          # torch CPU threads
    lr_decay: float = 0.5                     # learning rate factor when validation stalls
    lr_patience: int = 2                      # epochs without progress before the learning rate decays
    augment: str = "symmetry"                 # symmetry: the set-up's 8 turns and mirrors; none
    output: Optional[str] = None              # the checkpoint file (default: NAME.safetensors in the run directory)
    init: Optional[str] = None                # start from this checkpoint's weights (same architecture): fine-tuning
    model: ModelConfig = field(default_factory=ModelConfig)


@dataclass
class TampkitConfig:
    """The top-level settings (see conf/config.yaml for what each means)."""

    seed: int = 0
    resolution: float = 0.04
    time_limit: float = 300.0
    max_locations: int = 100_000
    max_ground_actions: int = 1_000_000
    generalisation: Optional[Generalisation] = None   # a shortcut: sets strategy.generalisation (null: the strategy's)
    max_horizon: Optional[int] = None   # a shortcut: sets strategy.max_horizon (null: the strategy's)
    quick: bool = False
    verbose: bool = False
    strategy: Dict[str, Any] = field(default_factory=lambda: {"name": "idtmp"})   # the strategy group: name and settings
    feasibility: FeasibilityConfig = field(default_factory=FeasibilityConfig)
    domain: DomainConfig = field(default_factory=DomainConfig)
    checkers: Dict[str, Any] = field(default_factory=dict)   # checkers.NAME.KEY: every registered checker's settings
    locations: Dict[str, Any] = field(default_factory=lambda: {"name": None})   # placement generator: name (null: the scene's) and locations.NAME.KEY
    experiment: Optional[Dict[str, Any]] = None   # set by +experiment=NAME (conf/experiment/)


# Top-level keys that set a strategy's setting of the same name (`generalisation=state`): kept as
# documented shortcuts; the default is the strategy's own (its settings dataclass).
SHORTCUTS = ("generalisation", "max_horizon")

# Sections only experiments read: not in the root schema; an experiment that reads one pulls its
# schema in (`- /schema/NAME@NAME` in its defaults list).
EXPERIMENT_SECTIONS: Dict[str, type] = {"dataset": DatasetConfig, "train": TrainConfig}


def _conf_file(*parts: str):
    """A file of conf/ (the tampkit.conf package), or None."""
    try:
        path = resources.files(CONFIG_MODULE).joinpath(*parts)
        return path if path.is_file() else None
    except (ModuleNotFoundError, FileNotFoundError):
        return None


def _has_yaml(group: str, name: str) -> bool:
    return _conf_file(group, f"{name}.yaml") is not None


_prepared: tuple | None = None      # the plugins the ConfigStore holds (see prepare_config_store)


def register_resolvers() -> None:
    """The resolvers conf/config.yaml uses, registered before Hydra composes (once per process)."""
    import os

    if not OmegaConf.has_resolver("tampkit.pid"):
        # The default run and sweep folders end in the launching process's id: two runs started
        # in the same second get folders of their own. Cached, so that every job of a multirun
        # (and a launcher's worker processes, which get the cache with the config) sees one value.
        OmegaConf.register_new_resolver("tampkit.pid", lambda: str(os.getpid()), use_cache=True)


register_resolvers()


def _root_schema() -> DictConfig:
    """TampkitConfig as an open mapping of typed nodes: each key keeps its type (a wrong type is an
    error naming it), and an experiment may add the sections it reads (dataset, train)."""
    typed = OmegaConf.structured(TampkitConfig)
    root = OmegaConf.create({})
    for key in typed.keys():
        root[key] = typed._get_node(key)
    return root


def _optional_twin(cls: type) -> type:
    """cls with every field Optional and None by default: the command line's locations.NAME.KEY, typed,
    null meaning "not set here" (the scene's value, else the generator's default)."""
    import dataclasses

    hints = field_types(cls)
    return dataclasses.make_dataclass(f"{cls.__name__}Given", [(f.name, Optional[hints[f.name]], None)
                                                               for f in dataclasses.fields(cls)])


def _typed(cls: type) -> DictConfig:
    """A settings dataclass as a typed config node that overrides may set (a frozen one too)."""
    node = OmegaConf.structured(cls)
    OmegaConf.set_readonly(node, False)
    return node


def _strategy_node(name: str, cls: type) -> DictConfig:
    """strategy/NAME: the settings dataclass, typed, with the strategy's name."""
    from omegaconf import open_dict

    node = _typed(cls)
    with open_dict(node):
        node["name"] = name
    return node


def _plugins_of(reg) -> tuple:
    """What the ConfigStore entries depend on: each kind's names and their settings classes."""
    return tuple((kind, name, getattr(r.spec, "settings", None), getattr(r.spec, "refines", None))
                 for kind in ("strategies", "checkers", "locations", "domains")
                 for name, r in sorted(getattr(reg, kind, {}).items()))


def _store_nodes(reg) -> dict[tuple[str | None, str], Any]:
    """The schema and the plugins' group options (of registry reg): {(group or None, name): node},
    what the ConfigStore holds and the composition without Hydra reads."""
    schema = _root_schema()
    # Every registered checker's settings, typed, so checkers.NAME.KEY=VALUE needs no "+".
    schema.checkers = {name: _typed(r.spec.settings) for name, r in sorted(reg.checkers.items())}
    # Every placement generator's settings, typed, null meaning "the scene's value, else the default",
    # so that a scene's `locations:` section is overridden only by what the command line sets.
    schema.locations = {"name": None, **{name: _typed(_optional_twin(r.spec.settings))
                                         for name, r in sorted(reg.locations.items())}}
    nodes: dict[tuple[str | None, str], Any] = {(None, "tampkit_schema"): schema,
                                                ("locations", "scene"): {"name": None}}
    for name in reg.locations:
        nodes["locations", name] = {"name": name}
    for name, r in reg.strategies.items():
        if not _has_yaml("strategy", name):
            nodes["strategy", name] = _strategy_node(name, r.spec.settings)
    for name, r in reg.checkers.items():
        if not _has_yaml("feasibility", name):
            pipe = [name] if r.spec.refines else [name, "motion"]
            nodes["feasibility", name] = {"name": name, "pipeline": pipe}
    for name in reg.domains:
        if not _has_yaml("domain", name):
            nodes["domain", name] = {"name": name}
    return nodes


def prepare_config_store(reg) -> None:
    """Register the schema and the plugins' settings (of registry reg) with Hydra's ConfigStore (again
    only when another registry brings other plugins: a test's, or tampkit.testing's)."""
    global _prepared
    key = _plugins_of(reg)
    if _prepared == key:
        return
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    for (group, name), node in _nodes(reg)["nodes"].items():
        cs.store(group=group, name=name, node=node)
    _prepared = key


_experiment_schemas = False


def store_experiment_schemas() -> None:
    """Store the experiment-only sections' schemas (schema/dataset, schema/train) in the ConfigStore,
    once: only a composition that selects an experiment reads them (a solve does not pay for them)."""
    global _experiment_schemas
    if _experiment_schemas:
        return
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    for section, cls in EXPERIMENT_SECTIONS.items():
        cs.store(group="schema", name=section, node=cls)
    _experiment_schemas = True


def _section_keys(cls: type, prefix: str) -> list[str]:
    import dataclasses

    out = []
    for f in dataclasses.fields(cls):
        out.append(f"{prefix}{f.name}")
        t = field_types(cls).get(f.name)
        if dataclasses.is_dataclass(t):
            out.extend(_section_keys(t, f"{prefix}{f.name}."))
    return out


_made: dict[tuple, dict] = {}


def _nodes(reg) -> dict:
    """conf/config.yaml as loaded and the nodes of _store_nodes, made once per set of plugins: both
    compositions read them (the ConfigStore and tampkit.composition copy what they take)."""
    key = _plugins_of(reg)
    if key not in _made:
        _made[key] = {"primary": OmegaConf.load(_conf_file("config.yaml")), "nodes": _store_nodes(reg)}
    return _made[key]


def _plain_compose(overrides: list[str], reg) -> DictConfig | None:
    """conf/config.yaml composed without Hydra (tampkit.composition), or None where Hydra must."""
    from tampkit.composition import compose_plain

    held = _nodes(reg)

    def node(group: str, option: str) -> DictConfig | None:
        path = _conf_file(group, f"{option}.yaml")
        if path is not None:
            if "@package" in path.read_text(encoding="utf-8"):
                return None
            return OmegaConf.load(path)
        found = held["nodes"].get((group, option))
        return None if found is None else OmegaConf.create(found)

    def schema(name: str) -> DictConfig | None:
        found = held["nodes"].get((None, name))
        return None if found is None else found.copy()

    return compose_plain(held["primary"], overrides, node, schema)


def known_keys(reg) -> list[str]:
    """Every settable dotted key of the schema with the plugins of registry reg (for "did you mean");
    the experiment-only sections' keys included."""
    keys = _section_keys(TampkitConfig, "")
    for section, cls in EXPERIMENT_SECTIONS.items():
        keys += _section_keys(cls, f"{section}.")
    keys.append("strategy.name")
    for name, r in reg.checkers.items():
        keys.append(f"checkers.{name}")
        keys.extend(f"checkers.{name}.{k}" for k in r.spec.defaults)
    for r in reg.strategies.values():
        keys.extend(f"strategy.{k}" for k in r.spec.defaults)
    for name, r in getattr(reg, "locations", {}).items():
        keys.extend(f"locations.{name}.{k}" for k in r.spec.defaults)
    return sorted(set(keys))


def experiments_with(section: str) -> list[str]:
    """The shipped experiments (conf/experiment/*.yaml) that pull in an experiment-only section."""
    out = []
    try:
        files = sorted(resources.files(CONFIG_MODULE).joinpath("experiment").iterdir(), key=lambda f: f.name)
    except (FileNotFoundError, NotADirectoryError):
        return out
    for f in files:
        if f.name.endswith(".yaml") and re.search(rf"^\s*-\s*/schema/{section}@{section}\b", f.read_text(), re.M):
            out.append(f.name[:-5])
    return out


def _experiment_only(key: str, experiment: str | None = None) -> InputError | None:
    """The error for an experiment-only key (dataset.*, train.*) set where no experiment reads it
    (experiment: the one that is set, if any)."""
    head = key.split(".")[0]
    if head not in EXPERIMENT_SECTIONS:
        return None
    users = ", ".join(experiments_with(head)) or "none ships"
    if experiment:
        return InputError(f"experiment {experiment} reads no {head}.* settings (those that do: {users}); "
                          f"an experiment of your own pulls them in with `- /schema/{head}@{head}` in its "
                          "defaults list", source=key)
    return InputError(f"{head}.* settings belong to the experiments that read them; add one with "
                      f"+experiment=NAME ({users}) before setting them", source=key)


def _experiment_of(overrides) -> str | None:
    """The experiment an override list selects (+experiment=NAME), if any."""
    return next((o.split("=", 1)[1] for o in overrides if o.split("=", 1)[0].lstrip("+") == "experiment"
                 and "=" in o), None)


def _override_key(text: str) -> str:
    return text.split("=", 1)[0].lstrip("+~")


def _wrong_section(key: str, reg) -> InputError | None:
    """The documented-elsewhere forms: feasibility.NAME.KEY (checker settings live in checkers.NAME.KEY)."""
    parts = key.split(".")
    if len(parts) >= 2 and parts[0] == "feasibility" and parts[1] in reg.checkers:
        rest = ".".join(parts[2:])
        right = f"checkers.{parts[1]}" + (f".{rest}" if rest else "")
        return InputError(f"checker settings are not under feasibility.*: write {right}=VALUE "
                          f"(feasibility=NAME picks the pipeline; checkers.NAME.KEY sets a checker; "
                          f"`tampkit plugins` lists each checker's settings)", source=key)
    return None


def _explain(exc: BaseException, reg, overrides: list[str] = ()) -> InputError:
    """A Hydra / OmegaConf composition error as an InputError naming the key (with a suggestion)."""
    cause = exc
    while cause.__cause__ is not None and not hasattr(cause, "full_key"):
        cause = cause.__cause__
    text = str(exc).strip()
    lines = [l.strip() for l in text.splitlines() if l.strip()]
    key = getattr(cause, "full_key", None)
    msg = lines[0] if lines else type(exc).__name__
    if hasattr(cause, "full_key"):
        inner = [l.strip() for l in str(cause).splitlines() if l.strip()]
        if inner:
            msg = inner[0]
    m = re.search(r"Could not (?:find|load) '([\w/]+)/([^']+)'", text)
    if m:
        group, option = m.group(1).split("/")[-1], m.group(2)
        options = group_options(group, reg)
        return InputError(f"no option {option!r}{did_you_mean(option, options)} (options: {', '.join(options) or 'none'})",
                          source=group)
    if "not in struct" in text or re.search(r"Key '[^']+' not in '\w+'", text) or "Could not override" in text:
        # the override as the user wrote it: the one whose key starts with the failing key
        written = next((_override_key(o) for o in overrides
                        if key and (_override_key(o) == key or _override_key(o).startswith(f"{key}."))), key or msg)
        # the section itself missing (no experiment pulled it in), not a key inside it
        wrong = _wrong_section(str(written), reg) or (
            _experiment_only(str(written), _experiment_of(overrides)) if key in EXPERIMENT_SECTIONS else None)
        if wrong is not None:
            return wrong
        hint = did_you_mean(str(written), known_keys(reg))
        return InputError(f"unknown key{hint} (not a tampkit setting; docs/configuration.md lists every key, "
                          f"`tampkit plugins` the checkers' settings)", source=str(written))
    return InputError(omegaconf_message(msg), source=str(key) if key else "overrides")


def group_options(group: str, reg) -> list[str]:
    """The options of a config group: its YAML files and what the plugins of registry reg registered."""
    names = set()
    try:
        for f in resources.files(CONFIG_MODULE).joinpath(group).iterdir():
            if f.name.endswith(".yaml"):
                names.add(f.name[:-5])
    except (FileNotFoundError, NotADirectoryError):
        pass
    names |= set({"strategy": reg.strategies, "feasibility": reg.checkers,
                  "domain": reg.domains, "locations": {"scene": None, **reg.locations}}.get(group, {}))
    return sorted(names)


def compose(overrides: list[str], reg, domain: dict[str, Any] | None = None) -> DictConfig:
    """Compose conf/config.yaml with overrides, set domain fields (paths need no override
    quoting), and validate the result against the plugins of registry reg."""
    from tampkit.domain_pack import expand_domain_overrides

    overrides = expand_domain_overrides(list(overrides), reg.domains)      # domain=PATH names a pack's files
    try:
        cfg = _plain_compose(overrides, reg)
    except Exception:   # noqa: BLE001 - Hydra composes it again and words the error
        cfg = None
    try:
        if cfg is None:
            prepare_config_store(reg)
            if any(_override_key(o).split("/")[0] == "experiment" for o in overrides):
                store_experiment_schemas()
            cfg = _hydra_compose(overrides)
    except InputError:
        raise
    except Exception as exc:  # hydra and omegaconf raise several kinds for bad overrides
        err = _explain(exc, reg, overrides)
        if err.source == "overrides" and (culprit := _culprit(list(overrides))) is not None:
            err = InputError(f"{err.detail} (the override {culprit!r})", source=_override_key(culprit))
        raise err from None
    if domain:
        from omegaconf import open_dict

        with open_dict(cfg):
            for key, value in domain.items():
                cfg.domain[key] = value
    try:
        # every interpolation resolved now (`time_limit=${oops}`), not where a solve first reads it
        OmegaConf.to_container(cfg, resolve=True)
        validate(cfg, reg)
        apply_shortcuts(cfg)
    except InputError:
        raise
    except OmegaConfBaseException as exc:
        raise _explain(exc, reg, overrides) from None
    return cfg


def _hydra_compose(overrides: list[str]) -> DictConfig:
    """conf/config.yaml composed by Hydra with overrides (Hydra's own errors raised as they come)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        return hydra_compose(config_name="config", overrides=list(overrides))


def _culprit(overrides: list[str]) -> str | None:
    """The first override that fails to compose on its own (to name it where Hydra's error names no key)."""
    for o in overrides:
        try:
            _hydra_compose([o])
        except Exception:        # noqa: BLE001 - any failure marks the culprit
            return o
    return None


def strategy_settings(cfg: DictConfig, reg) -> Any:
    """The strategy's settings object: strategy.* with the top-level shortcuts set over it
    (InputError names the key: OmegaConf checks the types, the dataclass the ranges)."""
    values = plain(cfg.strategy)
    if not isinstance(values, dict):
        raise InputError("expected a mapping of settings", source="strategy")
    spec = reg.get("strategies", values.get("name", ""), key="strategy")
    given = []
    for key in SHORTCUTS:
        value = plain(cfg.get(key))
        if value is None:
            continue
        if key not in spec.settings.__dataclass_fields__:
            raise InputError(f"is a shortcut for strategy.{key}, and strategy {spec.name!r} has no such setting",
                             source=key)
        values[key] = value
        given.append(key)
    try:
        return settings_object(spec.settings, values, "strategy")
    except InputError as exc:
        short = (exc.source or "").removeprefix("strategy.")
        if short in given:
            raise InputError(exc.detail, source=short) from None     # the key as the user wrote it
        raise


def apply_shortcuts(cfg: DictConfig) -> None:
    """Set the top-level shortcuts that are set (generalisation=..., max_horizon=...) on strategy.* (validated first)."""
    for key in SHORTCUTS:
        value = cfg.get(key)
        if value is not None and key in cfg.strategy:
            cfg.strategy[key] = value


def validate(cfg: DictConfig, reg) -> None:
    """Check the composed settings against the plugins of registry reg; InputError names the key."""
    for f in TampkitConfig.__dataclass_fields__:
        if f not in cfg:
            raise InputError("this setting cannot be removed", source=f)
    for key in cfg.keys():
        if key in EXPERIMENT_SECTIONS:
            if cfg.experiment is None or OmegaConf.get_type(cfg, key) is not EXPERIMENT_SECTIONS[key]:
                name = None if cfg.experiment is None else str(cfg.experiment.get("name") or "")
                raise _experiment_only(str(key), name)       # type: ignore[misc]
    for section, schema in ((cfg, TampkitConfig), (cfg.domain, DomainConfig),
                            (cfg.feasibility, FeasibilityConfig)):
        known = set(schema.__dataclass_fields__) | (set(EXPERIMENT_SECTIONS) if section is cfg else set())
        for key in section.keys():
            if key not in known:
                prefix = "" if section is cfg else ("domain." if schema is DomainConfig else "feasibility.")
                wrong = _wrong_section(f"{prefix}{key}", reg)
                if wrong is not None:
                    raise wrong
                raise InputError(f"unknown key{did_you_mean(f'{prefix}{key}', known_keys(reg))} (not a tampkit "
                                 "setting; docs/configuration.md lists every key)", source=f"{prefix}{key}")
    for key in ("resolution", "time_limit"):
        value = float(cfg[key])
        if not math.isfinite(value) or value <= 0:
            raise InputError(f"must be a positive finite number of {'metres' if key == 'resolution' else 'seconds'}, "
                             f"got {cfg[key]}", source=key)
    for key in ("max_locations", "max_ground_actions"):
        if cfg[key] < 1:
            raise InputError(f"must be a positive number, got {cfg[key]}", source=key)
    strategy_settings(cfg, reg)
    pipeline = list(plain(cfg.feasibility.pipeline))
    if not pipeline:
        raise InputError("empty pipeline", source="feasibility.pipeline")
    for n in pipeline:
        reg.get("checkers", n, key="feasibility.pipeline")
    checkers = plain(cfg.checkers) or {}
    for n, values in checkers.items():
        cspec = reg.get("checkers", n, key=f"checkers.{n}")
        if not isinstance(values, dict):
            raise InputError("expected a mapping of settings", source=f"checkers.{n}")
        settings_object(cspec.settings, values, f"checkers.{n}")
    locations = plain(cfg.locations) or {}
    if locations.get("name") is not None:
        reg.get("locations", locations["name"], key="locations")
    for n, values in locations.items():
        if n == "name":
            continue
        lspec = reg.get("locations", n, key=f"locations.{n}")
        if not isinstance(values, dict):
            raise InputError("expected a mapping of settings", source=f"locations.{n}")
        # what the command line sets, over the defaults (the scene's values are checked as it is loaded)
        settings_object(lspec.settings, {k: v for k, v in values.items() if v is not None}, f"locations.{n}")
    if cfg.domain.file is None:
        reg.get("domains", cfg.domain.name, key="domain")
