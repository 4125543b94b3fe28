"""Grounding: a lifted unified-planning problem becomes ground atoms and ground actions.

Only what relaxed reachability admits is grounded: starting from the initial facts, an action is
instantiated once its precondition can hold when delete effects are ignored, and its add effects
become reachable in turn, until nothing new appears. Parameters are bound by joining the
precondition's positive atoms against the reachable facts, so an action like
``move(?b ?from ?to)`` is never enumerated over every triple of objects. Static predicates are
evaluated away; atoms no reachable action changes become constants.

Ground conditions are small formulas in negation normal form:
``True``/``False``, ``("lit", atom, value)``, ``("and", parts)``, ``("or", parts)``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Iterator, Union

from tampkit.core import limits
from tampkit.core.errors import InputError, UnsupportedFeature

Atom = tuple[str, tuple[str, ...]]            # (predicate, object names)
Formula = Union[bool, tuple]                   # see module docstring; atoms are ints once indexed


@dataclass(frozen=True)
class ConditionalEffect:
    """Effects that apply only when cond holds in the state the action starts from."""

    cond: Formula
    add: tuple[int, ...]
    delete: tuple[int, ...]


@dataclass(frozen=True)
class GroundAction:
    """One instance of an action schema, over atom indices."""

    index: int
    name: str
    args: tuple[str, ...]
    pre: tuple[tuple[int, bool], ...]          # conjunctive literals (atom, value)
    pre_rest: Formula                          # any other part of the precondition, True if none
    add: tuple[int, ...]
    delete: tuple[int, ...]
    conditional: tuple[ConditionalEffect, ...] = ()

    def __str__(self) -> str:
        return "(" + " ".join((self.name, *self.args)) + ")"


@dataclass
class LiftedSchema:
    """An action schema compiled from unified-planning (lifted tuples; see _Lifter)."""

    name: str
    params: tuple[tuple[str, str], ...]     # (name, type)
    pre: tuple
    joins: list[tuple[str, tuple]]          # top-level positive atoms usable to bind parameters
    effects: list[tuple]                    # (forall vars, cond, pred, argspecs, value)


@dataclass
class LiftedModel:
    """What a lifted (factored) encoding needs besides the ground task: schemas and statics."""

    schemas: list[LiftedSchema]
    static_true: frozenset[Atom]            # true atoms of predicates no schema changes
    dynamic: frozenset[str]                 # predicates some schema changes
    objects: list[tuple[str, str]]          # (object, its own type), every object once
    parents: dict[str, str | None]          # type -> parent type


@dataclass
class GroundTask:
    """A grounded planning task: state atoms, initial state, goal and actions."""

    atoms: list[Atom]
    init: frozenset[int]
    goal: Formula
    actions: list[GroundAction]
    problem: object                            # the lifted unified-planning Problem
    constants: dict[Atom, bool] = field(default_factory=dict)   # atoms no action changes
    notes: list[str] = field(default_factory=list)
    lifted: LiftedModel | None = None          # the schemas it was grounded from

    def __post_init__(self) -> None:
        self.atom_index = {a: i for i, a in enumerate(self.atoms)}
        self._by_text = {str(a): a for a in self.actions}

    def atom_str(self, i: int) -> str:
        """PDDL text of atom i."""
        pred, args = self.atoms[i]
        return "(" + " ".join((pred, *args)) + ")"

    def action(self, text: str) -> GroundAction:
        """The ground action written as "(name arg ...)" (case-insensitive)."""
        key = "(" + " ".join(text.strip().strip("()").lower().split()) + ")"
        if key in self._by_text:
            return self._by_text[key]
        raise KeyError(text)

    def applicable(self, action: GroundAction, state: frozenset[int]) -> bool:
        """Whether action's precondition holds in state (a set of true atoms)."""
        return all((i in state) == v for i, v in action.pre) and evaluate(action.pre_rest, state)

    def apply(self, action: GroundAction, state: frozenset[int]) -> frozenset[int]:
        """The state after action (delete-then-add; conditions read the old state)."""
        add, delete = set(action.add), set(action.delete)
        for ce in action.conditional:
            if evaluate(ce.cond, state):
                add.update(ce.add)
                delete.update(ce.delete)
        return frozenset((set(state) - delete) | add)

    def holds(self, formula: Formula, state: frozenset[int]) -> bool:
        """Whether a ground formula holds in state."""
        return evaluate(formula, state)


