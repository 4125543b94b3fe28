"""The factored SMT encoding: lifted action choice, finite-domain state, one step independent of grid size.

The ground encoding (ground_encoding.py) spends one implication per ground action per step, so a
step's formula grows with the number of locations. This one encodes the schemas instead:

- the action at step t is a schema selector ``sch[t]`` plus one argument bit-vector per
  parameter slot ``arg[t][j]`` holding an object's code (objects of a type have consecutive
  codes, so "arg j is a location" is a range check);
- state atoms that an invariant groups (invariants.py: "box b stands at one location or is held")
  are one bit-vector ``val[t][g]`` per group holding (part, value objects), or NONE; the other
  dynamic atoms stay Booleans;
- a precondition atom ``at(?b, ?l)`` becomes "for the group of the box in arg ?b, its value is
  (at, arg ?l)": one disjunct per group key (three boxes), not per location; static predicates
  become small tables over argument codes, compressed to code intervals;
- effects and explanatory frame axioms are per group and per schema ("val[t+1][g] differs from
  val[t][g] only if a schema touching g's key was chosen").

Its semantics are exactly those of the ground task: a lifted action is chosen only where its
precondition holds in a reachable state, and every such action was grounded (relaxed
reachability admits it). The plan is read back as ground actions of the task, and learned
constraints name ground actions and atoms as before, so the planner above does not know which
encoding it drives.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from tampkit.core import limits
from tampkit.pddl.grounding import Atom, Formula, GroundAction, GroundTask
from tampkit.planning.clauses import at_most_one, ground_formula
from tampkit.planning.invariants import Invariant, choose_partition, find_invariants, is_simple, simple_literals


# h^2 mutexes only on small tasks: on a 346-location grid they cost 0.7 s of a 0.8 s plan and
# prune nothing the finite-domain variables do not already say.
MUTEX_ATOMS = 500


def _bits(n: int) -> int:
    return max(1, math.ceil(math.log2(max(2, n))))


def applicable(task: GroundTask) -> str | None:
    """None if the factored encoding can take the task, else why not."""
    lifted = task.lifted
    if lifted is None:
        return "the task carries no lifted schemas"
    for sch in lifted.schemas:
        if not is_simple(sch):
            return (f"action {sch.name} has a precondition that is not a conjunction of literals, "
                    "or a conditional or universal effect")
    return None


class FactoredEncoding:
    """See module docstring. Terms are pysmt FNodes of one environment."""

    name = "factored"

    def __init__(self, task: GroundTask, env, invariants: bool = True):
        why = applicable(task)
        if why is not None:
            raise ValueError(f"factored encoding: {why}")
        self.task = task
        self.env = env
        m = self.mgr = env.formula_manager
        self.types = env.type_manager
        # the planner asks for the same literals and action terms once per learned clause
        self._lits: dict[tuple[int, int, bool], object] = {}
        self._ops: dict[tuple[int, int], object] = {}
        lifted = task.lifted
        self.schemas = lifted.schemas
        # object codes: depth-first over the type tree, so every type's objects are consecutive
        children: dict[str | None, list[str]] = defaultdict(list)
        for t, parent in lifted.parents.items():
            children[parent].append(t)
        own: dict[str, list[str]] = defaultdict(list)
        for obj, t in lifted.objects:
            own[t].append(obj)
        order: list[str] = []
        self.type_range: dict[str, tuple[int, int]] = {}

        def visit(t: str) -> None:
            lo = len(order)
            order.extend(sorted(own.get(t, [])))
            for c in sorted(children.get(t, [])):
                visit(c)
            self.type_range[t] = (lo, len(order) - 1)

        roots = sorted(children.get(None, []))
        for t in roots:
            visit(t)
        for t in sorted(own):                  # objects of a type no user type tree lists
            if t not in self.type_range:
                visit(t)
        self.code = {o: i for i, o in enumerate(order)}
        self.objects = order
        self.w = _bits(len(order) + 1)
        self.arity = max([len(s.params) for s in self.schemas] + [1])
        self.noop_code = len(self.schemas)
        self.sw = _bits(len(self.schemas) + 1)
        self._by_args = {(a.name, a.args): a for a in task.actions}

        # predicates: which atoms are state variables, which are constants
        self.atoms_of: dict[str, list[int]] = defaultdict(list)
        for i, (pred, _) in enumerate(task.atoms):
            self.atoms_of[pred].append(i)
        self.const_true: dict[str, list[tuple]] = defaultdict(list)
        for (pred, args), v in task.constants.items():
            if v:
                self.const_true[pred].append(args)
        for pred, args in lifted.static_true:
            self.const_true[pred].append(args)
        for v in self.const_true.values():
            v.sort()
        arity: dict[str, int] = {}
        for pred, args in list(task.atoms) + list(task.constants):
            arity[pred] = len(args)
        init_atoms = [task.atoms[i] for i in sorted(task.init)] + sorted(a for a, v in task.constants.items() if v)
        found = find_invariants(self.schemas, arity, init_atoms)
        counts = {p: len(ix) for p, ix in self.atoms_of.items()}
        self.invariants: list[Invariant] = choose_partition(found, counts)
        self._setup_groups()
        self._amo: list[list[int]] = []
        self._pairs: list[tuple[int, int]] = []
        if invariants and len(task.atoms) <= MUTEX_ATOMS:
            self._find_mutexes()
        self.stats = {"groups": len(self.groups), "boolean_atoms": len(self.bool_atoms),
                      "invariants": len(self.invariants), "invariant_groups": len(self._amo),
                      "invariant_pairs": len(self._pairs)}
        self.sch: list = []
        self.args: list[list] = []
        self.val: list[list] = []        # val[t][g]
        self.boo: list[dict] = []        # boo[t][atom] -> Bool
        self._new_state()

    # -- groups ------------------------------------------------------------------------------
    def _setup_groups(self) -> None:
        task = self.task
        self.part_of: dict[str, tuple[int, int]] = {}      # pred -> (invariant, part)
        for k, inv in enumerate(self.invariants):
            for j, p in enumerate(inv.parts):
                self.part_of[p.pred] = (k, j)
        vmax = 0
        for inv in self.invariants:
            for p in inv.parts:
                vmax = max(vmax, arity_of(p, task) - len(p.key))
        self.vw = vmax * self.w                                   # value field width
        self.pw = _bits(max([len(inv.parts) for inv in self.invariants] + [1]) + 1)
        self.gw = self.pw + self.vw
        self.none = ((1 << self.pw) - 1) << self.vw
        self.groups: list[tuple[int, tuple]] = []                 # (invariant, key objects)
        self.group_index: dict[tuple[int, tuple], int] = {}
        self.atom_group: dict[int, tuple[int, int]] = {}          # atom -> (group, code)
        self.bool_atoms: list[int] = []
        self.group_const: dict[int, int] = {}                      # group -> constant value code

        def group(k: int, key: tuple) -> int:
            g = self.group_index.get((k, key))
            if g is None:
                g = self.group_index[(k, key)] = len(self.groups)
                self.groups.append((k, key))
            return g

        for i, (pred, args) in enumerate(task.atoms):
            if pred in self.part_of:
                k, j = self.part_of[pred]
                p = self.invariants[k].parts[j]
                g = group(k, tuple(args[x] for x in p.key))
                self.atom_group[i] = (g, self.value_code(j, p, args))
            else:
                self.bool_atoms.append(i)
        for pred, tuples in self.const_true.items():
            if pred in self.part_of:
                k, j = self.part_of[pred]
                p = self.invariants[k].parts[j]
                for args in tuples:
                    self.group_const[group(k, tuple(args[x] for x in p.key))] = self.value_code(j, p, args)
        self.groups_of_inv: dict[int, list[int]] = defaultdict(list)
        for g, (k, _) in enumerate(self.groups):
            self.groups_of_inv[k].append(g)

    def _find_mutexes(self) -> None:
        """h^2 mutexes the finite-domain variables do not already express, as extra clauses.

        They change no plan, only how fast "no plan of k steps" is proved: on gripper, where
        "a gripper holds one ball" is not one of the variables, about 10x.
        """
        from tampkit.planning.mutex import h2_mutexes, mutex_groups

        mutex = h2_mutexes(self.task)
        if mutex is None:
            return
        by_group: dict[int, list[int]] = defaultdict(list)
        for i, (g, _) in self.atom_group.items():
            by_group[g].append(i)
        for members in by_group.values():
            mutex[np.ix_(members, members)] = False
        self._amo, pairs = mutex_groups(mutex)
        self._pairs = pairs if len(pairs) <= 20 * max(1, len(self.task.atoms)) else []

    def _mutex_clauses(self, t: int) -> list:
        m = self.mgr
        out = []
        for g, group in enumerate(self._amo):
            out.extend(at_most_one(m, [self.lit(t, i, True) for i in group], f"amo{t}_{g}"))
        out.extend(m.Or(self.lit(t, i, False), self.lit(t, j, False)) for i, j in self._pairs)
        return out

    def value_code(self, j: int, part, args: tuple) -> int:
        """The bit-vector value of atom pred(args) in its group (part j)."""
        vals = [args[x] for x in range(len(args)) if x not in part.key]
        code = j << self.vw
        for n, o in enumerate(vals):
            code |= self.code[o] << (self.vw - (n + 1) * self.w)
        return code

    # -- variables ---------------------------------------------------------------------------
    def _new_state(self) -> None:
        m, t = self.mgr, len(self.val)
        bv = self.types.BVType(self.gw)
        self.val.append([m.Symbol(f"v{t}_{g}", bv) for g in range(len(self.groups))])
        self.boo.append({i: m.Symbol(f"s{t}_{i}") for i in self.bool_atoms})

    def _new_op(self, t: int) -> None:
        m = self.mgr
        self.sch.append(m.Symbol(f"sch{t}", self.types.BVType(self.sw)))
        self.args.append([m.Symbol(f"arg{t}_{j}", self.types.BVType(self.w)) for j in range(self.arity)])

    def bv(self, value: int, width: int):
        return self.mgr.BV(value, width)

    # -- the interface the planner uses --------------------------------------------------------
    def lit(self, t: int, atom: int, value: bool):
        """Atom `atom` has truth `value` in state t."""
        key = (t, atom, value)
        x = self._lits.get(key)
        if x is None:
            x = self._lits[key] = self._make_lit(t, atom, value)
        return x

    def _make_lit(self, t: int, atom: int, value: bool):
        m = self.mgr
        if atom in self.atom_group:
            g, code = self.atom_group[atom]
            x = m.Equals(self.val[t][g], self.bv(code, self.gw))
        else:
            x = self.boo[t][atom]
        return x if value else m.Not(x)

    def simplify_premise(self, premise: tuple[tuple[int, bool], ...]) -> tuple[tuple[int, bool], ...]:
        """The premise without literals its others imply: "b is at l" already says "b is not at l2".

        A full-state premise (generalisation=state) lists every false atom; on a group each one
        would be a bit-vector disequality in every step's clause (5x the solve time at 0.02 m).
        """
        positive = {self.atom_group[i][0] for i, v in premise if v and i in self.atom_group}
        return tuple((i, v) for i, v in premise
                     if v or i not in self.atom_group or self.atom_group[i][0] not in positive)

    def formula(self, t: int, f: Formula):
        """A ground formula over atom indices, in state t."""
        return ground_formula(self.mgr, f, lambda atom, value: self.lit(t, atom, value))

    def op_is(self, t: int, action: int):
        """The action at step t is ground action `action`."""
        key = (t, action)
        x = self._ops.get(key)
        if x is None:
            a = self.task.actions[action]
            m = self.mgr
            s = self._schema_index[a.name]
            parts = [m.Equals(self.sch[t], self.bv(s, self.sw))]
            parts += [m.Equals(self.args[t][j], self.bv(self.code[o], self.w)) for j, o in enumerate(a.args)]
            x = self._ops[key] = m.And(parts)
        return x

    def noop(self, t: int):
        """No action at step t."""
        return self.mgr.Equals(self.sch[t], self.bv(self.noop_code, self.sw))

    @property
    def _schema_index(self) -> dict[str, int]:
        d = getattr(self, "_schema_index_cache", None)
        if d is None:
            d = self._schema_index_cache = {s.name: i for i, s in enumerate(self.schemas)}
        return d

    def initial(self):
        """State 0 is the initial state."""
        m = self.mgr
        parts = []
        values = {g: self.group_const.get(g, self.none) for g in range(len(self.groups))}
        for i in self.task.init:
            if i in self.atom_group:
                g, code = self.atom_group[i]
                values[g] = code
        for g, v in values.items():
            parts.append(m.Equals(self.val[0][g], self.bv(v, self.gw)))
        for i in self.bool_atoms:
            parts.append(self.boo[0][i] if i in self.task.init else m.Not(self.boo[0][i]))
        return m.And(parts)

    def action_at(self, t: int, value) -> GroundAction:
        """The ground action a model chose at step t; value(term) -> int reads the model."""
        s = value(self.sch[t])
        sch = self.schemas[s]
        args = tuple(self.objects[value(self.args[t][j])] for j in range(len(sch.params)))
        a = self._by_args.get((sch.name, args))
        if a is None:
            raise RuntimeError(f"factored encoding chose ({sch.name} {' '.join(args)}), which is not a "
                               "ground action of the task (a bug: please report it)")
        return a

    # -- one step --------------------------------------------------------------------------------
    def step(self, t: int) -> list:
        """Clauses of the transition from state t to t+1 (allocates state t+1)."""
        m = self.mgr
        self._new_op(t)
        self._new_state()
        sch, args = self.sch[t], self.args[t]
        out = []
        if self.noop_code + 1 < 2 ** self.sw:
            out.append(m.BVULE(sch, self.bv(self.noop_code, self.sw)))
        if t > 0:
            out.append(m.Implies(self.noop(t - 1), self.noop(t)))
        zero = self.bv(0, self.w)
        out.append(m.Implies(self.noop(t), m.And([m.Equals(a, zero) for a in args])))
        # effects collected per group / Boolean atom for the frame axioms
        changes_g: dict[int, list] = defaultdict(list)
        changes_add: dict[int, list] = defaultdict(list)
        changes_del: dict[int, list] = defaultdict(list)
        for s, schema in enumerate(self.schemas):
            guard = m.Equals(sch, self.bv(s, self.sw))
            body = []
            for j, (_, typ) in enumerate(schema.params):
                lo, hi = self.type_range.get(typ, (0, -1))
                if hi < lo:
                    body.append(m.FALSE())
                    continue
                if lo > 0:
                    body.append(m.BVULE(self.bv(lo, self.w), args[j]))
                body.append(m.BVULE(args[j], self.bv(hi, self.w)))
            for j in range(len(schema.params), self.arity):
                body.append(m.Equals(args[j], zero))
            for c in simple_literals(schema.pre):
                body.append(self._condition(t, c, args))
            body.extend(self._effects(t, s, schema, guard, args, changes_g, changes_add, changes_del))
            out.append(m.Implies(guard, m.And(body)))
        limits.check(f"encoding step {t} of the task")
        for g in range(len(self.groups)):
            now, nxt = self.val[t][g], self.val[t + 1][g]
            cause = m.Or(changes_g[g]) if changes_g[g] else m.FALSE()
            out.append(m.Implies(m.Not(m.Equals(nxt, now)), cause))
        for n, i in enumerate(self.bool_atoms):
            if not n & 1023:
                limits.check(f"encoding step {t} of the task")
            now, nxt = self.boo[t][i], self.boo[t + 1][i]
            out.append(m.Implies(m.And(nxt, m.Not(now)), m.Or(changes_add[i]) if changes_add[i] else m.FALSE()))
            out.append(m.Implies(m.And(now, m.Not(nxt)), m.Or(changes_del[i]) if changes_del[i] else m.FALSE()))
        out.extend(self._mutex_clauses(t + 1))
        return out

    def _term(self, spec: tuple, args: list):
        if spec[0] == "p":
            return args[spec[1]]
        return self.bv(self.code[spec[1]], self.w)

    def _match(self, specs: tuple, objs: tuple, args: list):
        """The arguments given by specs equal objs (None if a constant differs)."""
        m = self.mgr
        parts = []
        for s, o in zip(specs, objs):
            if s[0] == "o":
                if s[1] != o:
                    return None
                continue
            parts.append(m.Equals(args[s[1]], self.bv(self.code[o], self.w)))
        return m.And(parts) if parts else m.TRUE()

    def _condition(self, t: int, c: tuple, args: list):
        m = self.mgr
        if c[0] == "const":
            return m.TRUE() if c[1] else m.FALSE()
        if c[0] == "eq":
            x = m.Equals(self._term(c[1], args), self._term(c[2], args))
            return x if c[3] else m.Not(x)
        _, pred, specs, positive = c
        x = self._holds(t, pred, specs, args)
        return x if positive else m.Not(x)

    def _holds(self, t: int, pred: str, specs: tuple, args: list):
        """Atom pred(specs) is true in state t, for the arguments chosen at step t."""
        m = self.mgr
        if pred in self.part_of:
            k, j = self.part_of[pred]
            part = self.invariants[k].parts[j]
            value = self._value_term(j, part, specs, args)
            parts = []
            for g in self._groups_matching(k, part, specs):
                km = self._match(tuple(specs[x] for x in part.key), self.groups[g][1], args)
                parts.append(m.And(km, m.Equals(self.val[t][g], value)))
            return m.Or(parts) if parts else m.FALSE()
        parts = []
        for i in self.atoms_of.get(pred, ()):
            mt = self._match(specs, self.task.atoms[i][1], args)
            if mt is not None:
                parts.append(m.And(mt, self.boo[t][i]))
        parts.append(self._table(pred, specs, args))
        return m.Or(parts)

    def _groups_matching(self, k: int, part, specs: tuple) -> list[int]:
        key_specs = [specs[x] for x in part.key]
        out = []
        for g in self.groups_of_inv[k]:
            key = self.groups[g][1]
            if all(s[0] != "o" or s[1] == o for s, o in zip(key_specs, key)):
                out.append(g)
        return out

    def _value_term(self, j: int, part, specs: tuple, args: list):
        m = self.mgr
        fields = [self.bv(j, self.pw)]
        vals = [specs[x] for x in range(len(specs)) if x not in part.key]
        fields += [self._term(s, args) for s in vals]
        pad = self.vw - len(vals) * self.w
        if pad > 0:
            fields.append(self.bv(0, pad))
        out = fields[0]
        for f in fields[1:]:
            out = m.BVConcat(out, f)
        return out

    def _table(self, pred: str, specs: tuple, args: list):
        """Some constant-true atom of pred equals pred(specs), as code intervals (see _table_rows)."""
        m = self.mgr
        rows = self._table_rows(pred, specs)
        if rows is True:
            return m.TRUE()
        slots, rows = rows
        parts = []
        for head, intervals in rows:
            conj = [m.Equals(args[specs[n][1]], self.bv(c, self.w)) for n, c in zip(slots[:-1], head)]
            last = args[specs[slots[-1]][1]]
            ranges = []
            for lo, hi in intervals:
                if lo == hi:
                    ranges.append(m.Equals(last, self.bv(lo, self.w)))
                else:
                    ranges.append(m.And(m.BVULE(self.bv(lo, self.w), last), m.BVULE(last, self.bv(hi, self.w))))
            conj.append(m.Or(ranges))
            parts.append(m.And(conj))
        return m.Or(parts) if parts else m.FALSE()

    def _table_rows(self, pred: str, specs: tuple):
        """The matching constant-true atoms of pred as (slots, rows): each row fixes the codes of all
        free slots but the last and gives intervals of codes for the last one; the slot put last is
        the one that makes the fewest rows and intervals (``in(?l, ?r)``: two rows, one interval each).
        True if an atom matches outright."""
        cache = self.__dict__.setdefault("_rows_cache", {})
        key = (pred, specs)
        if key in cache:
            return cache[key]
        free: list[int] = []
        for n, s in enumerate(specs):        # one slot per distinct parameter
            if s[0] == "p" and all(specs[k] != s for k in free):
                free.append(n)
        tuples = []
        for tup in self.const_true.get(pred, ()):
            if any(s[0] == "o" and s[1] != o for s, o in zip(specs, tup)):
                continue
            if any(tup[k] != tup[specs.index(specs[k])] for k in range(len(specs)) if specs[k][0] == "p"):
                continue                     # the same parameter twice must see the same object
            tuples.append(tuple(self.code[tup[n]] for n in free))
        if not free:
            result = True if tuples else (free, [])
        else:
            best = None
            for last in range(len(free)):
                order = [x for x in range(len(free)) if x != last] + [last]
                rows: dict[tuple, list[int]] = defaultdict(list)
                for tup in tuples:
                    rows[tuple(tup[x] for x in order[:-1])].append(tup[last])
                built = [(head, _intervals(sorted(set(c)))) for head, c in sorted(rows.items())]
                size = sum(len(head) + len(iv) for head, iv in built)
                if best is None or size < best[0]:
                    best = (size, [free[x] for x in order], built)
            result = (best[1], best[2])
        cache[key] = result
        return result

    def _effects(self, t, s, schema, guard, args, changes_g, changes_add, changes_del) -> list:
        m = self.mgr
        out = []
        adds = [(pred, specs) for _, _, pred, specs, v in schema.effects if v]
        dels = [(pred, specs) for _, _, pred, specs, v in schema.effects if not v]
        # grouped atoms
        for k in sorted({self.part_of[p][0] for p, _ in adds + dels if p in self.part_of}):
            inv = self.invariants[k]
            add_k = [(p, sp) for p, sp in adds if p in self.part_of and self.part_of[p][0] == k]
            del_k = [(p, sp) for p, sp in dels if p in self.part_of and self.part_of[p][0] == k]
            for g in self.groups_of_inv[k]:
                key = self.groups[g][1]
                nxt, now = self.val[t + 1][g], self.val[t][g]
                add_match = []
                for pred, specs in add_k:
                    j = self.part_of[pred][1]
                    part = inv.parts[j]
                    km = self._match(tuple(specs[x] for x in part.key), key, args)
                    if km is None:
                        continue
                    add_match.append(km)
                    out.append(m.Implies(km, m.Equals(nxt, self._value_term(j, part, specs, args))))
                    changes_g[g].append(m.And(guard, km))
                for pred, specs in del_k:
                    j = self.part_of[pred][1]
                    part = inv.parts[j]
                    km = self._match(tuple(specs[x] for x in part.key), key, args)
                    if km is None:
                        continue
                    was = m.And(km, m.Equals(now, self._value_term(j, part, specs, args)))
                    unless = [m.Not(a) for a in add_match]
                    out.append(m.Implies(m.And([was] + unless), m.Equals(nxt, self.bv(self.none, self.gw))))
                    changes_g[g].append(m.And(guard, was))
        # Boolean atoms
        for pred in sorted({p for p, _ in adds + dels if p not in self.part_of}):
            add_p = [sp for p, sp in adds if p == pred]
            del_p = [sp for p, sp in dels if p == pred]
            for i in self.atoms_of.get(pred, ()):
                objs = self.task.atoms[i][1]
                add_m = [x for x in (self._match(sp, objs, args) for sp in add_p) if x is not None]
                del_m = [x for x in (self._match(sp, objs, args) for sp in del_p) if x is not None]
                nxt = self.boo[t + 1][i]
                for x in add_m:
                    out.append(m.Implies(x, nxt))
                    changes_add[i].append(m.And(guard, x))
                for x in del_m:
                    out.append(m.Implies(m.And([x] + [m.Not(a) for a in add_m]), m.Not(nxt)))
                    changes_del[i].append(m.And(guard, x))
        return out


def arity_of(part, task: GroundTask) -> int:
    """The arity of a part's predicate, from the task's atoms or constants."""
    for pred, args in list(task.atoms) + list(task.constants):
        if pred == part.pred:
            return len(args)
    return len(part.key)


def _intervals(codes: list[int]) -> list[tuple[int, int]]:
    out: list[tuple[int, int]] = []
    for c in codes:
        if out and out[-1][1] + 1 == c:
            out[-1] = (out[-1][0], c)
        else:
            out.append((c, c))
    return out
