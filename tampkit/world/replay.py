"""The plan document's geometry: write its "scene" part, read a document, and rebuild and replay a plan from it alone.

`check_plan_document` is the independent geometric check of a returned plan: it uses nothing but
the document and plain pybullet (no tampkit World, no scene file), and a different collision query
than the planner (pairwise `getClosestPoints` instead of Bullet's collision pass), so a plan that
passes it is checkable by anyone with the URDF file and pybullet. The rules are those of
docs/motion.md: shapes collide when they penetrate deeper than `tolerance`; links joined by a
joint (parent and child) and links rigidly joined by fixed joints never count; a carried body
never collides with the hand (the end-effector link and the links rigidly attached to it).

It holds a plan to physics whatever made it (a checker plugin may answer anything): a body moves
only in the hand, and only along with it; a pick ends with the tool at the body in a grasp the
gripper can make; a place releases the body at the step's target; each step starts where the one
before ended. See docs/reliability.md#the-final-check-of-a-plan.
"""

from __future__ import annotations

import io
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from tampkit.world.bullet import pb

from tampkit.core import limits
from tampkit.core.errors import InputError, TampkitError, brief
from tampkit.io import read_json, write_atomic
from tampkit.core.pose import Pose
from tampkit.world.tolerances import HOLD_ANGLE as _HOLD_ANGLE
from tampkit.world.tolerances import HOLD_POSITION as _HOLD_POSITION
from tampkit.world.tolerances import MAX_WAYPOINT_STEP, REPLAY_TOLERANCE, length

_JOINT_TOLERANCE = 1e-6      # radians: continuity and limits of waypoints
# a grasp direction is the face of the box the hand comes from, in the box's frame (docs/motion.md)
_FACES = {"+x": (0, 1.0), "-x": (0, -1.0), "+y": (1, 1.0), "-y": (1, -1.0), "+z": (2, 1.0)}
SUPPORT_GAP = 2e-3           # metres: a released body rests on another when its bottom is this close above its top


def robot_document(robot) -> dict:
    """The plan document's "scene.robot" part for a tampkit RobotSpec."""
    return {"urdf": str(Path(robot.urdf).resolve()),
            "base_position": [float(v) for v in robot.base_pose.position],
            "base_orientation": [float(v) for v in robot.base_pose.orientation],
            "joints": list(robot.joints), "end_effector_link": robot.end_effector_link,
            "initial_configuration": [float(v) for v in robot.initial_configuration]}


def body_document(body) -> dict:
    """One entry of the plan document's "scene.bodies" for a tampkit BodySpec."""
    return {"name": body.name, "shape": body.shape, "half_extents": [float(v) for v in body.half_extents],
            "position": [float(v) for v in body.pose.position],
            "orientation": [float(v) for v in body.pose.orientation],
            "movable": bool(body.movable), "color": [float(v) for v in body.color]}


def scene_document(scene) -> dict:
    """The plan document's "scene" part for a tampkit Scene: robot, every body, every region."""
    return {
        "robot": robot_document(scene.robot),
        "bodies": [body_document(b) for b in scene.bodies],
        "regions": [{"name": g.name, "support": g.support, "center": [float(v) for v in g.center],
                     "half_extents": [float(g.half_extents[0]), float(g.half_extents[1]), 0.0]}
                    for g in scene.regions],
    }


# Bounds of `tampkit replay` and `tampkit view`: what they read (checked before the JSON Schema,
# whose validation is the slow part of reading) and how long they may take. A plan the solver
# makes has a few hundred waypoints a step; the bounds leave room for long plans while refusing a
# document whose replay or timeline would take hours and gigabytes.
MAX_DOCUMENT_BYTES = 64 * 2**20
MAX_WAYPOINTS = 20_000             # over the whole plan; a step without a trajectory counts as one
TIME_LIMIT = 60.0                  # seconds: replay's dense check, view's preparation of the page

SCHEMA_FILE = Path(__file__).with_name("plan_document.schema.json")


def plan_document_schema() -> dict:
    """The plan document's JSON Schema (shipped in the package: tampkit/world/plan_document.schema.json)."""
    return json.loads(SCHEMA_FILE.read_text())


def _schema_fault(doc: Any, src: str) -> InputError | None:
    """The first place where doc breaks the JSON Schema, as an InputError naming the key."""
    import jsonschema

    validator = jsonschema.Draft202012Validator(plan_document_schema())
    # best_match descends into oneOf alternatives: the key at fault, not the union that failed
    e = jsonschema.exceptions.best_match(validator.iter_errors(doc))
    if e is None:
        return None
    key = "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in e.absolute_path).lstrip(".") or "(top level)"
    msg = e.message if len(e.message) < 160 else e.message[:157] + "..."
    return InputError(f"{key}: {msg} (the plan document's schema: tampkit/world/{SCHEMA_FILE.name})", source=src)


def load_plan_document(path: str | os.PathLike, require_plan: bool = False,
                       max_waypoints: int = MAX_WAYPOINTS) -> dict:
    """Read a plan document (JSON, as `tampkit solve --json` writes it), validated against its JSON Schema.

    require_plan: also refuse a document without a solved geometric plan (what replay and view need).
    A file over MAX_DOCUMENT_BYTES or a plan over max_waypoints is refused before it is validated.
    Faults are InputErrors naming the file and key.
    """
    src = str(path)
    p = Path(path)
    if not p.is_file():
        raise InputError("plan document not found", source=src)
    try:
        size = p.stat().st_size
    except OSError as exc:
        raise InputError(f"cannot read the plan document ({exc.strerror or exc})", source=src) from None
    if size > MAX_DOCUMENT_BYTES:
        raise InputError(f"is {size / 2**20:.1f} MB, more than the {MAX_DOCUMENT_BYTES // 2**20} MB a plan "
                         "document may have", source=src)
    doc = read_json(p, "plan document")
    count = waypoint_count(doc)
    if count > max_waypoints:
        raise InputError(f"plan: {count:,} waypoints, more than the {max_waypoints:,} that replay and view take "
                         "(--max-waypoints N raises the limit; each waypoint is replayed densely)", source=src)
    fault = _schema_fault(doc, src)
    if fault is not None:
        raise fault
    if require_plan:
        if not doc["solved"]:
            raise InputError(f"the document holds no plan: the solve found none ({doc.get('reason') or 'no reason given'})",
                             source=src)
        if "scene" not in doc:
            raise InputError("a symbolic plan (no scene): there is no geometry to replay", source=src)
    if "scene" in doc:
        validate_plan_document(doc, src)
        check_urdf(doc["scene"]["robot"]["urdf"], src)
    return doc


