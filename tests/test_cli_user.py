"""The command line as a new user meets it: per-command help, custom packs everywhere, clear errors."""

from __future__ import annotations

import json
import shutil

import pytest

from conftest import DOMAINS
from tampkit.cli import COMMANDS


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_command_has_its_own_help(tampkit_cli, name):
    r = tampkit_cli(name, "--help")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"usage: tampkit {name}")
    for o in COMMANDS[name].options:
        assert f"--{o.name}" in r.stdout
    assert r.stdout == tampkit_cli("help", name).stdout


def test_help_lists_only_accepted_options(tampkit_cli, tmp_path):
    # every option the help names is accepted, every other is refused with the list
    r = tampkit_cli("replay", str(tmp_path / "none.json"), "--check")
    assert r.returncode == 2 and "unknown option --check" in r.stderr and "--quiet" in r.stderr
    r = tampkit_cli("solve", "unpack", "--jsn", "x.json")
    assert r.returncode == 2 and "did you mean --json" in r.stderr
    r = tampkit_cli("slove", "unpack")
    assert r.returncode == 2 and "did you mean 'solve'" in r.stderr


@pytest.fixture
def my_pack(tmp_path):
    pack = tmp_path / "my_pack"
    shutil.copytree(DOMAINS / "unpack", pack)
    return pack


def test_solve_a_pack_folder_and_files(tampkit_cli, tmp_path, my_pack):
    out = tmp_path / "a.json"
    r = tampkit_cli("solve", str(my_pack), "resolution=0.1", "--json", str(out))
    assert r.returncode == 0, r.stderr
    # notes (e.g. a plan the dense replay turned down at a contact within micrometres) come first
    assert [l for l in r.stdout.splitlines() if not l.startswith("note:")][0].startswith(
        "solved my_pack [PDDL domain unpack]")
    doc = json.loads(out.read_text())
    assert doc["problem"]["domain"] == "my_pack" and doc["problem"]["pddl_domain"] == "unpack"
    # the same problem as files, the scene somewhere else
    scene = tmp_path / "elsewhere.yaml"
    shutil.move(my_pack / "scene.yaml", scene)
    out2 = tmp_path / "b.json"
    r = tampkit_cli("solve", str(my_pack / "domain.pddl"), str(my_pack / "problem.pddl"), "--scene", str(scene),
                    "resolution=0.1", "--json", str(out2))
    assert r.returncode == 0, r.stderr
    assert json.loads(out2.read_text())["plan"] == doc["plan"]           # same seed, same plan


def test_check_a_pack_folder_with_a_problem_file(tampkit_cli, my_pack):
    r = tampkit_cli("check", str(my_pack), str(my_pack / "problem.pddl"), "(pick-up green region1_0_0 pz)",
                    "resolution=0.1")
    assert r.returncode == 1 and "culprits: blue, red" in r.stdout, r.stdout + r.stderr
    r = tampkit_cli("check", str(my_pack), "(pick-up green region1_0_9 pz)", "resolution=0.1")
    assert r.returncode == 2 and "did you mean" in r.stderr and "region1_0_0" in r.stderr


def test_run_takes_a_pack_folder(tampkit_cli, tmp_path, my_pack):
    run_dir = tmp_path / "run"
    r = tampkit_cli("run", f"domain={my_pack}", "resolution=0.1", f"hydra.run.dir={run_dir}")
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads((run_dir / "plan.json").read_text())
    assert doc["problem"]["domain"] == "my_pack" and len(doc["plan"]) == 6


