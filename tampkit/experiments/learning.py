"""The train and evaluate experiments of the learned checkers (train_nfc, train_dvh, evaluate_nfc, evaluate_dvh).

    tampkit run +experiment=train_nfc dataset.path=data/train
    tampkit run +experiment=evaluate_nfc dataset.path=data/test dataset.size=5000 dataset.seed=99

Both take their data from dataset.path and generate it there first when it is absent (with the
dataset.* settings). `experiment.record_in_card=true` makes evaluate write its metrics into the
checkpoint's model card (as held-out metrics). Training writes the checkpoint (default: NAME.safetensors in the run directory,
or train.output), its model card beside it (NAME.md), training.png, history.csv, metrics.json (the
validation split) and summary.md. Evaluation writes metrics.json (accuracy, false_feasible_rate,
false_infeasible_rate, roc_auc, threshold, per_direction, sweep, dataset, checkpoint), evaluation.png
and summary.md.
"""

from __future__ import annotations

import csv
import datetime
import io
import math
import os
import time
from pathlib import Path

import numpy as np

from tampkit.tamp.settings import plain
from tampkit.core.errors import InputError
from tampkit.experiments import RunContext
from tampkit.io import check_can_create, write_atomic, write_json

QUICK_EPOCHS = 2
MAX_PARAMETERS = 50_000_000      # Adam keeps three copies of each weight beside it, all in memory


class TrainingDiverged(Exception):
    """The training loss stopped being a finite number."""

    def __init__(self, epoch: int, what: str, value: float, batch: int | None = None):
        super().__init__(f"the {what} is {value} at epoch {epoch}" + (f", batch {batch}" if batch else ""))
        self.epoch = epoch


def finite(obj):
    """JSON data with every non-finite number as null (JSON has no NaN; a reader would choke on it)."""
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite(v) for v in obj]
    return obj


def check_model(settings: dict):
    """The architecture of `train.model`, its name and size checked (InputError naming the key)."""
    import torch

    from tampkit.feasibility.models import ARCHITECTURES, FeasibilityNet, architecture, parameter_count

    name = settings.get("name") or "nfc"
    if name not in ARCHITECTURES:
        raise InputError(f"unknown model {name!r} (models: {', '.join(ARCHITECTURES)})", source="train.model.name")
    arch = architecture(settings)
    with torch.device("meta"):        # counted without allocating a single weight
        count = parameter_count(FeasibilityNet(arch))
    if count > MAX_PARAMETERS:
        raise InputError(f"this network has {count:,} parameters, more than the maximum {MAX_PARAMETERS:,} (about "
                         f"{16 * count / 1e9:.1f} GB to train); make train.model.hidden or filters smaller",
                         source="train.model")
    return arch


def checkpoint_path(ctx: RunContext, settings: dict, arch, data_path: Path) -> Path:
    """Where the checkpoint goes (train.output or the run directory), refused if it would land in the
    training dataset's folder, replace a folder or a file that is not a checkpoint, or cannot be written."""
    value = settings.get("output")
    out = Path(value) if value else ctx.out_dir / f"{arch.name}.safetensors"
    key = f"train.output={value}" if value else "train.output"
    data = data_path.resolve()
    for p in (out, out.with_suffix(".md")):
        r = p.resolve()
        if r == data or data in r.parents:
            raise InputError(f"{p} is inside the training dataset's folder {data_path}: writing it would change the "
                             "dataset; give a path outside it", source=key)
    if out.is_dir():
        raise InputError("is a folder; give a file name", source=key)
    if out.exists() and out.suffix != ".safetensors":
        raise InputError("exists and is not a checkpoint (.safetensors): it would be overwritten", source=key)
    check_can_create(out, key)
    if out.exists() and not os.access(out, os.W_OK):
        raise InputError("cannot be written (permission denied)", source=key)
    return out


