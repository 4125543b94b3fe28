"""IDTMP's learning policy (tampkit/strategies/idtmp_learning.py, scene_facts.py) on Unpack's real task and geometry.

The failures are written by hand (typed Failure values a refiner could return), so each lesson is
checked against what it must say without planning a single motion: a premise about the failed state
holds in it and names exactly the bodies the cause names, and the geometric lessons (an occupied
target's locations, the pair conflicts, which hold in other states too) forbid only locations that
truly intersect.
"""

from __future__ import annotations

from itertools import combinations

import pytest

from conftest import DOMAINS
from tampkit.core.failure import Failure, Stage
from tampkit.core.feasibility import FeasibilityResult
from tampkit.core.geometry import Box, penetration
from tampkit.strategies.idtmp_learning import (CONFLICT_DEPTH, confirmed_occupied, conflicting_locations, full_premise, lessons,
                                               minimal_hitting_sets, premise_of, relevant_premise)
from tampkit.strategies.scene_facts import SceneFacts
from tampkit.tamp.problem import build_problem

UNPACK = DOMAINS / "unpack"


@pytest.fixture(scope="module")
def problem():
    return build_problem("unpack", str(UNPACK / "domain.pddl"), str(UNPACK / "problem.pddl"),
                         str(UNPACK / "scene.yaml"), resolution=0.05)


def _start_location(problem, body: str) -> str:
    task = problem.task
    return next(task.atoms[i][1][1] for i in task.init if task.atoms[i][0] == "at" and task.atoms[i][1][0] == body)


def _action(problem, name: str, *args: str):
    return next(a for a in problem.task.actions if a.name == name and a.args[:len(args)] == args)


def _bodies(problem, premise) -> set[str]:
    """The bodies a premise speaks of (each literal an atom about one body)."""
    movable = {b.name for b in problem.scene.movable}
    return {arg for i, _ in premise for arg in problem.task.atoms[i][1] if arg in movable}


def _holds(premise, state) -> bool:
    return all((i in state) == v for i, v in premise)


def _failed(failure: Failure | None, culprits=()) -> FeasibilityResult:
    return FeasibilityResult(False, "refiner", probability=0.0, culprits=tuple(culprits), failure=failure)


def _pick_then_place(problem, body: str, location: str):
    """[pick body where it starts, place it at location], the symbolic trace, and the place's query."""
    task, iface = problem.task, problem.interface
    pick = _action(problem, "pick-up", body, _start_location(problem, body))
    place = _action(problem, "put-down", body, location)
    trace = [task.init, task.apply(pick, task.init)]
    start = iface.initial_state()
    held = iface.advance(iface.query(pick, start), start)
    return [pick, place], trace, iface.query(place, held), iface.query(pick, start)


# -- premises --------------------------------------------------------------------------------------
def test_a_premise_is_the_true_atoms_of_its_bodies(problem):
    task, iface = problem.task, problem.interface
    got = premise_of(iface, task.init, ("green", "red"))
    want = sorted((i, True) for i in task.init if {"green", "red"} & set(task.atoms[i][1]))
    assert got == want and len(got) == 2          # (at green L), (at red L'): nothing else mentions them
    assert _bodies(problem, got) == {"green", "red"}
    assert premise_of(iface, task.init, ()) == []


def test_the_relevant_premise_names_target_and_culprits(problem):
    task, iface = problem.task, problem.interface
    pick = _action(problem, "pick-up", "green", _start_location(problem, "green"))
    query = iface.query(pick, iface.initial_state())
    premise = relevant_premise(iface, task.init, query, ("blue",), pick)
    assert _bodies(problem, premise) == {"green", "blue"} and _holds(premise, task.init)


def test_the_full_premise_is_the_exact_state(problem):
    task, iface = problem.task, problem.interface
    premise = full_premise(iface, task.init)
    assert len(premise) == len(task.atoms) and _holds(premise, task.init)
    assert {i for i, v in premise if v} == set(task.init)


# -- lessons by cause ------------------------------------------------------------------------------
def test_without_a_failure_the_culprits_are_the_premise(problem):
    task, iface = problem.task, problem.interface
    pick = _action(problem, "pick-up", "green", _start_location(problem, "green"))
    query = iface.query(pick, iface.initial_state())
    learned = lessons(iface, [pick], 0, [task.init], query, _failed(None, culprits=("blue", "red")))
    assert len(learned) == 1 and learned[0][0] == pick.index
    assert _bodies(problem, learned[0][1]) == {"green", "blue", "red"}


@pytest.mark.parametrize("blocking, premises", [
    ([["blue"], ["red"]], [{"green", "blue", "red"}]),         # two alternatives, one blocker each: both stay
    ([["blue", "red"]], [{"green", "blue"}, {"green", "red"}]),  # one alternative needing both gone: either keeps it
    ([], [{"green"}]),                                            # nothing movable frees it: the target alone
])
def test_blocking_sets_give_one_lesson_per_minimal_hitting_set(problem, blocking, premises):
    task, iface = problem.task, problem.interface
    pick = _action(problem, "pick-up", "green", _start_location(problem, "green"))
    query = iface.query(pick, iface.initial_state())
    result = _failed(Failure(Stage.GRASP, "collision", blocking), culprits=("blue", "red"))
    learned = lessons(iface, [pick], 0, [task.init], query, result)
    assert all(a == pick.index and _holds(p, task.init) for a, p in learned)
    assert sorted(map(sorted, (_bodies(problem, p) for _, p in learned))) == sorted(map(sorted, premises))


