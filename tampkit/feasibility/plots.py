"""Figures of feasibility data: one sample's images and labels, and a dataset's label mix beside the paper's."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tampkit.feasibility import images
from tampkit.feasibility.labels import FAILURE_TEXT, FAILURES
from tampkit.feasibility.sampler import ROLES, SUPPORT, TARGET
from tampkit.io import pyplot, save_png
from tampkit.world.scene import DIRECTIONS

_FAILURE_COLORS = ["#2ca02c", "#bbbbbb", "#7f7f7f", "#d62728", "#ff7f0e", "#9467bd", "#8c564b", "#1f77b4"]


def sample_figure(boxes: np.ndarray, roles: np.ndarray, feasible, failure, base, title: str,
                  path: str | Path) -> Path:
    """A sample's NFC image (both channels), its desktop image, a map of the scene and its labels, as PNG."""
    plt = pyplot()
    obj = images.render(boxes, roles, images.OBJECT_IMAGE)
    desk = images.render(boxes, roles, images.DESK_IMAGE)
    feat = images.features(boxes, roles, base)
    fig, ax = plt.subplots(1, 4, figsize=(17, 4.6))
    vmax = max(float(obj.max()), float(desk.max()), 0.05)
    vmin = float(min(obj.min(), desk.min()))
    for k, (img, name) in enumerate([(obj[0], "NFC channel 0: the target"), (obj[1], "NFC channel 1: other bodies")]):
        extent = _extent(boxes, roles, images.OBJECT_IMAGE)
        im = ax[k].imshow(img, origin="lower", extent=extent, vmin=vmin, vmax=vmax, cmap="viridis")
        ax[k].set_title(name, fontsize=10)
        ax[k].set_xlabel("x (m)")
    ax[0].set_ylabel("y (m)")
    fig.colorbar(im, ax=ax[1], fraction=0.046, label=f"height / {images.OBJECT_IMAGE.height_scale} m")
    extent = _extent(boxes, roles, images.DESK_IMAGE)
    ax[2].imshow(desk[0] + desk[1] * (desk[0] == 0), origin="lower", extent=extent, vmin=vmin, vmax=vmax)
    ax[2].set_title("DVH desktop image, 0.8 x 0.6 m", fontsize=10)
    ax[2].set_xlabel("x (m)")
    _map(ax[3], boxes, roles, base)
    lines = [f"{d}: {'feasible' if feasible[k] else FAILURE_TEXT[FAILURES[int(failure[k])]]}"
             for k, d in enumerate(DIRECTIONS)]
    ax[3].text(1.04, 0.98, "labels\n" + "\n".join(lines) + f"\n\nfeature (base frame):\n"
               f"({feat[0]:.3f}, {feat[1]:.3f}, {feat[2]:.3f}) m", transform=ax[3].transAxes, va="top", fontsize=9,
               family="monospace")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return save_png(fig, path)


def _extent(boxes, roles, spec: images.ImageSpec) -> list[float]:
    c = images.window_centres(boxes, roles, spec)[0]
    return [c[0] - spec.size[0] / 2, c[0] + spec.size[0] / 2, c[1] - spec.size[1] / 2, c[1] + spec.size[1] / 2]


def _map(ax, boxes, roles, base) -> None:
    """Top-down map of the whole scene: robot base, bodies by role, the NFC window."""
    from matplotlib.patches import Circle, Rectangle

    colours = {"static": "#555555", "support": "#c49a6c", "target": "#2ca02c", "neighbour": "#1f77b4"}
    for row, role in zip(boxes, roles):
        if role == 0:
            continue
        name = ROLES[int(role)]
        ax.add_patch(Rectangle((row[0] - row[3], row[1] - row[4]), 2 * row[3], 2 * row[4],
                               angle=float(np.degrees(row[6])), rotation_point="center",
                               facecolor=colours[name], edgecolor="k", lw=0.5, alpha=0.85,
                               zorder=1 if role == SUPPORT else 2))
    t = boxes[int(np.argmax(roles == TARGET))]
    w = images.OBJECT_IMAGE.size[0] / 2
    ax.add_patch(Rectangle((t[0] - w, t[1] - w), 2 * w, 2 * w, fill=False, ls="--", ec="r", lw=1, zorder=3))
    bx, by = base.position[0], base.position[1]
    ax.add_patch(Circle((bx, by), 0.06, color="k", zorder=3))
    ax.set_xlim(bx - 1.3, bx + 1.3)
    ax.set_ylim(by - 1.3, by + 1.3)
    ax.set_aspect("equal")
    ax.set_title("scene from above (robot base black, NFC window dashed)", fontsize=10)
    ax.set_xlabel("x (m)")


def label_mix_figure(manifest: dict, path: str | Path) -> Path:
    """Per direction: feasible share beside the paper's, and the failure kinds stacked, as PNG."""
    from tampkit.feasibility.dataset import PAPER_FEASIBLE

    plt = pyplot()
    n = max(int(manifest["size"]), 1)
    counts = manifest["failures"]["counts"]
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.2))
    x = np.arange(len(DIRECTIONS))
    ax[0].bar(x - 0.2, [100 * manifest["feasible_rate"][d] for d in DIRECTIONS], 0.4, label="this dataset")
    ax[0].bar(x + 0.2, [100 * PAPER_FEASIBLE[d] for d in DIRECTIONS], 0.4, label="paper (240,000 scenes)")
    ax[0].set_xticks(x, DIRECTIONS)
    ax[0].set_ylabel("feasible labels (%)")
    ax[0].set_title(f"feasible share per grasp direction ({n} scenes)")
    ax[0].legend()
    bottom = np.zeros(len(DIRECTIONS))
    for c, f in enumerate(FAILURES):
        share = np.array([100 * counts[d][f] / n for d in DIRECTIONS])
        ax[1].bar(x, share, 0.6, bottom=bottom, label=FAILURE_TEXT[f], color=_FAILURE_COLORS[c])
        bottom += share
    ax[1].set_xticks(x, DIRECTIONS)
    ax[1].set_ylabel("labels (%)")
    ax[1].set_title("why labels are infeasible")
    ax[1].legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    return save_png(fig, path)
