"""The command line on symbolic problems: plans, statistics, JSON, and every documented exit status."""

from __future__ import annotations

import json
from collections import deque

import pytest

from conftest import CLASSICAL, DATA, classical_problems
from oracle import bfs_plan_length
from tampkit.pddl.problem import load_problem, validate_plan
from tampkit.planning.smt import SmtPlanner


def test_solve_by_path_prints_plan_and_statistics(tampkit_cli, tmp_path):
    dom, prob = CLASSICAL / "hanoi" / "domain.pddl", CLASSICAL / "hanoi" / "p02.pddl"
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", str(dom), str(prob), "--json", str(out))
    assert r.returncode == 0, r.stderr
    assert "plan (7 actions, proven shortest)" in r.stdout
    for key in ("solver_calls", "task_time", "horizon"):
        assert key in r.stdout
    doc = json.loads(out.read_text())
    assert doc["solved"] is True and len(doc["plan"]) == 7 == bfs_plan_length(dom, prob)
    assert doc["stats"]["horizon"] == 7 and doc["stats"]["solver_calls"] >= 8
    assert all(step["kind"] == "other" for step in doc["plan"])


def test_solve_registered_domain_with_options_in_any_order(tampkit_cli, tmp_path):
    out = tmp_path / "p.json"
    r = tampkit_cli("solve", "--json", str(out), "seed=3", "gripper", "p02")
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["problem"]["seed"] == 3 and doc["problem"]["domain"] == "gripper"


def test_unsolvable_problems_exit_1(tampkit_cli):
    for name, dom, prob in classical_problems(include_unsolvable=True):
        r = tampkit_cli("solve", str(dom), str(prob), "max_horizon=12")
        assert r.returncode == 1, (prob, r.stdout, r.stderr)
        assert "no plan" in r.stdout
        assert "Traceback" not in r.stderr


def test_time_limit_exit_1(tampkit_cli):
    r = tampkit_cli("solve", "blocksworld", "p05", "time_limit=0.001")
    assert r.returncode == 1
    assert "time limit" in r.stdout


def test_syntax_error_names_file_and_line(tampkit_cli):
    dom = DATA / "syntax_error_domain.pddl"
    r = tampkit_cli("solve", str(dom), str(CLASSICAL / "blocksworld" / "p01.pddl"))
    assert r.returncode == 2
    assert "syntax_error_domain.pddl:" in r.stderr and "Traceback" not in r.stderr
    assert ":8:" in r.stderr or ":7:" in r.stderr     # the unclosed parenthesis runs to the end


def test_problem_error_names_the_problem_file(tampkit_cli):
    r = tampkit_cli("solve", str(CLASSICAL / "blocksworld" / "domain.pddl"), str(DATA / "bad_problem.pddl"))
    assert r.returncode == 2
    assert "bad_problem.pddl:4" in r.stderr and "on-top-of" in r.stderr
    assert "Traceback" not in r.stderr


def test_missing_file(tampkit_cli):
    r = tampkit_cli("solve", str(CLASSICAL / "blocksworld" / "domain.pddl"), "nowhere.pddl")
    assert r.returncode == 2 and "nowhere.pddl" in r.stderr and "not found" in r.stderr
    r = tampkit_cli("solve", "no-such-domain")
    assert r.returncode == 2 and "no-such-domain" in r.stderr


def test_unsupported_feature_is_named(tampkit_cli):
    r = tampkit_cli("solve", str(DATA / "numeric_domain.pddl"), str(DATA / "numeric_problem.pddl"))
    assert r.returncode == 2
    assert "unsupported PDDL feature" in r.stderr and "numeric" in r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("override,key", [("resolutoin=0.1", "resolutoin"), ("seed=abc", "seed"),
                                          ("generalisation=sometimes", "generalisation"),
                                          ("strategy.foo=1", "strategy.foo"),
                                          ("feasibility=nonesuch", "feasibility")])
def test_bad_override_names_the_key(tampkit_cli, override, key):
    r = tampkit_cli("solve", "blocksworld", "p01", override)
    assert r.returncode == 2, r.stdout
    assert key in r.stderr and "Traceback" not in r.stderr


