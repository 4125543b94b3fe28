"""What a learned checker knows: the ranges of the scenes it was trained on, and the queries outside them.

Training records, in the model card, the ranges its dataset spans (`TrainedDomain`): the target's
size, where it stands relative to the robot base (reach and height of its bottom), how many movable
neighbours share its image window and how tall and large they are, how many static bodies other
than its support lie in the window, whether boxes were ever turned off the axes, and whether any
body ever stood above the target. A query whose view falls outside these ranges is one the network
never saw anything like: the checker abstains (passes it to the refiner unscreened and counts it)
rather than guess. Ranges are widened by small margins (`MARGINS`) so that a query at the edge of
the data still counts as inside.

Views are the rows every learned checker builds (boxes (K, 7): x y z hx hy hz yaw; roles), the same
for shards and queries, so the check means the same at training and at query time.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Mapping

import numpy as np

from tampkit.feasibility.sampler import EMPTY, NEIGHBOUR, STATIC, SUPPORT, TARGET

MARGINS = {"size": 0.005, "reach": 0.02, "height": 0.02, "yaw": math.radians(1.0)}


@dataclass
class TrainedDomain:
    """Ranges of the views a network was trained on (see the module docstring); lengths in metres."""

    target_half_extents_min: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    target_half_extents_max: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    reach: list[float] = field(default_factory=lambda: [0.0, 0.0])          # horizontal distance from the base
    height: list[float] = field(default_factory=lambda: [0.0, 0.0])         # target bottom above the base
    neighbours_max: int = 0                                                # movable bodies in the window
    neighbour_top_max: float = 0.0                                         # their tops above the target's bottom
    neighbour_half_extent_max: float = 0.0
    statics_max: int = 0                                                   # static bodies in the window, support aside
    turned: bool = False                                                   # any body off the axes (yaw)
    overhead: bool = False                                                 # any body above the target
    unsupported: bool = False                                              # any target standing on nothing
    window: float = 0.5                                                    # the side of the window counted in
    scenes: int = 0

    def to_json(self) -> dict:
        """The card's form."""
        return {k: (round(v, 5) if isinstance(v, float) else v) for k, v in asdict(self).items()}

    @staticmethod
    def from_json(d: Mapping[str, Any]) -> "TrainedDomain":
        """Inverse of to_json (unknown keys ignored)."""
        names = TrainedDomain.__dataclass_fields__
        return TrainedDomain(**{k: v for k, v in d.items() if k in names})

    def outside(self, boxes: np.ndarray, roles: np.ndarray, base_position) -> str:
        """Why a view lies outside the trained ranges ("" when inside)."""
        v = _describe(boxes, roles, base_position, self.window)
        m = MARGINS
        lo, hi = np.asarray(self.target_half_extents_min), np.asarray(self.target_half_extents_max)
        he = np.asarray(v["target_half_extents"])
        if np.any(he < lo - m["size"]) or np.any(he > hi + m["size"]):
            return f"target size {_cm(2 * he)} outside the trained {_cm(2 * lo)} to {_cm(2 * hi)}"
        if not self.reach[0] - m["reach"] <= v["reach"] <= self.reach[1] + m["reach"]:
            return f"reach {v['reach']:.2f} m outside the trained {self.reach[0]:.2f}-{self.reach[1]:.2f} m"
        if not self.height[0] - m["height"] <= v["height"] <= self.height[1] + m["height"]:
            return (f"height {v['height']:+.2f} m above the base outside the trained "
                    f"{self.height[0]:+.2f} to {self.height[1]:+.2f} m")
        if v["neighbours"] > self.neighbours_max:
            return f"{v['neighbours']} movable neighbours in the window (trained with at most {self.neighbours_max})"
        if v["neighbours"] and v["neighbour_top"] > self.neighbour_top_max + m["height"]:
            return (f"a neighbour's top {v['neighbour_top']:.2f} m above the target's bottom (trained up to "
                    f"{self.neighbour_top_max:.2f} m)")
        if v["neighbours"] and v["neighbour_half_extent"] > self.neighbour_half_extent_max + m["size"]:
            return f"a neighbour {2 * v['neighbour_half_extent']:.2f} m wide (trained up to {2 * self.neighbour_half_extent_max:.2f} m)"
        if v["statics"] > self.statics_max:
            return f"{v['statics']} static bodies beside the support in the window (trained with at most {self.statics_max})"
        if v["turned"] and not self.turned:
            return "a body turned off the axes (trained on axis-aligned boxes only)"
        if v["overhead"] and not self.overhead:
            return "a body above the target (never in training)"
        if not v["supported"] and not self.unsupported:
            return "the target stands on nothing (trained only on targets on a support or a box)"
        return ""

    def outside_batch(self, boxes: np.ndarray, roles: np.ndarray, base_position) -> list[str]:
        """`outside` of each view of a batch (boxes (N, K, 7), roles (N, K), EMPTY rows padding).

        The tests all at once, with the same arithmetic as `outside`; a view that fails one is
        described by `outside` itself, for the same reason in the same words.
        """
        boxes, roles = np.asarray(boxes, np.float64), np.asarray(roles)
        if not len(boxes):
            return []
        m, half = MARGINS, self.window / 2
        x, y, z, hx, hy, hz, yaw = (boxes[..., i] for i in range(7))
        t = boxes[np.arange(len(boxes)), (roles == TARGET).argmax(axis=1)]          # (N, 7)
        bottom, top = t[:, 2] - t[:, 5], t[:, 2] + t[:, 5]
        lo = np.asarray(self.target_half_extents_min) - m["size"]
        hi = np.asarray(self.target_half_extents_max) + m["size"]
        small, large, tall = np.minimum(t[:, 3], t[:, 4]), np.maximum(t[:, 3], t[:, 4]), t[:, 5]
        bad = (small < lo[0]) | (small > hi[0]) | (large < lo[1]) | (large > hi[1]) | (tall < lo[2]) | (tall > hi[2])
        reach = np.array([math.hypot(a - base_position[0], b - base_position[1]) for a, b in t[:, :2].tolist()])
        height = bottom - base_position[2]
        bad |= ~((self.reach[0] - m["reach"] <= reach) & (reach <= self.reach[1] + m["reach"]))
        bad |= ~((self.height[0] - m["height"] <= height) & (height <= self.height[1] + m["height"]))
        dx, dy = np.abs(x - t[:, None, 0]), np.abs(y - t[:, None, 1])
        radius = np.hypot(hx, hy)
        near = (dx <= half + radius) & (dy <= half + radius) & (roles != EMPTY)
        neighbours = near & (roles == NEIGHBOUR)
        count = neighbours.sum(axis=1)
        n_top = np.where(neighbours, z + hz - bottom[:, None], -np.inf).max(axis=1)
        n_half = np.where(neighbours, np.maximum(hx, hy), -np.inf).max(axis=1)
        bad |= count > self.neighbours_max
        bad |= (count > 0) & ((n_top > self.neighbour_top_max + m["height"])
                              | (n_half > self.neighbour_half_extent_max + m["size"]))
        bad |= (near & (roles == STATIC)).sum(axis=1) > self.statics_max
        if not self.turned:
            turn = np.mod(yaw, math.pi / 2)
            bad |= ((np.minimum(turn, math.pi / 2 - turn) > m["yaw"]) & near).any(axis=1)
        if not self.overhead:
            bad |= (near & (roles != TARGET) & (z - hz > top[:, None] - 1e-3) & (dx < hx + t[:, None, 3])
                    & (dy < hy + t[:, None, 4])).any(axis=1)
        if not self.unsupported:
            bad |= ~(roles == SUPPORT).any(axis=1)      # maybe on a box: `outside` looks
        return [self.outside(boxes[k][roles[k] != EMPTY], roles[k][roles[k] != EMPTY], base_position)
                if bad[k] else "" for k in range(len(boxes))]


