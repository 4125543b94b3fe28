"""Settings, one source each: every plugin's settings dataclass, stored in Hydra's ConfigStore, type-checked by
OmegaConf as it is composed and range-checked by its __post_init__; the plugin gets a typed object; the
experiment-only sections (dataset, train) exist only with the experiments that read them."""

from __future__ import annotations

import dataclasses
import enum
import warnings
from typing import List, Optional

import pytest
from omegaconf import OmegaConf

from tampkit import api, config
from tampkit.core.errors import InputError
from tampkit.core.feasibility import CheckerSpec, FeasibilityResult
from tampkit.core.settings import MappingAccess, defaults_of
from tampkit.plugins.manager import registry
from tampkit.strategies.settings import Generalisation, IdtmpSettings, ReplanSettings
from tampkit.tamp.settings import settings_object
from tampkit.tamp.strategy import StrategySpec
from tampkit.testing import _registry, check_checker


@pytest.mark.parametrize("override, key, says", [
    ("checkers.motion.planning_time=-1", "checkers.motion.planning_time", "positive finite"),
    ("checkers.motion.planning_time=abc", "checkers.motion.planning_time", "expected float, got 'abc'"),
    ("checkers.motion.ik_attempts=1.5", "checkers.motion.ik_attempts", "expected int, got '1.5'"),
    ("checkers.motion.interpolation=0.5", "checkers.motion.interpolation", "at most 0.25"),
    ("checkers.motion.plannner=RRT", "checkers.motion.plannner", "unknown key"),
    ("checkers.nfc.beta=2", "checkers.nfc.beta", "probability"),
    ("checkers.dvh.threads=0", "checkers.dvh.threads", "whole number from 1"),
    ("strategy.max_horizon=-1", "strategy.max_horizon", ">= 0"),
    ("max_horizon=-1", "max_horizon", ">= 0"),
    ("max_horizon=deep", "max_horizon", "expected int, got 'deep'"),
    ("strategy.encoding=lifted", "strategy.encoding", "expected one of auto, factored, ground"),
    ("strategy.generalisation=everything", "strategy.generalisation", "plan, state, relevant"),
    ("generalisation=everything", "generalisation", "plan, state, relevant"),
    ("strategy.screen_audits=5000", "strategy.screen_audits", "from 0 to 1000"),
    ("strategy.proof_budget=0", "strategy.proof_budget", "resource units"),
    ("strategy.horizon=5", "strategy.horizon", "unknown key"),
    ("locations.sampled.count=0", "locations.sampled.count", "positive integer"),
    ("locations.sampled.count=many", "locations.sampled.count", "expected int, got 'many'"),
    ("locations.sampled.margin=-1", "locations.sampled.margin", "non-negative"),
])
def test_a_wrong_type_or_range_is_exit_2_naming_the_key(tampkit_cli, override, key, says):
    r = tampkit_cli("solve", "blocksworld", "p01", override)
    assert r.returncode == 2, (override, r.stdout, r.stderr)
    assert f"{key}: " in r.stderr and says in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_replan_refuses_plan_generalisation_by_the_key_written(tampkit_cli):
    r = tampkit_cli("solve", "blocksworld", "p01", "strategy=replan", "generalisation=plan")
    assert r.returncode == 2 and "tampkit: error: generalisation: a blocked plan prefix" in r.stderr, r.stderr
    r = tampkit_cli("solve", "blocksworld", "p01", "strategy=replan", "strategy.generalisation=plan")
    assert r.returncode == 2 and "strategy.generalisation: a blocked plan prefix" in r.stderr, r.stderr


def test_the_dataclasses_are_the_defaults_and_the_yaml_repeats_none():
    from tampkit.config import CONFIG_MODULE
    from importlib import resources

    reg = registry()
    cfg = config.compose([], reg)
    assert config.plain(cfg.strategy) == {"name": "idtmp", **config.plain(OmegaConf.structured(IdtmpSettings))}
    assert config.plain(config.compose(["strategy=replan"], reg).strategy)["planner"] == ReplanSettings().planner
    for name, r in reg.checkers.items():
        assert config.plain(cfg.checkers[name]) == config.plain(OmegaConf.structured(r.spec.settings)), name
    assert not resources.files(CONFIG_MODULE).joinpath("strategy").is_dir()      # no strategy/*.yaml copies
    assert cfg.max_horizon is None and cfg.generalisation is None                   # shortcuts: unset
    shortcut = config.compose(["max_horizon=7", "generalisation=state"], reg)
    assert shortcut.strategy.max_horizon == 7 and shortcut.strategy.generalisation == Generalisation.state


