"""The pysmt environment a planner builds its formulas in: pysmt's, with quicker walks.

pysmt type-checks every node as it is made and converts formulas to z3 terms through its generic
DAG walker, at several Python calls per node; the encodings make tens of thousands of nodes per
step, so these walks were most of the time spent encoding. Two changes, neither of which changes
a type, an error or a z3 term:

- `ConnectiveTypeChecker` types a Boolean connective (and, or, not, implies, iff) of Boolean
  arguments straight from their memoised types (at creation they are always typed: arguments are
  made first); anything else goes through pysmt's checker.
- `QuickWalk.iter_walk` is the DAG walker's own algorithm (the same stack, the same order, so z3
  makes the same terms in the same order and the same seed gives the same plan) in one loop.
"""

from __future__ import annotations

import pysmt.operators as op
from pysmt.environment import Environment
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