def trained_domain(boxes: np.ndarray, roles: np.ndarray, base_position, window: float) -> TrainedDomain:
    """The ranges a batch of views (boxes (N, K, 7), roles (N, K)) spans."""
    views = [_describe(b, r, base_position, window) for b, r in zip(np.asarray(boxes), np.asarray(roles))]
    he = np.array([v["target_half_extents"] for v in views]).reshape(-1, 3)
    with_neighbours = [v for v in views if v["neighbours"]]
    return TrainedDomain(
        target_half_extents_min=[float(x) for x in he.min(axis=0)],
        target_half_extents_max=[float(x) for x in he.max(axis=0)],
        reach=[min(v["reach"] for v in views), max(v["reach"] for v in views)],
        height=[min(v["height"] for v in views), max(v["height"] for v in views)],
        neighbours_max=max(v["neighbours"] for v in views),
        neighbour_top_max=max((v["neighbour_top"] for v in with_neighbours), default=0.0),
        neighbour_half_extent_max=max((v["neighbour_half_extent"] for v in with_neighbours), default=0.0),
        statics_max=max(v["statics"] for v in views),
        turned=any(v["turned"] for v in views),
        overhead=any(v["overhead"] for v in views),
        unsupported=any(not v["supported"] for v in views),
        window=float(window), scenes=len(views))


