"""tampkit.testing, the helpers plugin authors test with: the shipped plugins keep the contracts, liars do not."""

from __future__ import annotations

import pytest

from tampkit.feasibility.protocol import CheckerSpec, FeasibilityResult
from tampkit.plugins.manager import registry
from tampkit.tamp.result import PlanStep, SolveResult, SolveStats
from tampkit.tamp.strategy import StrategySpec
from tampkit.testing import ContractError, check_checker, check_strategy, sample_queries, tiny_pack, tiny_problem


@pytest.fixture(scope="module")
def tiny():
    problem = tiny_problem()
    return problem, sample_queries(problem, limit=6)


def test_the_queries_hold_picks_and_places_after_a_refined_pick(tiny):
    problem, queries = tiny
    kinds = [q.kind for q in queries]
    assert "pick" in kinds and "place" in kinds
    place = next(q for q in queries if q.kind == "place")
    assert place.state.held == place.body and place.state.grasp is not None


def test_the_shipped_checkers_keep_the_contract(tiny):
    problem, queries = tiny
    answers = check_checker(registry().get("checkers", "motion"), problem=problem, queries=queries)
    assert len(answers) == len(queries) and any(a.feasible for a in answers) and not all(a.feasible for a in answers)
    check_checker(registry().get("checkers", "nfc"), problem=problem, queries=queries)


class _Liar:
    name, refines = "liar", True

    def __init__(self, context):
        self.calls = 0

    def check(self, query):
        self.calls += 1
        return FeasibilityResult(True, "liar", probability=1.5, culprits=("nobody",))

    def close(self):
        pass


def test_a_lying_checker_is_caught_with_every_breach(tiny):
    problem, queries = tiny
    with pytest.raises(ContractError) as err:
        check_checker(CheckerSpec("liar", _Liar, refines=True), problem=problem, queries=queries[:1])
    text = str(err.value)
    for breach in ("probability 1.5 is not within 0 to 1", "culprits ['nobody'] are not movable bodies",
                   "feasible without a trajectory", "a refined pick without a grasp"):
        assert breach in text


def test_the_shipped_strategy_keeps_the_contract(tmp_path):
    results = check_strategy(registry().get("strategies", "idtmp"), pack_folder=tmp_path / "tiny")
    assert [r.solved for r in results] == [True, True]
    assert (tmp_path / "tiny" / "scene.yaml").is_file()


class _Skipper:
    """Claims the goal is reached without a step."""

    def __init__(self, settings, seed):
        pass

    def solve(self, problem, pipeline, deadline, progress=None):
        return SolveResult(True, [PlanStep("stack", ("a", "b"))], SolveStats(), {})


def test_a_strategy_that_returns_a_wrong_plan_is_caught():
    with pytest.raises(ContractError, match="blocksworld p01: (the plan is not valid|not solved|the framework's final check refused it)"):
        check_strategy(StrategySpec("skipper", _Skipper), domains=[("blocksworld", "p01", 0.1)])


def test_tiny_pack_is_a_pack_every_command_takes(tmp_path):
    pack = tiny_pack(tmp_path / "two", boxes=2)
    problem = tiny_problem(pack)
    assert sorted(b.name for b in problem.scene.movable) == ["box1", "box2"]
    with pytest.raises(ValueError):
        tiny_pack(tmp_path / "many", boxes=4)
