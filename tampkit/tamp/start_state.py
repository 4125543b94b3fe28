"""Start-state checks when a scene loads: faults that no planner should first discover by failing.

Errors (InputError, exit status 2), before any planning:
* two bodies interpenetrate at their scene poses (a movable body inside another, or inside its
  support) by more than START_DEPTH;
* a PDDL object that a pick or place action takes as its body has no movable body in the scene.

Warnings (returned, printed as notes): a movable body that stands in no region (it gets no
start location, so the task planner can never pick it up).
"""

from __future__ import annotations

from tampkit.errors import InputError
from tampkit.pddl.grounding import GroundTask
from tampkit.world.geometry import Box, aabb_arrays, footprints_meeting, penetration
from tampkit.world.scene import Discretisation, Scene

START_DEPTH = 1e-4      # metres: deeper interpenetration at the start is a scene error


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
                             f"({a.name}) by {depth * 1000:.1f} mm at the start", source=src)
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
