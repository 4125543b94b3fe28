"""Classical planners through unified-planning: Fast Downward (up-fast-downward) or pyperplan.

Two users: the SMT planner asks for an upper bound on the plan length when proving "no shorter
plan" gets expensive, and the `replan` strategy plans with one directly. Learned constraints
("never take this ground action where this premise holds") are compiled into the lifted problem
(see compile_constraints), so the classical planner sees the user's domain plus a few actions.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import time
from dataclasses import dataclass
from typing import Sequence

from tampkit.pddl.grounding import GroundAction, GroundTask
from tampkit.planning.stats import PlannerStats

PLANNERS = {
    # name: (unified-planning engine, parameters)
    "fast-downward": ("fast-downward", {}),                 # LAMA's first iteration: fast, not optimal
    "fast-downward-opt": ("fast-downward-opt", {}),         # A* with an admissible heuristic: optimal
    "pyperplan": ("pyperplan", {"search": "gbf", "heuristic": "hff"}),
}


@dataclass(frozen=True)
class Constraint:
    """Never take `action` in a state where every (atom, value) of `premise` holds."""

    action: int
    premise: tuple[tuple[int, bool], ...]


class ClassicalError(RuntimeError):
    """The classical planner could not be run on this problem (the message says why)."""


def compile_constraints(task: GroundTask, constraints: Sequence[Constraint]):
    """A copy of the task's unified-planning problem in which the constraints hold.

    A precondition "not (premise)" would be a disjunction, which Fast Downward's translator
    multiplies out (exponential in the number of constraints: a call that never ended after four).
    So the constraints are compiled without disjunctions: the schema of a forbidden ground action
    excludes its arguments through a static predicate; a ground copy of the action requires one
    flag ``tk-ok-i`` per constraint on it; a flag is set by a witness action, one per premise
    literal, that needs that literal false; and every other action resets every flag, so a
    witness speaks of the state the copy is taken in. A one-literal premise needs none of this:
    the copy simply requires that literal false. Returns (problem, copies) where copies
    maps a copy's name to the ground action it stands for; witnesses map to None.
    """
    from unified_planning.model import Fluent, InstantaneousAction
    from unified_planning.shortcuts import BoolType, Not

    up = task.problem.clone()
    copies: dict[str, GroundAction | None] = {}
    if not constraints:
        return up, copies
    objects = {o.name: o for o in up.all_objects}
    fluents = {f.name: f for f in up.fluents}

    def atom(i: int):
        pred, args = task.atoms[i]
        return fluents[pred](*[objects[o] for o in args])

    by_action: dict[int, list[Constraint]] = {}
    for c in constraints:
        by_action.setdefault(c.action, []).append(c)
    flags = []
    world = list(up.actions)
    by_schema: dict[str, list[GroundAction]] = {}
    for idx in sorted(by_action):
        a = task.actions[idx]
        if a.conditional or a.pre_rest is not True:
            raise ClassicalError(f"cannot compile a constraint on {a}: conditional effects or a "
                                 "non-conjunctive precondition")
        by_schema.setdefault(a.name, []).append(a)
    for name, acts in by_schema.items():
        act = up.action(name)
        excluded = Fluent(f"tk-forbidden-{name}", BoolType(), [p for p in act.parameters], up.environment)
        up.add_fluent(excluded, default_initial_value=False)
        act.add_precondition(Not(excluded(*act.parameters)))
        for a in acts:
            up.set_initial_value(excluded(*[objects[o] for o in a.args]), True)
    for n, idx in enumerate(sorted(by_action)):
        a = task.actions[idx]
        needs, direct = [], []
        for c in by_action[idx]:
            if not c.premise:
                needs = None            # forbidden in every state: no copy at all
                break
            if len(c.premise) == 1:     # "not this one literal" is a literal: no flag, no witness
                direct.append(c.premise[0])
                continue
            ok = Fluent(f"tk-ok-{len(flags)}", BoolType(), [], up.environment)
            up.add_fluent(ok, default_initial_value=False)
            flags.append(ok)
            needs.append(ok)
            for j, (i, value) in enumerate(c.premise):
                w = InstantaneousAction(f"tk-witness-{len(flags) - 1}-{j}")
                w.add_precondition(Not(atom(i)) if value else atom(i))
                w.add_effect(ok(), True)
                up.add_action(w)
                copies[w.name] = None
        if needs is None:
            continue
        cp = InstantaneousAction(f"tk-copy-{n}-{a.name}")
        for i, value in a.pre:
            cp.add_precondition(atom(i) if value else Not(atom(i)))
        for i, value in direct:
            cp.add_precondition(Not(atom(i)) if value else atom(i))
        for ok in needs:
            cp.add_precondition(ok())
        for i in a.delete:
            cp.add_effect(atom(i), False)
        for i in a.add:
            cp.add_effect(atom(i), True)
        up.add_action(cp)
        world.append(cp)
        copies[cp.name] = a
    for act in world:
        for ok in flags:
            act.add_effect(ok(), False)
    return up, copies


def _literal(c) -> bool:
    """Whether a goal conjunct is a fluent or a negated fluent."""
    return c.is_fluent_exp() or (c.is_not() and c.arg(0).is_fluent_exp())


def compile_goal(up, copies: dict):
    """up (changed in place, and returned) with each quantified or disjunctive goal conjunct reached
    by an action of its own.

    Fast Downward's translator turns a goal into one axiom over every variable of its conjuncts:
    Pack's six "(exists (?l) (and (in ?l tray) (at bI ?l)))" become one rule in six location
    variables, which it grounds over every combination (the translator was killed at 19 GB). Here
    an action `tk-end` ends the plan (every other action then stops applying), and per conjunct a
    witness action, whose parameters are the conjunct's variables, sets a flag that the goal asks
    for. Both map to None in copies. A goal of literals only is returned as it is.
    """
    from unified_planning.model import Fluent, InstantaneousAction
    from unified_planning.shortcuts import BoolType, Not

    conjuncts = []
    for g in up.goals:
        conjuncts.extend(g.args if g.is_and() else [g])
    if all(_literal(c) for c in conjuncts):
        return up
    em = up.environment.expression_manager
    ending = Fluent("tk-ending", BoolType(), [], up.environment)
    up.add_fluent(ending, default_initial_value=False)
    for act in up.actions:
        act.add_precondition(Not(ending()))
    end = InstantaneousAction("tk-end")
    end.add_precondition(Not(ending()))
    end.add_effect(ending(), True)
    up.add_action(end)
    copies[end.name] = None
    up.clear_goals()
    for j, c in enumerate(conjuncts):
        if _literal(c):
            up.add_goal(c)
            continue
        variables = list(c.variables()) if c.is_exists() else []
        body = c.arg(0) if c.is_exists() else c
        w = InstantaneousAction(f"tk-goal-{j}", **{v.name: v.type for v in variables})
        body = up.environment.substituter.substitute(
            body, {em.VariableExp(v): em.ParameterExp(w.parameter(v.name)) for v in variables})
        reached = Fluent(f"tk-reached-{j}", BoolType(), [], up.environment)
        up.add_fluent(reached, default_initial_value=False)
        w.add_precondition(ending())
        w.add_precondition(body)
        w.add_effect(reached(), True)
        up.add_action(w)
        copies[w.name] = None
        up.add_goal(reached())
    return up


@contextlib.contextmanager
def _working_directory(path: str):
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


def unsupported_features(task: GroundTask, planner: str) -> list[str]:
    """The features of the task's problem that the planner cannot take (empty: it takes the problem)."""
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    engine, params = PLANNERS[planner]
    get_environment().credits_stream = None
    kind = task.problem.kind
    try:
        with OneshotPlanner(name=engine, params=dict(params)) as p:
            if p.supports(kind):
                return []
            supported = p.supported_kind()
    except Exception as exc:          # engine missing
        raise ClassicalError(f"{planner}: {type(exc).__name__}: {exc}") from None
    return sorted(set(kind.features) - set(supported.features)) or sorted(kind.features)


