"""Placement generators: the shipped grid and sampler, and the plugin example of docs/plugins.md."""

from __future__ import annotations

import json
import math
import re

import pytest

from conftest import DOMAINS, ROOT
from tampkit.errors import InputError
from tampkit.world.locations import GRID, SAMPLED, LocationContext
from tampkit.world.scene import discretise, load_scene, region_grid


@pytest.fixture(scope="module")
def scene():
    return load_scene(DOMAINS / "unpack" / "scene.yaml")


def test_grid_is_the_discretiser(scene):
    disc = discretise(scene, 0.04)
    assert disc.generator == "grid" and len(disc.locations) == 74            # docs/scenes.md: 74 at 0.04
    region = scene.region("region1")
    assert region_grid(region, 0.1) == list(GRID.generate(LocationContext(region, 0.1, 0, {})))


def test_sampled_is_seeded_inside_its_regions_and_turns_bodies(scene):
    settings = {"count": 5, "yaws": [0.0, 90.0], "margin": 0.02}
    a = discretise(scene, 0.04, SAMPLED, settings, seed=3)
    b = discretise(scene, 0.04, SAMPLED, settings, seed=3)
    c = discretise(scene, 0.04, SAMPLED, settings, seed=4)
    assert a.locations == b.locations and a.locations != c.locations
    assert len(a.locations) == 2 * 5 * 2 and a.generator == "sampled"
    for loc in a.locations.values():
        r = scene.region(loc.region)
        assert abs(loc.position[0] - r.center[0]) <= r.half_extents[0] - 0.02 + 1e-12
        assert abs(loc.position[1] - r.center[1]) <= r.half_extents[1] - 0.02 + 1e-12
    turned = a.locations["region2_s0_y1"]
    pose = a.placed_pose(scene, "green", turned.name, (0.0, 0.0, 0.0, 1.0))
    assert math.isclose(2 * math.atan2(pose.orientation[2], pose.orientation[3]), math.pi / 2, abs_tol=1e-9)
    assert set(a.initial_locations) == {"green", "blue", "red"}
    with pytest.raises(InputError, match="locations.sampled.count"):
        discretise(scene, 0.04, SAMPLED, {"count": 0}, seed=0)


def test_scene_section_selects_the_generator_and_the_command_line_wins(tampkit_cli, tmp_path):
    text = (DOMAINS / "unpack" / "scene.yaml").read_text() + "\nlocations: {generator: sampled, count: 4}\n"
    scene = tmp_path / "scene.yaml"
    scene.write_text(text)
    out = tmp_path / "p.json"
    r = tampkit_cli("solve", "unpack", "--scene", str(scene), "--json", str(out))
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["problem"]["locations"] == "sampled" and doc["stats"]["locations"] == 8
    r = tampkit_cli("solve", "unpack", "--scene", str(scene), "locations.sampled.count=6", "--json", str(out))
    assert r.returncode == 0 and json.loads(out.read_text())["stats"]["locations"] == 12
    r = tampkit_cli("solve", "unpack", "--scene", str(scene), "locations=grid", "resolution=0.1", "--json", str(out))
    assert r.returncode == 0 and json.loads(out.read_text())["stats"]["locations"] == 18
    scene.write_text(text.replace("count: 4", "cont: 4"))
    r = tampkit_cli("solve", "unpack", "--scene", str(scene))
    assert r.returncode == 2 and "locations" in r.stderr and "cont" in r.stderr and "Traceback" not in r.stderr


def test_the_documented_generator_plugin_works(tampkit_cli, tmp_path):
    """The ring example of docs/plugins.md, installed as a distribution with its entry point."""
    text = (ROOT / "docs" / "plugins.md").read_text()
    code = re.search(r"An example, a ring.*?```python\n(.*?)```", text, re.S).group(1)
    site = tmp_path / "site"
    (site / "tampkit_ring").mkdir(parents=True)
    (site / "tampkit_ring" / "__init__.py").write_text(code)
    info = site / "tampkit_ring-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tampkit-ring\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[tampkit]\nring = tampkit_ring\n")
    env = {"PYTHONPATH": str(site)}
    r = tampkit_cli("plugins", env=env)
    assert r.returncode == 0 and "ring  (tampkit-ring)" in r.stdout and "locations.ring.count=8" in r.stdout
    out = tmp_path / "ring.json"
    r = tampkit_cli("solve", "unpack", "locations=ring", "locations.ring.count=6", "--json", str(out), env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(out.read_text())
    assert doc["problem"]["locations"] == "ring" and doc["stats"]["locations"] == 12
    assert all("_ring" in s["args"][1] for s in doc["plan"] if s["kind"] != "other")
