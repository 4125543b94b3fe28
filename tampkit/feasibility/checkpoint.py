"""Checkpoints of the learned checkers: safetensors files (tensors and a JSON card, no pickle) and model cards.

A checkpoint is one `.safetensors` file: the network's state dict, and in its metadata the card:
architecture (with its image settings), parameter count, the robot set-up and motion settings the
labels were made with, the training dataset (path, size, seed, manifest checksum), the training
settings and time, metrics, and the tampkit version. `write_checkpoint` also writes the card as
Markdown beside it (`NAME.md`), for people. A damaged file, a card that does not describe the
tensors, or a robot that is not the scene's are InputErrors naming the file and the mismatch.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tampkit.core.errors import InputError
from tampkit.feasibility.architecture import Architecture, tensor_shapes
from tampkit.io import write_atomic

FORMAT = "tampkit-feasibility-checkpoint"
FORMAT_VERSION = "1"


MAX_CHECKPOINT_BYTES = 256 * 2**20   # far above any feasibility network; a larger file is refused unread
MAX_CARD_BYTES = 1 * 2**20


@dataclass
class CheckpointData:
    """A checkpoint read without torch: its arrays (numpy, float32), architecture and card."""

    path: str
    arch: Architecture
    card: dict[str, Any]
    tensors: dict[str, Any]


@dataclass
class Checkpoint:
    """A loaded checkpoint: its network (torch, in eval mode), architecture and card."""

    path: str
    model: Any                 # tampkit.feasibility.models.FeasibilityNet
    arch: Architecture
    card: dict[str, Any]


def urdf_sha256(urdf: str) -> str:
    """SHA-256 of a robot's URDF file (what a checkpoint records about its robot)."""
    try:
        return hashlib.sha256(Path(urdf).read_bytes()).hexdigest()
    except OSError:
        return ""


def write_checkpoint(path: str | Path, model, card: dict[str, Any]) -> Path:
    """Write model (a FeasibilityNet) and card to path (atomically), and the card as Markdown beside it."""
    from safetensors.torch import save

    from tampkit.feasibility.models import parameter_count

    path = Path(path)
    card = {**card, "architecture": model.arch.to_json(), "parameters": parameter_count(model)}
    tensors = {k: v.detach().contiguous() for k, v in model.state_dict().items()}
    blob = save(tensors, metadata={"format": FORMAT, "format_version": FORMAT_VERSION,
                                   "card": json.dumps(card, sort_keys=True)})
    write_atomic(path, blob)
    write_atomic(path.with_suffix(".md"), card_markdown(card, path.name))
    return path


def record_in_card(path: str | Path, key: str, value: Any) -> Path:
    """Rewrite a checkpoint with card[key] = value (e.g. held-out metrics); the tensors stay as they are."""
    ckpt = load_checkpoint(path)
    card = {k: v for k, v in ckpt.card.items() if k not in ("architecture", "parameters")}
    metrics = dict(card.get("metrics", {}))
    if key.startswith("metrics."):
        metrics[key.split(".", 1)[1]] = value
        card["metrics"] = metrics
    else:
        card[key] = value
    return write_checkpoint(path, ckpt.model, card)


