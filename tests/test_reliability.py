"""The contract under hostile input and signals: exit 0/1/2 or 130, a message, no traceback."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

from conftest import CLASSICAL


@pytest.mark.parametrize("override", ["time_limit=nan", "time_limit=inf", "time_limit=-1",
                                      "resolution=inf", "resolution=nan", "resolution=0",
                                      "checkers.motion.planning_time=nan"])
def test_non_finite_settings_are_bad_input(tampkit_cli, override):
    r = tampkit_cli("solve", "unpack", override)
    assert r.returncode == 2, r.stdout + r.stderr
    key = override.split("=")[0]
    assert key in r.stderr and "Traceback" not in r.stderr


def test_sigterm_is_an_interrupt_with_exit_130(tmp_path):
    sys.path.insert(0, str(CLASSICAL.parent.parent / "benchmarks"))
    from gen_gripper import generate

    d, p = generate(tmp_path / "g14", 14)
    proc = subprocess.Popen([sys.executable, "-m", "tampkit", "solve", str(d), str(p),
                             "strategy.optimality=prove"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    time.sleep(8.0)                  # start-up, then deep inside the proofs
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (out, err)
    assert "interrupted" in err and "Traceback" not in err and "time limit" not in out


def test_json_output_is_checked_before_solving(tampkit_cli, tmp_path):
    prob = tmp_path / "p01.pddl"
    prob.write_text((CLASSICAL / "gripper" / "p01.pddl").read_text())
    before = prob.read_text()
    r = tampkit_cli("solve", str(CLASSICAL / "gripper" / "domain.pddl"), str(prob), "--json", str(prob))
    assert r.returncode == 2 and "input file" in r.stderr and prob.read_text() == before
    r = tampkit_cli("solve", "gripper", "p01", "--json", str(prob / "sub" / "plan.json"))
    assert r.returncode == 2 and "is a file" in r.stderr and "Traceback" not in r.stderr
    r = tampkit_cli("solve", "gripper", "p01", "--json", str(tmp_path / "new" / "plan.json"))
    assert r.returncode == 0 and (tmp_path / "new" / "plan.json").is_file()


@pytest.mark.parametrize("override,key", [("strategy.optimality=${oops}", "strategy.optimality"),
                                          ("time_limit=${oops}", "time_limit"),
                                          ("strategy=[1,2]", "strategy"), ("+feasibility=0", "feasibility")])
def test_overrides_hydra_cannot_place_are_named(tampkit_cli, override, key):
    r = tampkit_cli("solve", "gripper", "p01", override)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert f"error: {key}:" in r.stderr


def test_a_deeply_nested_plan_document_is_bad_input(tampkit_cli, tmp_path):
    doc = tmp_path / "plan.json"
    doc.write_text("[" * 100_000 + "]" * 100_000)
    r = tampkit_cli("replay", str(doc))
    assert r.returncode == 2 and "nested too deeply" in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_sigterm_cancels_a_running_z3_check_at_once(tmp_path):
    """A Python handler waits for z3's check to return; the watcher thread cancels it instead."""
    sys.path.insert(0, str(CLASSICAL.parent.parent / "benchmarks"))
    from gen_gripper import generate

    d, p = generate(tmp_path / "g14", 14)
    proc = subprocess.Popen([sys.executable, "-m", "tampkit", "solve", str(d), str(p), "strategy.optimality=prove"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(8.0)
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted" in err, (out, err)
    assert time.perf_counter() - t0 < 3.0       # a proof runs for seconds; the cancel ends it in well under one
