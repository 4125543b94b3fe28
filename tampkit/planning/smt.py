"""Incremental SMT task planning (the task layer of IDTMP; Dantam et al. 2018), pysmt over z3.

The formula has state variables s[t][f] for every ground atom f and one action choice per step:
a bit-vector op[t] whose value is the index of the action taken at step t, or "none" (a no-op,
allowed only after the plan's last action), so "at most one action per step" costs nothing.
For each step t:

    (op[t] = a)  ->  pre(a)@t  and  eff(a)@t+1                  (preconditions, effects; an add
                                                                  wins over a delete, as in PDDL)
    s[t+1][f] and not s[t][f]  ->  OR{op[t] = a : a adds f}      (explanatory frame axioms)
    not s[t+1][f] and s[t][f]  ->  OR{op[t] = a : a deletes f}
    op[t] = none  ->  op[t+1] = none

plus, when they are cheap to find, h^2 mutex invariants (tampkit/planning/mutex.py). The horizon
deepens one step at a time in the same solver: the transition for step k is added permanently
and "a plan of exactly k actions" (goal at k, an action at k-1, no-ops from k on) is asked for
through an assumption literal, so nothing is rebuilt and z3 keeps what it learned. Horizons are
tried in increasing order, so the first plan found is a shortest one.

Learned constraints (from a motion planner, or a user) are guarded by one activation literal, so
that they can all be cleared at the last horizon (IDTMP's completeness argument; the search then
restarts from the shortest horizon that had a plan):
- ``block_plan(actions)``: that sequence never again starts a plan;
- ``forbid(action, premise)``: the action is never taken at a step where every literal of the
  premise holds; instantiated for every step, including steps added later.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Iterable, Sequence

from pysmt.environment import Environment
from pysmt.logics import QF_BV

from tampkit.pddl.grounding import Formula, GroundAction, GroundTask


def _solver_in_own_context(env: Environment, seed: int):
    """A pysmt z3 solver on a z3 context of its own.

    pysmt puts every z3 solver on z3's global context, where term ids (and so z3's search order)
    depend on what the process built before: two planners with the same seed could then return
    different plans. A fresh context per planner makes the same seed give the same plan.
    """
    import z3
    from pysmt.solvers.z3 import Z3Converter

    solver = env.factory.Solver(name="z3", logic=QF_BV, random_seed=seed, generate_models=True)
    ctx = z3.Context()
    solver.z3 = z3.SolverFor("QF_BV", ctx=ctx)
    solver.options(solver)
    solver.converter = Z3Converter(env, z3_ctx=ctx)
    return solver


@dataclass
class PlannerStats:
    """Counters of one planner's work."""

    solver_calls: int = 0
    solve_time: float = 0.0
    encode_time: float = 0.0
    steps_encoded: int = 0
    learned: int = 0
    cleared: int = 0
    lifted: int = 0              # soft constraints lifted (screens' rejections re-admitted)
    lifts: int = 0               # times they were lifted
    invariant_groups: int = 0
    invariant_pairs: int = 0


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