def test_the_plugins_get_typed_objects():
    """The strategy factory and CheckerContext.settings receive instances of the declared dataclasses."""
    from tampkit.feasibility.settings import MotionSettings
    from tampkit.from_config import solve_arguments

    reg = registry()
    args = solve_arguments(config.compose(["strategy.max_horizon=9", "checkers.motion.planning_time=2",
                                           "generalisation=state"], reg), reg)
    s = args["settings"]
    assert isinstance(s, IdtmpSettings) and s.max_horizon == 9 and s.generalisation is Generalisation.state
    m = args["checker_settings"]["motion"]
    assert isinstance(m, MotionSettings) and m.planning_time == 2.0 and isinstance(m.planning_time, float)

    seen = []

    class Record:
        name = "record"

        def __init__(self, settings, seed):
            seen.append(settings)

        def solve(self, problem, pipeline, deadline, progress=None):
            from tampkit.core.plan import SolveResult, SolveStats
            return SolveResult(False, [], SolveStats(), {}, reason="recorded")

    @dataclasses.dataclass
    class RecordSettings:
        depth: int = 3          # how deep
        label: str = "x"        # what to call it

    spec = StrategySpec("record", Record, settings=RecordSettings)
    result = api.solve("blocksworld", strategy=spec, settings={"depth": 5}, time_limit=60)
    assert result.reason == "recorded" and seen == [RecordSettings(depth=5, label="x")]
    with pytest.raises(InputError, match="strategy.depth: expected int, got 'deep'"):
        api.solve("blocksworld", strategy=spec, settings={"depth": "deep"}, time_limit=60)
    api.solve("blocksworld", strategy=spec, settings=RecordSettings(depth=1), time_limit=60)   # an instance too
    assert seen[-1] == RecordSettings(depth=1)


class Mode(enum.Enum):
    strict = "strict"
    loose = "loose"


@dataclasses.dataclass
class PickySettings:
    """A third-party screen's settings: every type OmegaConf checks."""

    margin: float = 0.05                                          # metres
    tries: int = 3                                                # attempts
    loud: bool = False                                            # say more
    mode: Mode = Mode.strict                                      # strict | loose
    box: List[float] = dataclasses.field(default_factory=lambda: [0.0, 1.0])   # low, high
    label: Optional[str] = None                                   # a name, or none

    def __post_init__(self):
        if self.tries < 1:
            raise InputError(f"expected at least 1, got {self.tries}", source="tries")


class Picky:
    name, refines = "picky", False

    def __init__(self, context):
        self.settings = context.settings

    def check(self, query):
        assert isinstance(self.settings, PickySettings)
        return FeasibilityResult(True, self.name, probability=1.0)

    def close(self):
        pass


PICKY = CheckerSpec("picky", Picky, refines=False, settings=PickySettings)


@pytest.mark.parametrize("override, key", [
    ("checkers.picky.margin=wide", "checkers.picky.margin"),
    ("checkers.picky.tries=0", "checkers.picky.tries"),
    ("checkers.picky.loud=loudly", "checkers.picky.loud"),
    ("checkers.picky.mode=chaotic", "checkers.picky.mode"),
    ("checkers.picky.box=[0,a]", "checkers.picky.box[1]"),
    ("checkers.picky.colour=red", "checkers.picky.colour"),
])
def test_a_third_party_dataclass_composes_and_is_type_checked(override, key):
    reg = _registry([PICKY])
    try:
        cfg = config.compose(["feasibility=picky", "checkers.picky.mode=loose", "checkers.picky.box=[0.5,2]",
                              "checkers.picky.label=mine"], reg)
        assert list(cfg.feasibility.pipeline) == ["picky", "motion"]
        from tampkit.from_config import solve_arguments

        got = solve_arguments(cfg, reg)["checker_settings"]["picky"]
        assert got == PickySettings(mode=Mode.loose, box=[0.5, 2.0], label="mine")
        with pytest.raises(InputError) as exc:
            config.compose(["feasibility=picky", override], reg)
        assert str(exc.value).startswith(f"{key}: "), str(exc.value)
        assert "checkers.picky.tries" in config.known_keys(reg)
    finally:
        config.compose([], registry())        # the ConfigStore back to the installed plugins


def test_the_checker_contract_check_gives_the_checker_its_object():
    answers = check_checker(PICKY, settings={"tries": 2})
    assert answers and all(a.feasible for a in answers)
    with pytest.raises(InputError, match="checkers.picky.tries: expected at least 1"):
        check_checker(PICKY, settings={"tries": 0})