def waypoint_count(doc: Any) -> int:
    """The waypoints of a plan document's plan (a step without a trajectory counts as one); any JSON value."""
    plan = doc.get("plan") if isinstance(doc, dict) else None
    if not isinstance(plan, list):
        return 0
    return sum(max(1, len(s["trajectory"])) if isinstance(s, dict) and isinstance(s.get("trajectory"), list)
               else 1 for s in plan)


def open_plan_document(path: str | os.PathLike, max_waypoints: int = MAX_WAYPOINTS) -> dict:
    """The plan document that `tampkit replay` and `tampkit view` use, with every check both make.

    On top of load_plan_document(require_plan=True), every waypoint must be inside the robot's
    joint limits and within MAX_WAYPOINT_STEP of the one before (what the replay checks first):
    a document that breaks them is bad input for both commands, and neither interpolates it.
    """
    src = str(path)
    doc = load_plan_document(path, require_plan=True, max_waypoints=max_waypoints)
    faults = [f for fs in _waypoint_faults(doc, _joint_limits(doc, src)).values() for f in fs]
    if faults:
        more = f" (and {len(faults) - 1} more)" if len(faults) > 1 else ""
        raise InputError(faults[0] + more, source=src)
    return doc


def _joint_limits(doc: dict, src: str):
    """The robot's controlled joints' limits and its start configuration (what _waypoint_faults reads),
    from the URDF alone: a client with only the robot in it."""
    from types import SimpleNamespace

    robot = doc["scene"]["robot"]
    c = pb.connect(pb.DIRECT)
    if c < 0:
        raise TampkitError("pybullet could not open a physics client")
    try:
        try:
            body = pb.loadURDF(robot["urdf"], useFixedBase=True, physicsClientId=c)
        except pb.error:
            raise InputError(f"scene.robot.urdf: pybullet cannot load {brief(robot['urdf'])} as a robot",
                             source=src) from None
        limits_of = {}
        for j in range(pb.getNumJoints(body, physicsClientId=c)):
            info = pb.getJointInfo(body, j, physicsClientId=c)
            limits_of[info[1].decode()] = (info[8], info[9]) if info[9] >= info[8] else (-math.inf, math.inf)
    finally:
        pb.disconnect(physicsClientId=c)
    for n in robot["joints"]:
        if n not in limits_of:
            raise InputError(f"scene.robot.joints: the URDF has no joint {brief(n)}", source=src)
    return SimpleNamespace(lower=[limits_of[n][0] for n in robot["joints"]],
                           upper=[limits_of[n][1] for n in robot["joints"]],
                           initial=[float(v) for v in robot["initial_configuration"]])


def check_urdf(path: str, src: str) -> None:
    """Refuse, as bad input naming scene.robot.urdf, a robot file that is missing or not a URDF (an XML <robot>).

    pybullet answers any other file with a bare "Cannot load URDF file" (a text file, an image,
    a mesh); this says which key and what the file is instead. Only the first element is read.
    """
    import xml.etree.ElementTree as ET

    key = "scene.robot.urdf"
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{key}: no file {brief(path, 300)}", source=src)
    try:
        with p.open("rb") as f:
            _, root = next(ET.iterparse(f, events=("start",)))
    except (ET.ParseError, StopIteration, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"{key}: {brief(path, 300)} is not a URDF file (not XML: {brief(str(exc))})", source=src) from None
    except OSError as exc:
        raise InputError(f"{key}: cannot read {brief(path, 300)} ({exc.strerror or exc})", source=src) from None
    if root.tag != "robot":
        raise InputError(f"{key}: {brief(path, 300)} is not a URDF file (its XML root is <{root.tag[:40]}>, "
                         "not <robot>)", source=src)
    from tampkit.world.robots import urdf_bound_fault

    fault = urdf_bound_fault(p)          # before pybullet, which may take minutes or crash on it
    if fault is not None:
        raise InputError(f"{key}: {brief(path, 300)}: {fault}", source=src)


def _numbers(value: Any, n: int | None, key: str, src: str, positive: bool = False) -> None:
    ok = (isinstance(value, list) and (n is None or len(value) == n)
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value))
    if ok and positive:
        ok = all(v > 0 for v in value)
    if not ok:
        what = f"{n} " if n is not None else ""
        finite = "finite " if isinstance(value, list) and any(
            isinstance(v, float) and not math.isfinite(v) for v in value) else ""
        raise InputError(f"{key}: expected a list of {what}{'positive ' if positive else ''}{finite}numbers, "
                         f"got {brief(value)}", source=src)


def _quaternion(value: Any, key: str, src: str) -> None:
    _numbers(value, 4, key, src)
    if math.sqrt(sum(v * v for v in value)) < 1e-9:       # pybullet would turn it into NaN poses
        raise InputError(f"{key}: quaternion has zero length", source=src)


