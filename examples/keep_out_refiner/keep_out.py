"""A refiner that says why a step fails: a place inside a keep-out box fails at arrival, and no body
that moves can change that; every other step goes to the motion planner (docs/writing-a-checker.md)."""
from dataclasses import dataclass, field
from typing import List

from tampkit.core.failure import Failure, Stage
from tampkit.core.feasibility import CheckerContext, CheckerSpec, FeasibilityQuery, FeasibilityResult
from tampkit.feasibility.motion import MotionChecker
from tampkit.feasibility.settings import MotionSettings


@dataclass
class KeepOutSettings:
    box: List[List[float]] = field(default_factory=lambda: [[0.3, -0.35], [0.6, -0.2]])   # [[x, y] low, [x, y] high]


class KeepOut:
    name, refines = "keep_out", True                     # a refiner: it returns trajectories

    def __init__(self, context: CheckerContext):
        (self.x0, self.y0), (self.x1, self.y1) = context.settings.box
        self.motion = MotionChecker(CheckerContext(context.scene, MotionSettings(), context.seed))

    def check(self, query: FeasibilityQuery) -> FeasibilityResult:
        x, y = query.target_pose.position[:2]
        if query.kind == "place" and self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1:
            # blocking=[]: no alternative that moving a body could free; a fact about the scene
            return FeasibilityResult(False, self.name, probability=0.0, reason="target inside the keep-out box",
                                     failure=Failure(Stage.ARRIVAL, blocking=[]))
        return self.motion.check(query)                  # a trajectory, or the motion planner's Failure

    def close(self) -> None:
        self.motion.close()


SPEC = CheckerSpec("keep_out", KeepOut, refines=True, settings=KeepOutSettings,
                   description="example: no place inside a keep-out box; the motion planner for the rest")
