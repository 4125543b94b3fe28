"""The example strategy of docs/writing-a-strategy.md, installed with pip, solves with checked plans."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

from conftest import ROOT

EXAMPLE = ROOT / "examples" / "tampkit-strategy-example"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    site = tmp_path_factory.mktemp("site")
    src = tmp_path_factory.mktemp("src") / "example"
    shutil.copytree(EXAMPLE, src)
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                        "--no-index", "--target", str(site), str(src)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return {"PYTHONPATH": str(site)}


def test_strategy_solves_regrasp_and_blocksworld(tampkit_cli, tmp_path, installed):
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", "regrasp", "strategy=bfs", "resolution=0.05", "--json", str(out), env=installed)
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(out.read_text())
    assert doc["problem"]["strategy"] == "bfs" and len(doc["plan"]) == 4     # a shortest plan: with a regrasp
    assert doc["plan"][0]["direction"] != "+z" and doc["plan"][2]["direction"] == "+z"
    r = tampkit_cli("replay", str(out))
    assert r.returncode == 0 and "replay collision-free" in r.stdout
    r = tampkit_cli("solve", "blocksworld", "p01", "strategy=bfs", env=installed)
    assert r.returncode == 0 and "solved blocksworld" in r.stdout
    r = tampkit_cli("solve", "blocksworld", "p01", "strategy=bfs", "strategy.max_states=many", env=installed)
    assert r.returncode == 2 and "strategy.max_states" in r.stderr
