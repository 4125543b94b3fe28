"""Ask the keep-out refiner about one pick and one place of Unpack, and show what IDTMP learns from the failure."""
from keep_out import SPEC

from tampkit.core.failure import Failure
from tampkit.core.feasibility import CheckerContext
from tampkit.strategies.idtmp_learning import lessons
from tampkit.tamp.problem import build_problem

problem = build_problem("unpack", "domains/unpack/domain.pddl", "domains/unpack/problem.pddl",
                        "domains/unpack/scene.yaml", resolution=0.1)
task, iface = problem.task, problem.interface
checker = SPEC.factory(CheckerContext(problem.scene, SPEC.settings(), seed=0))     # the default settings
try:
    pick = next(a for a in task.actions if a.name == "pick-up" and a.args[0] == "red" and task.applicable(a, task.init))
    place = next(a for a in task.actions if a.name == "put-down" and a.args[:2] == ("red", "region2_0_0"))
    start = iface.initial_state()
    picked = checker.check(iface.query(pick, start))
    print("pick:", picked.feasible, len(picked.trajectory), "waypoints")
    held = iface.advance(iface.query(pick, start), start, picked)
    query = iface.query(place, held)
    result = checker.check(query)
    print("place:", result.feasible, result.reason, result.failure.to_json())
    trace = [task.init, task.apply(pick, task.init)]
    for action, premise in lessons(iface, [pick, place], 1, trace, query, result):
        print("learned: never", task.actions[action], "while", ", ".join(task.atom_str(i) for i, _ in premise))
finally:
    checker.close()

try:
    Failure(stage="Departure")
except ValueError as exc:
    print("error:", exc)
