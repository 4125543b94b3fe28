"""The nfc_vs_dvh experiment: the paper's Table I (the NFC against the DVH baseline) measured in one run.

    tampkit run +experiment=nfc_vs_dvh                                   (datasets made in the run folder)
    tampkit run +experiment=nfc_vs_dvh dataset.path=data/train experiment.held_out.path=data/test
    tampkit run +experiment=nfc_vs_dvh quick=true                        (tiny datasets, 1 epoch: a smoke test)

The NFC (object-centred 0.5 x 0.5 m image, 100 x 100) and the two DVH sizes (desktop images, 0.8 x 0.6 m
at 160 x 120 and 1.6 x 1.2 m at 320 x 240) are trained with the same train.* settings (epochs, seed,
split, weights) on the same training dataset (dataset.*: generated first when absent) and evaluated on
the same held-out dataset (experiment.held_out.*: the same sampler, its own seed; generated first when
absent). Per model, results.csv gets one row: image resolution, RAM per 10k samples, query time
(batched and single, tampkit's numpy forward pass as deployed, CPU seconds of one thread), parameters,
training time per 10k samples per epoch, and on the held-out set accuracy, false feasible, false
infeasible and ROC AUC. `experiment.shipped=true` adds a row for the NFC that ships with tampkit,
evaluated on the same held-out set.

The run folder gets results.csv, summary.md (Table I, tampkit's figures beside the paper's),
nfc_vs_dvh.png (ROC curves, error rates, costs relative to the NFC), models/NAME.safetensors with
their model cards (NAME.md) and training histories, predictions/NAME.npz (held-out probabilities, for
the report), and dataset/ and held_out/ unless paths were given. A model is the unit of work: a run
started again with the same settings (hydra.run.dir=DIR) skips the models results.csv already holds
and the datasets already made; `tampkit report DIR` rebuilds summary.md and the figure.
"""

from __future__ import annotations

import copy
import csv
import io
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from tampkit.config import plain
from tampkit.core.errors import InputError
from tampkit.experiments import RunContext
from tampkit.experiments.report import read_results
from tampkit.io import write_atomic

MODELS = ("nfc", "dvh", "dvh_wide")
SHIPPED_ROW = "nfc_shipped"
THRESHOLD = 0.5
FIELDS = ["experiment", "model", "status", "trained_here", "image", "window_m", "pixels", "parameters",
          "train_scenes", "validation_scenes", "held_out_scenes", "held_out_samples", "epochs_run", "best_epoch",
          "train_seconds", "train_s_per_10k_epoch", "train_cpu_s_per_10k_epoch",
          "ram_gib_per_10k", "ram_gib_per_10k_bytes", "query_ms_batched", "query_ms_single", "render_ms_batched",
          "query_batch", "threshold", "accuracy", "false_feasible", "false_infeasible", "roc_auc",
          "val_accuracy", "degenerate", "checkpoint", "dataset", "held_out"]
NUMBERS = {"parameters", "train_scenes", "validation_scenes", "held_out_scenes", "held_out_samples", "epochs_run",
           "best_epoch", "train_seconds", "train_s_per_10k_epoch", "train_cpu_s_per_10k_epoch", "ram_gib_per_10k",
           "ram_gib_per_10k_bytes", "query_ms_batched", "query_ms_single", "render_ms_batched", "query_batch",
           "threshold", "accuracy", "false_feasible", "false_infeasible", "roc_auc", "val_accuracy"}
_EXPERIMENT_KEYS = {"name", "runner", "models", "held_out", "shipped", "query", "quick"}
_HELD_OUT_KEYS = {"path", "size", "seed"}
_QUERY_KEYS = {"batch", "repeats", "singles"}
_QUICK_KEYS = {"size", "held_out_size", "epochs"}


@dataclass(frozen=True)
class ComparisonSettings:
    """The experiment's own settings (experiment.*), checked; quick=true already applied."""

    models: tuple[str, ...]
    train_size: int
    held_out_path: Path
    held_out_size: int
    held_out_seed: int
    epochs: int | None          # quick=true: at most this many epochs
    shipped: bool
    batch: int
    repeats: int
    singles: int