def classical_plan(task: GroundTask, constraints: Sequence[Constraint] = (), *,
                   planner: str = "fast-downward", deadline: float | None = None
                   ) -> list[GroundAction] | None:
    """A plan for the task under the constraints, as its ground actions; None if there is none.

    Raises ClassicalError when the planner is not installed, rejects the problem, or stops at the
    deadline (the message says which).
    """
    from unified_planning.engines import PlanGenerationResultStatus as Status
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    if planner not in PLANNERS:
        raise ClassicalError(f"unknown classical planner {planner!r} (choose from {', '.join(PLANNERS)})")
    engine, params = PLANNERS[planner]
    problem, copies = compile_constraints(task, constraints)
    problem = compile_goal(problem, copies)
    get_environment().credits_stream = None
    # its own timeout ends before the solve's alarm (0.5 s after the deadline) would interrupt it
    timeout = None if deadline is None else max(0.05, deadline - time.perf_counter())
    try:
        # Fast Downward's driver writes its translation (output.sas) to the working directory:
        # two runs in one folder overwrite each other's, and the user's folder would fill up.
        with tempfile.TemporaryDirectory(prefix="tampkit-fd-") as tmp, _working_directory(tmp), \
                OneshotPlanner(name=engine, params=dict(params)) as p:
            if not p.supports(problem.kind):
                raise ClassicalError(f"{planner} does not support this problem "
                                     f"({', '.join(sorted(problem.kind.features))})")
            res = p.solve(problem, timeout=timeout)
    except ClassicalError:
        raise
    except Exception as exc:          # engine missing, or its own failure
        raise ClassicalError(f"{planner}: {type(exc).__name__}: {exc}") from None
    if res.status in (Status.UNSOLVABLE_PROVEN, Status.UNSOLVABLE_INCOMPLETELY):
        return None
    if res.plan is None:
        raise ClassicalError(f"{planner} stopped without a plan ({res.status.name.lower()})")
    out = []
    for ai in res.plan.actions:
        name = ai.action.name
        if name in copies:
            if copies[name] is not None:
                out.append(copies[name])
            continue
        text = "(" + " ".join([name] + [str(x) for x in ai.actual_parameters]) + ")"
        out.append(task.action(text))
    return out


