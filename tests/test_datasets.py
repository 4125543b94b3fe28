"""Feasibility datasets: sampler ranges, label sanity, renderer agreement, storage, determinism, resume, CLI."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from tampkit import config
from tampkit.feasibility import dataset as ds
from tampkit.feasibility import images
from tampkit.feasibility.generate import generate, plan_from_settings, scene_seed
from tampkit.feasibility.labels import FAILURES, Labeller
from tampkit.feasibility.sampler import (NEIGHBOUR, SUPPORT, TARGET, check_sampler, robot_setup, sample_scene,
                                         scene_arrays, scene_from_rows)
from tampkit.plugins.manager import registry
from tampkit.world.scene import PLACE_CLEARANCE, load_scene

SIZE, SHARD = 24, 8


def _settings(*overrides):
    cfg = config.compose(["+experiment=make_dataset", *overrides], registry())   # dataset.*: an experiment's
    return config.plain(cfg.dataset), (config.plain(cfg.checkers) or {}).get("motion", {})


@pytest.fixture(scope="module")
def defaults():
    d, _ = _settings()
    return check_sampler(d["sampler"]), robot_setup(d["robot"])


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A 24-scene dataset in 3 shards, made in this process."""
    d, m = _settings(f"dataset.size={SIZE}", f"dataset.shard_size={SHARD}", "dataset.seed=7")
    folder = tmp_path_factory.mktemp("data") / "ds"
    manifest = generate(plan_from_settings(d, m), folder, workers=1)
    return folder, manifest


# -- the sampler ---------------------------------------------------------------------------------


def test_walls_and_posts_stand_on_something_and_meet_no_box(defaults):
    s, setup = defaults
    walls = posts = slots = 0
    for i in range(600):
        scene = sample_scene(np.random.default_rng(i), s, setup)
        target = scene.body("target")
        boxes = [b for b in scene.bodies if b.movable]
        statics = [b for b in scene.bodies if not b.movable and b.name not in ("mount", "table")]
        tops = [b.pose.position[2] + b.half_extents[2] for b in scene.bodies if not b.movable] + [0.0]
        bottoms = [b.pose.position[2] - b.half_extents[2] for b in scene.bodies if not b.movable]
        near = []
        for b in statics:
            (x, y, z), (hx, hy, hz) = b.pose.position, b.half_extents
            bottom, top = z - hz, z + hz
            wall = min(hx, hy) <= s["wall_thickness"][1] / 2 + 1e-6 and 2 * hz <= s["wall_height"][1] + 1e-6
            post = abs(hx - hy) < 1e-6 and s["post_size"][0] / 2 - 1e-6 <= hx <= s["post_size"][1] / 2 + 1e-6 \
                and any(abs(top - o) < 1e-5 for o in bottoms)
            if not (wall or post):
                continue
            walls += wall
            posts += post
            near += [b] if wall else []
            assert any(abs(bottom - t) <= PLACE_CLEARANCE + 1e-5 for t in tops)   # standing on something, or the floor
            for o in boxes:
                (ox, oy, oz), (ohx, ohy, ohz) = o.pose.position, o.half_extents
                apart = max(abs(ox - x) - ohx - hx, abs(oy - y) - ohy - hy)
                assert apart >= 0.001 - 1e-6 or oz - ohz >= top - 1e-5 or oz + ohz <= bottom + 1e-5, (i, b.name, o.name)
        t = target.pose.position
        slots += len(near) == 2 and len({round(abs(w.pose.position[0] - t[0]) > abs(w.pose.position[1] - t[1]))
                                          for w in near}) == 1
    assert walls > 50 and posts > 60 and slots > 10, (walls, posts, slots)


