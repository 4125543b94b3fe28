"""What a feasibility network costs to hold and to ask: input bytes per sample, forward-pass and rendering time.

Times are CPU seconds of the calling thread (`time.thread_time`) with the BLAS library held to one
thread, on the numpy forward pass the deployed checkers run (tampkit/feasibility/inference.py): what a
solve pays per action, which other work on a shared machine does not inflate as it inflates wall
time. Each figure is the median of `repeats` measurements, after a warm-up call.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import asdict, dataclass
from typing import Mapping

import numpy as np

from tampkit.feasibility.architecture import Architecture, tensor_shapes


@dataclass(frozen=True)
class QueryCosts:
    """Per-action costs of one network: forward pass batched and alone, rendering, input bytes."""

    batch: int                    # actions per forward pass in the batched figures
    forward_ms_batched: float     # forward pass, per action, in batches of `batch`
    forward_ms_single: float      # forward pass of one action alone
    render_ms_batched: float      # the images and features of one action, rendered in batches
    input_bytes: int              # one sample's network input (image and feature, float32 as rendered)

    def to_json(self) -> dict:
        """Plain form."""
        return asdict(self)


def parameters(arch: Architecture) -> int:
    """The number of trainable parameters of a network of this shape (counted from its tensors' shapes)."""
    return int(sum(int(np.prod(s)) for s in tensor_shapes(arch).values()))


def input_bytes(arch: Architecture) -> int:
    """Bytes of one sample's network input as tampkit renders it: two float32 image channels and the feature."""
    cols, rows = arch.image.pixels
    return 4 * (2 * cols * rows + arch.features)


def byte_image_bytes(arch: Architecture) -> int:
    """Bytes of one sample's image at one byte per pixel and channel (the storage the paper's RAM figures match)."""
    cols, rows = arch.image.pixels
    return 2 * cols * rows


def _median_ms(fn, per: int, repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.thread_time()
        fn()
        times.append((time.thread_time() - t0) / per * 1000.0)
    return float(statistics.median(times))


def measure(arch: Architecture, tensors: Mapping[str, np.ndarray], boxes: np.ndarray, roles: np.ndarray, base,
            *, batch: int = 256, repeats: int = 7, singles: int = 32) -> QueryCosts:
    """Costs of the network (arch, tensors) on scene views (boxes (N, K, 7), roles (N, K)), repeated to `batch` if fewer."""
    from tampkit.feasibility import images
    from tampkit.feasibility.inference import NumpyNet
    from tampkit.feasibility.learned import _blas_threads

    index = np.resize(np.arange(len(boxes)), batch)
    b, r = boxes[index], roles[index]
    net = NumpyNet(arch, tensors)

    def render() -> None:
        images.network_inputs(b, r, arch.image, base, arch.canonical)

    img, feat, _ = images.network_inputs(b, r, arch.image, base, arch.canonical)
    n = min(singles, batch)
    one = [(img[k:k + 1], feat[k:k + 1]) for k in range(n)]

    def singly() -> None:
        for x, f in one:
            net(x, f)

    with _blas_threads(1):
        batched = _median_ms(lambda: net(img, feat), batch, repeats)
        single = _median_ms(singly, n, repeats)
        rendered = _median_ms(render, batch, max(1, repeats // 2))
    return QueryCosts(batch, batched, single, rendered, input_bytes(arch))
