"""An example tampkit strategy: breadth-first search over symbolic states, asking the feasibility
pipeline about every pick and place as it is expanded (no task planner, no learned constraints).

It finds a shortest plan whose steps are all feasible along the way it explored them, which is
fine on small problems (regrasp) and hopeless on large ones: a teaching example of the contract.
It checks nothing itself: tampkit checks every plan a strategy returns (the validator and a dense
replay) before anyone sees it.
"""
from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass

from tampkit.plugins import hookimpl
from tampkit.core.plan import PlanStep, SolveResult, SolveStats
from tampkit.tamp.strategy import StrategySpec


@dataclass
class BfsSettings:
    max_states: int = 20000     # give up after expanding this many symbolic states


class BreadthFirst:
    name = "bfs"

    def __init__(self, settings: BfsSettings, seed: int):
        self.max_states = settings.max_states

    def solve(self, problem, pipeline, deadline: float, progress=None) -> SolveResult:
        task, iface, stats = problem.task, problem.interface, SolveStats()
        t0 = time.perf_counter()
        start = (task.init, iface.initial_state() if iface else None)
        frontier, seen = deque([(start, [])]), {task.init}
        while frontier and len(seen) < self.max_states and time.perf_counter() < deadline:
            (atoms, world), steps = frontier.popleft()
            if task.holds(task.goal, atoms):
                stats.horizon, stats.plans_tried, stats.total_time = len(steps), 1, time.perf_counter() - t0
                return SolveResult(True, steps, stats, {})
            for action in task.actions:
                if not task.applicable(action, atoms) or task.apply(action, atoms) in seen:
                    continue
                query = iface.query(action, world) if iface else None
                answer = None
                if query is not None:                  # a pick or a place: ask the screens, then the refiner
                    answer = pipeline.answers(query)[-1]
                    stats.motion_calls += 1
                    if not answer.feasible:
                        continue
                step = PlanStep(action.name, action.args)
                if answer is not None:
                    step = PlanStep(action.name, action.args, query.kind, query.body, query.direction,
                                    [list(q) for q in answer.trajectory], answer.attached,
                                    answer.grasp.body_in_hand if answer.grasp else None)
                after = task.apply(action, atoms)
                seen.add(after)
                frontier.append(((after, iface.advance(query, world, answer) if iface else None), steps + [step]))
        stats.total_time = time.perf_counter() - t0
        return SolveResult(False, [], stats, {}, reason=f"no plan within {len(seen)} states or the time limit")


@hookimpl
def tampkit_register_strategies():
    return [StrategySpec("bfs", BreadthFirst, description="example: breadth-first search, checking steps as it goes",
                         settings=BfsSettings, needs_scene=False)]