def test_walls_on_a_board_overhead_stand_on_it_beside_the_target(defaults):
    s, setup = defaults
    loaded = {**s, "overhead_fraction": 1.0, "board_wall_fraction": 1.0}
    on_boards = 0
    for i in range(300):
        scene = sample_scene(np.random.default_rng(i), loaded, setup)
        t = scene.body("target")
        top = t.pose.position[2] + t.half_extents[2]
        statics = [b for b in scene.bodies if not b.movable and b.name not in ("mount", "table")]
        boards = [b for b in statics if b.pose.position[2] - b.half_extents[2] > top
                  and min(b.half_extents[:2]) >= s["shelf_size"][0] / 2 - 1e-6]
        for w in statics:
            (x, y, z), (hx, hy, hz) = w.pose.position, w.half_extents
            if min(hx, hy) > s["wall_thickness"][1] / 2 + 1e-6:
                continue
            board = next((b for b in boards if abs(z - hz - (b.pose.position[2] + b.half_extents[2])) <= PLACE_CLEARANCE + 1e-5
                          and b is not w), None)
            if board is None:
                continue
            on_boards += 1
            (bx, by, _), (bhx, bhy, _) = board.pose.position, board.half_extents
            assert abs(x - bx) + hx <= bhx + 1e-6 and abs(y - by) + hy <= bhy + 1e-6, (i, w.name)   # on it
            # beside the target seen from above, not over it
            tx, ty, _ = t.pose.position
            assert max(abs(x - tx) - hx - t.half_extents[0], abs(y - ty) - hy - t.half_extents[1]) > 0, (i, w.name)
    assert on_boards > 100, on_boards
    # with the share 0 nothing is drawn for it: the scenes are those of the sampler before it
    plain = {**s, "overhead_fraction": 1.0}
    for i in range(50):
        a = scene_arrays(sample_scene(np.random.default_rng(i), plain, setup))
        b = scene_arrays(sample_scene(np.random.default_rng(i), {**plain, "board_wall_fraction": 0.0}, setup))
        assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_without_walls_and_posts_a_seed_gives_the_earlier_samplers_scenes(defaults):
    import hashlib

    s, setup = defaults
    off = {**s, "wall_fraction": 0.0, "post_fraction": 0.0}
    h = hashlib.sha256()
    for i in range(200):
        boxes, roles = scene_arrays(sample_scene(np.random.default_rng(i), off, setup))
        assert not roles[14:].any()                                     # the earlier sampler's 14 rows
        h.update(boxes[:14].tobytes())
        h.update(roles[:14].tobytes())
    # the first 200 scenes of tampkit's sampler before walls and posts (commit b997a9d)
    assert h.hexdigest() == "fd7c83843833d4dea7b30c0168a05d8e3351652b442281de5c485cdfd123aa81"


def test_sampler_respects_its_ranges(defaults):
    s, setup = defaults
    base = setup.robot.base_pose.position
    counts, close = [0] * 10, 0
    kinds = {"shelf": 0, "tower": 0, "overhead": 0, "overlap": 0, "corners": 0}
    for i in range(400):
        scene = sample_scene(np.random.default_rng(i), s, setup)
        boxes, roles = scene_arrays(scene)
        t = boxes[roles == TARGET][0]
        table = boxes[roles == SUPPORT][0]
        top = table[2] + table[5]
        assert s["target_xy"][0] - 1e-6 <= t[0] - base[0] <= s["target_xy"][1] + 1e-6
        assert s["target_xy"][0] - 1e-6 <= t[1] - base[1] <= s["target_xy"][1] + 1e-6
        assert s["support_height"][0] - 1e-6 <= top - base[2] <= s["support_height"][1] + 1e-6
        for v in 2 * t[3:5]:
            assert s["target_size"][0] - 1e-6 <= v <= s["target_size"][1] + 1e-6
        assert s["target_height"][0] - 1e-6 <= 2 * t[5] <= s["target_height"][1] + 1e-6
        # the target stands on the support, inside the desk window around its centre, or on a box on it
        assert abs(t[0] - table[0]) + t[3] <= min(table[3], s["desk_window"][0] / 2) + 1e-6
        assert abs(t[1] - table[1]) + t[4] <= min(table[4], s["desk_window"][1] / 2) + 1e-6
        ns = boxes[roles == NEIGHBOUR]
        under = [n for n in ns if abs(n[2] + n[5] + PLACE_CLEARANCE - (t[2] - t[5])) < 1e-6
                 and abs(n[0] - t[0]) <= n[3] - t[3] + 1e-6 and abs(n[1] - t[1]) <= n[4] - t[4] + 1e-6]
        if under:
            kinds["tower"] += 1
            assert abs(under[0][2] - under[0][5] - top - PLACE_CLEARANCE) < 1e-6
        else:
            assert abs(t[2] - t[5] - top - PLACE_CLEARANCE) < 1e-6
        kinds["shelf"] += table[5] * 2 <= s["shelf_thickness"][1] + 1e-6
        statics = boxes[roles == 1]
        kinds["overhead"] += any(b[2] - b[5] > t[2] + t[5] for b in statics)
        beside = [n for n in ns if not any(n is u for u in under)]
        counts[len(beside)] += 1
        for n in beside:
            assert abs(n[0] - t[0]) + n[3] <= s["window"] / 2 + 1e-6 and abs(n[1] - t[1]) + n[4] <= s["window"] / 2 + 1e-6
            assert abs(n[0] - table[0]) + n[3] <= table[3] + 1e-6 and abs(n[1] - table[1]) + n[4] <= table[4] + 1e-6
            assert abs(n[2] - n[5] - top - PLACE_CLEARANCE) < 1e-6         # standing on the support
            assert s["neighbour_height"][0] - 1e-6 <= 2 * n[5] <= s["neighbour_height"][1] + 1e-6
            gx, gy = abs(n[0] - t[0]) - n[3] - t[3], abs(n[1] - t[1]) - n[4] - t[4]
            gap = max(gx, gy)
            if gap < 0:
                kinds["overlap"] += 1                                   # a placing pose on another box
                continue
            assert gap >= 0.001 - 1e-6                                    # else never touching
            close += gap < 0.01
            kinds["corners"] += gx > 0 and gy > 0 and min(gx, gy) < 0.01
    assert all(c > 15 for c in counts[:9])       # 0 to 8 neighbours all occur
    assert close > 100                           # the critical cases: gaps of a few millimetres
    assert all(v > 10 for v in kinds.values()), kinds


