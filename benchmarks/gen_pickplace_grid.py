"""Generate a pick-and-place grid benchmark in PDDL, shaped like the TAMP Unpack task.

Two table regions are discretised into location objects ``region1_<i>_<j>`` and
``region2_<i>_<j>`` (a square grid of ``side1`` x ``side1`` and ``side2`` x ``side2``
locations; 11 and 15 per side, 121 + 225 = 346 locations, is what a 0.02 m step
gives for the Unpack scene).  ``boxes`` boxes start at distinct locations of
region1; the goal is every box somewhere in region2, so the optimal plan is
pick / place once per box (``2 * boxes`` actions) whatever the grid size, while
the number of ground actions and reachable states grows with it.

Two goal forms:

``exists``
    ``(exists (?l - location) (and (in ?l region2) (at b ?l)))`` for each box,
    over the same lean domain as ``domains/unpack`` (minus grasp directions).
    Our SMT planner takes such goals; pyperplan does not.
``strips``
    STRIPS only, so that pyperplan can solve it: put-down takes the region of the
    location as a parameter (pinned by the static ``(in ?l ?r)``) and adds
    ``(on-region ?b ?r)``; pick-up deletes it; the goal is
    ``(on-region b region2)`` for each box.

Usage::

    python benchmarks/gen_pickplace_grid.py OUT_DIR [--side1 11] [--side2 15]
        [--boxes 3] [--goal strips|exists]

writes ``OUT_DIR/domain.pddl`` and ``OUT_DIR/problem.pddl``;
``generate(out_dir, ...)`` does the same from Python and returns both paths.

pyperplan BFS on the STRIPS form, 3 boxes (measured on a 2-core machine with
23 GiB; grounding takes under 0.1 s, UP's PDDLReader about 1 s, search is all):

=================  ==========  =========  ========
side1 x side2      locations   BFS time   peak RSS
=================  ==========  =========  ========
2 x 2                     8       0.01 s
4 x 4                    32       0.4 s
5 x 5                    50       1.6 s    0.2 GB
7 x 7                    98      14 s      0.9 GB
9 x 9                   162      54 s      3.4 GB
11 x 11                 242     276 s     11 GB
11 x 15                 346     ~800 s    ~32 GB  (extrapolated, cubic; not run)
=================  ==========  =========  ========

Time and memory grow with the cube of the number of locations (all placements of
the three boxes are reached before depth 6 is searched).  With 2 boxes the full
346-location problem takes 0.8 s, with 1 box 0.01 s.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import List, Tuple

GOAL_FORMS = ("strips", "exists")


def locations(region: str, side: int) -> List[str]:
    """Location object names of a ``side`` x ``side`` region, row by row."""
    return [f"{region}_{i}_{j}" for i in range(side) for j in range(side)]


def start_cells(side: int, boxes: int) -> List[Tuple[int, int]]:
    """Distinct, evenly spread cells ``(i, j)`` of a ``side`` x ``side`` grid for the boxes."""
    n = side * side
    if boxes > n:
        raise ValueError(f"{boxes} boxes do not fit in a {side}x{side} region")
    # Cell k sits in the middle of the k-th of `boxes` equal runs of the row-major order.
    return [divmod((2 * k + 1) * n // (2 * boxes), side) for k in range(boxes)]


def domain_pddl(goal: str = "strips") -> str:
    """The domain text for goal form ``goal`` ("strips" or "exists")."""
    _check_goal(goal)
    if goal == "exists":
        return """\
; Pick-and-place on discretised regions (goal form: exists).  Same actions as
; domains/unpack without grasp directions; the goal quantifies over locations.
(define (domain pickplace-grid)
  (:requirements :strips :typing :existential-preconditions)
  (:types box location region)
  (:predicates
    (at ?b - box ?l - location)       ; the box stands at the location
    (in ?l - location ?r - region)    ; static: the location lies in the region
    (holding ?b - box)
    (handempty))
  (:action pick-up
    :parameters (?b - box ?l - location)
    :precondition (and (handempty) (at ?b ?l))
    :effect (and (holding ?b) (not (handempty)) (not (at ?b ?l))))
  (:action put-down
    :parameters (?b - box ?l - location)
    :precondition (holding ?b)
    :effect (and (at ?b ?l) (handempty) (not (holding ?b)))))
"""
    return """\
