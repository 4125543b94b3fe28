"""Counters of a task planner's work (the SMT planner's and the classical one's)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class PlannerStats:
    """Counters of one planner's work."""

    solver_calls: int = 0
    solve_time: float = 0.0
    encode_time: float = 0.0
    steps_encoded: int = 0
    learned: int = 0
    cleared: int = 0
    lifted: int = 0              # soft constraints lifted (screens' rejections re-admitted)
    lifts: int = 0               # times they were lifted
    invariant_groups: int = 0    # ground: h^2 mutex groups; factored: finite-domain variables
    invariant_pairs: int = 0
    encoding: str = ""
    over_budget: int = 0         # horizon proofs stopped by their budget
    upper_bound: int | None = None   # a classical planner's plan length, when one was asked
    upper_bound_time: float = 0.0
    upper_bound_error: str = ""
    tightened: int = 0           # shorter plans found while tightening
    unknown_reason: str = ""
