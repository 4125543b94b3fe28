"""The final check holds every plan to physics whatever made it (issue 19): a checker that says yes to
everything, doctored plan documents, and the tolerances' order."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys

import pytest

from conftest import DATA
from tampkit import config
from tampkit.motion.grasps import grasp_candidates
from tampkit.plugins.manager import registry
from tampkit import from_config as _solve
from tampkit.world.pose import Pose, quat_from_euler
from tampkit.world.replay import _Rebuilt, check_plan_document, grasp_fault
from tampkit.world import tolerances

YES = DATA / "yes_plugin"


@pytest.fixture(scope="module")
def solved():
    cfg = config.compose(["domain=unpack", "resolution=0.1"], registry())
    r = _solve.solve(cfg, registry())
    assert r.solved, r.reason
    return r


@pytest.fixture
def doc(solved):
    return json.loads(json.dumps(solved.document()))


def _ee(doc, q) -> Pose:
    w = _Rebuilt(doc)
    try:
        w.set_q(q)
        return w.ee_pose()
    finally:
        w.close()


# -- a checker that says yes to everything ------------------------------------------------------------


_YES_MODES = """
import json, sys
from tampkit import config
from tampkit.plugins.manager import registry
from tampkit import from_config as solve
out = {}
for mode in ("cheat", "given", "none"):
    cfg = config.compose(["domain=unpack", "resolution=0.1", "feasibility=yes", f"checkers.yes.mode={mode}",
                          "strategy.max_horizon=2", "time_limit=60"], registry())
    r = solve.solve(cfg, registry())
    out[mode] = {"solved": r.solved, "steps": len(r.steps), "notes": r.notes[:3]}
print(json.dumps(out))
"""


def test_a_yes_to_everything_checker_never_gets_a_plan(tmp_path):
    """Its three ways of lying: a grasp made up to reach the box from afar, a real kind of grasp with
    the hand left at home, no grasp at all. (A process of its own: the plugin's entry point is found
    at start-up, as a user's would be.)"""
    r = subprocess.run([sys.executable, "-c", _YES_MODES], capture_output=True, text=True, timeout=300,
                       cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(YES)})
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    for mode, why in (("cheat", "cannot make this grasp"), ("given", "does not reach"), ("none", "needs its grasp")):
        assert not out[mode]["solved"] and out[mode]["steps"] == 0, out[mode]
        assert any("dense replay rejected a plan" in n and why in n for n in out[mode]["notes"]), out[mode]


def test_a_yes_to_everything_plugin_gets_no_exit_0(tampkit_cli, tmp_path):
    """As a user installs it: an entry point on PYTHONPATH; the robot never moves, so no plan is solved."""
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", "unpack", "feasibility=yes", "checkers.yes.mode=cheat", "resolution=0.1",
                    "strategy.max_horizon=2", "--json", str(out), env={"PYTHONPATH": str(YES)})
    assert r.returncode == 1, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and json.loads(out.read_text())["solved"] is False


# -- the shipped plan passes, doctored ones do not ----------------------------------------------------


def test_the_real_plan_passes_and_says_where_each_step_goes(solved, doc):
    assert check_plan_document(doc) == []
    assert all(s["target"] is not None for s in doc["plan"] if s["kind"] in ("pick", "place"))
    # the motion checker and the replay agree at the contact scale: no plan of this solve was
    # refused by the replay for a penetration the checker counted as contact
    assert not [n for n in solved.notes if "dense replay rejected" in n]


def test_a_pick_that_ends_half_a_metre_from_the_box(doc):
    first = doc["plan"][0]
    first["trajectory"] = first["trajectory"][:1]       # the hand never leaves home
    problems = check_plan_document(doc)
    assert any("the hand does not reach red" in p and " mm, " in p for p in problems), problems


def test_a_grasp_made_up_to_reach_the_box_from_afar(doc):
    """The hand stays home; the "grasp" is whatever puts the box where it stands."""
    first = doc["plan"][0]
    q0 = first["trajectory"][0]
    first["trajectory"] = [q0]
    red = next(b for b in doc["scene"]["bodies"] if b["name"] == "red")
    fake = _ee(doc, q0).inverse() * Pose(tuple(red["position"]), tuple(red["orientation"]))
    first["grasp"] = fake.to_json()
    for step in doc["plan"][1:]:
        step["trajectory"][0] = list(q0) if step is doc["plan"][1] else step["trajectory"][0]
    problems = check_plan_document(doc)
    assert any(p.startswith("step 0 (pick-up red): the gripper cannot make this grasp") for p in problems), problems
    assert not any("does not reach" in p for p in problems)     # by construction it "reaches"


def test_a_grasp_from_the_wrong_direction(doc):
    doc["plan"][0]["direction"] = "+x"
    problems = check_plan_document(doc)
    assert any("cannot make this grasp (a grasp from +x" in p for p in problems), problems


def test_a_body_that_jumps_in_the_hand(doc):
    place = doc["plan"][1]
    place["grasp"]["position"][0] += 0.05               # carried 5 cm off where it was picked
    problems = check_plan_document(doc)
    assert any("in another grasp than the one it was picked with" in p for p in problems), problems
    assert any("red is not in the hand at the start (50 mm" in p for p in problems), problems


def test_a_body_carried_that_nobody_picked(doc):
    doc["plan"][1]["attached"] = "blue"
    problems = check_plan_document(doc)
    assert any("carries blue but the hand holds red" in p for p in problems), problems


def test_a_place_that_carries_nothing(doc):
    doc["plan"][1]["attached"] = None
    problems = check_plan_document(doc)
    assert any("a place must carry the body the hand holds" in p for p in problems), problems


