"""Scene files: the geometry of a problem and its bindings to PDDL.

A scene (YAML) names the robot, the static and movable bodies, the regions on their supports, and
how PDDL and geometry meet: which PDDL objects are which bodies, which PDDL actions pick and place
and which of their parameters are the body, the location and the grasp direction. Regions are
discretised at a resolution into location objects ``<region>_<i>_<j>`` (grid offsets in steps
from the region centre along x and y) whose facts are added to the PDDL problem.

See docs/scenes.md for the format. Every fault is an InputError naming the file and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tampkit.core import limits
from tampkit.core.errors import InputError, brief
from tampkit.core.settings import build
from tampkit.safe_yaml import load_yaml
from tampkit.world.locations import GRID, Location, LocationContext, LocationsSpec, grid_locations
from tampkit.core.pose import Pose, quat_from_euler

DIRECTIONS = ("+x", "-x", "+y", "-y", "+z")
# A placed box is released this far above its support: IK reaches its target to ~1e-6 m, and a
# replay that counts any penetration (however small) as a collision should find none.
PLACE_CLEARANCE = 1e-4
ACTION_KINDS = ("pick", "place")


@dataclass(frozen=True)
class RobotSpec:
    """The robot: a URDF file (gripper included) standing at a base pose."""

    urdf: str                       # absolute path
    base_pose: Pose
    joints: tuple[str, ...]         # the controlled joints, in configuration order
    end_effector_link: str
    initial_configuration: tuple[float, ...]


@dataclass(frozen=True)
class BodySpec:
    """A box-shaped body: static (tables, pedestal, shelves) or movable."""

    name: str
    half_extents: tuple[float, float, float]
    pose: Pose
    movable: bool = False
    color: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)
    shape: str = "box"


@dataclass(frozen=True)
class RegionSpec:
    """A rectangular area on top of a support body where movable bodies may be placed.

    The support may be a movable body (stacking): center is then where the region lies while the
    support stands at its scene pose, and the region moves with the support.
    """

    name: str
    support: str
    center: tuple[float, float, float]     # z is the support's top surface
    half_extents: tuple[float, float]


@dataclass(frozen=True)
class ActionBinding:
    """Which PDDL action is a pick or a place, and which parameter is which (indices)."""

    action: str
    kind: str                      # "pick" | "place"
    body: int | str                # parameter index, or parameter name without "?"
    location: int | str
    direction: int | str | None    # None: the scene's default direction


@dataclass(frozen=True)
class Bindings:
    """How the PDDL problem and the geometry correspond."""

    objects: dict[str, str]             # PDDL object -> body name
    directions: dict[str, str]          # PDDL object -> "+x" | ... | "+z"
    default_direction: str
    actions: dict[str, ActionBinding]   # PDDL action name -> binding
    location_type: str
    location_facts: tuple[str, ...]     # templates with {location} {region}
    body_facts: tuple[str, ...]         # templates with {body} {location} {region}

    def body_of(self, pddl_object: str) -> str:
        """The body a PDDL object stands for (same name unless mapped)."""
        return self.objects.get(pddl_object, pddl_object)

    def object_of(self, body: str) -> str:
        """The PDDL object that stands for a body."""
        for obj, b in self.objects.items():
            if b == body:
                return obj
        return body


@dataclass(frozen=True)
class Scene:
    """A loaded scene file (geometry + bindings); discretise() adds the locations."""

    path: str
    robot: RobotSpec
    bodies: tuple[BodySpec, ...]
    regions: tuple[RegionSpec, ...]
    bindings: Bindings
    description: str = ""
    locations: dict[str, Any] = field(default_factory=dict)   # the scene's generator: {generator: NAME, KEY: VALUE}

    def body(self, name: str) -> BodySpec:
        """The body called name."""
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(name)

    @property
    def movable(self) -> tuple[BodySpec, ...]:
        """The movable bodies."""
        return tuple(b for b in self.bodies if b.movable)

    def region(self, name: str) -> RegionSpec:
        """The region called name."""
        for r in self.regions:
            if r.name == name:
                return r
        raise KeyError(name)


@dataclass(frozen=True)
class Discretisation:
    """The regions of a scene cut into grid locations at one resolution."""

    resolution: float
    locations: dict[str, Location]
    initial_locations: dict[str, str] = field(default_factory=dict)   # body -> location name

    generator: str = "grid"

    def placed_pose(self, scene: Scene, body: str, location: str, orientation,
                    support_pose: Pose | None = None) -> Pose:
        """The pose of body released at location (PLACE_CLEARANCE above it), keeping orientation
        unless the location has a yaw (then turned about the vertical to that yaw).

        support_pose: where the region's support stands now, when it is a movable body (the
        location moves with it); None: at its scene pose.
        """
        loc = self.locations[location]
        position = loc.position
        if support_pose is not None:
            sup = scene.body(scene.region(loc.region).support)
            position = (support_pose * sup.pose.inverse() * Pose(position)).position
        hz = scene.body(body).half_extents[2]
        q = tuple(orientation)
        if loc.yaw is not None:
            q = with_yaw(q, loc.yaw)
        return Pose((position[0], position[1], position[2] + hz + PLACE_CLEARANCE), q)


def yaw_of(q) -> float:
    """The heading of a frame's x axis about the world z axis (radians)."""
    x, y, z, w = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def with_yaw(q, yaw: float) -> tuple[float, float, float, float]:
    """q turned about the world z axis so that its heading is yaw (tilt unchanged)."""
    d = yaw - yaw_of(q)
    turn = Pose((0.0, 0.0, 0.0), quat_from_euler(0.0, 0.0, d))
    return (turn * Pose((0.0, 0.0, 0.0), tuple(q))).orientation  # type: ignore[return-value]