def validate_plan_document(doc: Any, src: str = "plan document") -> None:
    """Check the shape of a plan document (scene and plan); InputError naming the key otherwise."""
    if not isinstance(doc, dict):
        raise InputError("expected a JSON object with 'scene' and 'plan'", source=src)
    for key, kind in (("scene", dict), ("plan", list)):
        if not isinstance(doc.get(key), kind):
            raise InputError(f"{key}: missing or not a{'n object' if kind is dict else ' list'}", source=src)
    scene = doc["scene"]
    robot = scene.get("robot")
    if not isinstance(robot, dict):
        raise InputError("scene.robot: missing or not an object", source=src)
    for key in ("urdf", "end_effector_link"):
        if not isinstance(robot.get(key), str) or not robot.get(key):
            raise InputError(f"scene.robot.{key}: expected a string", source=src)
    _numbers(robot.get("base_position"), 3, "scene.robot.base_position", src)
    _quaternion(robot.get("base_orientation"), "scene.robot.base_orientation", src)
    joints = robot.get("joints")
    if not isinstance(joints, list) or not joints or not all(isinstance(j, str) for j in joints):
        raise InputError("scene.robot.joints: expected a list of joint names", source=src)
    n = len(joints)
    _numbers(robot.get("initial_configuration"), n, "scene.robot.initial_configuration", src)
    bodies = scene.get("bodies")
    if not isinstance(bodies, list):
        raise InputError("scene.bodies: missing or not a list", source=src)
    for k, body in enumerate(bodies):
        where = f"scene.bodies[{k}]"
        if not isinstance(body, dict):
            raise InputError(f"{where}: expected an object", source=src)
        if not isinstance(body.get("name"), str) or not body["name"]:
            raise InputError(f"{where}.name: expected a string", source=src)
        if body.get("shape", "box") != "box":
            raise InputError(f"{where}.shape: only boxes are supported", source=src)
        _numbers(body.get("half_extents"), 3, f"{where}.half_extents", src, positive=True)
        _numbers(body.get("position"), 3, f"{where}.position", src)
        if "orientation" in body:
            _quaternion(body["orientation"], f"{where}.orientation", src)
        if body.get("color") is not None:
            _numbers(body["color"], None, f"{where}.color", src)
            if not 3 <= len(body["color"]) <= 4 or not all(0 <= v <= 1 for v in body["color"]):
                raise InputError(f"{where}.color: expected 3 or 4 numbers from 0 to 1 (RGBA), got "
                                 f"{brief(body['color'])}", source=src)
        if not isinstance(body.get("movable", False), bool):
            raise InputError(f"{where}.movable: expected true or false, got {brief(body['movable'])}", source=src)
    names = {b["name"] for b in bodies}
    for i, step in enumerate(doc["plan"]):
        where = f"plan[{i}]"
        if not isinstance(step, dict):
            raise InputError(f"{where}: expected an object", source=src)
        for key in ("action", "body", "attached"):
            if step.get(key) is not None and not isinstance(step[key], str):
                raise InputError(f"{where}.{key}: expected a string, got {brief(step[key])}", source=src)
        traj = step.get("trajectory") or []
        if not isinstance(traj, list):
            raise InputError(f"{where}.trajectory: expected a list of configurations", source=src)
        for j, q in enumerate(traj):
            _numbers(q, n, f"{where}.trajectory[{j}]", src)
        held = step.get("attached")
        if held is not None and held not in names:
            raise InputError(f"{where}.attached: no body called {brief(held)}", source=src)
        grasp = step.get("grasp")
        if grasp is not None:
            if not isinstance(grasp, dict):
                raise InputError(f"{where}.grasp: expected {{position: [3], orientation: [4]}}", source=src)
            _numbers(grasp.get("position"), 3, f"{where}.grasp.position", src)
            _quaternion(grasp.get("orientation"), f"{where}.grasp.orientation", src)
        elif held is not None:
            raise InputError(f"{where}.grasp: a step that carries {held} needs its grasp", source=src)
        target = step.get("target")
        if target is not None:
            if not isinstance(target, dict):
                raise InputError(f"{where}.target: expected {{position: [3], orientation: [4]}}", source=src)
            _numbers(target.get("position"), 3, f"{where}.target.position", src)
            _quaternion(target.get("orientation"), f"{where}.target.orientation", src)


