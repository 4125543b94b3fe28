"""Datasets that cannot be forged or made to exhaust memory; signals during generation; learning settings."""

from __future__ import annotations

import copy
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import tracemalloc
import zipfile

import numpy as np
import pytest

from tampkit import config
from tampkit.errors import InputError
from tampkit.feasibility import dataset as ds
from tampkit.feasibility.generate import generate, plan_from_settings
from tampkit.feasibility.training import check_settings
from tampkit.plugins.manager import registry

SIZE, SHARD = 8, 4


def _plan(*overrides):
    cfg = config.compose(["+experiment=make_dataset", *overrides], registry())   # dataset.*: an experiment's
    return plan_from_settings(config.plain(cfg.dataset), (config.plain(cfg.checkers) or {}).get("motion", {}))


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    """Two 8-scene datasets of seeds 7 and 8 (2 shards each), made in this process."""
    root = tmp_path_factory.mktemp("bounds")
    out = {}
    for seed in (7, 8):
        plan = _plan(f"dataset.size={SIZE}", f"dataset.shard_size={SHARD}", f"dataset.seed={seed}")
        generate(plan, root / f"s{seed}", workers=1)
        out[seed] = (root / f"s{seed}", plan)
    return out


def _copy(src, dst):
    shutil.copytree(src, dst)
    return dst


def _manifest(folder):
    return json.loads((folder / "manifest.json").read_text())


def _write_manifest(folder, m):
    (folder / "manifest.json").write_text(json.dumps(m))


# -- bounds on the settings ----------------------------------------------------------------------


def test_huge_sizes_are_refused_up_front(tmp_path, tampkit_cli):
    for overrides, key in (([f"dataset.size={10 ** 15}"], "dataset.size"),
                           (["dataset.size=10000000", "dataset.shard_size=1"], "dataset.shard_size"),
                           ([f"dataset.shard_size={10 ** 7}"], "dataset.shard_size")):
        with pytest.raises(InputError, match=key) as exc:
            _plan(*overrides)
        assert "maximum" in str(exc.value)
    out = tmp_path / "ds"
    t = time.monotonic()
    r = tampkit_cli("run", "+experiment=make_dataset", f"dataset.size={10 ** 15}", f"dataset.path={out}",
                    f"hydra.run.dir={tmp_path / 'run'}")
    assert r.returncode == 2 and "dataset.size" in r.stderr and "memory" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and time.monotonic() - t < 60
    assert not out.exists()


def test_a_failed_generation_leaves_no_claim(tmp_path):
    plan = _plan("dataset.size=4", "dataset.shard_size=2", "dataset.seed=3")
    out = tmp_path / "ds"

    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        generate(plan, out, workers=1, progress=stop)
    assert not out.exists()          # generation.json, shards/ and the folder it made are gone
    # another dataset may now use the folder
    other = _plan("dataset.size=2", "dataset.shard_size=2", "dataset.seed=4")
    assert generate(other, out, workers=1)["seed"] == 4


# -- forged datasets -----------------------------------------------------------------------------


def test_a_shard_of_another_dataset_is_refused(two, tmp_path):
    (a, plan_a), (b, _) = two[7], two[8]
    bad = _copy(a, tmp_path / "bad")
    for ext in (".npz", ".json"):
        shutil.copyfile(b / f"shards/shard-00001{ext}", bad / f"shards/shard-00001{ext}")
    problems = ds.verify(bad)
    assert len(problems) == 1 and "shard-00001.npz" in problems[0] and "checksum" in problems[0]
    m = _manifest(bad)
    m["shards"][1]["sha256"] = _manifest(b)["shards"][1]["sha256"]       # the forger updates the checksum
    _write_manifest(bad, m)
    problems = ds.verify(bad)
    assert len(problems) == 1 and "another dataset" in problems[0] and "shard-00001.npz" in problems[0]
    with pytest.raises(InputError, match="another dataset"):
        ds.FeasibilityDataset.open(bad)
    # without its settings record (as an older tampkit wrote it), the scene seeds give it away
    arrays = ds.read_shard(b / "shards/shard-00001.npz", SHARD)
    blob = ds.shard_bytes(arrays)
    (bad / "shards/shard-00001.npz").write_bytes(blob)
    m["shards"][1]["sha256"] = ds.sha256(blob)
    _write_manifest(bad, m)
    assert "records no settings" in ds.verify(bad)[0]
    del m["settings_sha256"]        # as version 1 wrote it (its shapes kept: this sampler's body rows)
    m["format_version"] = 1
    _write_manifest(bad, m)
    problems = ds.verify(bad)
    assert len(problems) == 1 and "seed" in problems[0] and "another dataset" in problems[0]


