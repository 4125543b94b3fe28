"""The task-motion interface: symbolic steps become feasibility queries along a plan's world states.

It follows a task plan through the geometry: the world state before each step (box poses, robot
configuration, held box) is the initial scene changed by the steps before it. A pick's target pose
is where the box stands; a place's is the location's grid point on its support, the box keeping the
orientation it had when picked. What a failure teaches the task planner (premises, lessons) is
the strategy's policy, not the interface's: tampkit/strategies/idtmp_learning.py.
"""

from __future__ import annotations

from tampkit.core.errors import InputError
from tampkit.core.feasibility import FeasibilityQuery, FeasibilityResult, WorldState
from tampkit.pddl.grounding import GroundAction, GroundTask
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
        loc = action.args[li] if li is not None else None
        if kind == "pick":
            if body not in state.poses:
                raise InputError(f"{action}: body {body!r} is not a movable body of the scene standing "
                                 "on a support", source=self.scene.path)
            target = state.poses[body]
        else:
            if loc not in self.disc.locations:
                raise InputError(f"{action}: {loc!r} is not a grid location of the scene's regions",
                                 source=self.scene.path)
            held_pose = state.held_pose or self.scene.body(body).pose
            target = self.disc.placed_pose(self.scene, body, loc, held_pose.orientation,
                                           self._support_pose(loc, state))
        if kind == "place" and state.held != body:
            raise InputError(f"{action}: a place of {body!r} asked while the hand holds "
                             f"{state.held or 'nothing'}", source=self.scene.path)
        where = self.disc.locations.get(loc) if loc is not None else None
        return FeasibilityQuery(kind, body, direction, target, state, str(action),
                                location=loc, region=where.region if where is not None else None,
                                held=state.held, action_name=action.name, action_args=tuple(action.args))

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

    # -- indexes the learning policy reads (tampkit.strategies.idtmp_learning) ------------------
    def object_of(self, body: str) -> str:
        """The PDDL object that stands for a body (the body's own name when none is bound)."""
        return self._objects_of_body.get(body, body)

    def atoms_mentioning(self, name: str) -> list[int]:
        """The indices of the task's atoms that mention a PDDL object."""
        return self._atoms_mentioning.get(name, [])

    def places_at(self, body: str, location: str) -> list[int]:
        """The ground place actions that put body at location."""
        return self._places.get((body, location), [])

    def location_support(self, action: GroundAction) -> tuple[str, ...]:
        """The movable body that a place action's location lies on, if any (a place on it moves with it)."""
        p = self._params.get(action.name)
        if p is None or p[0] != "place" or p[2] is None:
            return ()
        sup = self.support_of(action.args[p[2]])
        return (sup,) if sup is not None else ()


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
