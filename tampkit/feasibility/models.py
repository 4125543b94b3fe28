"""The learned checkers' networks (torch): the NFC and the DVH baseline, one configurable architecture.

The paper's NFC: a 2 x 100 x 100 object-centred depth image and a 3-d feature in; two 3x3
convolutions (4 and 8 filters), each followed by 2x2 max-pooling; the flattened image features
concatenated with the feature vector; four hidden fully connected layers of 50 with ReLU; five
sigmoid outputs, one per grasp direction. Its text gives a flattened size of 288 and 28,601
parameters, which the layers as written (stride 1, no padding: 4,232 wide, about 220,000
parameters) cannot give. Our reading: stride-2 convolutions padded by one pixel. It gives exactly
the paper's 288 for the 100 x 100 image, and for the DVH images (160 x 120 and 320 x 240) flattened
sizes of 560 and 2,400, whose parameter counts differ from the NFC's by 13,600 and 105,600: exactly
the differences between the paper's own counts (42,201 - 28,601 and 134,201 - 28,601). The
absolute counts are 22,877 / 36,477 / 128,477, each 5,724 below the paper's, a part of their
network the text does not describe.

The networks return logits; the probability of "feasible" is their sigmoid. Every size is a
setting (`train.model.*`), recorded in the checkpoint. With `canonical`, every view is first turned
and mirrored into the canonical sector of the robot set-up's symmetry (tampkit/feasibility/symmetry.py)
and the answers renamed back, so the network learns an eighth of the workspace.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Mapping

import torch
from torch import nn

from tampkit.errors import InputError
from tampkit.feasibility.images import IMAGES, ImageSpec


@dataclass(frozen=True)
class Architecture:
    """A feasibility network's shape: its image, the convolution stack and the hidden layers."""

    name: str                                  # "nfc" | "dvh" | a user's
    image: ImageSpec
    filters: tuple[int, ...] = (4, 8)
    kernels: tuple[int, ...] = (3, 3)
    strides: tuple[int, ...] = (2, 2)
    padding: tuple[int, ...] = (1, 1)
    pool: int = 2
    hidden: tuple[int, ...] = (50, 50, 50, 50)
    features: int = 3
    outputs: int = 5
    canonical: bool = False                    # views turned into the canonical sector first (symmetry.py)

    def to_json(self) -> dict:
        """Plain form (stored in checkpoints)."""
        return {"name": self.name, "image": self.image.to_json(), "filters": list(self.filters),
                "kernels": list(self.kernels), "strides": list(self.strides), "padding": list(self.padding),
                "pool": self.pool, "hidden": list(self.hidden), "features": self.features, "outputs": self.outputs,
                "canonical": self.canonical}

    @staticmethod
    def from_json(d: Mapping) -> "Architecture":
        """Inverse of to_json."""
        return Architecture(str(d["name"]), ImageSpec.from_json(d["image"]), tuple(int(v) for v in d["filters"]),
                            tuple(int(v) for v in d["kernels"]), tuple(int(v) for v in d["strides"]),
                            tuple(int(v) for v in d["padding"]), int(d["pool"]), tuple(int(v) for v in d["hidden"]),
                            int(d.get("features", 3)), int(d.get("outputs", 5)), bool(d.get("canonical", False)))

    def flat_size(self) -> int:
        """Width of the flattened image features."""
        w, h = self.image.pixels
        for k, s, p in zip(self.kernels, self.strides, self.padding):
            w, h = (w + 2 * p - k) // s + 1, (h + 2 * p - k) // s + 1
            w, h = w // self.pool, h // self.pool
        return self.filters[-1] * w * h


NFC = Architecture("nfc", IMAGES["object"])
DVH = Architecture("dvh", IMAGES["desk"])
DVH_WIDE = Architecture("dvh_wide", IMAGES["wide_desk"])
ARCHITECTURES = {a.name: a for a in (NFC, DVH, DVH_WIDE)}


def architecture(settings: Mapping, key: str = "train.model") -> Architecture:
    """An Architecture from `train.model` settings: a named preset, with any size overridden."""
    name = str(settings.get("name", "nfc"))
    base = ARCHITECTURES.get(name, NFC)
    image_name = settings.get("image") or base.image.name
    if image_name not in IMAGES:
        raise InputError(f"unknown image {image_name!r} (images: {', '.join(IMAGES)})", source=f"{key}.image")
    arch = replace(base, name=name, image=IMAGES[image_name])
    fields = {}
    for f in ("filters", "kernels", "strides", "padding", "hidden"):
        v = settings.get(f)
        if v is None:
            continue
        least = 0 if f == "padding" else 1
        if not isinstance(v, (list, tuple)) or not v or not all(isinstance(x, int) and not isinstance(x, bool)
                                                                 and x >= least for x in v):
            raise InputError(f"expected a list of {'non-negative' if f == 'padding' else 'positive'} whole numbers, "
                             f"got {v!r}", source=f"{key}.{f}")
        fields[f] = tuple(v)
    if settings.get("canonical") is not None:
        if not isinstance(settings["canonical"], bool):
            raise InputError(f"expected true or false, got {settings['canonical']!r}", source=f"{key}.canonical")
        fields["canonical"] = settings["canonical"]
    if settings.get("pool") is not None:
        if not isinstance(settings["pool"], int) or settings["pool"] < 1:
            raise InputError(f"expected a positive whole number, got {settings['pool']!r}", source=f"{key}.pool")
        fields["pool"] = int(settings["pool"])
    arch = replace(arch, **fields)
    if not len(arch.filters) == len(arch.kernels) == len(arch.strides) == len(arch.padding):
        raise InputError("filters, kernels, strides and padding need one value per convolution",
                         source=f"{key}.filters")
    if arch.flat_size() <= 0:
        raise InputError(f"the convolutions shrink the {arch.image.pixels[0]} x {arch.image.pixels[1]} image to "
                         "nothing", source=f"{key}.strides")
    return arch


class FeasibilityNet(nn.Module):
    """Image and feature vector in, one logit per grasp direction out."""

    def __init__(self, arch: Architecture):
        super().__init__()
        self.arch = arch
        layers: list[nn.Module] = []
        channels = 2
        for f, k, s, p in zip(arch.filters, arch.kernels, arch.strides, arch.padding):
            layers += [nn.Conv2d(channels, f, k, stride=s, padding=p), nn.ReLU(), nn.MaxPool2d(arch.pool)]
            channels = f
        self.conv = nn.Sequential(*layers, nn.Flatten())
        dense: list[nn.Module] = []
        width = arch.flat_size() + arch.features
        for h in arch.hidden:
            dense += [nn.Linear(width, h), nn.ReLU()]
            width = h
        dense.append(nn.Linear(width, arch.outputs))
        self.dense = nn.Sequential(*dense)

    def forward(self, image: torch.Tensor, feature: torch.Tensor) -> torch.Tensor:
        """Logits (N, outputs) of images (N, 2, rows, columns) and features (N, 3)."""
        return self.dense(torch.cat([self.conv(image), feature], dim=1))


def parameter_count(model: nn.Module) -> int:
    """Trainable parameters."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)