class SmtPlanner:
    """Shortest plans for a ground task by incremental SMT, with learned constraints."""

    def __init__(self, task: GroundTask, *, max_horizon: int = 100, seed: int = 0,
                 clear_at_last_horizon: bool = True, invariants: bool = True,
                 lift_soft_at_last_horizon: bool = True):
        self.task = task
        self.max_horizon = max_horizon
        self.clear_at_last_horizon = clear_at_last_horizon
        self.lift_soft_at_last_horizon = lift_soft_at_last_horizon
        self.stats = PlannerStats()
        self.env = Environment()
        self.mgr = self.env.formula_manager
        self.solver = _solver_in_own_context(self.env, seed)
        # op[t] in 0..n: an action's index, or n for "no action" (only after the plan's last step)
        self.width = max(1, math.ceil(math.log2(len(task.actions) + 2)))
        self.states: list[list] = []       # states[t][atom] -> Bool symbol
        self._negated: list[list] = []     # _negated[t][atom] -> Not(states[t][atom])
        self.ops: list = []                # ops[t] -> BV symbol
        self._learned = _Learned(self._new_guard())
        self._soft = _Learned(self._new_guard())   # learned from screens: lifted before anything is given up
        self._goal_guards: dict[int, object] = {}
        self.k = 0                         # the horizon now being searched
        self._last_horizon_cleared = False
        self._first_plan_k: int | None = None
        self.timed_out = False             # the last call stopped at its deadline
        # Atoms each action adds / deletes, unconditionally or not, for the frame axioms.
        self._adders: list[list[GroundAction]] = [[] for _ in task.atoms]
        self._deleters: list[list[GroundAction]] = [[] for _ in task.atoms]
        for a in task.actions:
            for i in a.add:
                self._adders[i].append(a)
            for i in a.delete:
                self._deleters[i].append(a)
            for ce in a.conditional:
                for i in ce.add:
                    self._adders[i].append(a)
                for i in ce.delete:
                    self._deleters[i].append(a)
        t0 = time.perf_counter()
        self._groups: list[list[int]] = []
        self._pairs: list[tuple[int, int]] = []
        if invariants:
            self._find_invariants()
        self._add_state()
        m = self.mgr
        self.solver.add_assertion(m.And([self.states[0][i] if i in task.init else m.Not(self.states[0][i])
                                         for i in range(len(task.atoms))]))
        self.stats.encode_time += time.perf_counter() - t0

    # -- encoding ----------------------------------------------------------------------------
    def _new_guard(self):
        self._gen = getattr(self, "_gen", -1) + 1
        return self.mgr.Symbol(f"learned_{self._gen}")

    def _add_state(self) -> None:
        t = len(self.states)
        symbols = [self.mgr.Symbol(f"s{t}_{i}") for i in range(len(self.task.atoms))]
        self.states.append(symbols)
        # negations made once: learned premises over the full state repeat them thousands of times
        self._negated.append([self.mgr.Not(x) for x in symbols])

    def _lit(self, t: int, atom: int, value: bool):
        return self.states[t][atom] if value else self._negated[t][atom]

    def _formula(self, t: int, f: Formula):
        m = self.mgr
        if f is True:
            return m.TRUE()
        if f is False:
            return m.FALSE()
        if f[0] == "lit":
            return self._lit(t, f[1], f[2])
        parts = [self._formula(t, g) for g in f[1]]
        return m.And(parts) if f[0] == "and" else m.Or(parts)

    def _op(self, t: int, action: int):
        m = self.mgr
        return m.Equals(self.ops[t], m.BV(action, self.width))

    def _add_step(self) -> None:
        """Encode the transition from state t to t+1 (t = number of steps encoded so far)."""
        m = self.mgr
        t = len(self.ops)
        self._add_state()
        op = m.Symbol(f"op{t}", self.env.type_manager.BVType(self.width))
        self.ops.append(op)
        acts = self.task.actions
        noop = len(acts)
        clauses = []
        if noop + 1 < 2 ** self.width:
            clauses.append(m.BVULE(op, m.BV(noop, self.width)))
        if t > 0:   # no-ops only as a suffix, so a blocked prefix cannot reappear shifted
            clauses.append(m.Implies(self._op(t - 1, noop), self._op(t, noop)))
        for a in acts:
            body = [self._lit(t, i, v) for i, v in a.pre]
            if a.pre_rest is not True:
                body.append(self._formula(t, a.pre_rest))
            body.extend(self._effects(t, a))
            clauses.append(m.Implies(self._op(t, a.index), m.And(body)))
        for i in range(len(self.task.atoms)):
            now, nxt = self.states[t][i], self.states[t + 1][i]
            clauses.append(m.Implies(m.And(nxt, m.Not(now)), self._cause(t, self._adders[i], i, True)))
            clauses.append(m.Implies(m.And(now, m.Not(nxt)), self._cause(t, self._deleters[i], i, False)))
        clauses.extend(self._invariant_clauses(t + 1))
        self.solver.add_assertion(m.And(clauses))
        if t in self._goal_guards:      # a plan of t actions idles from step t on
            self.solver.add_assertion(m.Implies(self._goal_guards[t], self._op(t, noop)))
        for group in (self._learned, self._soft):
            for fb in group.forbids:
                self._assert_forbid(fb, t, group)
        self.stats.steps_encoded = len(self.ops)

    def _effects(self, t: int, a: GroundAction) -> list:
        """What action a at step t makes of state t+1 (delete first, then add: an add wins)."""
        m = self.mgr
        out = [self._lit(t + 1, i, True) for i in a.add]
        cond_add: dict[int, list] = {}
        cond_del: dict[int, list] = {}
        for ce in a.conditional:
            c = self._formula(t, ce.cond)
            for i in ce.add:
                cond_add.setdefault(i, []).append(c)
            for i in ce.delete:
                cond_del.setdefault(i, []).append(c)
        added = set(a.add)
        for i in sorted((set(a.delete) | set(cond_add) | set(cond_del)) - added):
            adds = m.Or(cond_add[i]) if i in cond_add else None
            if i in a.delete:
                dels = m.TRUE()
            else:
                dels = m.Or(cond_del[i]) if i in cond_del else None
            if adds is not None:
                out.append(m.Implies(adds, self._lit(t + 1, i, True)))
            if dels is not None:
                when = dels if adds is None else m.And(dels, m.Not(adds))
                out.append(m.Implies(when, self._lit(t + 1, i, False)))
        return out

    def _find_invariants(self) -> None:
        from tampkit.planning.mutex import h2_mutexes, mutex_groups

        mutex = h2_mutexes(self.task)
        if mutex is None:
            return
        self._groups, pairs = mutex_groups(mutex)
        # pairs outside the cliques cost a clause each per step: keep them while they are few
        self._pairs = pairs if len(pairs) <= 20 * max(1, len(self.task.atoms)) else []
        self.stats.invariant_groups = len(self._groups)
        self.stats.invariant_pairs = len(self._pairs)

    def _invariant_clauses(self, t: int) -> list:
        """At most one atom of each mutex group (sequential counter), and the other mutex pairs, at state t."""
        m = self.mgr
        s, neg = self.states[t], self._negated[t]
        out = []
        for g, group in enumerate(self._groups):
            xs = [s[i] for i in group]
            if len(xs) <= 4:
                out.extend(m.Or(neg[i], neg[j]) for k, i in enumerate(group) for j in group[k + 1:])
                continue
            aux = [m.Symbol(f"amo{t}_{g}_{k}") for k in range(len(xs) - 1)]
            out.append(m.Implies(xs[0], aux[0]))
            for k in range(1, len(xs) - 1):
                out.append(m.Implies(xs[k], aux[k]))
                out.append(m.Implies(aux[k - 1], aux[k]))
                out.append(m.Implies(xs[k], m.Not(aux[k - 1])))
            out.append(m.Implies(xs[-1], m.Not(aux[-1])))
        out.extend(m.Or(neg[i], neg[j]) for i, j in self._pairs)
        return out

    def _cause(self, t: int, actions: list[GroundAction], atom: int, adds: bool):
        """The disjunction of ways step t can make atom true (adds) or false."""
        m = self.mgr
        parts = []
        for a in actions:
            unconditional = atom in (a.add if adds else a.delete)
            if unconditional:
                parts.append(self._op(t, a.index))
                continue
            conds = [ce.cond for ce in a.conditional if atom in (ce.add if adds else ce.delete)]
            parts.append(m.And(self._op(t, a.index), m.Or([self._formula(t, c) for c in conds])))
        return m.Or(parts) if parts else m.FALSE()

    def _ensure_steps(self, k: int) -> None:
        t0 = time.perf_counter()
        while len(self.ops) < k:
            self._add_step()
        self.stats.encode_time += time.perf_counter() - t0

    def _goal_guard(self, k: int):
        """The assumption "a plan of exactly k actions": goal at k, an action at k-1, no-ops from k."""
        g = self._goal_guards.get(k)
        if g is None:
            m = self.mgr
            g = m.Symbol(f"goal_{k}")
            noop = len(self.task.actions)
            parts = [self._formula(k, self.task.goal)]
            if k > 0:
                parts.append(m.Not(self._op(k - 1, noop)))
            if k < len(self.ops):
                parts.append(self._op(k, noop))
            self.solver.add_assertion(m.Implies(g, m.And(parts)))
            self._goal_guards[k] = g
        return g

    # -- learned constraints -----------------------------------------------------------------
    def _assert_forbid(self, fb: Forbid, t: int, group: _Learned) -> None:
        m = self.mgr
        lits = [m.Not(group.guard), m.Not(self._op(t, fb.action))]
        lits.extend(self._lit(t, i, not v) for i, v in fb.premise)
        self.solver.add_assertion(m.Or(lits))

    def forbid(self, action: GroundAction | int, premise: Iterable[tuple[int, bool]], *,
               soft: bool = False) -> Forbid:
        """Never take action at a step where every (atom, value) of premise holds.

        soft: a screen's verdict, not the refiner's; soft constraints are lifted before the search
        clears its constraints or gives up (see next_plan).
        """
        idx = action if isinstance(action, int) else action.index
        fb = Forbid(idx, tuple(sorted(set(premise))))
        group = self._soft if soft else self._learned
        group.forbids.append(fb)
        t0 = time.perf_counter()
        for t in range(len(self.ops)):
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
        lits = [m.Not(group.guard)] + [m.Not(self._op(t, a)) for t, a in enumerate(seq)]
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
        n = self.soft_count
        self.solver.add_assertion(self.mgr.Not(self._soft.guard))
        self._soft = _Learned(self._new_guard())
        self.stats.lifted += n
        self.stats.lifts += 1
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
    def solve_at(self, k: int, deadline: float | None = None) -> list[GroundAction] | None:
        """One solver call: a plan of exactly k actions under the learned constraints, or None.

        With a deadline, z3 stops when it passes (timed_out is then set and None returned).
        """
        from pysmt.exceptions import SolverReturnedUnknownResultError

        self.timed_out = False
        self._ensure_steps(k)
        assumptions = [self._goal_guard(k), self._learned.guard, self._soft.guard]
        ms = 0 if deadline is None else max(1, int((deadline - time.perf_counter()) * 1000))
        self.solver.z3.set("timeout", ms)         # 0: no limit
        t0 = time.perf_counter()
        try:
            sat = self.solver.solve(assumptions)
        except SolverReturnedUnknownResultError:
            self.timed_out = True
            return None
        finally:
            self.stats.solve_time += time.perf_counter() - t0
            self.stats.solver_calls += 1
        if not sat:
            return None
        # One z3 model for the whole plan: pysmt's get_value builds a fresh model per call, which
        # for a formula of thousands of atoms costs milliseconds each.
        model = self.solver.z3.model()
        conv = self.solver.converter
        plan = []
        for t in range(k):
            idx = model.eval(conv.convert(self.ops[t]), model_completion=True).as_long()
            plan.append(self.task.actions[idx])
        return plan

    def next_plan(self, deadline: float | None = None) -> list[GroundAction] | None:
        """The next candidate plan: the current horizon first, deepening while unsat.

        When the last horizon is exhausted under learned constraints, first the soft ones (a
        screen's verdicts) are lifted, then, if the horizon is exhausted again, every constraint
        is cleared (once, if enabled); each time the search starts again from the shortest horizon
        that had a plan, so that plans rejected earlier are reconsidered, shortest first. None when
        the last horizon is exhausted or the deadline has passed.
        """
        while True:
            if deadline is not None and time.perf_counter() > deadline:
                self.timed_out = True
                return None
            plan = self.solve_at(self.k, deadline)
            if self.timed_out:
                return None
            if plan is not None:
                if self._first_plan_k is None:
                    self._first_plan_k = self.k
                return plan
            if self.k >= self.max_horizon:
                if self.lift_soft_at_last_horizon and self.soft_count:
                    self.lift_soft()
                    self.k = self._first_plan_k if self._first_plan_k is not None else 0
                    continue
                if (self.clear_at_last_horizon and not self._last_horizon_cleared
                        and self.learned_count):
                    self._last_horizon_cleared = True
                    self.clear_learned()
                    self.k = self._first_plan_k if self._first_plan_k is not None else 0
                    continue
                return None
            self.k += 1

    def plan(self, deadline: float | None = None) -> list[GroundAction] | None:
        """A shortest plan under the constraints learned so far, or None within the limits."""
        return self.next_plan(deadline)
