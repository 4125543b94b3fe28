"""Box geometry without a physics engine: oriented-box overlap, footprints, heights, support.

The task-motion interface uses these to reason about locations before any motion query (which
locations a placed box would intersect a body at, which body a box rests on); the replay uses the
same rules to check that every released box is supported. Every box is a BodySpec-like triple
(half extents, pose); tolerances are in metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tampkit.core.pose import Pose

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Box:
    """An oriented box: half extents along its own axes, and its pose."""

    half_extents: Vec3
    pose: Pose

    def axes(self) -> np.ndarray:
        """The box's axes as the rows of a 3x3 matrix (world frame)."""
        return _rotation(self.pose.orientation).T

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) corners of the world-aligned bounding box."""
        r = np.abs(_rotation(self.pose.orientation)) @ np.asarray(self.half_extents)
        c = np.asarray(self.pose.position)
        return c - r, c + r

    @property
    def bottom(self) -> float:
        """The lowest z of the box."""
        return float(self.aabb()[0][2])

    @property
    def top(self) -> float:
        """The highest z of the box."""
        return float(self.aabb()[1][2])


def _rotation(q) -> np.ndarray:
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def penetration(a: Box, b: Box) -> float:
    """How deep two boxes interpenetrate (the smallest separating overlap, separating axis test); <= 0: apart or touching."""
    qa, qb = a.pose.orientation, b.pose.orientation
    if qa[0] == qa[1] == qb[0] == qb[1] == 0.0:
        return _upright_penetration(a, b)
    return _penetration(a, b)


def _upright_penetration(a: Box, b: Box) -> float:
    """penetration() of two boxes turned about z only, in plain floats.

    Their separating axes are z and the four axes in the plane (every cross product of two of
    their axes is z or one of those four), so five projections decide, where the general test
    takes fifteen numpy ones; the learned lessons test a box at every grid location this way.
    """
    (_, _, za, wa), (_, _, zb, wb) = a.pose.orientation, b.pose.orientation
    ca, sa = 1.0 - 2.0 * za * za, 2.0 * za * wa         # the yaw's cosine and sine
    cb, sb = 1.0 - 2.0 * zb * zb, 2.0 * zb * wb
    (ax, ay, az), (bx, by, bz) = a.half_extents, b.half_extents
    pa, pb = a.pose.position, b.pose.position
    dx, dy = pb[0] - pa[0], pb[1] - pa[1]
    depth = az + bz - abs(pb[2] - pa[2])
    if depth <= 0:
        return depth
    for ux, uy in ((ca, sa), (-sa, ca), (cb, sb), (-sb, cb)):
        overlap = (ax * abs(ca * ux + sa * uy) + ay * abs(ca * uy - sa * ux)
                   + bx * abs(cb * ux + sb * uy) + by * abs(cb * uy - sb * ux) - abs(dx * ux + dy * uy))
        if overlap < depth:
            depth = overlap
            if depth <= 0:
                return depth
    return depth


def _penetration(a: Box, b: Box) -> float:
    """penetration() of any two boxes: the separating axis test over their 15 axes."""
    ra, rb = a.axes(), b.axes()
    ea, eb = np.asarray(a.half_extents), np.asarray(b.half_extents)
    d = np.asarray(b.pose.position) - np.asarray(a.pose.position)
    axes = list(ra) + list(rb)
    for u in ra:
        for v in rb:
            c = np.cross(u, v)
            n = np.linalg.norm(c)
            if n > 1e-9:                     # parallel edges add no new axis
                axes.append(c / n)
    depth = np.inf
    for axis in axes:
        pa = float(np.sum(ea * np.abs(ra @ axis)))
        pb = float(np.sum(eb * np.abs(rb @ axis)))
        overlap = pa + pb - abs(float(d @ axis))
        depth = min(depth, overlap)
        if depth <= 0:
            return depth
    return float(depth)


def overlaps(a: Box, b: Box, tolerance: float = 1e-5) -> bool:
    """Whether the boxes penetrate deeper than tolerance (touching is not overlapping)."""
    return penetration(a, b) > tolerance


def footprints_meet(a: Box, b: Box, margin: float = 0.0) -> bool:
    """Whether the bounding boxes' xy footprints come closer than margin (overlap when margin is 0)."""
    alo, ahi = a.aabb()
    blo, bhi = b.aabb()
    return bool(np.all(alo[:2] - margin < bhi[:2]) and np.all(blo[:2] - margin < ahi[:2]))


def rests_on(top: Box, below: Box, gap: float) -> bool:
    """Whether top stands on below: its bottom within gap of below's top, its centre above below's footprint."""
    lo, hi = below.aabb()
    x, y = top.pose.position[0], top.pose.position[1]
    return (abs(top.bottom - below.top) <= gap
            and lo[0] - 1e-9 <= x <= hi[0] + 1e-9 and lo[1] - 1e-9 <= y <= hi[1] + 1e-9)


def clearance_height(footprint: Box, others: list[Box], margin: float) -> float:
    """The highest top among the boxes whose footprint comes within margin of footprint's (-inf if none)."""
    tops = [o.top for o in others if footprints_meet(footprint, o, margin)]
    return max(tops) if tops else -np.inf


def aabb_arrays(boxes: Sequence[Box]) -> tuple[np.ndarray, np.ndarray]:
    """The world-aligned bounding boxes of many boxes at once: (N, 3) lower and (N, 3) upper corners.

    One numpy pass instead of a Box.aabb() call per box: scenes with tens of thousands of bodies
    are screened with these before any exact test.
    """
    if not boxes:
        return np.zeros((0, 3)), np.zeros((0, 3))
    q = np.array([b.pose.orientation for b in boxes], dtype=float)
    x, y, z, w = q.T
    rot = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                    np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                    np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], 1)
    half = np.einsum("nij,nj->ni", np.abs(rot), np.array([b.half_extents for b in boxes], dtype=float))
    centre = np.array([b.pose.position for b in boxes], dtype=float)
    return centre - half, centre + half


def footprints_meeting(lo: np.ndarray, hi: np.ndarray, box_lo, box_hi, margin: float = 0.0) -> np.ndarray:
    """Indices of the bounding boxes (lo, hi) whose xy footprint comes closer than margin to (box_lo, box_hi)'s."""
    box_lo, box_hi = np.asarray(box_lo), np.asarray(box_hi)
    meet = np.all(lo[:, :2] - margin < box_hi[:2], axis=1) & np.all(box_lo[:2] - margin < hi[:, :2], axis=1)
    return np.flatnonzero(meet)
