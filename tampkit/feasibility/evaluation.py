"""Evaluating a feasibility network: the paper's rates, ROC AUC, a threshold sweep, and their figures.

Every rate is a fraction of all (scene, direction) samples, as in the paper: accuracy (predicted as
labelled), false_feasible_rate (predicted feasible, labelled infeasible) and false_infeasible_rate
(predicted infeasible, labelled feasible) add up to 1. "Feasible" means probability > threshold.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tampkit.feasibility import images, symmetry
from tampkit.world.scene import DIRECTIONS

THRESHOLDS = np.round(np.linspace(0.0, 1.0, 101), 2)


def predict(model, data, index: np.ndarray, arch, base=None, *, batch: int = 256, logits: bool = False) -> np.ndarray:
    """Probabilities (or logits) (N, 5) of scenes `index` of a dataset."""
    import torch

    base = base if base is not None else data.setup.robot.base_pose
    a = data.arrays
    out = np.zeros((len(index), arch.outputs), np.float32)
    with torch.inference_mode():
        for b in range(0, len(index), batch):
            idx = index[b:b + batch]
            img, feat, g = images.network_inputs(a["boxes"][idx], a["roles"][idx], arch.image, base, arch.canonical)
            z = model(torch.from_numpy(img), torch.from_numpy(feat))
            v = (z if logits else torch.sigmoid(z)).numpy()
            out[b:b + len(idx)] = v if g is None else symmetry.to_original(v, g)
    return out


def confusion(probs: np.ndarray, labels: np.ndarray, threshold: float = 0.5) -> dict:
    """accuracy, false_feasible_rate, false_infeasible_rate (fractions of all samples) and the counts."""
    pred = np.asarray(probs) > threshold
    lab = np.asarray(labels).astype(bool)
    n = lab.size
    ff = int((pred & ~lab).sum())
    fi = int((~pred & lab).sum())
    return {"accuracy": (n - ff - fi) / n, "false_feasible_rate": ff / n, "false_infeasible_rate": fi / n,
            "samples": int(n), "feasible_labels": int(lab.sum()), "false_feasible": ff, "false_infeasible": fi}


def roc_auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve (the Mann-Whitney statistic, ties counted half); nan without both classes."""
    s = np.asarray(scores, np.float64).ravel()
    y = np.asarray(labels).astype(bool).ravel()
    pos, neg = int(y.sum()), int((~y).sum())
    if pos == 0 or neg == 0:
        return float("nan")
    # ranks 1..n, ties sharing their average rank
    _, inverse, counts = np.unique(s, return_inverse=True, return_counts=True)
    upper = np.cumsum(counts)
    ranks = (upper - (counts - 1) / 2.0)[inverse]
    return float((ranks[y].sum() - pos * (pos + 1) / 2) / (pos * neg))


def metrics(probs: np.ndarray, labels: np.ndarray, threshold: float = 0.5) -> dict:
    """The evaluation at one threshold, overall and per direction, with ROC AUC."""
    overall = {**confusion(probs, labels, threshold), "roc_auc": roc_auc(probs, labels)}
    per = {d: {**confusion(probs[:, k], labels[:, k], threshold), "roc_auc": roc_auc(probs[:, k], labels[:, k])}
           for k, d in enumerate(DIRECTIONS)}
    return {"threshold": threshold, "overall": overall, "per_direction": per}


AUC_FLOOR = 0.75          # below it a model ranks feasible and infeasible scenes barely better than chance
ONE_CLASS = 0.005         # a model that answers one class for all but this share of samples says nothing


def degenerate(probs: np.ndarray, labels: np.ndarray, threshold: float = 0.5) -> str:
    """Why a model's predictions are degenerate ("" when they are not): one class everywhere, or ROC AUC under AUC_FLOOR.

    Accuracy hides both: where 88 % of the labels are "infeasible", a model that rejects every
    query is 88 % accurate, and as a screen it rejects every step of every plan.
    """
    pred = np.asarray(probs) > threshold
    lab = np.asarray(labels).astype(bool)
    if pred.size == 0:
        return ""
    share = float(pred.mean())
    if lab.any() and not lab.all():
        if share < ONE_CLASS:
            return (f"it answers 'infeasible' to {100 * (1 - share):.1f} % of the samples at threshold "
                    f"{threshold:g} ({100 * lab.mean():.1f} % are feasible)")
        if share > 1 - ONE_CLASS:
            return (f"it answers 'feasible' to {100 * share:.1f} % of the samples at threshold {threshold:g} "
                    f"({100 * lab.mean():.1f} % are feasible)")
    auc = roc_auc(probs, labels)
    if auc == auc and auc < AUC_FLOOR:
        return f"ROC AUC {auc:.3f}, under the floor {AUC_FLOOR}"
    return ""