def region_grid(region: RegionSpec, resolution: float) -> list[Location]:
    """Grid locations of a region (the `grid` generator): (2*floor(L/2/s)+1) per side, centred on the region."""
    return grid_locations(LocationContext(region, resolution, 0, GRID.settings()))


def discretise(scene: Scene, resolution: float, generator: LocationsSpec | None = None,
               settings: Any = None, seed: int = 0) -> Discretisation:
    """Cut every region into locations with a placement generator (default: the grid at resolution);
    each movable body starts at the location nearest to it (and nearest to its yaw)."""
    if not (isinstance(resolution, (int, float)) and resolution > 0):
        raise InputError(f"resolution must be a positive number of metres, got {resolution!r}",
                         source="resolution")
    gen = generator or GRID
    merged = build(gen.settings, settings, f"locations.{gen.name}")
    contexts = [LocationContext(region, float(resolution), int(seed), merged) for region in scene.regions]
    why = f"resolution={resolution:g} m over {len(contexts)} region(s)" if gen is GRID else f"generator {gen.name!r}"
    if gen.count is not None:
        limits.sizes().refuse_locations(sum(gen.count(c) for c in contexts), why)
    locations: dict[str, Location] = {}
    for ctx in contexts:
        limits.check("discretising the regions")
        for loc in _generated(gen, ctx):
            _check_location(loc, gen.name, ctx.region.name)
            if loc.name in locations:
                raise InputError(f"placement generator {gen.name!r} named two locations {loc.name!r}",
                                 source=f"locations.{gen.name}")
            locations[loc.name] = loc
        limits.sizes().refuse_locations(len(locations), why)   # a plugin's generator without count()
    initial: dict[str, str] = {}
    for body in scene.movable:
        region = _region_containing(scene, body)
        if region is None:
            continue
        grid = [loc for loc in locations.values() if loc.region == region.name]
        if not grid:
            raise InputError(f"region {region.name!r} has no locations (generator {gen.name!r})", source=scene.path)
        x, y = body.pose.position[0], body.pose.position[1]
        yaw = yaw_of(body.pose.orientation)

        def gap(l: Location) -> tuple:
            turn = 0.0 if l.yaw is None else abs(math.remainder(l.yaw - yaw, 2 * math.pi))
            return ((l.position[0] - x) ** 2 + (l.position[1] - y) ** 2, turn, l.name)

        initial[body.name] = min(grid, key=gap).name
    return Discretisation(float(resolution), locations, initial, gen.name)


