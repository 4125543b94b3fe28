"""The framework checks every plan a strategy returns (tampkit.tamp.verify), and a plugin's bug names the
plugin with the internal-error exit status: lying strategies and a raising checker from a real plugin
(tests/data/faulty_plugin, found through its entry point)."""

from __future__ import annotations

import json
import sys

import pytest

from conftest import DATA
from tampkit import api
from tampkit.errors import PluginError
from tampkit.plugins.manager import collect, plugin_manager
from tampkit.tamp import verify

FAULTY = DATA / "faulty_plugin"


@pytest.fixture(scope="module")
def reg():
    """A registry with the faulty plugin installed (its entry point on the path while plugins load)."""
    sys.path.insert(0, str(FAULTY))
    try:
        return collect(plugin_manager())
    finally:
        sys.path.remove(str(FAULTY))


@pytest.fixture(scope="module")
def unpack(reg):
    return api.load_problem("unpack", resolution=0.1, registry=reg)


@pytest.fixture(scope="module")
def blocks(reg):
    return api.load_problem("blocksworld", "p01", registry=reg)


def test_the_plugin_is_registered_through_its_entry_point(reg):
    assert reg.strategies["liar"].distribution == "tampkit-faulty"
    assert reg.checkers["boom"].distribution == "tampkit-faulty"


@pytest.mark.parametrize("lie, why", [("goal", "validator refuses it"), ("unknown", "is not a ground action")])
def test_a_plan_that_is_not_one_is_the_strategys_bug(reg, blocks, lie, why):
    with pytest.raises(PluginError) as info:
        api.solve(blocks, strategy="liar", settings={"lie": lie}, registry=reg)
    assert str(info.value).startswith("strategy 'liar' (from tampkit-faulty) returned a plan that is not one")
    assert why in str(info.value)


def test_a_plan_changed_after_its_strategy_verified_it_is_checked_again(reg, unpack):
    """IDTMP verified the plan; the subclass then froze the robot: the framework's check refuses it."""
    r = api.solve(unpack, strategy="liar", settings={"lie": "frozen"}, registry=reg)
    assert not r.solved and r.steps == []
    assert r.reason.startswith("the plan strategy 'liar' returned failed the final check (the dense replay found:")
    assert any(n.startswith("the final check refused the plan strategy 'liar' returned") for n in r.notes)
    assert r.document()["solved"] is False and r.document()["plan"] == []


def test_the_replay_holds_steps_to_the_scene_not_to_the_strategys_word(reg, unpack):
    """A strategy that calls its picks and places "other" (nothing to hold them to) gets no plan."""
    r = api.solve(unpack, strategy="liar", settings={"lie": "kind"}, registry=reg)
    assert not r.solved and "the scene makes it kind 'pick'" in r.reason, r.reason


@pytest.mark.parametrize("lie, why", [("bug", "raised ZeroDivisionError while solving"),
                                      ("nothing", "returned dict, not a SolveResult")])
def test_a_strategy_that_raises_or_returns_no_result_is_named(reg, blocks, lie, why):
    with pytest.raises(PluginError) as info:
        api.solve(blocks, strategy="liar", settings={"lie": lie}, registry=reg)
    assert str(info.value).startswith("strategy 'liar' (from tampkit-faulty) ") and why in str(info.value)
    if lie == "bug":
        assert isinstance(info.value.__cause__, ZeroDivisionError)


def test_a_checker_that_raises_is_named(reg, unpack):
    with pytest.raises(PluginError) as info:
        api.solve(unpack, checkers=["boom"], registry=reg)
    assert str(info.value).startswith("checker 'boom' (from tampkit-faulty) raised ValueError while checking")
    assert str(info.value).endswith(": boom") and isinstance(info.value.__cause__, ValueError)


def test_idtmps_plan_is_checked_once_and_the_verdict_reused(unpack, monkeypatch):
    """IDTMP verifies its plan (it learns from a refused one); the framework reuses that verdict for the
    same steps instead of replaying them twice, and the returned steps are the checked ones."""
    calls = []
    check = verify._check
    monkeypatch.setattr(verify, "_check", lambda p, s: calls.append(len(s)) or check(p, s))
    r = api.solve(unpack)
    assert r.solved and calls == [len(r.steps)], calls
    assert all(s.target is not None for s in r.steps if s.kind in ("pick", "place"))
    assert verify.verify_plan(unpack, r.steps).ok


def test_a_verdict_outside_the_solve_is_not_reused(unpack, monkeypatch):
    r = api.solve(unpack)
    calls = []
    check = verify._check
    monkeypatch.setattr(verify, "_check", lambda p, s: calls.append(1) or check(p, s))
    assert verify.final_check(unpack, r.steps).ok and not verify.final_check(unpack, r.steps).reused
    assert len(calls) == 2


def test_the_command_line_gives_a_lying_strategy_no_exit_0(tampkit_cli, tmp_path):
    """As a user installs the plugin: an entry point on PYTHONPATH."""
    env = {"PYTHONPATH": str(FAULTY)}
    r = tampkit_cli("solve", "blocksworld", "p01", "strategy=liar", env=env)
    assert r.returncode == 70, r.stdout + r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("tampkit: internal error (a bug, please report): strategy 'liar' (from tampkit-faulty) "
                           "returned a plan that is not one"), r.stderr
    assert "Traceback" in r.stderr
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", "unpack", "resolution=0.1", "strategy=liar", "strategy.lie=frozen", "--json", str(out),
                    env=env)
    assert r.returncode == 1 and "failed the final check" in r.stdout, r.stdout + r.stderr
    assert json.loads(out.read_text())["solved"] is False
    r = tampkit_cli("solve", "unpack", "resolution=0.1", "feasibility=boom", env=env)
    assert r.returncode == 70 and "checker 'boom' (from tampkit-faulty) raised ValueError" in r.stderr, r.stderr
