"""The feasibility-checker contract: a query about one action, and the checker's answer.

A checker answers whether one pick or place can be carried out from the world state before the
step. Screens (learned classifiers) only prune and return no trajectory; refiners (motion
planners) return the joint trajectory that carries the step out. The IDTMP interface asks the
checkers of a pipeline in order and stops at the first "infeasible".
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol, Sequence, runtime_checkable

from tampkit.world.pose import Pose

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


@dataclass(frozen=True)
class FeasibilityQuery:
    """One step to check: a pick of a body, or a place of the held body at a target pose."""

    kind: str                  # "pick" | "place"
    body: str                  # the target body
    direction: str             # grasp direction of the body frame: "+x" "-x" "+y" "-y" "+z"
    target_pose: Pose          # pick: the body's pose now; place: the pose it is put at
    state: WorldState          # before the step
    action: str = ""           # the ground action, for messages: "(pick-up green region1_0_0 pz)"


@dataclass
class FeasibilityResult:
    """A checker's answer; trajectory, attached and grasp are filled by refiners on success."""

    feasible: bool
    checker: str
    probability: float | None = None
    trajectory: list[Configuration] | None = None   # first waypoint = the state's configuration
    attached: str | None = None                     # body carried along the trajectory
    grasp: Grasp | None = None                      # the grasp held after the step (pick) or used (place)
    culprits: tuple[str, ...] = ()                  # bodies that make the step infeasible
    reason: str = ""
    time: float = 0.0
    details: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class FeasibilityChecker(Protocol):
    """What every checker implements; `refines` says whether it returns trajectories.

    A checker may also define `check_batch(queries) -> list[FeasibilityResult]` to answer many
    queries at once (the learned screens score a whole plan in one forward pass); `check_all`
    uses it when it exists and otherwise asks `check` query by query, so a checker without it works
    unchanged.
    """

    name: str
    refines: bool

    def check(self, query: FeasibilityQuery) -> FeasibilityResult:
        """Answer one query."""
        ...

    def close(self) -> None:
        """Release resources (physics clients, models)."""
        ...


def check_all(checker: FeasibilityChecker, queries: Sequence[FeasibilityQuery]) -> list[FeasibilityResult]:
    """The checker's answers to queries, in order: its `check_batch` if it has one, else `check` one by one."""
    batch = getattr(checker, "check_batch", None)
    if callable(batch):
        out = list(batch(list(queries)))
        if len(out) != len(queries):
            raise RuntimeError(f"checker {checker.name!r}: check_batch answered {len(out)} of {len(queries)} queries")
        return out
    return [checker.check(q) for q in queries]


@dataclass(frozen=True)
class CheckerContext:
    """What a checker factory receives: the scene, the checker's settings and the run's seed."""

    scene: Any                  # tampkit.world.scene.Scene
    settings: Mapping[str, Any]
    seed: int


@dataclass(frozen=True)
class CheckerSpec:
    """A registered checker: its name, factory and whether it refines (returns trajectories)."""

    name: str
    factory: Callable[[CheckerContext], FeasibilityChecker] | str   # or "module:attr", imported on first use
    refines: bool
    description: str = ""
    defaults: Mapping[str, Any] = field(default_factory=dict)   # its settings and their defaults
