"""Inverse kinematics that respects joint limits and collisions, with seeded random restarts.

pybullet's `calculateInverseKinematics` ignores joint limits, and its null-space variant was
imprecise on these machines (see shared/notes/dependencies.md). What works: plain IK, re-solved a
few times from its own last answer (about 1e-6 m after ~3 rounds), started from a given seed and
then from random configurations. An answer counts only if it reaches the target within tolerance
and lies within the joint limits (after wrapping revolute joints by 2*pi, which pybullet does not
do); it is accepted if it is also collision-free. When no answer is collision-free, the result
says what the in-limit answers collided with: that is how the motion checker names culprits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np
from tampkit.world.bullet import pb

from tampkit.core.state import Grasp
from tampkit.core.pose import Pose
from tampkit.world.world import World

Configuration = tuple[float, ...]
POSITION_TOLERANCE = 1e-4      # metres
ORIENTATION_TOLERANCE = 1e-3   # radians
_REFINEMENTS = 6               # IK rounds per attempt, each from the previous answer


@dataclass
class IKResult:
    """The outcome of an IK search: a valid configuration or why there is none."""

    configuration: Configuration | None
    attempts: int = 0
    converged: int = 0                      # attempts that reached the target
    in_limit: int = 0                       # ... and lay within the joint limits
    collisions: list[frozenset[str]] = field(default_factory=list)   # per in-limit colliding answer

    @property
    def blocking(self) -> frozenset[str]:
        """Every body that some in-limit answer collided with."""
        return frozenset().union(*self.collisions) if self.collisions else frozenset()


def pose_error(a: Pose, b: Pose) -> tuple[float, float]:
    """(position error in metres, rotation angle in radians) between two poses."""
    dp = math.dist(a.position, b.position)
    dot = abs(sum(x * y for x, y in zip(a.orientation, b.orientation)))
    # 2*asin(|vector part of a^-1 b|) is accurate near zero, unlike 2*acos(dot) with float32 input
    angle = 2.0 * math.asin(min(1.0, math.sqrt(max(0.0, 1.0 - dot * dot))))
    return dp, angle


def wrap_into_limits(world: World, q: Sequence[float]) -> Configuration:
    """Shift revolute joint values by multiples of 2*pi into their limits where possible."""
    out = []
    for v, lo, hi in zip(q, world.lower_limits, world.upper_limits):
        if v < lo or v > hi:
            w = v - 2.0 * math.pi * round(v / (2.0 * math.pi))
            if lo <= w <= hi:
                v = w
        out.append(float(v))
    return tuple(out)


def solve_once(world: World, target: Pose, seed: Sequence[float], *,
               position_tolerance: float = POSITION_TOLERANCE,
               orientation_tolerance: float = ORIENTATION_TOLERANCE) -> Configuration | None:
    """One IK attempt from seed: the configuration reaching target (not limit- or collision-checked), or None."""
    world.set_configuration(seed)
    dof_pos = {j: k for k, j in enumerate(world.dof_indices)}
    pick = [dof_pos[j] for j in world.joint_indices]
    for _ in range(_REFINEMENTS):
        out = pb.calculateInverseKinematics(world.robot, world.end_effector_link, target.position,
                                            target.orientation, maxNumIterations=50,
                                            residualThreshold=1e-8, physicsClientId=world.client)
        q = tuple(float(out[k]) for k in pick)
        world.set_configuration(q)
        dp, da = pose_error(world.end_effector_pose(), target)
        if dp <= position_tolerance and da <= orientation_tolerance:
            return q
    return None


def solve_ik(world: World, target: Pose, rng: np.random.Generator, *,
             seeds: Iterable[Sequence[float]] = (), attempts: int = 8,
             attached: str | None = None, grasp: Grasp | None = None, ignore: Iterable[str] = (),
             check_collisions: bool = True) -> IKResult:
    """Find an in-limit, collision-free configuration putting the end effector at target.

    Tries the given seeds first (e.g. the current configuration, for an answer near it), then
    random configurations drawn from rng, `attempts` tries in all.
    """
    ignore = tuple(ignore)
    result = IKResult(None)
    seed_list = [tuple(s) for s in seeds][:attempts]
    lo = np.asarray(world.lower_limits)
    hi = np.asarray(world.upper_limits)
    for k in range(attempts):
        seed = seed_list[k] if k < len(seed_list) else tuple(rng.uniform(lo, hi).tolist())
        result.attempts += 1
        q = solve_once(world, target, seed)
        if q is None:
            continue
        result.converged += 1
        q = wrap_into_limits(world, q)
        if not world.within_limits(q):
            continue
        result.in_limit += 1
        if check_collisions:
            hits = world.collisions(q, attached=attached, grasp=grasp, ignore=ignore)
            if hits:
                result.collisions.append(hits)
                continue
        result.configuration = q
        return result
    return result


def cartesian_path(world: World, start: Sequence[float], target: Pose, *, step: float = 0.01,
                   max_joint_step: float = 0.25) -> list[Configuration] | None:
    """Joint waypoints moving the end effector on a straight line (slerp for rotation) from its pose at start to target.

    Each waypoint is solved from the previous one, `step` metres apart, so the robot follows the
    line instead of a joint-space chord; None if some waypoint is unreachable, out of limits, or
    needs a jump of more than max_joint_step radians (a branch switch). Not collision-checked.
    """
    begin = world.end_effector_pose(start)
    dist = math.dist(begin.position, target.position)
    _, angle = pose_error(begin, target)
    n = max(1, int(math.ceil(max(dist / step, angle / 0.1))))
    path = [tuple(float(v) for v in start)]
    for i in range(1, n + 1):
        t = i / n
        pose = Pose(tuple(a + t * (b - a) for a, b in zip(begin.position, target.position)),
                    slerp(begin.orientation, target.orientation, t))
        q = solve_once(world, pose, path[-1])
        if q is None:
            return None
        q = wrap_near(q, path[-1])
        if not world.within_limits(q) or max(abs(a - b) for a, b in zip(q, path[-1])) > max_joint_step:
            return None
        path.append(q)
    return path


def wrap_near(q: Sequence[float], ref: Sequence[float]) -> Configuration:
    """Shift each joint value by multiples of 2*pi to lie nearest to ref (pybullet may answer q + 2*pi)."""
    return tuple(float(v - 2.0 * math.pi * round((v - r) / (2.0 * math.pi))) for v, r in zip(q, ref))


def slerp(a: Sequence[float], b: Sequence[float], t: float) -> tuple[float, float, float, float]:
    """Spherical linear interpolation of xyzw quaternions."""
    dot = sum(x * y for x, y in zip(a, b))
    if dot < 0.0:                         # take the short way round
        b = [-v for v in b]
        dot = -dot
    if dot > 0.9995:
        q = [x + t * (y - x) for x, y in zip(a, b)]
    else:
        theta = math.acos(dot)
        s = math.sin(theta)
        wa, wb = math.sin((1 - t) * theta) / s, math.sin(t * theta) / s
        q = [wa * x + wb * y for x, y in zip(a, b)]
    n = math.sqrt(sum(v * v for v in q))
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)
