"""The input contract: bad input is exit status 2 with one message naming the file, line or key
(no traceback, found at load), and a replayed plan cannot pass with teleporting or runaway waypoints."""

from __future__ import annotations

import json
import shutil
import time

import pytest
from conftest import DOMAINS

from tampkit.errors import InputError, brief
from tampkit.pddl.declarations import MAX_NESTING
from tampkit.pddl.problem import load_problem
from tampkit.world.replay import MAX_WAYPOINT_STEP
from tampkit.world.scene import load_scene


@pytest.fixture
def pack(tmp_path):
    """A copy of the shipped unpack pack to mutate."""
    p = tmp_path / "pack"
    shutil.copytree(DOMAINS / "unpack", p)
    return p


def bad_input(r, *expected: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and len(r.stderr) < 1000, r.stderr
    for e in expected:
        assert e in r.stderr, r.stderr


def edit(path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new))


# --- 1. YAML aliases, bounded messages -----------------------------------------------------------

def test_a_billion_laughs_scene_is_refused_before_memory_is_spent(tampkit_cli, pack):
    bomb = "x_bomb:\n  a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n"
    prev = "a"
    for c in "bcdefghi":
        bomb += f"  {c}: &{c} [" + ", ".join([f"*{prev}"] * 9) + "]\n"
        prev = c
    scene = pack / "scene.yaml"
    scene.write_text(bomb + scene.read_text())
    assert scene.stat().st_size < 3000
    t0 = time.perf_counter()
    r = tampkit_cli("solve", str(pack), timeout=120)
    bad_input(r, "scene.yaml:", "YAML aliases expand", "billion laughs")
    assert time.perf_counter() - t0 < 60


def test_aliases_within_the_bound_still_load(tmp_path, pack):
    scene = pack / "scene.yaml"
    text = scene.read_text().replace("color: [0.35, 0.35, 0.38]", "color: &grey [0.35, 0.35, 0.38]")
    text = text.replace("color: [0.76, 0.6, 0.42]", "color: *grey")
    scene.write_text(text)
    assert load_scene(scene).body("table").color[:3] == (0.35, 0.35, 0.38)


def test_a_recursive_alias_is_bad_input(tmp_path, pack):
    scene = pack / "scene.yaml"
    edit(scene, "base_position: [0.0, 0.0, 0.6]", "base_position: &p [0.0, 0.0, *p]")
    with pytest.raises(InputError, match="recursive"):
        load_scene(scene)


def test_messages_quote_user_data_briefly(tampkit_cli, pack):
    edit(pack / "scene.yaml", "position: [0.0, 0.0, 0.3]", "position: [" + ", ".join(["1.5"] * 20000) + "]")
    r = tampkit_cli("solve", str(pack))
    bad_input(r, "scene.yaml: bodies[0].position: expected a list of 3 numbers", "...")
    # bounded work too: a value that stands for 9^12 elements is quoted at once
    v: list = ["lol"] * 9
    for _ in range(11):
        v = [v] * 9
    t0 = time.perf_counter()
    assert len(brief(v)) <= 80 and time.perf_counter() - t0 < 1


# --- 3. scene numbers, sizes, colours; big scenes ------------------------------------------------

@pytest.mark.parametrize("old,new,key", [
    ("base_position: [0.0, 0.0, 0.6]", "base_position: [.nan, 0.0, 0.6]", "robot.base_position: expected finite"),
    ("center: [0.5, 0.25], size: [0.2, 0.2]", "center: [0.5, 0.25], size: [.inf, 0.2]", "regions[0].size: expected finite"),
    ("{name: pedestal, size: [0.2, 0.2, 0.6]", "{name: pedestal, size: [.inf, .inf, .inf]", "bodies[0].size: expected finite"),
    ("{name: pedestal, size: [0.2, 0.2, 0.6]", "{name: pedestal, size: [0.2, 0.0, 0.6]", "bodies[0].size: expected positive"),
    ("position: [0.0, 0.0, 0.3]", "position: [0.0, -.inf, 0.3]", "bodies[0].position: expected finite"),
    ("color: [0.35, 0.35, 0.38]", "color: [35, 35, 38]", "bodies[0].color: expected numbers from 0 to 1"),
    ("color: [0.35, 0.35, 0.38]", "color: [0.3, 0.3, 0.3, -1]", "bodies[0].color: expected numbers from 0 to 1"),
    ("base_position: [0.0, 0.0, 0.6]", "base_position: [0.0, 0.0, 0.6]\n  base_orientation: [0, 0, 0, 0]",
     "robot.base_orientation: quaternion has zero length"),
    ("description: >", "description: [not, text]", "description: expected text"),
])
def test_scene_numbers_are_checked_at_load(pack, old, new, key):
    scene = pack / "scene.yaml"
    if old == "description: >":          # the whole folded block becomes a list
        text = scene.read_text()
        scene.write_text(new + "\n" + text[text.index("\nrobot:"):])
    else:
        edit(scene, old, new)
    with pytest.raises(InputError) as e:
        load_scene(pack / "scene.yaml")
    assert str(e.value).startswith(str(pack / "scene.yaml") + ": ") and key in str(e.value), str(e.value)


