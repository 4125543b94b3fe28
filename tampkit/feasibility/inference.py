"""The learned checkers' forward pass in plain numpy: what `nfc` and `dvh` run, with no torch import.

A checkpoint (tampkit/feasibility/checkpoint.py) is its own inference form: the state dict's
arrays and the architecture in its card. `NumpyNet` computes exactly what the torch module of
tampkit/feasibility/models.py computes (convolution, ReLU, max-pooling, flatten in channel-row-
column order, dense layers), in float32; tests/test_inference.py holds the two to 1e-5 on 1,000
samples. Why numpy and not ONNX: importing torch costs seconds per process and onnxruntime about
half a second, while these networks are small enough that numpy's matrix products run them as fast
(benchmarks/inference.py measures all three).

A convolution is one matrix product of its patches (im2col over the channels-last image) with the
kernel; pooling is a reshape and a maximum.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
from numpy.lib.stride_tricks import as_strided

from tampkit.feasibility.architecture import Architecture, tensor_shapes


class NumpyNet:
    """A feasibility network's forward pass: channels-last images and features in, logits out."""

    def __init__(self, arch: Architecture, tensors: Mapping[str, np.ndarray]):
        self.arch = arch
        shapes = tensor_shapes(arch)
        missing = sorted(set(shapes) - set(tensors))
        if missing:
            raise ValueError(f"missing tensors {missing[:3]}")
        self.convs = []
        for i, (s, p) in enumerate(zip(arch.strides, arch.padding)):
            w = np.asarray(tensors[f"conv.{3 * i}.weight"], np.float32)     # (F, C, k, k)
            b = np.asarray(tensors[f"conv.{3 * i}.bias"], np.float32)
            # (k, k, C, F): one (C, F) matrix per kernel offset
            self.convs.append((np.ascontiguousarray(w.transpose(2, 3, 1, 0)), b, int(s), int(p)))
        self.dense = []
        for j in range(len(arch.hidden) + 1):
            w = np.asarray(tensors[f"dense.{2 * j}.weight"], np.float32)    # (out, in)
            b = np.asarray(tensors[f"dense.{2 * j}.bias"], np.float32)
            self.dense.append((np.ascontiguousarray(w.T), b))
        self.pool = int(arch.pool)

    def __call__(self, image: np.ndarray, feature: np.ndarray) -> np.ndarray:
        """Logits (N, outputs) of images (N, 2, rows, columns) and features (N, features).

        The images may be any layout; channels-last ones (images.render's) are read without a copy.
        """
        x = np.asarray(image, np.float32).transpose(0, 2, 3, 1)          # (N, rows, columns, channels)
        for w, b, s, p in self.convs:
            x = _pool(_conv(x, w, b, s, p), self.pool)
            np.maximum(x, 0.0, out=x)           # ReLU after pooling: the same numbers, a quarter of the work
        flat = x.transpose(0, 3, 1, 2).reshape(len(x), -1)               # torch flattens (C, H, W)
        h = np.concatenate([flat, np.asarray(feature, np.float32)], axis=1)
        for j, (w, b) in enumerate(self.dense):
            h = h @ w + b
            if j < len(self.dense) - 1:
                np.maximum(h, 0.0, out=h)
        return h


def _conv(x: np.ndarray, w: np.ndarray, b: np.ndarray, stride: int, pad: int) -> np.ndarray:
    """Cross-correlation of x (N, H, W, C) with w (k, k, C, F), stride and zero padding as torch's Conv2d."""
    n, height, width, c = x.shape
    k = w.shape[0]
    if pad:
        padded = np.zeros((n, height + 2 * pad, width + 2 * pad, c), np.float32)
        padded[:, pad:pad + height, pad:pad + width] = x
        x = padded
    ho = (height + 2 * pad - k) // stride + 1
    wo = (width + 2 * pad - k) // stride + 1
    sn, sh, sw, sc = x.strides
    # every output pixel's k x k x C patch, as one (N*ho*wo, k*k*C) matrix: one matrix product
    patches = as_strided(x, (n, ho, wo, k, k, c), (sn, sh * stride, sw * stride, sh, sw, sc))
    out = patches.reshape(n * ho * wo, k * k * c) @ w.reshape(k * k * c, -1)
    out += b
    return out.reshape(n, ho, wo, -1)


def _pool(x: np.ndarray, k: int) -> np.ndarray:
    """k x k max-pooling with stride k (the remainder dropped, as torch's MaxPool2d)."""
    if k == 1:
        return x
    h2, w2 = x.shape[1] // k, x.shape[2] // k
    out = x[:, 0:h2 * k:k, 0:w2 * k:k].copy()
    for di in range(k):
        for dj in range(k):
            if di or dj:
                np.maximum(out, x[:, di:h2 * k:k, dj:w2 * k:k], out=out)
    return out
