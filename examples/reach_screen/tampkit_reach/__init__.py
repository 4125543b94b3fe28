"""An example tampkit plugin: a reachability screen for picks and places."""

from __future__ import annotations

import math
from dataclasses import dataclass

from tampkit.core.errors import InputError
from tampkit.core.feasibility import CheckerContext, CheckerSpec, FeasibilityQuery, FeasibilityResult
from tampkit.plugins import hookimpl


@dataclass
class ReachSettings:
    """checkers.reach.KEY: OmegaConf checks the types, __post_init__ the ranges."""

    max_reach: float = 1.0          # metres from the shoulder to the farthest reachable target
    shoulder_height: float = 0.36   # metres from the robot's base up to its shoulder

    def __post_init__(self):
        if not 0 < self.max_reach < 10:
            raise InputError(f"expected metres from 0 to 10, got {self.max_reach}", source="max_reach")


class ReachScreen:
    """Rejects targets farther than max_reach metres from the shoulder (base + shoulder_height)."""

    name = "reach"
    refines = False

    def __init__(self, context: CheckerContext):
        s: ReachSettings = context.settings           # checked as composed: read by attribute
        base = context.scene.robot.base_pose.position
        self.shoulder = (base[0], base[1], base[2] + s.shoulder_height)
        self.max_reach = s.max_reach

    def check(self, query: FeasibilityQuery) -> FeasibilityResult:
        d = math.dist(self.shoulder, query.target_pose.position)
        ok = d <= self.max_reach
        # a smooth score, so that a pipeline can log how close the call was
        p = 1.0 / (1.0 + math.exp((d - self.max_reach) / 0.02))
        return FeasibilityResult(ok, self.name, probability=p,
                                 reason="" if ok else f"target {d:.2f} m from the shoulder")

    def close(self) -> None:
        pass


SPEC = CheckerSpec(name="reach", factory=ReachScreen, refines=False,
                   description="example plugin: rejects targets out of the arm's reach",
                   settings=ReachSettings)


@hookimpl
def tampkit_register_checkers():
    return [SPEC]