def test_a_departure_failure_forbids_the_pick_that_took_the_body(problem):
    task, iface = problem.task, problem.interface
    plan, trace, query, _ = _pick_then_place(problem, "green", "region2_0_0")
    result = _failed(Failure(Stage.DEPARTURE, "departure", [["red"]]), culprits=("red",))
    learned = lessons(iface, plan, 1, trace, query, result)
    assert [a for a, _ in learned] == [plan[0].index]             # the pick, not this one target
    (_, premise), = learned
    assert _bodies(problem, premise) == {"green", "red"} and _holds(premise, trace[0])
    # a departure with no pick of the body before it in the plan forbids the failed step itself
    alone = lessons(iface, plan[1:], 0, trace[1:], query, result)
    assert [a for a, _ in alone] == [plan[1].index] and all(_holds(p, trace[1]) for _, p in alone)


def test_an_occupied_target_forbids_exactly_the_locations_that_meet_the_body(problem):
    """Red put down where blue stands: every red location that would intersect blue, while blue stays."""
    task, iface, scene, disc = problem.task, problem.interface, problem.scene, problem.discretisation
    blue_at = _start_location(problem, "blue")
    plan, trace, query, _ = _pick_then_place(problem, "red", blue_at)
    result = _failed(Failure(Stage.OCCUPIED, "occupied", collisions=("blue",)), culprits=("blue",))
    learned = lessons(iface, plan, 1, trace, query, result)
    blue_premise = premise_of(iface, trace[1], ("blue",))
    assert _holds(blue_premise, trace[1])
    # (a) red's places while blue stands where it is: exactly the locations whose box meets blue's
    red_places = {task.actions[a].args[1] for a, p in learned
                  if task.actions[a].name == "put-down" and task.actions[a].args[0] == "red" and p == blue_premise}
    blue_box = Box(scene.body("blue").half_extents, query.state.poses["blue"])
    meets = {loc for loc in disc.locations if iface.support_of(loc) is None and penetration(
        Box(scene.body("red").half_extents, disc.placed_pose(scene, "red", loc, query.target_pose.orientation)),
        blue_box) > CONFLICT_DEPTH}
    assert blue_at in red_places and red_places == meets
    # (b) the pair both ways round: this place while blue is at a conflicting location, and blue's
    # place at such a location while red is at blue_at; each premise one `at` fact
    pair = [(a, p) for a, p in learned if p != blue_premise]
    assert pair and all(len(p) == 1 and task.atoms[p[0][0]][0] == "at" for _, p in pair)
    # (c) and the pair at every shared location: red's place at L while blue is at L, and blue's
    # while red is at L, on every location of a static support
    shared = {(task.actions[a].args[0], task.atoms[p[0][0]][1]) for a, p in learned
              if len(p) == 1 and task.atoms[p[0][0]][0] == "at" and task.actions[a].args[1] == task.atoms[p[0][0]][1][1]}
    static = {loc for loc in disc.locations if iface.support_of(loc) is None}
    assert {(b, (o, loc)) for b, (o, loc) in shared if b == "red"} == {("red", ("blue", loc)) for loc in static}
    assert {(b, (o, loc)) for b, (o, loc) in shared if b == "blue"} == {("blue", ("red", loc)) for loc in static}
    pair = [(a, p) for a, p in pair if task.actions[a].args[1] != task.atoms[p[0][0]][1][1] or
            task.actions[a].args[1] == blue_at]
    placed = Box(scene.body("red").half_extents, query.target_pose)
    for a, p in pair:
        action, (body, loc) = task.actions[a], task.atoms[p[0][0]][1]
        if action.index == plan[1].index:                          # red here while blue at loc
            assert body == "blue"
            other = Box(blue_box.half_extents, disc.placed_pose(scene, "blue", loc, blue_box.pose.orientation))
        else:                                                      # blue at its location while red here
            assert (action.args[0], body, loc) == ("blue", "red", blue_at)
            other = Box(blue_box.half_extents,
                        disc.placed_pose(scene, "blue", action.args[1], blue_box.pose.orientation))
        assert penetration(placed, other) > CONFLICT_DEPTH


