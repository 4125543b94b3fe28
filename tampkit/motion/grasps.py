"""Grasp candidates for a box: where the tool point goes for each grasp direction of the box frame.

Conventions (those of the shipped gripper, see docs/motion.md): the end-effector (tool) frame sits
midway between the fingertips, its z axis points out of the hand (the approach direction) and its
y axis is the finger (closing) axis. A grasp in direction d (a face of the box, "+z" = the top)
puts the tool z axis along -d, the tool point on the box's centre line at

    centre + d * (half extent along d + offset - depth)

so the fingertips reach `depth` past the face (offset shifts the whole hand outwards), and
approaches it from `approach` metres further out along d (the pre-grasp). A top grasp has four
yaws of the finger axis about the vertical (0, 90, 180, 270 degrees); a side grasp keeps the
fingers horizontal and has two (the hand flipped about its approach axis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tampkit.core.state import Grasp
from tampkit.core.pose import Pose, Quat, Vec3
from tampkit.world.scene import DIRECTIONS

_AXES: dict[str, Vec3] = {"+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0), "+y": (0.0, 1.0, 0.0),
                          "-y": (0.0, -1.0, 0.0), "+z": (0.0, 0.0, 1.0)}
DEFAULT_DEPTH = 0.025      # fingertips 2.5 cm past the face: the palm stays clear of a 5 cm box's top
DEFAULT_APPROACH = 0.05


@dataclass(frozen=True)
class GraspCandidate:
    """One way to hold a box: the grasp (body pose in the tool frame) and its straight-line approach."""

    name: str                  # e.g. "+z/yaw90"
    grasp: Grasp
    approach: float            # pre-grasp distance along the direction (metres)

    def tool_pose(self, body_pose: Pose) -> Pose:
        """Where the tool frame must be to hold a body that stands at body_pose."""
        return body_pose * self.grasp.body_in_hand.inverse()

    def pregrasp_pose(self, body_pose: Pose) -> Pose:
        """The tool pose `approach` metres back from the grasp, along the tool's -z (out along d)."""
        return pregrasp(self.tool_pose(body_pose), self.approach)


def pregrasp(tool_pose: Pose, distance: float) -> Pose:
    """A tool pose moved back by distance along its own approach axis (-z of the tool frame)."""
    return tool_pose * Pose((0.0, 0.0, -distance))


def grasp_candidates(half_extents: tuple[float, float, float], direction: str, *,
                     depth: float = DEFAULT_DEPTH, offset: float = 0.0,
                     approach: float = DEFAULT_APPROACH) -> list[GraspCandidate]:
    """All grasp candidates of a box (half extents in its own frame) for one direction, in a fixed order."""
    if direction not in _AXES:
        raise ValueError(f"unknown grasp direction {direction!r} (expected one of {', '.join(DIRECTIONS)})")
    d = _AXES[direction]
    axis = next(i for i in range(3) if d[i] != 0.0)
    # never push the fingertips past the box centre: the hand would have to enter the box
    reach = half_extents[axis] + offset - min(depth, half_extents[axis])
    tool_position = (d[0] * reach, d[1] * reach, d[2] * reach)
    z = (-d[0], -d[1], -d[2])
    if direction == "+z":
        options = [(f"+z/yaw{deg}", (math.cos(math.radians(deg)), math.sin(math.radians(deg)), 0.0))
                   for deg in (0, 90, 180, 270)]
    else:
        # finger axis horizontal and perpendicular to d: the box's other horizontal axis
        h = (0.0, 1.0, 0.0) if axis == 0 else (1.0, 0.0, 0.0)
        options = [(f"{direction}/flip0", h), (f"{direction}/flip1", (-h[0], -h[1], -h[2]))]
    out = []
    for name, y in options:
        x = _cross(y, z)
        tool_in_body = Pose(tool_position, _quat_from_axes(x, y, z))
        out.append(GraspCandidate(name, Grasp(direction, tool_in_body.inverse()), approach))
    return out


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _quat_from_axes(x: Vec3, y: Vec3, z: Vec3) -> Quat:
    """Quaternion (xyzw) of the rotation whose matrix columns are the axes x, y, z."""
    m00, m01, m02 = x[0], y[0], z[0]
    m10, m11, m12 = x[1], y[1], z[1]
    m20, m21, m22 = x[2], y[2], z[2]
    trace = m00 + m11 + m22
    # Shepperd's method: pivot on the largest of trace and diagonal for numerical stability
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = ((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s)
    elif m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        q = (0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s)
    elif m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        q = ((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
        q = ((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s)
    n = math.sqrt(sum(v * v for v in q))
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)