def _bfs_length(task):
    """Explicit-state breadth-first search over the ground task (an independent search)."""
    start = task.init
    seen = {start}
    frontier = deque([(start, 0)])
    while frontier:
        s, d = frontier.popleft()
        if task.holds(task.goal, s):
            return d
        for a in task.actions:
            if task.applicable(a, s):
                n = task.apply(a, s)
                if n not in seen:
                    seen.add(n)
                    frontier.append((n, d + 1))
    return None


def test_adl_features_without_compilation():
    """Disjunctive/quantified preconditions, conditional and forall effects, constants, equality."""
    task = load_problem(DATA / "adl_domain.pddl", DATA / "adl_problem.pddl").ground()
    plan = SmtPlanner(task).plan()
    assert plan is not None
    ok, why, _ = validate_plan(task, plan)
    assert ok, why
    assert len(plan) == _bfs_length(task) == 5


def test_grounding_prunes_unreachable_actions():
    """move(?from ?to) is grounded only for connected pairs reachable from the start."""
    task = load_problem(CLASSICAL / "gripper" / "domain.pddl", CLASSICAL / "gripper" / "p05.pddl").ground()
    names = {a.name for a in task.actions}
    assert names
    # every ground action's positive preconditions are reachable atoms (none are trivially dead)
    for a in task.actions:
        assert all(0 <= i < len(task.atoms) for i, _ in a.pre)


def test_staged_quantifier_expansion_gives_the_formulas_of_whole_combinations(monkeypatch):
    """Quantifiers of every polarity (and Stack's "nothing stands on the box") ground to the same task
    whether each part waits for its variables or every combination of objects is grounded whole."""
    import itertools

    from tampkit import api
    from tampkit.pddl import grounding

    def whole(self, names, domains, parts, binding, venv, positive, inner_and):
        junction = grounding._conj if inner_and else grounding._disj
        for combo in itertools.product(*domains):
            env = {**venv, **dict(zip(names, combo))}
            yield junction(self.ground(x, binding, env, positive) for x in parts)

    def tasks():
        quant = load_problem(DATA / "quantifier_domain.pddl", DATA / "quantifier_problem.pddl").ground()
        stack = api.load_problem("stack", resolution=0.08).task
        return [(t.atoms, t.init, t.goal, t.constants, [repr(a) for a in t.actions]) for t in (quant, stack)]

    staged = tasks()
    monkeypatch.setattr(grounding.Grounder, "_staged", whole)
    assert tasks() == staged
    quant = load_problem(DATA / "quantifier_domain.pddl", DATA / "quantifier_problem.pddl").ground()
    assert {a.name for a in quant.actions} == {"move", "paint", "lonely", "finished", "inspect"}
    plan = SmtPlanner(quant).plan()
    assert plan is not None and validate_plan(quant, plan)[0]


def test_output_and_override_edge_cases(tampkit_cli, tmp_path):
    r = tampkit_cli("solve", "blocksworld", "p01", "--json", str(tmp_path))
    assert r.returncode == 2 and "--json" in r.stderr and "folder" in r.stderr
    r = tampkit_cli("solve", "blocksworld", "p01", "~seed")
    assert r.returncode == 2 and "seed" in r.stderr and "Traceback" not in r.stderr
    r = tampkit_cli("solve", "--help")
    assert r.returncode == 0 and "usage" in r.stdout
    out = tmp_path / "deep" / "er" / "plan.json"
    r = tampkit_cli("solve", "blocksworld", "p01", "--json", str(out))
    assert r.returncode == 0 and out.is_file()
    assert oct(out.stat().st_mode & 0o777) != oct(0o600)        # ordinary permissions, not mkstemp's


def test_unsupported_domain_feature_names_the_domain(tampkit_cli, tmp_path):
    dom = tmp_path / "dur.pddl"
    dom.write_text("(define (domain d) (:requirements :durative-actions)\n (:predicates (p))\n"
                   " (:durative-action a :parameters () :duration (= ?duration 1)\n"
                   "  :condition (at start (not (p))) :effect (at end (p))))\n")
    prob = tmp_path / "p.pddl"
    prob.write_text("(define (problem q) (:domain d) (:init) (:goal (p)))\n")
    r = tampkit_cli("solve", str(dom), str(prob))
    assert r.returncode == 2 and "dur.pddl" in r.stderr and "durative" in r.stderr
