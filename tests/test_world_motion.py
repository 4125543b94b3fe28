"""The geometric layer on the Unpack scene: world, grasps, IK, OMPL planning, the motion checker, replay."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tampkit.errors import InputError, TampkitError
from tampkit.feasibility.motion import MotionChecker, query_seed
from tampkit.feasibility.protocol import CheckerContext, FeasibilityQuery, WorldState
from tampkit.motion.grasps import grasp_candidates
from tampkit.motion.ik import pose_error, solve_ik
from tampkit.motion.planner import available_planners, interpolate, plan_path
from tampkit.world.pose import Pose
from tampkit.world.replay import check_plan_document, render_gif, scene_document, show_gui
from tampkit.world.scene import discretise, load_scene
from tampkit.world.world import World

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "domains" / "unpack" / "scene.yaml"


@pytest.fixture(scope="module")
def scene():
    return load_scene(SCENE)


@pytest.fixture(scope="module")
def initial(scene):
    return WorldState(poses={b.name: b.pose for b in scene.movable},
                      configuration=scene.robot.initial_configuration)


@pytest.fixture(scope="module")
def checker(scene):
    mc = MotionChecker(CheckerContext(scene, {}, 0))
    yield mc
    mc.close()


def pick(scene, state, body):
    return FeasibilityQuery("pick", body, "+z", state.poses[body], state, f"(pick-up {body})")


def document(scene, steps):
    """A plan document holding the given (kind, body, result) steps."""
    plan = [{"action": f"{kind}-{body}", "args": [body], "kind": kind, "body": body,
             "trajectory": [list(q) for q in r.trajectory],
             "attached": r.attached, "grasp": r.grasp.body_in_hand.to_json()} for kind, body, r in steps]
    return json.loads(json.dumps({"solved": True, "problem": {"domain": "unpack", "seed": 0, "strategy": "test"},
                                  "plan": plan, "stats": {"total_time": 0.0, "solver_calls": 0, "plans_tried": 0,
                                                          "horizon": len(plan)},
                                  "scene": scene_document(scene)}))   # as read from a file


# -- the Unpack story -------------------------------------------------------------------------------


def test_green_is_blocked_by_blue_and_red(scene, initial, checker):
    r = checker.check(pick(scene, initial, "green"))
    assert not r.feasible
    assert set(r.culprits) == {"blue", "red"}
    assert r.trajectory is None and "collide" in r.reason


def test_blue_is_blocked_by_red(scene, initial, checker):
    r = checker.check(pick(scene, initial, "blue"))
    assert not r.feasible
    assert "red" in r.culprits


def test_red_is_free_and_its_trajectory_replays(scene, initial, checker):
    r = checker.check(pick(scene, initial, "red"))
    assert r.feasible and r.attached is None and r.grasp.direction == "+z"
    assert tuple(r.trajectory[0]) == tuple(initial.configuration)
    # the hand ends where the grasp says: body pose = EE * body_in_hand
    with World(scene) as w:
        pe, ae = pose_error(w.end_effector_pose(r.trajectory[-1]) * r.grasp.body_in_hand, initial.poses["red"])
    assert pe < 1e-4 and ae < 1e-3
    assert check_plan_document(document(scene, [("pick", "red", r)])) == []


def test_either_neighbour_alone_blocks_green_and_green_is_free_without_both(scene, initial, checker):
    away = {"red": Pose((0.55, -0.3, 0.7)), "blue": Pose((0.4, -0.3, 0.675))}
    for moved, blocker in (("red", "blue"), ("blue", "red")):
        state = WorldState({**initial.poses, moved: away[moved]}, initial.configuration)
        r = checker.check(pick(scene, state, "green"))
        assert not r.feasible and r.culprits == (blocker,)
    state = WorldState({**initial.poses, **away}, initial.configuration)
    assert checker.check(pick(scene, state, "green")).feasible


def test_pick_then_place_into_region2(scene, initial, checker):
    r = checker.check(pick(scene, initial, "red"))
    disc = discretise(scene, 0.04)
    target = disc.placed_pose(scene, "red", "region2_0_0", (0, 0, 0, 1))
    held = WorldState({b: p for b, p in initial.poses.items() if b != "red"}, r.trajectory[-1],
                      held="red", grasp=r.grasp)
    p = checker.check(FeasibilityQuery("place", "red", "+z", target, held))
    assert p.feasible and p.attached == "red" and p.grasp == r.grasp
    assert tuple(p.trajectory[0]) == tuple(r.trajectory[-1])
    assert check_plan_document(document(scene, [("pick", "red", r), ("place", "red", p)])) == []
    # a target that intersects a box fails at once, naming it
    onto_blue = Pose((0.465, 0.25, 0.70))
    bad = checker.check(FeasibilityQuery("place", "red", "+z", onto_blue, held))
    assert not bad.feasible and bad.culprits == ("blue",) and bad.time < 0.05


def test_full_unpack_plan_replays(scene, initial, checker):
    disc = discretise(scene, 0.04)
    poses, q, steps = dict(initial.poses), initial.configuration, []
    for body, loc in (("red", "region2_2_-2"), ("blue", "region2_2_2"), ("green", "region2_-2_-3")):
        r = checker.check(pick(scene, WorldState(dict(poses), q), body))
        assert r.feasible, (body, r.reason)
        rest = {b: pose for b, pose in poses.items() if b != body}
        target = disc.placed_pose(scene, body, loc, (0, 0, 0, 1))
        p = checker.check(FeasibilityQuery("place", body, "+z", target,
                                           WorldState(rest, r.trajectory[-1], held=body, grasp=r.grasp)))
        assert p.feasible, (body, p.reason)
        steps += [("pick", body, r), ("place", body, p)]
        poses, q = {**rest, body: target}, p.trajectory[-1]
    assert check_plan_document(document(scene, steps)) == []


# -- determinism ------------------------------------------------------------------------------------


def test_same_seed_same_trajectories_in_any_order(scene, initial):
    queries = [pick(scene, initial, "red"), pick(scene, initial, "green")]
    a = MotionChecker(CheckerContext(scene, {}, 7))
    b = MotionChecker(CheckerContext(scene, {}, 7))
    try:
        first = [a.check(q) for q in queries]
        second = [b.check(q) for q in reversed(queries)][::-1]
        for x, y in zip(first, second):
            assert (x.feasible, x.trajectory, x.culprits) == (y.feasible, y.trajectory, y.culprits)
    finally:
        a.close()
        b.close()
    assert query_seed(7, queries[0]) != query_seed(8, queries[0])


def _planned(seed: int):
    """A path that needs OMPL (direct connection disabled) between two Unpack configurations."""
    scene = load_scene(SCENE)
    with World(scene) as w:
        rng = np.random.default_rng(0)
        red = scene.body("red")
        goal = solve_ik(w, grasp_candidates(red.half_extents, "+z")[0].pregrasp_pose(red.pose), rng,
                        seeds=[scene.robot.initial_configuration]).configuration
        lo, hi = w.joint_limits
        return plan_path(scene.robot.initial_configuration, goal, w.is_valid, lo, hi, seed=seed,
                         try_direct=False, max_step=0.05)


def test_planner_is_reproducible_in_process_and_across_processes():
    a, b = _planned(11), _planned(11)
    assert a.ok and a.status == "exact" and a.path == b.path
    code = ("import json, sys; sys.path.insert(0, %r); from tests.test_world_motion import _planned; "
            "print(json.dumps(_planned(11).path))" % str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=60)
    assert out.returncode == 0, out.stderr
    other = json.loads(out.stdout.strip().splitlines()[-1])
    assert [list(q) for q in a.path] == other


# -- the world --------------------------------------------------------------------------------------


def test_two_worlds_do_not_interfere(scene):
    with World(scene) as w1, World(scene) as w2:
        assert w1.client != w2.client
        q = (0.3, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0)
        w1.set_configuration(q)
        w1.set_pose("green", Pose((0.3, -0.3, 0.65)))
        assert w2.configuration() == pytest.approx(scene.robot.initial_configuration)
        assert w2.pose("green").position == pytest.approx(scene.body("green").pose.position)
        assert w1.configuration() == pytest.approx(q)
    w3 = World(scene)
    w3.close()
    w3.close()          # idempotent


def test_collision_semantics(scene):
    with World(scene) as w:
        assert w.collisions() == frozenset()               # boxes resting on the table are contacts
        green = scene.body("green")
        # every top grasp of green hits both neighbours; the target itself is never touched
        rng = np.random.default_rng(0)
        for cand in grasp_candidates(green.half_extents, "+z"):
            ik = solve_ik(w, cand.tool_pose(green.pose), rng, seeds=[scene.robot.initial_configuration])
            assert ik.configuration is None and ik.in_limit > 0 and ik.blocking >= {"blue", "red"}
            assert "green" not in ik.blocking
        # ignoring bodies treats them as absent
        cand = grasp_candidates(green.half_extents, "+z")[0]
        ik = solve_ik(w, cand.tool_pose(green.pose), rng, seeds=[scene.robot.initial_configuration],
                      ignore=("blue", "red"))
        assert ik.configuration is not None
        assert w.collisions(ik.configuration) == {"blue", "red"}
        # self-collision is reported as "robot": the wrist bent fully, the hand against the forearm
        assert w.collisions((0.0, 0.0, 0.0, 0.0, 0.0, 2.09, 0.0)) == {"robot"}
        assert w.collisions((0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)) == frozenset()


def test_grasp_candidates_geometry(scene):
    red = scene.body("red")
    tops = grasp_candidates(red.half_extents, "+z")
    assert [c.name for c in tops] == ["+z/yaw0", "+z/yaw90", "+z/yaw180", "+z/yaw270"]
    for c in tops:
        tool = c.tool_pose(red.pose)
        # tool point 2.5 cm below the top face, approaching straight down, pre-grasp 5 cm above
        assert tool.position == pytest.approx((0.49, 0.195, 0.8 - 0.025))
        down = (tool * Pose((0, 0, 1))).position[2] - tool.position[2]
        assert down == pytest.approx(-1.0)
        assert c.pregrasp_pose(red.pose).position[2] == pytest.approx(tool.position[2] + 0.05)
    sides = grasp_candidates(red.half_extents, "+x")
    assert len(sides) == 2
    for c in sides:
        tool = c.tool_pose(red.pose)
        fingers = (tool * Pose((0, 1, 0))).position
        assert fingers[2] == pytest.approx(tool.position[2])      # finger axis horizontal
        assert tool.position[0] == pytest.approx(0.49)            # fingertips reach the centre plane


# -- settings and errors ----------------------------------------------------------------------------


def test_settings_are_validated(scene):
    from tampkit.plugins.manager import registry

    spec = registry().get("checkers", "motion")         # the built-ins' specs live in tampkit.plugins.builtins
    assert spec.name == "motion" and spec.refines and spec.defaults["planner"] == "RRTConnect"
    assert spec.factory.load() is MotionChecker
    with pytest.raises(InputError, match="planner"):
        MotionChecker(CheckerContext(scene, {"planner": "NoSuchPlanner"}, 0))
    with pytest.raises(InputError, match="planning_tme"):
        MotionChecker(CheckerContext(scene, {"planning_tme": 1.0}, 0))
    with pytest.raises(InputError, match="RRTConnect"):
        plan_path((0.0,), (1.0,), lambda q: True, (-2.0,), (2.0,), planner="rrtconnect")
    assert {"RRTConnect", "RRTstar", "PRM", "BITstar"} <= set(available_planners())
    mc = MotionChecker(CheckerContext(scene, {"planner": "BITstar", "planning_time": 0.5}, 0))
    mc.close()


# -- replay -----------------------------------------------------------------------------------------


def test_replay_catches_bad_plans(scene, initial, checker):
    r = checker.check(pick(scene, initial, "red"))
    doc = document(scene, [("pick", "red", r)])
    # teleport: the trajectory does not start at the initial configuration
    jumped = json.loads(json.dumps(doc))
    jumped["plan"][0]["trajectory"][0][0] += 0.3
    assert any("initial configuration" in p for p in check_plan_document(jumped))
    # sweep the hand through green and blue: a straight line from home into green's top
    with World(scene) as w:
        green = scene.body("green")
        cand = grasp_candidates(green.half_extents, "+z")[0]
        q = solve_ik(w, cand.tool_pose(green.pose), np.random.default_rng(0),
                     seeds=[scene.robot.initial_configuration], check_collisions=False).configuration
    swept = json.loads(json.dumps(doc))
    swept["plan"][0]["trajectory"] = [list(scene.robot.initial_configuration), list(q)]
    problems = check_plan_document(swept)
    # one straight segment that far is a jump: refused as such, and not replayed
    assert any("waypoint 1" in p and "rad between waypoints" in p for p in problems)
    # the same line in steps the replay admits: the collisions along it are found
    swept["plan"][0]["trajectory"] = [list(v) for v in interpolate([scene.robot.initial_configuration, q], 0.2)]
    problems = check_plan_document(swept)
    assert any("penetrates" in p for p in problems)
    assert any("does not reach red" in p for p in problems)


def test_scene_document(scene):
    doc = scene_document(scene)
    assert Path(doc["robot"]["urdf"]).is_absolute() and Path(doc["robot"]["urdf"]).is_file()
    assert doc["robot"]["joints"] == [f"lbr_iiwa_joint_{i}" for i in range(1, 8)]
    assert doc["robot"]["end_effector_link"] == "tool"
    assert {b["name"] for b in doc["bodies"]} == {"pedestal", "table", "green", "blue", "red"}
    region2 = next(g for g in doc["regions"] if g["name"] == "region2")
    assert region2["center"] == pytest.approx([0.45, -0.2, 0.6]) and len(region2["half_extents"]) == 3


def test_render_gif_is_atomic(scene, initial, checker, tmp_path):
    from PIL import Image

    r = checker.check(pick(scene, initial, "red"))
    out = render_gif(document(scene, [("pick", "red", r)]), tmp_path / "pick.gif", size=(64, 48),
                     max_frames=6)
    assert out.is_file() and [p.name for p in tmp_path.iterdir()] == ["pick.gif"]
    with Image.open(out) as im:
        assert im.size == (64, 48) and im.n_frames >= 2


@pytest.mark.skipif(bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")),
                    reason="a display exists: the GUI would open")
def test_show_gui_without_display_is_a_clear_error(scene):
    with pytest.raises(TampkitError, match="display"):
        show_gui({"scene": scene_document(scene), "plan": []})


def test_ik_respects_limits(scene):
    with World(scene) as w:
        rng = np.random.default_rng(3)
        target = Pose((0.5, -0.1, 0.9), (1.0, 0.0, 0.0, 0.0))
        r = solve_ik(w, target, rng, attempts=10)
        assert r.configuration is not None and w.within_limits(r.configuration)
        pe, ae = pose_error(w.end_effector_pose(r.configuration), target)
        assert pe < 1e-4 and ae < 1e-3
        # too close to the base for a top grasp: the elbow would have to bend past its limit
        near = solve_ik(w, Pose((0.3, -0.05, 0.775), (1.0, 0.0, 0.0, 0.0)), rng, attempts=8)
        assert near.configuration is None and near.in_limit == 0 and near.converged > 0


def test_load_plan_document(scene, initial, checker, tmp_path):
    r = checker.check(pick(scene, initial, "red"))
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(document(scene, [("pick", "red", r)])))
    from tampkit.world.replay import load_plan_document

    assert check_plan_document(load_plan_document(path)) == []
    (tmp_path / "bad.json").write_text('{"scene": {}, "plan": [}')
    with pytest.raises(InputError, match="bad.json:1"):
        load_plan_document(tmp_path / "bad.json")
    (tmp_path / "nokey.json").write_text('{"plan": []}')
    with pytest.raises(InputError, match="'solved' is a required property.*schema"):
        load_plan_document(tmp_path / "nokey.json")
    # the JSON Schema names the key at fault
    doc = json.loads(path.read_text())
    doc["scene"]["bodies"][0]["half_extents"] = [0.1, 0.1]
    (tmp_path / "short.json").write_text(json.dumps(doc))
    with pytest.raises(InputError, match=r"scene.bodies\[0\].half_extents"):
        load_plan_document(tmp_path / "short.json")
    # an unsolved document: nothing to replay, said plainly
    (tmp_path / "unsolved.json").write_text(json.dumps({**json.loads(path.read_text()), "solved": False,
                                                          "plan": [], "reason": "time limit"}))
    assert load_plan_document(tmp_path / "unsolved.json")["solved"] is False
    with pytest.raises(InputError, match="holds no plan.*time limit"):
        load_plan_document(tmp_path / "unsolved.json", require_plan=True)


# -- the reach bound, failure kinds, the check budget, swapping scenes -----------------------------


def test_reach_bound_never_rejects_a_reachable_pose(scene):
    with World(scene) as w:
        assert 0.85 < w.reach.radius < 0.95             # the iiwa: 0.2045 + 0.2155 + 0.1845 + 0.2155 + 0.081
        rng = np.random.default_rng(0)
        lo, hi = (np.asarray(v) for v in w.joint_limits)
        for _ in range(500):
            q = rng.uniform(lo, hi)
            assert w.may_reach(w.end_effector_pose(q), slack=0.0)
        far = Pose((1.6, 0.0, 0.9), (1.0, 0.0, 0.0, 0.0))
        assert not w.may_reach(far)


def test_failure_kinds(scene, initial, checker):
    green = checker.check(pick(scene, initial, "green"))
    assert green.failure.kind == "collision" and {"blue", "red"} <= set(green.failure.collisions)
    far = WorldState({**initial.poses, "red": Pose((1.8, 0.0, 0.7))}, initial.configuration)
    r = checker.check(FeasibilityQuery("pick", "red", "+z", far.poses["red"], far))
    assert not r.feasible and r.failure.kind == "reach" and "reach" in r.reason


def test_path_budget_is_counted_in_checks():
    # a wall the path cannot cross: the check budget, not the clock, ends the search
    def valid(q):
        return abs(q[0]) > 0.5
    res = plan_path((-1.0, 0.0), (1.0, 0.0), valid, (-2.0, -2.0), (2.0, 2.0), time_limit=30.0, max_checks=3000)
    assert not res.ok and res.status == "budget" and not res.wall_clock_limited
    assert 3000 <= res.checks < 3100
    again = plan_path((-1.0, 0.0), (1.0, 0.0), valid, (-2.0, -2.0), (2.0, 2.0), time_limit=30.0, max_checks=3000)
    assert again.checks == res.checks
    cut = plan_path((-1.0, 0.0), (1.0, 0.0), valid, (-2.0, -2.0), (2.0, 2.0), time_limit=0.01, max_checks=10**9)
    assert cut.status == "timeout" and cut.wall_clock_limited


def test_use_scene_swaps_bodies_without_reloading_the_robot(scene, initial):
    from dataclasses import replace

    mc = MotionChecker(CheckerContext(scene, {}, 0))
    try:
        before = mc.check(pick(scene, initial, "green"))
        robot = mc.world.robot
        bodies = tuple(b for b in scene.bodies if b.name not in ("blue", "red"))
        alone = replace(scene, bodies=bodies)
        mc.use_scene(alone)
        assert mc.world.robot == robot and set(mc.world.movable_names) == {"green"}
        st = WorldState({"green": initial.poses["green"]}, initial.configuration)
        assert mc.check(pick(alone, st, "green")).feasible
        mc.use_scene(scene)
        assert mc.check(pick(scene, initial, "green")).culprits == before.culprits
    finally:
        mc.close()


def test_a_segment_is_checked_at_exactly_the_configurations_a_replay_visits():
    """OMPL's motion check on a-b visits the floats first_invalid visits on the interpolated a-b, no more, no fewer."""
    from tampkit.motion.planner import _coarse_to_fine, first_invalid, segment_samples

    rng = np.random.default_rng(3)
    for _ in range(300):
        a = tuple(rng.uniform(-2.0, 2.0, 7).tolist())
        b = tuple((np.array(a) + rng.normal(0.0, rng.choice([1e-3, 0.05, 0.8]), 7)).tolist())
        max_step, check = rng.choice([0.05, 0.2]), float(rng.choice([0.01, 0.03]))
        visited = []
        first_invalid(interpolate([a, b], max_step), lambda q: visited.append(tuple(q)) or True, check)
        points = [tuple(p.tolist()) for p in segment_samples(a, b, max_step, check)]
        assert points == visited[1:]                  # the replay also checks a itself
        order = _coarse_to_fine(len(points))
        assert order[0] == len(points) - 1 and sorted(order) == list(range(len(points)))
