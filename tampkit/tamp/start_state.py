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
from tampkit.world.geometry import Box, footprints_meet, penetration
from tampkit.world.scene import Discretisation, Scene

START_DEPTH = 1e-4      # metres: deeper interpenetration at the start is a scene error


def check_start_state(scene: Scene, disc: Discretisation, task: GroundTask) -> list[str]:
    """Raise InputError for a broken start state; return warnings for doubtful ones."""
    src = scene.path
    bodies = list(scene.bodies)
    index = {b.name: i for i, b in enumerate(bodies)}
    # pairs with a movable body only (the static furniture is the user's to arrange), found from
    # the movable side: a scene of 100,000 static boxes and a few movable ones costs 100,000s of pairs, not 10^10
    moving = [i for i, b in enumerate(bodies) if b.movable]
    pairs = sorted({(min(i, k), max(i, k)) for i in moving for k in range(len(bodies)) if k != i})
    for i, k in pairs:
        a, b = bodies[i], bodies[k]
        ba, bb = Box(a.half_extents, a.pose), Box(b.half_extents, b.pose)
        if footprints_meet(ba, bb) and (depth := penetration(ba, bb)) > START_DEPTH:
            raise InputError(f"bodies[{k}] ({b.name}) intersects bodies[{i}] "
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