def open_dataset(ctx: RunContext):
    """The dataset the settings name (dataset.*), generated first when absent; verified."""
    from tampkit.experiments.datasets import dataset_path, make_dataset
    from tampkit.feasibility.dataset import FeasibilityDataset

    path = dataset_path(ctx)
    if not (path / "manifest.json").is_file():
        make_dataset(ctx, path)
        if not (path / "manifest.json").is_file():
            raise InputError("the dataset is not complete (other parts are still missing)", source=str(path))
    return FeasibilityDataset.open(path)


def _card_data(data) -> dict:
    from tampkit.feasibility.checkpoint import urdf_sha256

    setup = data.setup
    robot = setup.to_json()
    robot["urdf_sha256"] = urdf_sha256(setup.robot.urdf)
    robot["urdf"] = data.manifest["config"]["robot"].get("urdf", Path(setup.robot.urdf).name)
    return {"robot": robot, "motion": data.manifest["config"].get("motion", {}),
            "dataset": {"path": str(data.path), "size": len(data), "seed": data.manifest["seed"],
                        "manifest_sha256": data.checksum()}}


def run_train(ctx: RunContext) -> int:
    """Train a network on the dataset; write the checkpoint, its card, curves and metrics."""
    from rich.console import Console

    from tampkit.feasibility.checkpoint import write_checkpoint
    from tampkit.feasibility.evaluation import degenerate, metrics, predict, training_figure
    from tampkit.feasibility.models import parameter_count
    from tampkit.feasibility.training import check_settings

    from tampkit.experiments.datasets import dataset_path

    cfg = ctx.cfg
    settings = plain(cfg.train)
    arch = check_model(settings.get("model") or {})
    tsettings = check_settings(settings)
    if cfg.quick:
        tsettings["epochs"] = min(int(tsettings["epochs"]), QUICK_EPOCHS)
    out = checkpoint_path(ctx, settings, arch, dataset_path(ctx))     # before any work
    check_split(ctx, tsettings, dataset_path(ctx))
    data = open_dataset(ctx)
    console = Console(stderr=True)
    rows: list[dict] = []
    try:
        result = train_with_progress(data, arch, tsettings, console, rows)
    except TrainingDiverged as exc:
        return _diverged(ctx, exc, rows, tsettings, out, console)
    model = result.model
    probs = predict(model, data, result.val_index, arch)
    val = metrics(probs, data.arrays["feasible"][result.val_index], 0.5)
    bad = degenerate(probs, data.arrays["feasible"][result.val_index], 0.5)
    card = model_card(data, arch, tsettings, result, val, bad)
    write_checkpoint(out, model, card)
    training_figure(result.history, f"{arch.name} on {data.path}", ctx.out_dir / "training.png")
    write_history(ctx.out_dir / "history.csv", result.history)
    write_json(ctx.out_dir / "metrics.json", finite({**_flat(val), "diverged": False, "split": "validation",
                                                     "checkpoint": str(out), "degenerate": bad}))
    o = val["overall"]
    summary = (f"# {cfg.experiment.get('name', 'train')}\n\n"
               f"{arch.name}: {parameter_count(model)} parameters; {len(data)} scenes ({data.path}); "
               f"{len(result.history)} epochs (best {result.best_epoch}), {result.seconds:.0f} s, "
               f"{result.seconds_per_10k_per_epoch:.2f} s per 10k samples per epoch.\n\n"
               f"Validation ({len(result.val_index)} scenes, threshold 0.5): accuracy {100 * o['accuracy']:.2f} %, "
               f"false feasible {100 * o['false_feasible_rate']:.2f} %, false infeasible "
               f"{100 * o['false_infeasible_rate']:.2f} %, ROC AUC {o['roc_auc']:.4f}.\n\n"
               f"Checkpoint: {out} (model card: {out.with_suffix('.md')}).\n\n"
               + (f"**Warning: the model is degenerate**: {bad}. The card says so, and the `{arch.name}` checker "
                  f"refuses it unless `checkers.{arch.name}.allow_degenerate=true`.\n\n" if bad else "")
               + "![training](training.png)\n")
    write_atomic(ctx.out_dir / "summary.md", summary)
    console.print(summary.replace("![training](training.png)\n", f"curves: {ctx.out_dir / 'training.png'}"), soft_wrap=True)
    return 0