def _describe(boxes: np.ndarray, roles: np.ndarray, base_position, window: float) -> dict:
    """The quantities of one view that TrainedDomain bounds."""
    boxes = np.asarray(boxes, np.float64)
    roles = np.asarray(roles)
    t = boxes[int(np.argmax(roles == TARGET))]
    bottom, top = t[2] - t[5], t[2] + t[5]
    dx, dy = t[0] - base_position[0], t[1] - base_position[1]
    half = window / 2
    radius = np.hypot(boxes[:, 3], boxes[:, 4])                 # a turned footprint lies within it
    near = (np.abs(boxes[:, 0] - t[0]) <= half + radius) & (np.abs(boxes[:, 1] - t[1]) <= half + radius)
    neighbours = near & (roles == NEIGHBOUR)
    statics = near & (roles == STATIC)
    # a body above the target: its footprint meets the target's and its bottom is above the target's top
    over = near & (roles != TARGET) & (boxes[:, 2] - boxes[:, 5] > top - 1e-3) & (
        np.abs(boxes[:, 0] - t[0]) < boxes[:, 3] + t[3]) & (np.abs(boxes[:, 1] - t[1]) < boxes[:, 4] + t[4])
    yaw = np.mod(boxes[:, 6], math.pi / 2)
    turned = np.any((np.minimum(yaw, math.pi / 2 - yaw) > MARGINS["yaw"]) & near & (roles != 0))
    nb = boxes[neighbours]
    return {"target_half_extents": sorted(t[3:5].tolist()) + [float(t[5])],
            "reach": float(math.hypot(dx, dy)), "height": float(bottom - base_position[2]),
            "neighbours": int(neighbours.sum()),
            "neighbour_top": float((nb[:, 2] + nb[:, 5] - bottom).max()) if len(nb) else 0.0,
            "neighbour_half_extent": float(nb[:, 3:5].max()) if len(nb) else 0.0,
            "statics": int(statics.sum()), "turned": bool(turned), "overhead": bool(over.any()),
            "supported": bool(np.any(roles == SUPPORT)) or _on_a_box(boxes, roles, t)}


def _on_a_box(boxes: np.ndarray, roles: np.ndarray, t: np.ndarray) -> bool:
    """Whether a movable body's top is under the target's bottom centre (a stack): the image is the
    same as on a static support's, which the view marks as the support only when it is static."""
    bottom = t[2] - t[5]
    for b, r in zip(boxes, roles):
        if r == NEIGHBOUR and abs(b[2] + b[5] - bottom) <= 0.005:
            c, s = math.cos(b[6]), math.sin(b[6])
            dx, dy = t[0] - b[0], t[1] - b[1]
            if abs(c * dx + s * dy) <= b[3] and abs(-s * dx + c * dy) <= b[4]:
                return True
    return False


def _cm(v) -> str:
    return " x ".join(f"{100 * x:.1f}" for x in v) + " cm"
