"""The task-motion interface: symbolic steps become feasibility queries, failures become premises.

It follows a task plan through the geometry: the world state before each step (box poses, robot
configuration, held box) is the initial scene changed by the steps before it. A pick's target pose
is where the box stands; a place's is the location's grid point on its support, the box keeping the
orientation it had when picked.
"""

from __future__ import annotations

from itertools import combinations

from tampkit.errors import InputError
from tampkit.feasibility.protocol import FeasibilityQuery, FeasibilityResult, WorldState
from tampkit.pddl.grounding import GroundAction, GroundTask
from tampkit.world.geometry import Box, footprints_meet, penetration
from tampkit.world.scene import Discretisation, Scene


class TaskMotionInterface:
    """Maps the ground actions of one task onto one scene at one resolution."""

    def __init__(self, task: GroundTask, scene: Scene, disc: Discretisation):
        self.task = task
        self.scene = scene
        self.disc = disc
        self.bindings = scene.bindings
        self._params: dict[str, tuple[str, int, int, int | None]] = {}
        up = task.problem
        for name, b in scene.bindings.actions.items():
            key = f"bindings.actions.{name}"
            if not up.has_action(name):
                raise InputError(f"{key}: the domain has no action {name!r} "
                                 f"(actions: {', '.join(a.name for a in up.actions)})", source=scene.path)
            params = [p.name for p in up.action(name).parameters]
            idx = []
            for part in ("body", "location", "direction"):
                v = getattr(b, part)
                if v is None:
                    idx.append(None)
                    continue
                if isinstance(v, str):
                    v = v.lstrip("?")
                    if v not in params:
                        raise InputError(f"{key}.{part}: {name} has no parameter ?{v} "
                                         f"(parameters: {', '.join('?' + p for p in params)})",
                                         source=scene.path)
                    v = params.index(v)
                if not 0 <= v < len(params):
                    raise InputError(f"{key}.{part}: parameter index {v} out of range for {name} "
                                     f"({len(params)} parameters)", source=scene.path)
                idx.append(v)
            self._params[name] = (b.kind, idx[0], idx[1], idx[2])
        _check_every_motion_bound(up, scene, set(self._params))
        movable = {b.name for b in scene.movable}
        for obj, body in scene.bindings.objects.items():
            if body not in movable:
                raise InputError(f"bindings.objects.{obj}: body {body!r} is not movable", source=scene.path)
        self._objects_of_body = {b: scene.bindings.object_of(b) for b in movable}
        self._movable_support = {r.name: r.support for r in scene.regions if r.support in movable}
        # place actions by (body, location), for lessons that speak of many locations at once
        self._places: dict[tuple[str, str], list[int]] = {}
        for a in task.actions:
            p = self._params.get(a.name)
            if p is not None and p[0] == "place" and p[1] is not None and p[2] is not None:
                self._places.setdefault((self.bindings.body_of(a.args[p[1]]), a.args[p[2]]), []).append(a.index)
        self._atoms_mentioning: dict[str, list[int]] = {}
        for i, (_, args) in enumerate(task.atoms):
            for a in set(args):
                self._atoms_mentioning.setdefault(a, []).append(i)

    # -- the geometric state along a plan ----------------------------------------------------
    def initial_state(self) -> WorldState:
        """The scene's initial world state."""
        return WorldState({b.name: b.pose for b in self.scene.movable},
                          tuple(self.scene.robot.initial_configuration))

    def kind(self, action: GroundAction) -> str:
        """'pick', 'place' or 'other' (no geometric effect)."""
        p = self._params.get(action.name)
        return p[0] if p else "other"

    def describe(self, action: GroundAction) -> tuple[str, str | None, str | None]:
        """(kind, body, direction) of a ground action."""
        p = self._params.get(action.name)
        if p is None:
            return "other", None, None
        kind, bi, _, di = p
        return kind, self.bindings.body_of(action.args[bi]), self._direction(action, di)

    def location_of(self, action: GroundAction) -> str | None:
        """The location argument of a pick or place action (None for other actions, or when unbound)."""
        p = self._params.get(action.name)
        return action.args[p[2]] if p is not None and p[2] is not None else None

    def _direction(self, action: GroundAction, di: int | None) -> str:
        if di is None:
            return self.bindings.default_direction
        obj = action.args[di]
        d = self.bindings.directions.get(obj)
        if d is None:
            raise InputError(f"bindings.directions: no direction given for PDDL object {obj!r} "
                             f"(used by {action})", source=self.scene.path)
        return d

    def query(self, action: GroundAction, state: WorldState) -> FeasibilityQuery | None:
        """The feasibility query for action in state; None for actions without geometry."""
        p = self._params.get(action.name)
        if p is None:
            return None
        kind, bi, li, di = p
        body = self.bindings.body_of(action.args[bi])
        direction = self._direction(action, di)
        if kind == "pick":
            if body not in state.poses:
                raise InputError(f"{action}: body {body!r} is not a movable body of the scene standing "
                                 "on a support", source=self.scene.path)
            target = state.poses[body]
        else:
            loc = action.args[li]
            if loc not in self.disc.locations:
                raise InputError(f"{action}: {loc!r} is not a grid location of the scene's regions",
                                 source=self.scene.path)
            held_pose = state.held_pose or self.scene.body(body).pose
            target = self.disc.placed_pose(self.scene, body, loc, held_pose.orientation,
                                           self._support_pose(loc, state))
        return FeasibilityQuery(kind, body, direction, target, state, str(action))

    def support_of(self, location: str) -> str | None:
        """The movable body a location lies on (stacking), or None for a location on a static support."""
        return self._movable_support.get(self.disc.locations[location].region) if location in self.disc.locations else None

    def _support_pose(self, location: str, state: WorldState):
        """Where a location's movable support stands in state (None: static support, or the support is in hand)."""
        sup = self.support_of(location)
        if sup is None:
            return None
        if sup in state.poses:
            return state.poses[sup]
        # in hand: the location lies where the support was picked up; nothing stands there now,
        # which the motion checker's support test rejects
        return state.held_pose if state.held == sup else None

    def advance(self, query: FeasibilityQuery | None, state: WorldState,
                result: FeasibilityResult | None = None) -> WorldState:
        """The state after a step; the configuration moves only along a refiner's trajectory."""
        if query is None:
            return state
        q = tuple(result.trajectory[-1]) if result is not None and result.trajectory else state.configuration
        if query.kind == "pick":
            poses = {b: p for b, p in state.poses.items() if b != query.body}
            grasp = result.grasp if result is not None else None
            return WorldState(poses, q, query.body, grasp, query.target_pose)
        poses = dict(state.poses)
        poses[query.body] = query.target_pose
        return WorldState(poses, q)

    # -- failures as premises ----------------------------------------------------------------
    def relevant_premise(self, atoms_true: frozenset[int], query: FeasibilityQuery,
                         culprits: tuple[str, ...], action: GroundAction | None = None) -> list[tuple[int, bool]]:
        """The true atoms that mention the target body or a culprit: "where they were".

        A place on a location that lies on a movable body also keeps that body where it was: the
        target pose moves with it.
        """
        extra = self._location_support(action) if action is not None else ()
        return self.premise_of(atoms_true, (query.body, *culprits, *extra))

    def _location_support(self, action: GroundAction) -> tuple[str, ...]:
        """The movable body that a place action's location lies on, if any."""
        p = self._params.get(action.name)
        if p is None or p[0] != "place" or p[2] is None:
            return ()
        sup = self.support_of(action.args[p[2]])
        return (sup,) if sup is not None else ()

    def premise_of(self, atoms_true: frozenset[int], bodies) -> list[tuple[int, bool]]:
        """The true atoms that mention any of bodies (by their PDDL objects)."""
        objects = {self._objects_of_body.get(b, b) for b in bodies}
        lits = set()
        for obj in objects:
            for i in self._atoms_mentioning.get(obj, ()):
                if i in atoms_true:
                    lits.add((i, True))
        return sorted(lits)

    def full_premise(self, atoms_true: frozenset[int]) -> list[tuple[int, bool]]:
        """The exact symbolic state: every atom with its value."""
        return [(i, i in atoms_true) for i in range(len(self.task.atoms))]


    # -- failures by cause -------------------------------------------------------------------
    def lessons(self, plan: list[GroundAction], index: int, trace: list[frozenset[int]],
                query: FeasibilityQuery, result: FeasibilityResult) -> list[tuple[int, list[tuple[int, bool]]]]:
        """What a refiner's failure of plan[index] teaches, by its cause: (ground action, premise) pairs.

        departure (a place whose body never left its slot): the body cannot be carried out of
            the slot it was picked from while the culprits stand where they are, so every place
            after that pick fails; the pick itself is forbidden under the premise of the state it
            was taken in (the body at its location and the culprits at theirs).
        occupied (a place whose target pose intersects bodies): for each such body Y, every
            location at which the placed body would intersect Y, wherever Y stands now, under the
            premise "Y where it is" (nothing for a static body).
        anything else: the failed action under the relevant premise (target and culprits).
        See docs/learning.md for why each premise is sound.
        """
        stage = result.details.get("stage")
        blocking = result.details.get("blocking")
        # each hitting set of the blocked alternatives keeps every alternative blocked while it stays
        groups = (minimal_hitting_sets(blocking) if blocking is not None else None) or [tuple(result.culprits)]
        if query.kind == "place" and stage == "departure":
            for j in range(index - 1, -1, -1):
                kind, body, _ = self.describe(plan[j])
                if kind == "pick" and body == query.body:
                    return [(plan[j].index, self.premise_of(trace[j], (body, *g))) for g in groups]
        if query.kind == "place" and stage == "occupied":
            out = []
            for other in result.details.get("collisions", ()):
                premise = self.premise_of(trace[index], (other,)) if other in query.state.poses else []
                for loc in self.conflicting_locations(query.body, query.target_pose.orientation, other,
                                                      query.state):
                    out.extend((a, premise) for a in self._places.get((query.body, loc), ()))
                if other in query.state.poses:
                    out.extend(self._pair_conflicts(plan[index], query, other))
            if out:
                return out
        extra = self._location_support(plan[index])
        return [(plan[index].index, self.premise_of(trace[index], (query.body, *g, *extra))) for g in groups]

    def _pair_conflicts(self, action: GroundAction, query: FeasibilityQuery, other: str
                        ) -> list[tuple[int, list[tuple[int, bool]]]]:
        """The failed place of body at L conflicts with other at every location near L, both ways round.

        For each location L2 at which other (as it is oriented now) would intersect the body placed
        at L: the place at L is forbidden while other is at L2, and placing other at L2 is forbidden
        while the body is at L. Pure geometry of two boxes at two grid locations, so the planner stops
        choosing neighbouring locations for the pair one plan at a time.
        """
        p = self._params[action.name]
        loc = action.args[p[2]]
        if self.support_of(loc) is not None:
            return []
        me = self._objects_of_body.get(query.body, query.body)
        them = self._objects_of_body.get(other, other)
        placed = Box(self.scene.body(query.body).half_extents, query.target_pose)
        orientation = query.state.poses[other].orientation
        he = self.scene.body(other).half_extents
        mine = set(self._atoms_mentioning.get(me, ())) & set(self._atoms_mentioning.get(loc, ()))
        out = []
        for name in self.disc.locations:
            if self.support_of(name) is not None:
                continue
            box = Box(he, self.disc.placed_pose(self.scene, other, name, orientation))
            if not (footprints_meet(placed, box) and penetration(placed, box) > _CONFLICT_DEPTH):
                continue
            for i in set(self._atoms_mentioning.get(them, ())) & set(self._atoms_mentioning.get(name, ())):
                out.append((action.index, [(i, True)]))
            for a in self._places.get((other, name), ()):
                out.extend((a, [(i, True)]) for i in mine)
        return out

    def conflicting_locations(self, body: str, orientation, other: str, state: WorldState) -> list[str]:
        """The grid locations at which body, placed with orientation, would intersect other (where it stands in state)."""
        spec = self.scene.body(other)
        pose = state.poses.get(other, spec.pose)
        if other == state.held:
            return []
        obstacle = Box(spec.half_extents, pose)
        he = self.scene.body(body).half_extents
        out = []
        for name in self.disc.locations:
            if self.support_of(name) is not None:
                continue        # it moves with its support: only the failed location itself is learned
            placed = Box(he, self.disc.placed_pose(self.scene, body, name, orientation))
            # a margin above the motion checker's contact tolerance: never forbid a location that a
            # collision query might find free
            if footprints_meet(placed, obstacle) and penetration(placed, obstacle) > _CONFLICT_DEPTH:
                out.append(name)
        return out


