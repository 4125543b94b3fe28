"""Learned checkers: networks, loss weighting, checkpoints, the nfc/dvh plugins, IDTMP-NFC's completeness."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from tampkit import config
from tampkit.errors import InputError
from tampkit.feasibility import learned
from tampkit.feasibility.checkpoint import load_checkpoint, write_checkpoint
from tampkit.feasibility.dataset import FeasibilityDataset
from tampkit.feasibility.generate import generate, plan_from_settings
from tampkit.feasibility.models import DVH, DVH_WIDE, NFC, FeasibilityNet, architecture, parameter_count
from tampkit.feasibility.protocol import CheckerContext, FeasibilityQuery, WorldState, check_all
from tampkit.feasibility.training import positive_weights, train
from tampkit.plugins.manager import registry
from tampkit.world.pose import Pose
from tampkit.world.scene import load_scene

from conftest import DOMAINS

UNPACK = DOMAINS / "unpack" / "scene.yaml"


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    cfg = config.compose(["+experiment=make_dataset", "dataset.size=48", "dataset.shard_size=24", "dataset.seed=5"],
                         registry())
    plan = plan_from_settings(config.plain(cfg.dataset), {})
    folder = tmp_path_factory.mktemp("learned") / "ds"
    generate(plan, folder, workers=1)
    return FeasibilityDataset.open(folder)


@pytest.fixture(scope="module")
def tiny(data, tmp_path_factory):
    """A checkpoint trained for one epoch (its predictions are poor; its plumbing is real)."""
    result = train(data, NFC, {"epochs": 1, "batch_size": 8, "seed": 3})
    from tampkit.experiments.learning import _card_data

    path = tmp_path_factory.mktemp("ckpt") / "tiny.safetensors"
    write_checkpoint(path, result.model, {**_card_data(data), "training": {"epochs_run": 1}})
    return path


# -- networks ------------------------------------------------------------------------------------


def test_network_shapes_and_parameter_counts():
    # our reading of the paper: stride-2, padded convolutions give its flattened size of 288, and the
    # differences between its three parameter counts exactly
    for arch, flat, params in ((NFC, 288, 22877), (DVH, 560, 36477), (DVH_WIDE, 2400, 128477)):
        net = FeasibilityNet(arch)
        assert arch.flat_size() == flat and parameter_count(net) == params
        w, h = arch.image.pixels
        assert net(torch.zeros(4, 2, h, w), torch.zeros(4, 3)).shape == (4, 5)
    assert (36477 - 22877, 128477 - 22877) == (42201 - 28601, 134201 - 28601)
    custom = architecture({"name": "nfc", "filters": [6, 12], "hidden": [64, 32]})
    assert custom.filters == (6, 12) and custom.hidden == (64, 32)
    assert FeasibilityNet(custom)(torch.zeros(1, 2, 100, 100), torch.zeros(1, 3)).shape == (1, 5)
    with pytest.raises(InputError, match="train.model.hidden"):
        architecture({"hidden": [50, 0]})
    with pytest.raises(InputError, match="train.model.image"):
        architecture({"image": "panorama"})
    with pytest.raises(InputError, match="one value per convolution"):
        architecture({"filters": [4, 8, 16]})


def test_loss_weights_come_from_the_label_balance():
    labels = np.zeros((100, 5), np.uint8)
    labels[:20, 0] = 1
    labels[:50, 4] = 1
    w = positive_weights(labels, "balance")
    assert w[0] == pytest.approx(80 / 20) and w[4] == pytest.approx(1.0) and w[1] == 1.0   # no positives: 1
    assert positive_weights(labels, 2.5) == [2.5] * 5
    with pytest.raises(InputError, match="train.pos_weight"):
        positive_weights(labels, "sometimes")
    # the loss the trainer uses weighs a positive's term by its direction's weight
    loss = torch.nn.BCEWithLogitsLoss(pos_weight=torch.tensor(w, dtype=torch.float32), reduction="none")
    z = torch.zeros(1, 5)
    y = torch.ones(1, 5)
    per = loss(z, y)[0]
    assert torch.allclose(per, torch.tensor(w, dtype=torch.float32) * np.log(2.0), atol=1e-6)


def test_training_is_seeded(data):
    a = train(data, NFC, {"epochs": 1, "batch_size": 8, "seed": 11})
    b = train(data, NFC, {"epochs": 1, "batch_size": 8, "seed": 11})
    for (ka, va), (kb, vb) in zip(a.model.state_dict().items(), b.model.state_dict().items()):
        assert ka == kb and torch.equal(va, vb)
    assert a.history[0]["val_loss"] == b.history[0]["val_loss"]


# -- checkpoints ---------------------------------------------------------------------------------


def test_checkpoint_round_trip(tiny, data):
    ck = load_checkpoint(tiny)
    assert ck.arch == NFC and ck.card["parameters"] == 22877
    assert ck.card["dataset"]["manifest_sha256"] == data.checksum()
    assert Path(tiny).with_suffix(".md").read_text().startswith("# Model card")
    again = load_checkpoint(tiny)
    x, f = torch.randn(3, 2, 100, 100), torch.randn(3, 3)
    with torch.no_grad():
        assert torch.equal(ck.model(x, f), again.model(x, f))
    assert b"pickle" not in Path(tiny).read_bytes()[:200]


def test_corrupt_and_mismatched_checkpoints(tiny, tmp_path, tampkit_cli):
    blob = Path(tiny).read_bytes()
    (tmp_path / "cut.safetensors").write_bytes(blob[: len(blob) // 2])
    with pytest.raises(InputError, match="safetensors"):
        load_checkpoint(tmp_path / "cut.safetensors")
    with pytest.raises(InputError, match="not found"):
        load_checkpoint(tmp_path / "none.safetensors")
    # a card that does not describe the tensors
    ck = load_checkpoint(tiny)
    other = FeasibilityNet(replace(NFC, hidden=(40, 40)))
    write_checkpoint(tmp_path / "liar.safetensors", other, {**ck.card})
    raw = (tmp_path / "liar.safetensors").read_bytes()
    n = int.from_bytes(raw[:8], "little")
    header = json.loads(raw[8:8 + n])
    card = json.loads(header["__metadata__"]["card"])
    card["architecture"]["hidden"] = [50, 50, 50, 50]
    header["__metadata__"]["card"] = json.dumps(card)
    head = json.dumps(header).encode()
    head += b" " * ((8 - len(head) % 8) % 8)
    (tmp_path / "liar.safetensors").write_bytes(len(head).to_bytes(8, "little") + head + raw[8 + n:])
    with pytest.raises(InputError, match="do not match the architecture|tensor"):
        load_checkpoint(tmp_path / "liar.safetensors")
    # through the command line: exit 2, the key named, no traceback
    r = tampkit_cli("solve", "unpack", "feasibility=nfc", f"checkers.nfc.checkpoint={tmp_path / 'cut.safetensors'}")
    assert r.returncode == 2 and "checkers.nfc.checkpoint" in r.stderr and "Traceback" not in r.stderr
    # a robot that is not the checkpoint's
    scene = load_scene(UNPACK)
    moved = replace(scene, robot=replace(scene.robot, initial_configuration=(0.0,) * 7))
    with pytest.raises(InputError, match="initial configuration"):
        learned.LearnedChecker("nfc", CheckerContext(moved, {"checkpoint": str(tiny)}, 0))
    # an NFC checkpoint is not a DVH one
    with pytest.raises(InputError, match="centred on"):
        learned.LearnedChecker("dvh", CheckerContext(scene, {"checkpoint": str(tiny)}, 0))
    shipped_dvh = learned.LearnedChecker("dvh", CheckerContext(scene, {}, 0))     # the shipped DVH
    assert shipped_dvh.ckpt.arch.image.name == "desk" and shipped_dvh.ckpt.path.endswith("dvh.safetensors")
    with pytest.raises(InputError, match="checkers.nfc.beta"):
        learned.LearnedChecker("nfc", CheckerContext(scene, {"checkpoint": str(tiny), "beta": 2}, 0))


# -- the checker plugins -------------------------------------------------------------------------


def _queries(scene):
    st = WorldState({b.name: b.pose for b in scene.movable}, scene.robot.initial_configuration)
    qs = [FeasibilityQuery("pick", b, "+z", st.poses[b], st) for b in ("green", "blue", "red")]
    held = WorldState({b: p for b, p in st.poses.items() if b != "red"}, st.configuration, "red", None,
                      st.poses["red"])
    qs.append(FeasibilityQuery("place", "red", "+z", Pose((0.45, -0.2, 0.7001)), held))
    return qs


def test_batched_and_single_answers_agree(tiny):
    scene = load_scene(UNPACK)
    c = learned.LearnedChecker("nfc", CheckerContext(scene, {"checkpoint": str(tiny)}, 0))
    qs = _queries(scene)
    batch = c.check_batch(qs)
    for q, b in zip(qs, batch):
        one = c.check(q)
        assert one.probability == pytest.approx(b.probability, abs=1e-6) and one.feasible == b.feasible
        assert 0.0 <= b.probability <= 1.0
    # rejections name the movable bodies in the window: green's neighbours
    never = learned.LearnedChecker("nfc", CheckerContext(scene, {"checkpoint": str(tiny), "beta": 1.0}, 0))
    green = never.check(qs[0])
    assert not green.feasible and set(green.culprits) == {"blue", "red"}
    # the place of red at region2: nothing movable nearby
    assert never.check(qs[3]).culprits == ()


def test_a_checker_without_a_batch_call_still_works():
    class OneByOne:
        name, refines = "plain", False

        def __init__(self):
            self.asked = 0

        def check(self, q):
            from tampkit.feasibility.protocol import FeasibilityResult

            self.asked += 1
            return FeasibilityResult(q.body != "green", "plain")

    scene = load_scene(UNPACK)
    c = OneByOne()
    answers = check_all(c, _queries(scene))
    assert c.asked == 4 and [a.feasible for a in answers] == [False, True, True, True]


def test_idtmp_nfc_on_unpack_returns_a_checked_plan(tampkit_cli, tmp_path):
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", "unpack", "resolution=0.06", "feasibility=nfc", "--json", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(out.read_text())
    assert doc["solved"] and len(doc["plan"]) == 6 and doc["problem"]["pipeline"] == ["nfc", "motion"]
    assert doc["stats"]["classifier_calls"] > 0
    from tampkit.world.replay import check_plan_document

    assert check_plan_document(doc) == []


@pytest.mark.parametrize("doctored", ["beta=1.0", "zeroed"])
def test_a_wrong_classifier_never_loses_a_solvable_problem(doctored, tiny, tmp_path, tampkit_cli):
    """A classifier that rejects every step: the rejected steps are re-admitted and the problem is solved."""
    setting = ["checkers.nfc.beta=1.0", f"checkers.nfc.checkpoint={tiny}"]
    if doctored == "zeroed":
        ck = load_checkpoint(tiny)
        with torch.no_grad():
            for p in ck.model.parameters():
                p.zero_()
            ck.model.dense[-1].bias.fill_(-20.0)        # p(feasible) = 2e-9 for everything
        write_checkpoint(tmp_path / "zero.safetensors", ck.model, ck.card)
        setting = [f"checkers.nfc.checkpoint={tmp_path / 'zero.safetensors'}"]
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", "unpack", "resolution=0.1", "feasibility=nfc", "max_horizon=8", *setting,
                    "--json", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(out.read_text())
    assert len(doc["plan"]) == 6 and doc["stats"]["readmitted"] > 0 and doc["stats"]["screen_rejections"] > 0
    assert doc["stats"]["cleared_constraints"] == 0


def test_train_and_evaluate_experiments(data, tmp_path, tampkit_cli):
    run = tmp_path / "train"
    r = tampkit_cli("run", "+experiment=train_nfc", f"dataset.path={data.path}", "train.epochs=1",
                    "train.batch_size=8", f"hydra.run.dir={run}")
    assert r.returncode == 0, r.stderr[-2000:]
    for name in ("nfc.safetensors", "nfc.md", "training.png", "history.csv", "metrics.json", "summary.md"):
        assert (run / name).is_file(), name
    ev = tmp_path / "eval"
    r = tampkit_cli("run", "+experiment=evaluate_nfc", f"dataset.path={data.path}",
                    f"checkers.nfc.checkpoint={run / 'nfc.safetensors'}", f"hydra.run.dir={ev}")
    assert r.returncode == 0, r.stderr[-2000:]
    m = json.loads((ev / "metrics.json").read_text())
    assert m["accuracy"] + m["false_feasible_rate"] + m["false_infeasible_rate"] == pytest.approx(1.0)
    assert set(m["per_direction"]) == {"+x", "-x", "+y", "-y", "+z"} and "roc_auc" in m
    assert len(m["sweep"]) == 101 and (ev / "evaluation.png").is_file()
    # the rates without the occupied scenes (answered by geometry in use), and the errors by label
    occupied = (data.arrays["failure"] == 7).all(axis=1)
    assert m["without_occupied_scenes"] == int((~occupied).sum())
    share = {k: v for k, v in m["wrong_by_label"].items()}
    assert set(share) <= {"feasible", "reach", "ik", "collision", "approach", "path", "other", "occupied"}
    assert "feasible" in share and all(0.0 <= v <= 1.0 for v in share.values())
    assert "occupied scenes" in (ev / "summary.md").read_text()
    # an absent dataset with a size and seed is generated first
    fresh = tmp_path / "fresh"
    r = tampkit_cli("run", "+experiment=evaluate_nfc", f"dataset.path={fresh}", "dataset.size=12",
                    "dataset.seed=4", f"checkers.nfc.checkpoint={run / 'nfc.safetensors'}",
                    f"hydra.run.dir={tmp_path / 'eval2'}")
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads((fresh / "manifest.json").read_text())["size"] == 12


def test_symmetry_augmentation_matches_the_motion_checker():
    """A turned or mirrored scene, relabelled by the motion checker, gets the renamed labels (up to IK noise)."""
    from tampkit.feasibility.labels import Labeller
    from tampkit.feasibility.sampler import check_sampler, robot_setup, sample_scene, scene_arrays, scene_from_arrays
    from tampkit.feasibility.symmetry import apply as apply_symmetries

    cfg = config.compose(["+experiment=make_dataset"], registry())
    s, setup = check_sampler(config.plain(cfg.dataset.sampler)), robot_setup(config.plain(cfg.dataset.robot))
    lab = Labeller(setup)
    agree = total = 0
    try:
        for i in range(16):
            scene = sample_scene(np.random.default_rng(700 + i), s, setup)
            boxes, roles = scene_arrays(scene)
            base = np.array([lab.label(scene, 1).feasible], np.uint8)
            for g in (1, 2, 5):
                tb, tl = apply_symmetries(boxes[None], base, np.array([g]), setup.robot.base_pose.position[:2])
                again = lab.label(scene_from_arrays(tb[0], roles, setup), 1)
                agree += int((np.array(again.feasible) == tl[0].astype(bool)).sum())
                total += 5
    finally:
        lab.close()
    assert agree / total >= 0.97


def test_symmetries_rename_directions():
    from tampkit.feasibility.symmetry import apply as apply_symmetries

    b = np.zeros((1, 1, 7), np.float32)
    b[0, 0] = [0.5, 0.1, 0.7, 0.02, 0.03, 0.05, 0.0]
    lab = np.array([[1, 0, 0, 0, 1]], np.uint8)           # +x and +z feasible
    tb, tl = apply_symmetries(b, lab, np.array([1]), (0.0, 0.0))
    assert np.allclose(tb[0, 0, :5], [-0.1, 0.5, 0.7, 0.03, 0.02]) and list(tl[0]) == [0, 0, 1, 0, 1]
    tb, tl = apply_symmetries(b, np.array([[0, 0, 1, 0, 0]], np.uint8), np.array([4]), (0.0, 0.0))
    assert np.allclose(tb[0, 0, :2], [0.5, -0.1]) and list(tl[0]) == [0, 0, 0, 1, 0]
