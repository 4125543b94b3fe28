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


def _clauses(env, seed: int, n: int = 60):
    """Random clauses as the planner makes them: a guard's negation, an action's negation, premise literals."""
    rng = random.Random(seed)
    m = env.formula_manager
    ops = [m.Symbol(f"op{t}", BVType(4)) for t in range(3)]
    atoms = [m.Symbol(f"a{i}") for i in range(10)]
    guard = m.Symbol("guard")
    out = []
    for _ in range(n):
        t = rng.randrange(3)
        lits = [m.Not(guard), m.Not(m.And(m.Equals(ops[t], m.BV(rng.randrange(16), 4)), atoms[rng.randrange(10)]))]
        lits += [m.Not(a) if rng.random() < 0.5 else a for a in rng.sample(atoms, rng.randint(0, 4))]
        out.append(lits)
    return out


@pytest.mark.parametrize("seed", range(3))
def test_a_clause_asserted_in_z3_is_the_term_pysmt_would_assert(seed):
    # assert_disjunction skips the pysmt node of a learned clause: z3 must see the same terms, made in
    # the same order (its ids decide its search), and answer the same
    from pysmt.logics import QF_BV

    from tampkit.planning.environment import assert_disjunction, z3_solver

    solvers = []
    for fast in (False, True):
        env = PlannerEnvironment()
        s = z3_solver(env, QF_BV, random_seed=0, generate_models=True)
        s.z3 = z3.SolverFor("QF_BV", ctx=z3.Context())
        s.converter = z3_converter(env, s.z3.ctx)
        for lits in _clauses(env, seed):
            if fast:
                assert_disjunction(s, lits)
            else:
                s.add_assertion(env.formula_manager.Or(lits))
        solvers.append(s)
    slow, fast = (list(s.z3.assertions()) for s in solvers)
    assert [a.sexpr() for a in slow] == [a.sexpr() for a in fast]
    assert [_ids(a) for a in slow] == [_ids(a) for a in fast]
    assert solvers[0].z3.check() == solvers[1].z3.check()


def test_the_planners_solver_types_assertions_in_its_own_environment():
    # pysmt's solver asks the global environment for an assertion's type, which walks it again and
    # keeps it for the life of the process; the planner's solver reads its own memo
    from pysmt.environment import get_env
    from pysmt.logics import QF_BV

    from tampkit.planning.environment import z3_solver

    env = PlannerEnvironment()
    s = z3_solver(env, QF_BV, random_seed=0, generate_models=True)
    m = env.formula_manager
    f = m.Or(m.Symbol("p"), m.Equals(m.Symbol("w", BVType(3)), m.BV(2, 3)))
    s.add_assertion(f)
    assert f not in get_env().stc.memoization
    assert s.solve()
    with pytest.raises(PysmtTypeError):
        s.add_assertion(m.Symbol("w", BVType(3)))
