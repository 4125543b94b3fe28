"""The feasibility-checker contract: a query about one action, and the checker's answer.

A checker answers whether one pick or place can be carried out from the world state before the
step. Screens (learned classifiers) only prune and return no trajectory; refiners (motion
planners) return the joint trajectory that carries the step out. The IDTMP interface asks the
checkers of a pipeline in order and stops at the first "infeasible". A refiner's "infeasible" may
carry a typed `Failure` (tampkit.core.failure): the part of the step that failed and what blocked it.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol, Sequence, runtime_checkable

from tampkit.core.failure import Failure, FailureKind, Stage
from tampkit.core.pose import Pose
from tampkit.core.state import Configuration, Grasp, WorldState

__all__ = ["CheckerContext", "CheckerSpec", "Configuration", "Failure", "FailureKind", "FeasibilityChecker",
           "FeasibilityQuery", "FeasibilityResult", "Grasp", "Pose", "Stage", "WorldState", "check_all"]

# the details keys that carried the failure before FeasibilityResult.failure (read once, for old refiners)
_LEGACY_KEYS = {"stage": "stage", "failure": "kind", "blocking": "blocking", "collisions": "collisions"}


@dataclass(frozen=True)
class FeasibilityQuery:
    """One step to check: a pick of a body, or a place of the held body at a target pose.

    Everything a checker may need is a typed field, so that no checker parses `action` (text for
    messages). The fields after `action` are filled by the task-motion interface from the ground
    action's parameters and the scene's bindings; a query made by hand may leave them out (held
    is then the state's). A place of a body that is not in hand, or a held body that is not the
    state's, is a ValueError naming the step.
    """

    kind: str                  # "pick" | "place"
    body: str                  # the target body
    direction: str             # grasp direction of the body frame: "+x" "-x" "+y" "-y" "+z"
    target_pose: Pose          # pick: the body's pose now; place: the pose it is put at
    state: WorldState          # before the step
    action: str = ""           # the ground action, for messages: "(pick-up green region1_0_0 pz)"
    location: str | None = None     # place: the location put at; pick: the one picked from (None: not known)
    region: str | None = None       # the region that location lies in ("region1"; None: not known)
    held: str | None = None         # the body in hand before the step (a place: the body placed); default: state.held
    action_name: str = ""           # the ground action's PDDL name ("pick-up"; "": not known)
    action_args: tuple[str, ...] = ()   # its PDDL arguments, in order (("green", "region1_0_0", "pz"))

    def __post_init__(self) -> None:
        at = self.action or f"{self.kind} {self.body}"
        for name in ("location", "region", "held"):
            v = getattr(self, name)
            if v is not None and not isinstance(v, str):
                raise TypeError(f"FeasibilityQuery.{name} ({at}): expected a name or None, got {type(v).__name__}")
        if not isinstance(self.action_name, str):
            raise TypeError(f"FeasibilityQuery.action_name ({at}): expected a string, "
                            f"got {type(self.action_name).__name__}")
        args = (self.action_args,) if isinstance(self.action_args, str) else tuple(self.action_args)
        if isinstance(self.action_args, str) or not all(isinstance(a, str) for a in args):
            raise TypeError(f"FeasibilityQuery.action_args ({at}): expected PDDL object names, got {args!r}")
        object.__setattr__(self, "action_args", args)
        in_hand = getattr(self.state, "held", None)
        if self.held is None:
            object.__setattr__(self, "held", in_hand)
        elif self.held != in_hand:
            raise ValueError(f"FeasibilityQuery.held ({at}): {self.held!r}, but the state holds "
                             f"{in_hand or 'nothing'}")
        if self.kind == "place" and self.held != self.body:
            raise ValueError(f"FeasibilityQuery ({at}): a place of {self.body!r} needs it in hand; "
                             f"the state holds {self.held or 'nothing'}")


@dataclass
class FeasibilityResult:
    """A checker's answer; trajectory, attached and grasp are filled by refiners on success.

    failure: why an infeasible step failed (a refiner's stage, kind, blocking sets), or None;
    details: free-form extras for messages and benchmarks (nothing the search relies on).
    """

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
    failure: Failure | None = None

    def __post_init__(self) -> None:
        if self.failure is not None:
            if not isinstance(self.failure, Failure):
                raise TypeError(f"FeasibilityResult.failure (checker {self.checker!r}): expected a "
                                f"tampkit.core.failure.Failure or None, got {type(self.failure).__name__}")
            if self.feasible:
                raise ValueError(f"FeasibilityResult (checker {self.checker!r}): a feasible answer has no failure")
        elif not self.feasible and any(k in self.details for k in _LEGACY_KEYS):
            # a refiner written before the typed field: its details keys still teach, and a wrong
            # value is an error here too
            warnings.warn(f"checker {self.checker!r}: details['stage'|'failure'|'blocking'|'collisions'] are "
                          "deprecated; return FeasibilityResult(..., failure=Failure(stage, kind, blocking, "
                          "collisions)) (docs/writing-a-checker.md)", DeprecationWarning, stacklevel=3)
            self.failure = Failure(**{name: self.details[k] for k, name in _LEGACY_KEYS.items()
                                      if k in self.details and self.details[k] is not None})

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
    settings: Any               # an instance of the spec's settings dataclass (attribute access)
    seed: int


@dataclass(frozen=True)
class CheckerSpec:
    """A registered checker: its name, factory and whether it refines (returns trajectories)."""

    name: str
    factory: Callable[[CheckerContext], FeasibilityChecker] | str   # or "module:attr", imported on first use
    refines: bool
    description: str = ""
    defaults: Mapping[str, Any] = field(default_factory=dict)   # deprecated: a mapping made into settings=
    settings: type | None = None      # its settings dataclass (tampkit.core.settings); None: no settings

    def __post_init__(self) -> None:
        from tampkit.core.settings import defaults_of, settings_class

        cls = settings_class(self.name, self.settings, self.defaults, "checker")
        object.__setattr__(self, "settings", cls)
        object.__setattr__(self, "defaults", defaults_of(cls))   # read-only view: the dataclass's defaults
