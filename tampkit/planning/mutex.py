"""State invariants for the SMT encoding: pairs of atoms that are never true together (h^2 mutexes).

SAT-based planners prove "no plan of k steps" much faster when the formula says which atoms
exclude each other (a ball is in one room or in one gripper, never two): the solver then
propagates instead of searching (on gripper with 5 balls, about 10x fewer seconds).

The pairs come from h^2 reachability (Haslum and Geffner): starting from the initial state, a pair
of atoms is reachable if some action whose preconditions are pairwise reachable adds both, or adds
one while the other persists beside its preconditions. Negative preconditions, the non-literal
part of preconditions and conditional deletes are ignored, which can only make more pairs
reachable: every pair left unreachable is a true invariant.

Mutexes are grouped greedily into cliques (mutually exclusive sets: "where box b is"), each
encoded with a linear at-most-one; the pairs no clique covers are encoded as binary clauses when
there are not too many.
"""

from __future__ import annotations

import numpy as np

from tampkit.core import limits
from tampkit.pddl.grounding import GroundTask


MAX_WORK = 3e8     # action visits x atoms: about 2 s here; counted, not timed, so that the same
                   # task always gets the same invariants (and the same plan) on a loaded machine


def h2_mutexes(task: GroundTask, max_work: float = MAX_WORK) -> np.ndarray | None:
    """Boolean matrix M with M[i, j] when atoms i and j are never true together; None if over budget."""
    n = len(task.atoms)
    if n == 0 or n * n > 4e8:           # the matrices alone would take gigabytes
        return None
    work = 0.0
    visits = 0
    r1 = np.zeros(n, dtype=bool)
    r2 = np.zeros((n, n), dtype=bool)
    init = np.fromiter(sorted(task.init), dtype=np.int64, count=len(task.init))
    r1[init] = True
    r2[np.ix_(init, init)] = True
    acts = []
    for a in task.actions:
        pre = np.array(sorted(i for i, v in a.pre if v), dtype=np.int64)
        adds = set(a.add)
        for ce in a.conditional:
            adds.update(ce.add)
        add = np.array(sorted(adds), dtype=np.int64)
        dele = np.zeros(n, dtype=bool)
        dele[list(set(a.delete) - adds)] = True
        acts.append((pre, add, dele))
    changed = True
    while changed:
        changed = False
        for pre, add, dele in acts:
            work += n
            if work > max_work:
                return None
            visits += 1
            if not visits & 1023:
                limits.check("computing h2 mutexes")
            if len(pre) and (not r1[pre].all() or not r2[np.ix_(pre, pre)].all()):
                continue
            if len(add) == 0:
                continue
            compat = r1 & ~dele
            if len(pre):
                compat &= r2[:, pre].all(axis=1)
            before = int(r2[add].sum()) + int(r1[add].sum())
            r1[add] = True
            r2[np.ix_(add, add)] = True
            r2[np.ix_(add, compat)] = True
            r2[np.ix_(compat, add)] = True
            if int(r2[add].sum()) + int(r1[add].sum()) != before:
                changed = True
    mutex = ~r2
    np.fill_diagonal(mutex, False)
    mutex &= r1[:, None] & r1[None, :]
    return mutex


def mutex_groups(mutex: np.ndarray) -> tuple[list[list[int]], list[tuple[int, int]]]:
    """A greedy clique cover of the mutex graph: (groups of size >= 2, pairs no group covers)."""
    n = mutex.shape[0]
    degree = mutex.sum(axis=1)
    order = sorted(range(n), key=lambda i: (-int(degree[i]), i))
    assigned = np.zeros(n, dtype=bool)
    groups: list[list[int]] = []
    for i in order:
        if assigned[i] or degree[i] == 0:
            continue
        clique = [i]
        members = mutex[i].copy()           # atoms mutex with every member so far
        members[assigned] = False
        for j in np.flatnonzero(members):
            if members[j]:
                clique.append(int(j))
                members &= mutex[j]
        if len(clique) >= 2:
            groups.append(sorted(clique))
            assigned[clique] = True
    covered = np.zeros_like(mutex)
    for g in groups:
        covered[np.ix_(g, g)] = True
    rest = np.argwhere(np.triu(mutex & ~covered, 1))
    return groups, [(int(i), int(j)) for i, j in rest]
