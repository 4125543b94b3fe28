"""Labels of a sampled scene: can the target be picked from the robot's initial configuration, per direction.

The answer is the `motion` checker's, with the settings planning uses (`checkers.motion.*`), so a
learned checker learns exactly what the planner's own refiner would find: IK with restarts, the
collisions of the hand and arm with the table, the neighbours and the target itself, the straight
approach, and a path from the initial configuration. Culprit analysis is switched off: it runs
only after a step has failed and names blockers; it never changes the verdict.

Each label carries why it failed (`FAILURES`: the motion checker's failure kinds) and a bit mask of
what the in-limit IK answers collided with (`HIT_BITS`), so that the label mix can be inspected.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from tampkit.feasibility.motion import MotionChecker
from tampkit.core.feasibility import CheckerContext, FeasibilityQuery, WorldState
from tampkit.feasibility.sampler import RobotSetup
from tampkit.world.scene import DIRECTIONS, Scene
from tampkit.world.world import SELF

# failure codes stored per label; 0 is feasible
FAILURES = ("feasible", "reach", "ik", "collision", "approach", "path", "other", "occupied")
FAILURE_TEXT = {"feasible": "feasible", "reach": "beyond the arm's reach (no IK tried)",
                "ik": "no IK solution within the joint limits", "collision": "every IK solution collides",
                "approach": "straight approach blocked", "path": "no path from the initial configuration",
                "other": "other (start configuration, ...)",
                "occupied": "the target's pose meets another body (a placing pose IDTMP may ask about)"}
# what the IK answers of a failed label collided with
HIT_BITS = {"support": 1, "neighbour": 2, "target": 4, "robot": 8, "static": 16}


@dataclass(frozen=True)
class SceneLabels:
    """The five labels of one scene (in DIRECTIONS order) with failure codes and collision masks."""

    feasible: tuple[bool, ...]
    failures: tuple[int, ...]
    hits: tuple[int, ...]
    wall_clock_limited: bool = False       # some path search was ended by wall time (load-dependent)


class Labeller:
    """Labels scenes of one robot set-up with one motion checker, reused from scene to scene."""

    def __init__(self, setup: RobotSetup, motion_settings: Mapping[str, Any] | None = None):
        self.setup = setup
        self.settings = {**dict(motion_settings or {}), "culprit_analysis": False}
        self._checker: MotionChecker | None = None

    def _use(self, scene: Scene, seed: int) -> MotionChecker:
        if self._checker is None:
            self._checker = MotionChecker(CheckerContext(scene, self.settings, seed))
        else:
            self._checker.use_scene(scene, seed)
        return self._checker

    def start_valid(self, scene: Scene) -> bool:
        """Whether the robot's initial configuration is collision-free in scene (else: sample another)."""
        checker = self._use(scene, 0)
        return not checker.world.collisions(scene.robot.initial_configuration)

    def label(self, scene: Scene, seed: int) -> SceneLabels:
        """The motion checker's answers for picking `target` in each direction (run seed = seed)."""
        checker = self._use(scene, seed)
        target = scene.body("target")
        state = WorldState({b.name: b.pose for b in scene.movable}, tuple(scene.robot.initial_configuration))
        feasible, failures, hits = [], [], []
        wall = False
        roles = {b.name: ("target" if b.name == "target" else "neighbour" if b.movable
                          else "support" if b.name == "table" else "static") for b in scene.bodies}
        roles[SELF] = "robot"
        checker.world.set_state(state)
        blocked = checker.world.body_collisions("target", target.pose)
        if blocked:
            # the pick of a body inside another is no question a planner asks; its place there is, and
            # the motion checker refuses that place outright, whatever the direction
            mask = 0
            for name in blocked:
                mask |= HIT_BITS[roles.get(name, "static")]
            n = len(DIRECTIONS)
            return SceneLabels((False,) * n, (FAILURES.index("occupied"),) * n, (mask,) * n, False)
        for d in DIRECTIONS:
            # the query `tampkit check` asks of the exported pack (tampkit.feasibility.export)
            args = ("target", "spot_0_0", _object(d))
            res = checker.check(FeasibilityQuery("pick", "target", d, target.pose, state,
                                                 f"(pick-up {' '.join(args)})", location="spot_0_0", region="spot",
                                                 action_name="pick-up", action_args=args))
            failure = res.failure
            kind = ("feasible" if res.feasible else
                    failure.kind.value if failure is not None and failure.kind is not None else "other")
            feasible.append(bool(res.feasible))
            failures.append(FAILURES.index(kind) if kind in FAILURES else FAILURES.index("other"))
            mask = 0
            for name in (failure.collisions if failure is not None else ()):
                mask |= HIT_BITS[roles.get(name, "static")]
            hits.append(mask)
            wall |= bool(res.details.get("wall_clock_limited"))
        return SceneLabels(tuple(feasible), tuple(failures), tuple(hits), wall)

    def close(self) -> None:
        """Release the motion checker's pybullet client."""
        if self._checker is not None:
            self._checker.close()
            self._checker = None


def _object(direction: str) -> str:
    from tampkit.feasibility.sampler import DIRECTION_OBJECTS

    return next(o for o, d in DIRECTION_OBJECTS.items() if d == direction)
