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

import torch
from torch import nn

from tampkit.feasibility.architecture import (ARCHITECTURES, DVH, DVH_WIDE, NFC, Architecture,  # noqa: F401
                                              architecture, tensor_shapes)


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