def sweep(probs: np.ndarray, labels: np.ndarray, thresholds=THRESHOLDS) -> list[dict]:
    """The overall rates at each threshold."""
    return [{"threshold": float(t), **{k: v for k, v in confusion(probs, labels, float(t)).items()
                                        if k.endswith("rate") or k == "accuracy"}} for t in thresholds]


def roc_points(scores: np.ndarray, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(false positive rate, true positive rate) over all thresholds."""
    s = np.asarray(scores).ravel()
    y = np.asarray(labels).astype(bool).ravel()
    order = np.argsort(-s, kind="mergesort")
    tp = np.cumsum(y[order])
    fp = np.cumsum(~y[order])
    return (np.concatenate([[0], fp / max(fp[-1], 1)]), np.concatenate([[0], tp / max(tp[-1], 1)]))


def evaluation_figure(probs: np.ndarray, labels: np.ndarray, title: str, path: str | Path) -> Path:
    """ROC curves per direction and the rates swept over the threshold, as PNG."""
    from tampkit.io import pyplot, save_png

    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.6))
    for k, d in enumerate(DIRECTIONS):
        fpr, tpr = roc_points(probs[:, k], labels[:, k])
        ax[0].plot(fpr, tpr, label=f"{d} (AUC {roc_auc(probs[:, k], labels[:, k]):.3f})")
    fpr, tpr = roc_points(probs, labels)
    ax[0].plot(fpr, tpr, "k--", label=f"all (AUC {roc_auc(probs, labels):.3f})")
    ax[0].set_xlabel("false positive rate (infeasible labels predicted feasible)")
    ax[0].set_ylabel("true positive rate")
    ax[0].set_title("ROC")
    ax[0].legend(fontsize=8)
    sw = sweep(probs, labels)
    t = [r["threshold"] for r in sw]
    ax[1].plot(t, [100 * (1 - r["accuracy"]) for r in sw], label="errors (1 - accuracy)")
    ax[1].plot(t, [100 * r["false_feasible_rate"] for r in sw], label="false feasible")
    ax[1].plot(t, [100 * r["false_infeasible_rate"] for r in sw], label="false infeasible")
    ax[1].axvline(0.5, color="grey", lw=0.8, ls=":")
    ax[1].set_xlabel("threshold beta (feasible if p > beta)")
    ax[1].set_ylabel("% of all samples")
    ax[1].set_ylim(0, max(5.0, 100 * min(0.2, max(1 - r["accuracy"] for r in sw[5:96]))))
    ax[1].set_title("rates against the threshold")
    ax[1].legend(fontsize=8)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return save_png(fig, path)


def training_figure(history: list[dict], title: str, path: str | Path) -> Path:
    """Training curves: losses and validation rates per epoch, as PNG."""
    from tampkit.io import pyplot, save_png

    plt = pyplot()
    ep = [h["epoch"] for h in history]
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.2))
    ax[0].plot(ep, [h["train_loss"] for h in history], label="train")
    ax[0].plot(ep, [h["val_loss"] for h in history], label="validation")
    ax[0].set_xlabel("epoch")
    ax[0].set_ylabel("weighted BCE")
    ax[0].set_title("loss")
    ax[0].legend()
    ax[1].plot(ep, [100 * (1 - h["val_accuracy"]) for h in history], label="errors (1 - accuracy)")
    ax[1].plot(ep, [100 * h["val_false_feasible_rate"] for h in history], label="false feasible")
    ax[1].plot(ep, [100 * h["val_false_infeasible_rate"] for h in history], label="false infeasible")
    ax[1].set_xlabel("epoch")
    ax[1].set_ylabel("% of validation samples (threshold 0.5)")
    ax[1].set_title("validation rates")
    ax[1].legend()
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return save_png(fig, path)