def evaluate(f: Formula, state) -> bool:
    """Truth of a ground formula over atom indices in a state (set of true atoms)."""
    if f is True or f is False:
        return f
    tag = f[0]
    if tag == "lit":
        return (f[1] in state) == f[2]
    if tag == "and":
        return all(evaluate(g, state) for g in f[1])
    return any(evaluate(g, state) for g in f[1])


# ---------------------------------------------------------------------------------------------
# Lifted formulas: FNodes compiled once into tuples over parameter indices and variable names.
# argument spec: ("p", i) parameter i, ("v", name) quantified variable, ("o", name) object.


def _variables(c: tuple) -> set:
    """The variable names a lifted condition mentions (those its own quantifiers bind included)."""
    tag = c[0]
    if tag == "atom":
        return {v for k, v in c[2] if k == "v"}
    if tag == "eq":
        return {v for k, v in (c[1], c[2]) if k == "v"}
    if tag == "not":
        return _variables(c[1])
    if tag in ("and", "or"):
        return set().union(*(_variables(x) for x in c[1]))
    if tag in ("exists", "forall"):
        return _variables(c[2])
    return set()


def _conj(parts) -> Formula:
    out: list = []
    for p in parts:
        if p is False:
            return False
        if p is True:
            continue
        if isinstance(p, tuple) and p[0] == "and":
            out.extend(p[1])
        else:
            out.append(p)
    out = list(dict.fromkeys(out))
    if not out:
        return True
    return out[0] if len(out) == 1 else ("and", tuple(out))


def _disj(parts) -> Formula:
    out: list = []
    for p in parts:
        if p is True:
            return True
        if p is False:
            continue
        if isinstance(p, tuple) and p[0] == "or":
            out.extend(p[1])
        else:
            out.append(p)
    out = list(dict.fromkeys(out))
    if not out:
        return False
    return out[0] if len(out) == 1 else ("or", tuple(out))


class _Lifter:
    """Compiles unified-planning FNodes into lifted tuples; rejects what cannot be grounded."""

    def __init__(self, source: str | None):
        self.source = source

    def arg(self, node, params: dict[str, int]) -> tuple:
        if node.is_parameter_exp():
            return ("p", params[node.parameter().name])
        if node.is_variable_exp():
            return ("v", node.variable().name)
        if node.is_object_exp():
            return ("o", node.object().name)
        raise UnsupportedFeature(f"argument {node} is not an object, parameter or variable",
                                 source=self.source)

    def cond(self, node, params: dict[str, int]) -> tuple:
        if node.is_bool_constant():
            return ("const", node.bool_constant_value())
        if node.is_fluent_exp():
            if not node.fluent().type.is_bool_type():
                raise UnsupportedFeature(f"non-Boolean fluent {node.fluent().name}", source=self.source)
            return ("atom", node.fluent().name, tuple(self.arg(a, params) for a in node.args))
        if node.is_parameter_exp() or node.is_variable_exp():
            raise UnsupportedFeature(f"Boolean parameter {node} in a condition", source=self.source)
        if node.is_equals():
            return ("eq", self.arg(node.arg(0), params), self.arg(node.arg(1), params))
        if node.is_not():
            return ("not", self.cond(node.arg(0), params))
        if node.is_and():
            return ("and", tuple(self.cond(a, params) for a in node.args))
        if node.is_or():
            return ("or", tuple(self.cond(a, params) for a in node.args))
        if node.is_implies():
            a, b = (self.cond(x, params) for x in node.args)
            return ("or", (("not", a), b))
        if node.is_iff():
            a, b = (self.cond(x, params) for x in node.args)
            return ("and", (("or", (("not", a), b)), ("or", (a, ("not", b)))))
        if node.is_exists() or node.is_forall():
            vs = tuple((v.name, v.type.name) for v in node.variables())
            return ("exists" if node.is_exists() else "forall", vs, self.cond(node.arg(0), params))
        raise UnsupportedFeature(f"condition {node} ({node.node_type.name.lower()})", source=self.source)


