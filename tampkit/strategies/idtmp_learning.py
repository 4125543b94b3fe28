"""IDTMP's learning policy: what an infeasible step teaches the task planner (docs/learning.md).

A lesson is a (ground action, premise) pair: "never take this action at a step where every
literal of the premise holds" (SmtPlanner.forbid). The premise speaks of symbolic atoms only; "a
body where it is" means the true atoms that mention the body's PDDL object. How general a lesson
is decides how many plans the search tries, and whether it is sound decides whether a feasible
plan can be pruned: this is the soundness-critical part of the strategy, unit-tested on small real
scenes in tests/test_learning_policy.py.

The refiner's typed failure (FeasibilityResult.failure: stage, blocking sets, collisions) chooses
the lesson; a failure that says nothing (a third-party refiner's, a screen's) falls back to the
failed action under "the target and the culprits where they are".
"""

from __future__ import annotations

import math
from itertools import combinations

from tampkit.core.failure import Stage
from tampkit.core.feasibility import FeasibilityQuery, FeasibilityResult
from tampkit.core.geometry import Box, footprints_meet, penetration
from tampkit.core.state import WorldState
from tampkit.pddl.grounding import GroundAction
from tampkit.strategies.settings import Generalisation  # noqa: F401 - its documented home is here too
from tampkit.tamp.interface import TaskMotionInterface

Premise = list[tuple[int, bool]]        # (atom index, value) literals, sorted
Lesson = tuple[int, Premise]            # (ground action index, premise)


# metres of interpenetration that make a location conflict with a body: above the motion
# checker's contact tolerance, so that no location a collision query might find free is forbidden
CONFLICT_DEPTH = 1e-4


# -- premises ------------------------------------------------------------------------------------
def premise_of(iface: TaskMotionInterface, atoms_true: frozenset[int], bodies) -> Premise:
    """The true atoms that mention any of bodies (by their PDDL objects): "these bodies where they are"."""
    lits = set()
    for obj in {iface.object_of(b) for b in bodies}:
        for i in iface.atoms_mentioning(obj):
            if i in atoms_true:
                lits.add((i, True))
    return sorted(lits)


def relevant_premise(iface: TaskMotionInterface, atoms_true: frozenset[int], query: FeasibilityQuery,
                     culprits: tuple[str, ...], action: GroundAction | None = None) -> Premise:
    """The true atoms that mention the target body or a culprit: "where they were".

    A place on a location that lies on a movable body also keeps that body where it was: the
    target pose moves with it.
    """
    extra = iface.location_support(action) if action is not None else ()
    return premise_of(iface, atoms_true, (query.body, *culprits, *extra))


def full_premise(iface: TaskMotionInterface, atoms_true: frozenset[int]) -> Premise:
    """The exact symbolic state: every atom with its value."""
    return [(i, i in atoms_true) for i in range(len(iface.task.atoms))]


# -- lessons by cause ----------------------------------------------------------------------------
def lessons(iface: TaskMotionInterface, plan: list[GroundAction], index: int, trace: list[frozenset[int]],
            query: FeasibilityQuery, result: FeasibilityResult) -> list[Lesson]:
    """What a refiner's failure of plan[index] teaches, by its cause: (ground action, premise) pairs.

    departure (a place whose body never left its slot): the body cannot be carried out of
        the slot it was picked from while the culprits stand where they are, so every place
        after that pick fails; the pick itself is forbidden under the premise of the state it
        was taken in (the body at its location and the culprits at theirs).
    occupied (a place whose target pose intersects bodies): for each such body Y, every
        location at which the placed body would intersect Y, wherever Y stands now, under the
        premise "Y where it is" (nothing for a static body), and the pair's conflicts both ways.
    anything else: the failed action under the relevant premise (target and culprits), one
        lesson per minimal hitting set of the blocking sets.
    trace[j] is the symbolic state before plan[j]. See docs/learning.md for why each is sound.
    """
    failure = result.failure
    stage = failure.stage if failure is not None else None
    blocking = failure.blocking if failure is not None else None
    # each hitting set of the blocked alternatives keeps every alternative blocked while it stays
    groups = (minimal_hitting_sets(blocking) if blocking is not None else None) or [tuple(result.culprits)]
    if query.kind == "place" and stage is Stage.DEPARTURE:
        for j in range(index - 1, -1, -1):
            kind, body, _ = iface.describe(plan[j])
            if kind == "pick" and body == query.body:
                return [(plan[j].index, premise_of(iface, trace[j], (body, *g))) for g in groups]
    if query.kind == "place" and stage is Stage.OCCUPIED:
        out: list[Lesson] = []
        for other in failure.collisions:
            premise = premise_of(iface, trace[index], (other,)) if other in query.state.poses else []
            for loc in conflicting_locations(iface, query.body, query.target_pose.orientation, other, query.state):
                out.extend((a, premise) for a in iface.places_at(query.body, loc))
            if other in query.state.poses:
                out.extend(pair_conflicts(iface, plan[index], query, other))
                if _shares_location(iface, plan[index], other, trace[index]):
                    out.extend(same_location_conflicts(iface, query.body, other))
        if out:
            return out
    extra = iface.location_support(plan[index])
    return [(plan[index].index, premise_of(iface, trace[index], (query.body, *g, *extra))) for g in groups]


