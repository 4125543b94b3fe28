"""tampkit.api: plain values in, the typed result out, the same plan as the composed config gives, and
every argument checked as the command line checks its settings."""

from __future__ import annotations

import pytest

from tampkit import api, config, from_config
from tampkit.errors import InputError
from tampkit.plugins.manager import registry


@pytest.fixture(scope="module")
def unpack():
    return api.load_problem("unpack", resolution=0.1)


def test_the_same_plan_and_document_as_the_composed_config(unpack):
    mine = api.solve(unpack, seed=0)
    cfg = config.compose(["domain=unpack", "resolution=0.1"], registry())
    theirs = from_config.solve(cfg, registry())
    assert mine.solved and [s.text for s in mine.steps] == [s.text for s in theirs.steps]
    assert mine.document()["problem"] == theirs.document()["problem"]
    assert [s.trajectory for s in mine.steps] == [s.trajectory for s in theirs.steps]


def test_a_domain_given_by_name_is_loaded_inside_the_solve():
    r = api.solve("blocksworld", time_limit=60)
    assert r.solved and r.problem["domain"] == "blocksworld" and r.stats.parse_time > 0


def test_one_event_per_candidate_plan(unpack):
    events = []
    r = api.solve(unpack, progress=events.append)
    assert r.solved and len(events) == r.stats.plans_tried
    assert [e["plans_tried"] for e in events] == list(range(1, len(events) + 1))
    assert events[-1]["outcome"] == "verified" and events[-1]["failed"] is None
    assert all(e["outcome"] in ("infeasible", "screened") and e["failed"] in e["plan"] for e in events[:-1])


@pytest.mark.parametrize("kwargs, key", [
    ({"resolution": -1}, "resolution"), ({"resolution": float("nan")}, "resolution"),
    ({"time_limit": 0}, "time_limit"), ({"seed": 1.5}, "seed"), ({"max_locations": 0}, "max_locations"),
    ({"locations": "nowhere"}, "locations"), ({"location_settings": {"count": 3}}, "location_settings"),
    ({"locations": "sampled", "location_settings": {"cuont": 3}}, "locations.sampled.cuont"),
])
def test_bad_load_arguments_name_themselves(kwargs, key):
    with pytest.raises(InputError) as info:
        api.load_problem("unpack", **kwargs)
    assert info.value.source == key, str(info.value)


def test_an_unknown_domain_lists_the_registered_ones():
    with pytest.raises(InputError, match="unknown domain 'unpak' .*did you mean 'unpack'"):
        api.load_problem("unpak")


@pytest.mark.parametrize("kwargs, key", [
    ({"strategy": "idtnp"}, "strategy"), ({"settings": {"max_horizon": "deep"}}, "strategy.max_horizon"),
    ({"settings": {"horizon": 3}}, "strategy.horizon"), ({"checkers": "motion"}, "checkers"),
    ({"checkers": ["nope"]}, "checkers"), ({"checker_settings": {"motion": {"planer": "RRT"}}}, "checkers.motion.planer"),
    ({"time_limit": float("inf")}, "time_limit"), ({"progress": 3}, "progress"),
])
def test_bad_solve_arguments_name_themselves(unpack, kwargs, key):
    with pytest.raises(InputError) as info:
        api.solve(unpack, **kwargs)
    assert info.value.source == key, str(info.value)