def _whole(value, key: str, least: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise InputError(f"expected a whole number of at least {least}, got {value!r}", source=key)
    return int(value)


def _keys(block, allowed: set[str], key: str) -> dict:
    if block is None:
        return {}
    if not isinstance(block, dict):
        raise InputError(f"expected a mapping with keys {', '.join(sorted(allowed))}, got {block!r}", source=key)
    unknown = sorted(set(block) - allowed)
    if unknown:
        raise InputError(f"unknown setting (expected one of: {', '.join(sorted(allowed))})",
                         source=f"{key}.{unknown[0]}")
    return block


def comparison_settings(ctx: RunContext) -> ComparisonSettings:
    """experiment.* of ctx, checked (InputError naming the key), with quick=true's reductions."""
    from tampkit.feasibility.architecture import ARCHITECTURES

    cfg = ctx.cfg
    exp = _keys(plain(cfg.experiment), _EXPERIMENT_KEYS, "experiment")
    models = exp.get("models", list(MODELS))
    if not isinstance(models, list) or not models or not all(isinstance(m, str) for m in models):
        raise InputError(f"expected a list of model names, got {models!r}", source="experiment.models")
    for m in models:
        if m not in ARCHITECTURES:
            raise InputError(f"unknown model {m!r} (models: {', '.join(ARCHITECTURES)})", source="experiment.models")
    if len(set(models)) != len(models):
        raise InputError(f"a model is named twice: {models}", source="experiment.models")
    held = _keys(exp.get("held_out"), _HELD_OUT_KEYS, "experiment.held_out")
    query = _keys(exp.get("query"), _QUERY_KEYS, "experiment.query")
    quick = _keys(exp.get("quick"), _QUICK_KEYS, "experiment.quick")
    shipped = exp.get("shipped", False)
    if not isinstance(shipped, bool):
        raise InputError(f"expected true or false, got {shipped!r}", source="experiment.shipped")
    path = held.get("path")
    if path is not None and not isinstance(path, str):
        raise InputError(f"expected a folder, got {path!r}", source="experiment.held_out.path")
    train_size = _whole(cfg.dataset.size, "dataset.size")
    held_size = _whole(held.get("size", 1000), "experiment.held_out.size")
    held_seed = _whole(held.get("seed", int(cfg.dataset.seed) + 1), "experiment.held_out.seed", 0)
    epochs = None
    if cfg.quick:
        train_size = min(train_size, _whole(quick.get("size", 40), "experiment.quick.size"))
        held_size = min(held_size, _whole(quick.get("held_out_size", 20), "experiment.quick.held_out_size"))
        epochs = _whole(quick.get("epochs", 1), "experiment.quick.epochs")
    return ComparisonSettings(tuple(models), train_size, Path(path) if path else ctx.out_dir / "held_out",
                              held_size, held_seed, epochs, shipped,
                              _whole(query.get("batch", 256), "experiment.query.batch"),
                              _whole(query.get("repeats", 7), "experiment.query.repeats"),
                              _whole(query.get("singles", 32), "experiment.query.singles"))


def _derived(ctx: RunContext, values: dict) -> RunContext:
    """ctx with some dataset.* settings replaced (the training set's size, the held-out set)."""
    cfg = copy.deepcopy(ctx.cfg)
    for key, value in values.items():
        OmegaConf.update(cfg, key, value, merge=False)
    return RunContext(cfg, ctx.out_dir, ctx.registry)


def _seed_of(path: Path, fallback: int) -> int:
    from tampkit.feasibility.dataset import read_manifest

    return int(read_manifest(path)["seed"]) if (path / "manifest.json").is_file() else fallback


def _train_settings(ctx: RunContext, s: ComparisonSettings) -> dict:
    """The train.* settings every model shares, checked; the model's own name goes in per model."""
    from tampkit.feasibility.training import check_settings

    settings = plain(ctx.cfg.train)
    for key in ("output", "init"):
        if settings.get(key):
            raise InputError(f"nfc_vs_dvh writes each model to models/NAME.safetensors and trains all of them from "
                             f"scratch; train.{key} does not apply", source=f"train.{key}")
    if (settings.get("model") or {}).get("image"):
        raise InputError("nfc_vs_dvh gives each model its own image; train.model.image does not apply",
                         source="train.model.image")
    tsettings = check_settings(settings)
    if s.epochs is not None:
        tsettings["epochs"] = min(int(tsettings["epochs"]), s.epochs)
    return tsettings


def run_nfc_vs_dvh(ctx: RunContext) -> int:
    """Make (or reuse) both datasets, train and evaluate each model not yet done, then write the report."""
    from rich.console import Console

    from tampkit.experiments.datasets import dataset_path
    from tampkit.experiments.learning import check_model, check_split, open_dataset

    console = Console(stderr=True)
    s = comparison_settings(ctx)
    tsettings = _train_settings(ctx, s)
    archs = {m: check_model({**(plain(ctx.cfg.train.model) or {}), "name": m}) for m in s.models}
    train_path = dataset_path(ctx)
    if train_path.resolve() == s.held_out_path.resolve():
        raise InputError(f"the held-out set is the training set ({train_path})", source="experiment.held_out.path")
    train_seed = _seed_of(train_path, int(ctx.cfg.dataset.seed))
    held_seed = _seed_of(s.held_out_path, s.held_out_seed)
    if train_seed == held_seed:
        raise InputError(f"the held-out set's seed is the training set's ({train_seed}): they would share scenes; "
                         "give experiment.held_out.seed another value", source="experiment.held_out.seed")
    train_ctx = _derived(ctx, {"dataset.size": s.train_size})
    held_ctx = _derived(ctx, {"dataset.path": str(s.held_out_path), "dataset.size": s.held_out_size,
                              "dataset.seed": s.held_out_seed})
    check_split(train_ctx, tsettings, train_path)
    data = open_dataset(train_ctx)
    held = open_dataset(held_ctx)
    if data.setup.to_json() != held.setup.to_json():
        raise InputError(f"the held-out set's robot set-up differs from the training set's ({train_path})",
                         source=str(s.held_out_path / "manifest.json"))
    results = ctx.out_dir / "results.csv"
    rows = _resume_rows(ctx.out_dir, console)
    done = {r["model"] for r in rows}
    wanted = [*s.models, *([SHIPPED_ROW] if s.shipped else [])]
    if done & set(wanted):
        console.print(f"resuming nfc_vs_dvh: {len(done & set(wanted))} of {len(wanted)} models already in {results}",
                      soft_wrap=True)
    (ctx.out_dir / "models").mkdir(exist_ok=True)
    (ctx.out_dir / "predictions").mkdir(exist_ok=True)
    for name in wanted:
        if name in done:
            continue
        if name == SHIPPED_ROW:
            row = _shipped_row(ctx, held, s, console)
            if row is None:
                continue
        else:
            row = _train_and_measure(ctx, name, archs[name], tsettings, data, held, s, console)
        rows.append(row)
        # the models' order, whatever order a resume made them in
        rows.sort(key=lambda r: wanted.index(r["model"]) if r["model"] in wanted else len(wanted))
        write_rows(results, rows)
    for p in rebuild(ctx.out_dir):
        console.print(f"wrote {p}", soft_wrap=True)
    # a model without results (a diverged training) fails the run, also when a resume finds its row
    return 0 if all(r["status"] == "ok" for r in rows if r["model"] in wanted) else 1


def _train_and_measure(ctx: RunContext, name: str, arch, tsettings: dict, data, held, s: ComparisonSettings,
                       console) -> dict:
    """Train one model, write its checkpoint, card, history and held-out predictions; its results row."""
    from tampkit.experiments.learning import TrainingDiverged, finite, model_card, train_with_progress, write_history
    from tampkit.feasibility.checkpoint import read_checkpoint, write_checkpoint
    from tampkit.feasibility.evaluation import degenerate, metrics, predict

    out = ctx.out_dir / "models" / f"{name}.safetensors"
    history: list[dict] = []
    try:
        result = train_with_progress(data, arch, tsettings, console, history)
    except TrainingDiverged as exc:
        console.print(f"{name}: training diverged ({exc}); no checkpoint", soft_wrap=True)
        if history:
            write_history(out.with_suffix(".history.csv"), history)
        return {**_describe(name, arch, data, held), "status": f"training diverged: {exc}", "trained_here": True}
    model = result.model
    labels_val = data.arrays["feasible"][result.val_index]
    val_probs = predict(model, data, result.val_index, arch)
    val = metrics(val_probs, labels_val, THRESHOLD)
    bad = degenerate(val_probs, labels_val, THRESHOLD)
    probs = predict(model, held, np.arange(len(held)), arch)
    labels = held.arrays["feasible"]
    m = metrics(probs, labels, THRESHOLD)
    held_bad = degenerate(probs, labels, THRESHOLD)
    card = model_card(data, arch, tsettings, result, val, bad)
    card["metrics"]["held_out"] = finite({**m, "dataset": str(held.path), "scenes": len(held),
                                          "dataset_seed": held.manifest["seed"],
                                          "dataset_manifest_sha256": held.checksum()})
    write_checkpoint(out, model, card)
    write_history(out.with_suffix(".history.csv"), result.history)
    _write_predictions(ctx.out_dir / "predictions" / f"{name}.npz", probs, labels)
    deployed = read_checkpoint(out)           # the costs are those of the file, run as the checkers run it
    row = {**_describe(name, arch, data, held), **_costs(deployed.arch, deployed.tensors, held, s),
           **_rates(m), "status": "ok", "trained_here": True,
           "train_scenes": len(result.train_index), "validation_scenes": len(result.val_index),
           "epochs_run": len(result.history), "best_epoch": result.best_epoch,
           "train_seconds": round(result.seconds, 2),
           "train_s_per_10k_epoch": round(result.seconds_per_10k_per_epoch, 3),
           "train_cpu_s_per_10k_epoch": round(result.cpu_seconds_per_10k_per_epoch, 3),
           "val_accuracy": val["overall"]["accuracy"], "degenerate": held_bad, "checkpoint": str(out)}
    console.print(f"{name}: held-out accuracy {100 * row['accuracy']:.2f} %, false feasible "
                  f"{100 * row['false_feasible']:.2f} %, false infeasible {100 * row['false_infeasible']:.2f} %, "
                  f"ROC AUC {row['roc_auc']:.4f}; forward pass {row['query_ms_batched']:.4f} ms per action "
                  f"(batch {s.batch}), {row['query_ms_single']:.4f} ms alone", soft_wrap=True)
    return row


def _shipped_row(ctx: RunContext, held, s: ComparisonSettings, console) -> dict | None:
    """The shipped NFC evaluated on the held-out set (None, with a note, when it is for another robot)."""
    from tampkit.feasibility.checkpoint import load_checkpoint, read_checkpoint, urdf_sha256
    from tampkit.feasibility.evaluation import degenerate, metrics, predict
    from tampkit.feasibility.learned import SHIPPED

    ckpt = load_checkpoint(SHIPPED["nfc"])
    want = (ckpt.card.get("robot") or {}).get("urdf_sha256")
    if want and urdf_sha256(held.setup.robot.urdf) != want:
        console.print(f"note: the shipped NFC is for another robot than the held-out set's; no {SHIPPED_ROW} row",
                      soft_wrap=True)
        return None
    probs = predict(ckpt.model, held, np.arange(len(held)), ckpt.arch)
    labels = held.arrays["feasible"]
    m = metrics(probs, labels, THRESHOLD)
    _write_predictions(ctx.out_dir / "predictions" / f"{SHIPPED_ROW}.npz", probs, labels)
    deployed = read_checkpoint(SHIPPED["nfc"])
    tr = ckpt.card.get("training") or {}
    row = {**_describe(SHIPPED_ROW, ckpt.arch, None, held), **_costs(deployed.arch, deployed.tensors, held, s),
           **_rates(m), "status": "ok", "trained_here": False,
           "train_scenes": tr.get("train_scenes", ""), "validation_scenes": tr.get("validation_scenes", ""),
           "epochs_run": tr.get("epochs_run", ""), "best_epoch": tr.get("best_epoch", ""),
           "train_seconds": tr.get("seconds", ""), "train_s_per_10k_epoch": tr.get("seconds_per_10k_per_epoch", ""),
           "dataset": (ckpt.card.get("dataset") or {}).get("path", ""),
           "val_accuracy": ((ckpt.card.get("metrics") or {}).get("validation") or {}).get("overall", {}).get("accuracy", ""),
           "degenerate": degenerate(probs, labels, THRESHOLD), "checkpoint": str(SHIPPED["nfc"])}
    console.print(f"{SHIPPED_ROW}: held-out accuracy {100 * row['accuracy']:.2f} %", soft_wrap=True)
    return row


def _describe(name: str, arch, data, held) -> dict:
    from tampkit.feasibility.costs import parameters

    return {"experiment": "nfc_vs_dvh", "model": name, "image": arch.image.name,
            "window_m": "x".join(f"{v:g}" for v in arch.image.size),
            "pixels": "x".join(str(v) for v in arch.image.pixels), "parameters": parameters(arch),
            "held_out_scenes": len(held), "held_out_samples": int(held.arrays["feasible"].size),
            "threshold": THRESHOLD, "dataset": str(data.path) if data is not None else "", "held_out": str(held.path)}


def _costs(arch, tensors, held, s: ComparisonSettings) -> dict:
    from tampkit.feasibility.costs import byte_image_bytes, measure

    n = min(len(held), s.batch)
    c = measure(arch, tensors, held.arrays["boxes"][:n], held.arrays["roles"][:n], held.setup.robot.base_pose,
                batch=s.batch, repeats=s.repeats, singles=s.singles)
    return {"ram_gib_per_10k": round(c.input_bytes * 1e4 / 2**30, 4),
            "ram_gib_per_10k_bytes": round(byte_image_bytes(arch) * 1e4 / 2**30, 4),
            "query_ms_batched": round(c.forward_ms_batched, 5), "query_ms_single": round(c.forward_ms_single, 5),
            "render_ms_batched": round(c.render_ms_batched, 5), "query_batch": c.batch}


def _rates(m: dict) -> dict:
    o = m["overall"]
    return {"accuracy": o["accuracy"], "false_feasible": o["false_feasible_rate"],
            "false_infeasible": o["false_infeasible_rate"], "roc_auc": o["roc_auc"]}


def _write_predictions(path: Path, probs: np.ndarray, labels: np.ndarray) -> None:
    buf = io.BytesIO()
    np.savez_compressed(buf, probs=np.asarray(probs, np.float32), labels=np.asarray(labels, bool))
    write_atomic(path, buf.getvalue())


# ---------------------------------------------------------------------------------------------
# results.csv


def write_rows(path: Path, rows: list[dict]) -> None:
    """results.csv (one row per model), atomically."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=FIELDS, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None or (isinstance(v, float) and not math.isfinite(v)) else v)
                    for k, v in r.items()})
    write_atomic(path, buf.getvalue())


def _parse(key: str, value: str, where: str, line: int):
    if key == "trained_here":
        if value not in ("True", "False"):
            raise InputError(f"trained_here: expected True or False, got {value!r}", source=where, line=line)
        return value == "True"
    if key in NUMBERS and value != "":
        try:
            number = float(value)
        except ValueError:
            raise InputError(f"{key}: expected a number, got {value!r}", source=where, line=line) from None
        return int(number) if number.is_integer() and "." not in value and "e" not in value.lower() else number
    return value


def read_rows(path: Path) -> list[dict]:
    """The rows of an nfc_vs_dvh results.csv, numbers parsed; InputError naming the line at the first bad one."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            raw = [(reader.line_num, r) for r in reader]
            header = reader.fieldnames or []
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte {exc.start}: {exc.reason})", source=str(path)) from None
    except csv.Error as exc:
        raise InputError(f"not a CSV file ({exc})", source=str(path)) from None
    except OSError as exc:
        raise InputError(f"cannot be read ({exc.strerror or exc})", source=str(path)) from None
    missing = [k for k in ("experiment", "model", "status") if k not in header]
    if missing:
        raise InputError(f"missing column {missing[0]!r}: not an nfc_vs_dvh results.csv", source=str(path), line=1)
    rows = []
    for line, r in raw:
        if None in r or any(v is None for v in r.values()):
            raise InputError("malformed row (wrong number of fields)", source=str(path), line=line)
        row = {k: _parse(k, v, str(path), line) for k, v in r.items()}
        if not row["model"]:
            raise InputError("model: empty", source=str(path), line=line)
        if row["status"] == "ok":
            for k in ("accuracy", "false_feasible", "false_infeasible", "parameters"):
                if row.get(k, "") == "":
                    raise InputError(f"{k}: missing in a row whose status is ok", source=str(path), line=line)
        rows.append(row)
    return rows