def test_a_resume_remakes_a_shard_of_another_dataset(two, tmp_path):
    (a, plan_a), (b, _) = two[7], two[8]
    part = _copy(a, tmp_path / "part")
    (part / "manifest.json").unlink()
    for ext in (".npz", ".json"):
        shutil.copyfile(b / f"shards/shard-00001{ext}", part / f"shards/shard-00001{ext}")
    notes = []
    m = generate(plan_a, part, workers=1, note=notes.append)
    assert [s["sha256"] for s in m["shards"]] == [s["sha256"] for s in _manifest(a)["shards"]]
    assert len(notes) == 1 and "shard-00001.npz" in notes[0] and "other settings" in notes[0]
    assert ds.verify(part) == []


def test_a_resume_keeps_the_shards_of_an_older_tampkit(two, tmp_path):
    """Shards written before shards recorded their settings are checked by their seeds, kept and upgraded."""
    a, plan_a = two[7]
    old = _copy(a, tmp_path / "old")
    (old / "manifest.json").unlink()
    seconds = []
    for i in range(2):
        npz, js = old / f"shards/shard-0000{i}.npz", old / f"shards/shard-0000{i}.json"
        blob = ds.shard_bytes(ds.read_shard(npz, SHARD))           # no settings record
        npz.write_bytes(blob)
        summary = json.loads(js.read_text())
        summary.pop("settings_sha256")
        summary["sha256"] = ds.sha256(blob)
        js.write_text(json.dumps(summary))
        seconds.append(summary["seconds"])
    m = generate(plan_a, old, workers=1)
    assert [s["sha256"] for s in m["shards"]] == [s["sha256"] for s in _manifest(a)["shards"]]
    assert [json.loads((old / f"shards/shard-0000{i}.json").read_text())["seconds"] for i in range(2)] == seconds
    assert ds.verify(old) == []


@pytest.mark.parametrize("edit", ["config.robot.base_position", "seed", "config.sampler.window",
                                  "config.motion.planning_checks"])
def test_an_edited_manifest_fails_verify(two, tmp_path, edit):
    bad = _copy(two[7][0], tmp_path / "bad")
    m = _manifest(bad)
    node, *path = edit.split(".")
    if not path:
        m[node] += 1
    else:
        target = m[node]
        for k in path[:-1]:
            target = target[k]
        v = target[path[-1]]
        target[path[-1]] = [x + 0.01 for x in v] if isinstance(v, list) else v + 1
    _write_manifest(bad, m)
    problems = ds.verify(bad)
    assert len(problems) == 1 and "settings_sha256" in problems[0] and "edited" in problems[0], problems