def test_sampled_scenes_are_ordinary_scenes(defaults, tmp_path):
    from tampkit.world.scene import scene_yaml

    s, setup = defaults
    scene = sample_scene(np.random.default_rng(3), s, setup)
    (tmp_path / "scene.yaml").write_text(scene_yaml(scene))
    back = load_scene(tmp_path / "scene.yaml")
    assert back.bodies == scene.bodies and back.robot == scene.robot and back.bindings == scene.bindings


def test_bad_sampler_settings_name_the_key(tampkit_cli, tmp_path):
    r = tampkit_cli("run", "+experiment=make_dataset", "dataset.sampler.target_size=[0.05,0.03]",
                    f"dataset.path={tmp_path / 'x'}", f"hydra.run.dir={tmp_path / 'run'}")
    assert r.returncode == 2 and "dataset.sampler.target_size" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x" / "manifest.json").exists()


# -- labels --------------------------------------------------------------------------------------


def _scene(setup, target, neighbours=(), table=(0.5, 0.0, 0.3, 0.25, 0.45, 0.3)):
    """A scene from (x, y, full sizes) of the target and the neighbours on a table (x, y, z, half extents)."""
    top = table[2] + table[5]
    rows = [(SUPPORT, (*table, 0.0))]
    for role, (x, y, sx, sy, sz) in [(TARGET, target), *((NEIGHBOUR, n) for n in neighbours)]:
        rows.append((role, (x, y, top + sz / 2 + PLACE_CLEARANCE, sx / 2, sy / 2, sz / 2, 0.0)))
    m = setup.mount_half_extents
    rows.insert(0, (1, (0.0, 0.0, m[2], *m, 0.0)))
    return scene_from_rows(rows, setup)


def test_label_sanity(defaults):
    _, setup = defaults
    lab = Labeller(setup)
    try:
        far = lab.label(_scene(setup, (2.5, 0.0, 0.05, 0.05, 0.1), table=(2.5, 0.0, 0.3, 0.25, 0.45, 0.3)), 1)
        assert not any(far.feasible) and all(FAILURES[f] == "reach" for f in far.failures)
        free = lab.label(_scene(setup, (0.5, 0.0, 0.05, 0.05, 0.1)), 1)
        assert free.feasible[4]                                   # +z
        # hemmed in on all four sides by taller boxes 5 mm away
        g = 0.005 + 0.05
        walls = [(0.5 + g, 0.0, 0.05, 0.05, 0.2), (0.5 - g, 0.0, 0.05, 0.05, 0.2),
                 (0.5, g, 0.05, 0.05, 0.2), (0.5, -g, 0.05, 0.05, 0.2)]
        boxed = lab.label(_scene(setup, (0.5, 0.0, 0.05, 0.05, 0.1), walls), 1)
        assert not boxed.feasible[4] and FAILURES[boxed.failures[4]] in ("collision", "approach")
        assert boxed.hits[4] & 2                                  # the neighbours were hit
    finally:
        lab.close()