def _generated(gen: LocationsSpec, ctx: LocationContext) -> list:
    """What a generator returns for one region, as a list; a generator that fails or returns no
    sequence is bad input naming it (a plugin's bug must not end in a traceback)."""
    from tampkit.core.errors import TampkitError

    key = f"locations.{gen.name}"
    try:
        out = gen.generate(ctx)
        return list(out)
    except TampkitError:
        raise                     # its own InputError, or a limit: already says what is wrong
    except Exception as exc:      # noqa: BLE001 - any fault of a plugin's code
        raise InputError(f"placement generator {gen.name!r} failed on region {ctx.region.name!r}: "
                         f"{type(exc).__name__}: {brief(str(exc))}", source=key) from None


def _check_location(loc: Any, generator: str, region: str) -> None:
    """Refuse, naming the generator, a location that no placement can use: not a Location, a
    non-finite position or yaw (NaN would reach the PDDL problem as a location nothing can reach,
    and the search would end in "no plan" with no cause named)."""
    key = f"locations.{generator}"
    if not isinstance(loc, Location):
        raise InputError(f"placement generator {generator!r} returned {brief(loc)} for region {region!r}, "
                         "not a tampkit.world.locations.Location", source=key)
    pos = loc.position
    if not (isinstance(pos, (tuple, list)) and len(pos) == 3
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in pos)):
        raise InputError(f"placement generator {generator!r} returned location {brief(loc.name)} in region "
                         f"{region!r} at position {brief(pos)}: expected 3 finite numbers", source=key)
    if loc.yaw is not None and not (isinstance(loc.yaw, (int, float)) and math.isfinite(loc.yaw)):
        raise InputError(f"placement generator {generator!r} returned location {brief(loc.name)} in region "
                         f"{region!r} with yaw {brief(loc.yaw)}: expected a finite angle or none", source=key)
    if not isinstance(loc.name, str) or not loc.name:
        raise InputError(f"placement generator {generator!r} returned a location without a name in region "
                         f"{region!r}", source=key)


STANDING_GAP = 0.01     # metres: a body stands in a region whose surface is this close to its bottom


def _region_containing(scene: Scene, body: BodySpec) -> RegionSpec | None:
    """The region a body stands in: its centre above the region, its bottom on the region's surface.

    Of several (a region on a box inside a region on the table), the surface nearest its bottom.
    """
    x, y, _ = body.pose.position
    bottom = body.pose.position[2] - _vertical_half_extent(body)
    best = None
    for region in scene.regions:
        if region.support == body.name:
            continue
        cx, cy, cz = region.center
        hx, hy = region.half_extents
        if abs(x - cx) <= hx + 1e-9 and abs(y - cy) <= hy + 1e-9 and abs(bottom - cz) <= STANDING_GAP:
            if best is None or abs(bottom - cz) < abs(bottom - best.center[2]):
                best = region
    return best


def _vertical_half_extent(body: BodySpec) -> float:
    """Half the height of a (possibly rotated) box: its world-aligned half extent along z."""
    x, y, z, w = body.pose.orientation
    row = (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y))
    return sum(abs(r) * h for r, h in zip(row, body.half_extents))


def initial_facts(scene: Scene, disc: Discretisation) -> dict[str, list[str]]:
    """The PDDL facts the discretisation adds to the initial state, "(pred a b)", by template key."""
    b = scene.bindings
    facts: dict[str, list[str]] = {}
    for k, t in enumerate(b.location_facts):
        facts[f"bindings.location_facts[{k}]"] = [t.format(location=loc.name, region=loc.region)
                                                   for loc in disc.locations.values()]
    for k, t in enumerate(b.body_facts):
        facts[f"bindings.body_facts[{k}]"] = [
            t.format(body=b.object_of(body), location=lname, region=disc.locations[lname].region)
            for body, lname in sorted(disc.initial_locations.items())]
    return facts


