"""The ground SMT encoding: one Boolean per ground atom, one implication per ground action per step.

State variables s[t][f] for every ground atom f and one action choice per step: a bit-vector
op[t] whose value is the index of the action taken at step t, or "none" (a no-op, allowed only
after the plan's last action), so "at most one action per step" costs nothing. For each step t:

    (op[t] = a)  ->  pre(a)@t  and  eff(a)@t+1                  (preconditions, effects; an add
                                                                  wins over a delete, as in PDDL)
    s[t+1][f] and not s[t][f]  ->  OR{op[t] = a : a adds f}      (explanatory frame axioms)
    not s[t+1][f] and s[t][f]  ->  OR{op[t] = a : a deletes f}
    op[t] = none  ->  op[t+1] = none

plus, when they are cheap to find, h^2 mutex invariants (tampkit/planning/mutex.py). It takes
every task the grounder produces (disjunctive and quantified preconditions, conditional effects);
its step grows with the number of ground actions, which is why tasks the factored encoding can
take (factored_encoding.py) use that one instead.
"""

from __future__ import annotations

import math

from tampkit.core import limits
from tampkit.pddl.grounding import Formula, GroundAction, GroundTask
from tampkit.planning.clauses import at_most_one, ground_formula


class GroundEncoding:
    """See module docstring. Terms are pysmt FNodes of one environment."""

    name = "ground"

    def __init__(self, task: GroundTask, env, invariants: bool = True):
        self.task = task
        self.env = env
        self.mgr = env.formula_manager
        # op[t] in 0..n: an action's index, or n for "no action" (only after the plan's last step)
        self.width = max(1, math.ceil(math.log2(len(task.actions) + 2)))
        self.states: list[list] = []       # states[t][atom] -> Bool symbol
        self._negated: list[list] = []     # _negated[t][atom] -> Not(states[t][atom])
        self.ops: list = []                # ops[t] -> BV symbol
        self._op_terms: list[list] = []    # _op_terms[t][a] -> (op[t] = a), made once per step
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
        self._groups: list[list[int]] = []
        self._pairs: list[tuple[int, int]] = []
        if invariants:
            self._find_invariants()
        self.stats = {"invariant_groups": len(self._groups), "invariant_pairs": len(self._pairs)}
        self._group_of: dict[int, frozenset[int]] = {}     # atom -> the mutex groups it is in
        for g, group in enumerate(self._groups):
            for i in group:
                self._group_of[i] = self._group_of.get(i, frozenset()) | {g}
        self._add_state()

    # -- the interface the planner uses --------------------------------------------------------
    def initial(self):
        """State 0 is the initial state."""
        m, task = self.mgr, self.task
        return m.And([self.states[0][i] if i in task.init else m.Not(self.states[0][i])
                      for i in range(len(task.atoms))])

    def lit(self, t: int, atom: int, value: bool):
        """Atom `atom` has truth `value` in state t."""
        return self.states[t][atom] if value else self._negated[t][atom]

    def simplify_premise(self, premise: tuple[tuple[int, bool], ...]) -> tuple[tuple[int, bool], ...]:
        """The premise without the false atoms that its true ones already rule out through a mutex group.

        A full-state premise (generalisation=state) lists every false atom: "red is at l" already
        says "red is not at l2" wherever the invariant clauses hold, which they do in every step.
        """
        if not self._group_of:
            return premise
        ruled = frozenset().union(*(self._group_of.get(i, ()) for i, v in premise if v))
        return tuple((i, v) for i, v in premise if v or not (self._group_of.get(i, frozenset()) & ruled))

    def formula(self, t: int, f: Formula):
        """A ground formula over atom indices, in state t."""
        return ground_formula(self.mgr, f, lambda atom, value: self.lit(t, atom, value))

    def op_is(self, t: int, action: int):
        """The action at step t is ground action `action`."""
        return self._op_terms[t][action]

    def noop(self, t: int):
        """No action at step t."""
        return self.op_is(t, len(self.task.actions))

    def action_at(self, t: int, value) -> GroundAction:
        """The ground action a model chose at step t; value(term) -> int reads the model."""
        return self.task.actions[value(self.ops[t])]

    def step(self, t: int) -> list:
        """Clauses of the transition from state t to t+1 (allocates state t+1)."""
        m = self.mgr
        self._add_state()
        op = m.Symbol(f"op{t}", self.env.type_manager.BVType(self.width))
        self.ops.append(op)
        # each (op[t] = a) is asked for by its action's clause and by every frame axiom it explains:
        # made once here, not once per use (pysmt would return the same node, after the same work)
        self._op_terms.append([m.Equals(op, m.BV(a, self.width)) for a in range(len(self.task.actions) + 1)])
        acts = self.task.actions
        noop = len(acts)
        clauses = []
        if noop + 1 < 2 ** self.width:
            clauses.append(m.BVULE(op, m.BV(noop, self.width)))
        if t > 0:   # no-ops only as a suffix, so a blocked prefix cannot reappear shifted
            clauses.append(m.Implies(self.noop(t - 1), self.noop(t)))
        for a in acts:
            if not a.index & 1023:
                limits.check(f"encoding step {t} of the task")
            body = [self.lit(t, i, v) for i, v in a.pre]
            if a.pre_rest is not True:
                body.append(self.formula(t, a.pre_rest))
            body.extend(self._effects(t, a))
            clauses.append(m.Implies(self.op_is(t, a.index), m.And(body)))
        for i in range(len(self.task.atoms)):
            now, nxt = self.states[t][i], self.states[t + 1][i]
            clauses.append(m.Implies(m.And(nxt, m.Not(now)), self._cause(t, self._adders[i], i, True)))
            clauses.append(m.Implies(m.And(now, m.Not(nxt)), self._cause(t, self._deleters[i], i, False)))
        clauses.extend(self._invariant_clauses(t + 1))
        return clauses

    # -- internals ---------------------------------------------------------------------------
    def _add_state(self) -> None:
        t = len(self.states)
        symbols = [self.mgr.Symbol(f"s{t}_{i}") for i in range(len(self.task.atoms))]
        self.states.append(symbols)
        # negations made once: learned premises over the full state repeat them thousands of times
        self._negated.append([self.mgr.Not(x) for x in symbols])

    def _effects(self, t: int, a: GroundAction) -> list:
        """What action a at step t makes of state t+1 (delete first, then add: an add wins)."""
        m = self.mgr
        out = [self.lit(t + 1, i, True) for i in a.add]
        cond_add: dict[int, list] = {}
        cond_del: dict[int, list] = {}
        for ce in a.conditional:
            c = self.formula(t, ce.cond)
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
                out.append(m.Implies(adds, self.lit(t + 1, i, True)))
            if dels is not None:
                when = dels if adds is None else m.And(dels, m.Not(adds))
                out.append(m.Implies(when, self.lit(t + 1, i, False)))
        return out

    def _find_invariants(self) -> None:
        from tampkit.planning.mutex import h2_mutexes, mutex_groups

        mutex = h2_mutexes(self.task)
        if mutex is None:
            return
        self._groups, pairs = mutex_groups(mutex)
        # pairs outside the cliques cost a clause each per step: keep them while they are few
        self._pairs = pairs if len(pairs) <= 20 * max(1, len(self.task.atoms)) else []

    def _invariant_clauses(self, t: int) -> list:
        """At most one atom of each mutex group (sequential counter), and the other mutex pairs, at state t."""
        m = self.mgr
        s, neg = self.states[t], self._negated[t]
        out = []
        for g, group in enumerate(self._groups):
            out.extend(at_most_one(m, [s[i] for i in group], f"amo{t}_{g}"))
        out.extend(m.Or(neg[i], neg[j]) for i, j in self._pairs)
        return out

    def _cause(self, t: int, actions: list[GroundAction], atom: int, adds: bool):
        """The disjunction of ways step t can make atom true (adds) or false."""
        m = self.mgr
        parts = []
        for a in actions:
            unconditional = atom in (a.add if adds else a.delete)
            if unconditional:
                parts.append(self.op_is(t, a.index))
                continue
            conds = [ce.cond for ce in a.conditional if atom in (ce.add if adds else ce.delete)]
            parts.append(m.And(self.op_is(t, a.index), m.Or([self.formula(t, c) for c in conds])))
        return m.Or(parts) if parts else m.FALSE()
