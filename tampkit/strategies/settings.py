"""The built-in strategies' settings and their defaults (strategy.KEY).

A module of plain values: the registry reads it to list and compose the settings without
importing the strategies themselves (z3, pysmt), which a solve imports when it uses one.
"""

from __future__ import annotations

import enum
from typing import Any


class Generalisation(enum.Enum):
    """How IDTMP generalises an infeasible step into a constraint (strategy.generalisation)."""

    plan = "plan"               # this plan prefix never starts a plan again
    state = "state"             # this action is never taken in exactly this symbolic state
    relevant = "relevant"       # learned by the failure's cause (tampkit.strategies.idtmp_learning.lessons)


IDTMP: dict[str, Any] = {
    "generalisation": "relevant",
    "max_horizon": 100,
    "clear_at_last_horizon": True,
    "reuse_prefixes": True,
    "encoding": "auto",
    "optimality": "auto",
    "proof_budget": 10_000_000,
    "tighten_budget": 10_000_000,
    "upper_bound_planner": "fast-downward",
    "recheck_screened": False,
    "screen_audits": 2,
    "screen_distrust": 3,
    "screen_audit_floor": 0.5,
    "screen_suspect": 0.9,
    "screen_siblings": True,
}

REPLAN: dict[str, Any] = {
    "generalisation": "relevant",
    "max_horizon": IDTMP["max_horizon"],
    "clear_at_last_horizon": True,
    "reuse_prefixes": True,
    "planner": "fast-downward",
}
