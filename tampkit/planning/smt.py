"""Incremental SMT task planning (the task layer of IDTMP; Dantam et al. 2018), pysmt over z3.

One step of the plan is a transition formula from state t to t+1 (the encoding's business: see
ground_encoding.py and factored_encoding.py; "auto" takes the factored one where it applies).
The horizon deepens one step at a time in the same solver: the transition for step k is added
permanently and "a plan of exactly k actions" (goal at k, an action at k-1, no-ops from k on) is
asked for through an assumption literal, so nothing is rebuilt and z3 keeps what it learned.
Horizons are tried in increasing order, so the first plan found is a shortest one.

Learned constraints (from a motion planner, or a user) are guarded by one activation literal, so
that they can all be cleared at the last horizon (IDTMP's completeness argument; the search then
restarts from the shortest horizon that had a plan):
- ``block_plan(actions)``: that sequence never again starts a plan;
- ``forbid(action, premise)``: the action is never taken at a step where every literal of the
  premise holds; instantiated for every step, including steps added later.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Iterable, Sequence

from pysmt.environment import Environment
from pysmt.logics import QF_BV

from tampkit import interrupts
from tampkit.core.errors import UnsupportedFeature
from tampkit.pddl.grounding import GroundAction, GroundTask
from tampkit.planning.choices import ENCODINGS, OPTIMALITY  # noqa: F401 - their home is light, for the settings
from tampkit.planning.environment import PlannerEnvironment, assert_disjunction, z3_converter, z3_solver
from tampkit.planning.stats import PlannerStats


def _solver_in_own_context(env: Environment, seed: int):
    """A pysmt z3 solver on a z3 context of its own.

    pysmt puts every z3 solver on z3's global context, where term ids (and so z3's search order)
    depend on what the process built before: two planners with the same seed could then return
    different plans. A fresh context per planner makes the same seed give the same plan.
    """
    import z3

    solver = z3_solver(env, QF_BV, random_seed=seed, generate_models=True)
    ctx = z3.Context()
    solver.z3 = z3.SolverFor("QF_BV", ctx=ctx)
    solver.options(solver)
    solver.converter = z3_converter(env, ctx)
    return solver


@dataclass(frozen=True)
class Forbid:
    """Never take `action` at a step where all `premise` literals (atom, value) hold."""

    action: int
    premise: tuple[tuple[int, bool], ...]


@dataclass
class _Learned:
    guard: object
    forbids: list[Forbid] = field(default_factory=list)
    blocks: list[tuple[int, ...]] = field(default_factory=list)


AUTO_FACTORED_ACTIONS = 100
MAX_TIGHTEN = 64


def make_encoding(task: GroundTask, env, name: str = "auto", invariants: bool = True):
    """The encoding called `name` for task ("auto": factored where it applies, else ground)."""
    from tampkit.planning.factored_encoding import FactoredEncoding, applicable
    from tampkit.planning.ground_encoding import GroundEncoding

    if name not in ENCODINGS:
        raise ValueError(f"unknown encoding {name!r} (choose from {', '.join(ENCODINGS)})")
    # Tiny tasks: the ground encoding's one action variable propagates better (gripper with up
    # to 10 balls, logistics); from about a hundred ground actions its step, which grows with
    # them, costs more than it helps (Unpack, the grids, gripper with 12 balls), and on large
    # ones the factored step, which does not grow, is what keeps the planner fast.
    wanted = name == "factored" or (name == "auto" and len(task.actions) >= AUTO_FACTORED_ACTIONS)
    why = applicable(task) if wanted else None
    if name == "factored" and why is not None:
        raise UnsupportedFeature(f"strategy.encoding=factored: the factored encoding cannot take this task: "
                                 f"{why}; use strategy.encoding=auto or ground")
    if wanted and why is None:
        return FactoredEncoding(task, env, invariants=invariants)
    return GroundEncoding(task, env, invariants=invariants)


def eliminate_redundant_actions(task: GroundTask, plan: Sequence[GroundAction]) -> list[GroundAction]:
    """The plan with greedily removed actions it does not need (Nakhost and Mueller's action elimination).

    For each action in turn: drop it, drop every later action that is no longer applicable, and
    keep the result if it still reaches the goal. Satisficing planners' plans often carry such
    detours (a block picked up and put back); removing them costs one simulation per action.
    """
    plan = list(plan)
    i = 0
    while i < len(plan):
        state = task.init
        for a in plan[:i]:
            state = task.apply(a, state)
        kept = []
        for a in plan[i + 1:]:
            if task.applicable(a, state):
                state = task.apply(a, state)
                kept.append(a)
        if task.holds(task.goal, state):
            plan = plan[:i] + kept
        else:
            i += 1
    return plan


class SmtPlanner:
    """Shortest plans for a ground task by incremental SMT, with learned constraints."""

    def __init__(self, task: GroundTask, *, max_horizon: int = 100, seed: int = 0,
                 clear_at_last_horizon: bool = True, invariants: bool = True,
                 lift_soft_at_last_horizon: bool = True, encoding: str = "auto",
                 optimality: str = "auto", proof_budget: int = 10_000_000,
                 tighten_budget: int = 10_000_000, upper_bound_planner: str = "fast-downward",
                 recheck_screened: bool = False, pause_on_soft: bool = False):
        t0 = time.perf_counter()        # the solver's creation counts as encoding
        if optimality not in OPTIMALITY:
            raise ValueError(f"unknown optimality {optimality!r} (choose from {', '.join(OPTIMALITY)})")
        self.task = task
        self.max_horizon = max_horizon
        self.clear_at_last_horizon = clear_at_last_horizon
        self.lift_soft_at_last_horizon = lift_soft_at_last_horizon
        self.stats = PlannerStats()
        self.env = PlannerEnvironment()
        self.mgr = self.env.formula_manager
        self.solver = _solver_in_own_context(self.env, seed)
        self._learned = _Learned(self._new_guard())
        self._soft = _Learned(self._new_guard())   # learned from screens: lifted before anything is given up
        self._goal_guards: dict[int, object] = {}
        self._at_most_guards: dict[int, object] = {}
        self._hints: dict[tuple[int, int], object] = {}
        self._bound_plan: list[GroundAction] | None = None
        self.optimality = optimality
        self.mode = "bounded" if optimality == "bounded" else "prove"
        self.proof_budget = proof_budget
        self.tighten_budget = tighten_budget
        self.upper_bound_planner = upper_bound_planner
        self.recheck_screened = recheck_screened
        self.pause_on_soft = pause_on_soft
        self.paused = False                # next_plan stopped before deepening past a screened horizon
        self.proven_shortest = False       # of the last plan returned (see next_plan)
        self.over_budget = False
        self._asked_bound = False
        self._floor = 0                    # every horizon below it is proven to have no plan
        self._base_floor = 0
        self._floor_screened = False       # ... but some of those proofs counted screens' verdicts
        self.k = 0                         # the horizon now being searched
        self._last_horizon_cleared = False
        self._first_plan_k: int | None = None
        self.timed_out = False             # the last call stopped at its deadline
        self.enc = make_encoding(task, self.env, encoding, invariants)
        self.stats.encoding = self.enc.name
        self.stats.invariant_groups = int(self.enc.stats.get("invariant_groups", self.enc.stats.get("groups", 0)))
        self.stats.invariant_pairs = int(self.enc.stats.get("invariant_pairs", 0))
        self.steps = 0                     # transitions encoded so far
        self.solver.add_assertion(self.enc.initial())
        self.stats.encode_time += time.perf_counter() - t0

    # -- encoding ----------------------------------------------------------------------------
    def _new_guard(self):
        self._gen = getattr(self, "_gen", -1) + 1
        return self.mgr.Symbol(f"learned_{self._gen}")

    def _add_step(self) -> None:
        """Encode the transition from state t to t+1 (t = number of steps encoded so far)."""
        m = self.mgr
        t = self.steps
        self.solver.add_assertion(m.And(self.enc.step(t)))
        self.steps += 1
        for guards in (self._goal_guards, self._at_most_guards):
            if t in guards:             # a plan of (at most) t actions idles from step t on
                self.solver.add_assertion(m.Implies(guards[t], self.enc.noop(t)))
        for group in (self._learned, self._soft):
            for fb in group.forbids:
                self._assert_forbid(fb, t, group)
        self.stats.steps_encoded = self.steps

    def _ensure_steps(self, k: int) -> None:
        t0 = time.perf_counter()
        while self.steps < k:
            self._add_step()
        self.stats.encode_time += time.perf_counter() - t0

    def _goal_guard(self, k: int):
        """The assumption "a plan of exactly k actions": goal at k, an action at k-1, no-ops from k."""
        g = self._goal_guards.get(k)
        if g is None:
            m = self.mgr
            g = m.Symbol(f"goal_{k}")
            parts = [self.enc.formula(k, self.task.goal)]
            if k > 0:
                parts.append(m.Not(self.enc.noop(k - 1)))
            if k < self.steps:
                parts.append(self.enc.noop(k))
            self.solver.add_assertion(m.Implies(g, m.And(parts)))
            self._goal_guards[k] = g
        return g

    # -- learned constraints -----------------------------------------------------------------
    def _assert_forbid(self, fb: Forbid, t: int, group: _Learned) -> None:
        m = self.mgr
        lits = [m.Not(group.guard), m.Not(self.enc.op_is(t, fb.action))]
        lits.extend(self.enc.lit(t, i, not v) for i, v in fb.premise)
        assert_disjunction(self.solver, lits)

    def forbid(self, action: GroundAction | int, premise: Iterable[tuple[int, bool]], *,
               soft: bool = False) -> Forbid:
        """Never take action at a step where every (atom, value) of premise holds.

        soft: a screen's verdict, not the refiner's; soft constraints are lifted before the search
        clears its constraints or gives up (see next_plan).
        """
        idx = action if isinstance(action, int) else action.index
        premise = tuple(sorted(set(premise)))
        if hasattr(self.enc, "simplify_premise"):
            premise = self.enc.simplify_premise(premise)
        fb = Forbid(idx, premise)
        group = self._soft if soft else self._learned
        group.forbids.append(fb)
        t0 = time.perf_counter()
        for t in range(self.steps):
            self._assert_forbid(fb, t, group)
        self.stats.encode_time += time.perf_counter() - t0
        self.stats.learned += 1
        return fb

    def block_plan(self, actions: Sequence[GroundAction | int], *, soft: bool = False) -> None:
        """Never again propose a plan that starts with this sequence of actions (soft: as in forbid)."""
        seq = tuple(a if isinstance(a, int) else a.index for a in actions)
        if not seq:
            raise ValueError("cannot block the empty plan")
        self._ensure_steps(len(seq))
        m = self.mgr
        group = self._soft if soft else self._learned
        lits = [m.Not(group.guard)] + [m.Not(self.enc.op_is(t, a)) for t, a in enumerate(seq)]
        self.solver.add_assertion(m.Or(lits))
        group.blocks.append(seq)
        self.stats.learned += 1

    def clear_learned(self) -> int:
        """Drop every learned constraint, soft ones included; returns how many were dropped."""
        n = self.learned_count
        self.solver.add_assertion(self.mgr.Not(self._learned.guard))
        self.solver.add_assertion(self.mgr.Not(self._soft.guard))
        self._learned = _Learned(self._new_guard())
        self._soft = _Learned(self._new_guard())
        self.stats.cleared += n
        return n

    def lift_soft(self) -> int:
        """Drop the soft constraints (the screens' verdicts); returns how many were dropped."""
        n = self._retire_soft(None)
        self.stats.lifts += 1
        return n

    def _retire_soft(self, keep: Callable[[Forbid], bool] | None) -> int:
        """Retire the soft constraints' guard; those keep keeps are asserted again under a fresh one.
        Returns how many were dropped."""
        kept = [fb for fb in self._soft.forbids if keep is not None and keep(fb)]
        n = self.soft_count - len(kept)
        self.solver.add_assertion(self.mgr.Not(self._soft.guard))
        self._soft = _Learned(self._new_guard())
        t0 = time.perf_counter()
        for fb in kept:
            self._soft.forbids.append(fb)
            for t in range(self.steps):
                self._assert_forbid(fb, t, self._soft)
        self.stats.encode_time += time.perf_counter() - t0
        self.stats.lifted += n
        return n

    @property
    def learned_count(self) -> int:
        """Learned constraints now in force (soft ones included)."""
        return len(self._learned.forbids) + len(self._learned.blocks) + self.soft_count

    @property
    def soft_count(self) -> int:
        """Soft (screen-learned) constraints now in force."""
        return len(self._soft.forbids) + len(self._soft.blocks)

    # -- solving -----------------------------------------------------------------------------
    def solve_at(self, k: int, deadline: float | None = None, *, at_most: bool = False,
                 budget: int | None = None, hint: Sequence[GroundAction] | None = None
                 ) -> list[GroundAction] | None:
        """One solver call: a plan of exactly k actions (at_most: at most k) under the learned
        constraints, or None.

        With a deadline, z3 stops when it passes (timed_out is then set and None returned). With a
        budget (z3 resource units, counted, so the same on a loaded machine), z3 stops when it is
        spent (over_budget is then set and None returned). With a hint (a plan), only that plan
        is asked for: a quick check that it satisfies the constraints.
        """
        t0, encode0 = time.perf_counter(), self.stats.encode_time
        try:
            return self._solve_at(k, deadline, at_most=at_most, budget=budget, hint=hint)
        finally:
            # the whole call (guards, the check, reading the model), less what it spent encoding steps
            self.stats.solve_time += time.perf_counter() - t0 - (self.stats.encode_time - encode0)

    def _solve_at(self, k: int, deadline: float | None, *, at_most: bool, budget: int | None,
                  hint: Sequence[GroundAction] | None) -> list[GroundAction] | None:
        from pysmt.exceptions import SolverReturnedUnknownResultError

        self.timed_out = False
        self.over_budget = False
        self._ensure_steps(k)
        goal = self._at_most_guard(k) if at_most else self._goal_guard(k)
        assumptions = [goal, self._learned.guard, self._soft.guard]
        if hint is not None:
            assumptions += [self._hint_literal(t, a.index) for t, a in enumerate(hint)]
        ms = 0 if deadline is None else max(1, int((deadline - time.perf_counter()) * 1000))
        self.solver.z3.set("timeout", ms)         # 0: no limit
        self.solver.z3.set("rlimit", int(budget or 0))
        # z3 may lose a SIGINT it catches as a check ends: it takes one only where nothing else would
        self.solver.z3.set("ctrl_c", interrupts.z3_takes_sigint())

        try:
            with interrupts.cancellable(self.solver.z3.ctx.interrupt):   # SIGTERM ends the check at once
                sat = self.solver.solve(assumptions)
        except SolverReturnedUnknownResultError:
            reason = self.solver.z3.reason_unknown()
            if "interrupted" in reason or interrupts.terminated():
                # z3 caught Ctrl-C itself, or the watcher cancelled it at a SIGINT or SIGTERM, and
                # it answers "unknown": an interrupt, not a time limit (z3 also says "canceled" at
                # its own limits)
                raise KeyboardInterrupt from None
            if deadline is not None and time.perf_counter() >= deadline - 0.01:
                self.timed_out = True
            elif budget:
                self.over_budget = True
                self.stats.over_budget += 1
            else:
                self.timed_out = True
                self.stats.unknown_reason = str(reason)
            return None
        finally:
            self.stats.solver_calls += 1
        if not sat:
            return None
        # One z3 model for the whole plan: pysmt's get_value builds a fresh model per call, which
        # for a formula of thousands of atoms costs milliseconds each.
        model = self.solver.z3.model()
        conv = self.solver.converter

        def value(term) -> int:
            return model.eval(conv.convert(term), model_completion=True).as_long()

        out = []
        for t in range(k):
            if at_most and self._is_noop(model, t):
                break
            out.append(self.enc.action_at(t, value))
        return out

    def _hint_literal(self, t: int, action: int):
        key = (t, action)
        lit = self._hints.get(key)
        if lit is None:
            m = self.mgr
            lit = self._hints[key] = m.Symbol(f"hint_{t}_{action}")
            self.solver.add_assertion(m.Implies(lit, self.enc.op_is(t, action)))
        return lit

    def _is_noop(self, model, t: int) -> bool:
        z = model.eval(self.solver.converter.convert(self.enc.noop(t)), model_completion=True)
        import z3

        return z3.is_true(z)

    def _at_most_guard(self, k: int):
        """The assumption "a plan of at most k actions": goal at k (no-ops only as a suffix)."""
        g = self._at_most_guards.get(k)
        if g is None:
            m = self.mgr
            g = m.Symbol(f"goal_le_{k}")
            parts = [self.enc.formula(k, self.task.goal)]
            if k < self.steps:
                parts.append(self.enc.noop(k))
            self.solver.add_assertion(m.Implies(g, m.And(parts)))
            self._at_most_guards[k] = g
        return g

    def next_plan(self, deadline: float | None = None) -> list[GroundAction] | None:
        """The next candidate plan: the current horizon first, deepening while unsat.

        optimality "prove": horizons one at a time, so the first plan is a shortest one. "bounded":
        plans of at most H actions, H first from a classical planner's plan, then shortened while
        the tightening budget lasts. "auto": as "prove" while each horizon's proof stays within
        proof_budget, then as "bounded". ``proven_shortest`` says of the plan returned whether no
        shorter plan exists under the constraints then in force, screens' verdicts excluded.

        When the last horizon is exhausted under learned constraints, first the soft ones (a
        screen's verdicts) are lifted, then, if the horizon is exhausted again, every constraint
        is cleared (once, if enabled); each time the search starts again from the shortest horizon
        that had a plan, so that plans rejected earlier are reconsidered, shortest first. None when
        the last horizon is exhausted or the deadline has passed; with pause_on_soft, also None
        (and ``paused`` set) when a horizon below the last is exhausted while screens' verdicts are
        in force: the caller then calls deepen() or readmit_here().
        """
        self.paused = False
        while True:
            if deadline is not None and time.perf_counter() > deadline:
                self.timed_out = True
                return None
            if self.mode == "bounded" and self.stats.upper_bound is None and not self._asked_bound:
                self._go_bounded(deadline)
            bounded = self.mode == "bounded"
            budget = self.proof_budget if (self.optimality == "auto" and not bounded) else None
            plan = None
            if bounded and self._bound_plan is not None:
                # the classical plan, checked against the constraints: finding a plan of the
                # bound's length from scratch is the slow part of a long plan (12 s of 15)
                hint, self._bound_plan = self._bound_plan, None
                plan = self.solve_at(self.k, deadline, at_most=True, hint=hint)
                if self.timed_out:
                    return None
            if plan is None:
                plan = self.solve_at(self.k, deadline, at_most=bounded, budget=budget)
            if self.timed_out:
                return None
            if self.over_budget:
                self._go_bounded(deadline)
                continue
            if plan is not None:
                if bounded:
                    plan = self._tighten(eliminate_redundant_actions(self.task, plan), deadline)
                else:
                    self.proven_shortest = self.k <= self._floor and not self._floor_screened
                if self._first_plan_k is None:
                    self._first_plan_k = self.k
                    self._base_floor = self._floor
                return plan
            if bounded or self.k == self._floor:    # horizons up to k now proven without a plan
                self._floor = max(self._floor, self.k + 1)
                self._floor_screened |= self.soft_count > 0
            if self.k >= self.max_horizon:
                if self.lift_soft_at_last_horizon and self.soft_count:
                    self.lift_soft()
                    self._restart()
                    continue
                if (self.clear_at_last_horizon and not self._last_horizon_cleared
                        and self.learned_count):
                    self._last_horizon_cleared = True
                    self.clear_learned()
                    self._restart()
                    continue
                return None
            if self.recheck_screened and self.soft_count and not bounded:
                # re-admit what the screens rejected at this horizon before a longer plan is tried
                self.lift_soft()
                self._floor, self._floor_screened = self.k, False
                continue
            if self.pause_on_soft and self.soft_count and not bounded:
                # the caller audits the screens' verdicts at this horizon, then calls deepen() or
                # readmit_here() (see Idtmp's screen audits)
                self.paused = True
                return None
            self.k += 1

    def deepen(self) -> None:
        """After a pause: go on to the next horizon, the screens' verdicts kept."""
        self.paused = False
        self.k += 1

    def readmit_here(self, keep: Callable[[Forbid], bool] | None = None) -> int:
        """After a pause: lift the screens' verdicts and search this horizon again; returns how many were lifted.

        keep(forbid): whether a verdict (one that forbid returned) stays in force; the kept ones
        stay soft, under a fresh guard.
        """
        self.paused = False
        n = self._retire_soft(keep)
        self._floor, self._floor_screened = self.k, False
        return n

    def _restart(self) -> None:
        self.k = self._first_plan_k if self._first_plan_k is not None else 0
        self._floor = self._base_floor
        self._floor_screened = False

    def _go_bounded(self, deadline: float | None) -> None:
        """Proving horizon k ran over its budget: continue from a classical planner's plan length."""
        from tampkit.planning.classical import ClassicalError, classical_plan

        self.mode = "bounded"
        self._asked_bound = True
        t0 = time.perf_counter()
        try:
            ub = classical_plan(self.task, planner=self.upper_bound_planner, deadline=deadline)
        except ClassicalError as exc:
            ub = None
            self.stats.upper_bound_error = str(exc)
        self.stats.upper_bound_time += time.perf_counter() - t0
        if ub is not None:
            self.stats.upper_bound = len(ub)
            self.k = min(self.max_horizon, max(self.k, len(ub)))
            ub = eliminate_redundant_actions(self.task, ub)
            self.stats.upper_bound = len(ub)
            self.k = min(self.max_horizon, max(self.k, len(ub)))
            self._bound_plan = ub if len(ub) <= self.k else None
        # no bound: search "at most k" from the horizon that ran over, deepening as before

    def _tighten(self, plan: list[GroundAction], deadline: float | None) -> list[GroundAction]:
        """Shorter plans, "at most n-1 actions?" within tighten_budget each, while that finds one;
        sets proven_shortest (an answer "none" proves the plan shortest)."""
        self.proven_shortest = False
        for _ in range(MAX_TIGHTEN):
            n = len(plan)
            if n <= self._floor:
                self.proven_shortest = not self._floor_screened
                return plan
            shorter = self.solve_at(n - 1, deadline, at_most=True, budget=self.tighten_budget)
            if self.timed_out or self.over_budget:
                self.timed_out = False
                return plan
            if shorter is None:
                self._floor = max(self._floor, n)
                self._floor_screened |= self.soft_count > 0
                continue
            self.stats.tightened += 1
            plan = eliminate_redundant_actions(self.task, shorter)
        return plan

    def plan(self, deadline: float | None = None) -> list[GroundAction] | None:
        """A shortest plan under the constraints learned so far (see next_plan), or None within the limits."""
        return self.next_plan(deadline)