def _resume_rows(out_dir: Path, console) -> list[dict]:
    """The rows of out_dir/results.csv to keep: complete, one per model, their files present."""
    path = out_dir / "results.csv"
    if not path.is_file():
        return []
    kept, seen, dropped = [], set(), []
    for r in read_rows(path):
        name = str(r["model"])
        files = [out_dir / "predictions" / f"{name}.npz"]
        if r.get("trained_here"):
            files.append(out_dir / "models" / f"{name}.safetensors")
        if name in seen:
            dropped.append(f"{name}: a repeat")
        elif r["status"] == "ok" and not all(f.is_file() for f in files):
            dropped.append(f"{name}: {next(f for f in files if not f.is_file())} is missing")
        else:
            seen.add(name)
            kept.append(r)
    if dropped:
        console.print(f"note: {path}: dropping {len(dropped)} row(s), to make again ({'; '.join(dropped)})",
                      soft_wrap=True)
        write_rows(path, kept)
    return kept


# ---------------------------------------------------------------------------------------------
# The report: summary.md and nfc_vs_dvh.png from results.csv (and the held-out predictions)


_LABELS = {"nfc": "NFC", "dvh": "DVH", "dvh_wide": "DVH", SHIPPED_ROW: "NFC (shipped)"}


def _label(row: dict) -> str:
    return f"{_LABELS.get(str(row['model']), str(row['model']))} {str(row['window_m']).replace('x', ' x ')} m"


