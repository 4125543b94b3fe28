"""The minimal checker of docs/writing-a-checker.md, installed with pip as a user would, then used."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

from conftest import DOMAINS, ROOT

EXAMPLE = ROOT / "examples" / "tampkit-checker-example"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """pip install of the example into a folder of its own, put on PYTHONPATH (its entry point included)."""
    site = tmp_path_factory.mktemp("site")
    src = tmp_path_factory.mktemp("src") / "example"
    shutil.copytree(EXAMPLE, src)                     # pip builds in place: keep the checkout clean
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                        "--no-index", "--target", str(site), str(src)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert list(site.glob("tampkit_checker_example-*.dist-info/entry_points.txt"))
    return {"PYTHONPATH": str(site)}


def test_the_example_is_short():
    code = (EXAMPLE / "tampkit_tall_neighbours" / "__init__.py").read_text().splitlines()
    assert len([l for l in code if l.strip()]) <= 25


def test_listed_by_plugins(tampkit_cli, installed):
    r = tampkit_cli("plugins", env=installed)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    k = next(i for i, l in enumerate(lines) if l.strip().startswith("tall_neighbours"))
    assert "tampkit-checker-example" in lines[k] and "[screen]" in lines[k]
    assert "checkers.tall_neighbours.gap=0.08" in "\n".join(lines[k:k + 4])


def test_used_by_solve(tampkit_cli, tmp_path, installed):
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", "unpack", "feasibility=tall_neighbours", "resolution=0.1", "--json", str(out), env=installed)
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(out.read_text())
    assert doc["problem"]["pipeline"] == ["tall_neighbours", "motion"] and len(doc["plan"]) == 6
    assert doc["stats"]["checkers"]["tall_neighbours"]["rejected"] > 0      # it pruned green and blue first
    r = tampkit_cli("solve", "unpack", "feasibility=tall_neighbours", "checkers.tall_neighbours.gap=near", env=installed)
    assert r.returncode == 2 and "checkers.tall_neighbours.gap" in r.stderr


def test_used_by_check_on_a_custom_pack(tampkit_cli, tmp_path, installed):
    pack = tmp_path / "my_pack"
    shutil.copytree(DOMAINS / "unpack", pack)
    r = tampkit_cli("check", str(pack), "(pick-up green region1_0_0 pz)", "feasibility=tall_neighbours",
                    "resolution=0.1", "--json", env=installed)
    assert r.returncode == 1, r.stdout + r.stderr
    answer = json.loads(r.stdout)
    assert answer["answers"][0]["checker"] == "tall_neighbours"
    assert set(answer["answers"][0]["culprits"]) == {"blue", "red"}
    r = tampkit_cli("check", str(pack), "(pick-up red region1_0_-1 pz)", "feasibility=tall_neighbours",
                    "resolution=0.1", env=installed)
    assert r.returncode == 0 and "tall_neighbours: feasible" in r.stdout and "motion: feasible" in r.stdout