# -- images --------------------------------------------------------------------------------------


def _near(a, b, tol):
    """Pixels of a whose value appears within tol in b's 3x3 neighbourhood."""
    h, w = a.shape
    pad = np.pad(b, 1, constant_values=np.nan)
    best = np.full(a.shape, np.inf)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            best = np.fmin(best, np.abs(a - pad[1 + di:1 + di + h, 1 + dj:1 + dj + w]))
    return best <= tol


def _edge_range(a, tol):
    """Per pixel, the (min, max) of a's 3x3 neighbourhood."""
    h, w = a.shape
    lo = np.pad(a, 1, constant_values=np.inf)
    hi = np.pad(a, 1, constant_values=-np.inf)
    mn = np.full(a.shape, np.inf)
    mx = np.full(a.shape, -np.inf)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            mn = np.minimum(mn, lo[1 + di:1 + di + h, 1 + dj:1 + dj + w])
            mx = np.maximum(mx, hi[1 + di:1 + di + h, 1 + dj:1 + dj + w])
    return mn - tol, mx + tol


def test_analytic_and_pybullet_renderers_agree(defaults):
    """Equal to 2 mm everywhere but at edges, where they differ by at most one pixel."""
    s, setup = defaults
    views = [scene_arrays(sample_scene(np.random.default_rng(100 + i), s, setup)) for i in range(12)]
    # a turned neighbour and a turned target too
    b, r = views[0]
    b = b.copy()
    b[2, 6], b[3, 6] = 0.4, -0.9
    views.append((b, r))
    tol = 0.002
    with images.BulletRenderer() as cam:
        for boxes, roles in views:
            for spec in (images.OBJECT_IMAGE, images.DESK_IMAGE, images.WIDE_DESK_IMAGE):
                planes = images.render(boxes, roles, spec, channels_last=False)
                a = images.render(boxes, roles, spec)
                assert planes.flags.c_contiguous and np.array_equal(planes, a)     # one image, two layouts
                a = a * spec.height_scale
                p = cam.render(boxes, roles, spec) * spec.height_scale
                assert a.shape == p.shape == (2, spec.pixels[1], spec.pixels[0])
                for c in range(2):
                    bad = np.abs(a[c] - p[c]) > tol
                    shifted = _near(a[c], p[c], tol) | _near(p[c], a[c], tol)
                    lo, hi = _edge_range(a[c], tol)
                    between = (p[c] >= lo) & (p[c] <= hi) & (hi - lo > 2 * tol + 1e-9)   # a side face at an edge
                    assert not (bad & ~shifted & ~between).any(), (spec.name, c)
                    assert bad.mean() < 0.05
                    assert np.abs(a[c] - p[c])[~bad].max() < 1e-4      # heights agree to 0.1 mm


def _per_pixel(boxes, roles, spec):
    """The image by its definition, pixel by pixel: the top-most box over each pixel centre, per channel."""
    cols, rows = spec.pixels
    t = int(np.flatnonzero(roles == TARGET)[0])
    cx, cy = images.window_centre(boxes, roles, spec)
    xs = cx - spec.size[0] / 2 + (np.arange(cols) + 0.5) * spec.size[0] / cols
    ys = cy - spec.size[1] / 2 + (np.arange(rows) + 0.5) * spec.size[1] / rows
    floor = -spec.floor_clip / spec.height_scale
    img = np.stack([np.zeros((rows, cols)), np.full((rows, cols), floor)])
    ref = boxes[t, 2] - boxes[t, 5]
    for k, (b, r) in enumerate(zip(boxes, roles)):
        if r == 0:
            continue
        c, s = np.cos(b[6]), np.sin(b[6])
        dx, dy = xs[None, :] - b[0], ys[:, None] - b[1]
        inside = (np.abs(c * dx + s * dy) <= b[3] + 1e-9) & (np.abs(-s * dx + c * dy) <= b[4] + 1e-9)
        ch = 0 if k == t else 1
        img[ch][inside] = np.maximum(img[ch][inside], max((b[2] + b[5] - ref) / spec.height_scale, floor))
    return img


