"""The built-in strategies' settings (strategy.KEY): one dataclass each, the one source of their defaults.

Light on purpose: the registry reads these classes to list and compose the settings without
importing the strategies themselves (z3, pysmt), which a solve imports when it uses one. The
comment beside each field is its line in docs/configuration.md and `tampkit plugins`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import ClassVar

from tampkit.core.errors import InputError
from tampkit.planning.choices import ENCODINGS, OPTIMALITY, PLANNERS


class Generalisation(str, enum.Enum):
    """How IDTMP generalises an infeasible step into a constraint (strategy.generalisation)."""

    plan = "plan"               # this plan prefix never starts a plan again
    state = "state"             # this action is never taken in exactly this symbolic state
    relevant = "relevant"       # learned by the failure's cause (tampkit.strategies.idtmp_learning.lessons)

    def __str__(self) -> str:
        return self.value


def _choice(value: str, allowed: tuple[str, ...], key: str) -> None:
    if value not in allowed:
        raise InputError(f"expected one of {', '.join(allowed)}, got {value!r}", source=key)


def _whole(value: int, low: int, high: int | None, key: str, what: str = "a whole number") -> None:
    if value < low or (high is not None and value > high):
        span = f"from {low} to {high}" if high is not None else f">= {low}"
        raise InputError(f"must be {what} {span}, got {value!r}", source=key)


@dataclass
class IdtmpSettings:
    """IDTMP: incremental SMT task planning, a feasibility pipeline, failures learned as constraints."""

    generalisation: Generalisation = Generalisation.relevant   # plan: block the failed prefix; state: forbid the
                                                               # action in that exact symbolic state (the authors'
                                                               # code); relevant: forbid it while the target and
                                                               # the culprit bodies are where they were
    max_horizon: int = 100              # the deepest horizon (number of actions) tried
    clear_at_last_horizon: bool = True  # completeness: at the last horizon, retry what was rejected
    reuse_prefixes: bool = True         # a refined plan prefix is not motion-planned again
    encoding: str = "auto"              # auto | factored | ground: how a plan step becomes a formula.
                                        # factored: lifted action choice and finite-domain state, one step
                                        # independent of the number of locations; ground: one implication per
                                        # ground action; auto: factored from 100 ground actions where it applies
    optimality: str = "auto"            # prove: deepen one horizon at a time, the first plan is shortest;
                                        # bounded: plans of at most H actions, H from a classical planner;
                                        # auto: prove while each horizon's proof stays within proof_budget
    proof_budget: int = 10_000_000      # z3 resource units per horizon proof (counted, so the same seed gives
                                        # the same plan on a loaded machine)
    tighten_budget: int = 10_000_000    # z3 resource units per attempt to shorten a bounded plan
    upper_bound_planner: str = "fast-downward"   # fast-downward (LAMA, first plan) | fast-downward-opt | pyperplan
    recheck_screened: bool = False      # true: before a longer plan is tried, re-admit what the screens
                                        # rejected at this horizon (shortest plans, more motion calls)
    screen_audits: int = 2              # before the search deepens past a horizon that the screens' verdicts
                                        # made unsatisfiable, the refiner re-checks up to this many of their
                                        # uncertain rejections there (screen_audit_floor; likeliest first); one
                                        # found feasible re-admits the others at that horizon (but screen_keep's).
                                        # 0: trust the screens until the last horizon
    screen_audit_floor: float = 0.5     # under state and plan generalisation, a horizon's screen rejection is
                                        # audited only when uncertain: the screens' p(feasible) that all the
                                        # plan's rejected steps are feasible (their product) at least this x the
                                        # screen's threshold beta; every one while a screen is suspect
                                        # (screen_suspect) or once an audit found a screen wrong on the problem.
                                        # Under relevant, any (an audit teaches the refiner's lesson by cause,
                                        # wider than the screen's). 0: audit any (the policy before)
    screen_suspect: float = 0.9         # a screen that has rejected more than this share of the queries it
                                        # answered on the problem is suspect: its confident rejections are audited
    screen_distrust: int = 3            # switch the screens off once this many audited rejections were found
                                        # feasible and they are at least as many as the confirmed ones (0: never)
    screen_keep: float = 0.5            # where an audit found a rejection wrong at p(feasible) p, the verdicts
                                        # kept: those of steps audits found the screens right about, and those
                                        # below this x p (the screens were much surer of them). 0: of the
                                        # confirmed steps only
    screen_siblings: bool = True        # a screen's rejection also learns the sibling queries it rejects in the
                                        # same batch: the body picked in its other directions, placed at its
                                        # other locations, from the same state

    def __post_init__(self) -> None:
        _whole(self.max_horizon, 0, None, "max_horizon")
        _choice(self.encoding, ENCODINGS, "encoding")
        _choice(self.optimality, OPTIMALITY, "optimality")
        _choice(self.upper_bound_planner, PLANNERS, "upper_bound_planner")
        for key in ("screen_audits", "screen_distrust"):
            _whole(getattr(self, key), 0, 1000, key)
        for key in ("screen_audit_floor", "screen_suspect", "screen_keep"):
            value = getattr(self, key)
            if not 0.0 <= value <= 1.0:
                raise InputError(f"must be a number from 0 to 1, got {value!r}", source=key)
        for key in ("proof_budget", "tighten_budget"):
            _whole(getattr(self, key), 1, None, key, "a whole number of z3 resource units")


@dataclass
class ReplanSettings:
    """replan: a classical planner re-plans after every failure, each learned constraint compiled into the problem."""

    generalisation: Generalisation = Generalisation.relevant   # state | relevant (a blocked prefix cannot be
                                                               # compiled into PDDL)
    max_horizon: int = 100              # the longest plan (number of actions) accepted
    clear_at_last_horizon: bool = True  # completeness: at the last horizon, retry what was rejected
    reuse_prefixes: bool = True         # a refined plan prefix is not motion-planned again
    planner: str = "fast-downward"      # fast-downward (LAMA, first plan) | fast-downward-opt (optimal) | pyperplan

    # what IDTMP's loop also reads, fixed at IDTMP's defaults here (not settings of replan)
    screen_audits: ClassVar[int] = IdtmpSettings.screen_audits
    screen_distrust: ClassVar[int] = IdtmpSettings.screen_distrust
    screen_siblings: ClassVar[bool] = IdtmpSettings.screen_siblings
    screen_keep: ClassVar[float] = IdtmpSettings.screen_keep
    screen_audit_floor: ClassVar[float] = IdtmpSettings.screen_audit_floor
    screen_suspect: ClassVar[float] = IdtmpSettings.screen_suspect

    def __post_init__(self) -> None:
        if self.generalisation == Generalisation.plan:
            raise InputError("a blocked plan prefix cannot be compiled into a PDDL precondition; "
                             "use state or relevant", source="generalisation")
        _whole(self.max_horizon, 0, None, "max_horizon")
        _choice(self.planner, PLANNERS, "planner")
