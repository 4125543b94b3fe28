"""The built-in checkers' settings (checkers.NAME.KEY): one dataclass each, the one source of their defaults.

Light on purpose: the registry reads these classes to list and compose the settings without
importing the checkers themselves (numpy, OMPL, pybullet), which a solve imports when it uses
them. The comment beside each field is its line in docs/configuration.md and `tampkit plugins`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from tampkit.core.errors import InputError
from tampkit.world.tolerances import MAX_WAYPOINT_STEP, REPLAY_TOLERANCE

MAX_THREADS = 64      # BLAS threads a learned checker may ask for


def _number(value: float, key: str, *, zero: bool = False) -> None:
    if not math.isfinite(value) or value < 0 or (value == 0 and not zero):
        raise InputError(f"expected a {'non-negative' if zero else 'positive'} finite number, got {value!r}",
                         source=key)


@dataclass
class MotionSettings:
    """The motion checker: IK with restarts and OMPL joint-space planning in pybullet."""

    planner: str = "RRTConnect"         # any OMPL geometric planner by name
    planning_checks: int = 25000        # validity checks of path planning per query (all grasp candidates together)
    planning_time: float = 5.0          # outer wall-clock limit of path planning per query, seconds
    ik_attempts: int = 8                # IK tries per grasp candidate: the current configuration, then random
    collision_tolerance: float = 1e-5   # metres of penetration that still count as contact, not collision
    check_resolution: float = 0.01      # radians per joint between densely re-checked configurations
    interpolation: float = 0.05         # radians per joint between returned waypoints, at most 0.25; 0: planner vertices split at 0.25
    simplify: bool = True               # shortcut planner paths (deterministic)
    grasp_depth: float = 0.025          # metres the fingertips reach past the grasped face
    grasp_offset: float = 0.0           # metres the whole hand stands off the face
    approach_distance: float = 0.05     # metres of straight approach to a grasp
    retreat_distance: float = 0.05      # metres the empty hand backs out before a pick's path
    lift_distance: float = 0.05         # metres a carried body is at least lifted before and lowered after its path
    transfer_margin: float = 0.02       # metres a carried body (and the fingertips) clears neighbouring bodies by
    max_lift: float = 0.5               # metres: the adaptive lift and descent never exceed this
    cartesian_step: float = 0.01        # metres between IK waypoints of straight-line segments
    culprit_analysis: bool = True       # on a path failure, plan without the movable bodies to name blockers

    def __post_init__(self) -> None:
        if not self.planner:
            raise InputError("expected a planner name", source="planner")
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                continue
            _number(value, f.name, zero=f.name in ("interpolation", "grasp_offset", "retreat_distance",
                                                   "transfer_margin"))
        if self.interpolation > MAX_WAYPOINT_STEP:
            raise InputError(f"expected at most {MAX_WAYPOINT_STEP} radians (no plan's waypoints may be further "
                             f"apart: the replay refuses bigger steps), got {self.interpolation!r}",
                             source="interpolation")
        if self.collision_tolerance >= REPLAY_TOLERANCE:
            # the final check of a plan would refuse contacts this checker accepts (world/tolerances.py)
            raise InputError(f"expected less than {REPLAY_TOLERANCE:g} m, the final check's tolerance, got "
                             f"{self.collision_tolerance!r}", source="collision_tolerance")


@dataclass
class LearnedSettings:
    """A learned screen (nfc, dvh): a feasibility network checkpoint and its threshold."""

    checkpoint: str = ""                # a .safetensors file; empty: the shipped one
    beta: float = 0.5                   # feasible when the predicted probability exceeds beta
    threads: int = 1                    # BLAS threads for the forward pass
    abstain: bool = True                # queries outside the card's trained ranges go to the refiner unscreened
    occupancy: bool = True              # a placing pose that meets another body is refused by geometry, whatever the network answers
    allow_degenerate: bool = False      # use a checkpoint whose card marks it degenerate

    def __post_init__(self) -> None:
        if not 0.0 <= self.beta <= 1.0:        # nan fails too
            raise InputError(f"expected a probability from 0 to 1, got {self.beta!r}", source="beta")
        if not 1 <= self.threads <= MAX_THREADS:
            raise InputError(f"expected a whole number from 1 to {MAX_THREADS}, got {self.threads!r}",
                             source="threads")
