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


def test_repeated_queries_are_scored_once(wild):
    import copy

    d = wild.collect("regrasp", 0.1, seed=0, time_limit=120.0)
    once = wild.unique([d])
    assert once.asked == len(d.queries) and 0 < len(once.kept) <= len(d.queries) and once.relabelled == 0
    keys = [wild.query_key(d.queries[qi]) for _, qi in once.kept]
    assert len(set(keys)) == len(keys)
    # the same solve twice: nothing of the second is new; relabelled, every repeat is counted
    twice = wild.unique([d, d])
    assert twice.asked == 2 * len(d.queries) and twice.kept == once.kept and twice.relabelled == 0
    other = copy.copy(d)
    other.labels = [not v for v in d.labels]
    flipped = wild.unique([d, other])
    assert flipped.kept == once.kept and flipped.relabelled == len(d.queries)


def test_wilson_interval(wild):
    assert wild.wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wild.wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    lo, hi = wild.wilson(136, 136)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(136 / (136 + 1.96 ** 2))
    s = wild.Scores()
    for label in (True, True, False, False):
        s.add(label, True)
    cells = s.cells()
    assert cells[2] == "50.0 % [15.0, 85.0]" and cells[4] == "0.0 % [0.0, 49.0]"


def test_a_resolution_that_does_not_load_is_skipped_or_falls_back(wild):
    small = ["max_locations=50"]     # Regrasp's grid at 0.02 m has more locations than that
    d = wild.collect("regrasp", 0.02, seed=0, time_limit=60.0, overrides=small, fallback=False)
    assert d.skipped and not d.queries and "max_locations" in d.load_failure
    again = wild.collect("regrasp", 0.02, seed=1, time_limit=60.0, overrides=small, fallback=False,
                         known_failure=d.load_failure)
    assert again.skipped and "(as before)" in again.note
    fell = wild.collect("regrasp", 0.02, seed=0, time_limit=60.0, overrides=small)
    assert not fell.skipped and fell.resolution == wild.default_resolution("regrasp") and fell.queries
    assert "max_locations" in fell.load_failure and fell.note.startswith("resolution 0.02:")


def test_seeds_and_generalisations_with_a_cache(wild, tmp_path, monkeypatch, capsys):
    cache = tmp_path / "wild.pkl"
    quick = ["--packs", "regrasp", "--resolutions", "0.1", "--time-limit", "120", "--cache", str(cache)]
    assert wild.main([*quick, "--seeds", "0", "--generalisation", "relevant", "state", "--errors",
                      "--breakdown"]) == 0
    first = capsys.readouterr().out
    assert "0 of 2 solves read, 2 to run" in first
    assert "(relevant, seed 0)" in first and "(state, seed 0)" in first
    line = next(x for x in first.splitlines() if x.startswith("regrasp: ") and "unique" in x)
    asked, kept = int(line.split()[1]), int(line.split(", ")[1].split()[0])
    assert "over 2 solves" in line and 0 < kept <= asked
    assert f"| regrasp (0.1 m) | {kept} " in first and "false infeasible [95 % CI]" in first
    # the breakdown's kinds add up to the pack; the error table counts the listed errors
    rows = {x.split(" | ")[0][2:]: int(x.split(" | ")[1].split()[0]) for x in first.splitlines()
            if x.startswith("| regrasp: ")}
    assert rows["regrasp: pick"] + rows["regrasp: place"] == kept
    assert rows["regrasp: first asked under relevant"] + rows["regrasp: first asked under state"] == kept
    listed = sum(x.startswith("- regrasp: ") for x in first.splitlines())
    counted = sum(int(x.rsplit(" | ", 1)[1].rstrip(" |")) for x in first.splitlines()
                  if x.startswith("| regrasp | false "))
    assert listed == counted > 0

    # every solve in the cache: nothing is solved again, and the tables are the same
    calls = []
    real = wild.collect

    def counted(*a, **k):
        calls.append((a, k))
        return real(*a, **k)

    monkeypatch.setattr(wild, "collect", counted)
    assert wild.main([*quick, "--seeds", "0", "--generalisation", "state", "relevant", "--errors",
                      "--breakdown"]) == 0
    second = capsys.readouterr().out
    assert not calls and "2 of 2 solves read, 0 to run" in second
    assert second.split("**", 1)[1] == first.split("**", 1)[1]
    # a new seed is solved and added; the others are read
    assert wild.main([*quick, "--seeds", "2", "0", "--generalisation", "relevant"]) == 0
    assert len(calls) == 1 and calls[0][0][2] == 2 and calls[0][1]["generalisation"] == "relevant"
    assert "1 of 2 solves read, 1 to run" in capsys.readouterr().out

    # a cache made with other options, or not by this script, is refused: exit status 2, no tables
    assert wild.main([*quick[:-4], "--time-limit", "60", "--cache", str(cache), "--seeds", "0"]) == 2
    out, err = capsys.readouterr()
    assert str(cache) in err and "time_limit 120.0 (this run: 60.0)" in err and "|" not in out
    junk = tmp_path / "junk.pkl"
    junk.write_bytes(b"not a pickle")
    assert wild.main([*quick[:-1], str(junk), "--seeds", "0"]) == 2
    assert "not a cache this script wrote" in capsys.readouterr().err
    import pickle
    old = tmp_path / "old.pkl"
    old.write_bytes(pickle.dumps(({"packs": ["regrasp"]}, [])))
    assert wild.main([*quick[:-1], str(old), "--seeds", "0"]) == 2
    assert "older version" in capsys.readouterr().err


def test_a_misjudged_query_is_asked_again_as_a_dataset_asks_it(wild):
    d = wild.collect("regrasp", 0.1, seed=0, time_limit=120.0)
    u = wild.unique([d])
    ans = wild.answers([d], u, "")
    # a pick from the initial configuration is already asked as a dataset asks it: the same answer
    first = [a for a in ans if a.query.kind == "pick" and not a.query.state.held
             and a.query.state.configuration == tuple(d.scene.robot.initial_configuration)]
    places = [a for a in ans if a.query.kind == "place"][:3]
    assert first and places
    assert wild.as_labelled(first, "") == [a.label for a in first]
    again = wild.as_labelled(places, "")
    assert len(again) == len(places) and all(isinstance(v, bool) for v in again)
    text = wild.as_labelled_table([("regrasp", places, again)], "t")
    assert text.count("\n|") == 3 and "| regrasp | " in text