def test_the_shared_locations_are_learned_only_from_a_failure_at_the_other_bodys_location(problem):
    """Red put down beside blue (meeting it, not at its location): the conflicts near that spot only."""
    task, iface = problem.task, problem.interface
    blue_at = _start_location(problem, "blue")
    near = conflicting_locations(iface, "red", _pick_then_place(problem, "red", blue_at)[2].target_pose.orientation,
                                 "blue", iface.initial_state())
    beside = next(loc for loc in sorted(near) if loc != blue_at)
    plan, trace, query, _ = _pick_then_place(problem, "red", beside)
    result = _failed(Failure(Stage.OCCUPIED, "occupied", collisions=("blue",)), culprits=("blue",))
    learned = lessons(iface, plan, 1, trace, query, result)
    shared = {task.atoms[p[0][0]][1][1] for a, p in learned if len(p) == 1 and task.atoms[p[0][0]][0] == "at"
              and task.actions[a].args[1] == task.atoms[p[0][0]][1][1]}
    assert shared and shared <= set(near) | {beside}      # the pair conflicts around the spot, no more


def test_a_held_body_conflicts_with_no_location(problem):
    iface = problem.interface
    plan, trace, query, _ = _pick_then_place(problem, "red", "region2_0_0")
    assert conflicting_locations(iface, "green", query.target_pose.orientation, "red", query.state) == []


def test_a_screens_occupied_verdict_is_confirmed_by_geometry_before_it_is_learned_as_the_refiners(problem):
    from tampkit.feasibility.learned import LearnedChecker
    from tampkit.core.feasibility import CheckerContext, FeasibilityQuery

    iface = problem.interface
    _, _, free, _ = _pick_then_place(problem, "green", "region2_0_0")
    red = free.state.poses["red"]
    spot = next(loc for loc in conflicting_locations(iface, "green", free.target_pose.orientation, "red", free.state))
    _, _, query, _ = _pick_then_place(problem, "green", spot)
    nfc = LearnedChecker("nfc", CheckerContext(problem.scene, {}, 0))
    said, clear = nfc.check_batch([query, free])
    assert not said.feasible and said.failure is not None and said.failure.stage is Stage.OCCUPIED
    assert said.failure.collisions == ("red",) and said.culprits == ("red",)
    assert "occupied" not in clear.details                          # a free placing pose goes to the network
    assert confirmed_occupied(iface, query, said)
    # a claim the geometry does not bear out stays a screen's verdict
    wrong = FeasibilityResult(False, "nfc", failure=Failure(Stage.OCCUPIED, "occupied", None, ("blue",)))
    assert not confirmed_occupied(iface, query, wrong)
    assert not confirmed_occupied(iface, free, said)
    guess = FeasibilityResult(False, "nfc", probability=0.1, culprits=("red",))
    assert not confirmed_occupied(iface, query, guess)
    assert penetration(Box(problem.scene.body("green").half_extents, query.target_pose),
                       Box(problem.scene.body("red").half_extents, red)) > 0
    # the same view asked as a pick (green standing there) is the network's to answer, cached or not
    from dataclasses import replace

    there = replace(query.state, poses={**query.state.poses, "green": query.target_pose}, held=None, grasp=None)
    pick = FeasibilityQuery("pick", "green", "+z", query.target_pose, there, "(pick-up green ...)")
    plain = LearnedChecker("nfc", CheckerContext(problem.scene, {"occupancy": False}, 0))
    want = plain.check(pick)
    for got in (nfc.check(pick), LearnedChecker("nfc", CheckerContext(problem.scene, {}, 0)).check(pick)):
        assert got.failure is None and "occupied" not in got.details
        assert got.probability == pytest.approx(want.probability, abs=1e-6) and got.feasible == want.feasible


def test_minimal_hitting_sets_are_hitting_and_minimal():
    families = [["a", "b"], ["b", "c"], ["c", "d"], ["a", "b", "c"]]
    found = minimal_hitting_sets(families)
    for h in found:
        assert all(set(h) & set(f) for f in families)                      # hits every family
        assert not any(all(set(s) & set(f) for f in families)               # and no proper subset does
                       for k in range(len(h)) for s in combinations(h, k))
    assert sorted(found) == [("a", "c"), ("b", "c"), ("b", "d")]
    assert minimal_hitting_sets([["a"]] * 3) == [("a",)]


# -- facts about the scene -------------------------------------------------------------------------
def test_scene_facts_keep_only_lessons_whose_premise_is_the_action_precondition(problem):
    task = problem.task
    place = _action(problem, "put-down", "green", "region2_0_0")
    facts = SceneFacts(task)
    red = premise_of(problem.interface, task.init, ("red",))
    assert facts.learn([(place.index, red)], "blocked by red") == []       # red could move: not a fact
    assert facts.learn([(place.index, list(place.pre))], "keep-out") == [place.index]
    assert facts.never == {place.index: "keep-out"}


def test_the_goal_is_out_of_reach_only_when_every_way_to_it_is_impossible(problem):
    task = problem.task
    places = [a for a in task.actions if a.name == "put-down" and a.args[0] == "green"
              and a.args[1].startswith("region2")]
    facts = SceneFacts(task)
    facts.learn([(a.index, list(a.pre)) for a in places[:-1]], "keep-out")
    assert not facts.goal_out_of_reach()                                    # one place into region2 is left
    facts.learn([(places[-1].index, list(places[-1].pre))], "keep-out")
    assert facts.goal_out_of_reach()