def read_checkpoint(path: str | Path, key: str | None = None) -> CheckpointData:
    """A checkpoint's arrays and card, without torch; InputError (naming the file, or key) for anything wrong.

    The file's size, its card and every tensor's declared shape are checked against the
    architecture before any tensor is read, so a damaged or edited file allocates nothing large.
    """
    import numpy as np
    from safetensors import SafetensorError, safe_open

    src = str(path)
    where = f"{key} = {src}" if key else src
    p = Path(path)
    if not p.is_file():
        raise InputError("checkpoint file not found", source=where)
    size = p.stat().st_size
    if size > MAX_CHECKPOINT_BYTES:
        raise InputError(f"the file is {size / 2**20:.0f} MiB; a feasibility checkpoint is at most "
                         f"{MAX_CHECKPOINT_BYTES // 2**20} MiB (this is not one)", source=where)
    try:
        with safe_open(src, framework="numpy") as f:
            meta = f.metadata() or {}
            if meta.get("format") != FORMAT:
                raise InputError(f"not a tampkit feasibility checkpoint (metadata format {meta.get('format')!r})",
                                 source=where)
            if meta.get("format_version") != FORMAT_VERSION:
                raise InputError(f"checkpoint format version {meta.get('format_version')!r}; this tampkit reads "
                                 f"{FORMAT_VERSION!r}", source=where)
            if len(meta.get("card", "")) > MAX_CARD_BYTES:
                raise InputError("the checkpoint's card is over 1 MiB: damaged", source=where)
            try:
                card = json.loads(meta.get("card", ""))
                arch = Architecture.from_json(card["architecture"])
            except (ValueError, KeyError, TypeError, AttributeError) as exc:
                raise InputError(f"the checkpoint's card is damaged ({type(exc).__name__}: {exc})",
                                 source=where) from None
            if not isinstance(card, dict):
                raise InputError("the checkpoint's card is damaged (not a JSON object)", source=where)
            expected = tensor_shapes(arch)
            names = set(f.keys())
            missing = sorted(set(expected) - names)
            extra = sorted(names - set(expected))
            if missing or extra:
                raise InputError(f"the tensors do not match the architecture in its card (missing: {missing[:3]}, "
                                 f"unexpected: {extra[:3]})", source=where)
            for name, shape in expected.items():
                have = tuple(f.get_slice(name).get_shape())
                if have != shape:
                    raise InputError(f"tensor {name} is {have}, the architecture needs {shape}", source=where)
            tensors = {k: f.get_tensor(k) for k in sorted(expected)}
    except (SafetensorError, OSError, ValueError, RuntimeError, OverflowError) as exc:
        raise InputError(f"not a readable safetensors checkpoint ({exc})", source=where) from None
    for name, t in tensors.items():
        if t.dtype != np.float32:
            raise InputError(f"tensor {name} is {t.dtype}, expected float32", source=where)
        if not np.isfinite(t).all():
            raise InputError(f"tensor {name} holds non-finite numbers", source=where)
    return CheckpointData(src, arch, card, tensors)


def load_checkpoint(path: str | Path, key: str | None = None) -> Checkpoint:
    """A checkpoint as a torch network (for training and evaluation); checked as read_checkpoint checks it."""
    import torch

    from tampkit.feasibility.models import FeasibilityNet

    data = read_checkpoint(path, key)
    model = FeasibilityNet(data.arch)
    model.load_state_dict({k: torch.from_numpy(v.copy()) for k, v in data.tensors.items()})
    model.eval()
    return Checkpoint(data.path, model, data.arch, data.card)


def check_robot(ckpt: Checkpoint, scene, key: str) -> None:
    """InputError naming the mismatch unless the scene's robot is the one the checkpoint was trained for."""
    robot = ckpt.card.get("robot") or {}
    r = scene.robot
    problems = []
    want = robot.get("urdf_sha256")
    have = urdf_sha256(r.urdf)
    if want and have != want:
        problems.append(f"robot URDF {Path(r.urdf).name} differs from the one it was trained with "
                        f"({Path(str(robot.get('urdf', '?'))).name})")
    if robot.get("joints") and list(r.joints) != list(robot["joints"]):
        problems.append("robot joints differ")
    if robot.get("end_effector_link") and r.end_effector_link != robot["end_effector_link"]:
        problems.append(f"end-effector link {r.end_effector_link!r}, trained with {robot['end_effector_link']!r}")
    q0 = robot.get("initial_configuration")
    if q0 and (len(q0) != len(r.initial_configuration) or
               any(abs(a - b) > 1e-6 for a, b in zip(q0, r.initial_configuration))):
        problems.append("initial configuration differs from the one its labels were made from")
    x, y, z, _ = r.base_pose.orientation
    if abs(x) > 1e-9 or abs(y) > 1e-9 or abs(z) > 1e-9:
        problems.append("the robot base is turned or tilted (the checkpoint's images and features assume the "
                        "base axes are the world's)")
    if problems:
        raise InputError(f"checkpoint {ckpt.path} does not fit scene {scene.path}: " + "; ".join(problems),
                         source=key)


