"""Reference plans for the test suite: pyperplan's breadth-first search.

Breadth-first search with duplicate detection returns a shortest plan, so the
length it reports is the optimal plan length (every action costs 1) and
``None`` means the task is proven unsolvable.

Two things about up-pyperplan make this helper necessary:

* ``OneshotPlanner(name="pyperplan")`` runs weighted A* with h_add by default,
  which is *not* optimal; breadth-first search has to be asked for with
  ``params={"search": "bfs"}``.
* pyperplan only takes STRIPS with typing: no negative preconditions, no
  equality, no quantifiers.  A problem outside that fragment is first grounded
  by UP (which evaluates the equalities away) and then its negative conditions
  are compiled away; both compilations keep plan lengths unchanged.
  Quantified or disjunctive *goals* are refused (compiling them away would
  add an action to every plan).

Usage::

    from oracle import bfs_plan, bfs_plan_length
    bfs_plan_length("domains/classical/hanoi/domain.pddl",
                    "domains/classical/hanoi/p02.pddl")      # -> 7
    bfs_plan_length("domains/classical/hanoi/domain.pddl",
                    "domains/classical/hanoi/unsolvable.pddl")  # -> None

(pytest puts tests/ on sys.path, so test modules can ``from oracle import ...``.)
"""

from __future__ import annotations

from typing import List, Optional

from unified_planning.engines import CompilationKind, PlanGenerationResultStatus
from unified_planning.io import PDDLReader
from unified_planning.shortcuts import Compiler, OneshotPlanner, get_environment

get_environment().credits_stream = None

_BFS = {"search": "bfs"}
# up-pyperplan 1.1 reports UNSOLVABLE_INCOMPLETELY even for BFS (it compares the
# search *function* with the name "bfs"); BFS is complete, so both mean unsolvable.
_UNSOLVABLE = (
    PlanGenerationResultStatus.UNSOLVABLE_PROVEN,
    PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY,
)
# Compilations applied, in this order, when pyperplan cannot take a problem.
_COMPILATIONS = (CompilationKind.GROUNDING, CompilationKind.NEGATIVE_CONDITIONS_REMOVING)


def bfs_plan(domain_file: str, problem_file: str) -> Optional[List[str]]:
    """A shortest plan for the PDDL problem, as ``"action(arg, ...)"`` strings.

    Returns ``None`` if breadth-first search proves the problem unsolvable.
    """
    problem = PDDLReader().parse_problem(str(domain_file), str(problem_file))
    with OneshotPlanner(name="pyperplan", params=_BFS) as planner:
        map_backs = []
        if not planner.supports(problem.kind):
            for kind in _COMPILATIONS:
                if not problem.kind.has_negative_conditions() and not problem.kind.has_equalities():
                    break
                with Compiler(problem_kind=problem.kind, compilation_kind=kind) as compiler:
                    compiled = compiler.compile(problem, kind)
                problem = compiled.problem
                map_backs.append(compiled.map_back_action_instance)
        result = planner.solve(problem)
    if result.status in _UNSOLVABLE:
        return None
    if result.plan is None:  # pragma: no cover
        raise RuntimeError(f"pyperplan gave no answer for {problem_file}: {result.status}")
    plan = result.plan
    for map_back in reversed(map_backs):
        plan = plan.replace_action_instances(map_back)
    return [str(a) for a in plan.actions]


def bfs_plan_length(domain_file: str, problem_file: str) -> Optional[int]:
    """Optimal (shortest) plan length by pyperplan BFS; ``None`` if unsolvable."""
    plan = bfs_plan(domain_file, problem_file)
    return None if plan is None else len(plan)
