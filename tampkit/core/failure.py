"""Why a refiner found a step infeasible: the part of the step, the kind of failure, what blocked it.

IDTMP learns by cause from these fields (docs/learning.md): the stage decides which action a
constraint forbids and whether the failure is a fact about the scene; the blocking sets decide
its premises. A checker that leaves them out is still sound: the failed action is then forbidden
while the target and the culprits stand where they are. A wrong value (a stage spelt "Departure")
is an error where the Failure is made, never a silent fallback.
"""

from __future__ import annotations

import difflib
import enum
from dataclasses import dataclass
from typing import Iterable


class Stage(str, enum.Enum):
    """The part of a pick or place that failed."""

    GRASP = "grasp"             # a pick's IK, collision or straight approach at the body
    DEPARTURE = "departure"     # the body cannot leave its slot (a body on it; a blocked lift and no path out)
    TRANSFER = "transfer"       # no path between the straight segments (depends on the robot's start)
    ARRIVAL = "arrival"         # a place's IK, collision or descent at the target; an unsupported target
    OCCUPIED = "occupied"       # a place's target pose intersects bodies
    START = "start"             # the state before the step: an invalid configuration, the wrong thing in hand

    def __str__(self) -> str:
        return self.value


class FailureKind(str, enum.Enum):
    """What went wrong: the furthest stage any alternative the refiner tried reached."""

    REACH = "reach"             # the target is beyond the arm's reach bound: no IK tried
    IK = "ik"                   # no IK answer within the joint limits
    COLLISION = "collision"     # every in-limit IK answer collides (`collisions` says with what)
    APPROACH = "approach"       # the straight approach or descent is blocked or leaves the workspace
    DEPARTURE = "departure"     # the body cannot be lifted out of its slot
    LOADED = "loaded"           # bodies stand on the body to pick
    PATH = "path"               # no path within the budget
    OCCUPIED = "occupied"       # the target pose intersects bodies (`collisions` names them)
    UNSUPPORTED = "unsupported"  # nothing would support the placed body
    START = "start"             # the start configuration is invalid
    HAND = "hand"               # the hand holds the wrong thing

    def __str__(self) -> str:
        return self.value


# the stages whose failure the robot's start does not change: with no movable body to blame, a
# fact about the scene (docs/learning.md#steps-that-only-static-bodies-block)
START_INDEPENDENT = frozenset({Stage.GRASP, Stage.DEPARTURE, Stage.ARRIVAL, Stage.OCCUPIED})


@dataclass(frozen=True)
class Failure:
    """A refiner's account of an infeasible step (FeasibilityResult.failure).

    stage:      the part of the step that failed (None: not said; learned from the culprits)
    kind:       what went wrong (None: not said; for messages and datasets, not for learning)
    blocking:   per alternative tried, the movable bodies that must all move for it to work;
                alternatives that no move can free (a static body, the robot, out of reach) are
                left out, so () means nothing movable can unblock the step; None: not said
    collisions: the bodies hit (an occupied target: the bodies it intersects), static ones included

    Strings are accepted for stage and kind and turned into the enums; anything else is a
    ValueError or TypeError naming the field.
    """

    stage: Stage | None = None
    kind: FailureKind | None = None
    blocking: tuple[tuple[str, ...], ...] | None = None
    collisions: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "stage", _member(Stage, self.stage, "stage"))
        object.__setattr__(self, "kind", _member(FailureKind, self.kind, "kind"))
        if self.blocking is not None:
            object.__setattr__(self, "blocking", tuple(_names(b, f"blocking[{i}]")
                                                       for i, b in enumerate(_sequence(self.blocking, "blocking"))))
        object.__setattr__(self, "collisions", _names(self.collisions, "collisions"))

    def to_json(self) -> dict:
        """Plain data: the enums as their values."""
        return {"stage": None if self.stage is None else self.stage.value,
                "kind": None if self.kind is None else self.kind.value,
                "blocking": None if self.blocking is None else [list(b) for b in self.blocking],
                "collisions": list(self.collisions)}


def _member(enum_type: type[enum.Enum], value, field: str):
    if value is None or isinstance(value, enum_type):
        return value
    allowed = [m.value for m in enum_type]
    if isinstance(value, str):
        try:
            return enum_type(value)
        except ValueError:
            close = difflib.get_close_matches(value.lower(), allowed, n=1, cutoff=0.6)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(f"Failure.{field}: {value!r} is not a {enum_type.__name__}{hint}; "
                             f"expected one of {', '.join(allowed)}") from None
    raise TypeError(f"Failure.{field}: expected a {enum_type.__name__} or one of {', '.join(allowed)}, "
                    f"got {type(value).__name__} {value!r}")


def _sequence(value, field: str) -> Iterable:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise TypeError(f"Failure.{field}: expected a list of lists of body names, got {value!r}")
    return value


def _names(value, field: str) -> tuple[str, ...]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise TypeError(f"Failure.{field}: expected a list of body names, got {value!r}")
    out = tuple(value)
    for name in out:
        if not isinstance(name, str):
            raise TypeError(f"Failure.{field}: expected body names (strings), got {name!r}")
    return out
