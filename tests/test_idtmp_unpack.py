"""IDTMP end to end on Unpack: plans, their documents, reproducibility, generalisations, the CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from conftest import DOMAINS
from tampkit import config
from tampkit.plugins.manager import registry
from tampkit import from_config as _solve
from tampkit.world.tolerances import REPLAY_TOLERANCE   # the final check of a plan: deeper is a collision


def compose(overrides):
    return config.compose(overrides, registry())


def load(cfg):
    return _solve.load(cfg, registry())


def solve(cfg, problem=None):
    return _solve.solve(cfg, registry(), problem=problem)


def _cfg(*overrides):
    return compose(["domain=unpack", "resolution=0.1", *overrides])


@pytest.fixture(scope="module")
def problem01():
    return load(_cfg())


@pytest.fixture(scope="module")
def solved01(problem01):
    return solve(_cfg(), problem=problem01)


def test_unpack_solves_at_0_1_with_six_actions(solved01):
    r = solved01
    assert r.solved, r.reason
    assert len(r.steps) == 6
    moved = [s.body for s in r.steps if s.kind == "pick"]
    # both taller boxes must be moved before green; red before blue (blue is blocked by red)
    assert moved[-1] == "green" and set(moved[:2]) == {"red", "blue"} and moved.index("red") < moved.index("blue")
    assert [s.kind for s in r.steps] == ["pick", "place"] * 3
    s = r.stats
    # the direct plan (pick green, put it down) must fail first: green is boxed in
    assert s.plans_tried >= 2 and s.plans_refined >= 2 and s.motion_calls >= 6 and s.horizon == 6
    assert s.total_time >= s.task_time and s.feasibility_time >= s.motion_time > 0


def test_plan_document_follows_the_contract(solved01):
    doc = json.loads(json.dumps(solved01.document()))
    assert doc["solved"] is True
    assert {"domain", "resolution", "seed", "strategy", "feasibility"} <= set(doc["problem"])
    assert doc["problem"]["feasibility"] == "motion" and doc["problem"]["resolution"] == 0.1
    for key in ("total_time", "task_time", "motion_time", "feasibility_time", "solver_calls", "motion_calls",
                "classifier_calls", "plans_tried", "plans_refined", "horizon"):
        assert key in doc["stats"]
    robot = doc["scene"]["robot"]
    assert Path(robot["urdf"]).is_absolute() and Path(robot["urdf"]).is_file()
    assert len(robot["joints"]) == 7 and len(robot["initial_configuration"]) == 7
    names = {b["name"] for b in doc["scene"]["bodies"]}
    assert {"green", "blue", "red", "table", "pedestal"} <= names
    prev_end = robot["initial_configuration"]
    for step in doc["plan"]:
        assert step["kind"] in ("pick", "place") and step["direction"] == "+z"
        assert len(step["trajectory"]) >= 2 and all(len(q) == 7 for q in step["trajectory"])
        assert max(abs(a - b) for a, b in zip(step["trajectory"][0], prev_end)) < 1e-6
        prev_end = step["trajectory"][-1]
        assert step["attached"] == (step["body"] if step["kind"] == "place" else None)
        g = step["grasp"]
        assert len(g["position"]) == 3 and abs(math.sqrt(sum(v * v for v in g["orientation"])) - 1) < 1e-6


def _plain_pybullet_replay(doc: dict) -> list[str]:
    """Rebuild the scene from the document with nothing but pybullet, and replay it densely."""
    import pybullet as p

    cid = p.connect(p.DIRECT)
    problems = []
    try:
        r = doc["scene"]["robot"]
        robot = p.loadURDF(r["urdf"], r["base_position"], r["base_orientation"], useFixedBase=True,
                           physicsClientId=cid)
        joint_index = {p.getJointInfo(robot, j, physicsClientId=cid)[1].decode(): j
                       for j in range(p.getNumJoints(robot, physicsClientId=cid))}
        link_index = {p.getJointInfo(robot, j, physicsClientId=cid)[12].decode(): j
                      for j in range(p.getNumJoints(robot, physicsClientId=cid))}
        joints = [joint_index[n] for n in r["joints"]]
        ee = link_index[r["end_effector_link"]]
        bodies = {}
        for b in doc["scene"]["bodies"]:
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=b["half_extents"], physicsClientId=cid)
            bodies[b["name"]] = p.createMultiBody(0, col, -1, b["position"], b["orientation"], physicsClientId=cid)

        def set_q(q):
            for j, v in zip(joints, q):
                p.resetJointState(robot, j, v, physicsClientId=cid)

        for i, step in enumerate(doc["plan"]):
            traj, held = step["trajectory"], step["attached"]
            g = step["grasp"]
            for a, b in zip(traj, traj[1:]):
                n = max(1, int(math.ceil(max(abs(x - y) for x, y in zip(a, b)) / 0.01)))
                for k in range(n + 1):
                    q = [x + (y - x) * k / n for x, y in zip(a, b)]
                    set_q(q)
                    if held:
                        ls = p.getLinkState(robot, ee, computeForwardKinematics=True, physicsClientId=cid)
                        pos, orn = p.multiplyTransforms(ls[4], ls[5], g["position"], g["orientation"])
                        p.resetBasePositionAndOrientation(bodies[held], pos, orn, physicsClientId=cid)
                    for name, bid in bodies.items():
                        if name == held:
                            continue
                        for c in p.getClosestPoints(robot, bid, 0.0, physicsClientId=cid):
                            if c[8] < -REPLAY_TOLERANCE:
                                problems.append(f"step {i}: robot link {c[3]} in {name} ({c[8] * 1e6:.1f} um)")
                        if held:
                            for c in p.getClosestPoints(bodies[held], bid, 0.0, physicsClientId=cid):
                                if c[8] < -REPLAY_TOLERANCE:
                                    problems.append(f"step {i}: carried {held} in {name} ({c[8] * 1e6:.1f} um)")
            if held is None and step["kind"] == "pick":
                continue
    finally:
        p.disconnect(cid)
    return problems


def test_plan_document_replays_in_plain_pybullet(solved01):
    doc = json.loads(json.dumps(solved01.document()))
    assert _plain_pybullet_replay(doc) == []


def test_same_seed_same_plan(problem01):
    a = solve(_cfg("seed=5"), problem=problem01)
    b = solve(_cfg("seed=5"), problem=load(_cfg("seed=5")))
    assert [s.text for s in a.steps] == [s.text for s in b.steps]
    assert [s.trajectory for s in a.steps] == [s.trajectory for s in b.steps]


@pytest.mark.parametrize("mode", ["plan", "state", "relevant"])
def test_every_generalisation_solves(problem01, mode):
    r = solve(_cfg(f"generalisation={mode}"), problem=problem01)
    assert r.solved and len(r.steps) == 6


def test_relevant_generalisation_needs_fewer_solver_calls():
    cfg = compose(["domain=unpack", "resolution=0.06"])
    problem = load(cfg)
    rel = solve(compose(["domain=unpack", "resolution=0.06", "generalisation=relevant"]), problem=problem)
    st = solve(compose(["domain=unpack", "resolution=0.06", "generalisation=state"]), problem=problem)
    assert rel.solved and st.solved
    assert rel.stats.solver_calls < st.stats.solver_calls


def test_prefix_reuse_saves_motion_calls(problem01):
    # `state` tries many plans that share prefixes (the default learns so much that two plans suffice)
    on = solve(_cfg("strategy.reuse_prefixes=true", "generalisation=state"), problem=problem01)
    off = solve(_cfg("strategy.reuse_prefixes=false", "generalisation=state"), problem=problem01)
    assert on.solved and off.solved
    assert on.stats.motion_calls < off.stats.motion_calls


def test_time_limit_is_honoured():
    import time

    t0 = time.perf_counter()
    r = solve(compose(["domain=unpack", "resolution=0.04", "time_limit=0.05"]))
    assert not r.solved and "time limit" in r.reason
    assert time.perf_counter() - t0 < 20


# -- the command line ---------------------------------------------------------------------------


def test_cli_solve_replay_gif(tampkit_cli, tmp_path):
    plan = tmp_path / "plan.json"
    r = tampkit_cli("solve", "unpack", "resolution=0.1", "--json", str(plan))
    assert r.returncode == 0, r.stderr
    assert "plan (6 actions, " in r.stdout and "motion_calls" in r.stdout
    gif = tmp_path / "out.gif"
    r = tampkit_cli("replay", str(plan), "--gif", str(gif), "--size", "160x120")
    assert r.returncode == 0, r.stderr
    assert "replay collision-free" in r.stdout
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_cli_check(tampkit_cli):
    r = tampkit_cli("check", "unpack", "(pick-up green region1_0_0 pz)", "resolution=0.1")
    assert r.returncode == 1, r.stderr
    assert "infeasible" in r.stdout and "blue" in r.stdout and "red" in r.stdout
    r = tampkit_cli("check", "unpack", "(pick-up red region1_0_-1 pz)", "resolution=0.1", "--json")
    assert r.returncode == 0, r.stderr
    ans = json.loads(r.stdout)
    assert ans["feasible"] is True and ans["answers"][-1]["waypoints"] > 2
    assert (ans["location"], ans["region"], ans["held"]) == ("region1_0_-1", "region1", None)
    r = tampkit_cli("check", "unpack", "(pick-up red nowhere pz)", "resolution=0.1")
    assert r.returncode == 2 and "nowhere" in r.stderr


def test_cli_check_asks_a_place_after_its_pick_or_with_the_body_held(tampkit_cli):
    place = "(put-down red region2_0_0 pz)"
    r = tampkit_cli("check", "unpack", place, "resolution=0.1")
    assert r.returncode == 2 and "not applicable in the initial state" in r.stderr
    r = tampkit_cli("check", "unpack", "(pick-up red region1_0_-1 pz)", place, "resolution=0.1", "--json")
    assert r.returncode == 0, r.stderr
    ans = json.loads(r.stdout)
    assert ans["kind"] == "place" and ans["held"] == "red" and ans["after"] == ["(pick-up red region1_0_-1 pz)"]
    assert (ans["location"], ans["region"]) == ("region2_0_0", "region2")
    assert ans["feasible"] is True and ans["answers"][-1]["waypoints"] > 2
    r = tampkit_cli("check", "unpack", place, "--held", "red", "resolution=0.1")
    assert r.returncode == 0, r.stderr
    assert "after (pick-up red region1_0_-1 pz)" in r.stdout and "[place red +z at region2_0_0 (region2)] motion: feasible" in r.stdout
    # a step before the asked one that the refiner refuses: exit 1, and the asked step is not asked
    r = tampkit_cli("check", "unpack", "(pick-up green region1_0_0 pz)", "(put-down green region2_0_0 pz)",
                    "resolution=0.1")
    assert r.returncode == 1 and "a step before" in r.stdout and "was not asked" in r.stdout
    r = tampkit_cli("check", "unpack", place, "--held", "blue", "resolution=0.1")
    assert r.returncode in (1, 2) and "blue" in r.stdout + r.stderr
    r = tampkit_cli("check", "unpack", place, "--held", "grn", "resolution=0.1")
    assert r.returncode == 2 and "--held: no movable body 'grn'" in r.stderr


def _scene_variant(tmp_path, edit) -> Path:
    import yaml

    data = yaml.safe_load((DOMAINS / "unpack" / "scene.yaml").read_text())
    edit(data)
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("edit,key", [
    (lambda d: d["bodies"][2].update(size=[0.05, 0.05]), "bodies[2].size"),
    (lambda d: d["bindings"]["actions"]["pick-up"].update(body="box"), "bindings.actions.pick-up.body"),
    (lambda d: d["bindings"]["actions"].update(grab={"kind": "pick", "body": 0, "location": 1}),
     "bindings.actions.grab"),
    (lambda d: d["bindings"]["directions"].update(pz="up"), "bindings.directions.pz"),
    (lambda d: d["regions"][0].update(support="floor"), "regions[0].support"),
    (lambda d: d.update(colour="red"), "colour"),
    (lambda d: d["robot"].update(urdf="no_such_robot.urdf"), "robot.urdf"),
])
def test_bad_scene_names_the_key(tampkit_cli, tmp_path, edit, key):
    scene = _scene_variant(tmp_path, edit)
    r = tampkit_cli("solve", "unpack", "--scene", str(scene), "resolution=0.1")
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert key in r.stderr and "scene.yaml" in r.stderr and "Traceback" not in r.stderr


def test_yaml_syntax_error_names_the_line(tampkit_cli, tmp_path):
    scene = tmp_path / "scene.yaml"
    scene.write_text("robot:\n  urdf: iiwa_gripper\nbodies: [\n")
    r = tampkit_cli("solve", "unpack", "--scene", str(scene))
    assert r.returncode == 2 and "scene.yaml:" in r.stderr and "Traceback" not in r.stderr


def test_bad_plan_document(tampkit_cli, tmp_path):
    bad = tmp_path / "plan.json"
    bad.write_text('{"plan": [}')
    r = tampkit_cli("replay", str(bad))
    assert r.returncode == 2 and "plan.json" in r.stderr and "Traceback" not in r.stderr


def test_replay_options_and_documents_are_checked(tampkit_cli, tmp_path, solved01):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(solved01.document()))
    for args, key in ((["--gif", str(tmp_path / "a.gif"), "--fps", "abc"], "--fps"),
                      (["--gif", str(tmp_path / "a.gif"), "--fps", "0"], "--fps"),
                      (["--gif", str(tmp_path / "a.gif"), "--size", "10x"], "--size"),
                      (["--gif", str(tmp_path)], "--gif"),
                      (["--size", "64x48"], "--gif OUT.gif"),
                      (["--check"], "unknown option --check"),
                      (["seed=3"], "takes no settings")):
        r = tampkit_cli("replay", str(plan), *args)
        assert r.returncode == 2 and key in r.stderr and "Traceback" not in r.stderr, (args, r.stderr)
    doc = solved01.document()
    for edit, key in ((lambda d: d["scene"]["robot"].update(base_position=[0, 0]), "scene.robot.base_position"),
                      (lambda d: d["scene"]["bodies"][0].update(half_extents="abc"), "scene.bodies[0].half_extents"),
                      (lambda d: d["plan"][1]["grasp"].update(position=[0, 0, "z"]), "plan[1].grasp.position"),
                      (lambda d: d["plan"][0]["trajectory"].append([0, 1]), "plan[0].trajectory")):
        bad = json.loads(json.dumps(doc))
        edit(bad)
        plan.write_text(json.dumps(bad))
        r = tampkit_cli("replay", str(plan))
        assert r.returncode == 2 and key in r.stderr and "Traceback" not in r.stderr, (key, r.stderr)


def test_gui_without_display_is_exit_2(tampkit_cli, tmp_path, solved01):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(solved01.document()))
    r = tampkit_cli("replay", str(plan), "--gui", env={"DISPLAY": "", "WAYLAND_DISPLAY": ""})
    assert r.returncode == 2 and "display" in r.stderr and "Traceback" not in r.stderr
    assert "--gui needs a display" in r.stderr and "tampkit view" in r.stderr and "show_gui" not in r.stderr


@pytest.mark.parametrize("edit,key", [
    (lambda d: d["bindings"].update(body_facts=["(in {body} {location})"]), "bindings.body_facts[0]"),
    (lambda d: d["bindings"].update(location_facts=["(in {location.x} {region})"]), "bindings.location_facts[0]"),
    (lambda d: d["bindings"].update(objects={"green": ["green"]}), "bindings.objects.green"),
    (lambda d: d["bindings"].update(body_facts=["(at {body} {location}"]), "bindings.body_facts[0]"),
])
def test_bad_bindings_name_the_key(tampkit_cli, tmp_path, edit, key):
    scene = _scene_variant(tmp_path, edit)
    r = tampkit_cli("solve", "unpack", "--scene", str(scene), "resolution=0.1")
    assert r.returncode == 2 and key in r.stderr and "Traceback" not in r.stderr, r.stderr
