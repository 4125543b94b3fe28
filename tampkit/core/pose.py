"""Rigid poses (position + xyzw quaternion, pybullet's convention) and their composition."""

from __future__ import annotations

import math
from dataclasses import dataclass

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


@dataclass(frozen=True)
class Pose:
    """A rigid transform: position in metres and orientation as an (x, y, z, w) quaternion."""

    position: Vec3 = (0.0, 0.0, 0.0)
    orientation: Quat = (0.0, 0.0, 0.0, 1.0)

    def __mul__(self, other: "Pose") -> "Pose":
        """Compose: (self * other) maps other's frame through self's."""
        p = _rotate(self.orientation, other.position)
        pos = (self.position[0] + p[0], self.position[1] + p[1], self.position[2] + p[2])
        return Pose(pos, _qmul(self.orientation, other.orientation))

    def inverse(self) -> "Pose":
        """The inverse transform."""
        qi = (-self.orientation[0], -self.orientation[1], -self.orientation[2], self.orientation[3])
        p = _rotate(qi, self.position)
        return Pose((-p[0], -p[1], -p[2]), qi)

    def to_json(self) -> dict:
        """The plan document's form: {"position": [3], "orientation": [4]}."""
        return {"position": [float(v) for v in self.position],
                "orientation": [float(v) for v in self.orientation]}

    @staticmethod
    def from_json(data: dict) -> "Pose":
        """Inverse of to_json."""
        return Pose(tuple(float(v) for v in data["position"]),  # type: ignore[arg-type]
                    tuple(float(v) for v in data["orientation"]))  # type: ignore[arg-type]


def quat_from_euler(roll: float, pitch: float, yaw: float) -> Quat:
    """Quaternion of the extrinsic x-y-z rotation (pybullet's getQuaternionFromEuler)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def _qmul(a: Quat, b: Quat) -> Quat:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def _rotate(q: Quat, v: Vec3) -> Vec3:
    x, y, z, w = q
    # v' = v + 2w (u x v) + 2 u x (u x v), u = (x, y, z)
    cx = y * v[2] - z * v[1]
    cy = z * v[0] - x * v[2]
    cz = x * v[1] - y * v[0]
    dx = y * cz - z * cy
    dy = z * cx - x * cz
    dz = x * cy - y * cx
    return (v[0] + 2 * (w * cx + dx), v[1] + 2 * (w * cy + dy), v[2] + 2 * (w * cz + dz))
