"""The geometric state before a step: where the movable bodies stand, the robot's joints, what it holds."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from tampkit.core.pose import Pose

Configuration = tuple[float, ...]


@dataclass(frozen=True)
class Grasp:
    """How a body is held: its grasp direction and the body's pose in the end-effector frame."""

    direction: str
    body_in_hand: Pose


@dataclass(frozen=True)
class WorldState:
    """The geometric state before a step: poses of the movable bodies, robot configuration, held body."""

    poses: Mapping[str, Pose]                 # every movable body that is not held
    configuration: Configuration
    held: str | None = None
    grasp: Grasp | None = None
    held_pose: Pose | None = None             # where the held body stood when it was picked

    def key(self) -> tuple:
        """A hashable summary (for caching answers)."""
        return (tuple(sorted((b, p.position, p.orientation) for b, p in self.poses.items())),
                tuple(round(q, 9) for q in self.configuration), self.held,
                None if self.grasp is None else (self.grasp.direction, self.grasp.body_in_hand))
