"""A minimal tampkit checker: a top grasp fails when a taller box stands within `gap` metres."""
import math
from dataclasses import dataclass

from tampkit.core.feasibility import CheckerContext, CheckerSpec, FeasibilityQuery, FeasibilityResult
from tampkit.plugins import hookimpl


@dataclass
class TallNeighboursSettings:
    gap: float = 0.08        # metres: a taller box nearer than this to the target blocks a top grasp


class TallNeighbours:
    name, refines = "tall_neighbours", False              # a screen: it only prunes

    def __init__(self, context: CheckerContext):
        self.scene, self.gap = context.scene, context.settings.gap     # a TallNeighboursSettings

    def check(self, query: FeasibilityQuery) -> FeasibilityResult:
        top = lambda body, pose: pose.position[2] + self.scene.body(body).half_extents[2]
        mine = top(query.body, query.target_pose)
        near = tuple(sorted(b for b, pose in query.state.poses.items() if b != query.body and top(b, pose) > mine
                            and math.dist(pose.position[:2], query.target_pose.position[:2]) < self.gap))
        ok = not (query.kind == "pick" and query.direction == "+z" and near)
        return FeasibilityResult(ok, self.name, culprits=() if ok else near, reason="" if ok else "taller neighbours")

    def close(self) -> None:
        pass


@hookimpl
def tampkit_register_checkers():
    return [CheckerSpec("tall_neighbours", TallNeighbours, refines=False, settings=TallNeighboursSettings,
                        description="example: a top grasp fails beside a taller box")]