def test_an_older_plugins_defaults_still_work_with_a_warning():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        spec = CheckerSpec("old", Picky, refines=False, defaults={"gap": 0.08, "name_of": None, "sizes": [1, 2]})
    assert any(issubclass(w.category, DeprecationWarning) and "settings dataclass" in str(w.message) for w in caught)
    assert dataclasses.is_dataclass(spec.settings) and issubclass(spec.settings, MappingAccess)
    assert spec.defaults == {"gap": 0.08, "name_of": None, "sizes": [1, 2]} == defaults_of(spec.settings)
    s = settings_object(spec.settings, {"gap": 1, "name_of": {"any": "thing"}}, "checkers.old")
    assert s.gap == 1.0 and s["gap"] == 1.0 and s.get("nope", 3) == 3 and dict(s.items())["sizes"] == [1, 2]
    with pytest.raises(InputError, match="checkers.old.gap: expected float, got 'wide'"):
        settings_object(spec.settings, {"gap": "wide"}, "checkers.old")
    with pytest.raises(TypeError, match="not both"):
        CheckerSpec("both", Picky, refines=False, defaults={"gap": 0.1}, settings=PickySettings)
    with pytest.raises(TypeError, match="dataclass"):
        CheckerSpec("bad", Picky, refines=False, settings=dict)


@pytest.mark.parametrize("overrides, key", [
    (["dataset.size=3"], "dataset.size"),
    (["+dataset.size=3"], "dataset"),
    (["train.lr=0.1"], "train.lr"),
    (["+experiment=unpack_sweep", "dataset.size=3"], "dataset.size"),     # an experiment that reads no dataset
    (["+experiment=unpack_sweep", "+dataset.size=3"], "dataset"),
])
def test_experiment_only_keys_are_refused_without_their_experiment(overrides, key):
    with pytest.raises(InputError) as exc:
        config.compose(overrides, registry())
    text = str(exc.value)
    users = config.experiments_with(key.split(".")[0])
    assert text.startswith(f"{key}: ") and ", ".join(users) in text, text
    assert ("experiment unpack_sweep reads no" in text) == ("+experiment=unpack_sweep" in overrides), text
    assert "train_nfc" in users and ("make_dataset" in users) == key.startswith("dataset")


def test_experiment_only_keys_with_their_experiment(tampkit_cli):
    """The documented spellings work with the experiment; `tampkit run dataset.size=3` alone is exit 2."""
    reg = registry()
    cfg = config.compose(["+experiment=make_dataset", "dataset.size=20", "dataset.path=data/ds1"], reg)
    assert cfg.dataset.size == 20 and cfg.dataset.path == "data/ds1" and "train" not in cfg
    assert "dataset" not in config.compose([], reg) and "train" not in config.compose([], reg)
    cfg = config.compose(["+experiment=train_nfc", "train.lr=0.01"], reg)
    assert cfg.train.lr == 0.01 and cfg.train.epochs == 80 and cfg.dataset.size == 1000
    with pytest.raises(InputError, match=r"^dataset.sise: unknown key \(did you mean dataset.size\?\)"):
        config.compose(["+experiment=make_dataset", "dataset.sise=20"], reg)
    with pytest.raises(InputError, match=r"^train.lr: expected float, got 'fast'"):
        config.compose(["+experiment=train_dvh", "train.lr=fast"], reg)
    r = tampkit_cli("run", "dataset.size=3")
    assert r.returncode == 2 and "dataset.size: " in r.stderr and "+experiment=" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_a_run_folder_of_an_older_tampkit_resumes(tmp_path):
    """Its settings.json holds dataset.* for every run and the effective max_horizon at the top level:
    the same settings in today's layout, so a resume is not refused (and another value still is)."""
    from tampkit.experiments import settings as run_settings

    cfg = config.compose(["+experiment=unpack_sweep"], registry())
    current = run_settings.of_config(cfg)
    assert "dataset.size" not in current.values and current.values["max_horizon"] is None
    old = dict(current.values, **{"dataset.size": 1000, "dataset.seed": 0, "max_horizon": 100,
                                  "generalisation": "relevant"})
    (tmp_path / "results.csv").write_text("experiment\n")
    run_settings.record(tmp_path, run_settings.RunSettings(current.experiment, old))
    assert run_settings.check(tmp_path, current) is True
    run_settings.record(tmp_path, run_settings.RunSettings(current.experiment, {**old, "max_horizon": 7}))
    with pytest.raises(InputError, match="max_horizon"):
        run_settings.check(tmp_path, current)
