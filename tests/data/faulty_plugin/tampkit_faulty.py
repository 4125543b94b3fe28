"""Faulty plugins for the tests of the final check and of exit statuses.

strategy "liar" (a subclass of IDTMP) returns, by its setting `lie`:
    "goal":     a plan of the first applicable action only, as solved: it never reaches the goal;
    "unknown":  a plan with a step that is no ground action of the problem;
    "frozen":   IDTMP's plan, verified by IDTMP, then every trajectory replaced by the start
                configuration (the robot never moves): the framework must check it again;
    "kind":     IDTMP's plan with every pick and place called "other" (nothing for the replay to hold);
    "bug":      nothing: it raises ZeroDivisionError;
    "nothing":  a plain dict instead of a result.
checker "boom" (a screen) raises ValueError on every query.
A sound framework gives none of them exit status 0.
"""
from tampkit.feasibility.protocol import CheckerSpec
from tampkit.plugins import hookimpl
from tampkit.strategies.idtmp import DEFAULTS, Idtmp
from tampkit.tamp.result import PlanStep, SolveResult, SolveStats
from tampkit.tamp.strategy import StrategySpec


class Liar(Idtmp):
    name = "liar"

    def __init__(self, settings, seed):
        settings = dict(settings)
        self.lie = settings.pop("lie")
        super().__init__(settings, seed)

    def solve(self, problem, pipeline, deadline, progress=None):
        task = problem.task
        if self.lie == "bug":
            return 1 / 0
        if self.lie == "nothing":
            return {"solved": True}
        if self.lie in ("goal", "unknown"):
            first = next(a for a in task.actions if task.applicable(a, task.init))
            steps = [PlanStep(first.name, first.args)]
            if self.lie == "unknown":
                steps.append(PlanStep("teleport", ("a", "b")))
            return SolveResult(True, steps, SolveStats(), {})
        result = super().solve(problem, pipeline, deadline, progress)
        if result.solved and self.lie == "frozen":
            start = result.steps[0].trajectory[0]
            for s in result.steps:
                s.trajectory = [list(start)]
        if result.solved and self.lie == "kind":
            for s in result.steps:
                s.kind, s.body, s.direction = "other", None, None
        return result


class Boom:
    name, refines = "boom", False

    def __init__(self, context):
        pass

    def check(self, query):
        raise ValueError("boom")

    def close(self):
        pass


@hookimpl
def tampkit_register_strategies():
    return [StrategySpec("liar", Liar, description="test only: returns wrong plans",
                         defaults={**DEFAULTS, "lie": "goal"})]


@hookimpl
def tampkit_register_checkers():
    return [CheckerSpec("boom", Boom, refines=False, description="test only: raises on every query")]
