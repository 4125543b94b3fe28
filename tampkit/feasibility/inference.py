"""The learned checkers' forward pass in plain numpy: what `nfc` and `dvh` run, with no torch import.

A checkpoint (tampkit/feasibility/checkpoint.py) is its own inference form: the state dict's
arrays and the architecture in its card. `NumpyNet` computes exactly what the torch module of
tampkit/feasibility/models.py computes (convolution, ReLU, max-pooling, flatten in channel-row-
column order, dense layers), in float32; tests/test_screens.py holds the two to 1e-5 on 1,000
samples. Why numpy and not ONNX: importing torch costs seconds per process and onnxruntime about
half a second, while these networks are small enough that numpy's matrix products run them as fast
(benchmarks/inference.py measures all three).

A convolution with stride s is one matrix product on the input cut into s x s blocks ("space to
depth"): a block holds s * s * channels values, and the kernel becomes
ceil(k / s) x ceil(k / s) block offsets, so the product gives each block's contribution to the
outputs at every offset, and the outputs are those contributions added up over the offsets. Cutting
into blocks is s * s strided copies, where the usual patch matrix (im2col) copies every input value
k * k / s^2 times and multiplies by a kernel a few columns wide. The bias rides in the product (a
row of ones under the blocks); the shifted sums and the pooling run on the flattened block grid, so
each is a few long slices. Images pass through the convolutions a few at a time (PIXELS), in buffers
made once, so that the intermediate arrays of a few images stay in the CPU's caches. A ReLU comes
after pooling (the same numbers: it commutes with the maximum), on the next layer's blocks (where
it keeps the zeros of the padding) or on the flattened features.
"""

from __future__ import annotations

import threading
from typing import Mapping

import numpy as np

from tampkit.feasibility.architecture import Architecture, tensor_shapes