# a screen's "occupied" is confirmed where the placed body meets each body it names at least this deep
CONFIRM_DEPTH = 1e-4


def confirmed_occupied(iface: TaskMotionInterface, query: FeasibilityQuery | None, result: FeasibilityResult) -> bool:
    """Whether a screen's rejection is the geometric fact it claims: the placing pose meets the bodies it names.

    A screen may answer such a place by geometry, with the refiner's typed failure (stage
    `occupied`, `collisions` naming the bodies). Checked here box against box, it is no guess, so
    the planner learns it as the refiner's failure (by cause, not soft); any other rejection, or a
    claim the geometry does not bear out, stays a screen's verdict.
    """
    f = result.failure
    if query is None or query.kind != "place" or f is None or f.stage is not Stage.OCCUPIED or not f.collisions:
        return False
    scene = iface.scene
    placed = Box(scene.body(query.body).half_extents, query.target_pose)
    for name in f.collisions:
        try:
            spec = scene.body(name)
        except KeyError:
            return False
        pose = query.state.poses.get(name) if spec.movable else spec.pose
        if name == query.body or pose is None or penetration(placed, Box(spec.half_extents, pose)) < CONFIRM_DEPTH:
            return False
    return True


def pair_conflicts(iface: TaskMotionInterface, action: GroundAction, query: FeasibilityQuery,
                   other: str) -> list[Lesson]:
    """The failed place of body at L conflicts with other at every location near L, both ways round.

    For each location L2 at which other (as it is oriented now) would intersect the body placed
    at L: the place at L is forbidden while other is at L2, and placing other at L2 is forbidden
    while the body is at L. Pure geometry of two boxes at two grid locations, so the planner stops
    choosing neighbouring locations for the pair one plan at a time.
    """
    loc = iface.location_of(action)
    if loc is None or iface.support_of(loc) is not None:
        return []
    scene, disc = iface.scene, iface.disc
    me, them = iface.object_of(query.body), iface.object_of(other)
    placed = Box(scene.body(query.body).half_extents, query.target_pose)
    orientation = query.state.poses[other].orientation
    he = scene.body(other).half_extents
    mine = set(iface.atoms_mentioning(me)) & set(iface.atoms_mentioning(loc))
    reach = _radius(placed.half_extents) + _radius(he)
    out: list[Lesson] = []
    for name in disc.locations:
        if iface.support_of(name) is not None or not _within(disc, name, placed.pose.position, reach):
            continue
        box = Box(he, disc.placed_pose(scene, other, name, orientation))
        if not (footprints_meet(placed, box) and penetration(placed, box) > CONFLICT_DEPTH):
            continue
        for i in set(iface.atoms_mentioning(them)) & set(iface.atoms_mentioning(name)):
            out.append((action.index, [(i, True)]))
        for a in iface.places_at(other, name):
            out.extend((a, [(i, True)]) for i in mine)
    return out


def _shares_location(iface: TaskMotionInterface, action: GroundAction, other: str, state: frozenset[int]) -> bool:
    """Whether the place action's location, on a static support, is the one other is at in the symbolic state."""
    loc = iface.location_of(action)
    if loc is None or iface.support_of(loc) is not None:
        return False            # a location on a movable body: its failures are learned where they happen
    shared = set(iface.atoms_mentioning(iface.object_of(other))) & set(iface.atoms_mentioning(loc))
    return any(i in state for i in shared)