class ClassicalTaskPlanner:
    """The task-planner interface IDTMP drives (next_plan, forbid, ...), on a classical planner.

    Every call plans from scratch on the problem with the constraints compiled in. There is no
    horizon: `k` is the length of the last plan, and a plan longer than max_horizon counts as
    none. Soft constraints (screens' verdicts) are lifted, then every constraint is cleared once,
    as in the SMT planner, so the same completeness argument holds.
    """

    def __init__(self, task: GroundTask, *, planner: str = "fast-downward", max_horizon: int = 100,
                 clear_at_last_horizon: bool = True):
        if planner not in PLANNERS:
            raise ClassicalError(f"unknown classical planner {planner!r} (choose from {', '.join(PLANNERS)})")
        self.task = task
        self.planner = planner
        self.max_horizon = max_horizon
        self.clear_at_last_horizon = clear_at_last_horizon
        self.stats = PlannerStats(encoding=f"classical ({planner})")
        self.k = 0
        self.timed_out = False
        self.proven_shortest = False
        self._hard: list[Constraint] = []
        self._soft: list[Constraint] = []
        self._cleared_once = False

    def forbid(self, action: GroundAction | int, premise, *, soft: bool = False) -> Constraint:
        """Never take action where every (atom, value) of premise holds (soft: a screen's verdict)."""
        idx = action if isinstance(action, int) else action.index
        c = Constraint(idx, tuple(sorted(set(premise))))
        (self._soft if soft else self._hard).append(c)
        self.stats.learned += 1
        return c

    def block_plan(self, actions, *, soft: bool = False) -> None:
        """A blocked prefix is a constraint on the plan, not on a state: not expressible as a precondition."""
        raise ClassicalError("a classical planner cannot take a blocked plan prefix; use generalisation "
                             "state or relevant")

    @property
    def learned_count(self) -> int:
        """Constraints now in force (soft ones included)."""
        return len(self._hard) + len(self._soft)

    @property
    def soft_count(self) -> int:
        """Soft (screen-learned) constraints now in force."""
        return len(self._soft)

    def next_plan(self, deadline: float | None = None) -> list[GroundAction] | None:
        """A plan under the constraints in force; lifting, then clearing them when there is none."""
        self.timed_out = False
        while True:
            if deadline is not None and time.perf_counter() > deadline:
                self.timed_out = True
                return None
            t0 = time.perf_counter()
            try:
                plan = classical_plan(self.task, self._hard + self._soft, planner=self.planner,
                                      deadline=deadline)
            except ClassicalError:
                if deadline is not None and time.perf_counter() > deadline - 0.5:
                    self.timed_out = True
                    return None
                raise
            finally:
                self.stats.solve_time += time.perf_counter() - t0
                self.stats.solver_calls += 1
            if plan is not None and len(plan) <= self.max_horizon:
                self.k = len(plan)
                self.proven_shortest = self.planner == "fast-downward-opt" and not self._soft
                return plan
            if self._soft:
                self.stats.lifted += len(self._soft)
                self.stats.lifts += 1
                self._soft = []
                continue
            if self.clear_at_last_horizon and not self._cleared_once and self._hard:
                self._cleared_once = True
                self.stats.cleared += len(self._hard)
                self._hard = []
                continue
            return None
