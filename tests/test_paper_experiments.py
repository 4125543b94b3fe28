"""The paper's evaluation commands end to end (quick=true): random_unpack, threshold_sweep, split runs, reports."""

from __future__ import annotations

import csv
import shutil

import pytest
from PIL import Image

from tampkit.experiments.random_scenes import SceneRanges, generate, ranges_from
from tampkit.errors import InputError


def _rows(path):
    return list(csv.DictReader(open(path)))


def _png(path):
    with Image.open(path) as im:
        assert im.format == "PNG" and im.size[0] > 100 and im.size[1] > 100


def test_random_scenes_are_a_function_of_seed_and_index():
    a, b, c = generate(0, 3), generate(0, 3), generate(1, 3)
    assert a.data == b.data and a.data != c.data
    r = SceneRanges()
    for i in range(30):
        s = generate(0, i)
        assert s is not None
        for x, y, h in (s.start, s.goal):
            assert r.distance[0] - 1e-9 <= (x * x + y * y) ** 0.5 <= r.distance[1] + 1e-9
            assert r.height[0] <= h <= r.height[1]
        names = [b["name"] for b in s.data["bodies"]]
        assert names == ["pedestal", "start_table", "goal_table", "green", "blue", "red"]
        green = next(b for b in s.data["bodies"] if b["name"] == "green")
        assert abs(green["position"][2] - (s.data["bodies"][1]["size"][2] + 0.05)) < 1e-9   # on the start table


def test_random_scenes_load_with_bodies_resting_exactly(tmp_path):
    """Every body stands on its support without overlapping it: the loader's start-state check passes."""
    from itertools import combinations

    from tampkit.experiments.random_scenes import write_pack
    from tampkit.world.geometry import Box, penetration
    from tampkit.world.scene import load_scene
    from tampkit.world.tolerances import START_DEPTH

    for i in range(40):
        scene = load_scene(write_pack(generate(0, i), tmp_path / f"s{i}") / "scene.yaml")
        boxes = {b.name: Box(b.half_extents, b.pose) for b in scene.bodies}
        for a, b in combinations(boxes, 2):
            assert penetration(boxes[a], boxes[b]) <= START_DEPTH, (i, a, b)
        top = scene.body("start_table").pose.position[2] + scene.body("start_table").half_extents[2]
        assert abs(scene.body("green").pose.position[2] - scene.body("green").half_extents[2] - top) < 1e-9


@pytest.mark.parametrize("settings, key", [({"distance": [0.7, 0.4]}, "distance"), ({"height": "x"}, "height"),
                                           ({"goal_table": [0.2, 0.2]}, "goal_table"), ({"nope": 1}, "nope"),
                                           ({"max_tries": 0}, "max_tries")])
def test_generator_settings_are_checked(settings, key):
    with pytest.raises(InputError) as e:
        ranges_from(settings)
    assert f"experiment.generator.{key}" in str(e.value)


def test_random_unpack_quick_resume_and_report(tampkit_cli, tmp_path):
    run = tmp_path / "ru"
    r = tampkit_cli("run", "+experiment=random_unpack", "quick=true", f"hydra.run.dir={run}")
    assert r.returncode == 0, r.stderr[-3000:]
    rows = _rows(run / "results.csv")
    assert {"problem", "variant", "solved", "plans_refined", "motion_calls", "motion_time", "total_time"} <= set(rows[0])
    assert sorted((x["problem"], x["variant"]) for x in rows) == [
        ("scene_000", "nfc_relevant"), ("scene_000", "relevant"), ("scene_001", "nfc_relevant"), ("scene_001", "relevant")]
    assert all(x["solved"] == "True" for x in rows)
    for name in ("distributions.png", "scenes.png"):
        _png(run / name)
    summary = (run / "summary.md").read_text()
    assert "2 kept" in summary and "63.5 %" in summary and "motion time saved" in summary
    # every scene is a pack that `tampkit solve` takes
    assert {p.name for p in (run / "scenes" / "scene_000").iterdir()} >= {"domain.pddl", "problem.pddl", "scene.yaml"}
    # a run cut short after its third row resumes with the fourth only
    lines = (run / "results.csv").read_text().splitlines(keepends=True)
    (run / "results.csv").write_text("".join(lines[:-1]))
    r = tampkit_cli("run", "+experiment=random_unpack", "quick=true", f"hydra.run.dir={run}")
    assert r.returncode == 0 and "resuming" in r.stderr and r.stderr.count("actions;") == 1, r.stderr[-2000:]
    assert len(_rows(run / "results.csv")) == 4
    # the report rebuilds summary and figures from results.csv and the packs
    summary = (run / "summary.md").read_text()
    for name in ("summary.md", "distributions.png", "scenes.png"):
        (run / name).unlink()
    r = tampkit_cli("report", str(run))
    assert r.returncode == 0, r.stderr
    assert (run / "summary.md").read_text() == summary
    _png(run / "scenes.png")