def train_with_progress(data, arch, tsettings: dict, console, rows: list[dict] | None = None):
    """train() with a progress bar and a line per epoch on console; rows gets each finished epoch's record.

    Raises TrainingDiverged as soon as a loss stops being a finite number."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from tampkit.feasibility.training import train

    rows = rows if rows is not None else []
    console.print(f"training {arch.name} ({arch.image.name} image {arch.image.pixels[0]} x {arch.image.pixels[1]}) "
                  f"on {data.path}: {len(data)} scenes")
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.fields[info]}"), TimeElapsedColumn(), console=console) as bar:
        task = bar.add_task("epoch 1", total=None, info="")

        def progress(ev: dict) -> None:
            # a diverged training is stopped at once: nothing it makes could be used
            for what, k in (("training loss", "loss"), ("training loss", "train_loss"), ("validation loss", "val_loss")):
                if k in ev and not math.isfinite(ev[k]):
                    raise TrainingDiverged(ev["epoch"], what, ev[k], None if ev.get("done") else ev.get("batch"))
            if ev.get("done"):
                rows.append({k: v for k, v in ev.items() if k not in ("done", "best_epoch")})
                line = (f"{arch.name} epoch {ev['epoch']:3d}: train loss {ev['train_loss']:.4f}, validation loss "
                        f"{ev['val_loss']:.4f}, accuracy {100 * ev['val_accuracy']:.2f} %, false feasible "
                        f"{100 * ev['val_false_feasible_rate']:.2f} %, false infeasible "
                        f"{100 * ev['val_false_infeasible_rate']:.2f} % ({ev['seconds']:.1f} s)")
                bar.console.print(line, soft_wrap=True)
                return
            bar.update(task, description=f"{arch.name} epoch {ev['epoch']}", completed=ev["batch"],
                       total=ev["batches"], info=f"loss {ev['loss']:.4f}")

        return train(data, arch, tsettings, progress)


def model_card(data, arch, tsettings: dict, result, val: dict, bad: str) -> dict:
    """The model card of a network trained on data (what write_checkpoint stores beside its tensors)."""
    from tampkit import __version__
    from tampkit.feasibility.domain import trained_domain

    domain = trained_domain(data.arrays["boxes"][result.train_index], data.arrays["roles"][result.train_index],
                            data.setup.robot.base_pose.position, max(arch.image.size))
    card = {**_card_data(data),
            "command": _command(),
            "training": {**{k: tsettings[k] for k in ("batch_size", "lr", "split", "seed", "patience", "epochs",
                                                      "lr_decay", "lr_patience", "augment", "threads")},
                         "pos_weight": [round(w, 4) for w in result.pos_weight],
                         **({"init": str(tsettings["init"]), "init_sha256": _sha256_file(tsettings["init"])}
                            if tsettings.get("init") else {}),
                         "epochs_run": len(result.history), "best_epoch": result.best_epoch,
                         "seconds": round(result.seconds, 2),
                         "seconds_per_10k_per_epoch": round(result.seconds_per_10k_per_epoch, 3),
                         "train_scenes": int(len(result.train_index)), "validation_scenes": int(len(result.val_index))},
            "metrics": {"validation": {**val, "dataset": str(data.path)}},
            "trained_domain": domain.to_json(),
            **({"degenerate": bad} if bad else {}),
            "tampkit_version": __version__,
            "created": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}
    return finite(card)


def write_history(path: Path, history: list[dict]) -> None:
    """The per-epoch records of a training as CSV (atomically)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(history[0]))
    w.writeheader()
    w.writerows(finite(history))
    write_atomic(path, buf.getvalue())


