"""Finite-domain state variables: "at most one of these atoms is true" invariants, proved from the schemas.

A factored encoding stores "where is box b" as one bit-vector instead of one Boolean per location.
That is sound only if, in every reachable state, at most one atom of the group is true. The
groups are found the way Fast Downward's translator finds them (Helmert 2009), on the lifted
schemas, so their cost does not grow with the number of objects:

- a candidate is a set of parts (predicate, key positions); two atoms belong to the same group
  when they match a part and agree on the key (``at(?b, *)`` and ``holding(?b, *)`` keyed by ?b:
  "box b stands somewhere or is held");
- it is an invariant if the initial state has at most one true atom per key and every action is
  balanced: each atom it adds to a group is paid for by an atom of the same group (same key
  terms, syntactically) that its precondition requires and that it deletes, or is already
  required true. Then no action can raise a group's count above one;
- a candidate that fails because an add is unpaid is extended by the deleted precondition atom
  that could pay for it, and tried again (a few parts at most).

Only schemas whose preconditions are conjunctions of literals and whose effects are unconditional
are analysed (the factored encoding takes nothing else).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from tampkit.pddl.grounding import Atom, LiftedSchema

MAX_PARTS = 4
MAX_CANDIDATES = 400


@dataclass(frozen=True)
class Part:
    """Atoms of `pred`, grouped by the arguments at `key` (the other positions are the value)."""

    pred: str
    key: tuple[int, ...]


@dataclass(frozen=True)
class Invariant:
    """Per key, at most one atom matching one of the parts is true."""

    parts: tuple[Part, ...]

    def part_of(self, pred: str) -> int | None:
        """Index of the part for pred, or None."""
        for i, p in enumerate(self.parts):
            if p.pred == pred:
                return i
        return None


def simple_literals(c: tuple) -> list[tuple] | None:
    """A precondition as a flat list of ("atom"|"eq", ..., positive) items, or None if it is not a conjunction of literals."""
    out: list[tuple] = []

    def walk(x, positive=True) -> bool:
        tag = x[0]
        if tag == "and" and positive:
            return all(walk(y) for y in x[1])
        if tag == "not":
            return walk(x[1], not positive)
        if tag == "const":
            out.append(("const", x[1] == positive))
            return True
        if tag == "atom":
            if any(s[0] == "v" for s in x[2]):
                return False
            out.append(("atom", x[1], x[2], positive))
            return True
        if tag == "eq":
            if x[1][0] == "v" or x[2][0] == "v":
                return False
            out.append(("eq", x[1], x[2], positive))
            return True
        return False

    return out if walk(c) else None


def is_simple(schema: LiftedSchema) -> bool:
    """Whether the factored encoding can take this schema (literal preconditions, plain effects)."""
    if simple_literals(schema.pre) is None:
        return False
    return all(vs == () and cond == ("const", True) and all(s[0] != "v" for s in specs)
               for vs, cond, _, specs, _ in schema.effects)


def _key_terms(part: Part, specs: tuple) -> tuple:
    return tuple(specs[k] for k in part.key)


def _check(inv: Invariant, schemas: list[LiftedSchema], init_atoms: list[Atom]) -> tuple[bool, list[Part]]:
    """(holds, parts that could pay for an unpaid add) for one candidate."""
    seen: set[tuple] = set()
    for pred, args in init_atoms:
        i = inv.part_of(pred)
        if i is None:
            continue
        key = tuple(args[k] for k in inv.parts[i].key)
        if key in seen:
            return False, []
        seen.add(key)
    for sch in schemas:
        pre = simple_literals(sch.pre) or []
        required = [(c[1], c[2]) for c in pre if c[0] == "atom" and c[3]]
        deleted = {(pred, specs) for _, _, pred, specs, value in sch.effects if not value}
        added = [(pred, specs) for _, _, pred, specs, value in sch.effects if value]
        used: set[tuple] = set()
        for pred, specs in added:
            i = inv.part_of(pred)
            if i is None:
                continue
            kt = _key_terms(inv.parts[i], specs)
            if (pred, specs) in required:       # already true: the count does not change
                continue
            payer = None
            for q, z in required:
                j = inv.part_of(q)
                if j is None or (q, z) in used or (q, z) not in deleted:
                    continue
                if _key_terms(inv.parts[j], z) == kt:
                    payer = (q, z)
                    break
            if payer is None:
                hints = []
                for q, z in required:
                    if (q, z) not in deleted or inv.part_of(q) is not None:
                        continue
                    pos = [z.index(t) if t in z else None for t in kt]
                    if None not in pos and len(set(pos)) == len(pos):
                        hints.append(Part(q, tuple(pos)))
                return False, hints
            used.add(payer)
        # two unpaid adds can never happen (each needs its own payer), so the count stays <= 1
    return True, []


def find_invariants(schemas: list[LiftedSchema], arity: dict[str, int],
                    init_atoms: list[Atom]) -> list[Invariant]:
    """Proved at-most-one invariants over the dynamic predicates (see module docstring)."""
    queue: list[Invariant] = []
    for pred in sorted(arity):
        n = arity[pred]
        for size in range(n):
            for key in itertools.combinations(range(n), size):
                queue.append(Invariant((Part(pred, key),)))
        if n == 0:
            queue.append(Invariant((Part(pred, ()),)))
    seen = {frozenset(c.parts) for c in queue}
    found: list[Invariant] = []
    i = 0
    while i < len(queue) and i < MAX_CANDIDATES:
        cand = queue[i]
        i += 1
        ok, hints = _check(cand, schemas, init_atoms)
        if ok:
            found.append(cand)
            continue
        if len(cand.parts) >= MAX_PARTS:
            continue
        for h in hints:
            if len(h.key) != len(cand.parts[0].key):
                continue
            ext = Invariant(cand.parts + (h,))
            if frozenset(ext.parts) not in seen:
                seen.add(frozenset(ext.parts))
                queue.append(ext)
    return found


def choose_partition(found: list[Invariant], atoms_of: dict[str, int]) -> list[Invariant]:
    """Invariants with disjoint predicates, those covering the most atoms first (each atom is stored once)."""
    def score(inv: Invariant):
        covered = sum(atoms_of.get(p.pred, 0) for p in inv.parts)
        return (-covered, len(inv.parts), [(p.pred, p.key) for p in inv.parts])

    used: set[str] = set()
    out = []
    for inv in sorted(found, key=score):
        preds = {p.pred for p in inv.parts}
        if preds & used or sum(atoms_of.get(p, 0) for p in preds) < 2:
            continue
        used |= preds
        out.append(inv)
    return out
