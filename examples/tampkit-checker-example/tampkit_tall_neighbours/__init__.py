"""A minimal tampkit checker: a top grasp fails when a taller box stands within `gap` metres."""
import math

from tampkit.core.feasibility import CheckerContext, CheckerSpec, FeasibilityQuery, FeasibilityResult
from tampkit.plugins import hookimpl


class TallNeighbours:
    name, refines = "tall_neighbours", False              # a screen: it only prunes

    def __init__(self, context: CheckerContext):
        self.scene, self.gap = context.scene, float(context.settings["gap"])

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
    return [CheckerSpec("tall_neighbours", TallNeighbours, refines=False, defaults={"gap": 0.08},
                        description="example: a top grasp fails beside a taller box")]