def check_split(ctx: RunContext, settings: dict, path: Path) -> None:
    """Enough scenes for one batch and a validation split, known before a dataset is made or loaded."""
    from tampkit.experiments.datasets import QUICK_SIZE
    from tampkit.feasibility.dataset import read_manifest

    if (path / "manifest.json").is_file():
        n = read_manifest(path)["size"]
    else:
        n = int(ctx.cfg.dataset.size)
        n = min(n, QUICK_SIZE) if ctx.cfg.quick else n
    train_n = int(round(float(settings["split"]) * n))
    if train_n < int(settings["batch_size"]) or train_n == n:
        raise InputError(f"{n} scenes split at {settings['split']} give {train_n} to train on and {n - train_n} to "
                         f"validate: at least one batch (train.batch_size={settings['batch_size']}) and one "
                         "validation scene are needed", source="train.split" if train_n == n else "train.batch_size")


def _diverged(ctx: RunContext, exc: TrainingDiverged, rows: list[dict], settings: dict, out: Path,
              console) -> int:
    """A diverged training: metrics.json says so (no NaN in it), no checkpoint is written; exit status 1."""
    import sys

    reason = f"training diverged: {exc}"
    if rows:
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(finite(rows))
        write_atomic(ctx.out_dir / "history.csv", buf.getvalue())
    write_json(ctx.out_dir / "metrics.json", {"diverged": True, "reason": reason, "epoch": exc.epoch,
                                              "split": "validation", "checkpoint": None,
                                              "accuracy": None, "false_feasible_rate": None,
                                              "false_infeasible_rate": None, "roc_auc": None})
    hint = (f"lower train.lr (now {settings['lr']:g}) or train.pos_weight (now {settings['pos_weight']!r}); "
            f"no checkpoint was written ({out})")
    write_atomic(ctx.out_dir / "summary.md", f"# {ctx.cfg.experiment.get('name', 'train')}\n\n{reason}: {hint}.\n")
    print(f"tampkit: {reason}: {hint}", file=sys.stderr)
    return 1


def _sha256_file(path: str) -> str:
    import hashlib

    return hashlib.sha256(Path(path).expanduser().read_bytes()).hexdigest()


def _command() -> str:
    """The command line of this run, as far as Hydra knows it."""
    from hydra.core.hydra_config import HydraConfig

    try:
        return "tampkit run " + " ".join(HydraConfig.get().overrides.task)
    except ValueError:
        return ""


def _flat(m: dict) -> dict:
    """metrics.json: the overall rates at the top level, then per direction."""
    return {**{k: v for k, v in m["overall"].items()}, "threshold": m["threshold"],
            "per_direction": m["per_direction"]}