class _Rebuilt:
    """A plan document's scene rebuilt in a fresh pybullet client."""

    def __init__(self, doc: dict, mode: int = pb.DIRECT, source: str = "plan document"):
        validate_plan_document(doc, source)        # every key used below is then present and well-typed
        check_urdf(doc["scene"]["robot"]["urdf"], source)
        scene = doc["scene"]
        robot = scene["robot"]
        self.client = pb.connect(mode)
        if self.client < 0:
            raise TampkitError("pybullet could not open a physics client"
                               + (" with a GUI window" if mode == pb.GUI else ""))
        c = self.client
        try:
            urdf = robot["urdf"]
            try:
                self.robot = pb.loadURDF(urdf, robot["base_position"], robot["base_orientation"], useFixedBase=True,
                                         physicsClientId=c)
            except pb.error:          # XML with a <robot> root that pybullet still cannot build
                raise InputError(f"scene.robot.urdf: pybullet cannot load {brief(urdf)} as a robot",
                                 source=source) from None
            joints, links, parent, fixed, lower, upper = {}, {}, {}, {}, {}, {}
            links[pb.getBodyInfo(self.robot, physicsClientId=c)[0].decode()] = -1
            for j in range(pb.getNumJoints(self.robot, physicsClientId=c)):
                info = pb.getJointInfo(self.robot, j, physicsClientId=c)
                joints[info[1].decode()] = j
                links[info[12].decode()] = j
                parent[j], fixed[j] = info[16], info[2] == pb.JOINT_FIXED
                lower[j], upper[j] = (info[8], info[9]) if info[9] >= info[8] else (-math.inf, math.inf)
            names = robot["joints"]
            for n in names:
                if n not in joints:
                    raise InputError(f"scene.robot.joints: the URDF has no joint {brief(n)}", source=source)
            ee = robot["end_effector_link"]
            if ee not in links:
                raise InputError(f"scene.robot.end_effector_link: the URDF has no link {brief(ee)}", source=source)
            self.joint_indices = [joints[n] for n in names]
            self.lower = [lower[j] for j in self.joint_indices]
            self.upper = [upper[j] for j in self.joint_indices]
            self.ee = links[ee]
            self.link_names = {i: n for n, i in links.items()}
            self.initial = [float(v) for v in robot["initial_configuration"]]

            def root(link: int) -> int:
                while link != -1 and fixed[link]:
                    link = parent[link]
                return link

            group = {link: root(link) for link in links.values()}
            self.hand = {link for link in links.values() if group[link] == group[self.ee]}
            shaped = [link for link in sorted(links.values())
                      if pb.getCollisionShapeData(self.robot, link, physicsClientId=c)]
            self.self_pairs = [(a, b) for i, a in enumerate(shaped) for b in shaped[i + 1:]
                               if group[a] != group[b] and parent.get(b) != a and parent.get(a) != b]
            self.bodies: dict[str, int] = {}
            self.half_extents: dict[str, list[float]] = {}
            self.movable: set[str] = set()
            self.initial_poses: dict[str, Pose] = {}
            for body in scene["bodies"]:
                name = body["name"]
                he = body["half_extents"]
                color = body.get("color") or ([0.8, 0.5, 0.2, 1] if body.get("movable") else [0.6, 0.6, 0.6, 1])
                col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=he, physicsClientId=c)
                vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=he, rgbaColor=color, physicsClientId=c)
                pose = Pose(tuple(body["position"]), tuple(body.get("orientation", (0, 0, 0, 1))))
                self.bodies[name] = pb.createMultiBody(0.0, col, vis, pose.position, pose.orientation,
                                                       physicsClientId=c)
                self.initial_poses[name] = pose
                self.half_extents[name] = [float(v) for v in he]
                if body.get("movable"):
                    self.movable.add(name)
            self._index_bodies()
        except BaseException:
            pb.disconnect(physicsClientId=c)
            raise

    # -- broad phase: the bodies' bounding boxes, kept in numpy arrays -------------------------
    # Every exact query (getClosestPoints) is asked only of the bodies whose bounding boxes meet,
    # so a scene with 100,000 static boxes costs a few vectorised comparisons per waypoint.

    def _index_bodies(self) -> None:
        c = self.client
        self._order = list(self.bodies)
        self._row = {n: i for i, n in enumerate(self._order)}
        boxes = [pb.getAABB(self.bodies[n], physicsClientId=c) for n in self._order]
        self._lo = np.array([b[0] for b in boxes], dtype=float).reshape(-1, 3)
        self._hi = np.array([b[1] for b in boxes], dtype=float).reshape(-1, 3)
        self._robot_links = range(-1, pb.getNumJoints(self.robot, physicsClientId=c))

    def _near(self, lo, hi, margin: float = 1e-3) -> list[str]:
        """The bodies whose bounding boxes come within margin of the box (lo, hi), in scene order."""
        meet = (np.all(self._lo < np.asarray(hi) + margin, axis=1)
                & np.all(np.asarray(lo) - margin < self._hi, axis=1))
        return [self._order[i] for i in np.flatnonzero(meet)]

    def _robot_aabb(self) -> tuple[np.ndarray, np.ndarray]:
        boxes = [pb.getAABB(self.robot, link, physicsClientId=self.client) for link in self._robot_links]
        return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)

    def close(self) -> None:
        try:
            pb.disconnect(physicsClientId=self.client)
        except pb.error:
            pass

    def set_q(self, q: Sequence[float]) -> None:
        pb.resetJointStatesMultiDof(self.robot, self.joint_indices, [[float(v)] for v in q],
                                    physicsClientId=self.client)

    def ee_pose(self) -> Pose:
        s = pb.getLinkState(self.robot, self.ee, computeForwardKinematics=True, physicsClientId=self.client)
        return Pose(tuple(s[4]), tuple(s[5]))

    def set_pose(self, name: str, pose: Pose) -> None:
        pb.resetBasePositionAndOrientation(self.bodies[name], pose.position, pose.orientation,
                                           physicsClientId=self.client)
        lo, hi = pb.getAABB(self.bodies[name], physicsClientId=self.client)
        self._lo[self._row[name]], self._hi[self._row[name]] = lo, hi

    def unsupported(self, body: str, gap: float, tol: float) -> list[str]:
        """Why a released body would not rest where it is: nothing under it, or it ends inside another body."""
        c = self.client
        lo, hi = pb.getAABB(self.bodies[body], physicsClientId=c)
        centre = pb.getBasePositionAndOrientation(self.bodies[body], physicsClientId=c)[0]
        out = []
        for name in self._near(lo, hi):
            if name == body:
                continue
            for pt in pb.getClosestPoints(self.bodies[body], self.bodies[name], 0.0, physicsClientId=c):
                if pt[8] < -tol:
                    out.append(f"released {body} ends inside {name} ({length(-pt[8])})")
                    break
        # the nearest body below: its footprint under the centre, its top below the bottom (+ gap)
        below = ((self._lo[:, 0] <= centre[0]) & (centre[0] <= self._hi[:, 0])
                 & (self._lo[:, 1] <= centre[1]) & (centre[1] <= self._hi[:, 1]) & (self._hi[:, 2] <= lo[2] + gap))
        below[self._row[body]] = False
        best = float(np.min(lo[2] - self._hi[below, 2])) if below.any() else None
        if best is None or best > gap:
            what = "nothing below it" if best is None else f"{length(best)} above the nearest body below it"
            out.append(f"released {body} is not supported ({what})")
        return out

    def resting_on(self, body: str, gap: float, tol: float) -> list[str]:
        """The movable bodies standing on body where they are (their bottom within gap of its top, footprints overlapping)."""
        row = self._row[body]
        lo, hi = self._lo[row], self._hi[row]
        on = ((self._lo[:, 2] >= hi[2] - gap) & (self._lo[:, 2] <= hi[2] + gap)
              & np.all(self._lo[:, :2] < hi[:2] - tol, axis=1) & np.all(lo[:2] + tol < self._hi[:, :2], axis=1))
        on[row] = False
        return [self._order[i] for i in np.flatnonzero(on) if self._order[i] in self.movable]

    def resting_overlaps(self, tol: float) -> list[str]:
        """Pairs of bodies that interpenetrate where they stand (static pairs excluded)."""
        c, out = self.client, []
        pairs = set()
        for a in self.movable:
            row = self._row[a]
            pairs.update(tuple(sorted((a, b))) for b in self._near(self._lo[row], self._hi[row]) if b != a)
        for a, b in sorted(pairs):
            for pt in pb.getClosestPoints(self.bodies[a], self.bodies[b], 0.0, physicsClientId=c):
                if pt[8] < -tol:
                    out.append(f"{a} and {b} interpenetrate by {length(-pt[8])}")
                    break
        return out

    def penetrations(self, held: str | None, tol: float) -> list[tuple[str, str, float]]:
        """(what, with what, depth) for every pair penetrating deeper than tol in the current state."""
        c, out = self.client, []
        for name in self._near(*self._robot_aabb()):
            if name == held:
                continue
            for pt in pb.getClosestPoints(self.robot, self.bodies[name], 0.0, physicsClientId=c):
                if pt[8] < -tol:
                    out.append((f"robot link {self.link_names[pt[3]]}", name, -pt[8]))
                    break
        for a, b in self.self_pairs:
            for pt in pb.getClosestPoints(self.robot, self.robot, 0.0, a, b, physicsClientId=c):
                if pt[8] < -tol:
                    out.append((f"robot link {self.link_names[a]}", f"robot link {self.link_names[b]}", -pt[8]))
                    break
        if held is not None:
            hid = self.bodies[held]
            row = self._row[held]
            for name in self._near(self._lo[row], self._hi[row]):
                if name != held:
                    for pt in pb.getClosestPoints(hid, self.bodies[name], 0.0, physicsClientId=c):
                        if pt[8] < -tol:
                            out.append((f"carried {held}", name, -pt[8]))
                            break
            for pt in pb.getClosestPoints(hid, self.robot, 0.0, physicsClientId=c):
                if pt[8] < -tol and pt[4] not in self.hand:
                    out.append((f"carried {held}", f"robot link {self.link_names[pt[4]]}", -pt[8]))
                    break
        return out


