"""A query's typed fields (location, region, held, action_name, action_args): filled from the ground
action and the bindings, checked where made, and enough for a placement screen in a real solve."""

from __future__ import annotations

import importlib.util

import pytest

from conftest import ROOT
from tampkit.core.errors import InputError
from tampkit.core.feasibility import CheckerSpec, FeasibilityQuery, FeasibilityResult
from tampkit.core.pose import Pose
from tampkit.core.state import WorldState
from tampkit.testing import ContractError, check_checker, sample_queries, tiny_problem


def _example_spec():
    """The example screen's spec, loaded from its file: its folder stays off sys.path, so that metadata
    a `pip install -e` may have left there registers nothing in this process."""
    path = ROOT / "examples" / "keep_out_regions" / "tampkit_keep_out_regions" / "__init__.py"
    spec = importlib.util.spec_from_file_location("tampkit_keep_out_regions_under_test", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.SPEC


KEEP_OUT = _example_spec()


@pytest.fixture(scope="module")
def tiny():
    problem = tiny_problem()
    return problem, sample_queries(problem, limit=12)


def test_pick_and_place_queries_carry_the_ground_actions_location_region_and_held_body(tiny):
    problem, queries = tiny
    disc, task = problem.interface.disc, problem.task
    picks = [q for q in queries if q.kind == "pick"]
    places = [q for q in queries if q.kind == "place"]
    assert picks and places
    for q in queries:
        action = task.action(q.action)
        assert (q.action_name, q.action_args) == (action.name, action.args)
        assert q.location == action.args[1] and q.location in disc.locations      # put-down/pick-up ?b ?l ?d
        assert q.region == disc.locations[q.location].region
    for q in picks:
        assert q.held is None and q.location == disc.initial_locations[q.body]
    red = next(q for q in picks if q.body == "red")
    assert (red.location, red.region) == ("region1_0_-1", "region1")
    for q in places:
        assert q.held == q.body == q.state.held
        assert q.target_pose == disc.placed_pose(problem.scene, q.body, q.location, q.state.held_pose.orientation)
    # the sample takes places from every region in turn
    assert {q.region for q in places} == {"region1", "region2"}
    assert [q.region for q in places[:2]] == ["region1", "region2"]


def test_a_query_is_checked_where_it_is_made():
    pose = Pose((0.5, 0.25, 0.7))
    empty = WorldState({}, (0.0,) * 7)
    holding = WorldState({}, (0.0,) * 7, "red", None, pose)
    # made as before the fields: held is the state's
    assert FeasibilityQuery("place", "red", "+z", pose, holding).held == "red"
    assert FeasibilityQuery("pick", "red", "+z", pose, empty).held is None
    with pytest.raises(ValueError, match=r"\(put-down red region2_0_0 pz\)\): a place of 'red' needs it in hand; "
                                         "the state holds nothing"):
        FeasibilityQuery("place", "red", "+z", pose, empty, "(put-down red region2_0_0 pz)")
    with pytest.raises(ValueError, match="a place of 'blue' needs it in hand; the state holds red"):
        FeasibilityQuery("place", "blue", "+z", pose, holding)
    with pytest.raises(ValueError, match=r"FeasibilityQuery.held \(pick red\): 'red', but the state holds nothing"):
        FeasibilityQuery("pick", "red", "+z", pose, empty, held="red")
    with pytest.raises(TypeError, match="FeasibilityQuery.region"):
        FeasibilityQuery("pick", "red", "+z", pose, empty, region=2)
    with pytest.raises(TypeError, match="FeasibilityQuery.action_args"):
        FeasibilityQuery("pick", "red", "+z", pose, empty, action_args=("red", 3))
    with pytest.raises(TypeError, match="FeasibilityQuery.action_args"):
        FeasibilityQuery("pick", "red", "+z", pose, empty, action_args="red region1_0_-1 pz")
    q = FeasibilityQuery("pick", "red", "+z", pose, empty, action_args=["red", "region1_0_-1", "pz"])
    assert q.action_args == ("red", "region1_0_-1", "pz")          # a tuple, so the query stays hashable
    with pytest.raises(AttributeError):
        q.region = "region2"                                          # frozen


def test_the_interface_refuses_a_place_whose_body_is_not_in_hand(tiny):
    problem, _ = tiny
    iface, task = problem.interface, problem.task
    place = task.action("(put-down red region2_0_0 pz)")
    with pytest.raises(InputError, match=r"\(put-down red region2_0_0 pz\): a place of 'red' asked while the hand "
                                         "holds nothing"):
        iface.query(place, iface.initial_state())


class _TextReader:
    """A screen that parses the action's text instead of reading query.region."""

    name, refines = "text_reader", False

    def __init__(self, context):
        pass

    def check(self, query):
        return FeasibilityResult(" region2_" not in query.action, self.name)

    def close(self):
        pass


def test_the_contract_check_catches_a_checker_that_parses_the_action_text(tiny):
    problem, queries = tiny
    with pytest.raises(ContractError, match="without its action text answered otherwise"):
        check_checker(CheckerSpec("text_reader", _TextReader, refines=False), problem=problem, queries=queries)


def test_the_keep_out_screen_keeps_the_contract_and_reads_the_region(tiny):
    problem, queries = tiny
    answers = check_checker(KEEP_OUT, problem=problem, queries=queries,
                            settings={"regions": ["region2"], "locations": [], "bodies": []})
    for q, a in zip(queries, answers):
        assert a.feasible == (q.kind == "pick" or q.region != "region2"), q.action
    one = next(q for q in queries if q.kind == "place" and q.region == "region1")
    answers = check_checker(KEEP_OUT, problem=problem, queries=[one],
                            settings={"regions": [], "locations": [one.location], "bodies": ["red"]})
    assert not answers[0].feasible and one.location in answers[0].reason
    with pytest.raises(InputError, match="no region 'region3'"):
        check_checker(KEEP_OUT, problem=problem, queries=queries[:1],
                      settings={"regions": ["region3"], "locations": [], "bodies": []})


def test_a_solve_with_the_keep_out_screen_puts_no_kept_body_into_the_region():
    from dataclasses import replace

    from tampkit import api
    from tampkit.plugins.manager import Registered, registry
    from tampkit.pddl.problem import validate_plan

    reg = registry()
    reg = replace(reg, checkers={**reg.checkers, KEEP_OUT.name: Registered(KEEP_OUT, "test", "test")})
    problem = api.load_problem("unpack", resolution=0.1, registry=reg)
    disc = problem.interface.disc

    def into_region2(result):
        return [s.text for s in result.steps if s.kind == "place" and s.body in ("blue", "red")
                and disc.locations[s.args[1]].region == "region2"]

    # the ground encoding's first plan puts a blocker into region2 (the factored one's does not)
    ground = {"encoding": "ground"}
    plain = api.solve(problem, registry=reg, settings=ground)
    assert plain.solved and into_region2(plain)       # without the screen, a blocker goes into region2
    kept = api.solve(problem, checkers=["keep_out_regions", "motion"], registry=reg, settings=ground,
                     checker_settings={"keep_out_regions": {"regions": ["region2"], "bodies": ["blue", "red"]}})
    assert kept.solved, kept.reason
    assert into_region2(kept) == []
    assert any(s.kind == "place" and s.body == "green" and disc.locations[s.args[1]].region == "region2"
               for s in kept.steps)
    assert kept.checkers["keep_out_regions"]["rejected"] > 0
    ok, reason, _ = validate_plan(problem.task, [problem.task.action(s.text) for s in kept.steps])
    assert ok, reason