def run_evaluate(ctx: RunContext) -> int:
    """Evaluate a checkpoint on the dataset at checkers.NAME.beta and swept; write metrics.json and figures."""
    from rich.console import Console

    from tampkit.feasibility.checkpoint import load_checkpoint, urdf_sha256
    from tampkit.feasibility.evaluation import degenerate, evaluation_figure, metrics, predict, sweep
    from tampkit.feasibility.labels import FAILURES
    from tampkit.feasibility.learned import checker_settings, resolve_checkpoint

    cfg = ctx.cfg
    name = str(cfg.experiment.get("checker", "nfc"))
    settings = checker_settings(name, (plain(cfg.checkers) or {}).get(name, {}))
    key = f"checkers.{name}.checkpoint"
    ckpt = load_checkpoint(resolve_checkpoint(name, settings.checkpoint), key=key)
    data = open_dataset(ctx)
    want = (ckpt.card.get("robot") or {}).get("urdf_sha256")
    if want and urdf_sha256(data.setup.robot.urdf) != want:
        raise InputError(f"the dataset's robot is not the one checkpoint {ckpt.path} was trained for", source=key)
    console = Console(stderr=True)
    t0 = time.perf_counter()
    index = np.arange(len(data))
    probs = predict(ckpt.model, data, index, ckpt.arch)
    labels = data.arrays["feasible"]
    beta = float(settings.beta)
    m = metrics(probs, labels, beta)
    bad = degenerate(probs, labels, beta)
    # an occupied scene (the target inside another body) is answered by geometry in use, not by the network
    failures = data.arrays["failure"]
    asked = ~(failures == FAILURES.index("occupied")).all(axis=1)
    m_asked = metrics(probs[asked], labels[asked], beta) if asked.any() and not asked.all() else m
    wrong = (probs > beta) != labels.astype(bool)
    report = {**_flat(m), "sweep": sweep(probs, labels), "without_occupied": _flat(m_asked),
              "without_occupied_scenes": int(asked.sum()),
              "wrong_by_label": {kind: float(wrong[failures == k].mean())
                                 for k, kind in enumerate(FAILURES) if (failures == k).any()},
              "dataset": str(data.path), "scenes": len(data),
              "dataset_seed": data.manifest["seed"], "dataset_manifest_sha256": data.checksum(),
              "checkpoint": ckpt.path, "seconds": round(time.perf_counter() - t0, 3), "degenerate": bad}
    write_json(ctx.out_dir / "metrics.json", finite(report))
    if cfg.experiment.get("record_in_card"):
        from tampkit.feasibility.checkpoint import record_in_card

        record_in_card(ckpt.path, "metrics.held_out", finite({**m, "dataset": str(data.path), "scenes": len(data),
                                                        "command": _command(),
                                                        "dataset_seed": data.manifest["seed"],
                                                        "dataset_manifest_sha256": data.checksum()}))
        if bad:
            record_in_card(ckpt.path, "degenerate", bad)
        console.print(f"recorded these metrics in the model card of {ckpt.path}")
    evaluation_figure(probs, labels, f"{ckpt.arch.name} ({Path(ckpt.path).name}) on {data.path}",
                      ctx.out_dir / "evaluation.png")
    o = m["overall"]
    lines = [f"# {cfg.experiment.get('name', 'evaluate')}", "",
             f"{ckpt.path} on {data.path} ({len(data)} scenes, seed {data.manifest['seed']}), threshold {beta:g}:", "",
             "| | accuracy | false feasible | false infeasible | ROC AUC |", "|---|---|---|---|---|",
             f"| all | {100 * o['accuracy']:.2f} % | {100 * o['false_feasible_rate']:.2f} % | "
             f"{100 * o['false_infeasible_rate']:.2f} % | {o['roc_auc']:.4f} |"]
    for d, v in m["per_direction"].items():
        lines.append(f"| {d} | {100 * v['accuracy']:.2f} % | {100 * v['false_feasible_rate']:.2f} % | "
                     f"{100 * v['false_infeasible_rate']:.2f} % | {v['roc_auc']:.4f} |")
    a = m_asked["overall"]
    lines.append(f"| all but the {len(data) - int(asked.sum())} occupied scenes ({int(asked.sum())} scenes) | "
                 f"{100 * a['accuracy']:.2f} % | {100 * a['false_feasible_rate']:.2f} % | "
                 f"{100 * a['false_infeasible_rate']:.2f} % | {a['roc_auc']:.4f} |")
    lines += ["", "Occupied scenes (the target inside another body) are placing poses the `nfc` and `dvh` checkers "
              "refuse by geometry, whatever the network answers (`checkers.NAME.occupancy`).", "",
              "Wrong answers by the motion checker's label:", "", "| label | samples | wrong |", "|---|---:|---:|"]
    for k, kind in enumerate(FAILURES):
        n = int((failures == k).sum())
        if n:
            lines.append(f"| {kind} | {n} | {100 * report['wrong_by_label'][kind]:.2f} % |")
    if bad:
        lines += ["", f"**Warning: the model is degenerate on this data**: {bad}."]
    lines += ["", "The paper's NFC: 93.6 % accuracy, 3.65 % false feasible, 2.74 % false infeasible.", "",
              "![evaluation](evaluation.png)", ""]
    text = "\n".join(lines)
    write_atomic(ctx.out_dir / "summary.md", text)
    console.print(text.replace("![evaluation](evaluation.png)", f"figure: {ctx.out_dir / 'evaluation.png'}"), soft_wrap=True)
    return 0
