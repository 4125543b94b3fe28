"""Start states, scene values and PDDL features refused before any planning (issue 19), on the real loader."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from conftest import DOMAINS
from tampkit.errors import InputError, UnsupportedFeature
from tampkit.pddl.reader import read_problem
from tampkit.tamp.problem import build_problem
from tampkit.world.locations import Location, LocationsSpec
from tampkit.world.scene import discretise, load_scene

UNPACK = DOMAINS / "unpack"
HOME = "[0.0, 0.03, 0.0, -1.78, 0.0, 1.33, 0.0]"


def _pack(tmp_path: Path, edit) -> Path:
    scene = tmp_path / "scene.yaml"
    scene.write_text(edit((UNPACK / "scene.yaml").read_text()))
    return scene


def _load(scene: Path):
    return build_problem("unpack", str(UNPACK / "domain.pddl"), str(UNPACK / "problem.pddl"), str(scene), 0.1)


def _with_body(text: str, body: str) -> str:
    return text.replace("\nregions:", f"  - {body}\n\nregions:", 1)


def _robot(text: str, line: str) -> str:
    return text.replace("  base_position: [0.0, 0.0, 0.6]  # on top of the pedestal",
                        f"  base_position: [0.0, 0.0, 0.6]\n  {line}", 1)


# -- the robot's start -----------------------------------------------------------------------------


@pytest.mark.parametrize("edit,message", [
    (lambda t: t.replace("base_position: [0.0, 0.0, 0.6]", "base_position: [0.5, 0.0, 0.5]"),
     "robot link lbr_iiwa_link_0 penetrates bodies[1] (table) by"),
    (lambda t: _robot(t, f"initial_configuration: {HOME.replace('-1.78', '-2.5')}"),
     "robot.initial_configuration: joint 3 (lbr_iiwa_joint_4) at -2.5 rad is outside its limits"),
    (lambda t: _with_body(t, "{name: bar, size: [0.02, 0.6, 0.02], position: [0.27, 0.0, 1.3]}"),
     "robot link lbr_iiwa_link_5 penetrates bodies[5] (bar) by"),
    (lambda t: _with_body(t, "{name: intruder, size: [0.05, 0.05, 0.05], position: [0.0, 0.0, 0.65], movable: true}"),
     "robot link lbr_iiwa_link_0 penetrates bodies[5] (intruder) by"),
], ids=["base in the table", "outside the joint limits", "a bar through the arm", "a box in the base"])
def test_an_impossible_robot_start_is_bad_input_naming_the_body(tmp_path, edit, message):
    scene = _pack(tmp_path, edit)
    with pytest.raises(InputError, match="initial|penetrates") as err:
        _load(scene)
    assert str(scene) in str(err.value) and message in str(err.value), str(err.value)


def test_the_shipped_starts_pass(tmp_path):
    for name in ("unpack", "clutter", "regrasp", "pack", "stack"):
        scene = load_scene(DOMAINS / name / "scene.yaml")
        from tampkit.tamp.start_state import check_robot_start

        check_robot_start(scene)


def test_an_impossible_start_is_exit_2_from_the_command_line(tampkit_cli, tmp_path):
    pack = tmp_path / "pack"
    pack.mkdir()
    for f in ("domain.pddl", "problem.pddl"):
        (pack / f).write_text((UNPACK / f).read_text())
    _pack(pack, lambda t: t.replace("base_position: [0.0, 0.0, 0.6]", "base_position: [0.5, 0.0, 0.5]"))
    r = tampkit_cli("solve", str(pack), "resolution=0.1")
    assert r.returncode == 2 and "bodies[1] (table)" in r.stderr and "Traceback" not in r.stderr, r.stderr


# -- the 0.05 mm overlap ---------------------------------------------------------------------------


def test_an_overlap_the_motion_checker_would_see_is_refused_at_loading(tmp_path):
    # blue 0.05 mm into green: deeper than the checker's contact tolerance, so every motion query
    # would fail; the loader, stricter than the checker, refuses it with the depth in micrometres
    scene = _pack(tmp_path, lambda t: t.replace("position: [0.465, 0.25, 0.675]", "position: [0.47005, 0.25, 0.675]"))
    with pytest.raises(InputError, match=r"bodies\[3\] \(blue\) intersects bodies\[2\] \(green\) by 50 um"):
        _load(scene)
    # 4 um is contact for every part (the loader refuses more than 5 um)
    scene = _pack(tmp_path, lambda t: t.replace("position: [0.465, 0.25, 0.675]", "position: [0.465004, 0.25, 0.675]"))
    _load(scene)


# -- duplicate keys --------------------------------------------------------------------------------


def test_a_key_given_twice_is_bad_input_naming_key_and_line(tmp_path):
    scene = _pack(tmp_path, lambda t: _robot(t, "base_position: [0.0, 0.0, 0.7]"))
    with pytest.raises(InputError) as err:
        load_scene(scene)
    assert f"{scene}:10:3: duplicate key 'base_position' (first given at line 9" in str(err.value), str(err.value)
    # inside a flow mapping too
    scene = _pack(tmp_path, lambda t: t.replace("{name: green, size:", "{name: green, movable: false, size:"))
    with pytest.raises(InputError, match=r":14:\d+: duplicate key 'movable'"):
        load_scene(scene)


def test_merge_keys_and_aliases_are_not_duplicates(tmp_path):
    blue = "  - {name: blue, size: [0.05, 0.05, 0.15], position: [0.465, 0.25, 0.675], movable: true, color: [0.15, 0.35, 0.9]}"
    red = "  - {name: red, size: [0.05, 0.05, 0.20], position: [0.49, 0.195, 0.70], movable: true, color: [0.9, 0.15, 0.15]}"
    scene = _pack(tmp_path, lambda t: t.replace(blue, blue.replace("- {", "- &tall {")).replace(
        red, red.replace("- {name: red,", "- {<<: *tall, name: red,").replace(" movable: true,", "")))
    assert load_scene(scene).body("red").movable


# -- placement generators --------------------------------------------------------------------------


@pytest.mark.parametrize("position,yaw,what", [((math.nan, 0.0, 0.6), None, "at position"),
                                               ((0.4, math.inf, 0.6), None, "at position"),
                                               ((0.4, 0.0, 0.6), math.nan, "with yaw")])
def test_a_generator_that_returns_non_finite_locations_is_named(position, yaw, what):
    scene = load_scene(UNPACK / "scene.yaml")

    def broken(ctx):
        return [Location(f"{ctx.region.name}_bad", ctx.region.name, (0,), position, yaw)]

    with pytest.raises(InputError) as err:
        discretise(scene, 0.1, LocationsSpec("broken", broken))
    assert err.value.source == "locations.broken" and "placement generator 'broken'" in str(err.value)
    assert what in str(err.value)


def test_a_generator_that_returns_something_else_is_named():
    scene = load_scene(UNPACK / "scene.yaml")
    with pytest.raises(InputError, match="placement generator 'odd' returned .* not a tampkit.world.locations.Location"):
        discretise(scene, 0.1, LocationsSpec("odd", lambda ctx: [(0.4, 0.0, 0.6)]))


# -- PDDL features unified-planning cannot read ------------------------------------------------------


DOMAIN = """(define (domain d)
  (:requirements :strips{req})
  (:predicates (p ?x) (q ?x))
  {derived}
  (:action a :parameters (?x) :precondition {pre} :effect (not (p ?x))))
