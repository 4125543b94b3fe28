"""Start-state checks when a scene loads: faults that no planner should first discover by failing.

Errors (InputError, exit status 2), before any planning:
* two bodies interpenetrate at their scene poses (a movable body inside another, or inside its
  support) by more than START_DEPTH;
* the robot's initial configuration is outside the URDF's joint limits;
* the robot at its initial configuration penetrates a body (its base inside a table, a shelf
  through the arm, a box inside the base) or itself by more than START_DEPTH. The motion checker
  would reject every query from such a start, and the search would run to its time limit.
* a PDDL object that a pick or place action takes as its body has no movable body in the scene.

Warnings (returned, printed as notes): a movable body that stands in no region (it gets no
start location, so the task planner can never pick it up).
"""

from __future__ import annotations

import numpy as np

from tampkit.core.errors import InputError
from tampkit.pddl.grounding import GroundTask
from tampkit.core.geometry import Box, aabb_arrays, footprints_meeting, penetration
from tampkit.world.scene import Discretisation, Scene
from tampkit.world.tolerances import START_DEPTH, length

__all__ = ["START_DEPTH", "check_start_state", "check_robot_start"]


def check_start_state(scene: Scene, disc: Discretisation, task: GroundTask) -> list[str]:
    """Raise InputError for a broken start state; return warnings for doubtful ones."""
    src = scene.path
    bodies = list(scene.bodies)
    index = {b.name: i for i, b in enumerate(bodies)}
    boxes = [Box(b.half_extents, b.pose) for b in bodies]
    lo, hi = aabb_arrays(boxes)
    # pairs with a movable body (the static furniture is the user's to arrange) whose footprints
    # meet: one vectorised screen per movable body, so a scene of 100,000 static boxes stays linear
    pairs = set()
    for i, a in enumerate(bodies):
        if a.movable:
            for j in footprints_meeting(lo, hi, lo[i], hi[i]):
                if j != i:
                    pairs.add((min(i, int(j)), max(i, int(j))))
    for i, j in sorted(pairs):
        a, b = bodies[i], bodies[j]
        if (depth := penetration(boxes[i], boxes[j])) > START_DEPTH:
            raise InputError(f"bodies[{j}] ({b.name}) intersects bodies[{i}] "
                             f"({a.name}) by {length(depth)} at the start", source=src)
    check_robot_start(scene, lo, hi)
    up = task.problem
    movable = {b.name for b in scene.movable}
    for name, binding in scene.bindings.actions.items():
        if not up.has_action(name):
            continue            # the interface names this fault
        params = up.action(name).parameters
        bi = binding.body
        pos = [p.name for p in params].index(bi.lstrip("?")) if isinstance(bi, str) else bi
        if not isinstance(pos, int) or not 0 <= pos < len(params):
            continue
        ptype = params[pos].type
        for obj in sorted(up.objects(ptype), key=lambda o: o.name):
            body = scene.bindings.body_of(obj.name)
            if body not in movable:
                raise InputError(f"PDDL object {obj.name!r} (type {ptype}, the body of {name}) has no movable "
                                 f"body in the scene (movable: {', '.join(sorted(movable)) or 'none'}); "
                                 f"add one or map it in bindings.objects", source=src)
    warnings = []
    for b in scene.movable:
        if b.name not in disc.initial_locations:
            warnings.append(f"warning: {src}: bodies[{index[b.name]}] ({b.name}) stands in no region "
                            "(its bottom on no region's surface): it has no start location and is never picked up")
    return warnings


def check_robot_start(scene: Scene, lo: np.ndarray | None = None, hi: np.ndarray | None = None) -> None:
    """InputError naming the key or the body when the robot's start is impossible (module docstring).

    lo, hi: the bodies' bounding boxes (aabb_arrays), when the caller has them; only the bodies
    whose boxes meet the robot's are built in pybullet, so a scene of 100,000 boxes stays cheap.
    """
    from tampkit.world.replay import body_document, robot_at_start, robot_document, robot_penetrations_at_start

    src = scene.path
    robot = robot_document(scene.robot)
    out_of_limits, rlo, rhi = robot_at_start(robot, source=src)
    if out_of_limits:
        key, _, what = out_of_limits[0].partition(": ")
        raise InputError(f"robot.initial_configuration: {what}", source=src)
    bodies = list(scene.bodies)
    if lo is None or hi is None:
        lo, hi = aabb_arrays([Box(b.half_extents, b.pose) for b in bodies])
    margin = 1e-3
    near = np.flatnonzero(np.all(lo < np.asarray(rhi) + margin, axis=1) & np.all(np.asarray(rlo) - margin < hi, axis=1)) \
        if bodies else []
    index = {b.name: k for k, b in enumerate(bodies)}
    hits = robot_penetrations_at_start(robot, [body_document(bodies[k]) for k in near], START_DEPTH, source=src)
    if hits:
        what, other, depth = hits[0]
        other = f"bodies[{index[other]}] ({other})" if other in index else other
        raise InputError(f"the robot at its initial configuration: {what} penetrates {other} by {length(depth)} "
                         "(move the robot's base_position, the body, or robot.initial_configuration)", source=src)