def test_a_batch_of_views_is_painted_as_each_view_by_its_definition():
    """render gives every view of a batch what a per-pixel test of every box gives, turned boxes too."""
    rng = np.random.default_rng(7)
    n, k = 40, 8
    boxes = np.zeros((n, k, 7))
    boxes[:, :, 0:2] = rng.uniform(-0.4, 0.4, (n, k, 2))
    boxes[:, :, 2] = rng.uniform(0.6, 0.9, (n, k))
    boxes[:, :, 3:6] = rng.uniform(0.01, 0.2, (n, k, 3))
    boxes[:, :, 6] = np.where(rng.random((n, k)) < 0.25, rng.uniform(-3.0, 3.0, (n, k)), 0.0)
    roles = rng.choice([0, 1, 2, NEIGHBOUR], (n, k)).astype(np.int8)
    roles[:, 0] = TARGET
    for spec in (images.OBJECT_IMAGE, images.COARSE_OBJECT_IMAGE, images.DESK_IMAGE):
        batch = images.render(boxes, roles, spec, channels_last=False)
        for v in range(n):
            want = _per_pixel(boxes[v], roles[v], spec)
            # a pixel centre within 1e-9 m of an edge may fall either way: none does in these draws
            assert np.array_equal(batch[v], want.astype(np.float32)), (spec.name, v)
            assert np.array_equal(images.render(boxes[v], roles[v], spec), batch[v])


def test_image_conventions(defaults):
    _, setup = defaults
    scene = _scene(setup, (0.5, 0.0, 0.05, 0.05, 0.1), [(0.5 + 0.1, 0.0, 0.05, 0.05, 0.2)])
    boxes, roles = scene_arrays(scene)
    img = images.render(boxes, roles)
    assert img.shape == (2, 100, 100) and img.dtype == np.float32
    scale = images.OBJECT_IMAGE.height_scale
    # the target at the centre, 0.1 m tall; the neighbour 0.1 m towards +x (column 70), 0.2 m tall
    assert abs(img[0, 50, 50] * scale - 0.1) < 1e-5 and img[0, 50, 80] == 0
    assert abs(img[1, 50, 70] * scale - 0.2) < 1e-5
    assert abs(img[1, 50, 50] * scale + PLACE_CLEARANCE) < 1e-5         # the table under the target
    f = images.features(boxes, roles, setup.robot.base_pose)
    assert np.allclose(f, [0.5, 0.0, 0.6 + PLACE_CLEARANCE - 0.6], atol=1e-5)
    # a place query's view: the held body at its placing pose, with the scene's other bodies
    from tampkit.world.pose import Pose

    b2, r2 = images.view_of_scene(scene, "target", Pose((0.3, 0.2, 0.65 + PLACE_CLEARANCE)))
    assert np.allclose(images.features(b2, r2, setup.robot.base_pose)[:2], [0.3, 0.2])
    assert (r2 == SUPPORT).sum() == 1


def test_analytic_renderer_is_far_faster(defaults):
    s, setup = defaults
    boxes, roles = scene_arrays(sample_scene(np.random.default_rng(5), s, setup))
    images.render(boxes, roles)
    t = time.perf_counter()
    for _ in range(50):
        images.render(boxes, roles)
    analytic = (time.perf_counter() - t) / 50
    with images.BulletRenderer() as cam:
        cam.render(boxes, roles)
        t = time.perf_counter()
        for _ in range(10):
            cam.render(boxes, roles)
        camera = (time.perf_counter() - t) / 10
    assert camera > 5 * analytic         # the benchmark measures the real ratio; this only catches a collapse


# -- storage -------------------------------------------------------------------------------------