def card_markdown(card: dict[str, Any], name: str) -> str:
    """The model card for people."""
    a = card.get("architecture", {})
    img = a.get("image", {})
    ds = card.get("dataset", {})
    tr = card.get("training", {})
    m = card.get("metrics", {})
    lines = [f"# Model card: {name}", "",
             f"A tampkit learned feasibility checker (`{a.get('name')}`): it predicts, per grasp direction "
             "(+x -x +y -y +z), whether the motion checker would find a pick of the target feasible; "
             "place queries are asked as picks at the placing pose.", "",
             *([f"**Degenerate: {card['degenerate']}.** The checker refuses this checkpoint unless "
                f"`checkers.{a.get('name')}.allow_degenerate=true`.", ""] if card.get("degenerate") else []),
             "## Architecture", "",
             f"- image: {img.get('name')}, {img.get('size')} m at {img.get('pixels')} pixels, centred on the "
             f"{img.get('centre')}; 2 channels (target; other bodies), heights / {img.get('height_scale')} m",
             f"- convolutions: filters {a.get('filters')}, kernels {a.get('kernels')}, strides {a.get('strides')}, "
             f"padding {a.get('padding')}, max-pool {a.get('pool')}",
             f"- hidden layers {a.get('hidden')} (ReLU), {a.get('outputs')} sigmoid outputs, 3-d feature "
             "(target bottom centre in the robot base frame)",
             f"- parameters: {card.get('parameters')}", "",
             "## Robot", "",
             f"- {card.get('robot', {}).get('urdf')} (sha256 {str(card.get('robot', {}).get('urdf_sha256'))[:16]}...), "
             f"mount {card.get('robot', {}).get('mount_size')}",
             f"- labels by the motion checker with: {json.dumps(card.get('motion', {}), sort_keys=True)}", "",
             "## Data", "",
             f"- dataset {ds.get('path')}: {ds.get('size')} scenes, seed {ds.get('seed')}, manifest sha256 "
             f"{ds.get('manifest_sha256')}",
             f"- split: {tr.get('split')} train / rest validation (seed {tr.get('seed')})", "",
             "## Training", "",
             f"- weighted binary cross-entropy, positive weights per direction {tr.get('pos_weight')}; Adam, "
             f"lr {tr.get('lr')} (times {tr.get('lr_decay')} after {tr.get('lr_patience')} epochs without "
             f"improvement), batch {tr.get('batch_size')}, augmentation: {tr.get('augment')}, {tr.get('threads')} threads",
             f"- {tr.get('epochs_run')} epochs (best: {tr.get('best_epoch')}, early stopping patience "
             f"{tr.get('patience')}), {_fmt(tr.get('seconds'))} s, {_fmt(tr.get('seconds_per_10k_per_epoch'))} s "
             "per 10k samples per epoch (augmentation and rendering included)",
             f"- command: `{card.get('command', '')}`", ""]
    for title, block in (("validation", m.get("validation")), ("held-out evaluation", m.get("held_out"))):
        if block:
            o = block.get("overall", block)
            lines += [f"## Metrics ({title}, threshold {block.get('threshold', 0.5)})", "",
                      f"- accuracy {100 * o['accuracy']:.2f} %, false feasible {100 * o['false_feasible_rate']:.2f} %, "
                      f"false infeasible {100 * o['false_infeasible_rate']:.2f} % (fractions of all samples), "
                      f"ROC AUC {_auc(o.get('roc_auc'))}",
                      f"- samples: {o.get('samples')} (scene, direction) pairs" +
                      (f", dataset {block.get('dataset')}" if block.get("dataset") else "") +
                      (f", seed {block.get('dataset_seed')}" if block.get("dataset_seed") is not None else ""),
                      *( [f"- command: `{block['command']}`"] if block.get("command") else []),
                      ""]
    d = card.get("trained_domain")
    if d:
        cm = lambda v: " x ".join(f"{100 * x:.1f}" for x in v)     # noqa: E731
        lines += ["## What it knows (queries outside are passed to the motion checker unscreened)", "",
                  f"- target size {cm([2 * x for x in d['target_half_extents_min']])} to "
                  f"{cm([2 * x for x in d['target_half_extents_max']])} cm (footprint sides sorted, then height)",
                  f"- target bottom {d['reach'][0]:.2f}-{d['reach'][1]:.2f} m from the robot base, "
                  f"{d['height'][0]:+.2f} to {d['height'][1]:+.2f} m above it",
                  f"- up to {d['neighbours_max']} movable neighbours in the {d['window']:.2f} m window, tops up to "
                  f"{d['neighbour_top_max']:.2f} m above the target's bottom, at most "
                  f"{2 * d['neighbour_half_extent_max']:.2f} m wide; up to {d['statics_max']} static bodies "
                  "besides the support",
                  f"- turned boxes: {'yes' if d['turned'] else 'no'}; bodies above the target: "
                  f"{'yes' if d['overhead'] else 'no'}; targets standing on nothing: "
                  f"{'yes' if d.get('unsupported') else 'no'}; {d['scenes']} training scenes", ""]
    lines += [f"tampkit {card.get('tampkit_version')}, {card.get('created', '')}", ""]
    return "\n".join(lines)


def _auc(v) -> str:
    """A ROC AUC for people: none where the samples hold one class only (JSON's null, or nan)."""
    return f"{v:.4f}" if isinstance(v, (int, float)) and math.isfinite(v) else "undefined (one class only)"


def _fmt(v) -> str:
    return f"{v:.1f}" if isinstance(v, (int, float)) and math.isfinite(v) else str(v)