def test_split_run_in_two_local_jobs_merged_by_report(tampkit_cli, tmp_path):
    sweep = tmp_path / "split"
    r = tampkit_cli("run", "-m", "+experiment=random_unpack", "quick=true", "experiment.parts=2",
                    "experiment.part=0,1", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
                    f"hydra.sweep.dir={sweep}")
    assert r.returncode == 0, r.stderr[-3000:]
    assert [x["problem"] for x in _rows(sweep / "0" / "results.csv")] == ["scene_000", "scene_000"]
    assert [x["problem"] for x in _rows(sweep / "1" / "results.csv")] == ["scene_001", "scene_001"]
    r = tampkit_cli("report", str(sweep))
    assert r.returncode == 0, r.stderr
    merged = _rows(sweep / "results.csv")
    assert sorted(x["problem"] for x in merged) == ["scene_000", "scene_000", "scene_001", "scene_001"]
    assert "2 kept" in (sweep / "summary.md").read_text()
    _png(sweep / "scenes.png")
    # parts of different runs are not merged
    other = tmp_path / "mixed"
    shutil.copytree(sweep / "0", other / "0")
    shutil.copytree(sweep / "1", other / "1")
    settings = other / "1" / "settings.json"
    settings.write_text(settings.read_text().replace('"resolution": 0.04', '"resolution": 0.05'))
    r = tampkit_cli("report", str(other))
    assert r.returncode == 2 and "resolution" in r.stderr and "Traceback" not in r.stderr


def test_threshold_sweep_quick(tampkit_cli, tmp_path):
    run = tmp_path / "th"
    r = tampkit_cli("run", "+experiment=threshold_sweep", "quick=true", f"hydra.run.dir={run}")
    assert r.returncode == 0, r.stderr[-3000:]
    rows = _rows(run / "results.csv")
    assert {x["variant"] for x in rows} == {"plain", "beta=0.3", "beta=0.7"}
    assert {x["problem"] for x in rows} == {"unpack", "scene_000"}
    cls = _rows(run / "classification.csv")
    assert [float(x["beta"]) for x in cls] == [0.3, 0.7]
    # a higher threshold calls fewer queries feasible: false feasible cannot rise, false infeasible cannot fall
    assert float(cls[1]["false_feasible_rate"]) <= float(cls[0]["false_feasible_rate"])
    assert float(cls[1]["false_infeasible_rate"]) >= float(cls[0]["false_infeasible_rate"])
    _png(run / "threshold.png")
    assert "false infeasible" in (run / "summary.md").read_text()
    (run / "threshold.png").unlink()
    r = tampkit_cli("report", str(run))
    assert r.returncode == 0 and (run / "threshold.png").is_file()


def test_experiment_settings_are_checked(tampkit_cli, tmp_path):
    r = tampkit_cli("run", "+experiment=random_unpack", "experiment.part=2", "experiment.parts=2",
                    f"hydra.run.dir={tmp_path}/a")
    assert r.returncode == 2 and "experiment.part" in r.stderr and "Traceback" not in r.stderr
    r = tampkit_cli("run", "+experiment=random_unpack", "experiment.keep.variant=nope", f"hydra.run.dir={tmp_path}/b")
    assert r.returncode == 2 and "experiment.keep.variant" in r.stderr
    r = tampkit_cli("run", "+experiment=threshold_sweep", "experiment.betas=[0.5,1.5]", f"hydra.run.dir={tmp_path}/c")
    assert r.returncode == 2 and "experiment.betas" in r.stderr