def same_location_conflicts(iface: TaskMotionInterface, body: str, other: str) -> list[Lesson]:
    """Placing body at a location where other stands is forbidden, at every location, both ways round.

    Two boxes resting on one surface, centred on one point, meet there whatever their yaw or
    tilt; the task domains do not say that one location holds one body, and the planner's
    models like equal values, so a pair's conflict was learned one shared location at a time.
    Learned when a place fails at the very location the other body is at (all of them at once
    would cost the SMT search more than the plans they save elsewhere). Checked box against box.
    """
    scene, disc = iface.scene, iface.disc
    me, them = iface.object_of(body), iface.object_of(other)
    mine_all, theirs_all = set(iface.atoms_mentioning(me)), set(iface.atoms_mentioning(them))
    he_me, he_them = scene.body(body).half_extents, scene.body(other).half_extents
    out: list[Lesson] = []
    for name in disc.locations:
        if iface.support_of(name) is not None:
            continue
        here = set(iface.atoms_mentioning(name))
        a_me, a_them = iface.places_at(body, name), iface.places_at(other, name)
        if not (a_me or a_them):
            continue
        mine, theirs = mine_all & here, theirs_all & here
        b1 = Box(he_me, disc.placed_pose(scene, body, name, scene.body(body).pose.orientation))
        b2 = Box(he_them, disc.placed_pose(scene, other, name, scene.body(other).pose.orientation))
        if penetration(b1, b2) <= CONFLICT_DEPTH:
            continue
        out.extend((a, [(i, True)]) for a in a_me for i in theirs)
        out.extend((a, [(i, True)]) for a in a_them for i in mine)
    return out


def conflicting_locations(iface: TaskMotionInterface, body: str, orientation, other: str,
                          state: WorldState) -> list[str]:
    """The grid locations at which body, placed with orientation, would intersect other (where it stands in state)."""
    scene, disc = iface.scene, iface.disc
    spec = scene.body(other)
    pose = state.poses.get(other, spec.pose)
    if other == state.held:
        return []
    obstacle = Box(spec.half_extents, pose)
    he = scene.body(body).half_extents
    reach = _radius(he) + _radius(spec.half_extents)
    out = []
    for name in disc.locations:
        if iface.support_of(name) is not None:
            continue        # it moves with its support: only the failed location itself is learned
        if not _within(disc, name, pose.position, reach):
            continue
        placed = Box(he, disc.placed_pose(scene, body, name, orientation))
        if footprints_meet(placed, obstacle) and penetration(placed, obstacle) > CONFLICT_DEPTH:
            out.append(name)
    return out


def _radius(half_extents) -> float:
    """How far from its centre any point of a box reaches, however it is turned."""
    return math.sqrt(sum(float(h) * float(h) for h in half_extents))


def _within(disc, location: str, xy, reach: float) -> bool:
    """Whether a static location's point lies closer than reach to xy, horizontally.

    A box placed there (centred over the point) can intersect a box centred at xy only if so:
    pair_conflicts and conflicting_locations skip the exact tests where not, as none would pass.
    """
    p = disc.locations[location].position
    return (p[0] - xy[0]) ** 2 + (p[1] - xy[1]) ** 2 < reach * reach


def minimal_hitting_sets(families, limit: int = 64, max_bodies: int = 12) -> list[tuple[str, ...]] | None:
    """The minimal sets of bodies that meet every set in families (each a list of body names); None if too many.

    A failure whose alternatives were each blocked by a set of bodies (each alternative works
    only once all of its set has gone) stays infeasible exactly while some hitting set stands:
    one constraint per minimal hitting set says that and nothing more. The empty family has the
    one hitting set (): nothing that moves can make the step feasible.
    """
    sets = [frozenset(f) for f in families]
    sets = [f for f in sets if not any(g < f for g in sets)]      # a superset is hit whenever its subset is
    universe = sorted(frozenset().union(*sets)) if sets else []
    if len(universe) > max_bodies:
        return None
    found: list[frozenset[str]] = []
    for size in range(len(universe) + 1):
        for combo in combinations(universe, size):
            c = frozenset(combo)
            if any(f <= c for f in found):
                continue
            if all(c & f for f in sets):
                found.append(c)
                if len(found) > limit:
                    return None
    return [tuple(sorted(h)) for h in found]
