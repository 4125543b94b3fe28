"""Training a feasibility network on a dataset: weighted binary cross-entropy per direction, Adam, early stopping.

As the paper: Adam (lr 1e-3), batches of 32, 90 % of the scenes for training (here the other 10 %
validate: early stopping on their loss), and per-direction weights for the feasible class from the
label balance (negatives / positives of the training split; the paper's 240,000 scenes gave 4.7,
5.0, 4.8, 4.6, 1.6). Images are rendered from the scene rows batch by batch, never stored. The same
seed gives the same split, the same batches and the same network.

Beyond the paper:
* the learning rate is halved when the validation loss has not improved for `lr_patience` epochs;
* `augment: symmetry` trains on the robot set-up's symmetries (tampkit/feasibility/symmetry.py): each
  training sample is turned by a multiple of 90 degrees about the robot's base axis and perhaps
  mirrored, one of the eight transformations at random (seeded), its labels renamed accordingly;
  validation data is never transformed. A network with `canonical` inputs needs none of this;
* `init` starts from another checkpoint's weights (same architecture): fine-tuning a trained network
  on a wider or shifted scene distribution.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from tampkit.core.errors import InputError
from tampkit.feasibility import images, symmetry
from tampkit.feasibility.dataset import FeasibilityDataset
from tampkit.feasibility.models import Architecture, FeasibilityNet
from tampkit.world.scene import DIRECTIONS

DEFAULTS: dict[str, Any] = {
    "epochs": 40,             # at most; early stopping usually ends sooner
    "patience": 5,            # epochs without a better validation loss before stopping
    "batch_size": 32,
    "lr": 1e-3,
    "split": 0.9,             # share of the scenes trained on; the rest validates
    "pos_weight": "balance",  # "balance" (negatives / positives per direction), a number, or 5 numbers
    "seed": 0,
    "threads": 2,             # torch CPU threads
    "lr_decay": 0.5,          # the learning rate is multiplied by this ...
    "lr_patience": 2,         # ... after this many epochs without a better validation loss
    "augment": "symmetry",    # "symmetry" (see the module docstring) or "none"
    "init": None,             # a checkpoint whose weights training starts from (fine-tuning), or None
}
MAX_THREADS = 256


@dataclass
class Inputs:
    """A batch of network inputs rendered from scene rows."""

    image: Any      # torch (N, 2, rows, columns)
    feature: Any    # torch (N, 3)
    label: Any      # torch (N, 5) float, or None


def batch_inputs(data: FeasibilityDataset, index: np.ndarray, arch: Architecture, base=None,
                 with_labels: bool = True, symmetries: np.ndarray | None = None) -> Inputs:
    """Render the inputs of scenes `index` of a dataset (each transformed by its symmetry, if given)."""
    import torch

    a = data.arrays
    base = base if base is not None else data.setup.robot.base_pose
    boxes, roles, labels = a["boxes"][index], a["roles"][index], a["feasible"][index]
    if symmetries is not None:
        boxes, labels = symmetry.apply(boxes, labels, symmetries, base.position[:2])
    img, feat, g = images.network_inputs(boxes, roles, arch.image, base, arch.canonical)
    if g is not None:
        labels = symmetry.transform_labels(labels, g)
    label = torch.from_numpy(labels.astype(np.float32)) if with_labels else None
    return Inputs(torch.from_numpy(img), torch.from_numpy(feat), label)


def split(n: int, share: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(train, validation) indices of n scenes: a seeded permutation cut at share."""
    perm = np.random.default_rng([seed, 17]).permutation(n)
    cut = int(round(share * n))
    return np.sort(perm[:cut]), np.sort(perm[cut:])


def positive_weights(labels: np.ndarray, setting: Any) -> list[float]:
    """The feasible class's loss weight per direction: negatives / positives, or as given."""
    if setting == "balance":
        pos = labels.sum(axis=0).astype(float)
        neg = len(labels) - pos
        return [float(n / p) if p > 0 else 1.0 for n, p in zip(neg, pos)]
    if isinstance(setting, (int, float)) and not isinstance(setting, bool):
        return [float(setting)] * labels.shape[1]
    if isinstance(setting, (list, tuple)) and len(setting) == labels.shape[1]:
        return [float(v) for v in setting]
    raise InputError(f"expected 'balance', a number or {labels.shape[1]} numbers, got {setting!r}",
                     source="train.pos_weight")