def robot_at_start(robot: dict, source: str = "scene") -> tuple[list[str], np.ndarray, np.ndarray]:
    """The robot (plan-document form) at its initial configuration, alone: its joints outside the
    URDF's limits (messages naming scene.robot.initial_configuration) and its bounding box (lo, hi)."""
    alone = _Rebuilt({"scene": {"robot": robot, "bodies": [], "regions": []}, "plan": []}, source=source)
    try:
        out_of_limits = _waypoint_faults({"scene": {"robot": robot}, "plan": []}, alone).get(-1, [])
        alone.set_q(alone.initial)
        lo, hi = alone._robot_aabb()
        return out_of_limits, lo, hi
    finally:
        alone.close()


def robot_penetrations_at_start(robot: dict, bodies: Sequence[dict], tolerance: float,
                                source: str = "scene") -> list[tuple[str, str, float]]:
    """(what, with what, depth) for every penetration deeper than tolerance of the robot at its initial
    configuration: against bodies (plan-document forms) and against itself, by the final check's rules."""
    world = _Rebuilt({"scene": {"robot": robot, "bodies": list(bodies), "regions": []}, "plan": []}, source=source)
    try:
        world.set_q(world.initial)
        return world.penetrations(None, tolerance)
    finally:
        world.close()


def _pose_gap(a: Pose, b: Pose) -> tuple[float, float]:
    dot = abs(sum(x * y for x, y in zip(a.orientation, b.orientation)))
    return math.dist(a.position, b.position), 2.0 * math.asin(min(1.0, math.sqrt(max(0.0, 1.0 - dot * dot))))


def _dense(a: Sequence[float], b: Sequence[float], max_step: float):
    # at most the samples a segment within MAX_WAYPOINT_STEP needs: a longer one (which the replay
    # reports, and does not replay) costs no more, however far apart its waypoints are (1e6 rad)
    cap = math.ceil(MAX_WAYPOINT_STEP / max_step) + 1
    n = max(1, min(cap, math.ceil(max(abs(y - x) for x, y in zip(a, b)) / max_step - 1e-12)))
    for k in range(1, n + 1):
        t = k / n
        yield [x + t * (y - x) for x, y in zip(a, b)]


def _rotation_columns(q) -> tuple[tuple[float, float, float], ...]:
    """The x, y and z axes of a frame rotated by quaternion q (xyzw), in the outer frame."""
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return ((1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)),
            (2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w)),
            (2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)))


def _angle_to(v: Sequence[float], axis: int, sign: float) -> float:
    """The angle between unit vector v and the box axis `axis` pointing `sign`."""
    return math.acos(max(-1.0, min(1.0, sign * v[axis])))


