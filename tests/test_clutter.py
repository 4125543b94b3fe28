"""Cluttered tables (issue 10): adaptive transfer, learning by cause, determinism under load, the clutter pack."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tampkit import config
from tampkit.feasibility.motion import MotionChecker
from tampkit.feasibility.protocol import CheckerContext, FeasibilityQuery, WorldState
from tampkit.plugins.manager import registry
from tampkit import from_config as _solve
from tampkit.strategies.idtmp_learning import lessons, minimal_hitting_sets
from tampkit.world.geometry import Box, penetration
from tampkit.world.pose import Pose
from tampkit.world.replay import check_plan_document
from tampkit.world.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
CLUTTER = ROOT / "domains" / "clutter" / "scene.yaml"


@pytest.fixture(scope="module")
def scene():
    return load_scene(CLUTTER)


@pytest.fixture(scope="module")
def checker(scene):
    mc = MotionChecker(CheckerContext(scene, {}, 0))
    yield mc
    mc.close()


def _initial(scene, without=()):
    return WorldState({b.name: b.pose for b in scene.movable if b.name not in without},
                      scene.robot.initial_configuration)


def _solve_cfg(*overrides):
    cfg = config.compose(["domain=clutter", *overrides], registry())
    return _solve.solve(cfg, registry())


# -- 1. adaptive transfer -------------------------------------------------------------------------


def test_a_tall_box_leaves_its_slot_above_its_neighbours(scene, checker):
    """n (15 cm) stands between two 11 cm corner boxes, e and w (15 cm) 5 mm off its corners: it is
    lifted until it clears the tallest body within the margin of its footprint by the margin."""
    st = _initial(scene)
    picked = checker.check(FeasibilityQuery("pick", "n", "+z", st.poses["n"], st))
    assert picked.feasible, picked.reason
    neighbours_top = 0.6 + 0.15
    margin = checker.settings.transfer_margin
    assert picked.details["lift"] == pytest.approx(neighbours_top + margin - 0.6, abs=1e-6)
    held = WorldState({b: p for b, p in st.poses.items() if b != "n"}, tuple(picked.trajectory[-1]), "n",
                      picked.grasp, st.poses["n"])
    target = Pose((0.45, -0.2, 0.6 + 0.075 + 1e-4))
    placed = checker.check(FeasibilityQuery("place", "n", "+z", target, held))
    assert placed.feasible, placed.reason
    assert placed.details["lift"] == pytest.approx(picked.details["lift"])
    assert placed.details["descent"] == pytest.approx(checker.settings.lift_distance)   # open table: the minimum
    # the trajectory's first waypoints are the straight lift: the body's bottom ends above the corners
    w = checker.world
    bottoms = []
    for q in placed.trajectory[:20]:
        body = w.end_effector_pose(q) * held.grasp.body_in_hand
        bottoms.append(body.position[2] - 0.075)
    assert max(bottoms) >= neighbours_top + margin - 1e-4


def test_a_fixed_short_lift_is_still_available_as_the_minimum(scene):
    mc = MotionChecker(CheckerContext(scene, {"transfer_margin": 0.0}, 0))
    try:
        st = _initial(scene)
        r = mc.check(FeasibilityQuery("pick", "n", "+z", st.poses["n"], st))
        # no margin: only bodies whose footprint overlaps count (none here): the fixed minimum
        assert r.feasible and r.details["lift"] == pytest.approx(mc.settings.lift_distance)
    finally:
        mc.close()


# -- 2. learning by cause ---------------------------------------------------------------------------


def test_minimal_hitting_sets():
    assert minimal_hitting_sets([["e", "w"], ["n", "s"]]) == [("e", "n"), ("e", "s"), ("n", "w"), ("s", "w")]
    assert minimal_hitting_sets([["a"], ["a", "b"]]) == [("a",)]
    assert minimal_hitting_sets([]) == [()]
    assert minimal_hitting_sets([[str(i)] for i in range(13)]) is None     # too many bodies: the caller falls back


def test_blocked_target_names_its_alternatives(scene, checker):
    st = _initial(scene)
    r = checker.check(FeasibilityQuery("pick", "target", "+z", st.poses["target"], st))
    assert not r.feasible and r.failure.stage == "grasp"
    blocking = r.failure.blocking
    assert blocking and all(set(b) <= set(r.culprits) for b in blocking)
    # each alternative is freed only by moving all of its bodies; a hitting set is smaller than the union
    assert min(len(h) for h in minimal_hitting_sets(blocking)) < len(r.culprits)


def test_an_occupied_target_forbids_every_location_that_meets_the_body():
    cfg = config.compose(["domain=clutter", "resolution=0.02"], registry())
    problem = _solve.load(cfg, registry())
    iface, task = problem.interface, problem.task
    mc = MotionChecker(CheckerContext(problem.scene, {}, 0))
    try:
        st = iface.initial_state()
        pick = next(a for a in task.actions if a.name == "pick-up" and a.args[0] == "n")
        place = next(a for a in task.actions if a.name == "put-down" and a.args[:2] == ("n", "region1_0_0"))
        picked = mc.check(iface.query(pick, st))
        assert picked.feasible, picked.reason
        held = iface.advance(iface.query(pick, st), st, picked)
        q = iface.query(place, held)
        r = mc.check(q)
        assert not r.feasible and r.failure.stage == "occupied" and "target" in r.culprits
        trace = [task.init, task.apply(pick, task.init)]
        learned = lessons(iface, [pick, place], 1, trace, q, r)
        at_target_now = {i for i in trace[1] if "target" in task.atoms[i][1]}
        # (a) n anywhere its box would meet the target where it stands, while the target stays there
        forbidden = {task.actions[a].args[1] for a, p in learned
                     if task.actions[a].args[0] == "n" and {i for i, _ in p} == at_target_now}
        assert "region1_0_0" in forbidden and len(forbidden) >= 9       # one learning step, many locations
        tb = Box(problem.scene.body("target").half_extents, st.poses["target"])
        for loc in forbidden:
            placed = Box(problem.scene.body("n").half_extents,
                         problem.discretisation.placed_pose(problem.scene, "n", loc, q.target_pose.orientation))
            assert penetration(placed, tb) > 0
        # (b) n at region1_0_0 while the target is at any location near it, and (c) the target at
        # those locations while n is at region1_0_0: the pair's conflict both ways round
        near = {task.atoms[i][1][1] for a, p in learned if a == place.index for i, _ in p
                if task.atoms[i][1][0] == "target"}
        back = {task.actions[a].args[1] for a, p in learned if task.actions[a].args[0] == "target"
                and any(task.atoms[i][1] == ("n", "region1_0_0") for i, _ in p)}
        assert len(near) >= 9 and near == back
        # (d) and the pair at every location both could share: each never placed where the other is
        shared = {(task.actions[a].args[0], task.atoms[i][1]) for a, p in learned for i, _ in p
                  if len(p) == 1 and task.actions[a].name == "put-down" and task.atoms[i][1][1] == task.actions[a].args[1]}
        everywhere = {a.args[1] for a in task.actions if a.name == "put-down" and a.args[0] == "target"
                      and problem.interface.support_of(a.args[1]) is None}
        assert len(everywhere) > 10 * len(back)
        assert {loc for b, (o, loc) in shared if (b, o) == ("target", "n")} == everywhere
        for loc in near:
            other = Box(tb.half_extents, problem.discretisation.placed_pose(problem.scene, "target", loc,
                                                                           st.poses["target"].orientation))
            assert penetration(Box(problem.scene.body("n").half_extents, q.target_pose), other) > 0
        assert all(all(v for _, v in p) for _, p in learned)
    finally:
        mc.close()


def _plank_pack(tmp_path):
    """Unpack plus a long plank with a lid hanging 5 mm above one end of it: the plank cannot rise."""
    unpack = ROOT / "domains" / "unpack"
    (tmp_path / "domain.pddl").write_text((unpack / "domain.pddl").read_text())
    (tmp_path / "problem.pddl").write_text((unpack / "problem.pddl").read_text()
                                           .replace("green blue red - box", "green blue red plank lid - box"))
    (tmp_path / "scene.yaml").write_text((unpack / "scene.yaml").read_text().replace(
        "  - {name: green,",
        "  - {name: plank, size: [0.04, 0.18, 0.05], position: [0.45, -0.2, 0.625], movable: true}\n"
        "  - {name: lid, size: [0.05, 0.05, 0.02], position: [0.45, -0.14, 0.665], movable: true}\n"
        "  - {name: green,"))
    from tampkit.tamp.problem import build_problem
    return build_problem("plank", str(tmp_path / "domain.pddl"), str(tmp_path / "problem.pddl"),
                         str(tmp_path / "scene.yaml"), 0.1)


def test_a_body_that_cannot_leave_its_slot_fails_at_departure(tmp_path):
    """A lid hangs 5 mm over one end of the plank: the plank can be grasped, but not lifted out. The
    place fails at departure (its straight lift hits the lid and no path gets the plank out), and
    the lesson forbids the pick that took it, under "plank and lid where they are", not one target."""
    problem = _plank_pack(tmp_path)
    assert any("lid" in n and "stands in no region" in n for n in problem.notes)    # it floats: a warning
    iface, task = problem.interface, problem.task
    mc = MotionChecker(CheckerContext(problem.scene, {"planning_checks": 300}, 0))
    try:
        st = iface.initial_state()
        pick = next(a for a in task.actions if a.name == "pick-up" and a.args[0] == "plank")
        picked = mc.check(iface.query(pick, st))
        assert picked.feasible, picked.reason
        held = iface.advance(iface.query(pick, st), st, picked)
        place = next(a for a in task.actions if a.name == "put-down" and a.args[0] == "plank"
                     and a.args[1] == "region2_1_0")
        q = iface.query(place, held)
        r = mc.check(q)
        assert not r.feasible and r.failure.stage == "departure", (r.reason, getattr(r.failure, "stage", None))
        assert "lid" in r.culprits
        learned = lessons(iface, [pick, place], 1, [task.init, task.apply(pick, task.init)], q, r)
        assert {a for a, _ in learned} == {pick.index}
        for _, premise in learned:
            named = {task.atoms[i][1][0] for i, _ in premise}
            assert "plank" in named and all(v for _, v in premise)
        # without the lid the same place works
        away = WorldState({**held.poses, "lid": Pose((0.45, 0.0, 0.611))}, held.configuration, held.held,
                          held.grasp, held.held_pose)
        assert mc.check(iface.query(place, away)).feasible
    finally:
        mc.close()


# -- 7. the clutter pack, end to end ----------------------------------------------------------------


@pytest.fixture(scope="module")
def solved02():
    return _solve_cfg("resolution=0.02")


def test_clutter_solves_at_0_02_with_few_solver_calls(solved02):
    r = solved02
    assert r.solved, r.reason
    s = r.stats
    assert s.solver_calls <= 30 and s.motion_calls <= 60, (s.solver_calls, s.motion_calls)
    moved = [st.body for st in r.steps if st.kind == "pick"]
    assert moved[-1] == "target" and {"n", "s", "e", "w"} <= set(moved)
    doc = json.loads(json.dumps(r.document()))
    assert check_plan_document(doc) == []


# -- 3. determinism on a loaded machine --------------------------------------------------------------


def test_same_seed_same_plan_while_another_core_is_busy():
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        runs = [_solve_cfg("resolution=0.04", "seed=3") for _ in range(2)]
    finally:
        busy.kill()
        busy.wait()
    docs = [[(s.action, s.args, s.trajectory) for s in r.steps] for r in runs]
    assert runs[0].solved and docs[0] == docs[1]
    assert not any("wall-clock" in n for r in runs for n in r.notes)


def test_a_result_decided_by_wall_time_says_so():
    # `state` tries plans whose transfers need a planned path (the default may need none at 0.1 m)
    cfg = config.compose(["domain=unpack", "resolution=0.1", "generalisation=state",
                          "checkers.motion.planning_time=1e-9"], registry())
    r = _solve.solve(cfg, registry())
    assert any("wall-clock limit" in n for n in r.notes), r.notes
