"""The planner's pysmt environment: the same types, errors and z3 terms as pysmt's own walks."""

import random

import pytest
import z3
from pysmt.environment import Environment
from pysmt.exceptions import PysmtTypeError
from pysmt.solvers.z3 import Z3Converter
from pysmt.typing import BOOL, BVType

from tampkit.planning.environment import PlannerEnvironment, z3_converter


def _random_formula(env, seed: int, size: int = 300):
    """A random Boolean formula over Bool symbols and bit-vector equalities, shared subterms included."""
    rng = random.Random(seed)
    m = env.formula_manager
    op = m.Symbol("op", BVType(5))
    terms = [m.Symbol(f"x{i}") for i in range(12)] + [m.Equals(op, m.BV(k, 5)) for k in range(6)]
    for _ in range(size):
        kind = rng.choice("and or not implies iff".split())
        if kind == "not":
            terms.append(m.Not(rng.choice(terms)))
        elif kind in ("implies", "iff"):
            a, b = rng.sample(terms, 2)
            terms.append(m.Implies(a, b) if kind == "implies" else m.Iff(a, b))
        else:
            parts = rng.sample(terms, rng.randint(2, 5))
            terms.append(m.And(parts) if kind == "and" else m.Or(parts))
    return m.And(terms[-20:])


@pytest.mark.parametrize("seed", range(5))
def test_same_types_and_same_z3_terms_as_pysmt(seed):
    ours, theirs = PlannerEnvironment(), Environment()
    f_ours, f_theirs = _random_formula(ours, seed), _random_formula(theirs, seed)
    assert ours.stc.get_type(f_ours) is BOOL and theirs.stc.get_type(f_theirs) is BOOL
    assert ours.stc.get_type(ours.formula_manager.Symbol("op", BVType(5))) == BVType(5)
    a = z3_converter(ours, z3.Context()).convert(f_ours)
    b = Z3Converter(theirs, z3_ctx=z3.Context()).convert(f_theirs)
    assert a.sexpr() == b.sexpr()
    # the same terms made in the same order: z3's ids, and so its search, are the same
    assert _ids(a) == _ids(b)


def _ids(term) -> list[tuple[str, int]]:
    """Every distinct subterm's z3 id, in a fixed traversal order."""
    out, seen, stack = [], set(), [term]
    while stack:
        t = stack.pop()
        if t.get_id() in seen:
            continue
        seen.add(t.get_id())
        out.append((t.decl().name(), t.get_id()))
        stack.extend(t.children())
    return out


def test_an_ill_typed_connective_is_refused_with_pysmts_error():
    env = PlannerEnvironment()
    m = env.formula_manager
    x, v = m.Symbol("x"), m.Symbol("v", BVType(3))
    with pytest.raises(PysmtTypeError):
        m.And(x, v)
    with pytest.raises(PysmtTypeError):
        m.Not(v)
    assert env.stc.get_type(m.And(x, m.Not(x))) is BOOL
