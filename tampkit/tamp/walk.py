"""Actions walked from the initial state: the symbolic and the geometric state after each.

What `tampkit check` uses to ask about a step later than the first (a place, after the pick that
puts the body in hand), and what the contract checks of tampkit.testing use to make place queries:
each action must be applicable where it comes, and each one with geometry is refined by the
pipeline's refiner, whose trajectory and grasp the next state takes over.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

from tampkit.core.errors import InputError
from tampkit.core.feasibility import FeasibilityQuery, FeasibilityResult
from tampkit.core.state import WorldState
from tampkit.pddl.grounding import GroundAction
from tampkit.tamp.pipeline import FeasibilityPipeline
from tampkit.tamp.problem import TampProblem


@dataclass
class Walk:
    """Where a walk got to: the symbolic and geometric state after its last refined step."""

    atoms: frozenset[int]
    state: WorldState
    steps: list[tuple[GroundAction, FeasibilityQuery | None, FeasibilityResult | None]] = field(default_factory=list)
    failed: tuple[GroundAction, FeasibilityResult] | None = None     # the step the refiner refused, if any


def walk(problem: TampProblem, pipeline: FeasibilityPipeline, actions: Sequence[GroundAction],
         source: str = "ACTION") -> Walk:
    """Apply actions in order from the initial state, refining each geometric one; stops at the first
    the refiner refuses (Walk.failed). An action not applicable where it comes is an InputError."""
    task, iface = problem.task, problem.interface
    if iface is None:
        raise InputError(f"domain {problem.name!r} has no scene: nothing geometric to walk", source="DOMAIN")
    out = Walk(task.init, iface.initial_state())
    for k, action in enumerate(actions):
        if not task.applicable(action, out.atoms):
            where = "in the initial state" if k == 0 else f"after {', '.join(str(a) for a, _, _ in out.steps)}"
            raise InputError(f"{action} is not applicable {where}", source=source)
        query = iface.query(action, out.state)
        result = pipeline.refine(query) if query is not None else None
        if result is not None and not result.feasible:
            out.failed = (action, result)
            return out
        out.steps.append((action, query, result))
        out.state = iface.advance(query, out.state, result)
        out.atoms = task.apply(action, out.atoms)
    return out


def picks_of(problem: TampProblem, body: str, atoms: frozenset[int]) -> list[GroundAction]:
    """The ground picks of body applicable in atoms, in the task's order."""
    iface = problem.interface
    assert iface is not None
    return [a for a in problem.task.actions
            if problem.task.applicable(a, atoms) and iface.describe(a)[:2] == ("pick", body)]