def _bomb(path, rows, bodies):
    """A shard whose boxes array declares rows x bodies x 7 float32 zeros (compressed to little)."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        good = ds.read_shard(path.with_name("orig.npz"), SHARD)
        zf.comment = zipfile.ZipFile(path.with_name("orig.npz")).comment     # the settings it claims
        for name in ds.ARRAYS:
            if name != "boxes":
                buf = io.BytesIO()
                np.lib.format.write_array(buf, good[name])
                zf.writestr(f"{name}.npy", buf.getvalue())
                continue
            with zf.open("boxes.npy", "w", force_zip64=True) as f:
                header = {"descr": "<f4", "fortran_order": False, "shape": (rows, bodies, 7)}
                np.lib.format.write_array_header_1_0(f, header)
                chunk = bytes(1 << 20)
                left = rows * bodies * 7 * 4
                while left:
                    f.write(chunk[:min(left, len(chunk))])
                    left -= min(left, len(chunk))
    return path.read_bytes()


def test_arrays_declaring_huge_sizes_are_not_read(two, tmp_path):
    bad = _copy(two[7][0], tmp_path / "bad")
    shard = bad / "shards/shard-00000.npz"
    shutil.copyfile(shard, shard.with_name("orig.npz"))
    m = _manifest(bad)
    # a file too big for its scenes is not read at all; a small one is refused by its array headers
    for rows, bodies, word in ((2_000_000, 6, "more than"), (100_000, 6, "declares"), (SHARD, 600, "declares")):
        blob = _bomb(shard, rows, bodies)
        assert len(blob) < 2_000_000
        m["shards"][0]["sha256"] = ds.sha256(blob)
        _write_manifest(bad, m)
        tracemalloc.start()
        problems = ds.verify(bad)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert len(problems) == 1 and word in problems[0] and "shard-00000.npz" in problems[0], problems
        assert peak < 20_000_000, peak
    # a file larger than its scenes can take is not even read
    shard.write_bytes(shard.with_name("orig.npz").read_bytes() + bytes(200_000))
    assert "more than" in ds.verify(bad)[0]


def _leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list) and node and isinstance(node[0], (dict, list)):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))
    if path:
        yield path


def test_wrong_typed_manifest_values_are_bad_input(two, tmp_path):
    """Every key of the manifest, replaced by values of the wrong kind: an InputError, never another exception."""
    folder = _copy(two[7][0], tmp_path / "ds")
    good = _manifest(folder)
    harmless = {"arrays", "tampkit_version", "codes", "bits"}
    checked = 0
    for path in list(_leaves(good)):
        for value in ("x", None, [], {}, True, -1, 1e300, [1] * 3):
            m = copy.deepcopy(good)
            node = m
            for k in path[:-1]:
                node = node[k]
            if node[path[-1]] == value:
                continue
            node[path[-1]] = value
            _write_manifest(folder, m)
            problems = ds.verify(folder)
            try:
                ds.info_text(folder)
                ds.FeasibilityDataset.open(folder)
                opened = True
            except InputError:
                opened = False
            if not set(map(str, path)) & harmless and path[0] not in ("generation", "failures", "hits", "neighbours"):
                assert problems and not opened, (path, value)
            checked += 1
    assert checked > 300


# -- outputs that would change the dataset -------------------------------------------------------


def test_train_output_inside_the_dataset_is_refused(two, tmp_path, tampkit_cli):
    from types import SimpleNamespace

    from tampkit.experiments.learning import checkpoint_path
    from tampkit.feasibility.models import NFC

    folder = two[7][0]
    before = (folder / "manifest.json").read_bytes()
    r = tampkit_cli("run", "+experiment=train_nfc", f"dataset.path={folder}", f"train.output={folder / 'manifest.json'}",
                    "train.epochs=1", f"hydra.run.dir={tmp_path / 'run'}")
    assert r.returncode == 2 and "train.output" in r.stderr and "dataset" in r.stderr, r.stderr[-800:]
    assert "Traceback" not in r.stderr
    assert (folder / "manifest.json").read_bytes() == before
    ctx = SimpleNamespace(out_dir=tmp_path / "run")
    for out in (folder / "shards" / "nfc.safetensors", folder, folder / ".." / folder.name / "x.safetensors",
                tmp_path / "run", tmp_path / "notes.txt"):
        (tmp_path / "notes.txt").write_text("mine")
        with pytest.raises(InputError, match="train.output"):
            checkpoint_path(ctx, {"output": str(out)}, NFC, folder)
    assert checkpoint_path(ctx, {"output": None}, NFC, folder) == tmp_path / "run" / "nfc.safetensors"


def test_dataset_show_keeps_an_existing_pack(two, tmp_path):
    from tampkit.cli import main

    folder, pack = two[7][0], tmp_path / "pack"
    assert main(["dataset", "show", str(folder), "0", "--pack", str(pack)]) == 0
    (pack / "scene.yaml").write_text("edited")
    assert main(["dataset", "show", str(folder), "1", "--pack", str(pack)]) == 2
    assert (pack / "scene.yaml").read_text() == "edited"
    assert main(["dataset", "show", str(folder), "1", "--pack", str(pack), "--overwrite"]) == 0
    assert (pack / "scene.yaml").read_text() != "edited"
    (pack / "notes.txt").write_text("mine")             # a folder with other files is never written into
    assert main(["dataset", "show", str(folder), "1", "--pack", str(pack), "--overwrite"]) == 2
    assert main(["dataset", "show", str(folder), "1", "--pack", str(folder / "shards")]) == 2


# -- signals -------------------------------------------------------------------------------------


def _group_pids(pgid):
    out = subprocess.run(["ps", "-eo", "pid=,pgid="], capture_output=True, text=True).stdout.split()
    return [int(p) for p, g in zip(out[::2], out[1::2]) if int(g) == pgid]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_make_dataset_with_two_workers_stops_on_a_signal(tmp_path, sig):
    out = tmp_path / "ds"
    cmd = [sys.executable, "-m", "tampkit", "run", "+experiment=make_dataset", "dataset.size=200",
           "dataset.shard_size=2", "dataset.workers=2", f"dataset.path={out}", f"hydra.run.dir={tmp_path / 'run'}"]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.time() + 240
        while not list((out / "shards").glob("shard-*.npz")) and time.time() < deadline and p.poll() is None:
            time.sleep(0.05)
        assert p.poll() is None, p.stderr.read().decode()[-2000:]
        os.kill(p.pid, sig)
        t = time.monotonic()
        err = p.communicate(timeout=30)[1].decode()
        stopped = time.monotonic() - t
        if sig == signal.SIGTERM:
            assert p.returncode == 130 and "interrupted" in err and "Traceback" not in err, err[-2000:]
            assert stopped < 3.0, stopped
        time.sleep(2.0 if sig == signal.SIGKILL else 0.2)
        assert _group_pids(p.pid) == []      # no worker, no resource tracker left behind
    finally:
        for pid in _group_pids(p.pid):
            os.kill(pid, signal.SIGKILL)
    kept = sorted(x.name for x in (out / "shards").glob("shard-*.npz"))
    assert kept and len(kept) < 100 and not (out / "manifest.json").exists()
    assert not list((out / "shards").glob(".*.tmp")) or sig == signal.SIGKILL


def test_a_signal_during_shutdown_is_no_traceback(tmp_path):
    """SIGTERM while Python runs its exit handlers (as a training run ends): no traceback, the command's status."""
    code = ("import atexit, os, signal, time\n"
            "atexit.register(lambda: (os.kill(os.getpid(), signal.SIGTERM), time.sleep(0.2)))\n"
            "import sys; sys.argv = ['tampkit', 'dataset', 'info', sys.argv[1]]\n"
            "from tampkit.cli import main\nraise SystemExit(main())\n")
    r = subprocess.run([sys.executable, "-c", code, str(tmp_path / "none")], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "not found" in r.stderr
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr, r.stderr


# -- learning settings ---------------------------------------------------------------------------


@pytest.mark.parametrize("key,value", [("pos_weight", -1.5), ("pos_weight", [1, 1, 1, 1, -1]), ("pos_weight", [1, 2]),
                                       ("pos_weight", float("nan")), ("pos_weight", "heavy"), ("threads", 100000),
                                       ("threads", 0), ("seed", 2 ** 64), ("lr", float("inf")), ("split", 1.0),
                                       ("lr_decay", float("nan")), ("epochs", 1.5), ("augment", "flip")])
def test_bad_training_settings_name_the_key(key, value):
    with pytest.raises(InputError, match=f"train.{key}"):
        check_settings({key: value})


def test_learning_settings_from_the_command_line(two, tmp_path, tampkit_cli):
    from tampkit.experiments.learning import check_model

    r = tampkit_cli("run", "+experiment=train_nfc", f"dataset.path={two[7][0]}", "train.pos_weight=-2",
                    f"hydra.run.dir={tmp_path / 'run'}")
    assert r.returncode == 2 and "train.pos_weight" in r.stderr and "Traceback" not in r.stderr, r.stderr[-800:]
    assert not (tmp_path / "run" / "nfc.safetensors").exists()
    for model, key in (({"name": "resnet"}, "train.model.name"), ({"hidden": [100000, 100000]}, "train.model")):
        with pytest.raises(InputError, match=key):
            check_model(model)
    assert check_model({"name": "dvh"}).name == "dvh"
    # too few scenes for a batch, or none to validate: known before any dataset is made or read
    from types import SimpleNamespace

    from tampkit.experiments.learning import check_split

    ctx = SimpleNamespace(cfg=SimpleNamespace(dataset=SimpleNamespace(size=1000), quick=False))
    for settings, key in (({"batch_size": 10 ** 6, "split": 0.9}, "train.batch_size"),
                          ({"batch_size": 2, "split": 0.9999}, "train.split")):
        with pytest.raises(InputError, match=key):
            check_split(ctx, settings, two[7][0])            # 8 scenes (its manifest), not dataset.size
    check_split(ctx, {"batch_size": 2, "split": 0.5}, two[7][0])
    with pytest.raises(InputError, match="train.batch_size"):
        check_split(ctx, {"batch_size": 1000, "split": 0.9}, tmp_path / "absent")   # 900 of dataset.size 1000


def test_a_diverged_training_writes_no_nan(two, tmp_path, tampkit_cli):
    run = tmp_path / "run"
    r = tampkit_cli("run", "+experiment=train_nfc", f"dataset.path={two[7][0]}", "train.lr=1e30",
                    "train.batch_size=2", "train.split=0.5", "train.epochs=2", f"hydra.run.dir={run}")
    assert r.returncode == 1 and "diverged" in r.stderr and "train.lr" in r.stderr, r.stderr[-1500:]
    assert "Traceback" not in r.stderr
    text = (run / "metrics.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    m = json.loads(text)
    assert m["diverged"] is True and m["accuracy"] is None and m["checkpoint"] is None
    assert not (run / "nfc.safetensors").exists()