def test_a_discontinuity_between_steps(doc):
    doc["plan"][2]["trajectory"][0][1] += 0.1
    problems = check_plan_document(doc)
    assert any("step 2 (pick-up blue): starts 0.1 rad away from where the previous step ended" in p
               for p in problems), problems


def test_a_release_away_from_the_target(doc):
    doc["plan"][1]["target"]["position"][1] += 0.1      # the task plan put red one location over
    problems = check_plan_document(doc)
    assert any("step 1 (put-down red): releases red 100 mm and " in p and "away from the step's target" in p
               for p in problems), problems


def test_a_pick_from_where_the_body_is_not(doc):
    doc["plan"][0]["target"]["position"][0] += 0.02
    problems = check_plan_document(doc)
    assert any("red is not where the step picks it from (20 mm" in p for p in problems), problems


def test_a_pick_under_a_load(doc):
    red = next(b for b in doc["scene"]["bodies"] if b["name"] == "red")
    top = red["position"][2] + red["half_extents"][2]
    doc["scene"]["bodies"].append({"name": "lid", "shape": "box", "half_extents": [0.01, 0.01, 0.01],
                                   "position": [red["position"][0], red["position"][1], top + 0.01],
                                   "orientation": [0, 0, 0, 1], "movable": True})
    problems = check_plan_document(doc)
    assert any("picks red while lid stand(s) on it" in p for p in problems), problems


def test_a_checker_step_that_breaks_the_document_is_a_rejected_plan_not_bad_input(doc):
    doc["plan"][1]["trajectory"][3][0] = float("nan")
    problems = check_plan_document(doc)
    assert problems and problems[0].startswith("plan[1].trajectory[3]"), problems


# -- which grasps the gripper can make ------------------------------------------------------------------


@pytest.mark.parametrize("direction", ["+x", "-x", "+y", "-y", "+z"])
def test_every_grasp_the_motion_checker_makes_is_a_known_kind(direction):
    he = (0.025, 0.04, 0.1)
    for depth, offset in ((0.025, 0.0), (0.01, 0.005), (0.2, 0.0)):
        for cand in grasp_candidates(he, direction, depth=depth, offset=offset):
            assert grasp_fault(cand.grasp.body_in_hand, direction, he) is None, cand.name
            assert grasp_fault(cand.grasp.body_in_hand, None, he) is None, cand.name


def test_grasps_the_gripper_cannot_make():
    he = (0.025, 0.025, 0.05)
    top = grasp_candidates(he, "+z")[0].grasp.body_in_hand
    # the hand standing off the face: the fingertips never reach it
    short = grasp_candidates(he, "+z", depth=0.01, offset=0.03)[0].grasp.body_in_hand
    assert "fingertips stop 20 mm short of the +z face" in grasp_fault(short, "+z", he)
    # fingers turned 45 degrees about the approach axis
    turned = (Pose((0.0, 0.0, 0.0), quat_from_euler(0.0, 0.0, math.pi / 4)) * top.inverse()).inverse()
    assert "finger axis" in grasp_fault(turned, "+z", he)
    # a side grasp whose fingers close vertically (the hand rolled 90 degrees)
    side = grasp_candidates(he, "+x")[0].grasp.body_in_hand
    rolled = (side.inverse() * Pose((0.0, 0.0, 0.0), quat_from_euler(0.0, 0.0, math.pi / 2))).inverse()
    assert "finger axis" in grasp_fault(rolled, "+x", he)
    # off the centre line, and a top grasp used as a side grasp
    off = Pose((top.position[0] + 0.01, top.position[1], top.position[2]), top.orientation)
    assert "off the box's centre line" in grasp_fault(off, "+z", he)
    assert "approach axis" in grasp_fault(top, "+y", he)
    assert "no grasp direction '-z'" in grasp_fault(top, "-z", he)


# -- tolerances --------------------------------------------------------------------------------------


def test_the_tolerances_are_ordered():
    from tampkit.feasibility.motion import DEFAULTS
    from tampkit.motion import ik
    from tampkit.tamp.start_state import START_DEPTH
    from tampkit.world.world import DEFAULT_TOLERANCE

    # loader stricter than the motion checker, the checker stricter than the final check
    assert START_DEPTH == tolerances.START_DEPTH < tolerances.CONTACT_TOLERANCE < tolerances.REPLAY_TOLERANCE
    assert DEFAULTS["collision_tolerance"] == DEFAULT_TOLERANCE == tolerances.CONTACT_TOLERANCE
    assert check_plan_document.__defaults__[0] == tolerances.REPLAY_TOLERANCE
    # what IK reaches is well inside what the final check asks of a hand at a body
    assert ik.POSITION_TOLERANCE < tolerances.HOLD_POSITION and ik.ORIENTATION_TOLERANCE < tolerances.HOLD_ANGLE


@pytest.mark.parametrize("metres,text", [(1e-5, "10 um"), (1.12e-5, "11.2 um"), (0.0034, "3.4 mm"),
                                         (0.4652, "465 mm"), (1.5, "1.5 m")])
def test_lengths_in_messages_show_their_digits(metres, text):
    assert tolerances.length(metres) == text


def test_a_penetration_at_the_contact_scale_shows_its_size(doc):
    # green carried 0.14 mm lower in the hand: put down tens of micrometres into the table (below the
    # release clearance); the replay names the depth in a unit that shows it, not "0.0 mm"
    last = doc["plan"][-1]
    assert last["body"] == "green" and last["direction"] == "+z"
    last["grasp"]["position"][2] += 1e-4 + 4e-5         # the tool's z axis points down
    problems = check_plan_document(doc)
    assert any(re.search(r"released green ends inside table \(\d+(\.\d+)? um\)", p) for p in problems), problems
    assert not any("0.0 mm" in p for p in problems)
