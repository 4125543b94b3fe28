"""The pysmt environment a planner builds its formulas in: pysmt's, with quicker walks.

pysmt type-checks every node as it is made and converts formulas to z3 terms through its generic
DAG walker, at several Python calls per node; the encodings make tens of thousands of nodes per
step, so these walks were most of the time spent encoding. Three changes, none of which changes
a type, an error or a z3 term:

- `ConnectiveTypeChecker` types a Boolean connective (and, or, not, implies, iff) of Boolean
  arguments straight from their memoised types (at creation they are always typed: arguments are
  made first); anything else goes through pysmt's checker.
- `QuickWalk.iter_walk` is the DAG walker's own algorithm (the same stack, the same order, so z3
  makes the same terms in the same order and the same seed gives the same plan) in one loop.
- `z3_solver` type-checks what it is asked to assert in the planner's environment, where every
  node was typed as it was made. pysmt's solver asks the node itself (`FNode.get_type`), which
  asks pysmt's global environment: that walks each new assertion again, and keeps its types for
  the life of the process.
- `assert_disjunction` asserts a clause (a learned constraint at one step: tens of thousands in a
  solve) without making it a pysmt node: its literals go through the converter, the disjunction
  is made in z3, with the term and the order of new terms that converting the pysmt node gives.
"""

from __future__ import annotations

import pysmt.operators as op
from pysmt.environment import Environment
from pysmt.exceptions import PysmtTypeError
from pysmt.type_checker import SimpleTypeChecker
from pysmt.typing import BOOL

_CONNECTIVES = frozenset((op.AND, op.OR, op.NOT, op.IMPLIES, op.IFF))


class QuickWalk:
    """A DagWalker mixin: iter_walk without per-node method calls (for walks without keyword arguments)."""

    def iter_walk(self, formula, **kwargs):
        """The walk's result for formula, every new node below it computed and memoised."""
        if kwargs:
            return super().iter_walk(formula, **kwargs)
        memo, functions = self.memoization, self.functions
        stack = [(False, formula)]
        pop, push = stack.pop, stack.append
        while stack:
            expanded, node = pop()
            if expanded:
                if node not in memo:
                    f = functions.get(node.node_type(), self.walk_error)
                    memo[node] = f(node, args=[memo[s] for s in node.args()])
            else:
                push((True, node))
                for s in node.args():
                    if s not in memo:
                        push((False, s))
        return memo[formula]


class ConnectiveTypeChecker(QuickWalk, SimpleTypeChecker):
    """pysmt's type checker; a Boolean connective of Boolean arguments is typed without a walk."""

    def get_type(self, formula):
        """The formula's pysmt type (pysmt's checker for everything but well-typed connectives)."""
        memo = self.memoization
        known = memo.get(formula)
        if known is not None:
            return known
        if formula.node_type() in _CONNECTIVES:
            for a in formula.args():
                if memo.get(a) is not BOOL:
                    break
            else:
                memo[formula] = BOOL
                return BOOL
        return super().get_type(formula)


class PlannerEnvironment(Environment):
    """A pysmt environment whose type checker is ConnectiveTypeChecker."""

    TypeCheckerClass = ConnectiveTypeChecker


_CONVERTER = None


def z3_converter(env: Environment, ctx):
    """pysmt's converter to z3 terms in context ctx, walking with QuickWalk (z3 is imported here, when needed)."""
    global _CONVERTER
    if _CONVERTER is None:
        from pysmt.solvers.z3 import Z3Converter

        class PlannerZ3Converter(QuickWalk, Z3Converter):
            """pysmt's Z3Converter with QuickWalk's walk."""

        _CONVERTER = PlannerZ3Converter
    return _CONVERTER(env, z3_ctx=ctx)


_SOLVER = None


def z3_solver(env: Environment, logic, **options):
    """pysmt's z3 solver for env, checking that an assertion is Boolean with env's type checker."""
    global _SOLVER
    if _SOLVER is None:
        from pysmt.solvers.z3 import Z3Solver

        class PlannerZ3Solver(Z3Solver):
            """pysmt's Z3Solver; an assertion's type is read from its own environment's memo."""

            def _assert_is_boolean(self, formula):
                if self.environment.stc.get_type(formula) is not BOOL:
                    raise PysmtTypeError(f"argument must be a Boolean formula, not {formula!r}")

        _SOLVER = PlannerZ3Solver
    return _SOLVER(environment=env, logic=logic, **options)


def assert_disjunction(solver, lits: list) -> None:
    """Assert Or(lits) (two literals or more, Boolean) on a pysmt z3 solver, as add_assertion(m.Or(lits)) would.

    Each literal is converted with the solver's (memoised) converter, the last first: the order in
    which a walk of the disjunction meets them, so z3 makes the same new terms in the same order.
    pysmt does not record the clause among its assertions; the planner never reads them back.
    """
    import z3

    conv, ctx = solver.converter, solver.z3.ctx.ref()
    terms = [conv.walk(x) for x in reversed(lits)][::-1]
    clause = z3.Z3_mk_or(ctx, len(terms), (z3.Ast * len(terms))(*terms))
    z3.Z3_inc_ref(ctx, clause)
    z3.Z3_solver_assert(ctx, solver.z3.solver, clause)
    z3.Z3_dec_ref(ctx, clause)