_CONFLICT_DEPTH = 1e-4      # metres of interpenetration that make a location conflict with a body


def _check_every_motion_bound(up, scene: Scene, bound: set[str]) -> None:
    """A geometric plan must get its geometric check: refuse a scene that binds none of the domain's
    actions, or leaves unbound an action that moves bodies (changes a predicate of bindings.body_facts).

    An unbound action is of kind "other": no query, no trajectory, nothing for the motion checker
    or the replay to check, so such a scene would yield "solved" plans that no geometry ever saw.
    """
    names = ", ".join(a.name for a in up.actions) or "none"
    if not bound:
        raise InputError(f"bindings.actions: binds none of the domain's actions ({names}): bind its pick and "
                         "place actions, or solve without a scene", source=scene.path)
    located = {t.strip().lstrip("(").split()[0] for t in scene.bindings.body_facts if t.strip().lstrip("(").split()}
    for action in up.actions:
        if action.name in bound:
            continue
        changed = {e.fluent.fluent().name for e in getattr(action, "effects", ()) if e.fluent.is_fluent_exp()}
        moved = sorted(changed & located)
        if moved:
            raise InputError(f"bindings.actions: action {action.name!r} changes {moved[0]!r} (where bodies stand: "
                             "bindings.body_facts) but is not bound as a pick or place, so its steps would "
                             "have no geometric check", source=scene.path)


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
