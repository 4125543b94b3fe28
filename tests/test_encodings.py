"""The factored encoding, its invariants, bounded-length search and the classical-planner strategy."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from conftest import CLASSICAL, as_from_a_terminal, reachable_states
from tampkit import config
from tampkit.pddl.problem import load_problem, validate_plan
from tampkit.planning.classical import Constraint, classical_plan
from tampkit.planning.factored_encoding import FactoredEncoding
from tampkit.planning.smt import SmtPlanner
from tampkit.plugins.manager import registry
from tampkit import from_config as _solve

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"
sys.path.insert(0, str(BENCH))

from gen_gripper import generate as gripper, optimal_length  # noqa: E402
from gen_pickplace_grid import generate as grid  # noqa: E402


def _task(domain, problem):
    return load_problem(domain, problem).ground()


def _groups(task):
    from pysmt.environment import Environment

    enc = FactoredEncoding(task, Environment())
    return enc, sorted(tuple(sorted(p.pred for p in inv.parts)) for inv in enc.invariants)


def test_invariants_found_on_gripper_and_blocksworld():
    _, g = _groups(_task(CLASSICAL / "gripper" / "domain.pddl", CLASSICAL / "gripper" / "p03.pddl"))
    assert ("ball-at", "carries") in g and ("robot-at",) in g
    _, b = _groups(_task(CLASSICAL / "blocksworld" / "domain.pddl", CLASSICAL / "blocksworld" / "p03.pddl"))
    assert any({"on", "holding"} <= set(x) for x in b)


def test_an_unbalanced_add_is_no_invariant(tmp_path):
    # `drop-copy` adds (at ?b ?l) without taking the box from anywhere: two locations at once
    (tmp_path / "d.pddl").write_text("""(define (domain dup) (:requirements :strips :typing)
      (:types box loc) (:predicates (at ?b - box ?l - loc) (holding ?b - box))
      (:action pick :parameters (?b - box ?l - loc) :precondition (at ?b ?l)
        :effect (and (holding ?b) (not (at ?b ?l))))
      (:action drop :parameters (?b - box ?l - loc) :precondition (holding ?b)
        :effect (and (at ?b ?l) (not (holding ?b))))
      (:action drop-copy :parameters (?b - box ?l - loc) :precondition (holding ?b)
        :effect (at ?b ?l)))""")
    (tmp_path / "p.pddl").write_text("""(define (problem p) (:domain dup) (:objects b - box l1 l2 l3 - loc)
      (:init (at b l1)) (:goal (and (at b l2) (at b l3))))""")
    task = _task(tmp_path / "d.pddl", tmp_path / "p.pddl")
    _, groups = _groups(task)
    assert not any("at" in g for g in groups)
    for enc in ("factored", "ground"):
        plan = SmtPlanner(task, encoding=enc).plan()
        assert plan is not None and len(plan) == 3 and validate_plan(task, plan)[0]


def _grid_task(tmp_path, side1, side2, goal="strips"):
    d, p = grid(tmp_path / f"g{side1}_{goal}", side1=side1, side2=side2, boxes=3, goal=goal)
    return _task(d, p)


def _dag_size(formulas) -> int:
    seen, stack = set(), list(formulas)
    while stack:
        f = stack.pop()
        if f in seen:
            continue
        seen.add(f)
        stack.extend(f.args())
    return len(seen)


def test_a_factored_step_does_not_grow_with_the_grid(tmp_path):
    from pysmt.environment import Environment

    sizes = []
    for s1, s2 in ((3, 3), (11, 15)):          # 18 and 346 locations
        enc = FactoredEncoding(_grid_task(tmp_path, s1, s2), Environment(), invariants=False)
        sizes.append(_dag_size(enc.step(0)))
    assert sizes[1] < 1.5 * sizes[0], sizes      # 19x the locations


@pytest.mark.parametrize("goal", ["strips", "exists"])
def test_factored_and_ground_agree_on_grids(tmp_path, goal):
    task = _grid_task(tmp_path, 5, 7, goal)
    plans = {enc: SmtPlanner(task, encoding=enc, optimality="prove").plan() for enc in ("factored", "ground")}
    assert len(plans["factored"]) == len(plans["ground"]) == 6
    assert all(validate_plan(task, p)[0] for p in plans.values())


def test_learned_constraints_and_clearing_under_the_factored_encoding(tmp_path):
    task = _grid_task(tmp_path, 5, 7)
    planner = SmtPlanner(task, encoding="factored", max_horizon=6)
    first = planner.next_plan()
    # forbid the first pick everywhere: that box can never move, so no plan until the clear
    planner.forbid(first[0], ())
    again = planner.next_plan()
    assert planner.stats.cleared == 1 and again is not None and len(again) == 6
    planner2 = SmtPlanner(task, encoding="factored", max_horizon=8, clear_at_last_horizon=False)
    p = planner2.next_plan()
    planner2.forbid(p[1], [(i, True) for i in task.init])   # this place, from this state only
    q = planner2.next_plan()
    assert q is not None and validate_plan(task, q)[0]
    state = task.init
    for a in q:
        assert not (a.index == p[1].index and state == task.init)
        state = task.apply(a, state)


def test_bounded_search_returns_a_long_plan_and_says_it_is_not_proven(tmp_path):
    d, p = gripper(tmp_path / "g8", 8)
    task = _task(d, p)
    runs = []
    for _ in range(2):
        planner = SmtPlanner(task, proof_budget=2_000_000, tighten_budget=1_000_000)
        plan = planner.plan()
        assert plan is not None and validate_plan(task, plan)[0]
        assert len(plan) <= 1.25 * optimal_length(8)
        assert planner.mode == "bounded" and planner.stats.upper_bound is not None
        assert planner.proven_shortest is False
        runs.append([str(a) for a in plan])
    assert runs[0] == runs[1]        # budgets are counted, not timed


def test_prove_mode_says_proven_and_bounded_mode_tightens():
    task = _task(CLASSICAL / "gripper" / "domain.pddl", CLASSICAL / "gripper" / "p03.pddl")
    planner = SmtPlanner(task, optimality="prove")
    plan = planner.plan()
    assert planner.proven_shortest and len(plan) == 9
    bounded = SmtPlanner(task, optimality="bounded", tighten_budget=50_000_000)
    plan = bounded.plan()
    assert len(plan) == 9 and bounded.proven_shortest      # tightened until "no shorter" was proved


def test_classical_planner_honours_compiled_constraints():
    task = _task(CLASSICAL / "gripper" / "domain.pddl", CLASSICAL / "gripper" / "p02.pddl")
    plan = classical_plan(task)
    assert plan is not None and validate_plan(task, plan)[0]
    first = plan[0]
    premise = tuple((i, True) for i in sorted(task.init))
    other = classical_plan(task, [Constraint(first.index, premise)])
    assert other is not None and validate_plan(task, other)[0]
    assert other[0].index != first.index or any(str(x).startswith("(tk-") for x in other)
    # several constraints on one action stay small (a disjunction would be multiplied out)
    many = [Constraint(first.index, ((i, True),)) for i in sorted(task.init)]
    kept = classical_plan(task, many)
    assert kept is not None and validate_plan(task, kept)[0]
    state = task.init          # each one-literal constraint is a literal precondition of the copy
    for a in kept:
        assert a.index != first.index or not any(i in state for i in task.init), kept
        state = task.apply(a, state)
    # and a one-literal premise that holds only later forbids the action there, not before
    later = next(i for i in task.apply(first, task.init) if i not in task.init)
    back = classical_plan(task, [Constraint(first.index, ((later, True),))])
    assert back is not None and validate_plan(task, back)[0]


def test_replan_strategy_solves_unpack_with_a_checked_plan():
    cfg = config.compose(["domain=unpack", "resolution=0.1", "strategy=replan"], registry())
    r = _solve.solve(cfg, registry())
    assert r.solved, r.reason
    assert len(r.steps) == 6 and r.stats.encoding.startswith("classical")
    assert r.stats.validation_time > 0


def test_replan_refuses_plan_generalisation():
    from tampkit.errors import InputError

    # refused as the settings are composed (ReplanSettings.__post_init__), naming the key written
    with pytest.raises(InputError, match="^generalisation: a blocked plan prefix"):
        config.compose(["domain=unpack", "resolution=0.1", "strategy=replan", "generalisation=plan"], registry())
    from tampkit.strategies.replan import Replan

    with pytest.raises(InputError, match="^strategy.generalisation: a blocked plan prefix"):
        Replan({"generalisation": "plan"}, 0)        # from Python, with a mapping


@pytest.mark.parametrize("recheck", [True, False])
def test_screen_rejections_are_rechecked_before_a_longer_plan(recheck):
    task = _task(CLASSICAL / "gripper" / "domain.pddl", CLASSICAL / "gripper" / "p01.pddl")
    planner = SmtPlanner(task, recheck_screened=recheck, max_horizon=8)
    first = planner.next_plan()
    for a in task.actions:               # a "screen" rejects every first step
        if task.applicable(a, task.init):
            planner.forbid(a, (), soft=True)
    again = planner.next_plan()
    assert again is not None and len(again) == len(first) and planner.stats.lifts == 1
    assert planner.proven_shortest
    # with the recheck, the horizon is re-solved at once; without it, every horizon up to 8 first
    assert planner.stats.solver_calls == (len(first) + 3 if recheck else len(first) + 1 + 8 - len(first) + 2)


def _sigint_inside_z3(tmp_path, setup: str = "", ready: str = "", interrupted: str = ""):
    """A child that proves gripper's long horizons (14 balls) with the SMT planner, started as from a
    shell, and a SIGINT 2 s into the proofs: (its first line, the rest of its output, its exit
    status, seconds from the signal to its end). setup runs before the first line; ready and
    interrupted are expressions it prints after "ready" and after "interrupted"."""
    import signal
    import subprocess
    import time

    d, p = gripper(tmp_path / "g14", 14)
    code = ("from tampkit import interrupts\n"
            "from tampkit.pddl.problem import load_problem\n"
            "from tampkit.planning.smt import SmtPlanner\n"
            f"task = load_problem({str(d)!r}, {str(p)!r}).ground()\n"
            + setup +
            f"print('ready'{', ' + ready if ready else ''}, flush=True)\n"
            "try:\n"
            "    SmtPlanner(task, optimality='prove').plan(); print('returned')\n"
            "except KeyboardInterrupt:\n"
            f"    print('interrupted'{', ' + interrupted if interrupted else ''})\n")
    # as from a shell: a SIGINT this worker ignores (a suite run in the background) would be
    # inherited, and an ignored SIGINT is not an interrupt (interrupts.z3_takes_sigint)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                            preexec_fn=as_from_a_terminal)
    try:
        first = proc.stdout.readline()
        time.sleep(2.0)                  # well inside the proofs of gripper's long horizons
        t0 = time.time()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
        return first, out, proc.returncode, time.time() - t0
    finally:
        if proc.returncode is None:      # a child that did not stop must not load the suite's cores
            proc.kill()
            proc.wait()


def test_ctrl_c_inside_z3_is_an_interrupt_not_a_time_limit(tmp_path):
    first, out, _, _ = _sigint_inside_z3(tmp_path)
    assert first.strip() == "ready"
    assert out.strip() == "interrupted"


@pytest.mark.parametrize("how", ["default disposition", "the CLI's watcher"])
def test_a_sigint_inside_z3_is_not_left_to_z3_where_something_else_ends_the_call(tmp_path, how):
    """z3 spends a SIGINT it catches after the check last looks at its limits (the check answers as
    usual): where the kernel ends the process (a sweep's forked run, SIGINT at its default) or the
    CLI's watcher cancels the check, z3 is told not to take SIGINT at all."""
    import signal

    setup = ("import signal; signal.signal(signal.SIGINT, signal.SIG_DFL)\n" if how == "default disposition"
             else "interrupts.install()\n")
    first, out, rc, took = _sigint_inside_z3(tmp_path, setup, "interrupts.z3_takes_sigint()",
                                             "interrupts.terminated()")
    assert first.split() == ["ready", "False"]
    assert took < 10
    if how == "default disposition":    # ended by the signal, not by z3's answer "interrupted"
        assert rc == -signal.SIGINT and out == ""
    else:                               # the watcher saw it and cancelled the check
        assert out.split() == ["interrupted", "True"]


def test_z3_takes_sigint_only_where_a_python_handler_has_no_watcher():
    import signal
    import threading

    from tampkit import interrupts

    before = signal.getsignal(signal.SIGINT)
    try:
        signal.signal(signal.SIGINT, signal.default_int_handler)     # Python's own, no watcher of ours
        assert interrupts.z3_takes_sigint()
        signal.signal(signal.SIGINT, lambda *a: None)       # a library caller's own handler
        assert interrupts.z3_takes_sigint()
        for disposition in (signal.SIG_IGN, signal.SIG_DFL):
            signal.signal(signal.SIGINT, disposition)
            assert not interrupts.z3_takes_sigint()
        interrupts.install()
        signal.signal(signal.SIGINT, interrupts._raise_interrupt)
        assert interrupts._INSTALLED and not interrupts.z3_takes_sigint()
        seen = []                    # from another thread than the main one, the watcher serves no call
        t = threading.Thread(target=lambda: seen.append(interrupts.z3_takes_sigint()))
        t.start()
        t.join()
        assert seen == [True]
    finally:
        signal.signal(signal.SIGINT, before)


@pytest.mark.parametrize("problem", ["p03.pddl", "p04.pddl"])
def test_ground_premise_simplification_means_the_same_in_every_reachable_state(problem):
    # a full-state premise (generalisation=state) loses the false atoms a true one rules out
    # through a mutex group; over every reachable state it must hold exactly where the full one does
    from pysmt.environment import Environment

    from tampkit.planning.ground_encoding import GroundEncoding

    task = _task(CLASSICAL / "blocksworld" / "domain.pddl", CLASSICAL / "blocksworld" / problem)
    enc = GroundEncoding(task, Environment())
    assert enc.stats["invariant_groups"] > 0
    states = sorted(reachable_states(task, 3000), key=sorted)
    shrunk = 0
    for premise_state in states[::max(1, len(states) // 40)]:
        full = tuple((i, i in premise_state) for i in range(len(task.atoms)))
        short = enc.simplify_premise(full)
        assert set(short) <= set(full)
        assert all((i, True) in short for i in premise_state)       # true atoms always stay
        shrunk += len(full) - len(short)
        for s in states:
            holds_full = all((i in s) == v for i, v in full)
            holds_short = all((i in s) == v for i, v in short)
            assert holds_full == holds_short
    assert shrunk > 0


def test_quantified_goals_reach_fast_downward_one_conjunct_at_a_time():
    # Pack's goal is six "(exists (?l) ...)": given to Fast Downward as they are, its translator
    # grounds one rule over six location variables; compiled, each is a one-parameter witness
    from tampkit import api
    from tampkit.planning.classical import compile_goal

    task = api.load_problem("pack", resolution=0.06, seed=0).task
    copies: dict = {}
    up = compile_goal(task.problem.clone(), copies)
    witnesses = [a for a in up.actions if a.name.startswith("tk-goal-")]
    assert len(witnesses) == 6 and all(len(a.parameters) == 1 for a in witnesses)
    assert set(copies) == {a.name for a in witnesses} | {"tk-end"} and not any(copies.values())
    assert all(g.is_fluent_exp() for g in up.goals)
    plan = classical_plan(task)
    assert plan and not any(a.name.startswith("tk-") for a in plan)
    state = task.init
    for a in plan:
        assert task.applicable(a, state)
        state = task.apply(a, state)
    assert task.holds(task.goal, state)
    # a goal of literals only is left as it is
    literal_task = _task(CLASSICAL / "blocksworld" / "domain.pddl", CLASSICAL / "blocksworld" / "p01.pddl")
    assert compile_goal(literal_task.problem, {}) is literal_task.problem


def test_auto_takes_the_factored_encoding_from_a_hundred_ground_actions(tmp_path):
    from tampkit.planning.smt import AUTO_FACTORED_ACTIONS

    small = _task(CLASSICAL / "logistics" / "domain.pddl", CLASSICAL / "logistics" / "p05.pddl")
    assert len(small.actions) < AUTO_FACTORED_ACTIONS
    assert SmtPlanner(small).enc.name == "ground"
    big = _task(*grid(tmp_path, side1=3, side2=3, boxes=3))    # 108 ground actions
    assert len(big.actions) >= AUTO_FACTORED_ACTIONS
    assert SmtPlanner(big).enc.name == "factored"


def test_asking_for_the_factored_encoding_where_it_cannot_apply_is_bad_input(tmp_path):
    from tampkit.core.errors import UnsupportedFeature

    (tmp_path / "d.pddl").write_text("""(define (domain either) (:requirements :strips :disjunctive-preconditions)
      (:predicates (a) (b) (done))
      (:action finish :parameters () :precondition (or (a) (b)) :effect (done)))""")
    (tmp_path / "p.pddl").write_text("""(define (problem p) (:domain either) (:init (b)) (:goal (done)))""")
    task = _task(tmp_path / "d.pddl", tmp_path / "p.pddl")
    with pytest.raises(UnsupportedFeature, match="strategy.encoding=factored: .*finish"):
        SmtPlanner(task, encoding="factored")
    assert len(SmtPlanner(task).plan()) == 1      # auto falls back to the ground encoding
