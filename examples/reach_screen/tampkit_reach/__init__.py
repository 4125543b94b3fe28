"""An example tampkit plugin: a reachability screen for picks and places."""

from __future__ import annotations

import math

from tampkit.core.errors import InputError
from tampkit.core.feasibility import CheckerContext, CheckerSpec, FeasibilityQuery, FeasibilityResult
from tampkit.plugins import hookimpl

DEFAULTS = {"max_reach": 1.0, "shoulder_height": 0.36}


class ReachScreen:
    """Rejects targets farther than max_reach metres from the shoulder (base + shoulder_height)."""

    name = "reach"
    refines = False

    def __init__(self, context: CheckerContext):
        unknown = set(context.settings) - set(DEFAULTS)
        if unknown:
            raise InputError("unknown setting", source=f"checkers.reach.{sorted(unknown)[0]}")
        s = {**DEFAULTS, **context.settings}
        base = context.scene.robot.base_pose.position
        self.shoulder = (base[0], base[1], base[2] + float(s["shoulder_height"]))
        self.max_reach = float(s["max_reach"])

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
                   defaults=DEFAULTS)


@hookimpl
def tampkit_register_checkers():
    return [SPEC]
