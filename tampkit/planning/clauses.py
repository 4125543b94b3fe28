"""Formula pieces both SMT encodings build the same way: ground formulas and at-most-one constraints."""

from __future__ import annotations

from typing import Callable

from tampkit.pddl.grounding import Formula


def ground_formula(mgr, f: Formula, lit: Callable[[int, bool], object]):
    """A ground formula over atom indices as a pysmt term; lit(atom, value) gives its literals."""
    if f is True:
        return mgr.TRUE()
    if f is False:
        return mgr.FALSE()
    if f[0] == "lit":
        return lit(f[1], f[2])
    parts = [ground_formula(mgr, g, lit) for g in f[1]]
    return mgr.And(parts) if f[0] == "and" else mgr.Or(parts)


def at_most_one(mgr, xs: list, name: str) -> list:
    """Clauses "at most one of xs": pairwise up to four, else a sequential counter (linear size)."""
    m = mgr
    if len(xs) <= 4:
        return [m.Or(m.Not(a), m.Not(b)) for k, a in enumerate(xs) for b in xs[k + 1:]]
    aux = [m.Symbol(f"{name}_{k}") for k in range(len(xs) - 1)]
    out = [m.Implies(xs[0], aux[0])]
    for k in range(1, len(xs) - 1):
        out.append(m.Implies(xs[k], aux[k]))
        out.append(m.Implies(aux[k - 1], aux[k]))
        out.append(m.Implies(xs[k], m.Not(aux[k - 1])))
    out.append(m.Implies(xs[-1], m.Not(aux[-1])))
    return out
