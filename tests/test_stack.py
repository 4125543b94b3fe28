"""Bodies as supports (stacking), physical checks in replay, start-state checks (issue 10)."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pybullet as pb
import pytest

from tampkit import config
from tampkit.feasibility.motion import MotionChecker
from tampkit.strategies.idtmp_learning import lessons
from tampkit.feasibility.protocol import CheckerContext, FeasibilityQuery, WorldState
from tampkit.plugins.manager import registry
from tampkit import from_config as _solve
from tampkit.world.pose import Pose
from tampkit.world.replay import check_plan_document

ROOT = Path(__file__).resolve().parents[1]
STACK = ROOT / "domains" / "stack"
UNPACK = ROOT / "domains" / "unpack"


@pytest.fixture(scope="module")
def solved():
    cfg = config.compose(["domain=stack", "resolution=0.04"], registry())
    return _solve.solve(cfg, registry())


@pytest.fixture(scope="module")
def doc(solved):
    return json.loads(json.dumps(solved.document()))


def _final_poses(doc: dict) -> dict[str, tuple]:
    """Where every movable body ends, from the document alone with plain pybullet (forward kinematics)."""
    c = pb.connect(pb.DIRECT)
    try:
        robot = doc["scene"]["robot"]
        rid = pb.loadURDF(robot["urdf"], robot["base_position"], robot["base_orientation"], useFixedBase=True,
                          physicsClientId=c)
        joints = {pb.getJointInfo(rid, j, physicsClientId=c)[1].decode(): j
                  for j in range(pb.getNumJoints(rid, physicsClientId=c))}
        links = {pb.getJointInfo(rid, j, physicsClientId=c)[12].decode(): j
                 for j in range(pb.getNumJoints(rid, physicsClientId=c))}
        ee = links[robot["end_effector_link"]]
        poses = {b["name"]: (tuple(b["position"]), tuple(b["orientation"])) for b in doc["scene"]["bodies"]}
        for step in doc["plan"]:
            if step["kind"] != "place":
                continue
            for name, v in zip(robot["joints"], step["trajectory"][-1]):
                pb.resetJointState(rid, joints[name], v, physicsClientId=c)
            s = pb.getLinkState(rid, ee, computeForwardKinematics=True, physicsClientId=c)
            g = step["grasp"]
            poses[step["attached"]] = pb.multiplyTransforms(s[4], s[5], g["position"], g["orientation"])
        return poses
    finally:
        pb.disconnect(c)


def _settle(doc: dict, poses: dict, seconds: float = 1.0) -> dict[str, float]:
    """Drop every movable body at its pose under gravity (plain pybullet); how far each one moves."""
    c = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        ids = {}
        for b in doc["scene"]["bodies"]:
            col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=b["half_extents"], physicsClientId=c)
            pos, orn = poses[b["name"]]
            ids[b["name"]] = pb.createMultiBody(0.1 if b["movable"] else 0.0, col, -1, pos, orn, physicsClientId=c)
            pb.changeDynamics(ids[b["name"]], -1, lateralFriction=0.8, physicsClientId=c)
        for _ in range(int(240 * seconds)):
            pb.stepSimulation(physicsClientId=c)
        return {n: math.dist(pb.getBasePositionAndOrientation(i, physicsClientId=c)[0], poses[n][0])
                for n, i in ids.items() if any(b["name"] == n and b["movable"] for b in doc["scene"]["bodies"])}
    finally:
        pb.disconnect(c)


# -- 4. stacking ------------------------------------------------------------------------------------


def test_stack_builds_the_tower_in_order(solved, doc):
    assert solved.solved, solved.reason
    assert len(solved.steps) == 8
    assert check_plan_document(doc) == []
    poses = _final_poses(doc)
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = (poses[n][0] for n in "abc")
    assert ay < -0.05                                        # a in region2
    assert math.hypot(bx - ax, by - ay) < 0.01 and bz == pytest.approx(az + 0.05, abs=1e-3)
    assert math.hypot(cx - bx, cy - by) < 0.01 and cz == pytest.approx(bz + 0.05, abs=1e-3)


def test_an_independent_physics_replay_accepts_the_tower(doc):
    """Every body where the plan leaves it, then gravity for a second: nothing falls or slides."""
    moved = _settle(doc, _final_poses(doc))
    assert max(moved.values()) < 3e-3, moved


def test_the_physics_replay_would_see_a_floating_box(doc):
    poses = _final_poses(doc)
    pos, orn = poses["c"]
    poses["c"] = ((pos[0] + 0.2, pos[1], pos[2]), orn)          # c off the tower, in mid-air
    assert _settle(doc, poses)["c"] > 0.05


def test_a_loaded_body_cannot_be_picked():
    from tampkit.world.scene import load_scene

    scene = load_scene(STACK / "scene.yaml")
    mc = MotionChecker(CheckerContext(scene, {}, 0))
    try:
        st = WorldState({b.name: b.pose for b in scene.movable}, scene.robot.initial_configuration)
        r = mc.check(FeasibilityQuery("pick", "a", "+z", st.poses["a"], st))
        assert not r.feasible and r.failure.kind == "loaded" and r.culprits == ("c",)
        assert r.failure.stage == "departure"
    finally:
        mc.close()


def test_a_location_on_a_box_moves_with_it():
    cfg = config.compose(["domain=stack", "resolution=0.04"], registry())
    problem = _solve.load(cfg, registry())
    iface, task = problem.interface, problem.task
    assert iface.support_of("top-a_0_0") == "a" and iface.support_of("region1_0_0") is None
    assert problem.discretisation.initial_locations["c"] == "top-a_0_0"     # c starts on a, not on the table
    st = iface.initial_state()
    moved = dict(st.poses)
    moved["a"] = Pose((0.45, -0.2, 0.625 + 1e-4))
    state = WorldState({k: v for k, v in moved.items() if k != "b"}, st.configuration, "b", None, st.poses["b"])
    place = next(a for a in task.actions if a.name == "put-down" and a.args[:2] == ("b", "top-a_0_0"))
    q = iface.query(place, state)
    assert q.target_pose.position[0] == pytest.approx(0.45) and q.target_pose.position[1] == pytest.approx(-0.2)
    assert q.target_pose.position[2] == pytest.approx(0.625 + 1e-4 + 0.025 + 0.025 + 1e-4, abs=1e-6)


# -- 5. physical checks in replay -------------------------------------------------------------------


def test_replay_rejects_a_box_released_in_mid_air(doc, tmp_path, tampkit_cli):
    bad = copy.deepcopy(doc)
    table = next(b for b in bad["scene"]["bodies"] if b["name"] == "table")
    table["position"][2] -= 0.03                      # the table 3 cm lower: every release floats
    problems = check_plan_document(bad)
    assert any("released a is not supported (30.1 mm above" in p for p in problems), problems   # 30 mm + the release clearance
    path = tmp_path / "doctored.json"
    path.write_text(json.dumps(bad))
    r = tampkit_cli("replay", str(path))
    assert r.returncode == 1 and "is not supported" in r.stdout and "Traceback" not in r.stderr


def test_replay_rejects_a_box_that_ends_inside_another(doc):
    bad = copy.deepcopy(doc)
    final = _final_poses(doc)
    pos, orn = final["c"]
    bad["scene"]["bodies"].append({"name": "intruder", "shape": "box", "half_extents": [0.01, 0.01, 0.01],
                                   "position": list(pos), "orientation": list(orn), "movable": False})
    problems = check_plan_document(bad)
    assert any("ends inside intruder" in p for p in problems), problems


# -- 6. start-state checks --------------------------------------------------------------------------


def _pack(tmp_path, scene_text: str, problem_text: str | None = None) -> Path:
    (tmp_path / "domain.pddl").write_text((UNPACK / "domain.pddl").read_text())
    (tmp_path / "problem.pddl").write_text(problem_text or (UNPACK / "problem.pddl").read_text())
    (tmp_path / "scene.yaml").write_text(scene_text)
    return tmp_path


def test_bodies_that_intersect_at_the_start_are_an_input_error(tmp_path, tampkit_cli):
    text = (UNPACK / "scene.yaml").read_text().replace("position: [0.465, 0.25, 0.675]", "position: [0.49, 0.25, 0.675]")
    pack = _pack(tmp_path, text)
    r = tampkit_cli("solve", str(pack), "resolution=0.1")
    assert r.returncode == 2, r.stdout + r.stderr
    assert "scene.yaml" in r.stderr and "(blue) intersects" in r.stderr and "green" in r.stderr
    assert "Traceback" not in r.stderr
    sunk = (UNPACK / "scene.yaml").read_text().replace("position: [0.52, 0.25, 0.65]", "position: [0.52, 0.25, 0.64]")
    r = tampkit_cli("solve", str(_pack(tmp_path, sunk)), "resolution=0.1")
    assert r.returncode == 2 and "(green) intersects" in r.stderr and "table" in r.stderr


def test_a_pddl_body_without_a_scene_body_is_an_input_error(tmp_path, tampkit_cli):
    problem = (UNPACK / "problem.pddl").read_text().replace("green blue red - box", "green blue red ghost - box")
    pack = _pack(tmp_path, (UNPACK / "scene.yaml").read_text(), problem)
    r = tampkit_cli("solve", str(pack), "resolution=0.1")
    assert r.returncode == 2 and "'ghost'" in r.stderr and "no movable body" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_a_body_in_no_region_is_a_named_warning(tmp_path, tampkit_cli):
    text = (UNPACK / "scene.yaml").read_text().replace(
        "  - {name: green,", "  - {name: stray, size: [0.05, 0.05, 0.05], position: [0.3, -0.4, 0.625], movable: true}\n"
                             "  - {name: green,")
    r = tampkit_cli("solve", str(_pack(tmp_path, text)), "resolution=0.1")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "warning:" in r.stdout + r.stderr and "(stray) stands in no region" in r.stdout + r.stderr


def test_a_failure_on_a_box_keeps_the_box_in_its_premise():
    """Putting b on a while c stands there fails; the lesson names where a is (the location moves with it)."""
    cfg = config.compose(["domain=stack", "resolution=0.04"], registry())
    problem = _solve.load(cfg, registry())
    iface, task = problem.interface, problem.task
    mc = MotionChecker(CheckerContext(problem.scene, {}, 0))
    try:
        st = iface.initial_state()
        pick = next(a for a in task.actions if a.name == "pick-up" and a.args[0] == "b")
        picked = mc.check(iface.query(pick, st))
        assert picked.feasible, picked.reason
        held = iface.advance(iface.query(pick, st), st, picked)
        # the domain forbids this symbolically ((at c top-a_0_0)); the geometry must agree
        place = next((a for a in task.actions if a.name == "put-down" and a.args[:2] == ("b", "top-a_0_0")))
        q = iface.query(place, held)
        r = mc.check(q)
        assert not r.feasible and r.failure.stage == "occupied" and r.culprits == ("c",)
        learned = lessons(iface, [pick, place], 1, [task.init, task.apply(pick, task.init)], q, r)
        assert [a for a, _ in learned] == [place.index]
        named = {arg for _, premise in learned for i, _ in premise for arg in task.atoms[i][1]}
        assert {"a", "c"} <= named
    finally:
        mc.close()
