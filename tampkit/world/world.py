"""The geometric world of a scene: robot and boxes in a private pybullet client, and collision queries.

A World owns one pybullet DIRECT client, so several worlds can live in one process without
sharing state. It is a scratchpad: queries move the robot and the bodies, and `set_state` puts
everything back where a `WorldState` says.

Collision semantics (used by IK, the motion planner's validity checks and the motion checker):

* Two shapes collide when they penetrate deeper than `tolerance` (10 micrometres by default). A box
  resting on the table, a finger just touching a box, or a held box that still touches its
  support at the moment of lifting are contacts, not collisions.
* `collisions()` reports the names of the bodies that the robot, or the body it carries, penetrates;
  self-collision (and the carried body hitting the arm) is reported as ``"robot"``.
  Link pairs joined by a movable joint (parent and child) and links rigidly joined by fixed joints
  never count: their shapes overlap by construction at the joints.
* The carried body never collides with the hand: the hand is the end-effector link together
  with every link rigidly attached to it, which holds the body.
* `ignore` names bodies to treat as absent for one query. It exists for counterfactual
  questions ("would this path be free if the movable boxes were not there?") used to find the
  bodies that block a step; it is never used to let a returned trajectory pass through a body.

Every body, including the robot, is created with a mass and a free base although the world is
never simulated: Bullet's collision pass skips pairs of static objects, so giving the robot and the
movable boxes a mass lets one `performCollisionDetection` call find robot-vs-table,
robot-vs-box, carried-box-vs-table and self contacts together (about 20 us per configuration).
Nothing ever moves by itself because the simulation is never stepped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

from tampkit.world.bullet import pb

from tampkit.core import limits
from tampkit.core.errors import InputError
from tampkit.core.state import Grasp, WorldState
from tampkit.core.geometry import Box
from tampkit.core.pose import Pose
from tampkit.world.scene import BodySpec, Scene
from tampkit.world.tolerances import CONTACT_TOLERANCE

SELF = "robot"   # the name collisions() reports for self-collision
# 10 um: contacts (a box on its support, a box released just above it) are not collisions. The
# loader is stricter and the final check laxer (tampkit.world.tolerances: why they are ordered).
DEFAULT_TOLERANCE = CONTACT_TOLERANCE


class World:
    """A scene in its own pybullet DIRECT client: robot, static and movable boxes, collision queries."""

    def __init__(self, scene: Scene, *, tolerance: float = DEFAULT_TOLERANCE):
        self.scene = scene
        self.tolerance = float(tolerance)
        self._closed = True
        if any(b.name == SELF for b in scene.bodies):
            raise InputError(f"bodies: {SELF!r} is reserved for the robot; rename that body", source=scene.path)
        self.client: int = pb.connect(pb.DIRECT)
        if self.client < 0:
            raise RuntimeError("pybullet could not start a DIRECT physics client")
        self._closed = False
        try:
            self._load_robot()
            self._ids: dict[str, int] = {}
            self._names: dict[int, str] = {self.robot: SELF}
            for k, spec in enumerate(scene.bodies):
                if not k & 255:
                    limits.check("loading the scene's bodies into a checker")
                self._ids[spec.name] = create_box(self.client, spec)
                self._names[self._ids[spec.name]] = spec.name
        except BaseException:       # a time limit or Ctrl-C too: the pybullet client is released
            self.close()
            raise
        self._index_bodies()
        self.reach: Reach = _reach_bound(self)
        self.set_configuration(scene.robot.initial_configuration)

    def replace_bodies(self, scene: Scene) -> None:
        """Take another scene's bodies, keeping the loaded robot (same robot spec): fast, no URDF reload."""
        if scene.robot != self.scene.robot:
            raise ValueError("replace_bodies needs a scene with the same robot")
        if any(b.name == SELF for b in scene.bodies):
            raise InputError(f"bodies: {SELF!r} is reserved for the robot; rename that body", source=scene.path)
        for body_id in self._ids.values():
            pb.removeBody(body_id, physicsClientId=self.client)
        self.scene = scene
        self._ids = {}
        self._names = {self.robot: SELF}
        for spec in scene.bodies:
            self._ids[spec.name] = create_box(self.client, spec)
            self._names[self._ids[spec.name]] = spec.name
        self._index_bodies()
        self.set_configuration(scene.robot.initial_configuration)

    def _index_bodies(self) -> None:
        self.movable_names: tuple[str, ...] = tuple(b.name for b in self.scene.bodies if b.movable)
        self.static_names: tuple[str, ...] = tuple(b.name for b in self.scene.bodies if not b.movable)

    # -- construction ---------------------------------------------------------------------------

    def _load_robot(self) -> None:
        spec = self.scene.robot
        flags = pb.URDF_USE_SELF_COLLISION | pb.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
        try:
            self.robot: int = pb.loadURDF(spec.urdf, spec.base_pose.position, spec.base_pose.orientation,
                                          useFixedBase=False, flags=flags, physicsClientId=self.client)
        except pb.error as exc:
            raise InputError(f"pybullet cannot load the robot URDF ({exc})", source=spec.urdf) from None
        c = self.client
        n = pb.getNumJoints(self.robot, physicsClientId=c)
        joint_index: dict[str, int] = {}
        link_index: dict[str, int] = {pb.getBodyInfo(self.robot, physicsClientId=c)[0].decode(): -1}
        parent: dict[int, int] = {}
        fixed: dict[int, bool] = {}
        lower, upper, dofs = {}, {}, []
        for j in range(n):
            info = pb.getJointInfo(self.robot, j, physicsClientId=c)
            joint_index[info[1].decode()] = j
            link_index[info[12].decode()] = j
            parent[j] = info[16]
            fixed[j] = info[2] == pb.JOINT_FIXED
            if not fixed[j]:
                dofs.append(j)
            lo, hi = info[8], info[9]
            if info[2] == pb.JOINT_REVOLUTE and hi < lo:      # continuous joint: no limits
                lo, hi = -math.pi, math.pi
            lower[j], upper[j] = lo, hi
        missing = [name for name in spec.joints if name not in joint_index]
        if missing:
            raise InputError(f"robot.joints: the URDF has no joint {missing[0]!r} "
                             f"(joints: {', '.join(joint_index)})", source=self.scene.path)
        if spec.end_effector_link not in link_index:
            raise InputError(f"robot.end_effector_link: the URDF has no link {spec.end_effector_link!r} "
                             f"(links: {', '.join(link_index)})", source=self.scene.path)
        self.joint_names: tuple[str, ...] = tuple(spec.joints)
        self.joint_indices: tuple[int, ...] = tuple(joint_index[name] for name in spec.joints)
        self.end_effector_link: int = link_index[spec.end_effector_link]
        self.link_names: dict[int, str] = {i: name for name, i in link_index.items()}
        self.lower_limits: tuple[float, ...] = tuple(lower[j] for j in self.joint_indices)
        self.upper_limits: tuple[float, ...] = tuple(upper[j] for j in self.joint_indices)
        # pybullet's IK answers one value per movable joint, in joint-index order
        self.dof_indices: tuple[int, ...] = tuple(dofs)
        groups = rigid_groups(parent, fixed)
        for group in set(groups.values()):
            members = sorted(i for i, g in groups.items() if g == group)
            for a in members:
                for b in members:
                    if a < b:
                        pb.setCollisionFilterPair(self.robot, self.robot, a, b, 0, physicsClientId=c)
        self.hand_links: frozenset[int] = frozenset(
            i for i, g in groups.items() if g == groups[self.end_effector_link])
        self._multi_dof_indices = list(self.joint_indices)

    # -- lifetime -------------------------------------------------------------------------------

    def close(self) -> None:
        """Disconnect the pybullet client (idempotent)."""
        if not self._closed:
            self._closed = True
            try:
                pb.disconnect(physicsClientId=self.client)
            except pb.error:
                pass

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    # -- state ----------------------------------------------------------------------------------

    @property
    def joint_limits(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(lower, upper) limits of the controlled joints, in configuration order."""
        return self.lower_limits, self.upper_limits

    @property
    def body_names(self) -> tuple[str, ...]:
        """Every body of the scene (static and movable), in scene order."""
        return tuple(b.name for b in self.scene.bodies)

    def body_id(self, name: str) -> int:
        """The pybullet id of a body (for rendering or low-level queries)."""
        return self._ids[name]

    def set_configuration(self, q: Sequence[float]) -> None:
        """Put the robot's controlled joints at q (no physics, no limit check)."""
        pb.resetJointStatesMultiDof(self.robot, self._multi_dof_indices, [[float(v)] for v in q],
                                    physicsClientId=self.client)

    def configuration(self) -> tuple[float, ...]:
        """The robot's current joint values, in configuration order."""
        states = pb.getJointStates(self.robot, self._multi_dof_indices, physicsClientId=self.client)
        return tuple(s[0] for s in states)

    def set_pose(self, body: str, pose: Pose) -> None:
        """Move a body to pose."""
        pb.resetBasePositionAndOrientation(self._ids[body], pose.position, pose.orientation,
                                           physicsClientId=self.client)

    def pose(self, body: str) -> Pose:
        """The current pose of a body."""
        pos, orn = pb.getBasePositionAndOrientation(self._ids[body], physicsClientId=self.client)
        return Pose(tuple(pos), tuple(orn))

    def set_state(self, state: WorldState) -> None:
        """Put the robot at the state's configuration, every movable body at its pose, the held body in hand."""
        for name in self.movable_names:
            if name in state.poses:
                self.set_pose(name, state.poses[name])
            elif name != state.held:
                raise ValueError(f"world state has no pose for movable body {name!r}")
        unknown = set(state.poses) - set(self.movable_names)
        if unknown:
            raise ValueError(f"world state has poses of unknown or static bodies: {', '.join(sorted(unknown))}")
        self.set_configuration(state.configuration)
        if state.held is not None:
            if state.grasp is None:
                raise ValueError(f"world state holds {state.held!r} without a grasp")
            self.set_pose(state.held, self.end_effector_pose() * state.grasp.body_in_hand)

    def end_effector_pose(self, q: Sequence[float] | None = None) -> Pose:
        """The end-effector link's pose (forward kinematics) at q, or at the current configuration."""
        if q is not None:
            self.set_configuration(q)
        s = pb.getLinkState(self.robot, self.end_effector_link, computeForwardKinematics=True,
                            physicsClientId=self.client)
        return Pose(tuple(s[4]), tuple(s[5]))

    def hand_box(self, q: Sequence[float] | None = None) -> Box:
        """The world-aligned bounding box of the hand (the end-effector link and the links rigidly attached to it) at q."""
        if q is not None:
            self.set_configuration(q)
        lo, hi = [math.inf] * 3, [-math.inf] * 3
        for link in self.hand_links:
            a, b = pb.getAABB(self.robot, link, physicsClientId=self.client)
            lo = [min(u, v) for u, v in zip(lo, a)]
            hi = [max(u, v) for u, v in zip(hi, b)]
        return Box(tuple((v - u) / 2 for u, v in zip(lo, hi)), Pose(tuple((u + v) / 2 for u, v in zip(lo, hi))))

    def may_reach(self, tool: Pose, slack: float = 1e-3) -> bool:
        """False only if no configuration can put the end effector at tool (see Reach); True is no promise."""
        return self.reach.may_reach(tool, slack)

    def within_limits(self, q: Sequence[float], slack: float = 1e-9) -> bool:
        """Whether every joint value lies within its limits."""
        return all(lo - slack <= v <= hi + slack for v, lo, hi in zip(q, self.lower_limits, self.upper_limits))

    def clear_contact_cache(self) -> None:
        """Drop Bullet's cached contact manifolds, so that the next answers cannot depend on earlier queries."""
        c = self.client
        q = self.configuration()
        moving = [self.robot] + [self._ids[n] for n in self.movable_names]
        saved = [pb.getBasePositionAndOrientation(b, physicsClientId=c) for b in moving]
        # pairs whose bounding boxes separate are removed from the broadphase with their manifolds;
        # the straightened arm separates its own non-adjacent links
        for k, b in enumerate(moving):
            pb.resetBasePositionAndOrientation(b, (1e3 + 10.0 * k, 1e3, 1e3), (0, 0, 0, 1), physicsClientId=c)
        self.set_configuration([0.0] * len(self.joint_indices))
        pb.performCollisionDetection(physicsClientId=c)
        for b, (pos, orn) in zip(moving, saved):
            pb.resetBasePositionAndOrientation(b, pos, orn, physicsClientId=c)
        self.set_configuration(q)

    # -- collision queries ----------------------------------------------------------------------

    def collisions(self, q: Sequence[float] | None = None, *, attached: str | None = None,
                   grasp: Grasp | None = None, ignore: Iterable[str] = (), first: bool = False,
                   ) -> frozenset[str]:
        """Names of the bodies the robot (at q) or the attached body (held by grasp) penetrate; "robot" for self-collision."""
        if q is not None:
            self.set_configuration(q)
        attached_id = -1
        if attached is not None:
            if grasp is None:
                raise ValueError("an attached body needs a grasp")
            attached_id = self._ids[attached]
            self.set_pose(attached, self.end_effector_pose() * grasp.body_in_hand)
        skip = set(ignore)
        if attached is not None:
            skip.discard(attached)
        c = self.client
        tol = -self.tolerance
        pb.performCollisionDetection(physicsClientId=c)
        hits: set[str] = set()
        # getContactPoints(bodyA=X) answers with X as body A (field 1) and the other body in field 2
        for pt in pb.getContactPoints(bodyA=self.robot, physicsClientId=c):
            if pt[8] >= tol:
                continue
            other = pt[2]
            if other == attached_id:
                if pt[3] in self.hand_links:
                    continue              # the hand holds the body
                name = SELF
            else:
                name = self._names[other]
                if name in skip:
                    continue
            hits.add(name)
            if first:
                return frozenset(hits)
        if attached_id >= 0:
            for pt in pb.getContactPoints(bodyA=attached_id, physicsClientId=c):
                if pt[8] >= tol or pt[2] == self.robot:
                    continue              # robot contacts were classified above
                name = self._names[pt[2]]
                if name in skip:
                    continue
                hits.add(name)
                if first:
                    return frozenset(hits)
        return frozenset(hits)

    def is_valid(self, q: Sequence[float], *, attached: str | None = None, grasp: Grasp | None = None,
                 ignore: Iterable[str] = ()) -> bool:
        """Whether q is collision-free (the planner's state-validity test); stops at the first collision."""
        return not self.collisions(q, attached=attached, grasp=grasp, ignore=ignore, first=True)

    def body_collisions(self, body: str, pose: Pose | None = None, *, ignore: Iterable[str] = ()
                        ) -> frozenset[str]:
        """Names of the other bodies (not the robot) that body, moved to pose if given, penetrates."""
        if pose is not None:
            self.set_pose(body, pose)
        skip = set(ignore)
        c = self.client
        pb.performCollisionDetection(physicsClientId=c)
        hits = set()
        for pt in pb.getContactPoints(bodyA=self._ids[body], physicsClientId=c):
            if pt[8] < -self.tolerance and pt[2] != self.robot:
                name = self._names[pt[2]]
                if name not in skip:
                    hits.add(name)
        return frozenset(hits)


@dataclass(frozen=True)
class Reach:
    """An exact outer bound of the arm's reach, for rejecting IK targets without solving IK.

    The last controlled joint's origin (the wrist) sits at a fixed offset in the end-effector frame,
    whatever that joint's angle: tool * wrist_in_tool. Consecutive joint origins of a serial chain
    are a fixed distance apart, so by the triangle inequality the wrist is never farther than
    `radius` (the sum of those distances) from `centre`, the deepest joint origin that no joint
    moves. A tool pose whose wrist point lies beyond that has no IK solution at all.
    """

    centre: tuple[float, float, float]
    radius: float                                # inf: no bound (not a serial chain)
    wrist_in_tool: tuple[float, float, float]

    def may_reach(self, tool: Pose, slack: float = 1e-3) -> bool:
        """Whether the wrist point of tool pose lies within the bound (slack metres of margin)."""
        if not math.isfinite(self.radius):
            return True
        wrist = (tool * Pose(self.wrist_in_tool)).position
        return math.dist(wrist, self.centre) <= self.radius + slack


def _reach_bound(world: World) -> Reach:
    """The Reach of a world's robot, measured from its kinematics at a few configurations."""
    c, robot = world.client, world.robot
    chain = list(world.joint_indices)
    unbounded = Reach((0.0, 0.0, 0.0), math.inf, (0.0, 0.0, 0.0))
    # serial: each controlled joint's child link is an ancestor of the next one's (and of the hand)
    parent = {j: pb.getJointInfo(robot, j, physicsClientId=c)[16] for j in range(pb.getNumJoints(robot, physicsClientId=c))}

    def ancestors(link: int) -> set[int]:
        out = set()
        while link != -1:
            out.add(link)
            link = parent[link]
        return out

    hand = ancestors(world.end_effector_link)
    if any(chain[k] not in ancestors(chain[k + 1]) for k in range(len(chain) - 1)) or chain[-1] not in hand:
        return unbounded
    saved = world.configuration()
    lo, hi = world.joint_limits
    origins, wrist_offsets = [], []
    for k in range(4):
        q = [l + (h - l) * ((0.17 + 0.29 * k + 0.13 * i) % 1.0) for i, (l, h) in enumerate(zip(lo, hi))]
        world.set_configuration(q)
        states = pb.getLinkStates(robot, chain, computeForwardKinematics=True, physicsClientId=c)
        origins.append([tuple(st[4]) for st in states])
        wrist_offsets.append((world.end_effector_pose().inverse() * Pose(origins[-1][-1])).position)
    world.set_configuration(saved)
    still = [i for i in range(len(chain)) if max(math.dist(o[i], origins[0][i]) for o in origins) < 1e-5]   # float32 kinematics
    if not still:
        return unbounded
    first = still[-1] if still == list(range(len(still))) else still[0]
    radius = sum(max(math.dist(o[i], o[i + 1]) for o in origins) for i in range(first, len(chain) - 1))
    wrist = wrist_offsets[0]
    if any(math.dist(w, wrist) > 1e-5 for w in wrist_offsets):
        return unbounded
    return Reach(tuple(origins[0][first]), radius, tuple(wrist))   # type: ignore[arg-type]


def create_box(client: int, spec: BodySpec) -> int:
    """Create a scene box in a pybullet client; movable boxes get a mass so that Bullet pairs them with static ones."""
    col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=spec.half_extents, physicsClientId=client)
    vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=spec.half_extents, rgbaColor=spec.color,
                               physicsClientId=client)
    return pb.createMultiBody(baseMass=1.0 if spec.movable else 0.0, baseCollisionShapeIndex=col,
                              baseVisualShapeIndex=vis, basePosition=spec.pose.position,
                              baseOrientation=spec.pose.orientation, physicsClientId=client)


def rigid_groups(parent: dict[int, int], fixed: dict[int, bool]) -> dict[int, int]:
    """Group the links of a tree (base = -1) that fixed joints join rigidly: link -> group root."""
    groups: dict[int, int] = {-1: -1}

    def root(link: int) -> int:
        while link != -1 and fixed[link]:
            link = parent[link]
        return link

    for link in parent:
        groups[link] = root(link)
    return groups