class Grounder:
    """Grounds one unified-planning problem (see module docstring)."""

    def __init__(self, problem, source: str | None = None):
        self.problem = problem
        self.source = source
        self.lift = _Lifter(source)
        self._types()
        self.schemas = [self._schema(a) for a in problem.actions]
        self.dynamic = {s[2] for sch in self.schemas for s in sch.effects}
        self._init_facts()

    # -- objects and types -------------------------------------------------------------------
    def _types(self) -> None:
        self.objects_of: dict[str, list[str]] = {}
        parents: dict[str, str | None] = {}
        for t in self.problem.user_types:
            parents[t.name] = t.father.name if t.father is not None else None
        self.parents = parents
        for t in parents:
            self.objects_of[t] = []
        for o in sorted(self.problem.all_objects, key=lambda o: o.name):
            t = o.type.name
            while t is not None:
                self.objects_of.setdefault(t, []).append(o.name)
                t = parents.get(t)
        self.type_sets = {t: frozenset(objs) for t, objs in self.objects_of.items()}

    def _schema(self, action) -> LiftedSchema:
        if not hasattr(action, "preconditions"):
            raise UnsupportedFeature(f"action {action.name} is not an instantaneous action",
                                     source=self.source)
        params = {p.name: i for i, p in enumerate(action.parameters)}
        for p in action.parameters:
            if not p.type.is_user_type():
                raise UnsupportedFeature(f"parameter {p.name} of {action.name} is not an object",
                                         source=self.source)
        pre = ("and", tuple(self.lift.cond(c, params) for c in action.preconditions))
        flat = self._flatten(pre)
        joins = [(c[1], c[2]) for c in flat
                 if c[0] == "atom" and all(s[0] in ("p", "o") for s in c[2])]
        effects = []
        for e in action.effects:
            if not e.value.is_bool_constant():
                raise UnsupportedFeature(f"effect {e} of {action.name} does not assign true or false",
                                         source=self.source)
            if not e.fluent.is_fluent_exp() or not e.fluent.fluent().type.is_bool_type():
                raise UnsupportedFeature(f"effect {e} of {action.name} on a non-Boolean fluent",
                                         source=self.source)
            vs = tuple((v.name, v.type.name) for v in e.forall)
            cond = self.lift.cond(e.condition, params) if e.is_conditional() else ("const", True)
            effects.append((vs, cond, e.fluent.fluent().name,
                            tuple(self.lift.arg(a, params) for a in e.fluent.args),
                            e.value.bool_constant_value()))
        ptypes = tuple((p.name, p.type.name) for p in action.parameters)
        return LiftedSchema(action.name, ptypes, pre, joins, effects)

    @staticmethod
    def _flatten(c: tuple) -> list[tuple]:
        if c[0] == "and":
            out = []
            for x in c[1]:
                out.extend(Grounder._flatten(x))
            return out
        return [c]

    def _init_facts(self) -> None:
        self.static_true: set[Atom] = set()
        self.init_dynamic: set[Atom] = set()
        for fexp, value in self.problem.explicit_initial_values.items():
            if not fexp.is_fluent_exp() or not fexp.fluent().type.is_bool_type():
                raise UnsupportedFeature(f"initial value of non-Boolean {fexp}", source=self.source)
            if not value.is_bool_constant():
                raise UnsupportedFeature(f"initial value {value} of {fexp}", source=self.source)
            if not value.bool_constant_value():
                continue
            atom = (fexp.fluent().name, tuple(a.object().name for a in fexp.args))
            (self.init_dynamic if atom[0] in self.dynamic else self.static_true).add(atom)
        for f, default in self.problem.fluents_defaults.items():
            if default.is_bool_constant() and default.bool_constant_value():
                raise UnsupportedFeature(f"fluent {f.name} defaults to true", source=self.source)

    # -- grounding formulas ------------------------------------------------------------------
    def _resolve(self, spec: tuple, binding, venv) -> str:
        kind, val = spec
        if kind == "p":
            return binding[val]
        if kind == "v":
            return venv[val]
        return val

    def ground(self, c: tuple, binding, venv, positive: bool = True) -> Formula:
        """Ground lifted condition c in negation normal form, statics evaluated."""
        tag = c[0]
        if tag == "const":
            return c[1] == positive
        if tag == "atom":
            atom = (c[1], tuple(self._resolve(s, binding, venv) for s in c[2]))
            if c[1] not in self.dynamic:
                return (atom in self.static_true) == positive
            return ("lit", atom, positive)
        if tag == "eq":
            return (self._resolve(c[1], binding, venv) == self._resolve(c[2], binding, venv)) == positive
        if tag == "not":
            return self.ground(c[1], binding, venv, not positive)
        if tag in ("and", "or"):
            parts = (self.ground(x, binding, venv, positive) for x in c[1])
            return _conj(parts) if (tag == "and") == positive else _disj(parts)
        # quantifiers expand over the objects of the variables' types
        names = [v for v, _ in c[1]]
        domains = [self.objects_of.get(t, []) for _, t in c[1]]
        outer_or = (tag == "exists") == positive
        body = c[2]
        if body[0] in ("and", "or") and ((body[0] == "and") == positive) == outer_or:
            parts = self._staged(names, domains, body[1], binding, venv, positive, inner_and=outer_or)
        else:
            parts = (self.ground(body, binding, {**venv, **dict(zip(names, combo))}, positive)
                     for combo in itertools.product(*domains))
        return _disj(parts) if outer_or else _conj(parts)

    def _staged(self, names: list, domains: list, parts: tuple, binding, venv, positive: bool,
                inner_and: bool) -> Iterator[Formula]:
        """The ground bodies, combination by combination in product order, of a quantifier whose
        body is a junction of parts (and under exists, or under forall, as the polarity has it).

        A part is grounded as soon as the variables it uses are bound; one that grounds to the
        junction's annihilator (False in a conjunction) makes every combination below it the
        outer junction's identity, which the outer junction drops: that branch is skipped
        unexpanded. A static conjunct such as (surface ?r ?b) so prunes the locations and
        boxes under every other region at once. The formulas are those of grounding each
        combination whole.
        """
        annihilator = not inner_and
        junction = _conj if inner_and else _disj
        level = {n: i for i, n in enumerate(names)}
        ready: list[list[int]] = [[] for _ in range(len(names) + 1)]
        for k, part in enumerate(parts):
            ready[max((level[v] + 1 for v in _variables(part) if v in level), default=0)].append(k)
        values: list = [None] * len(parts)

        def walk(depth: int, env: dict) -> Iterator[Formula]:
            for k in ready[depth]:
                v = self.ground(parts[k], binding, env, positive)
                if v is annihilator:
                    return
                values[k] = v
            if depth == len(names):
                yield junction(list(values))
                return
            for obj in domains[depth]:
                yield from walk(depth + 1, {**env, names[depth]: obj})

        return walk(0, dict(venv))

    @staticmethod
    def relaxed(f: Formula, reachable: set) -> bool:
        """Truth when deletes are ignored: positive literals need a reachable atom."""
        if f is True or f is False:
            return f
        tag = f[0]
        if tag == "lit":
            return (not f[2]) or f[1] in reachable
        if tag == "and":
            return all(Grounder.relaxed(g, reachable) for g in f[1])
        return any(Grounder.relaxed(g, reachable) for g in f[1])

    # -- binding parameters ------------------------------------------------------------------
    def _bindings(self, sch: LiftedSchema, index: dict, facts: dict) -> Iterator[tuple[str, ...]]:
        n = len(sch.params)
        allowed = [self.type_sets.get(t, frozenset()) for _, t in sch.params]
        binding: list[str | None] = [None] * n
        # Atoms of predicates with fewer facts first: they bind the most for the least work.
        joins = sorted(sch.joins, key=lambda j: len(facts.get(j[0], ())))

        def candidates(pred, specs):
            for pos, s in enumerate(specs):
                obj = s[1] if s[0] == "o" else binding[s[1]]
                if obj is not None:
                    return index.get((pred, pos, obj), ())
            return facts.get(pred, ())

        def rec(k: int):
            if k == len(joins):
                free = [i for i in range(n) if binding[i] is None]
                for combo in itertools.product(*(sorted(allowed[i]) for i in free)):
                    for i, o in zip(free, combo):
                        binding[i] = o
                    yield tuple(binding)  # type: ignore[arg-type]
                for i in free:
                    binding[i] = None
                return
            pred, specs = joins[k]
            for args in candidates(pred, specs):
                newly = []
                ok = True
                for s, obj in zip(specs, args):
                    if s[0] == "o":
                        if obj != s[1]:
                            ok = False
                            break
                    elif binding[s[1]] is None:
                        if obj not in allowed[s[1]]:
                            ok = False
                            break
                        binding[s[1]] = obj
                        newly.append(s[1])
                    elif binding[s[1]] != obj:
                        ok = False
                        break
                if ok:
                    yield from rec(k + 1)
                for i in newly:
                    binding[i] = None

        yield from rec(0)

    # -- the fixpoint ------------------------------------------------------------------------
    def run(self) -> GroundTask:
        """Ground the problem; an unreachable goal comes back as task.goal False."""
        reachable: set[Atom] = set(self.init_dynamic)
        facts: dict[str, list] = {}
        index: dict[tuple, list] = {}

        def add_fact(atom: Atom) -> None:
            facts.setdefault(atom[0], []).append(atom[1])
            for pos, obj in enumerate(atom[1]):
                index.setdefault((atom[0], pos, obj), []).append(atom[1])

        for atom in sorted(self.static_true | reachable):
            add_fact(atom)

        cache: dict[tuple, Formula] = {}
        accepted: dict[tuple, tuple] = {}            # (schema, binding) -> (pre, effects)
        pending_effects: list[tuple] = []            # conditional adds not yet reachable
        size_limits = limits.sizes()
        tried = 0
        changed = True
        while changed:
            changed = False
            new_atoms: list[Atom] = []
            for si, sch in enumerate(self.schemas):
                for binding in self._bindings(sch, index, facts):
                    tried += 1
                    if not tried & 1023:
                        # the work and the memory grow with the bindings: stop at the limits
                        limits.check("grounding")
                        size_limits.refuse_ground_actions(len(accepted))
                    key = (si, binding)
                    if key in accepted:
                        continue
                    pre = cache.get(key)
                    if pre is None:
                        pre = self.ground(sch.pre, binding, {})
                        cache[key] = pre
                    if pre is False or not self.relaxed(pre, reachable):
                        continue
                    effects = self._ground_effects(sch, binding)
                    accepted[key] = (pre, effects)
                    for cond, atom, value in effects:
                        if value:
                            pending_effects.append((cond, atom))
            still = []
            for cond, atom in pending_effects:
                if atom in reachable:
                    continue
                if self.relaxed(cond, reachable):
                    reachable.add(atom)
                    new_atoms.append(atom)
                else:
                    still.append((cond, atom))
            pending_effects = still
            for atom in new_atoms:
                add_fact(atom)
            changed = bool(new_atoms)
        return self._finish(accepted, reachable)

    def _ground_effects(self, sch: LiftedSchema, binding) -> list[tuple[Formula, Atom, bool]]:
        out = []
        for vs, cond, pred, specs, value in sch.effects:
            names = [v for v, _ in vs]
            domains = [self.objects_of.get(t, []) for _, t in vs]
            for combo in itertools.product(*domains):
                venv = dict(zip(names, combo))
                g = self.ground(cond, binding, venv)
                if g is False:
                    continue
                atom = (pred, tuple(self._resolve(s, binding, venv) for s in specs))
                out.append((g, atom, value))
        return out

    def _finish(self, accepted: dict, reachable: set[Atom]) -> GroundTask:
        # Atoms that no accepted action can change keep their initial value.
        changing = {atom for _, effects in accepted.values() for _, atom, _ in effects
                    if atom in reachable}
        constants = {a: (a in self.init_dynamic) for a in reachable - changing}
        atoms = sorted(changing)
        idx = {a: i for i, a in enumerate(atoms)}

        def index_formula(f: Formula) -> Formula:
            if f is True or f is False:
                return f
            if f[0] == "lit":
                atom, value = f[1], f[2]
                if atom in idx:
                    return ("lit", idx[atom], value)
                known = constants.get(atom, False)  # unreachable atoms are false forever
                return known == value
            parts = (index_formula(g) for g in f[1])
            return _conj(parts) if f[0] == "and" else _disj(parts)

        actions: list[GroundAction] = []
        limits.sizes().refuse_ground_actions(len(accepted))
        for n, ((si, binding), (pre, effects)) in enumerate(sorted(
                accepted.items(), key=lambda kv: (self.schemas[kv[0][0]].name, kv[0][1]))):
            if not n & 4095:
                limits.check("grounding")
            p = index_formula(pre)
            if p is False:
                continue
            lits, rest = _split_literals(p)
            add, delete, conditional = set(), set(), {}
            for cond, atom, value in effects:
                if atom not in idx:
                    continue
                c = index_formula(cond)
                if c is False:
                    continue
                if c is True:
                    (add if value else delete).add(idx[atom])
                else:
                    entry = conditional.setdefault(c, (set(), set()))
                    entry[0 if value else 1].add(idx[atom])
            delete -= add           # PDDL: delete effects first, then add effects
            conds = tuple(ConditionalEffect(c, tuple(sorted(a)), tuple(sorted(d - a)))
                          for c, (a, d) in sorted(conditional.items(), key=lambda kv: repr(kv[0])))
            actions.append(GroundAction(len(actions), self.schemas[si].name, binding, lits, rest,
                                        tuple(sorted(add)), tuple(sorted(delete)), conds))
        goal_lifted = ("and", tuple(self.lift.cond(g, {}) for g in self.problem.goals))
        goal = self.ground(goal_lifted, (), {})
        if goal is not False and not self.relaxed(goal, reachable):
            goal = False
        goal = index_formula(goal)
        init = frozenset(idx[a] for a in self.init_dynamic if a in idx)
        objects = [(o.name, o.type.name) for o in sorted(self.problem.all_objects, key=lambda o: o.name)]
        lifted = LiftedModel(self.schemas, frozenset(self.static_true), frozenset(self.dynamic),
                             objects, dict(self.parents))
        return GroundTask(atoms, init, goal, actions, self.problem, constants, lifted=lifted)


def _split_literals(f: Formula) -> tuple[tuple[tuple[int, bool], ...], Formula]:
    """Separate a formula's top-level literals from the rest (both conjunctive parts)."""
    if f is True:
        return (), True
    parts = f[1] if f[0] == "and" else (f,)
    lits = tuple(sorted((p[1], p[2]) for p in parts if p[0] == "lit"))
    rest = _conj(p for p in parts if p[0] != "lit")
    return lits, rest


def ground(problem, source: str | None = None) -> GroundTask:
    """Ground a unified-planning problem with reachability pruning."""
    try:
        return Grounder(problem, source).run()
    except (InputError, UnsupportedFeature):
        raise
    except KeyError as exc:
        raise InputError(f"undefined name {exc}", source=source) from None