def grasp_fault(grasp: Pose, direction: str | None, half_extents: Sequence[float]) -> str | None:
    """Why grasp (the body's pose in the tool frame) is no grasp the gripper can make; None if it is one.

    The gripper's grasps (docs/motion.md, "Grasps"): the tool's approach axis (z) points into the
    face `direction` of the box, the finger axis (y) lies along one of the box's axes across that
    face (horizontal for a side grasp), and the tool point lies on the box's centre line through
    that face, between the centre and the face, so that the fingertips reach the face or past it.
    A step without a direction is held to the best of the five. Within HOLD_POSITION and HOLD_ANGLE.
    """
    tool = grasp.inverse()                # the tool frame in the body's frame
    _, y_axis, z_axis = _rotation_columns(tool.orientation)
    faces = [direction] if direction is not None else list(_FACES)
    if direction is not None and direction not in _FACES:
        return f"no grasp direction {brief(direction)} (the gripper grasps from {', '.join(_FACES)})"
    best: tuple[float, str] | None = None
    for d in faces:
        axis, sign = _FACES[d]
        across = [k for k in range(3) if k != axis and (d == "+z" or k != 2)]
        approach = _angle_to(z_axis, axis, -sign)
        fingers = min(min(_angle_to(y_axis, k, 1.0), _angle_to(y_axis, k, -1.0)) for k in across)
        p = tool.position
        off_centre = math.sqrt(sum(p[k] ** 2 for k in range(3) if k != axis))
        depth = sign * p[axis]            # from the centre towards the face
        faults = []
        if approach > _HOLD_ANGLE:
            faults.append(f"the hand's approach axis is {approach:.3f} rad off the {d} face's normal")
        if fingers > _HOLD_ANGLE:
            faults.append(f"the finger axis is {fingers:.3f} rad off the box's axes across the {d} face")
        if off_centre > _HOLD_POSITION:
            faults.append(f"the tool point is {length(off_centre)} off the box's centre line through the {d} face")
        if depth > half_extents[axis] + _HOLD_POSITION:
            faults.append(f"the fingertips stop {length(depth - half_extents[axis])} short of the {d} face")
        elif depth < -_HOLD_POSITION:
            faults.append(f"the tool point is {length(-depth)} beyond the box's centre (the hand inside the box)")
        if not faults:
            return None
        score = approach + fingers + off_centre + max(0.0, depth - half_extents[axis], -depth)
        if best is None or score < best[0]:
            best = (score, f"a grasp from {d}: " + "; ".join(faults))
    assert best is not None
    return f"the gripper cannot make this grasp ({best[1]})"


