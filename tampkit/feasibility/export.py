"""A dataset scene as a domain pack, so that it can be checked, solved and replayed with the usual commands.

`tampkit dataset show DIR INDEX --pack OUT` writes OUT/domain.pddl (pick-up and put-down of boxes
at locations, grasped from one of five directions), OUT/problem.pddl (the scene's boxes; goal: the
target in hand, from any direction), OUT/scene.yaml (the scene; its region `spot` has one location,
spot_0_0, under the target) and OUT/README.md with the commands that reproduce the labels:

    tampkit check OUT "(pick-up target spot_0_0 pz)" seed=S     # S: the scene's seed in the dataset
"""

from __future__ import annotations

from pathlib import Path

from tampkit.feasibility.labels import FAILURE_TEXT, FAILURES
from tampkit.feasibility.sampler import DIRECTION_OBJECTS
from tampkit.io import write_atomic
from tampkit.world.scene import DIRECTIONS, Scene, scene_yaml

DOMAIN = """; Picking a box in one of five grasp directions: the domain of exported dataset scenes.
(define (domain pick-five)
  (:requirements :strips :typing :existential-preconditions)
  (:types box location region direction)
  (:predicates
    (at ?b - box ?l - location)
    (in ?l - location ?r - region)
    (holding ?b - box ?d - direction)
    (handempty))
  (:action pick-up
    :parameters (?b - box ?l - location ?d - direction)
    :precondition (and (handempty) (at ?b ?l))
    :effect (and (holding ?b ?d) (not (handempty)) (not (at ?b ?l))))
  (:action put-down
    :parameters (?b - box ?l - location ?d - direction)
    :precondition (holding ?b ?d)
    :effect (and (at ?b ?l) (handempty) (not (holding ?b ?d)))))
"""


def problem_text(scene: Scene) -> str:
    """The problem: every movable body a box, the goal the target in hand."""
    boxes = " ".join(b.name for b in scene.movable)
    dirs = " ".join(DIRECTION_OBJECTS)
    return (f"; Exported dataset scene: pick the target up, from any of the five directions.\n"
            f"(define (problem pick-target)\n  (:domain pick-five)\n"
            f"  (:objects {boxes} - box spot - region {dirs} - direction)\n"
            f"  (:init (handempty))\n"
            f"  (:goal (exists (?d - direction) (holding target ?d))))\n")


def export_pack(scene: Scene, folder: str | Path, *, seed: int, index: int, source: str,
                feasible=None, failure=None) -> Path:
    """Write scene as a domain pack in folder (see the module docstring); returns the folder."""
    out = Path(folder)
    write_atomic(out / "domain.pddl", DOMAIN)
    write_atomic(out / "problem.pddl", problem_text(scene))
    write_atomic(out / "scene.yaml", scene_yaml(scene))
    lines = [f"# Scene {index} of the dataset {source}", "",
             f"The motion checker labelled it with run seed {seed}. These commands reproduce each label:", "",
             "| direction | label | why | command |", "|---|---|---|---|"]
    by_direction = {d: o for o, d in DIRECTION_OBJECTS.items()}
    for k, d in enumerate(DIRECTIONS):
        label = "" if feasible is None else ("feasible" if feasible[k] else "infeasible")
        why = "" if failure is None or feasible is None or feasible[k] else FAILURE_TEXT[FAILURES[int(failure[k])]]
        lines.append(f"| {d} | {label} | {why} | `tampkit check {out} \"(pick-up target spot_0_0 "
                     f"{by_direction[d]})\" seed={seed}` |")
    lines += ["", f"`tampkit solve {out} seed={seed} --json plan.json` picks the target in some feasible "
              "direction (1 action), or finds none; `tampkit replay plan.json --gif pick.gif` shows it."]
    write_atomic(out / "README.md", "\n".join(lines) + "\n")
    return out