"""
PROBLEM = "(define (problem pr) (:domain d) (:objects o) (:init (p o))\n  (:goal {goal}))\n"


@pytest.mark.parametrize("req,derived,pre,goal,feature,where", [
    ("", "(:derived (q ?x) (p ?x))", "(q ?x)", "(not (p o))", "derived predicates (:derived)", ("domain", 4, 3)),
    (" :derived-predicates", "", "(p ?x)", "(not (p o))", "derived predicates (:derived-predicates)", ("domain", 2, 26)),
    (" :preferences", "", "(and (p ?x) (preference pa (q ?x)))", "(not (p o))", "preferences", ("domain", 5, 57)),
    ("", "", "(p ?x)", "(and (not (p o)) (preference g (q o)))", "preferences", ("problem", 2, 27)),
])
def test_unreadable_features_are_refused_as_unsupported_naming_them(tmp_path, req, derived, pre, goal, feature, where):
    d, p = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    d.write_text(DOMAIN.format(req=req, derived=derived, pre=pre))
    p.write_text(PROBLEM.format(goal=goal))
    with pytest.raises(UnsupportedFeature) as err:
        read_problem(d, p)
    text = str(err.value)
    assert f"unsupported PDDL feature: {feature}" in text and "syntax error" not in text, text
    f = d if where[0] == "domain" else p
    assert text.startswith(f"{f}:{where[1]}:{where[2]}: "), text


# -- a step that only static bodies block ------------------------------------------------------------


def test_a_goal_that_only_static_bodies_rule_out_stops_at_once_naming_the_step(tmp_path):
    """A fixed lid over green: no top grasp, whatever moves. Said early, and the search stops (it ran
    to the maximum horizon 100 before, with no cause named)."""
    from tampkit import config
    from tampkit.plugins.manager import registry
    from tampkit import from_config as _solve

    pack = tmp_path / "blocked"
    pack.mkdir()
    for f in ("domain.pddl", "problem.pddl"):
        (pack / f).write_text((UNPACK / f).read_text())
    _pack(pack, lambda t: _with_body(t, "{name: lid, size: [0.04, 0.04, 0.01], position: [0.52, 0.25, 0.74]}"))
    cfg = config.compose([f"domain={pack}", "resolution=0.1", "time_limit=120"], registry())
    r = _solve.solve(cfg, registry())
    assert not r.solved
    assert r.reason.startswith("the scene rules the goal out") and "(pick-up green region1_0_0 pz)" in r.reason, r.reason
    assert "lid" in r.reason and r.stats.plans_tried <= 3 and r.stats.horizon < 10
    assert any("fails whatever the movable bodies do" in n for n in r.notes)


# -- a new user's friction ---------------------------------------------------------------------------


def test_a_pack_whose_scene_has_another_name_is_refused_naming_it(tmp_path):
    from tampkit.domain_pack import expand_domain_overrides, pack_files

    pack = tmp_path / "renamed"
    pack.mkdir()
    for f in ("domain.pddl", "problem.pddl"):
        (pack / f).write_text((UNPACK / f).read_text())
    (pack / "my_scene.yaml").write_text((UNPACK / "scene.yaml").read_text())
    (pack / "notes.yaml").write_text("todo: [rename things]\n")            # not a scene: not named
    with pytest.raises(InputError) as err:
        pack_files(str(pack))
    assert "no scene.yaml, but my_scene.yaml looks like a scene" in str(err.value) and "notes.yaml" not in str(err.value)
    # named, it is used; a symbolic pack (no YAML that looks like a scene) still loads
    assert pack_files(str(pack), scene=str(pack / "my_scene.yaml")).scene == str((pack / "my_scene.yaml").resolve())
    assert any(o.startswith("domain.scene='") and "my_scene.yaml" in o for o in expand_domain_overrides(
        [f"domain={pack}", f"domain.scene={pack / 'my_scene.yaml'}"]))
    (pack / "my_scene.yaml").unlink()
    assert pack_files(str(pack)).scene is None


def test_a_registered_name_is_the_registered_domain_even_beside_a_folder_of_that_name(tmp_path, monkeypatch, capsys):
    from tampkit.domain_pack import expand_domain_overrides

    (tmp_path / "unpack").mkdir()
    monkeypatch.chdir(tmp_path)
    assert expand_domain_overrides(["domain=unpack"], {"unpack"}) == ["domain=unpack"]
    assert "'unpack' is the registered domain; the folder ./unpack here is not used" in capsys.readouterr().err
    # with a slash it is the folder (an empty one here: refused as a pack without domain.pddl)
    with pytest.raises(InputError, match="domain.pddl"):
        expand_domain_overrides(["domain=./unpack"], {"unpack"})


def test_solve_quiet_without_json_prints_its_outcome(tampkit_cli):
    r = tampkit_cli("solve", "blocksworld", "p01", "--quiet")
    assert r.returncode == 0 and r.stdout.startswith("solved blocksworld") and len(r.stdout.splitlines()) == 1, r.stdout


def test_a_generator_that_fails_or_returns_no_list_is_named():
    scene = load_scene(UNPACK / "scene.yaml")
    with pytest.raises(InputError, match="placement generator 'none' failed on region 'region1': TypeError"):
        discretise(scene, 0.1, LocationsSpec("none", lambda ctx: None))
    with pytest.raises(InputError, match="placement generator 'boom' failed on region 'region1': ZeroDivisionError"):
        discretise(scene, 0.1, LocationsSpec("boom", lambda ctx: 1 / 0))
