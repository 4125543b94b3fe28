"""Plugins: built-ins register through the hooks; a third-party entry point is found and usable."""

from __future__ import annotations

import json
import shutil

import pytest

from conftest import ROOT
from tampkit.plugins.manager import registry

EXAMPLE = ROOT / "examples" / "reach_screen"


def test_builtins_register_through_the_hooks():
    reg = registry()
    assert "idtmp" in reg.strategies and "motion" in reg.checkers
    assert {"unpack", "blocksworld", "hanoi"} <= set(reg.domains)
    assert "sweep" in reg.experiments
    assert reg.checkers["motion"].distribution == "tampkit"
    assert reg.checkers["motion"].spec.refines is True


def test_plugins_command_lists_distributions(tampkit_cli):
    r = tampkit_cli("plugins")
    assert r.returncode == 0
    for name in ("idtmp", "motion", "unpack", "sweep"):
        assert name in r.stdout
    assert "tampkit" in r.stdout


@pytest.fixture
def installed_example(tmp_path):
    """The example plugin as pip would install it: its module and a dist-info with entry points."""
    site = tmp_path / "site"
    shutil.copytree(EXAMPLE / "tampkit_reach", site / "tampkit_reach")
    info = site / "tampkit_reach-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tampkit-reach\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text("[tampkit]\nreach = tampkit_reach\n")
    return {"PYTHONPATH": str(site)}


def test_third_party_checker_is_listed_and_usable(tampkit_cli, tmp_path, installed_example):
    r = tampkit_cli("plugins", env=installed_example)
    assert r.returncode == 0, r.stderr
    line = next(l for l in r.stdout.splitlines() if l.strip().startswith("reach"))
    assert "tampkit-reach" in line and "screen" in line
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", "unpack", "resolution=0.1", "feasibility=reach", "--json", str(out),
                    env=installed_example)
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["problem"]["pipeline"] == ["reach", "motion"]
    assert doc["stats"]["classifier_calls"] > 0
    # its settings are validated like a built-in's
    r = tampkit_cli("solve", "unpack", "feasibility=reach", "checkers.reach.max_reach=far", env=installed_example)
    assert r.returncode == 2 and "checkers.reach.max_reach" in r.stderr
    # a screen that wrongly rejects everything only prunes: when the last horizon is exhausted what
    # it rejected is re-admitted, and the motion planner finds the plan anyway
    r = tampkit_cli("solve", "unpack", "resolution=0.1", "feasibility=reach", "checkers.reach.max_reach=0.1",
                    "max_horizon=6", "--json", str(out), env=installed_example)
    assert r.returncode == 0, r.stdout
    doc = json.loads(out.read_text())
    assert len(doc["plan"]) == 6 and doc["stats"]["readmitted"] > 0
    assert doc["stats"]["cleared_constraints"] == 0        # the motion planner's constraints were kept
    assert any("re-admitted" in n for n in doc["notes"])