def test_an_infinite_body_is_blamed_on_the_scene_at_load(tampkit_cli, pack):
    edit(pack / "scene.yaml", "{name: pedestal, size: [0.2, 0.2, 0.6]", "{name: pedestal, size: [.inf, 0.2, 0.6]")
    t0 = time.perf_counter()
    r = tampkit_cli("solve", str(pack))
    bad_input(r, "scene.yaml: bodies[0].size: expected finite numbers")
    assert "plan document" not in r.stderr and time.perf_counter() - t0 < 30


def test_a_scene_of_many_static_boxes_loads_in_linear_time(pack):
    scene = pack / "scene.yaml"
    boxes = "\n".join(f"  - {{name: s{i}, size: [0.01, 0.01, 0.01], position: [{i * 0.02:.2f}, 3.0, 0.005]}}"
                      for i in range(20000))
    edit(scene, "\nregions:", "\n" + boxes + "\n\nregions:")
    t0 = time.perf_counter()
    loaded = load_scene(scene)
    assert len(loaded.bodies) == 20005
    assert time.perf_counter() - t0 < 30          # was quadratic: minutes for 100,000 boxes
    edit(scene, "{name: s19999,", "{name: s7,")
    with pytest.raises(InputError, match=r"bodies\[20004\]\.name: duplicate body name 's7'"):
        load_scene(scene)


# --- 2c. bindings ----------------------------------------------------------------------------------

def test_a_scene_that_binds_no_action_is_bad_input(tampkit_cli, pack):
    edit(pack / "scene.yaml", """  actions:
    pick-up: {kind: pick, body: b, location: l, direction: d}
    put-down: {kind: place, body: b, location: l, direction: d}""", "  actions: {}")
    r = tampkit_cli("solve", str(pack), "resolution=0.1")
    bad_input(r, "scene.yaml: bindings.actions: binds none of the domain's actions")


def test_an_unbound_action_that_moves_bodies_is_bad_input(tampkit_cli, pack):
    edit(pack / "scene.yaml", "    put-down: {kind: place, body: b, location: l, direction: d}\n", "")
    r = tampkit_cli("solve", str(pack), "resolution=0.1")
    bad_input(r, "scene.yaml: bindings.actions: action 'put-down' changes 'at'")


# --- 2a, 2b, 4. replay and plan documents -----------------------------------------------------

@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """A real solved plan document (unpack, resolution 0.1)."""
    from conftest import run_tampkit

    out = tmp_path_factory.mktemp("plan") / "plan.json"
    r = run_tampkit("solve", "unpack", "resolution=0.1", "--quiet", "--json", str(out),
                    cwd=out.parent)
    assert r.returncode == 0, r.stderr
    return json.loads(out.read_text())


def steps_of(doc: dict) -> list[float]:
    return [max(abs(a - b) for a, b in zip(p, q)) for s in doc["plan"] for p, q in
            zip(s.get("trajectory") or [], (s.get("trajectory") or [])[1:])]


def write(tmp_path, doc: dict, name: str = "doc.json"):
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def test_real_plans_step_well_inside_the_bound(solved):
    assert max(steps_of(solved)) <= MAX_WAYPOINT_STEP / 4      # 0.05 rad (interpolation) against 0.25


def test_a_jump_between_waypoints_is_bad_input_for_replay_and_view(tampkit_cli, tmp_path, solved):
    doc = json.loads(json.dumps(solved))
    q = doc["plan"][0]["trajectory"][3]
    q[0] += 2.5
    path = str(write(tmp_path, doc))
    for argv in (("replay", path), ("view", path, "--port", "0")):     # one check, shared
        r = tampkit_cli(*argv, timeout=120)
        assert r.returncode == 2 and "Traceback" not in r.stderr, (argv, r.stdout, r.stderr)
        assert ("doc.json: step 0 (pick-up red): waypoint 3: joint 0 (lbr_iiwa_joint_1) moves 2.5 rad from "
                "waypoint 2") in r.stderr, r.stderr


def test_a_runaway_waypoint_is_rejected_without_interpolating(tampkit_cli, tmp_path, solved):
    doc = json.loads(json.dumps(solved))
    doc["plan"][1]["trajectory"][3][2] = 1e300
    path = str(write(tmp_path, doc))
    for argv in (("replay", path), ("view", path, "--port", "0")):
        t0 = time.perf_counter()
        r = tampkit_cli(*argv, timeout=120)
        assert r.returncode == 2 and time.perf_counter() - t0 < 60, (argv, r.stdout, r.stderr)
        assert "step 1 (put-down red): waypoint 3: joint 2 (lbr_iiwa_joint_3) at 1e+300 rad is outside its limits" \
            in r.stderr, r.stderr


