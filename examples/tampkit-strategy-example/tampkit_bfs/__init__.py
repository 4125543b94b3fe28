"""An example tampkit strategy: breadth-first search over symbolic states, asking the feasibility
pipeline about every pick and place as it is expanded (no task planner, no learned constraints).

It finds a shortest plan whose steps are all feasible along the way it explored them, which is
fine on small problems (regrasp) and hopeless on large ones: a teaching example of the contract.
"""
from __future__ import annotations

import time
from collections import deque

from tampkit.pddl.problem import validate_plan
from tampkit.plugins import hookimpl
from tampkit.core.plan import PlanStep, SolveResult, SolveStats
from tampkit.tamp.strategy import StrategySpec
from tampkit.world.replay import check_plan_document, scene_document


class BreadthFirst:
    name = "bfs"

    def __init__(self, settings, seed: int):
        self.max_states = int(settings["max_states"])

    def solve(self, problem, pipeline, deadline: float, progress=None) -> SolveResult:
        task, iface, stats = problem.task, problem.interface, SolveStats()
        t0 = time.perf_counter()
        start = (task.init, iface.initial_state() if iface else None)
        frontier, seen = deque([(start, [])]), {task.init}
        while frontier and len(seen) < self.max_states and time.perf_counter() < deadline:
            (atoms, world), steps = frontier.popleft()
            if task.holds(task.goal, atoms):
                return self._finish(problem, steps, stats, t0)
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
                frontier.append(((after, iface.advance(query, world, answer) if iface else None), steps + [(action, step)]))
        stats.total_time = time.perf_counter() - t0
        return SolveResult(False, [], stats, {}, reason=f"no plan within {len(seen)} states or the time limit")

    def _finish(self, problem, steps, stats, t0) -> SolveResult:
        ok, why, _ = validate_plan(problem.task, [a for a, _ in steps])        # symbolic check
        plan = [s for _, s in steps]
        if ok and problem.scene is not None:                                   # geometric check: a dense replay
            faults = check_plan_document({"plan": [s.to_json() for s in plan], "scene": scene_document(problem.scene)})
            ok, why = not faults, "; ".join(faults[:3])
        stats.horizon, stats.plans_tried, stats.total_time = len(plan), 1, time.perf_counter() - t0
        return SolveResult(ok, plan if ok else [], stats, {}, reason="" if ok else f"the plan failed its check: {why}")


@hookimpl
def tampkit_register_strategies():
    return [StrategySpec("bfs", BreadthFirst, description="example: breadth-first search, checking steps as it goes",
                         defaults={"max_states": 20000}, needs_scene=False)]