def check_plan_document(doc: dict, tolerance: float = REPLAY_TOLERANCE, max_step: float = 0.01,
                        support_gap: float = SUPPORT_GAP, source: str = "plan document") -> list[str]:
    """Problems found by a dense geometric replay of a plan document (empty: the plan is geometrically valid).

    The plan is held to physics whatever produced it (docs/reliability.md#the-final-check-of-a-plan):
    each step starts where the one before ended; a body moves only while carried, rigidly with the
    hand, in the grasp it was picked with; a pick ends with the tool at the body, in a grasp the
    gripper can make (grasp_fault), and lifts no body another stands on; a place releases the body
    it carries at the step's `target` (when the document gives one) and on another body (its bottom
    within support_gap of that body's top, its centre above that body's footprint); no trajectory
    collides; after the last step no two bodies interpenetrate.
    """
    try:
        validate_plan_document(doc, source)
    except InputError as exc:
        # a malformed step (a checker's NaN waypoint, a carried body without its grasp) is a plan
        # that cannot happen, not bad input: `tampkit replay` has refused such documents on loading
        if exc.detail.startswith("plan["):
            return [exc.detail]
        raise
    world = _Rebuilt(doc, source=source)
    problems: list[str] = []
    try:
        # every waypoint is checked (limits, steps) before anything is interpolated: a step with a
        # fault is reported and not replayed, so no waypoint can make the replay's work unbounded
        faulty = _waypoint_faults(doc, world)
        for faults in faulty.values():
            problems.extend(faults)
        poses = dict(world.initial_poses)
        for name, pose in poses.items():
            world.set_pose(name, pose)
        held: str | None = None
        held_grasp: Pose | None = None        # the grasp the held body was picked with
        q_prev = world.initial
        for i, step in enumerate(doc["plan"]):
            kind, body = step.get("kind", "other"), step.get("body")
            label = _label(i, step)
            traj = step.get("trajectory") or []
            if not traj:
                if kind in ("pick", "place"):
                    problems.append(f"{label}: no trajectory")
                continue
            gap = max(abs(a - b) for a, b in zip(traj[0], q_prev))
            if gap > _JOINT_TOLERANCE:
                problems.append(f"{label}: starts {gap:.3g} rad away from where the previous step ended"
                                if i else f"{label}: does not start at the initial configuration ({gap:.3g} rad away)")
            attached = step.get("attached")
            grasp = Pose.from_json(step["grasp"]) if step.get("grasp") else None
            target = Pose.from_json(step["target"]) if step.get("target") else None
            if attached is not None:
                if attached not in world.movable:
                    problems.append(f"{label}: carries {attached!r}, which is not a movable body")
                    continue
                if held != attached:
                    # a body nobody picked would move with the hand from wherever it stands
                    problems.append(f"{label}: carries {attached} but the hand holds {held or 'nothing'}")
                    continue
                if grasp is None:
                    problems.append(f"{label}: carries {attached} without a grasp")
                    continue
                if held_grasp is not None:
                    pg, ag = _pose_gap(grasp, held_grasp)
                    if pg > _HOLD_POSITION or ag > _HOLD_ANGLE:
                        problems.append(f"{label}: carries {attached} in another grasp than the one it was picked "
                                        f"with ({length(pg)}, {ag:.3f} rad off): it would slide in the hand")
                world.set_q(traj[0])
                pg, ag = _pose_gap(world.ee_pose() * grasp, poses[attached])
                if pg > _HOLD_POSITION or ag > _HOLD_ANGLE:
                    problems.append(f"{label}: {attached} is not in the hand at the start "
                                    f"({length(pg)}, {ag:.3f} rad off)")
            elif held is not None and (kind == "place" or any(
                    max(abs(a - b) for a, b in zip(q, traj[0])) > _JOINT_TOLERANCE for q in traj)):
                problems.append(f"{label}: the robot moves while holding {held} but does not carry it")
            # dense replay
            first, count = None, 0
            for k, (a, b) in enumerate(zip([traj[0]] + traj[:-1], traj) if i not in faulty else ()):
                limits.check("re-checking a plan densely")     # inside a solve: its time limit
                for q in ([a] if k == 0 else _dense(a, b, max_step)):
                    world.set_q(q)
                    if attached is not None and grasp is not None:
                        world.set_pose(attached, world.ee_pose() * grasp)
                    hits = world.penetrations(attached, tolerance)
                    if hits:
                        count += 1
                        first = first or (k, hits[0])
            if first is not None:
                k, (what, other, depth) = first
                problems.append(f"{label}: {count} colliding configuration(s), first before waypoint {k}: "
                                f"{what} penetrates {other} by {length(depth)}")
            # effects on what the hand holds
            world.set_q(traj[-1])
            if attached is not None:
                # the carried body stays where the hand leaves it (and a carried "other" step moves it)
                poses[attached] = world.ee_pose() * grasp
                world.set_pose(attached, poses[attached])
            if kind == "pick":
                if held is not None:
                    problems.append(f"{label}: picks {body} while holding {held}")
                if body not in world.movable or grasp is None:
                    problems.append(f"{label}: a pick needs a movable body and a grasp")
                else:
                    fault = grasp_fault(grasp, step.get("direction"), world.half_extents[body])
                    if fault is not None:
                        problems.append(f"{label}: {fault}")
                    pg, ag = _pose_gap(world.ee_pose() * grasp, poses[body])
                    if pg > _HOLD_POSITION or ag > _HOLD_ANGLE:
                        problems.append(f"{label}: the hand does not reach {body} "
                                        f"({length(pg)}, {ag:.3f} rad off the grasp)")
                    if target is not None:
                        pg, ag = _pose_gap(target, poses[body])
                        if pg > _HOLD_POSITION or ag > _HOLD_ANGLE:
                            problems.append(f"{label}: {body} is not where the step picks it from "
                                            f"({length(pg)}, {ag:.3f} rad from its target)")
                    on_top = world.resting_on(body, support_gap, tolerance)
                    if on_top:
                        problems.append(f"{label}: picks {body} while {', '.join(on_top)} stand(s) on it")
                    held, held_grasp = body, grasp
            elif kind == "place":
                if attached is None or held is None or attached != held or (body is not None and body != attached):
                    problems.append(f"{label}: a place must carry the body the hand holds "
                                    f"(holds {held or 'nothing'}, carries {attached or 'nothing'}, "
                                    f"places {body or 'nothing'})")
                if attached is not None and grasp is not None and attached == held:
                    held, held_grasp = None, None
                    if target is not None:
                        pg, ag = _pose_gap(poses[attached], target)
                        if pg > _HOLD_POSITION or ag > _HOLD_ANGLE:
                            problems.append(f"{label}: releases {attached} {length(pg)} and {ag:.3f} rad away "
                                            "from the step's target")
                    problems.extend(f"{label}: {p}" for p in world.unsupported(attached, support_gap, tolerance))
            q_prev = traj[-1]
        if held is None:
            problems.extend(f"after the last step: {p}" for p in world.resting_overlaps(tolerance))
    finally:
        world.close()
    return problems


def _label(i: int, step: dict) -> str:
    """How the replay names a step: "step 2 (pick-up red)"."""
    return f"step {i} ({step.get('action') or step.get('kind', 'other')} {step.get('body') or ''})".replace(" )", ")")


def _waypoint_faults(doc: dict, world: _Rebuilt) -> dict[int, list[str]]:
    """Per step index, its waypoints outside the URDF's joint limits or more than MAX_WAYPOINT_STEP from the one before."""
    names = doc["scene"]["robot"]["joints"]
    out: dict[int, list[str]] = {}

    def outside(q) -> int | None:
        return next((j for j, v in enumerate(q)
                     if not world.lower[j] - _JOINT_TOLERANCE <= v <= world.upper[j] + _JOINT_TOLERANCE), None)

    j = outside(world.initial)
    if j is not None:
        out[-1] = [f"scene.robot.initial_configuration: joint {j} ({names[j]}) at {world.initial[j]:.6g} rad is "
                   f"outside its limits [{world.lower[j]:.4g}, {world.upper[j]:.4g}]"]
    for i, step in enumerate(doc["plan"]):
        traj = step.get("trajectory") or []
        label = _label(i, step)
        faults = []
        for k, q in enumerate(traj):
            j = outside(q)
            if j is not None:
                faults.append(f"{label}: waypoint {k}: joint {j} ({names[j]}) at {q[j]:.6g} rad is outside its "
                              f"limits [{world.lower[j]:.4g}, {world.upper[j]:.4g}]")
                break
        for k in range(1, len(traj)):
            moves = [abs(b - a) for a, b in zip(traj[k - 1], traj[k])]
            j = max(range(len(moves)), key=moves.__getitem__)
            if moves[j] > MAX_WAYPOINT_STEP + _JOINT_TOLERANCE:
                faults.append(f"{label}: waypoint {k}: joint {j} ({names[j]}) moves {moves[j]:.3g} rad from "
                              f"waypoint {k - 1} (at most {MAX_WAYPOINT_STEP} rad between waypoints)")
                break
        if faults:
            out[i] = faults
    return out