def test_manifest_and_checksums(small):
    folder, manifest = small
    m = json.loads((folder / "manifest.json").read_text())
    assert m == manifest
    for key in ("size", "seed", "config", "feasible_rate", "shards", "tampkit_version"):
        assert key in m
    assert m["size"] == SIZE and m["seed"] == 7 and len(m["feasible_rate"]) == 5
    assert set(m["config"]) == {"robot", "sampler", "motion"}
    assert [s["first"] for s in m["shards"]] == [0, 8, 16]
    data = ds.FeasibilityDataset.open(folder)
    for sh in m["shards"]:
        assert ds.sha256((folder / sh["file"]).read_bytes()) == sh["sha256"]
    for k, d in enumerate(m["directions"]):
        assert m["feasible_rate"][d] == data.arrays["feasible"][:, k].mean()
    assert ds.verify(folder) == []
    assert data.nbytes / len(data) < 600          # bytes per scene in memory: images are rendered, not stored
    # each scene's seed is a function of (dataset seed, index)
    assert list(data.arrays["seed"][:3]) == [scene_seed(7, i) for i in range(3)]


def test_labels_reproduce_from_the_exported_pack(small, tmp_path, tampkit_cli):
    from tampkit.feasibility.export import export_pack
    from tampkit.feasibility.motion import MotionChecker
    from tampkit.feasibility.protocol import CheckerContext, FeasibilityQuery, WorldState
    from tampkit.world.scene import DIRECTIONS

    folder, _ = small
    data = ds.FeasibilityDataset.open(folder)
    a = data.arrays
    for i in range(0, SIZE, 3):
        pack = export_pack(data.scene(i), tmp_path / f"p{i}", seed=int(a["seed"][i]), index=i, source=str(folder))
        scene = load_scene(pack / "scene.yaml")
        mc = MotionChecker(CheckerContext(scene, {}, int(a["seed"][i])))
        try:
            st = WorldState({b.name: b.pose for b in scene.movable}, scene.robot.initial_configuration)
            for k, d in enumerate(DIRECTIONS):
                r = mc.check(FeasibilityQuery("pick", "target", d, scene.body("target").pose, st))
                assert r.feasible == bool(a["feasible"][i, k]), (i, d, r.reason)
        finally:
            mc.close()
    # and with the command itself
    i = int(np.argmax(a["feasible"].any(axis=1))) if a["feasible"].any() else 0
    r = tampkit_cli("dataset", "show", str(folder), str(i), "--png", str(tmp_path / "s.png"),
                    "--pack", str(tmp_path / "pack"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "s.png").stat().st_size > 10_000
    k = int(np.argmax(a["feasible"][i]))
    obj = {"+x": "px", "-x": "nx", "+y": "py", "-y": "ny", "+z": "pz"}[DIRECTIONS[k]]
    r = tampkit_cli("check", str(tmp_path / "pack"), f"(pick-up target spot_0_0 {obj})", f"seed={a['seed'][i]}")
    assert r.returncode == (0 if a["feasible"][i, k] else 1), r.stdout + r.stderr


def test_corrupted_shard_is_detected(small, tmp_path, tampkit_cli):
    import shutil

    folder, _ = small
    bad = tmp_path / "bad"
    shutil.copytree(folder, bad)
    assert tampkit_cli("dataset", "verify", str(bad)).returncode == 0
    shard = bad / "shards" / "shard-00001.npz"
    data = bytearray(shard.read_bytes())
    data[len(data) // 2] ^= 0xFF
    shard.write_bytes(bytes(data))
    r = tampkit_cli("dataset", "verify", str(bad))
    assert r.returncode == 2 and "shard-00001.npz" in r.stderr and "checksum" in r.stderr
    assert "Traceback" not in r.stderr
    # training and evaluation refuse it too
    with pytest.raises(Exception, match="checksum"):
        ds.FeasibilityDataset.open(bad)
    # a consistent but forged shard (checksum updated) is caught by its contents
    arrays = ds.read_shard(folder / "shards" / "shard-00001.npz")
    arrays["failure"][0] = (arrays["failure"][0] + 1) % 3
    blob = ds.shard_bytes(arrays)
    shard.write_bytes(blob)
    m = json.loads((bad / "manifest.json").read_text())
    m["shards"][1]["sha256"] = ds.sha256(blob)
    (bad / "manifest.json").write_text(json.dumps(m))
    r = tampkit_cli("dataset", "verify", str(bad))
    assert r.returncode == 2 and "shard-00001.npz" in r.stderr and "Traceback" not in r.stderr
    (bad / "manifest.json").write_text("{not json")
    r = tampkit_cli("dataset", "info", str(bad))
    assert r.returncode == 2 and "manifest.json" in r.stderr and "Traceback" not in r.stderr
    r = tampkit_cli("dataset", "info", str(tmp_path / "nowhere"))
    assert r.returncode == 2 and "not found" in r.stderr


def test_info_and_show(small, tampkit_cli):
    folder, _ = small
    r = tampkit_cli("dataset", "info", str(folder))
    assert r.returncode == 0 and "+z" in r.stdout and "paper" in r.stdout and "reach" in r.stdout
    r = tampkit_cli("dataset", "show", str(folder), "99")
    assert r.returncode == 2 and "INDEX" in r.stderr


# -- generation: determinism, resume, refusal, cluster jobs ---------------------------------------


def test_same_seed_same_bytes_whatever_the_workers(small, tmp_path):
    folder, manifest = small
    d, m = _settings(f"dataset.size={SIZE}", f"dataset.shard_size={SHARD}", "dataset.seed=7")
    two = generate(plan_from_settings(d, m), tmp_path / "two", workers=2)
    assert [s["sha256"] for s in two["shards"]] == [s["sha256"] for s in manifest["shards"]]
    d, m = _settings(f"dataset.size={SHARD}", f"dataset.shard_size={SHARD}", "dataset.seed=8")
    other = generate(plan_from_settings(d, m), tmp_path / "other", workers=1)
    assert other["shards"][0]["sha256"] != manifest["shards"][0]["sha256"]


def test_a_killed_run_resumes(small, tmp_path):
    folder, manifest = small
    out = tmp_path / "ds"
    cmd = [sys.executable, "-m", "tampkit", "run", "+experiment=make_dataset", f"dataset.size={SIZE}",
           f"dataset.shard_size={SHARD}", "dataset.seed=7", "dataset.workers=1", f"dataset.path={out}",
           f"hydra.run.dir={tmp_path / 'run'}"]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 120
    while not (out / "shards" / "shard-00000.npz").exists() and time.time() < deadline and p.poll() is None:
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    assert not (out / "manifest.json").exists()
    done = sorted(x.name for x in (out / "shards").glob("shard-*.npz"))
    assert done and len(done) < 3
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    resumed = json.loads((out / "manifest.json").read_text())
    assert [s["sha256"] for s in resumed["shards"]] == [s["sha256"] for s in manifest["shards"]]
    assert not list((out / "shards").glob(".*.tmp"))


def test_a_folder_with_other_settings_is_refused(small, tampkit_cli, tmp_path):
    folder, _ = small
    r = tampkit_cli("run", "+experiment=make_dataset", f"dataset.size={SIZE}", f"dataset.shard_size={SHARD}",
                    "dataset.seed=9", f"dataset.path={folder}", f"hydra.run.dir={tmp_path / 'run'}")
    assert r.returncode == 2 and "other settings" in r.stderr and "dataset.seed" in r.stderr


def test_cluster_parts_with_submitit_local(small, tampkit_cli, tmp_path):
    """Two jobs (Hydra multirun, submitit's local executor), each its share of the shards; the manifest is whole."""
    folder, manifest = small
    out = tmp_path / "ds"
    r = tampkit_cli("run", "-m", "+experiment=make_dataset", f"dataset.size={SIZE}", f"dataset.shard_size={SHARD}",
                    "dataset.seed=7", "dataset.workers=1", "dataset.parts=2", "dataset.part=0,1",
                    f"dataset.path={out}", "hydra/launcher=submitit_local", f"hydra.sweep.dir={tmp_path / 'sweep'}",
                    timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    m = ds.read_manifest(out)
    assert [s["sha256"] for s in m["shards"]] == [s["sha256"] for s in manifest["shards"]]
    assert ds.verify(out) == []
