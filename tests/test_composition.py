"""The composition without Hydra (tampkit.composition) gives what Hydra gives, or hands over to it."""

from __future__ import annotations

import pytest
from omegaconf import DictConfig, ListConfig, OmegaConf

from tampkit import config
from tampkit.composition import compose_plain, parse_value
from tampkit.core.errors import InputError
from tampkit.plugins.manager import registry

# the overrides that docs/ and the experiments write, and some of each kind of value
SAME = [
    [], ["strategy=replan"], ["feasibility=nfc"], ["feasibility=dvh", "checkers.dvh.beta=0.25"],
    ["checkers.motion.planner=RRTstar", "seed=3"], ["resolution=0.02", "time_limit=5"],
    ["locations=sampled", "locations.sampled.count=20"], ["generalisation=state", "max_horizon=7"],
    ["strategy.max_horizon=5", "strategy.screen_audits=0"], ["verbose=true", "quick=True"],
    ["feasibility.pipeline=[nfc,motion]"], ["feasibility.pipeline=[]"], ["domain=blocksworld"],
    ["domain=gripper", "domain.problem=p02"], ["domain.scene=null"], ["checkers.nfc.checkpoint='a b.safetensors'"],
    ['checkers.nfc.checkpoint="x/y.safetensors"'], ["time_limit=1e-3"], ["time_limit=.5"], ["seed=-2"],
    ["strategy=replan", "strategy.planner=pyperplan"], ["checkers.motion.planning_time=0.5", "max_locations=10"],
]
# what only Hydra composes: the plain composition declines
HANDED_OVER = [["+experiment=unpack_sweep"], ["~seed"], ["++seed=3"], ["seed=${resolution}"], ["seed=1,2"],
               ["time_limit=inf"], ["strategy=replan", "strategy=idtmp"], ["seed= 3"], ["seed=1_000"],
               ["checkers.nfc.checkpoint=a b"], ["seed"], ["feasibility.pipeline=[[a]]"], ["x@y=1"]]


@pytest.fixture(scope="module")
def reg():
    return registry()


def shape(node, path: str = "") -> dict:
    """Every node of a config: its path, kind, type, flags and value."""
    if isinstance(node, DictConfig):
        kind = OmegaConf.get_type(node)
        out = {path: ("dict", getattr(kind, "__name__", None), node._get_flag("struct"), node._is_none())}
        if not node._is_none():
            for k in node.keys():
                out.update(shape(node._get_node(k), f"{path}.{k}"))
        return out
    if isinstance(node, ListConfig):
        out = {path: ("list", node._is_none())}
        if not node._is_none():
            for i in range(len(node)):
                out.update(shape(node._get_node(i), f"{path}[{i}]"))
        return out
    return {path: (type(node).__name__, repr(node._value()))}


@pytest.mark.parametrize("overrides", SAME, ids=[" ".join(o) or "defaults" for o in SAME])
def test_the_plain_composition_is_hydras(overrides, reg):
    plain = config._plain_compose(overrides, reg)
    assert plain is not None, "the plain composition should take these overrides"
    config.prepare_config_store(reg)
    hydra = config._hydra_compose(overrides)
    assert shape(plain) == shape(hydra)
    assert OmegaConf.to_container(plain, resolve=True) == OmegaConf.to_container(hydra, resolve=True)


@pytest.mark.parametrize("overrides", HANDED_OVER, ids=[" ".join(o) for o in HANDED_OVER])
def test_what_it_does_not_know_goes_to_hydra(overrides, reg):
    assert config._plain_compose(overrides, reg) is None


def test_the_test_sees_a_difference(reg):
    """shape() tells a float from an int and a typed node from a plain one."""
    a, b = config._plain_compose(["time_limit=5"], reg), config._plain_compose([], reg)
    assert shape(a) != shape(b)
    config.prepare_config_store(reg)
    assert shape(config._hydra_compose([])) != shape(OmegaConf.create(OmegaConf.to_container(b)))


@pytest.mark.parametrize("text,value", [("3", 3), ("-3", -3), ("0.5", 0.5), ("1e-3", 1e-3), ("TRUE", True),
                                         ("false", False), ("Null", None), ("RRTstar", "RRTstar"),
                                         ("'a b'", "a b"), ("[a,1]", ["a", 1]), ("a/b.yaml", "a/b.yaml")])
def test_values_read_as_hydra_reads_them(text, value):
    got = parse_value(text)
    assert got == value and type(got) is type(value)


def test_errors_keep_hydras_wording(reg):
    """A bad value or key fails in the plain composition; Hydra composes it again and the error names the key."""
    with pytest.raises(InputError) as e:
        config.compose(["seed=x"], reg)
    assert e.value.source == "seed"
    with pytest.raises(InputError) as e:
        config.compose(["strategy.max_horizn=3"], reg)
    assert "max_horizon" in str(e.value)


def test_a_group_option_with_its_own_defaults_goes_to_hydra(reg):
    primary = OmegaConf.create({"defaults": [{"strategy": "x"}, "_self_"], "seed": 0})
    with_defaults = OmegaConf.create({"defaults": ["base"], "name": "x"})
    assert compose_plain(primary, [], lambda g, o: with_defaults, lambda n: None) is None
    assert compose_plain(primary, [], lambda g, o: OmegaConf.create({"name": o}), lambda n: None).strategy.name == "x"