@pytest.mark.parametrize("override,expected", [
    ("feasibility.motion.planner=RRT", "write checkers.motion.planner=VALUE"),
    ("checkers.motion.planer=RRT", "did you mean checkers.motion.planner?"),
    ("resolutoin=0.1", "did you mean resolution?"),
    ("feasibility=nfcc", "did you mean nfc?"),
    ("locations.sampled.cont=3", "did you mean locations.sampled.count?"),
])
def test_misspelt_keys_get_a_suggestion(tampkit_cli, override, expected):
    r = tampkit_cli("solve", "unpack", override)
    assert r.returncode == 2 and expected in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_pddl_faults_name_file_and_line(tampkit_cli, my_pack):
    problem = my_pack / "problem.pddl"
    text = problem.read_text()
    problem.write_text(text.replace("green blue red - box", "green blue red - crate"))
    r = tampkit_cli("solve", str(my_pack))
    assert r.returncode == 2 and "problem.pddl:5:" in r.stderr and "unknown type 'crate'" in r.stderr
    problem.write_text(text.replace("green blue red - box", "green blue red green - box"))
    r = tampkit_cli("solve", str(my_pack))
    assert r.returncode == 2 and "problem.pddl:5:" in r.stderr and "'green' is declared twice" in r.stderr
    problem.write_text(text)
    domain = my_pack / "domain.pddl"
    dtext = domain.read_text()
    domain.write_text(dtext.replace("(:types box location region direction)", "(:types box location region direction box)"))
    r = tampkit_cli("solve", str(my_pack))
    assert r.returncode == 2 and "domain.pddl:6:" in r.stderr and "'box' is declared twice" in r.stderr
    domain.write_text(dtext.replace("(at ?b - box", "(at ?b - crate"))
    r = tampkit_cli("solve", str(my_pack))
    assert r.returncode == 2 and "domain.pddl:8:" in r.stderr and "crate" in r.stderr and "Error from line" not in r.stderr


def test_plugins_wraps_words_and_lists_settings(tampkit_cli):
    r = tampkit_cli("plugins")
    assert r.returncode == 0
    assert "Unpack, the paper's Fig. 1 problem" in r.stdout        # not cut at "Fig."
    assert "checkers.motion.planner=RRTConnect" in r.stdout
    assert "locations.sampled.count=12" in r.stdout and "regrasp" in r.stdout and "pack" in r.stdout
    for line in r.stdout.splitlines():
        assert len(line) <= 100


def test_sampled_locations_same_seed_same_plan(tampkit_cli, tmp_path):
    docs = []
    for k in range(2):
        out = tmp_path / f"s{k}.json"
        r = tampkit_cli("solve", "unpack", "locations=sampled", "locations.sampled.count=6",
                        "locations.sampled.yaws=[0,90]", "--json", str(out))
        assert r.returncode == 0, r.stderr
        docs.append(json.loads(out.read_text()))
    assert docs[0]["plan"] == docs[1]["plan"] and docs[0]["problem"]["locations"] == "sampled"
    assert docs[0]["stats"]["locations"] == 2 * 2 * 6                # two regions, six points, two yaws
    assert all("_s" in s["args"][1] for s in docs[0]["plan"])


def test_export_copies_a_pack_to_edit(tampkit_cli, tmp_path):
    r = tampkit_cli("export", "regrasp", str(tmp_path / "mine"))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == ["domain.pddl", "problem.pddl", "scene.yaml"]
    assert (tmp_path / "mine" / "scene.yaml").read_text() == (DOMAINS / "regrasp" / "scene.yaml").read_text()
    r = tampkit_cli("export", "regrasp", str(tmp_path / "mine"))
    assert r.returncode == 2 and "not an empty folder" in r.stderr
    r = tampkit_cli("export", "regrsp", str(tmp_path / "other"))
    assert r.returncode == 2 and "did you mean 'regrasp'" in r.stderr and not (tmp_path / "other").exists()


def test_plan_document_survives_a_reader_that_stops_early(tmp_path):
    """`tampkit solve ... --json OUT | head -1`: the document is written before the text is printed."""
    import os
    import subprocess
    import sys

    out = tmp_path / "p.json"
    cmd = f"'{sys.executable}' -m tampkit solve blocksworld p03 --json '{out}' | head -1"
    r = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=300, cwd=tmp_path,
                       env=dict(os.environ))
    assert r.stdout.startswith("solved blocksworld") and "Traceback" not in r.stderr, r.stderr
    assert json.loads(out.read_text())["solved"] is True
