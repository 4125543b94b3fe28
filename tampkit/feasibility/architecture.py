"""The shape of a learned feasibility network, without torch: what a checkpoint's card records.

`Architecture` names the image, the convolution stack and the hidden layers; `tensor_shapes` is
the state dict it needs, so a checkpoint can be checked and run (tampkit/feasibility/inference.py)
without importing torch. tampkit/feasibility/models.py builds the torch module of the same shape.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Mapping

from tampkit.core.errors import InputError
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


def tensor_shapes(arch: Architecture) -> dict[str, tuple[int, ...]]:
    """The state-dict names and shapes of arch's network (torch's naming: conv.N.*, dense.N.*)."""
    shapes: dict[str, tuple[int, ...]] = {}
    channels = 2
    for i, (f, k) in enumerate(zip(arch.filters, arch.kernels)):
        shapes[f"conv.{3 * i}.weight"] = (f, channels, k, k)      # Conv2d, ReLU, MaxPool2d per convolution
        shapes[f"conv.{3 * i}.bias"] = (f,)
        channels = f
    width = arch.flat_size() + arch.features
    for j, h in enumerate((*arch.hidden, arch.outputs)):
        shapes[f"dense.{2 * j}.weight"] = (h, width)                # Linear, ReLU per hidden layer
        shapes[f"dense.{2 * j}.bias"] = (h,)
        width = h
    return shapes
