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
import time
from pathlib import Path

import numpy as np

from tampkit.config import plain
from tampkit.errors import InputError
from tampkit.experiments import ExperimentSpec, RunContext
from tampkit.io import write_atomic, write_json

QUICK_EPOCHS = 2


def _dataset(ctx: RunContext):
    """The dataset the settings name, generated first when absent; verified."""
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
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from tampkit import __version__
    from tampkit.feasibility.checkpoint import write_checkpoint
    from tampkit.feasibility.domain import trained_domain
    from tampkit.feasibility.evaluation import degenerate, metrics, predict, training_figure
    from tampkit.feasibility.models import architecture, parameter_count
    from tampkit.feasibility.training import check_settings, train

    cfg = ctx.cfg
    settings = plain(cfg.train)
    arch = architecture(settings.get("model") or {})
    if cfg.quick:
        settings["epochs"] = min(int(settings["epochs"]), QUICK_EPOCHS)
    tsettings = check_settings(settings)
    data = _dataset(ctx)
    out = Path(settings["output"]) if settings.get("output") else ctx.out_dir / f"{arch.name}.safetensors"
    console = Console(stderr=True)
    console.print(f"training {arch.name} ({arch.image.name} image {arch.image.pixels[0]} x {arch.image.pixels[1]}) "
                  f"on {data.path}: {len(data)} scenes")
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.fields[info]}"), TimeElapsedColumn(), console=console) as bar:
        task = bar.add_task("epoch 1", total=None, info="")

        def progress(ev: dict) -> None:
            if ev.get("done"):
                line = (f"epoch {ev['epoch']:3d}: train loss {ev['train_loss']:.4f}, validation loss "
                        f"{ev['val_loss']:.4f}, accuracy {100 * ev['val_accuracy']:.2f} %, false feasible "
                        f"{100 * ev['val_false_feasible_rate']:.2f} %, false infeasible "
                        f"{100 * ev['val_false_infeasible_rate']:.2f} % ({ev['seconds']:.1f} s)")
                bar.console.print(line, soft_wrap=True)
                return
            bar.update(task, description=f"epoch {ev['epoch']}", completed=ev["batch"], total=ev["batches"],
                       info=f"loss {ev['loss']:.4f}")

        result = train(data, arch, tsettings, progress)
    model = result.model
    probs = predict(model, data, result.val_index, arch)
    val = metrics(probs, data.arrays["feasible"][result.val_index], 0.5)
    bad = degenerate(probs, data.arrays["feasible"][result.val_index], 0.5)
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
    write_checkpoint(out, model, card)
    training_figure(result.history, f"{arch.name} on {data.path}", ctx.out_dir / "training.png")
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(result.history[0]))
    w.writeheader()
    w.writerows(result.history)
    write_atomic(ctx.out_dir / "history.csv", buf.getvalue())
    write_json(ctx.out_dir / "metrics.json", {**_flat(val), "split": "validation", "checkpoint": str(out),
                                              "degenerate": bad})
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
    from tampkit.feasibility.learned import checker_settings, resolve_checkpoint

    cfg = ctx.cfg
    name = str(cfg.experiment.get("checker", "nfc"))
    settings = checker_settings(name, (plain(cfg.checkers) or {}).get(name, {}))
    key = f"checkers.{name}.checkpoint"
    ckpt = load_checkpoint(resolve_checkpoint(name, settings["checkpoint"]), key=key)
    data = _dataset(ctx)
    want = (ckpt.card.get("robot") or {}).get("urdf_sha256")
    if want and urdf_sha256(data.setup.robot.urdf) != want:
        raise InputError(f"the dataset's robot is not the one checkpoint {ckpt.path} was trained for", source=key)
    console = Console(stderr=True)
    t0 = time.perf_counter()
    index = np.arange(len(data))
    probs = predict(ckpt.model, data, index, ckpt.arch)
    labels = data.arrays["feasible"]
    beta = float(settings["beta"])
    m = metrics(probs, labels, beta)
    bad = degenerate(probs, labels, beta)
    report = {**_flat(m), "sweep": sweep(probs, labels), "dataset": str(data.path), "scenes": len(data),
              "dataset_seed": data.manifest["seed"], "dataset_manifest_sha256": data.checksum(),
              "checkpoint": ckpt.path, "seconds": round(time.perf_counter() - t0, 3), "degenerate": bad}
    write_json(ctx.out_dir / "metrics.json", report)
    if cfg.experiment.get("record_in_card"):
        from tampkit.feasibility.checkpoint import record_in_card

        record_in_card(ckpt.path, "metrics.held_out", {**m, "dataset": str(data.path), "scenes": len(data),
                                                        "command": _command(),
                                                        "dataset_seed": data.manifest["seed"],
                                                        "dataset_manifest_sha256": data.checksum()})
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
    if bad:
        lines += ["", f"**Warning: the model is degenerate on this data**: {bad}."]
    lines += ["", "The paper's NFC: 93.6 % accuracy, 3.65 % false feasible, 2.74 % false infeasible.", "",
              "![evaluation](evaluation.png)", ""]
    text = "\n".join(lines)
    write_atomic(ctx.out_dir / "summary.md", text)
    console.print(text.replace("![evaluation](evaluation.png)", f"figure: {ctx.out_dir / 'evaluation.png'}"), soft_wrap=True)
    return 0


SPECS = [ExperimentSpec("train", run_train, "train a learned feasibility checker (train_nfc, train_dvh)"),
         ExperimentSpec("evaluate", run_evaluate, "evaluate a learned checker on a dataset (evaluate_nfc, evaluate_dvh)")]