def _pct(v) -> str:
    return f"{100 * v:.2f} %" if isinstance(v, (int, float)) and math.isfinite(v) else "-"


def _num(v, fmt: str) -> str:
    return fmt.format(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else "-"


def _predictions(run_dir: Path, name: str):
    path = run_dir / "predictions" / f"{name}.npz"
    if not path.is_file():
        return None
    try:
        with np.load(path) as z:
            probs, labels = np.asarray(z["probs"], np.float64), np.asarray(z["labels"], bool)
    except Exception as exc:          # a damaged file: numpy raises several kinds
        raise InputError(f"unreadable predictions ({type(exc).__name__}: {exc})", source=str(path)) from None
    if probs.shape != labels.shape or probs.ndim != 2:
        raise InputError(f"probabilities {probs.shape} and labels {labels.shape} do not match", source=str(path))
    return probs, labels


def accuracy_difference(a, b, draws: int = 2000, seed: int = 0) -> tuple[float, float, float]:
    """Accuracy of predictions a minus b on the same samples ((probs, labels) each), with a 95 % interval
    from a paired bootstrap over scenes (rows): (difference, low, high), as fractions."""
    ca = ((a[0] > THRESHOLD) == a[1]).sum(axis=1).astype(np.float64)
    cb = ((b[0] > THRESHOLD) == b[1]).sum(axis=1).astype(np.float64)
    d = ca - cb
    per = a[1].shape[1]
    rng = np.random.default_rng(seed)
    boot = d[rng.integers(0, len(d), (draws, len(d)))].mean(axis=1) / per
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return float(d.mean() / per), float(lo), float(hi)


def _training_key(nfc: dict, others: list[dict]) -> str:
    """The training-time column to compare: CPU seconds where every model has them (the machine's load
    inflates wall time unevenly between models trained one after the other), else wall seconds."""
    cpu = "train_cpu_s_per_10k_epoch"
    have = all(isinstance(r.get(cpu), (int, float)) and not isinstance(r.get(cpu), bool) for r in (nfc, *others))
    return cpu if have else "train_s_per_10k_epoch"


def summary_markdown(rows: list[dict], run_dir: Path) -> str:
    """Table I: tampkit's measured figures per model beside the paper's, costs relative to the NFC, the verdict."""
    from tampkit.experiments.reference import PAPER_TABLE_I

    ok = [r for r in rows if r["status"] == "ok"]
    lines = ["# nfc_vs_dvh: Table I, the NFC against the DVH baseline", ""]
    trained = [r for r in ok if r.get("trained_here")]
    if trained:
        r0 = trained[0]
        lines += [f"Trained on {r0['dataset']} ({r0['train_scenes']} scenes to train, {r0['validation_scenes']} to "
                  f"validate), the same settings for each model; evaluated on the held-out set {r0['held_out']} "
                  f"({r0['held_out_scenes']} scenes, {r0['held_out_samples']} (scene, direction) samples) at threshold "
                  f"{r0['threshold']:g}. tampkit's figures were measured on this machine; the paper's are its Table I "
                  "and, for the NFC's rates, its text. Rates are fractions of all samples.", ""]
    cols = []
    for r in ok:
        cols.append((r, PAPER_TABLE_I.get(str(r["model"]))))
    head = "| |" + "".join(f" {_label(r)} |" + (" paper |" if p else "") for r, p in cols)
    lines += [head, "|---|" + "".join("---|" + ("---|" if p else "") for _, p in cols)]

    def line(title: str, ours, theirs) -> None:
        cells = []
        for r, p in cols:
            cells.append(ours(r))
            if p:
                cells.append(theirs(p))
        lines.append(f"| {title} | " + " | ".join(cells) + " |")

    line("image resolution", lambda r: str(r["pixels"]).replace("x", " x "), lambda p: f"{p[0][0]} x {p[0][1]}")
    line("RAM per 10k samples (GiB; float32 inputs as rendered)", lambda r: _num(r["ram_gib_per_10k"], "{:.2f}"),
         lambda p: f"{p[1]:.2f}")
    line("  the same at one byte per pixel and channel (GiB)", lambda r: _num(r["ram_gib_per_10k_bytes"], "{:.2f}"),
         lambda p: f"{p[1]:.2f}")
    line(f"query time, batched (ms per action; forward pass)", lambda r: _num(r["query_ms_batched"], "{:.4f}"),
         lambda p: f"{p[2]:.3f}")
    line("query time, single (ms; forward pass of one action)", lambda r: _num(r["query_ms_single"], "{:.4f}"),
         lambda p: "-")
    line("  rendering the inputs, batched (ms per action)", lambda r: _num(r["render_ms_batched"], "{:.4f}"),
         lambda p: "-")
    line("parameters", lambda r: _num(r["parameters"], "{:,}"), lambda p: f"{p[3]:,}")
    line("training time per 10k samples per epoch (s, wall)", lambda r: _num(r["train_s_per_10k_epoch"], "{:.1f}")
         + ("" if r.get("trained_here") else " *"), lambda p: f"{p[4]:.1f}")
    line("  the same in CPU seconds", lambda r: _num(r["train_cpu_s_per_10k_epoch"], "{:.1f}"), lambda p: "-")
    line("accuracy", lambda r: _pct(r["accuracy"]), lambda p: _pct(p[5]) if p[5] is not None else "-")
    line("false feasible", lambda r: _pct(r["false_feasible"]), lambda p: _pct(p[6]) if p[6] is not None else "-")
    line("false infeasible", lambda r: _pct(r["false_infeasible"]), lambda p: _pct(p[7]) if p[7] is not None else "-")
    line("ROC AUC", lambda r: _num(r["roc_auc"], "{:.4f}"), lambda p: "-")
    line("epochs (best)", lambda r: f"{r['epochs_run']} ({r['best_epoch']})" if r["epochs_run"] != "" else "-",
         lambda p: "-")
    if any(not r.get("trained_here") for r in ok):
        shipped = next(r for r in ok if not r.get("trained_here"))
        lines += ["", f"\\* {_label(shipped)}: the NFC that ships with tampkit ({shipped['checkpoint']}), trained "
                  f"elsewhere ({shipped['train_scenes']} scenes of {shipped['dataset']}); its training time is its "
                  "card's, on the machine and load of that day."]
    nfc = next((r for r in ok if r["model"] == "nfc"), None)
    others = [r for r in ok if r.get("trained_here") and r["model"] != "nfc"]
    if nfc and others:
        lines += ["", "Costs relative to the NFC (tampkit / the paper):", "",
                  "| | " + " | ".join(_label(r) for r in others) + " |", "|---|" + "---|" * len(others)]
        train_key = _training_key(nfc, others)
        for title, key, idx in (("RAM per sample", "ram_gib_per_10k", 1), ("query time, batched", "query_ms_batched", 2),
                                ("parameters", "parameters", 3),
                                (f"training time per sample ({'CPU' if train_key.startswith('train_cpu') else 'wall'})",
                                 train_key, 4)):
            cells = []
            for r in others:
                p, q = PAPER_TABLE_I.get(str(r["model"])), PAPER_TABLE_I["nfc"]
                ours = _num(r[key] / nfc[key], "{:.2f}x") if isinstance(r[key], (int, float)) and nfc[key] else "-"
                cells.append(f"{ours} / {p[idx] / q[idx]:.2f}x" if p else ours)
            lines.append(f"| {title} | " + " | ".join(cells) + " |")
        lines += ["", "Accuracy, NFC against each DVH (same held-out samples; the interval is a paired bootstrap "
                  "over held-out scenes, 2,000 draws):", ""]
        pn = _predictions(run_dir, "nfc")
        for r in others:
            diff = 100 * (nfc["accuracy"] - r["accuracy"])
            verdict = "the NFC at least as accurate" if diff >= 0 else "the NFC less accurate"
            text = f"- {_label(nfc)} against {_label(r)}: {diff:+.2f} points ({verdict})"
            po = _predictions(run_dir, str(r["model"]))
            if pn is not None and po is not None and pn[1].shape == po[1].shape and (pn[1] == po[1]).all():
                d, lo, hi = accuracy_difference(pn, po)
                sign = ("within the noise of this held-out set" if lo <= 0 <= hi else
                        "the NFC more accurate beyond that noise" if lo > 0 else "the DVH more accurate beyond that noise")
                text += f"; 95 % interval {100 * lo:+.2f} to {100 * hi:+.2f} points: {sign}"
            text += f"; ROC AUC {_num(nfc['roc_auc'], '{:.4f}')} against {_num(r['roc_auc'], '{:.4f}')}"
            lines.append(text + ".")
    from tampkit.feasibility.architecture import ARCHITECTURES
    from tampkit.feasibility.costs import parameters

    paper_sized = [parameters(replace(ARCHITECTURES[m], hidden=(50, 50, 50, 50))) for m in MODELS]
    lines += ["", "How each figure is measured:", "",
              "- RAM: the bytes of one sample's network input (two image channels and the 3-d feature, float32 as "
              "tampkit renders them) times 10,000. tampkit renders images batch by batch and never holds them; "
              "the paper's figures equal two channels at one byte per pixel (the second line).",
              "- query time: tampkit's numpy forward pass (what the `nfc` and `dvh` checkers run) on held-out "
              "inputs, CPU seconds of one thread (BLAS held to one thread), median of repeats; batched in "
              f"batches of {ok[0]['query_batch'] if ok else '-'}, single one action per call. Rendering is listed "
              "apart: the checker pays it too.",
              "- parameters: of the networks as trained (train.model.*). With the paper's four hidden layers of 50 "
              f"they would be {paper_sized[0]:,} / {paper_sized[1]:,} / {paper_sized[2]:,}: the paper's counts less "
              "5,724 each (tampkit/feasibility/models.py).",
              "- training time: wall seconds of the training passes (rendering and augmentation included; "
              "validation excluded) per 10,000 training samples per epoch, and the CPU seconds of the process; the "
              "wall figure moves with the machine's load.",
              "- accuracy, false feasible, false infeasible, ROC AUC: on the held-out set, all five directions "
              "pooled.", ""]
    bad = [r for r in ok if r.get("degenerate")]
    if bad:
        lines += ["**Degenerate on the held-out set** (its rates say little: train longer or on more data):", ""]
        lines += [f"- {_label(r)}: {r['degenerate']}" for r in bad] + [""]
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        lines += ["Models without results:", ""] + [f"- {r['model']}: {r['status']}" for r in failed] + [""]
    lines += ["![nfc_vs_dvh](nfc_vs_dvh.png)", ""]
    return "\n".join(lines)


def figure(rows: list[dict], run_dir: Path, path: Path) -> Path:
    """ROC curves on the held-out set, the error rates, and the costs relative to the NFC beside the paper's."""
    from tampkit.experiments.reference import PAPER_TABLE_I
    from tampkit.feasibility.evaluation import roc_auc, roc_points
    from tampkit.io import pyplot, save_png

    plt = pyplot()
    ok = [r for r in rows if r["status"] == "ok"]
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    for r in ok:
        p = _predictions(run_dir, str(r["model"]))
        if p is None:
            continue
        fpr, tpr = roc_points(p[0], p[1])
        ax[0].plot(fpr, tpr, label=f"{_label(r)} (AUC {roc_auc(p[0], p[1]):.3f})")
    ax[0].plot([0, 1], [0, 1], color="grey", lw=0.6, ls=":")
    ax[0].set_xlabel("false positive rate (infeasible labels predicted feasible)")
    ax[0].set_ylabel("true positive rate")
    ax[0].set_title("ROC on the held-out set")
    ax[0].legend(fontsize=8)
    names = [_label(r) for r in ok] + ["NFC (paper)"]
    x = np.arange(len(names))
    w = 0.38
    paper = PAPER_TABLE_I["nfc"]
    ff = [100 * r["false_feasible"] for r in ok] + [100 * paper[6]]
    fi = [100 * r["false_infeasible"] for r in ok] + [100 * paper[7]]
    ax[1].bar(x - w / 2, ff, w, label="false feasible")
    ax[1].bar(x + w / 2, fi, w, label="false infeasible")
    for k, r in enumerate(ok):
        ax[1].text(k, max(ff[k], fi[k]) * 1.02 + 0.05, f"{100 * r['accuracy']:.1f} %", ha="center", fontsize=8)
    ax[1].text(len(ok), max(ff[-1], fi[-1]) * 1.02 + 0.05, f"{100 * paper[5]:.1f} %", ha="center", fontsize=8)
    ax[1].set_ylim(0, 1.12 * max(ff + fi))
    ax[1].set_xticks(x, names, rotation=15, fontsize=8)
    ax[1].set_ylabel("% of held-out samples (accuracy above each pair)")
    ax[1].set_title(f"errors at threshold {THRESHOLD:g}")
    ax[1].legend(fontsize=8)
    nfc = next((r for r in ok if r["model"] == "nfc"), None)
    others = [r for r in ok if r.get("trained_here") and r["model"] != "nfc"]
    if nfc and others:
        keys = [("RAM", "ram_gib_per_10k", 1), ("query", "query_ms_batched", 2), ("parameters", "parameters", 3),
                ("training (CPU)" if _training_key(nfc, others).startswith("train_cpu") else "training (wall)",
                 _training_key(nfc, others), 4)]
        bw = 0.8 / (2 * len(others))
        for j, r in enumerate(others):
            p = PAPER_TABLE_I.get(str(r["model"]))
            ours = [r[k] / nfc[k] if isinstance(r[k], (int, float)) and nfc[k] else np.nan for _, k, _ in keys]
            xs = np.arange(len(keys)) - 0.4 + bw * (2 * j + 0.5)
            bars = ax[2].bar(xs, ours, bw, label=f"{_label(r)}: tampkit")
            if p:
                ax[2].bar(xs + bw, [p[i] / paper[i] for _, _, i in keys], bw, color=bars[0].get_facecolor(),
                          alpha=0.45, hatch="//", label=f"{_label(r)}: paper")
        ax[2].axhline(1.0, color="grey", lw=0.8)
        ax[2].set_xticks(np.arange(len(keys)), [k[0] for k in keys])
        ax[2].set_yscale("log")
        from matplotlib.ticker import NullFormatter, NullLocator

        top = max([b.get_height() for b in ax[2].patches if np.isfinite(b.get_height())] + [1.0])
        ticks = [t for t in (0.5, 1, 2, 4, 8, 16, 32, 64) if t <= 1.5 * top]
        ax[2].set_ylim(min(0.8, 0.8 * min(b.get_height() for b in ax[2].patches)), 3.5 * top)   # room for the legend
        ax[2].yaxis.set_minor_locator(NullLocator())
        ax[2].yaxis.set_minor_formatter(NullFormatter())
        ax[2].set_yticks(ticks, [f"{t:g}x" for t in ticks])
        ax[2].set_ylabel("cost relative to the NFC (x)")
        ax[2].set_title("costs relative to the NFC")
        ax[2].legend(fontsize=7, loc="upper left", ncol=2)
    else:
        ax[2].set_axis_off()
    fig.suptitle("nfc_vs_dvh: Table I measured", fontsize=11)
    fig.tight_layout()
    return save_png(fig, path)


def rebuild(run_dir: str | Path) -> list[Path]:
    """Write summary.md and nfc_vs_dvh.png from run_dir's results.csv and held-out predictions."""
    run_dir = Path(run_dir)
    rows = read_results(run_dir, read_rows)
    written = [write_atomic(run_dir / "summary.md", summary_markdown(rows, run_dir))]
    written.append(figure(rows, run_dir, run_dir / "nfc_vs_dvh.png"))
    return written
