"""The SMT task planner on classical domains: valid, shortest, and learned constraints honoured."""

from __future__ import annotations

import pytest

from conftest import CLASSICAL, DATA, classical_problems, reachable_states
from oracle import bfs_plan_length
from tampkit.pddl.problem import load_problem, validate_plan
import sys
from functools import partial

from tampkit.planning.factored_encoding import applicable
from tampkit.planning.smt import SmtPlanner

PROBLEMS = classical_problems()
_SmtPlanner = SmtPlanner


def _planner(encoding, task, **kw):
    # the factored encoding where it applies, so that both encodings meet every test
    enc = encoding if encoding == "ground" or applicable(task) is None else "ground"
    return _SmtPlanner(task, encoding=kw.pop("encoding", enc), **kw)


@pytest.fixture(params=["ground", "factored"], autouse=True)
def encoding(request, monkeypatch):
    """Every test in this module runs with each encoding (SmtPlanner below is rebound)."""
    monkeypatch.setattr(sys.modules[__name__], "SmtPlanner", partial(_planner, request.param))
    return request.param


def _task(domain, problem):
    return load_problem(domain, problem).ground()


@pytest.mark.parametrize("name,domain,problem", PROBLEMS, ids=[f"{n}-{p.stem}" for n, _, p in PROBLEMS])
def test_plans_are_valid_and_shortest(name, domain, problem):
    task = _task(domain, problem)
    plan = SmtPlanner(task, max_horizon=40).plan()
    assert plan is not None, f"no plan for {problem}"
    ok, why, _ = validate_plan(task, plan)
    assert ok, why
    assert len(plan) == bfs_plan_length(domain, problem)


def test_every_domain_has_problems():
    names = {n for n, _, _ in PROBLEMS}
    assert {"blocksworld", "gripper", "hanoi", "logistics", "negation"} <= names


def _simulate(task, plan):
    state = task.init
    states = [state]
    for a in plan:
        assert task.applicable(a, state)
        state = task.apply(a, state)
        states.append(state)
    assert task.holds(task.goal, state)
    return states


def test_blocking_a_plan_gives_another_valid_plan():
    dom = CLASSICAL / "gripper" / "domain.pddl"
    task = _task(dom, CLASSICAL / "gripper" / "p02.pddl")
    planner = SmtPlanner(task)
    first = planner.next_plan()
    planner.block_plan(first)
    second = planner.next_plan()
    assert second is not None and [a.index for a in second] != [a.index for a in first]
    assert len(second) >= len(first)
    assert validate_plan(task, second)[0]
    # a blocked plan is blocked as a prefix: no later plan starts with it
    planner.block_plan(second)
    for _ in range(5):
        p = planner.next_plan()
        assert p is not None
        for blocked in (first, second):
            assert [a.index for a in p[: len(blocked)]] != [a.index for a in blocked]
        planner.block_plan(p)


def test_premise_constraint_holds_at_later_horizons():
    """Forbid an action wherever a premise holds; the constraint binds steps added later too."""
    dom = CLASSICAL / "gripper" / "domain.pddl"
    task = _task(dom, CLASSICAL / "gripper" / "p02.pddl")
    base = SmtPlanner(task).plan()
    target = base[0]
    premise = list(target.pre)              # holds wherever the action is applicable
    for encoded_first in (0, 2):
        planner = SmtPlanner(task)
        if encoded_first:
            assert planner.solve_at(encoded_first) is None   # steps 0..1 exist before the forbid
        planner.forbid(target, premise)
        plan = planner.next_plan()
        assert plan is not None and len(plan) == len(base)   # the other gripper does as well
        assert validate_plan(task, plan)[0]
        assert all(a.index != target.index for a in plan)
        # and it keeps holding when deeper horizons are forced by blocking plans
        for _ in range(3):
            planner.block_plan(plan)
            plan = planner.next_plan()
            assert plan is not None
            states = _simulate(task, plan)
            for t, a in enumerate(plan):
                if a.index == target.index:
                    assert not all((i in states[t]) == v for i, v in premise), f"step {t}"


def test_premise_forbid_can_force_a_longer_plan():
    dom = CLASSICAL / "hanoi" / "domain.pddl"
    task = _task(dom, CLASSICAL / "hanoi" / "p01.pddl")
    planner = SmtPlanner(task)
    opt = planner.next_plan()
    # forbid the optimal first move in the initial state only (full state premise)
    premise = [(i, i in task.init) for i in range(len(task.atoms))]
    planner.forbid(opt[0], premise)
    longer = planner.next_plan()
    assert longer is not None and len(longer) > len(opt)
    assert longer[0].index != opt[0].index
    assert validate_plan(task, longer)[0]


