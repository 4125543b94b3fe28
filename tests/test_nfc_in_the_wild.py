"""benchmarks/nfc_in_the_wild.py: the queries of a real plain-IDTMP solve, labelled, scored and tabled."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wild():
    spec = importlib.util.spec_from_file_location("nfc_in_the_wild", ROOT / "benchmarks" / "nfc_in_the_wild.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod          # its dataclasses look their module up while being made
    try:
        spec.loader.exec_module(mod)
        yield mod
    finally:
        sys.modules.pop(spec.name, None)


def test_regrasp_queries_are_labelled_and_scored(wild):
    from tampkit.strategies.idtmp import Idtmp

    original = Idtmp._check
    d = wild.collect("regrasp", 0.1, seed=0, time_limit=120.0)
    assert Idtmp._check is original                     # the wrapper is gone after the solve
    assert d.solved and d.plan_length == 4 and d.plans >= 1
    assert len(d.queries) == len(d.labels) == len(d.after_failure) > 0
    # the parcel under the board: its top grasp is refused, a side grasp is not
    picks = [(q.direction, ok) for q, ok in zip(d.queries, d.labels) if q.kind == "pick" and not q.state.held]
    assert ("+z", False) in picks and any(ok for dr, ok in picks if dr != "+z")
    # a plan's steps after its first refused one are flagged
    assert not d.after_failure[0]
    # an oracle with the labels' answers scores 100 %; its opposite scores 0 % with every error counted
    right = wild.score(d, d.labels)
    wrong = wild.score(d, [not v for v in d.labels])
    assert right.correct == right.n == len(d.labels) and right.false_feasible == right.false_infeasible == 0
    assert wrong.correct == 0 and wrong.false_infeasible == sum(d.labels)
    assert wrong.false_feasible == len(d.labels) - sum(d.labels)
    text = wild.table([("regrasp", right), ("all", wrong)], "t")
    assert "| regrasp | " in text and "100.0 %" in text and text.count("\n|") == 4