def check_settings(settings: Mapping[str, Any]) -> dict[str, Any]:
    """Training settings with defaults, each checked (InputError naming train.KEY)."""
    s = {**DEFAULTS, **{k: v for k, v in settings.items() if k in DEFAULTS}}
    for key in ("epochs", "patience", "batch_size", "threads"):
        if isinstance(s[key], bool) or not isinstance(s[key], int) or s[key] < 1:
            raise InputError(f"expected a positive whole number, got {s[key]!r}", source=f"train.{key}")
    if s["threads"] > MAX_THREADS:      # torch's thread pool crashes the process far above this
        raise InputError(f"expected at most {MAX_THREADS} threads, got {s['threads']}", source="train.threads")
    if not isinstance(s["seed"], int) or isinstance(s["seed"], bool) or not 0 <= s["seed"] < 2 ** 63:
        raise InputError(f"expected a whole number from 0 to 2**63 - 1, got {s['seed']!r}", source="train.seed")
    w = s["pos_weight"]
    weights = w if isinstance(w, (list, tuple)) else [w]
    if w != "balance" and (not weights or (isinstance(w, (list, tuple)) and len(w) != len(DIRECTIONS)) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0 for v in weights)):
        raise InputError(f"expected balance, a positive number or {len(DIRECTIONS)} positive numbers (one per "
                         f"direction), got {w!r}", source="train.pos_weight")
    for key in ("lr", "split"):
        v = s[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise InputError(f"expected a positive finite number, got {v!r}", source=f"train.{key}")
    if not 0 < s["split"] < 1:
        raise InputError(f"expected a share between 0 and 1, got {s['split']}", source="train.split")
    if not isinstance(s["lr_decay"], (int, float)) or isinstance(s["lr_decay"], bool) or not 0 < s["lr_decay"] <= 1:  # nan fails too
        raise InputError(f"expected a factor in (0, 1], got {s['lr_decay']!r}", source="train.lr_decay")
    if isinstance(s["lr_patience"], bool) or not isinstance(s["lr_patience"], int) or s["lr_patience"] < 1:
        raise InputError(f"expected a positive whole number, got {s['lr_patience']!r}", source="train.lr_patience")
    if s["augment"] not in ("symmetry", "none"):
        raise InputError(f"expected symmetry or none, got {s['augment']!r}", source="train.augment")
    if s["init"] is not None and not isinstance(s["init"], str):
        raise InputError(f"expected a checkpoint file, got {s['init']!r}", source="train.init")
    if s["init"] and not Path(s["init"]).expanduser().is_file():
        raise InputError("checkpoint file not found", source="train.init")
    return s


def initial_weights(path: str | Path, model) -> None:
    """Load a checkpoint's tensors into model (fine-tuning); InputError naming train.init unless they fit it."""
    from safetensors.torch import load_file

    try:
        tensors = load_file(str(Path(path).expanduser()))
    except Exception as exc:      # a damaged or foreign file: safetensors raises several kinds
        raise InputError(f"unreadable checkpoint ({type(exc).__name__}: {exc})", source="train.init") from None
    want = model.state_dict()
    if set(tensors) != set(want) or any(tuple(tensors[k].shape) != tuple(want[k].shape) for k in want):
        raise InputError(f"{path}: its tensors do not fit this architecture (train.model.*)", source="train.init")
    model.load_state_dict(tensors)


@dataclass
class TrainResult:
    """A trained network and how it got there."""

    model: FeasibilityNet
    history: list[dict] = field(default_factory=list)    # per epoch: losses, validation metrics, seconds
    best_epoch: int = 0
    pos_weight: list[float] = field(default_factory=list)
    train_index: np.ndarray | None = None
    val_index: np.ndarray | None = None
    seconds: float = 0.0
    seconds_per_10k_per_epoch: float = 0.0
    cpu_seconds_per_10k_per_epoch: float = 0.0    # CPU time of this process over the training passes


def train(data: FeasibilityDataset, arch: Architecture, settings: Mapping[str, Any],
          progress: Callable[[dict], None] | None = None) -> TrainResult:
    """Train a network of arch on data; progress(event) gets {"epoch", "batch", "batches", "loss", ...}."""
    import torch

    from tampkit.feasibility.evaluation import confusion, predict

    s = check_settings(settings)
    torch.set_num_threads(int(s["threads"]))
    torch.manual_seed(int(s["seed"]))
    rng = np.random.default_rng([int(s["seed"]), 29])
    train_idx, val_idx = split(len(data), float(s["split"]), int(s["seed"]))
    if len(train_idx) < s["batch_size"] or len(val_idx) == 0:
        raise InputError(f"{len(data)} scenes are too few to train on (batch {s['batch_size']}, split "
                         f"{s['split']})", source=str(data.path))
    labels = data.arrays["feasible"]
    weights = positive_weights(labels[train_idx], s["pos_weight"])
    model = FeasibilityNet(arch)
    if s["init"]:
        initial_weights(s["init"], model)
    model = model.to(memory_format=torch.channels_last)   # images come channels-last
    opt = torch.optim.Adam(model.parameters(), lr=float(s["lr"]))
    schedule = torch.optim.lr_scheduler.ReduceLROnPlateau(opt, factor=float(s["lr_decay"]),
                                                          patience=int(s["lr_patience"]) - 1)
    augment = s["augment"] == "symmetry" and not arch.canonical   # canonical views have no symmetry left
    loss_fn = torch.nn.BCEWithLogitsLoss(pos_weight=torch.tensor(weights, dtype=torch.float32))
    base = data.setup.robot.base_pose
    bs = int(s["batch_size"])
    batches = (len(train_idx) + bs - 1) // bs
    best, best_state, best_epoch, wait = math.inf, None, 0, 0
    history: list[dict] = []
    t_start = time.perf_counter()
    train_seconds = train_cpu = 0.0
    for epoch in range(1, int(s["epochs"]) + 1):
        model.train()
        order = rng.permutation(train_idx)
        sym = rng.integers(0, 8, len(order)) if augment else None
        t0, c0 = time.perf_counter(), time.process_time()
        total = 0.0
        for b in range(batches):
            idx = order[b * bs:(b + 1) * bs]
            x = batch_inputs(data, idx, arch, base, symmetries=None if sym is None else sym[b * bs:(b + 1) * bs])
            opt.zero_grad()
            loss = loss_fn(model(x.image, x.feature), x.label)
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
            if progress is not None and (b % 20 == 0 or b == batches - 1):
                progress({"epoch": epoch, "batch": b + 1, "batches": batches, "loss": total / (b * bs + len(idx))})
        epoch_seconds = time.perf_counter() - t0
        train_seconds += epoch_seconds
        train_cpu += time.process_time() - c0
        model.eval()
        logits = predict(model, data, val_idx, arch, base, logits=True)
        val_labels = labels[val_idx].astype(np.float32)
        with torch.no_grad():
            val_loss = float(loss_fn(torch.from_numpy(logits), torch.from_numpy(val_labels)))
        c = confusion(0.5 * (1.0 + np.tanh(0.5 * logits)), labels[val_idx], 0.5)   # the logistic, no overflow
        row = {"epoch": epoch, "train_loss": total / len(train_idx), "val_loss": val_loss,
               "val_accuracy": c["accuracy"], "val_false_feasible_rate": c["false_feasible_rate"],
               "val_false_infeasible_rate": c["false_infeasible_rate"], "seconds": epoch_seconds,
               "lr": opt.param_groups[0]["lr"]}
        schedule.step(val_loss)
        history.append(row)
        improved = val_loss < best - 1e-6
        if improved:
            best, best_epoch, wait = val_loss, epoch, 0
            best_state = copy.deepcopy(model.state_dict())
        else:
            wait += 1
        if progress is not None:
            progress({**row, "best_epoch": best_epoch, "done": True})
        if wait >= int(s["patience"]):
            break
    assert best_state is not None
    model.load_state_dict(best_state)
    model.eval()
    per10k = 1e4 / len(history) / len(train_idx)
    return TrainResult(model, history, best_epoch, weights, train_idx, val_idx, time.perf_counter() - t_start,
                       train_seconds * per10k, train_cpu * per10k)