def _frames(doc: dict, world: _Rebuilt, max_step: float):
    """Yield once per frame after putting the robot and bodies where the plan has them."""
    poses = dict(world.initial_poses)
    for name, pose in poses.items():
        world.set_pose(name, pose)
    world.set_q(world.initial)
    yield
    for step in doc.get("plan", []):
        traj = step.get("trajectory") or []
        attached = step.get("attached")
        grasp = Pose.from_json(step["grasp"]) if step.get("grasp") else None
        for a, b in zip(traj, traj[1:]):
            for q in _dense(a, b, max_step):
                world.set_q(q)
                if attached is not None and grasp is not None:
                    world.set_pose(attached, world.ee_pose() * grasp)
                yield


def _camera(doc: dict, size: tuple[int, int]):
    """A view from above one side of the robot that shows the arm, its pedestal and the movable bodies."""
    scene = doc["scene"]
    movable = [b for b in scene["bodies"] if b.get("movable")] or scene["bodies"]
    base = scene["robot"]["base_position"]
    cx = (base[0] + sum(b["position"][0] for b in movable) / len(movable)) / 2
    cy = (base[1] + sum(b["position"][1] for b in movable) / len(movable)) / 2
    view = pb.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=[cx, cy, base[2] + 0.15],
                                                distance=2.0, yaw=-35.0, pitch=-35.0, roll=0.0,
                                                upAxisIndex=2)
    proj = pb.computeProjectionMatrixFOV(fov=45.0, aspect=size[0] / size[1], nearVal=0.05, farVal=8.0)
    return view, proj


REGION_COLOR = (0.98, 0.86, 0.35, 1.0)     # a tint the tables, boxes and the robot do not have


def _draw_regions(doc: dict, world: _Rebuilt) -> None:
    """Draw each region as a thin tinted plate on its support's top: visual only, nothing collides with it.

    The plate stands 1 mm above the surface (no flicker against the support's top face) and is
    0.5 mm thick, under a body's bottom by no more than that.
    """
    for region in doc["scene"].get("regions") or []:
        hx, hy = float(region["half_extents"][0]), float(region["half_extents"][1])
        cx, cy, cz = (float(v) for v in region["center"])
        if not all(math.isfinite(v) for v in (hx, hy, cx, cy, cz)) or hx <= 0 or hy <= 0:
            continue
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[hx, hy, 0.00025], rgbaColor=list(REGION_COLOR),
                                   physicsClientId=world.client)
        pb.createMultiBody(0.0, -1, vis, [cx, cy, cz + 0.001], physicsClientId=world.client)


def render_gif(doc: dict, out_path: str | os.PathLike, size: tuple[int, int] = (320, 240), fps: int = 20,
               max_step: float = 0.05, max_frames: int = 600) -> Path:
    """Render the plan as an animated GIF with TinyRenderer (no display), its regions drawn; written atomically."""
    from PIL import Image

    out = Path(out_path)
    world = _Rebuilt(doc)
    try:
        _draw_regions(doc, world)
        view, proj = _camera(doc, size)
        count = sum(1 for _ in _frames(doc, world, max_step))
        keep = max(1, math.ceil(count / max_frames))        # subsample long plans
        images = []
        for k, _ in enumerate(_frames(doc, world, max_step)):
            if k % keep and k != count - 1:
                continue
            w, h, rgba, _, _ = pb.getCameraImage(size[0], size[1], view, proj, renderer=pb.ER_TINY_RENDERER,
                                                 physicsClientId=world.client)
            pixels = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)   # a list or an array, by build
            images.append(Image.fromarray(pixels[:, :, :3]))
    finally:
        world.close()
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                   duration=max(1, round(1000 / fps)), loop=0)
    return write_atomic(out, buf.getvalue())        # readers never see a half-written file


def render_still(doc: dict, size: tuple[int, int] = (320, 240)) -> np.ndarray:
    """The scene at the plan's start, regions drawn, seen from above the robot's back: an RGB array (h, w, 3)."""
    world = _Rebuilt(doc)
    try:
        _draw_regions(doc, world)
        for _ in _frames({**doc, "plan": []}, world, 1.0):
            pass
        base = doc["scene"]["robot"]["base_position"]
        view = pb.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=[base[0], base[1], base[2] - 0.1],
                                                    distance=2.2, yaw=-90.0, pitch=-80.0, roll=0.0,
                                                    upAxisIndex=2)
        proj = pb.computeProjectionMatrixFOV(fov=45.0, aspect=size[0] / size[1], nearVal=0.05, farVal=8.0)
        w, h, rgba, _, _ = pb.getCameraImage(size[0], size[1], view, proj, renderer=pb.ER_TINY_RENDERER,
                                             physicsClientId=world.client)
    finally:
        world.close()
    return np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3]


def show_gui(doc: dict, fps: int = 30, max_step: float = 0.02, loop: bool = True) -> None:
    """Replay the plan in pybullet's GUI window (needs a display); returns when the window is closed."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise TampkitError("--gui needs a display (DISPLAY is not set); on a machine without one, `tampkit view PLAN.json` "
                           "serves the plan to a browser, and --gif OUT.gif renders an animation")
    world = _Rebuilt(doc, pb.GUI)
    try:
        _draw_regions(doc, world)
        pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=world.client)
        while pb.isConnected(physicsClientId=world.client):
            for _ in _frames(doc, world, max_step):
                if not pb.isConnected(physicsClientId=world.client):
                    return
                time.sleep(1.0 / fps)
            if not loop:
                break
            time.sleep(1.0)
    except pb.error:
        return            # the user closed the window
    finally:
        world.close()