def test_clear_at_last_horizon_restores_completeness():
    dom = CLASSICAL / "hanoi" / "domain.pddl"
    task = _task(dom, CLASSICAL / "hanoi" / "p01.pddl")
    opt = SmtPlanner(task).plan()
    # forbid every action everywhere: no plan can exist unless the constraints are cleared
    for keep_learned in (False, True):
        planner = SmtPlanner(task, max_horizon=len(opt), clear_at_last_horizon=not keep_learned)
        for a in task.actions:
            planner.forbid(a, [])
        plan = planner.next_plan()
        if keep_learned:
            assert plan is None
        else:
            assert plan is not None and len(plan) == len(opt)
            assert planner.stats.cleared == len(task.actions)


def test_same_seed_same_plan():
    dom = CLASSICAL / "logistics" / "domain.pddl"
    prob = CLASSICAL / "logistics" / "p03.pddl"
    plans = [[str(a) for a in SmtPlanner(_task(dom, prob), seed=7).plan()] for _ in range(2)]
    assert plans[0] == plans[1]


def test_horizon_deepens_in_one_solver():
    dom = CLASSICAL / "gripper" / "domain.pddl"
    task = _task(dom, CLASSICAL / "gripper" / "p03.pddl")
    planner = SmtPlanner(task)
    solver = planner.solver
    plan = planner.plan()
    assert planner.solver is solver
    assert planner.stats.solver_calls == len(plan) + 1   # horizons 0..n, one call each


def test_h2_mutexes_are_true_invariants():
    """Every mutex pair is never true together in any reachable state (explicit enumeration)."""
    from tampkit.planning.mutex import h2_mutexes, mutex_groups

    for name in ("gripper", "blocksworld", "negation", "logistics"):
        dom = CLASSICAL / name / "domain.pddl"
        task = _task(dom, CLASSICAL / name / "p03.pddl")
        mutex = h2_mutexes(task)
        assert mutex is not None and mutex.any()
        for s in reachable_states(task, 20000):
            l = sorted(s)
            for i in l:
                assert not mutex[i, l].any(), f"{name}: {task.atom_str(i)} marked mutex in a reachable state"
        groups, pairs = mutex_groups(mutex)
        for g in groups:
            assert all(mutex[i, j] for i in g for j in g if i != j)


def test_invariants_keep_plans_shortest():
    dom = CLASSICAL / "hanoi" / "domain.pddl"
    task = _task(dom, CLASSICAL / "hanoi" / "p04.pddl")
    with_inv = SmtPlanner(task, invariants=True).plan()
    without = SmtPlanner(task, invariants=False).plan()
    assert len(with_inv) == len(without) == bfs_plan_length(dom, CLASSICAL / "hanoi" / "p04.pddl")


def test_deadline_stops_a_hard_solver_call():
    import time

    dom = CLASSICAL / "gripper" / "domain.pddl"
    task = _task(dom, CLASSICAL / "gripper" / "p05.pddl")
    planner = SmtPlanner(task, invariants=False)
    t0 = time.perf_counter()
    assert planner.next_plan(deadline=t0 + 0.01) is None
    assert planner.timed_out and time.perf_counter() - t0 < 2.0


def test_an_add_wins_over_a_delete_even_under_a_condition():
    """(and (not (p)) (when (q) (p))) keeps p when q holds, as PDDL and the validator say."""
    task = _task(DATA / "cond_domain.pddl", DATA / "cond_problem.pddl")
    plan = SmtPlanner(task).plan()
    assert plan is not None and len(plan) == 1
    assert validate_plan(task, plan)[0]


def test_shorter_plans_after_clearing_need_no_filler_actions():
    """After the clear at the last horizon, a 1-step plan is found although 4 steps are encoded
    and nothing is applicable after it (a dead end)."""
    task = _task(DATA / "dead_domain.pddl", DATA / "dead_problem.pddl")
    planner = SmtPlanner(task, max_horizon=4)
    planner.forbid(task.actions[0], [])
    plan = planner.next_plan()
    assert plan is not None and len(plan) == 1
    assert planner.stats.cleared == 1
    # and a horizon below the encoded depth can be asked for directly
    assert planner.solve_at(1) is not None


def test_timeout_does_not_stick():
    dom = CLASSICAL / "gripper" / "domain.pddl"
    task = _task(dom, CLASSICAL / "gripper" / "p02.pddl")
    planner = SmtPlanner(task)
    import time

    assert planner.next_plan(deadline=time.perf_counter() + 0.0001) is None and planner.timed_out
    assert planner.next_plan() is not None and not planner.timed_out