; Pick-and-place on discretised regions (goal form: strips).  put-down names the
; region of its location (pinned by the static in) and records (on-region ?b ?r),
; so the goal "every box in region2" needs no quantifier.
(define (domain pickplace-grid)
  (:requirements :strips :typing)
  (:types box location region)
  (:predicates
    (at ?b - box ?l - location)       ; the box stands at the location
    (in ?l - location ?r - region)    ; static: the location lies in the region
    (on-region ?b - box ?r - region)  ; the box stands somewhere in the region
    (holding ?b - box)
    (handempty))
  (:action pick-up
    :parameters (?b - box ?l - location ?r - region)
    :precondition (and (handempty) (at ?b ?l) (in ?l ?r))
    :effect (and (holding ?b) (not (handempty))
                 (not (at ?b ?l)) (not (on-region ?b ?r))))
  (:action put-down
    :parameters (?b - box ?l - location ?r - region)
    :precondition (and (holding ?b) (in ?l ?r))
    :effect (and (at ?b ?l) (on-region ?b ?r) (handempty) (not (holding ?b)))))
"""


def problem_pddl(side1: int = 11, side2: int = 15, boxes: int = 3, goal: str = "strips") -> str:
    """The problem text: ``boxes`` boxes in region1, all wanted in region2."""
    _check_goal(goal)
    if side1 < 1 or side2 < 1 or boxes < 1:
        raise ValueError("side1, side2 and boxes must be positive")
    locs1, locs2 = locations("region1", side1), locations("region2", side2)
    names = [f"box{k + 1}" for k in range(boxes)]
    starts = [f"region1_{i}_{j}" for i, j in start_cells(side1, boxes)]

    def wrap(items: List[str], per_line: int, indent: str) -> str:
        return f"\n{indent}".join(" ".join(items[k:k + per_line]) for k in range(0, len(items), per_line))

    init = ["(handempty)"]
    init += [f"(at {b} {l})" for b, l in zip(names, starts)]
    if goal == "strips":
        init += [f"(on-region {b} region1)" for b in names]
    init += [f"(in {l} region1)" for l in locs1] + [f"(in {l} region2)" for l in locs2]
    if goal == "strips":
        goals = [f"(on-region {b} region2)" for b in names]
    else:
        goals = [f"(exists (?l - location) (and (in ?l region2) (at {b} ?l)))" for b in names]
    return f"""\
; {boxes} boxes from region1 ({side1}x{side1} locations) to anywhere in region2
; ({side2}x{side2} locations); {len(locs1) + len(locs2)} locations in all, goal form: {goal}.
(define (problem pickplace-grid-{side1}x{side2}-b{boxes}-{goal})
  (:domain pickplace-grid)
  (:objects {" ".join(names)} - box
            region1 region2 - region
            {wrap(locs1, 8, "            ")} - location
            {wrap(locs2, 8, "            ")} - location)
  (:init {wrap(init, 4, "         ")})
  (:goal (and {wrap(goals, 1, "              ")})))
"""


def generate(out_dir, side1: int = 11, side2: int = 15, boxes: int = 3,
             goal: str = "strips") -> Tuple[Path, Path]:
    """Write ``domain.pddl`` and ``problem.pddl`` into ``out_dir``; return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    domain_file, problem_file = out / "domain.pddl", out / "problem.pddl"
    domain_file.write_text(domain_pddl(goal))
    problem_file.write_text(problem_pddl(side1, side2, boxes, goal))
    return domain_file, problem_file


def _check_goal(goal: str) -> None:
    if goal not in GOAL_FORMS:
        raise ValueError(f"goal must be one of {GOAL_FORMS}, not {goal!r}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out_dir", help="folder to write domain.pddl and problem.pddl into")
    parser.add_argument("--side1", type=int, default=11, help="locations per side of region1 (default 11)")
    parser.add_argument("--side2", type=int, default=15, help="locations per side of region2 (default 15)")
    parser.add_argument("--boxes", type=int, default=3, help="number of boxes, all starting in region1 (default 3)")
    parser.add_argument("--goal", choices=GOAL_FORMS, default="strips",
                        help="goal form: STRIPS-only (pyperplan can solve it) or existential")
    args = parser.parse_args(argv)
    d, p = generate(args.out_dir, args.side1, args.side2, args.boxes, args.goal)
    print(d)
    print(p)


if __name__ == "__main__":
    main()