# ---------------------------------------------------------------------------------------------
# Loading and validation


class _Reader:
    """Typed access to a YAML mapping whose faults name the file and the key path."""

    def __init__(self, path: str):
        self.path = path

    def fail(self, key: str, message: str) -> InputError:
        return InputError(f"{key}: {message}", source=self.path)

    def mapping(self, value: Any, key: str) -> dict:
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a mapping, got {type(value).__name__}")
        return value

    def require(self, data: dict, key: str, where: str) -> Any:
        if key not in data:
            raise self.fail(f"{where}.{key}" if where else key, "missing")
        return data[key]

    def unknown(self, data: dict, allowed: set[str], where: str) -> None:
        extra = sorted(set(data) - allowed, key=str)     # YAML keys may be numbers or null too
        if extra:
            import difflib

            close = difflib.get_close_matches(str(extra[0]), sorted(allowed), n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            name = extra[0] if isinstance(extra[0], str) and len(extra[0]) <= 80 else brief(extra[0])
            raise self.fail(f"{where}.{name}" if where else name,
                            f"unknown key ({hint}expected one of: {', '.join(sorted(allowed))})")

    def numbers(self, value: Any, n: int, key: str, positive: bool = False,
                within: tuple[float, float] | None = None) -> tuple[float, ...]:
        """n finite numbers (YAML's .inf and .nan are numbers too, and would reach pybullet and the
        planner); positive: all > 0; within: all in [lo, hi]."""
        if not isinstance(value, (list, tuple)) or len(value) != n or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            raise self.fail(key, f"expected a list of {n} numbers, got {brief(value)}")
        if not all(math.isfinite(v) for v in value):
            raise self.fail(key, f"expected finite numbers, got {brief(value)}")
        if positive and not all(v > 0 for v in value):
            raise self.fail(key, f"expected positive numbers, got {brief(value)}")
        if within is not None and not all(within[0] <= v <= within[1] for v in value):
            raise self.fail(key, f"expected numbers from {within[0]:g} to {within[1]:g}, got {brief(value)}")
        return tuple(float(v) for v in value)

    def string(self, value: Any, key: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(key, f"expected a non-empty string, got {brief(value)}")
        return value

    def orientation(self, data: dict, key: str) -> tuple[float, float, float, float]:
        if "orientation" in data and "rpy" in data:
            raise self.fail(key, "give either orientation (quaternion) or rpy, not both")
        if "rpy" in data:
            r = self.numbers(data["rpy"], 3, f"{key}.rpy")
            return quat_from_euler(*r)
        if "orientation" in data:
            q = self.numbers(data["orientation"], 4, f"{key}.orientation")
            norm = math.sqrt(sum(v * v for v in q))
            if norm < 1e-9:
                raise self.fail(f"{key}.orientation", "quaternion has zero length")
            return tuple(v / norm for v in q)  # type: ignore[return-value]
        return (0.0, 0.0, 0.0, 1.0)


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file."""
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise InputError("scene file not found", source=src)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the scene file ({exc})", source=src) from None
    data = load_yaml(text, src)          # refuses alias bombs before they are expanded
    rd = _Reader(src)
    data = rd.mapping(data, "(top level)")
    rd.unknown(data, {"description", "robot", "bodies", "regions", "bindings", "locations"}, "")
    robot = _load_robot(rd, rd.mapping(rd.require(data, "robot", ""), "robot"), path.parent)
    bodies_raw = rd.require(data, "bodies", "")
    if not isinstance(bodies_raw, list):
        raise rd.fail("bodies", "expected a list of bodies")
    bodies = tuple(_load_body(rd, b, f"bodies[{i}]") for i, b in enumerate(bodies_raw))
    # names in a dict, not a list: a scene of 100,000 boxes loads in seconds, not minutes
    by_name: dict[str, BodySpec] = {}
    for i, b in enumerate(bodies):
        if b.name in by_name:
            raise rd.fail(f"bodies[{i}].name", f"duplicate body name {brief(b.name)}")
        by_name[b.name] = b
    regions_raw = data.get("regions", []) or []
    if not isinstance(regions_raw, list):
        raise rd.fail("regions", "expected a list of regions")
    regions = tuple(_load_region(rd, r, f"regions[{i}]", by_name) for i, r in enumerate(regions_raw))
    rnames: set[str] = set()
    for i, r in enumerate(regions):
        if r.name in rnames or r.name in by_name:
            raise rd.fail(f"regions[{i}].name", f"duplicate name {brief(r.name)}")
        rnames.add(r.name)
    bindings = _load_bindings(rd, rd.mapping(rd.require(data, "bindings", ""), "bindings"), by_name)
    desc = data.get("description", "")
    if desc is not None and not isinstance(desc, str):
        raise rd.fail("description", f"expected text, got {type(desc).__name__}")
    locations = rd.mapping(data.get("locations", {}) or {}, "locations")
    if locations and not isinstance(locations.get("generator"), str):
        raise rd.fail("locations.generator", "missing: name the placement generator (grid, sampled, "
                      "or one a plugin registers; `tampkit plugins` lists them)")
    return Scene(src, robot, bodies, regions, bindings, str(desc or ""), dict(locations))


def _load_robot(rd: _Reader, data: dict, base_dir: Path) -> RobotSpec:
    from tampkit.world import robots

    rd.unknown(data, {"urdf", "base_position", "base_orientation", "base_rpy", "joints",
                      "end_effector_link", "initial_configuration"}, "robot")
    urdf_name = rd.string(rd.require(data, "urdf", "robot"), "robot.urdf")
    known = robots.known_robot(urdf_name)
    if known is not None:
        urdf, defaults = known.urdf, known
    else:
        p = Path(urdf_name)
        p = p if p.is_absolute() else (base_dir / p)
        if not p.is_file():
            raise rd.fail("robot.urdf", f"no shipped robot and no file called {brief(urdf_name, 300)} "
                          f"(shipped: {', '.join(robots.ROBOTS)})")
        urdf, defaults = str(p.resolve()), None
        fault = robots.urdf_bound_fault(p)      # before pybullet, which may take minutes or crash on it
        if fault is not None:
            raise rd.fail("robot.urdf", f"{brief(urdf, 300)}: {fault}")
    base_pos = rd.numbers(data.get("base_position", [0, 0, 0]), 3, "robot.base_position")
    if "base_rpy" in data:
        base_q = quat_from_euler(*rd.numbers(data["base_rpy"], 3, "robot.base_rpy"))
    else:
        base_q = rd.numbers(data.get("base_orientation", [0, 0, 0, 1]), 4, "robot.base_orientation")
        norm = math.sqrt(sum(v * v for v in base_q))
        if norm < 1e-9:
            raise rd.fail("robot.base_orientation", "quaternion has zero length")
        base_q = tuple(v / norm for v in base_q)
    joints = data.get("joints", list(defaults.joints) if defaults else None)
    if not isinstance(joints, list) or not joints or not all(isinstance(j, str) for j in joints):
        raise rd.fail("robot.joints", "expected a list of joint names")
    ee = data.get("end_effector_link", defaults.end_effector_link if defaults else None)
    ee = rd.string(ee, "robot.end_effector_link")
    q0 = data.get("initial_configuration",
                  list(defaults.home_configuration) if defaults else None)
    q0 = rd.numbers(q0, len(joints), "robot.initial_configuration")
    return RobotSpec(urdf, Pose(base_pos, base_q), tuple(joints), ee, q0)  # type: ignore[arg-type]


def _load_body(rd: _Reader, data: Any, key: str) -> BodySpec:
    data = rd.mapping(data, key)
    rd.unknown(data, {"name", "shape", "half_extents", "size", "position", "orientation", "rpy",
                      "movable", "color"}, key)
    name = rd.string(rd.require(data, "name", key), f"{key}.name")
    shape = data.get("shape", "box")
    if shape != "box":
        raise rd.fail(f"{key}.shape", f"unsupported shape {brief(shape)} (supported: box)")
    if "size" in data and "half_extents" in data:
        raise rd.fail(key, "give either size or half_extents, not both")
    if "size" in data:
        he = tuple(v / 2 for v in rd.numbers(data["size"], 3, f"{key}.size", positive=True))
    else:
        he = rd.numbers(rd.require(data, "half_extents", key), 3, f"{key}.half_extents", positive=True)
    pos = rd.numbers(rd.require(data, "position", key), 3, f"{key}.position")
    q = rd.orientation(data, key)
    movable = data.get("movable", False)
    if not isinstance(movable, bool):
        raise rd.fail(f"{key}.movable", f"expected true or false, got {brief(movable)}")
    color = data.get("color", [0.6, 0.6, 0.6, 1.0])
    if isinstance(color, list) and len(color) == 3:
        color = [*color, 1.0]
    color = rd.numbers(color, 4, f"{key}.color", within=(0.0, 1.0))     # RGBA, as pybullet takes it
    return BodySpec(name, he, Pose(pos, q), movable, color, shape)  # type: ignore[arg-type]


def _load_region(rd: _Reader, data: Any, key: str, bodies: dict[str, BodySpec]) -> RegionSpec:
    data = rd.mapping(data, key)
    rd.unknown(data, {"name", "support", "center", "half_extents", "size"}, key)
    name = rd.string(rd.require(data, "name", key), f"{key}.name")
    support = rd.string(rd.require(data, "support", key), f"{key}.support")
    sup = bodies.get(support)
    if sup is None:
        raise rd.fail(f"{key}.support", f"no body called {brief(support)}")
    if "size" in data:
        he = tuple(v / 2 for v in rd.numbers(data["size"], 2, f"{key}.size", positive=True))
    else:
        he = rd.numbers(rd.require(data, "half_extents", key), 2, f"{key}.half_extents", positive=True)
    c = data.get("center", list(sup.pose.position[:2]))     # default: centred on the support
    c = rd.numbers(c, 2, f"{key}.center")
    top = sup.pose.position[2] + sup.half_extents[2]
    return RegionSpec(name, support, (c[0], c[1], top), he)  # type: ignore[arg-type]


def _load_bindings(rd: _Reader, data: dict, bodies: dict[str, BodySpec]) -> Bindings:
    rd.unknown(data, {"objects", "directions", "default_direction", "actions", "location_type",
                      "location_facts", "body_facts"}, "bindings")
    body_names = set(bodies)
    objects_raw = data.get("objects", {}) or {}
    rd.mapping(objects_raw, "bindings.objects")
    objects: dict[str, str] = {}
    for obj, body in objects_raw.items():
        if not isinstance(body, str):
            raise rd.fail(f"bindings.objects.{obj}", f"expected a body name, got {brief(body)}")
        if body not in body_names:
            raise rd.fail(f"bindings.objects.{obj}", f"no body called {brief(body)}")
        objects[str(obj)] = str(body)
    directions_raw = data.get("directions", {}) or {}
    rd.mapping(directions_raw, "bindings.directions")
    directions: dict[str, str] = {}
    for obj, d in directions_raw.items():
        if not isinstance(d, str) or d not in DIRECTIONS:
            raise rd.fail(f"bindings.directions.{obj}",
                          f"unknown direction {brief(d)} (expected one of {', '.join(DIRECTIONS)})")
        directions[str(obj)] = d
    default_direction = data.get("default_direction", "+z")
    if default_direction not in DIRECTIONS:
        raise rd.fail("bindings.default_direction",
                      f"unknown direction {brief(default_direction)} (expected one of {', '.join(DIRECTIONS)})")
    actions_raw = rd.mapping(rd.require(data, "actions", "bindings"), "bindings.actions")
    actions: dict[str, ActionBinding] = {}
    for name, spec in actions_raw.items():
        key = f"bindings.actions.{name}"
        spec = rd.mapping(spec, key)
        rd.unknown(spec, {"kind", "body", "location", "direction"}, key)
        kind = spec.get("kind")
        if not isinstance(kind, str) or kind not in ACTION_KINDS:
            raise rd.fail(f"{key}.kind", f"expected one of {', '.join(ACTION_KINDS)}, got {brief(kind)}")
        idx = {}
        for part in ("body", "location", "direction"):
            v = spec.get(part)
            if v is None and part == "direction":
                idx[part] = None
                continue
            if not isinstance(v, (int, str)) or isinstance(v, bool):
                raise rd.fail(f"{key}.{part}", "expected a parameter index or name")
            idx[part] = v
        actions[str(name)] = ActionBinding(str(name), kind, idx["body"], idx["location"],  # type: ignore[arg-type]
                                           idx["direction"])
    loc_type = rd.string(data.get("location_type", "location"), "bindings.location_type")

    def templates(key: str, allowed: set[str]) -> tuple[str, ...]:
        raw = data.get(key, []) or []
        if not isinstance(raw, list) or not all(isinstance(t, str) for t in raw):
            raise rd.fail(f"bindings.{key}", "expected a list of fact templates like \"(at {body} {location})\"")
        for i, t in enumerate(raw):
            if not (t.strip().startswith("(") and t.strip().endswith(")")) or t.count("(") != t.count(")"):
                raise rd.fail(f"bindings.{key}[{i}]", f"expected one fact in parentheses, got {brief(t)}")
            try:
                t.format(**{k: "x" for k in allowed})
            except (KeyError, IndexError, ValueError, AttributeError) as exc:
                raise rd.fail(f"bindings.{key}[{i}]",
                              f"bad template {brief(t)} ({exc}); placeholders: {', '.join(sorted(allowed))}") from None
        return tuple(raw)

    return Bindings(objects, directions, default_direction, actions, loc_type,
                    templates("location_facts", {"location", "region"}),
                    templates("body_facts", {"body", "location", "region"}))


# ---------------------------------------------------------------------------------------------
# Writing


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """The scene-file form of a Scene: `load_scene` reads it back to an equal scene."""
    from tampkit.world import robots

    r = scene.robot
    shipped = next((name for name, m in robots.ROBOTS.items() if Path(m.urdf) == Path(r.urdf)), None)
    b = scene.bindings

    def param(v):
        return v if isinstance(v, (int, str)) or v is None else str(v)

    return {
        "description": scene.description,
        "robot": {"urdf": shipped or r.urdf, "base_position": list(r.base_pose.position),
                  "base_orientation": list(r.base_pose.orientation), "joints": list(r.joints),
                  "end_effector_link": r.end_effector_link,
                  "initial_configuration": list(r.initial_configuration)},
        "bodies": [{"name": x.name, "half_extents": list(x.half_extents), "position": list(x.pose.position),
                    "orientation": list(x.pose.orientation), "movable": x.movable, "color": list(x.color)}
                   for x in scene.bodies],
        "regions": [{"name": g.name, "support": g.support, "center": list(g.center[:2]),
                     "half_extents": list(g.half_extents)} for g in scene.regions],
        **({"locations": dict(scene.locations)} if scene.locations else {}),
        "bindings": {"objects": dict(b.objects), "directions": dict(b.directions),
                     "default_direction": b.default_direction,
                     "actions": {n: {"kind": a.kind, "body": param(a.body), "location": param(a.location),
                                     **({"direction": param(a.direction)} if a.direction is not None else {})}
                                 for n, a in b.actions.items()},
                     "location_type": b.location_type, "location_facts": list(b.location_facts),
                     "body_facts": list(b.body_facts)},
    }


def scene_yaml(scene: Scene) -> str:
    """A scene file's text for a Scene (see scene_to_dict)."""
    return yaml.safe_dump(scene_to_dict(scene), sort_keys=False, default_flow_style=None, width=110)