class _Conv:
    """One convolution layer (torch's Conv2d, then MaxPool2d(pool)) on inputs (n, C, H, W), in reused buffers."""

    def __init__(self, w: np.ndarray, b: np.ndarray, stride: int, pad: int, pool: int):
        f, c, k, _ = w.shape
        s, a = int(stride), -(-k // int(stride))          # a: the block offsets a kernel spans, per axis
        self.k, self.s, self.p, self.a, self.f, self.pool = k, s, int(pad), a, f, int(pool)
        wide = np.zeros((f, c, a * s, a * s), np.float32)
        wide[:, :, :k, :k] = w
        # rows (offset row, offset column, filter), columns (row in block, column in block, channel)
        w = wide.reshape(f, c, a, s, a, s).transpose(2, 4, 0, 3, 5, 1).reshape(a * a * f, s * s * c)
        # and a last column, the bias, for the offset (0, 0) only: the blocks' last row is all ones
        self.w = np.zeros((a * a * f, s * s * c + 1), np.float32)
        self.w[:, :-1] = w
        self.w[:f, -1] = b
        self.shape: tuple = ()

    def _prepare(self, n: int, c: int, h: int, w: int) -> None:
        """Buffers for n inputs of c x h x w; a block that holds only padding stays zero from here on."""
        s, a = self.s, self.a
        ho, wo = (h + 2 * self.p - self.k) // s + 1, (w + 2 * self.p - self.k) // s + 1
        hb, wb = ho + a - 1, wo + a - 1
        self.shape, self.out_hw = (n, c, h, w), (ho, wo)
        self.blocks = np.zeros((n, s * s * c + 1, hb * wb), np.float32)
        self.blocks[:, -1] = 1.0
        self.y = np.empty((n, a * a * self.f, hb * wb), np.float32)
        self.tmp = np.empty((n, self.f, hb * wb), np.float32)
        # per (row, column) in a block: the blocks that hold input pixels, and those pixels
        self.copies = []
        for dr in range(s):
            for dc in range(s):
                (bi, ri), (bj, cj) = self._span(h, hb, dr), self._span(w, wb, dc)
                self.copies.append(((dr * s + dc) * c, bi, bj, ri, cj))

    def _span(self, size: int, blocks: int, d: int) -> tuple[slice, slice]:
        """The blocks whose pixel d along an axis is an input pixel (not padding), and those input pixels."""
        s, p = self.s, self.p
        lo = max(-(-(p - d) // s), 0)
        hi = max(min((size - 1 + p - d) // s + 1, blocks), lo)
        return slice(lo, hi), slice(s * lo + d - p, s * hi + d - p, s)

    def __call__(self, x: np.ndarray, relu: bool = False) -> np.ndarray:
        """The pooled outputs (n, F, ho // pool, wo // pool) of x (n, C, H, W) (of max(x, 0) with relu),
        before their ReLU: a view into this layer's buffers, valid until its next call."""
        n, c, h, w = x.shape
        if self.shape[1:] != (c, h, w) or self.shape[0] < n:
            self._prepare(n, c, h, w)
        (ho, wo), s, a = self.out_hw, self.s, self.a
        hb, wb = ho + a - 1, wo + a - 1
        blocks = self.blocks[:n].reshape(n, s * s * c + 1, hb, wb)
        for k, bi, bj, ri, cj in self.copies:
            blocks[:, k:k + c, bi, bj] = x[:, :, ri, cj]
        if relu:         # one pass over adjacent floats; the padding's zeros and the row of ones stay
            np.maximum(self.blocks[:n], 0.0, out=self.blocks[:n])
        size = hb * wb
        y = np.matmul(self.w, self.blocks[:n], out=self.y[:n]).reshape(n, a, a, self.f, size)
        # outputs over the whole block grid, flattened, so that a shift by (i, j) blocks is one long
        # slice; the grid's last rows and columns come out as garbage, which nothing reads
        out = y[:, 0, 0]
        for i in range(a):
            for j in range(a):
                if i or j:
                    out[..., :size - i * wb - j] += y[:, i, j, :, i * wb + j:]
        k = self.pool
        if k > 1:        # the maximum along rows into tmp, then along columns back into out
            row, col = size - (k - 1), size - (k - 1) * (wb + 1)
            tmp = self.tmp[:n]
            np.maximum(out[..., :row], out[..., 1:row + 1], out=tmp[..., :row])
            for dj in range(2, k):
                np.maximum(tmp[..., :row], out[..., dj:row + dj], out=tmp[..., :row])
            np.maximum(tmp[..., :col], tmp[..., wb:col + wb], out=out[..., :col])
            for di in range(2, k):
                np.maximum(out[..., :col], tmp[..., di * wb:col + di * wb], out=out[..., :col])
        ho, wo = ho // k * k, wo // k * k
        return out.reshape(n, self.f, hb, wb)[:, :, 0:ho:k, 0:wo:k]


class NumpyNet:
    """A feasibility network's forward pass: images (any layout) and features in, logits out.

    Its layers keep their buffers between calls; a lock lets one call at a time use them.
    """

    PIXELS = 80_000     # image pixels per pass through the convolutions (8 NFC images)

    def __init__(self, arch: Architecture, tensors: Mapping[str, np.ndarray]):
        self.arch = arch
        shapes = tensor_shapes(arch)
        missing = sorted(set(shapes) - set(tensors))
        if missing:
            raise ValueError(f"missing tensors {missing[:3]}")
        self.convs = [_Conv(np.asarray(tensors[f"conv.{3 * i}.weight"], np.float32),      # (F, C, k, k)
                            np.asarray(tensors[f"conv.{3 * i}.bias"], np.float32), s, p, arch.pool)
                      for i, (s, p) in enumerate(zip(arch.strides, arch.padding))]
        self.dense = []
        for j in range(len(arch.hidden) + 1):
            w = np.asarray(tensors[f"dense.{2 * j}.weight"], np.float32)    # (out, in)
            b = np.asarray(tensors[f"dense.{2 * j}.bias"], np.float32)
            self.dense.append((np.ascontiguousarray(w.T), b))
        self.flat = arch.flat_size()
        self._lock = threading.Lock()

    def __call__(self, image: np.ndarray, feature: np.ndarray) -> np.ndarray:
        """Logits (N, outputs) of images (N, 2, rows, columns) and features (N, features); any layout."""
        image = np.asarray(image, np.float32)
        n, sub = len(image), max(1, self.PIXELS // (image.shape[2] * image.shape[3]))
        h = np.empty((n, self.flat + self.arch.features), np.float32)
        with self._lock:
            for k in range(0, n, sub):
                x = image[k:k + sub]
                for i, conv in enumerate(self.convs):
                    x = conv(x, relu=i > 0)       # the ReLU of the layer before, on this one's blocks
                h[k:k + len(x), :self.flat] = x.reshape(len(x), -1)      # torch flattens (C, H, W)
        np.maximum(h[:, :self.flat], 0.0, out=h[:, :self.flat])         # the last layer's ReLU
        h[:, self.flat:] = feature
        for j, (w, b) in enumerate(self.dense):
            h = h @ w
            h += b
            if j < len(self.dense) - 1:
                np.maximum(h, 0.0, out=h)
        return h