def test_motion_checker_waypoints_never_exceed_the_bound(tampkit_cli, tmp_path):
    out = tmp_path / "vertices.json"
    r = tampkit_cli("solve", "unpack", "resolution=0.1", "checkers.motion.interpolation=0", "--quiet",
                    "--json", str(out))
    assert r.returncode == 0, r.stderr
    assert max(steps_of(json.loads(out.read_text()))) <= MAX_WAYPOINT_STEP + 1e-9
    r = tampkit_cli("replay", str(out), "--quiet")
    assert r.returncode == 0, r.stdout
    r = tampkit_cli("solve", "unpack", "checkers.motion.interpolation=0.3")
    bad_input(r, "checkers.motion.interpolation: expected at most 0.25")


@pytest.mark.parametrize("mutate,expected", [
    (lambda d, t: d["scene"]["robot"].update(urdf=str(t / "notes.txt")), "scene.robot.urdf: "),
    (lambda d, t: d["scene"]["robot"].update(urdf=str(t / "picture.png")), "is not a URDF file"),
    (lambda d, t: d["scene"]["robot"].update(urdf=str(t / "other.xml")), "its XML root is <html>"),
    (lambda d, t: d["plan"][0].update(body={"name": "red"}), "plan[0].body"),
    (lambda d, t: d["scene"]["bodies"][0].update(movable="yes"), "scene.bodies[0].movable"),
    (lambda d, t: d["scene"]["bodies"][0].update(color=[35, 35, 38, 1]), "scene.bodies[0].color"),
    (lambda d, t: d["plan"][0]["grasp"].update(orientation=[0, 0, 0, 0]), "plan[0].grasp.orientation: quaternion"),
])
@pytest.mark.parametrize("command", ["replay", "view"])
def test_bad_plan_documents_are_bad_input(tampkit_cli, tmp_path, solved, mutate, expected, command):
    (tmp_path / "notes.txt").write_text("not a robot\n")
    (tmp_path / "picture.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(64))
    (tmp_path / "other.xml").write_text("<html><body/></html>\n")
    doc = json.loads(json.dumps(solved))
    mutate(doc, tmp_path)
    r = tampkit_cli(command, str(write(tmp_path, doc)), *(["--port", "0"] if command == "view" else []),
                    timeout=120)
    bad_input(r, "doc.json: ", expected)


# --- 5. PDDL ---------------------------------------------------------------------------------------

def test_a_problem_for_another_domain_is_bad_input(tampkit_cli, pack):
    edit(pack / "problem.pddl", "(:domain unpack)", "(:domain blocks)")
    r = tampkit_cli("solve", str(pack))
    bad_input(r, "problem.pddl:3:12: the problem is for domain 'blocks', but the domain file defines 'unpack'")


@pytest.mark.parametrize("file,old,new,expected", [
    ("problem.pddl", "pz - direction)", "pz - dir)", "problem.pddl:7:10: unknown type 'dir' for object pz"),
    ("domain.pddl", "(:types box location region direction)",
     "(:types box location region direction)\n  (:constants top - dirn)", "domain.pddl:7:21: unknown type 'dirn' for constant top"),
    ("domain.pddl", ":parameters (?b - box ?l - location ?d - direction)\n    :precondition (and",
     ":parameters (?b - bx ?l - location ?d - direction)\n    :precondition (and",
     "domain.pddl:13:23: unknown type 'bx' for parameter ?b of action pick-up"),
    ("problem.pddl", "region1 region2 - region", "region1 region2 - region handempty - region",
     "problem.pddl:6:30: 'handempty' is declared twice: as an object here and as a predicate at domain.pddl:11:6"),
    ("domain.pddl", "(:types box location region direction)",
     "(:types box location region direction)\n  (:constants pz - direction)",
     "problem.pddl:7:5: 'pz' is declared twice: as an object here and as a constant at domain.pddl:7:15"),
    ("domain.pddl", ":parameters (?b - box ?l - location ?d - direction)\n    :precondition (and",
     ":parameters (?b - box ?l - location ?b - direction)\n    :precondition (and",
     "domain.pddl:13:41: parameter '?b' of action pick-up is declared twice (first at 13:18)"),
])
def test_pddl_declarations_name_file_line_and_column(pack, file, old, new, expected):
    edit(pack / file, old, new)
    with pytest.raises(InputError) as e:
        load_problem(pack / "domain.pddl", pack / "problem.pddl")
    assert expected in str(e.value) and "environment flag" not in str(e.value), str(e.value)


def _nest(pack, depth: int) -> None:
    goal = "(exists (?l - location) (and (in ?l region2) (at green ?l)))"
    edit(pack / "problem.pddl", f"(:goal {goal})", "(:goal " + "(and " * depth + goal + ")" * depth + ")")


def test_deeply_nested_formulas_solve_up_to_the_documented_depth(tampkit_cli, pack):
    _nest(pack, MAX_NESTING - 8)         # define, goal, exists, and, in: 5 more levels
    r = tampkit_cli("solve", str(pack), "resolution=0.1", "--quiet")
    assert r.returncode == 0, r.stderr


def test_formulas_nested_beyond_the_depth_are_bad_input(tampkit_cli, pack):
    _nest(pack, 200)
    r = tampkit_cli("solve", str(pack), "resolution=0.1")
    bad_input(r, "problem.pddl:9:", f"parentheses nested more than {MAX_NESTING} deep")
    assert "recursion" not in r.stderr
