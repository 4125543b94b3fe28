"""Random training scenes for learned feasibility checkers (the paper's "Collecting Data").

A scene is the shared robot set-up (the robot on its mount) and, somewhere in or out of its reach, a
support at a random position and height (a table, or a shelf board over a table) with a target box on
it (or on a box on it: a tower) and up to eight neighbouring boxes inside the target's window: either
scattered, placed preferentially a few millimetres from it (the critical cases; now and then one
overlapping the target's footprint, as a placing pose on another box), or filling cells of a 3 x 3
block around it; perhaps thin static walls beside it (a slot between walls), a board overhead, and
posts under a board's edge. These are the situations the shipped packs ask about
(docs/datasets.md has the table). Every scene is an ordinary tampkit `Scene`: it can be written as
scene.yaml (with a one-location region under the target and pick bindings for the five grasp
directions), opened with `tampkit check`, solved and replayed.

Ranges come from the `dataset.sampler` settings (conf/config.yaml, docs/datasets.md). Every sampled
number is rounded to float32 so that a scene stored in a shard's float32 arrays is exactly the
scene that was labelled. A scene is a function of its random generator alone.

Body names and roles are fixed: `mount` (static, under the robot), `table` (the support, a shelf
board too), `target` (movable), `neighbour1` ... (movable; a box under the target too), `staticN`
(the table under a shelf, a board overhead, its posts, walls). `scene_arrays` / `scene_from_arrays` convert between a
Scene and the compact rows a shard stores: one row per body, [x, y, z, hx, hy, hz, yaw] with a role
code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from tampkit.core.errors import InputError
from tampkit.core.pose import Pose, quat_from_euler
from tampkit.world.scene import (PLACE_CLEARANCE, ActionBinding, Bindings, BodySpec, RegionSpec, RobotSpec,
                                 Scene)

MAX_NEIGHBOURS = 8                         # beside the target: the 8 cells of a 3 x 3 block at most
# mount, support, target, the neighbours, a box under the target, the table under a shelf, a board
# overhead, two posts under a board, two walls
MAX_BODIES = 3 + MAX_NEIGHBOURS + 7
# role codes of the rows of a shard's `boxes` array
EMPTY, STATIC, SUPPORT, TARGET, NEIGHBOUR = 0, 1, 2, 3, 4
ROLES = ("empty", "static", "support", "target", "neighbour")
MIN_GAP = 0.001                            # neighbours never touch the target or each other
DIRECTION_OBJECTS = {"px": "+x", "nx": "-x", "py": "+y", "ny": "-y", "pz": "+z"}
_COLORS = {STATIC: (0.35, 0.35, 0.38, 1.0), SUPPORT: (0.76, 0.6, 0.42, 1.0), TARGET: (0.1, 0.75, 0.2, 1.0),
           NEIGHBOUR: (0.15, 0.35, 0.9, 1.0)}
_RANGES = ("target_xy", "support_height", "support_size", "target_size", "target_height", "neighbour_size",
           "neighbour_height", "close_gap", "far_gap", "shelf_size", "shelf_thickness", "shelf_drop", "stack_height",
           "overhead_gap", "wall_thickness", "wall_height", "wall_length", "wall_gap", "post_size")
_SHARES = ("close_fraction", "block_fraction", "overlap_fraction", "shelf_fraction", "stack_fraction",
           "overhead_fraction", "wall_fraction", "post_fraction", "board_wall_fraction")


@dataclass(frozen=True)
class RobotSetup:
    """The robot every scene of a dataset shares: its spec and the static mount under its base."""

    robot: RobotSpec
    mount_half_extents: tuple[float, float, float] | None

    def to_json(self) -> dict:
        """The manifest's form (the robot's URDF by file name, base pose, joints, home, mount)."""
        r = self.robot
        return {"urdf": r.urdf, "base_position": list(r.base_pose.position),
                "base_orientation": list(r.base_pose.orientation), "joints": list(r.joints),
                "end_effector_link": r.end_effector_link,
                "initial_configuration": list(r.initial_configuration),
                "mount_size": [2 * v for v in self.mount_half_extents] if self.mount_half_extents else []}


def robot_setup(settings: Mapping[str, Any], key: str = "dataset.robot") -> RobotSetup:
    """The RobotSetup of `dataset.robot` settings (urdf, base_position, mount_size)."""
    from tampkit.world import robots

    name = str(settings.get("urdf", "iiwa_gripper"))
    model = robots.known_robot(name)
    if model is None:
        raise InputError(f"no shipped robot called {name!r} (shipped: {', '.join(robots.ROBOTS)})",
                         source=f"{key}.urdf")
    base = _numbers(settings.get("base_position", [0.0, 0.0, 0.6]), 3, f"{key}.base_position")
    mount = settings.get("mount_size", [])
    mount_he = None
    if mount:
        m = _numbers(mount, 3, f"{key}.mount_size")
        if min(m) <= 0:
            raise InputError(f"expected positive sizes, got {list(m)}", source=f"{key}.mount_size")
        mount_he = tuple(v / 2 for v in m)
    spec = RobotSpec(model.urdf, Pose(tuple(base)), model.joints, model.end_effector_link,  # type: ignore[arg-type]
                     model.home_configuration)
    return RobotSetup(spec, mount_he)  # type: ignore[arg-type]


def check_sampler(settings: Mapping[str, Any], key: str = "dataset.sampler") -> dict:
    """The sampler settings as plain values, every range and share checked (InputError naming the key)."""
    s = dict(settings)
    for name in _RANGES:
        lo, hi = _numbers(s.get(name, _OFF_RANGES.get(name)), 2, f"{key}.{name}")
        if lo > hi:
            raise InputError(f"expected [low, high] with low <= high, got {[lo, hi]}", source=f"{key}.{name}")
        if name not in ("target_xy", "support_height") and lo <= 0:
            raise InputError(f"expected positive values, got {[lo, hi]}", source=f"{key}.{name}")
        s[name] = (lo, hi)
    w = _numbers(s["neighbour_weights"], MAX_NEIGHBOURS + 1, f"{key}.neighbour_weights")
    if min(w) < 0 or sum(w) <= 0:
        raise InputError(f"expected {MAX_NEIGHBOURS + 1} non-negative weights, not all zero, got {list(w)}",
                         source=f"{key}.neighbour_weights")
    s["neighbour_weights"] = tuple(v / sum(w) for v in w)
    for name in _SHARES:
        v = s.get(name, 0.0)      # a share an earlier tampkit did not have: off, as it was
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= float(v) <= 1:
            raise InputError(f"expected a share from 0 to 1, got {v!r}", source=f"{key}.{name}")
        s[name] = float(v)
    for name in ("window", "mount_clearance"):
        if float(s[name]) < 0 or (name == "window" and float(s[name]) <= 0):
            raise InputError(f"expected a positive length, got {s[name]}", source=f"{key}.{name}")
    s["desk_window"] = _numbers(s["desk_window"], 2, f"{key}.desk_window")
    if min(s["desk_window"]) <= 0:
        raise InputError(f"expected positive sizes, got {list(s['desk_window'])}", source=f"{key}.desk_window")
    if int(s["max_tries"]) < 1:
        raise InputError(f"expected at least 1, got {s['max_tries']}", source=f"{key}.max_tries")
    if s["target_size"][1] / 2 >= min(s["desk_window"]) / 2:
        raise InputError("targets this large do not fit inside desk_window", source=f"{key}.target_size")
    return s


# ranges of the walls and posts an earlier tampkit's settings lack (their shares are then 0: unused)
_OFF_RANGES = {"wall_thickness": [0.01, 0.01], "wall_height": [0.1, 0.1], "wall_length": [0.2, 0.2],
               "wall_gap": [0.01, 0.01], "post_size": [0.03, 0.03]}


def _numbers(value: Any, n: int, key: str) -> tuple[float, ...]:
    values = list(value) if isinstance(value, (list, tuple)) else None
    if values is None or len(values) != n or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values):
        raise InputError(f"expected a list of {n} numbers, got {value!r}", source=key)
    return tuple(float(v) for v in values)


def _f32(v: float) -> float:
    return float(np.float32(v))


# ---------------------------------------------------------------------------------------------
# Sampling


def sample_scene(rng: np.random.Generator, settings: Mapping[str, Any], setup: RobotSetup) -> Scene:
    """One random scene (see the module docstring); settings as check_sampler returns them."""
    s = settings
    base = setup.robot.base_pose.position
    desk_half = (s["desk_window"][0] / 2, s["desk_window"][1] / 2)
    shelf = rng.uniform() < s["shelf_fraction"]
    for _ in range(int(s["max_tries"])):
        tx, ty = (base[0] + rng.uniform(*s["target_xy"]), base[1] + rng.uniform(*s["target_xy"]))
        top = base[2] + rng.uniform(*s["support_height"])
        size = s["shelf_size"] if shelf else s["support_size"]
        table_half = (rng.uniform(*size) / 2, rng.uniform(*size) / 2)
        target_he = (rng.uniform(*s["target_size"]) / 2, rng.uniform(*s["target_size"]) / 2,
                     rng.uniform(*s["target_height"]) / 2)
        # the target somewhere on the table top, inside the desk window around the table's centre
        reach = [max(0.0, min(table_half[a] - target_he[a], desk_half[a] - target_he[a])) for a in (0, 1)]
        cx, cy = tx - rng.uniform(-reach[0], reach[0]), ty - rng.uniform(-reach[1], reach[1])
        if top <= 0.01 or _overlaps_mount((cx, cy), table_half, setup, base, s["mount_clearance"]):
            continue
        break
    else:
        raise InputError(f"no table placement found in {s['max_tries']} tries: the ranges leave no room beside "
                         "the robot's mount", source="dataset.sampler")
    rows: list[tuple[int, tuple[float, ...]]] = []
    if setup.mount_half_extents is not None:
        m = setup.mount_half_extents
        rows.append((STATIC, (_f32(base[0]), _f32(base[1]), _f32(m[2]), *(_f32(v) for v in m), 0.0)))
    if shelf:
        # a board (a shelf) at the sampled height; the table it stands over, lower down, is a static
        # body of its own where the drop leaves room for one
        thick = rng.uniform(*s["shelf_thickness"])
        table = (_f32(cx), _f32(cy), _f32(top - thick / 2), _f32(table_half[0]), _f32(table_half[1]),
                 _f32(thick / 2), 0.0)
        below = top - thick - rng.uniform(*s["shelf_drop"])
        if below > 0.01:
            half = (rng.uniform(*s["support_size"]) / 2, rng.uniform(*s["support_size"]) / 2)
            lx, ly = cx + rng.uniform(-0.5, 0.5) * half[0], cy + rng.uniform(-0.5, 0.5) * half[1]
            if not _overlaps_mount((lx, ly), half, setup, base, s["mount_clearance"]):
                rows.append((STATIC, (_f32(lx), _f32(ly), _f32(below / 2), _f32(half[0]), _f32(half[1]),
                                      _f32(below / 2), 0.0)))
    else:
        table = (_f32(cx), _f32(cy), _f32(top / 2), _f32(table_half[0]), _f32(table_half[1]), _f32(top / 2), 0.0)
    top = table[2] + table[5]
    he = tuple(_f32(v) for v in target_he)
    rows.append((SUPPORT, table))
    bottom = top
    under = None
    if rng.uniform() < s["stack_fraction"]:
        # the target stands on a movable box (a tower, as in blocksworld)
        uhe = (rng.uniform(he[0], he[0] + 0.02), rng.uniform(he[1], he[1] + 0.02), rng.uniform(*s["stack_height"]) / 2)
        ux, uy = tx + rng.uniform(-1, 1) * (uhe[0] - he[0]), ty + rng.uniform(-1, 1) * (uhe[1] - he[1])
        if abs(ux - table[0]) + uhe[0] <= table[3] and abs(uy - table[1]) + uhe[1] <= table[4]:
            under = (_f32(ux), _f32(uy), _f32(top + uhe[2] + PLACE_CLEARANCE), *(_f32(v) for v in uhe), 0.0)
            bottom = under[2] + under[5]
    target = (_f32(tx), _f32(ty), _f32(bottom + he[2] + PLACE_CLEARANCE), *he, 0.0)
    rows.append((TARGET, target))
    placed: list[tuple[float, ...]] = [target] if under is None else [target, under]
    if under is not None:
        rows.append((NEIGHBOUR, under))
    count = int(rng.choice(MAX_NEIGHBOURS + 1, p=s["neighbour_weights"]))
    if count and rng.uniform() < s["block_fraction"]:
        boxes = _block(rng, s, target, table, placed, count)
    else:
        boxes = []
        for _ in range(count):
            box = _neighbour(rng, s, target, table, placed)
            if box is not None:
                placed.append(box)
                boxes.append(box)
    rows += [(NEIGHBOUR, b) for b in boxes]
    # the draws below are skipped when their share is 0, so such settings give an earlier sampler's scenes
    walls = []
    if s["wall_fraction"] and rng.uniform() < s["wall_fraction"]:
        walls = _walls(rng, s, target, table, placed + boxes)
        rows += [(STATIC, w) for w in walls]
    board = None
    if rng.uniform() < s["overhead_fraction"]:
        board = _overhead(rng, s, target, rows, walls)
        if board is not None:
            rows.append((STATIC, board))
    if s["board_wall_fraction"] and board is not None and not walls and rng.uniform() < s["board_wall_fraction"]:
        # the walls stand on the board overhead instead, beside the target seen from above (Regrasp's
        # slot on its shelf, over the parcel): a height image shows them as it would show walls
        # beside the target, which leave the grasps under the board alone
        for _ in range(int(s["max_tries"])):      # they must fit on the board, which may cover little of the window
            walls = _walls(rng, s, target, board, placed + boxes)
            if walls:
                break
        rows += [(STATIC, w) for w in walls]
    if s["post_fraction"] and rng.uniform() < s["post_fraction"]:
        # posts hold up the board overhead, or else the shelf board the target stands on
        held = board if board is not None else table if shelf else None
        if held is not None:
            rows += [(STATIC, p) for p in _posts(rng, s, held, rows)]
    return scene_from_rows(rows, setup)


def _overlaps_mount(centre, half, setup: RobotSetup, base, clearance: float) -> bool:
    m = setup.mount_half_extents
    if m is None:
        return False
    return (abs(centre[0] - base[0]) < half[0] + m[0] + clearance
            and abs(centre[1] - base[1]) < half[1] + m[1] + clearance)


def _gap(rng: np.random.Generator, s: Mapping[str, Any]) -> float:
    """A footprint gap: close (the critical cases) with probability close_fraction, else far."""
    return float(rng.uniform(*(s["close_gap"] if rng.uniform() < s["close_fraction"] else s["far_gap"])))


def _neighbour_box(s: Mapping[str, Any], target, table, he, x, y) -> tuple[float, ...] | None:
    """The row of a neighbour of half extents he at (x, y) on the table, or None if it leaves the window or table."""
    window = s["window"] / 2
    if abs(x - target[0]) + he[0] > window or abs(y - target[1]) + he[1] > window:
        return None
    if abs(x - table[0]) + he[0] > table[3] or abs(y - table[1]) + he[1] > table[4]:
        return None                       # it must stand on the table
    return (_f32(x), _f32(y), _f32(table[2] + table[5] + he[2] + PLACE_CLEARANCE), *(_f32(v) for v in he), 0.0)


def _neighbour(rng: np.random.Generator, s: Mapping[str, Any], target, table, placed) -> tuple[float, ...] | None:
    """A neighbour box beside the target, on the table, inside the window, touching nothing; None if none fits.

    With probability overlap_fraction it overlaps the target's footprint instead (a placing pose that
    meets another body, which IDTMP asks about at fine resolutions; its label is infeasible).
    """
    overlap = rng.uniform() < s["overlap_fraction"]
    for _ in range(int(s["max_tries"])):
        he = (rng.uniform(*s["neighbour_size"]) / 2, rng.uniform(*s["neighbour_size"]) / 2,
              rng.uniform(*s["neighbour_height"]) / 2)
        gap = -rng.uniform(0.002, 2 * min(he[0], he[1], target[3], target[4])) if overlap else _gap(rng, s)
        axis = int(rng.integers(2))           # the side: along x or y, towards + or -
        sign = 1.0 if rng.uniform() < 0.5 else -1.0
        # facing the target across the gap, shifted sideways (past its corner at most by its own size)
        along = target[3 + axis] + gap + he[axis]
        side = rng.uniform(-1.0, 1.0) * (target[4 - axis] + he[1 - axis] + 0.02)
        offset = [0.0, 0.0]
        offset[axis], offset[1 - axis] = sign * along, side
        box = _neighbour_box(s, target, table, he, target[0] + offset[0], target[1] + offset[1])
        if box is None:
            continue
        if any(_footprint_gap(box, other) < MIN_GAP for other in (placed[1:] if overlap else placed)):
            continue
        if overlap and _footprint_gap(box, target) >= 0:
            continue
        return box
    return None


_SLOTS = [(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1) if (i, j) != (0, 0)]


def _block(rng: np.random.Generator, s: Mapping[str, Any], target, table, placed, count: int) -> list:
    """count neighbours in the 8 cells of a 3 x 3 block around the target, one gap for the block (clutter)."""
    gap = _gap(rng, s)
    # the block's boxes are alike: one footprint and height range per block
    size = rng.uniform(*s["neighbour_size"]) / 2
    heights = sorted(rng.uniform(*s["neighbour_height"], size=2) / 2)
    out = []
    for k in rng.choice(len(_SLOTS), size=count, replace=False):
        i, j = _SLOTS[int(k)]
        he = (size + rng.uniform(-0.003, 0.003), size + rng.uniform(-0.003, 0.003),
              rng.uniform(heights[0], heights[1]))
        jitter = rng.uniform(-0.002, 0.002, size=2)
        x = target[0] + i * (target[3] + gap + he[0] + jitter[0]) + (jitter[0] if i == 0 else 0.0)
        y = target[1] + j * (target[4] + gap + he[1] + jitter[1]) + (jitter[1] if j == 0 else 0.0)
        box = _neighbour_box(s, target, table, he, x, y)
        if box is None or any(_footprint_gap(box, other) < MIN_GAP for other in placed + out):
            continue
        out.append(box)
    return out


def _overhead(rng: np.random.Generator, s: Mapping[str, Any], target, rows, walls) -> tuple[float, ...] | None:
    """A static board above the target (a shelf over it), clear of every box and wall, or None."""
    thick = rng.uniform(*s["shelf_thickness"])
    half = (rng.uniform(*s["shelf_size"]) / 2, rng.uniform(*s["shelf_size"]) / 2)
    # it covers the target, or part of it, seen from above
    x = target[0] + rng.uniform(-1, 1) * half[0]
    y = target[1] + rng.uniform(-1, 1) * half[1]
    board = (x, y, 0.0, half[0], half[1], 0.0, 0.0)
    bottom = target[2] + target[5] + rng.uniform(*s["overhead_gap"])
    under = [r[2] + r[5] for role, r in rows if role == NEIGHBOUR and _footprint_gap(r, board) < 0]
    under += [w[2] + w[5] for w in walls if _footprint_gap(w, board) < 0]
    if under and bottom < max(under) + 0.005:
        return None                   # it would cut through a neighbour or a wall
    return (_f32(x), _f32(y), _f32(bottom + thick / 2), _f32(half[0]), _f32(half[1]), _f32(thick / 2), 0.0)


def _walls(rng: np.random.Generator, s: Mapping[str, Any], target, table, movable) -> list[tuple[float, ...]]:
    """One or two thin static walls on the support beside the target (two: a slot between them), clear of every box."""
    axis = int(rng.integers(2))                   # the walls' normal: x or y
    sides = (-1.0, 1.0) if rng.uniform() < 0.6 else ((1.0,) if rng.uniform() < 0.5 else (-1.0,))
    length, height = rng.uniform(*s["wall_length"]), rng.uniform(*s["wall_height"])
    shift = rng.uniform(-0.5, 0.5) * max(0.0, length - 2 * target[4 - axis])    # along the wall, the target within it
    out = []
    for sign in sides:
        thick = rng.uniform(*s["wall_thickness"])
        he = [0.0, 0.0, height / 2]
        he[axis], he[1 - axis] = thick / 2, length / 2
        centre = [target[0], target[1]]
        centre[axis] += sign * (target[3 + axis] + rng.uniform(*s["wall_gap"]) + thick / 2)
        centre[1 - axis] += shift
        wall = _neighbour_box(s, target, table, he, centre[0], centre[1])
        if wall is None or any(_footprint_gap(wall, b) < MIN_GAP for b in movable + out):
            continue
        out.append(wall)
    return out


def _posts(rng: np.random.Generator, s: Mapping[str, Any], board, rows) -> list[tuple[float, ...]]:
    """Two posts under the corners of one edge of board, each standing on what lies below it (or the floor),
    clear of every other body."""
    axis, sign = int(rng.integers(2)), (1.0 if rng.uniform() < 0.5 else -1.0)
    side = rng.uniform(*s["post_size"]) / 2
    bottom = board[2] - board[5]
    out = []
    for end in (-1.0, 1.0):
        centre = [board[0], board[1]]
        centre[axis] += sign * (board[3 + axis] - side)
        centre[1 - axis] += end * (board[4 - axis] - side)
        spot = (centre[0], centre[1], 0.0, side, side, 0.0, 0.0)
        below = [r[2] + r[5] for role, r in rows if role in (STATIC, SUPPORT) and r is not board
                 and r[2] + r[5] <= bottom and _footprint_gap(spot, r) < 0]
        base = max(below, default=0.0)
        if bottom - base < 0.01:
            continue
        post = (_f32(centre[0]), _f32(centre[1]), _f32((bottom + base) / 2), _f32(side), _f32(side),
                _f32((bottom - base) / 2), 0.0)
        if any(_footprint_gap(post, r) < MIN_GAP and r[2] - r[5] < bottom - 1e-4 and r[2] + r[5] > base + 1e-4
               for role, r in rows if r is not board):
            continue                      # it would meet a box, a wall or the target
        out.append(post)
    return out


def _footprint_gap(a, b) -> float:
    """The distance between two axis-aligned footprints (negative when they overlap)."""
    dx = abs(a[0] - b[0]) - a[3] - b[3]
    dy = abs(a[1] - b[1]) - a[4] - b[4]
    if dx < 0 and dy < 0:
        return max(dx, dy)
    return math.hypot(max(dx, 0.0), max(dy, 0.0))


# ---------------------------------------------------------------------------------------------
# Scenes <-> rows


def scene_from_rows(rows: list[tuple[int, tuple[float, ...]]], setup: RobotSetup) -> Scene:
    """A tampkit Scene from (role, [x, y, z, hx, hy, hz, yaw]) rows (names by role, in order)."""
    bodies = []
    count = 0
    target = support = None
    for role, row in rows:
        if role == EMPTY:
            continue
        if role == STATIC:
            name = "mount" if not any(b.name == "mount" for b in bodies) else f"static{len(bodies)}"
        elif role == SUPPORT:
            name = "table"
        elif role == TARGET:
            name = "target"
        elif role == NEIGHBOUR:
            count += 1
            name = f"neighbour{count}"
        else:
            raise ValueError(f"unknown role {role}")
        x, y, z, hx, hy, hz, yaw = (float(v) for v in row)
        orientation = (0.0, 0.0, 0.0, 1.0) if yaw == 0.0 else quat_from_euler(0.0, 0.0, yaw)
        spec = BodySpec(name, (hx, hy, hz), Pose((x, y, z), orientation), role in (TARGET, NEIGHBOUR),
                        _COLORS[role])
        bodies.append(spec)
        if role == TARGET:
            target = spec
        elif role == SUPPORT:
            support = spec
    regions: tuple[RegionSpec, ...] = ()
    if target is not None and support is not None:
        top = support.pose.position[2] + support.half_extents[2]
        regions = (RegionSpec("spot", "table", (target.pose.position[0], target.pose.position[1], top),
                              (0.001, 0.001)),)
    bindings = Bindings({}, dict(DIRECTION_OBJECTS), "+z",
                        {"pick-up": ActionBinding("pick-up", "pick", "b", "l", "d"),
                         "put-down": ActionBinding("put-down", "place", "b", "l", "d")},
                        "location", ("(in {location} {region})",), ("(at {body} {location})",))
    return Scene("sampled scene", setup.robot, tuple(bodies), regions, bindings,
                 "a sampled feasibility-dataset scene: pick the target in one of five directions")


def scene_arrays(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """The shard rows of a sampled scene: boxes (MAX_BODIES, 7) float32 and roles (MAX_BODIES,) int8."""
    boxes = np.zeros((MAX_BODIES, 7), np.float32)
    roles = np.zeros(MAX_BODIES, np.int8)
    for k, b in enumerate(scene.bodies):
        if k >= MAX_BODIES:
            raise ValueError(f"a sampled scene has at most {MAX_BODIES} bodies")
        roles[k] = (TARGET if b.name == "target" else NEIGHBOUR if b.movable
                    else SUPPORT if b.name == "table" else STATIC)
        boxes[k] = (*b.pose.position, *b.half_extents, _yaw(b.pose.orientation))
    return boxes, roles


def scene_from_arrays(boxes: np.ndarray, roles: np.ndarray, setup: RobotSetup) -> Scene:
    """Inverse of scene_arrays."""
    return scene_from_rows([(int(r), tuple(float(v) for v in row)) for r, row in zip(roles, boxes)], setup)


def _yaw(q) -> float:
    x, y, z, w = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
