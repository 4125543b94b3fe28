"""Failures that are facts about the scene: a step that nothing movable can unblock.

A refiner's failure that static bodies alone explain (every alternative blocked by a static body,
or by nothing: out of reach), in a part of the step that does not depend on where the robot starts (the grasp itself, the body rising out of its
slot, the arrival at the target, a target occupied), holds whatever the movable bodies do: moving
them cannot make the step feasible, so no learned constraint about it will ever be lifted by
success elsewhere. Such a step is said once, early, naming it; and when the goal cannot be reached
even in the delete relaxation without the steps known to be impossible, no plan exists at any
horizon and the search stops at once, naming the step, instead of deepening to the maximum horizon.

A path failure (no path found within the budget) depends on where the robot starts and on the
budget, so it is never taken for a fact; screens' verdicts never are either.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from weakref import WeakKeyDictionary

from tampkit.core import limits
from tampkit.core.failure import START_INDEPENDENT
from tampkit.pddl.grounding import GroundAction, GroundTask, Grounder
from tampkit.strategies.idtmp_learning import lessons as lessons_of


@dataclass
class SceneFacts:
    """The ground actions of one solve known to be infeasible whatever the movable bodies do."""

    task: GroundTask
    never: dict[int, str] = field(default_factory=dict)     # action index -> why (for messages)

    def learn(self, lessons: list[tuple[int, list[tuple[int, bool]]]], why: str) -> list[int]:
        """Record the lessons whose premise the action's own precondition implies; the new ones."""
        new = []
        for index, premise in lessons:
            action = self.task.actions[index]
            if index not in self.never and set(premise) <= set(action.pre):
                self.never[index] = why
                new.append(index)
        return new

    def goal_out_of_reach(self) -> bool:
        """Whether the goal is unreachable in the delete relaxation without the impossible actions."""
        task = self.task
        reachable = set(task.init)
        todo = [a for a in task.actions if a.index not in self.never]
        changed = True
        while changed:
            limits.check("checking what the scene's facts leave reachable")
            changed = False
            rest = []
            for a in todo:
                if _relaxed_applicable(a, reachable):
                    before = len(reachable)
                    reachable.update(a.add)
                    for ce in a.conditional:
                        if Grounder.relaxed(ce.cond, reachable):
                            reachable.update(ce.add)
                    changed |= len(reachable) != before
                    if not a.conditional:
                        continue             # nothing more it can add
                rest.append(a)
            todo = rest
        return not Grounder.relaxed(task.goal, reachable)


def _relaxed_applicable(a: GroundAction, reachable: set[int]) -> bool:
    return all(v is False or i in reachable for i, v in a.pre) and Grounder.relaxed(a.pre_rest, reachable)


_FACTS: "WeakKeyDictionary[object, SceneFacts]" = WeakKeyDictionary()


def stop_if_scene_forbids(planner, problem, plan: list[GroundAction], failure, notes: list[str]) -> str | None:
    """After a refiner's failure of plan[failure.index]: note a step that only static bodies block,
    and return the reason to stop when the goal needs such a step (None: search on).

    planner keys the facts of one solve; problem is the TampProblem, failure IDTMP's failure record
    (query, result, screened, trace, and the lessons it taught where learned by cause).
    """
    iface = problem.interface
    if iface is None or failure.screened:
        return None
    result = failure.result
    if result.failure is None or result.failure.stage not in START_INDEPENDENT:
        return None
    # the lessons say what would unblock the step: one whose premise is the action's own
    # precondition names no movable body (every alternative is blocked by static bodies alone,
    # or by nothing: out of reach)
    lessons = failure.lessons
    if lessons is None:     # not learned by cause (generalisation state or plan): what it would teach
        lessons = lessons_of(iface, plan, failure.index, failure.trace, failure.query, result)
    facts = _FACTS.setdefault(planner, SceneFacts(problem.task))
    static = {b.name for b in problem.scene.bodies if not b.movable}
    named = sorted(set(result.failure.collisions) & static)
    why = (result.reason or "infeasible") + (f" (static bodies in the way: {', '.join(named)})" if named else "")
    new = facts.learn(lessons, why)
    for index in new[:3]:
        notes.append(f"{problem.task.actions[index]} fails whatever the movable bodies do, a fact about the "
                     f"scene: {why}")
    if new and facts.goal_out_of_reach():
        named = "; ".join(f"{problem.task.actions[i]}: {w}" for i, w in list(facts.never.items())[:3])
        more = f" and {len(facts.never) - 3} more" if len(facts.never) > 3 else ""
        return (f"the scene rules the goal out: it needs a step that fails whatever the movable bodies do "
                f"({named}{more}), and no plan avoids such steps (relaxed reachability without them)")
    return None
